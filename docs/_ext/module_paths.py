"""Fail the build when the docs, the README or a docstring name a path or module that does not exist.

Checked in every page's source, in README.md and in every docstring autodoc renders:

- paths under the project's folders, ``solver/alg/newton.py``, ``tests/alg/test_rest.py``,
  ``workflow/rules/*.smk`` (a glob must match something), ``benchmarks/``, ``config/...``;
- dotted names of the project's packages, ``solver.alg.coulomb.CoulombBoundary.local_step``,
  ``study.speed_vs_error.observed_orders``: the module must import and every attribute exist.

Outputs (``results/``, ``paper_figures/``, ``logs/``) are not checked: they are made by runs.
:func:`missing` is the check itself; tests/pipeline/test_docs.py applies it to the README too.
"""
import glob
import importlib
import inspect
import os
import re

from sphinx.util import logging

logger = logging.getLogger(__name__)

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
FOLDERS = ("solver", "study", "tests", "benchmarks", "workflow", "config", "tools", "docs")
PACKAGES = ("solver", "study")
PATH = re.compile(r"(?<![\w./-])((?:%s)/[\w./*-]*)" % "|".join(FOLDERS))
DOTTED = re.compile(r"(?<![\w./-])((?:%s)(?:\.\w+)+)" % "|".join(PACKAGES))
#: a dotted match with one of these endings is a file name (``study.md``, a page), not a module
FILE_ENDINGS = (".md", ".rst", ".py", ".yaml", ".yml", ".json", ".csv", ".nc", ".png", ".txt", ".smk", ".sh")
#: outputs of builds and runs, not in the tree
OUTPUTS = ("docs/_build", "docs/_api")


def path_exists(path, root=ROOT):
    path = path.rstrip(".,:;")
    full = os.path.join(root, path)
    return bool(glob.glob(full)) if any(c in path for c in "*?[") else os.path.exists(full)


def _instance_attribute(cls, name):
    """Whether ``cls`` has the field ``name`` (a dataclass field without default) or sets ``self.name``."""
    if name in getattr(cls, "__dataclass_fields__", {}):
        return True
    for klass in cls.__mro__:
        try:
            source = inspect.getsource(klass)
        except (OSError, TypeError):
            continue
        if re.search(rf"\bself\.{re.escape(name)}\s*(:[^=]*)?=", source):
            return True
    return False


def dotted_exists(name):
    """Whether ``name`` is a module of the project, or an attribute chain in one."""
    parts = name.split(".")
    for split in range(len(parts), 0, -1):
        module_name = ".".join(parts[:split])
        try:
            obj = importlib.import_module(module_name)
        except ModuleNotFoundError as error:
            if error.name is not None and not module_name.startswith(error.name) and error.name != module_name:
                raise                                  # the module exists but imports something missing
            continue
        for part in parts[split:]:
            if hasattr(obj, part):
                obj = getattr(obj, part)
            elif inspect.isclass(obj) and _instance_attribute(obj, part):
                return True                            # its value's attributes are not known statically
            else:
                return False
        return True
    return False


def missing(text, root=ROOT):
    """``[(offset, name), ...]``: the paths and dotted names in ``text`` that do not exist."""
    found = []
    for match in PATH.finditer(text):
        if match.group(1).startswith(OUTPUTS):
            continue
        if not path_exists(match.group(1), root):
            found.append((match.start(1), match.group(1).rstrip(".,:;")))
    for match in DOTTED.finditer(text):
        if match.group(1).endswith(FILE_ENDINGS):
            continue
        if not dotted_exists(match.group(1)):
            found.append((match.start(1), match.group(1)))
    return sorted(found)


def _report(location, text):
    """One warning per missing name; ``location`` a docname or a file path (its lines counted from 1)."""
    for offset, name in missing(text):
        line = 1 + text.count("\n", 0, offset)
        logger.warning("%r does not exist in the tree", name, location=(location, line),
                       type="module_paths", subtype="missing")


def check_source(app, docname, source):
    if not docname.startswith("_api/"):          # autosummary's stubs name only what it imported
        _report(docname, source[0])


def check_readme(app):
    path = os.path.join(ROOT, "README.md")
    with open(path, encoding="utf-8") as file:
        _report(path, file.read())


def check_docstring(app, what, name, obj, options, lines):
    _report(f"{name} (docstring)", "\n".join(lines))


def setup(app):
    app.connect("builder-inited", check_readme)
    app.connect("source-read", check_source)
    app.connect("autodoc-process-docstring", check_docstring)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
