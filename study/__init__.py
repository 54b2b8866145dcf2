"""The paper study of Ionescu et al. (2015) built on the :mod:`solver` library: runs selected by physics, the
figure registry, claims and report, plots, speed against error, hard cases.  Called by ``workflow/scripts/``."""
