# Coarse settings that exercise every rule in about a minute (used by the tests).
verification:
  ny: 8
  tol: 1.0e-6
benchmark:
  nx: 4
  ny: 8
