"""The hard-case summary: checks of every run, change under refinement, figure and report section (rule hard_cases).

    python workflow/scripts/hard_cases.py --config config/config.yaml --csv results/hard_cases/table.csv \
        --nc results/hard_cases/table.nc --figure paper_figures/hard_cases.png \
        --section results/hard_cases/section.md results/hard_cases/*/collapse.nc

The cases are read from the config's ``hard_cases`` section (study/hard_cases.py);
every run of it must be given.  Failed runs (archived with stop_reason
"failed: ...") are results: they appear in the table as failing a check.
"""
import sys

from solver import runtime  # first: thread variables, netCDF4 before dolfinx, logging

runtime.configure()

from study import hard_cases  # noqa: E402
from study.summaries import summary_main  # noqa: E402


def main(argv=None):
    return summary_main(argv, __doc__.splitlines()[0], "hard_cases", hard_cases.hard_case_runs, hard_cases.summarise)


if __name__ == "__main__":
    sys.exit(main())
