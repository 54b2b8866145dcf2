"""The validation summary: each run against its reference, the figure and the report section (rule validation).

    python workflow/scripts/validation.py --config config/config.yaml --csv results/validation/table.csv \
        --nc results/validation/table.nc --figure paper_figures/validation.png \
        --section results/validation/section.md results/validation/*/collapse.nc

The cases are read from the config's ``validation`` section (study/validation.py);
every run of it must be given.
"""
import sys

from solver import runtime  # first: thread variables, netCDF4 before dolfinx, logging

runtime.configure()

from study import validation  # noqa: E402
from study.summaries import summary_main  # noqa: E402


def main(argv=None):
    return summary_main(argv, __doc__.splitlines()[0], "validation", validation.validation_runs, validation.summarise)


if __name__ == "__main__":
    sys.exit(main())
