# Software of every rule, for `snakemake --sdm conda` on machines without Debian's
# python3-dolfinx (e.g. a cluster). The tested route is the Debian 12 venv of
# tools/setup.sh, which provides the same versions; this file pins the same
# DOLFINx release from conda-forge. It could not be resolved on the development
# machines (no conda channel reachable there): see docs/pipeline.md, "On a cluster".
channels:
  - conda-forge
  - nodefaults
dependencies:
  - python=3.10
  - fenics-dolfinx=0.5.2
  - petsc=3.18
  - mpich
  - numpy=1.24
  - scipy
  - python-gmsh
  - xarray
  - netcdf4
  - pandas
  - matplotlib
  - pyyaml
