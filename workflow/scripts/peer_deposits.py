"""Final deposits against an independent code: the table, the figure and the report section (rule peer_deposits).

    python workflow/scripts/peer_deposits.py --config config/config.yaml --csv results/peer_deposits/table.csv \
        --nc results/peer_deposits/table.nc --figure paper_figures/peer_deposits.png \
        --section results/peer_deposits/section.md results/peer_deposits/*/collapse.nc

The cases are read from the config's ``peer_deposits`` section (study/peer_deposits.py);
every run of it must be given.
"""
import sys

from solver import runtime  # first: thread variables, netCDF4 before dolfinx, logging

runtime.configure()

from study import peer_deposits  # noqa: E402
from study.summaries import summary_main  # noqa: E402


def main(argv=None):
    return summary_main(argv, __doc__.splitlines()[0], "peer_deposits", peer_deposits.peer_runs,
                        peer_deposits.summarise)


if __name__ == "__main__":
    sys.exit(main())
