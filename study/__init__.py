"""The paper study of Ionescu et al. (2015) built on the :mod:`solver` library: runs selected by physics, the
figure registry, claims and report, plots, speed against error, hard cases.  Called by ``workflow/scripts/``.

Imports go one way: study imports solver, never the reverse.  The leaves (selection, sampling, markdown,
remedies) import no other study module; only plots (and the figures drawn with it) load matplotlib, so the
claims and the selection of runs work without it.
"""
