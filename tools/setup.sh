#!/usr/bin/env bash
# Idempotent set-up on Debian 12 (run as root): Debian's DOLFINx 0.5.2 stack
# via apt, then a venv with Debian's Python (system site packages, so DOLFINx
# is visible) and pip for the rest, numpy pinned to Debian's build.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
stamp=.venv/.setup-done
want=$(cat requirements.txt constraints.txt tools/setup.sh | sha256sum | cut -d' ' -f1)
if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$want" ] && .venv/bin/python -c "import dolfinx, gmsh, snakemake" 2>/dev/null; then
  exit 0
fi
apt_install() {  # Debian packages, the package lists read once per run
  export DEBIAN_FRONTEND=noninteractive
  if [ -z "${apt_lists_read:-}" ]; then apt-get update -qq; apt_lists_read=1; fi
  apt-get install -y -qq --no-install-recommends "$@" >/dev/null
}
if ! /usr/bin/python3 -c "import dolfinx" 2>/dev/null; then
  echo "setup: installing Debian's python3-dolfinx (apt)" >&2
  apt_install python3-dolfinx python3-dev python3-venv
fi
# An optimised BLAS/LAPACK behind Debian's alternatives (numpy, PETSc and MUMPS load
# libblas.so.3 / liblapack.so.3 from there): OpenBLAS' serial build, single-threaded
# whatever the thread variables say (solver jobs run one per core).  The reference
# BLAS stays installed; `update-alternatives --config libblas.so.3-x86_64-linux-gnu`
# switches back.
openblas=/usr/lib/x86_64-linux-gnu/openblas-serial
if [ ! -e "$openblas/libblas.so.3" ]; then
  echo "setup: installing OpenBLAS (serial build) for BLAS/LAPACK (apt)" >&2
  apt_install libopenblas0-serial
fi
update-alternatives --quiet --set libblas.so.3-x86_64-linux-gnu "$openblas/libblas.so.3"
update-alternatives --quiet --set liblapack.so.3-x86_64-linux-gnu "$openblas/liblapack.so.3"
if [ ! -x .venv/bin/python ]; then
  /usr/bin/python3 -m venv --system-site-packages .venv
fi
echo "setup: installing Python packages into .venv (pip)" >&2
.venv/bin/python -m pip install -q --disable-pip-version-check -c constraints.txt -r requirements.txt 2>&1 \
  | { grep -v "is ignored: it is neither a file nor a directory" || true; }
# the project's package on the venv's path (no build step needed)
site=$(.venv/bin/python -c "import sysconfig; print(sysconfig.get_paths()['purelib'])")
echo "$root" > "$site/granular_collapse.pth"
.venv/bin/python -c "import numpy, dolfinx, gmsh, snakemake, xarray, netCDF4, sphinx, myst_parser, solver; assert numpy.__version__ == '1.24.2', numpy.__version__"
# which BLAS numpy and PETSc load (one library in the process: both link libblas.so.3)
.venv/bin/python -c "
from solver import runtime
runtime.configure()
import numpy, petsc4py.PETSc
libraries = runtime.blas_libraries()
assert any('openblas' in path for path in libraries), libraries
print('setup: BLAS/LAPACK of numpy and PETSc:', ', '.join(libraries))" >&2
echo "$want" > "$stamp"
echo "setup: done ($root/.venv)" >&2
