"""Archives of runs: CF-1.11 / UGRID-1.0 NetCDF files written and read back."""
