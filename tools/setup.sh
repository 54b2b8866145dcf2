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
if ! /usr/bin/python3 -c "import dolfinx" 2>/dev/null; then
  echo "setup: installing Debian's python3-dolfinx (apt)" >&2
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends python3-dolfinx python3-dev python3-venv >/dev/null
fi
if [ ! -x .venv/bin/python ]; then
  /usr/bin/python3 -m venv --system-site-packages .venv
fi
echo "setup: installing Python packages into .venv (pip)" >&2
.venv/bin/python -m pip install -q --disable-pip-version-check -c constraints.txt -r requirements.txt 2>&1 \
  | { grep -v "is ignored: it is neither a file nor a directory" || true; }
# the project's package on the venv's path (no build step needed)
site=$(.venv/bin/python -c "import sysconfig; print(sysconfig.get_paths()['purelib'])")
echo "$root" > "$site/granular_collapse.pth"
.venv/bin/python -c "import numpy, dolfinx, gmsh, snakemake, xarray, netCDF4, solver; assert numpy.__version__ == '1.24.2', numpy.__version__"
echo "$want" > "$stamp"
echo "setup: done ($root/.venv)" >&2
