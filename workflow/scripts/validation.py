"""A comparison with independent references: the table, the figure and the report section (rules validation, peer_deposits).

    python workflow/scripts/validation.py --config config/config.yaml --csv results/validation/table.csv \
        --nc results/validation/table.nc --figure paper_figures/validation.png \
        --section results/validation/section.md results/validation/*/collapse.nc
    python workflow/scripts/validation.py --part peer_deposits --config config/config.yaml ... \
        results/peer_deposits/*/collapse.nc

``--part validation`` (the default): the cases of the config's ``validation`` section, free-surface
profiles in time against a reference (study/validation.py); ``--part peer_deposits``: final deposits
against another code's (study/peer_deposits.py).  Every run of the section must be given.
"""
import sys

from solver import runtime  # first: thread variables, netCDF4 before dolfinx, logging

runtime.configure()

from study import peer_deposits, validation  # noqa: E402
from study.summaries import summary_main  # noqa: E402

#: part -> (its config section's reader of runs, its summary)
PARTS = {"validation": (validation.validation_runs, validation.summarise),
         "peer_deposits": (peer_deposits.peer_runs, peer_deposits.summarise)}


def main(argv=None):
    argv = list(sys.argv[1:] if argv is None else argv)
    part = "validation"
    if "--part" in argv:
        at = argv.index("--part")
        part = argv[at + 1] if at + 1 < len(argv) else ""
        del argv[at:at + 2]
    if part not in PARTS:
        print(f"error: --part = {part!r}: must be one of {', '.join(PARTS)}", file=sys.stderr)
        return 2
    return summary_main(argv, __doc__.splitlines()[0], part, *PARTS[part])


if __name__ == "__main__":
    sys.exit(main())
