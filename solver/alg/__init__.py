"""The decomposition-coordination augmented Lagrangian iteration (ALG) of Appendix 7 on a fixed DOLFINx mesh."""
