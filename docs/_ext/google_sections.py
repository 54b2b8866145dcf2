"""The Google-style sections (``Attributes:``, ``Args:``, ``Returns:``) of class and function docstrings.

:mod:`sphinx.ext.napoleon` parses them, but it also reads the first line of every attribute's or
constant's doc comment as ``type: description`` (``#: Format of the checkpoint files: 5`` would make
"Format of the checkpoint files" a type and a broken reference).  This extension applies napoleon's
Google parser to modules, classes, functions and methods only, with ``:ivar:`` fields for the
``Attributes:`` of a class (its dataclass fields are documented once, by autodoc).
"""
import re

from sphinx.ext.napoleon import Config, GoogleDocstring

CONFIG = Config(napoleon_use_ivar=True, napoleon_use_param=True, napoleon_use_rtype=True,
                napoleon_numpy_docstring=False)
PARSED = ("module", "class", "exception", "function", "method")


def parse(app, what, name, obj, options, lines):
    if what in PARSED:
        parsed = GoogleDocstring(lines, CONFIG, app, what, name, obj, options).lines()
        # ``:ivar a, b: ...`` would read as type ``a,`` and name ``b``: keep the names together
        lines[:] = [re.sub(r"^(\s*:ivar )([^:]+)(:.*)$", lambda m: m[1] + m[2].replace(", ", ",") + m[3], line)
                    for line in parsed]


def setup(app):
    app.connect("autodoc-process-docstring", parse)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
