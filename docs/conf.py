"""Sphinx configuration of the documentation (``make docs``; tests/pipeline/test_docs.py builds it).

Built with ``sphinx-build -W -n --keep-going``: every warning fails the build, and so does every
reference that does not resolve (nitpicky), except those to external packages' types (below).
"""
import os
import shutil
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)                                   # this checkout's solver and study, not an installed copy
sys.path.insert(0, os.path.join(ROOT, "docs", "_ext"))
os.environ.setdefault("MPLBACKEND", "Agg")

from solver import runtime  # noqa: E402

runtime.configure()          # netCDF4 before DOLFINx, thread variables, quiet form compilers (autodoc imports all)

project = "Viscoplastic granular column collapse"
author = "the project's contributors"
extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "google_sections",       # the Attributes: / Args: sections of the docstrings (napoleon's parser)
    "python_names",          # a docstring's short reference resolved as Python resolves the name
    "module_paths",          # every path and dotted module name in the pages, the README and docstrings exists
]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
exclude_patterns = ["_build", "_ext", "_templates",
                    "whole_study_run"]  # a run's report and tables, copied unchanged: not pages
templates_path = ["_templates"]
myst_heading_anchors = 3     # GitHub's anchors of the headings: the same links work on GitHub and here
myst_enable_extensions = ["dollarmath"]
autosummary_generate = True  # one page per module, into _api/ (not committed)
autodoc_member_order = "bysource"
autodoc_typehints = "signature"
html_theme = "alabaster"
html_static_path = []

# Nitpicky builds (-n) resolve every reference.  Without internet there is no intersphinx, so the
# references to the types of external packages (the signatures' numpy arrays, DOLFINx functions, the
# standard library's bases) cannot resolve: those, and only those, are ignored by the name of their
# package.  A reference to a ``solver.`` or ``study.`` object that does not exist still fails the build.
EXTERNAL_PACKAGES = (
    "numpy", "np", "npt", "scipy", "dolfinx", "ufl", "basix", "petsc4py", "PETSc", "mpi4py", "MPI",
    "xarray", "xr", "pandas", "pd", "netCDF4", "gmsh", "matplotlib", "plt", "yaml", "jsonschema",
    "snakemake",
    # the standard library
    "typing", "collections", "enum", "logging", "pathlib", "dataclasses", "abc", "types", "io", "os",
    "argparse", "json", "subprocess",
)
nitpick_ignore_regex = [
    (r"py:(class|obj|exc|func|meth|attr|data|mod)", r"(%s)(\..+)?" % "|".join(EXTERNAL_PACKAGES)),
]


def _fresh_api_pages(app, config):
    """Remove the module pages of an earlier build: a page of a module since removed would fail this one."""
    shutil.rmtree(os.path.join(app.srcdir, "_api"), ignore_errors=True)


def setup(app):
    app.connect("config-inited", _fresh_api_pages)
