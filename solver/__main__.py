"""``python -m solver``: the command line of :mod:`solver.cli`."""
import sys

from solver import runtime

runtime.configure()

from solver.cli import main  # noqa: E402

sys.exit(main())
