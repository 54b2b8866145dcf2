"""Resolve a docstring's short Python reference the way Python resolves the name in that module.

Docstrings write ``:class:`Scenario``` where ``Scenario`` is imported into the module from
:mod:`solver.collapse.scenario`; Sphinx looks for ``<this module>.Scenario`` and warns.  On a missing
``py:`` reference this extension looks the name up in the namespace of the module (and class) the
reference sits in, by importing it, and

- links to the object's own documented entry (``solver.collapse.scenario.Scenario``) when there is one;
- renders the name as code, without a link and without a warning, when the object exists but has no
  entry of its own (a private helper, an undocumented constant);
- otherwise, links to the one documented object of the project whose dotted name ends with the
  target (``ConvergenceError`` in a module that does not import it: ``solver.errors.ConvergenceError``);
- leaves the warning when there is no such name, or more than one: a broken reference still fails.
"""
import importlib
import inspect

from sphinx.util import logging

logger = logging.getLogger(__name__)

PROJECT_PACKAGES = ("solver", "study")


def _lookup(path):
    """The object at the dotted ``path`` (a module, then attributes) and its canonical dotted name, or None."""
    parts = path.split(".")
    for split in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:split]))
        except ImportError:
            continue
        canonical = obj.__name__
        for part in parts[split:]:
            if not hasattr(obj, part):
                return None
            obj = getattr(obj, part)
            own = getattr(obj, "__module__", None), getattr(obj, "__qualname__", None)
            if (inspect.isclass(obj) or inspect.isfunction(obj)) and None not in own and \
                    own[1].split(".")[-1] == part:
                canonical = ".".join(own)
            elif inspect.ismodule(obj):
                canonical = obj.__name__
            else:
                canonical = f"{canonical}.{part}"
        return obj, canonical
    return None


def _candidates(node):
    """Dotted paths the target may stand for, from the innermost context out."""
    target = node["reftarget"].lstrip(".~")
    module, cls = node.get("py:module"), node.get("py:class")
    paths = []
    if module and cls:
        paths.append(f"{module}.{cls}.{target}")
    if module:
        paths.append(f"{module}.{target}")
    paths.append(target)
    return [path for path in paths if path.split(".")[0] in PROJECT_PACKAGES]


def resolve(app, env, node, contnode):
    if node.get("refdomain") != "py":
        return None
    domain = env.get_domain("py")
    for path in _candidates(node):
        found = _lookup(path)
        if found is None:
            continue
        _, canonical = found
        if canonical in domain.objects or canonical in domain.modules:
            return domain.resolve_xref(env, node["refdoc"], app.builder, node["reftype"], canonical, node, contnode)
        return contnode        # exists, has no entry of its own: the name as code, no link
    target = node["reftarget"].lstrip(".~")
    matches = sorted(name for name in domain.objects
                     if name.endswith("." + target) and name.split(".")[0] in PROJECT_PACKAGES)
    if len(matches) == 1:
        return domain.resolve_xref(env, node["refdoc"], app.builder, node["reftype"], matches[0], node, contnode)
    return None


def setup(app):
    app.connect("missing-reference", resolve)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
