import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from solver import runtime  # noqa: E402  (thread variables, netCDF4 before dolfinx, logging)

runtime.configure()
