"""YAML of config files and ``--set`` values: exponent floats are numbers, errors name the file and the line.

PyYAML follows YAML 1.1, where a float needs a dot and a signed exponent
(``1.0e-3``): ``1e-3``, ``5E4`` or ``1.0e9`` are read as strings.
:class:`ConfigLoader` (a ``yaml.SafeLoader``) also reads those as floats,
as YAML 1.2 and JSON do.  Snakemake's own loader (``yte``, PyYAML's
``FullLoader``) has the same YAML 1.1 rule; :func:`numbers_from_strings`
converts such strings of a config it loaded (a quoted ``"1e-3"`` too).

What PyYAML accepts but a config must not hold is refused by
:class:`ConfigLoader`, naming the line: a key given twice in one mapping
(PyYAML keeps the last one silently; a scenario name is a key of
``scenarios``, so two scenarios of one name are refused too), aliases that
expand the document by more than :data:`MAX_ALIAS_EXPANSION` values (an
"alias bomb": the checks walk the expanded tree) or that refer to a value
containing them.  :func:`read_text` refuses bytes that are not UTF-8 text,
naming the byte offset.
"""
from __future__ import annotations

import re

import yaml

from solver.errors import ParameterError

#: A number with an exponent, with or without a dot (YAML 1.2's float, which YAML 1.1 reads as a string).
EXPONENT_FLOAT = re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$")

#: Values the aliases of one document may add to it.  The study's config.yaml adds about 140 with its
#: 13 aliases; a 600-byte alias bomb adds 10^8 or more, and every check walks the expanded tree.
MAX_ALIAS_EXPANSION = 10_000

#: Levels of nesting a config may have (the study's has 6).
MAX_DEPTH = 50

#: A config is a small text file; a larger one (or a device such as /dev/zero) is refused unread.
MAX_BYTES = 10_000_000

_MERGE = "tag:yaml.org,2002:merge"


class RefusedYAML(yaml.YAMLError):
    """Valid YAML that a config must not hold: ``line`` (1-based), the offending ``value`` (None: the line's text)
    and the ``rule``."""

    def __init__(self, mark, value, rule, first=None):
        self.line, self.column = (mark.line + 1, mark.column + 1) if mark is not None else (None, None)
        self.value, self.rule = value, rule
        self.first = (first.line + 1, first.column + 1) if first is not None else None   # a duplicate key's first
        super().__init__(f"line {self.line}: {value!r}: {rule}")


class ConfigLoader(yaml.SafeLoader):
    """``yaml.SafeLoader`` that also reads ``1e-3``, ``5E4``, ``1.0e9`` as floats; refuses duplicate keys and alias bombs."""

    def compose_document(self):
        node = super().compose_document()
        _check_expansion(node)
        return node

    def compose_node(self, parent, index):
        # PyYAML composes recursively: without a bound, 5 000 nested brackets take a second to hit RecursionError
        self._depth = getattr(self, "_depth", 0) + 1
        try:
            if self._depth > MAX_DEPTH:
                raise RefusedYAML(self.peek_event().start_mark, None, f"nested too deeply (more than {MAX_DEPTH} "
                                  "levels): a config is a few levels of mappings")
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def construct_mapping(self, node, deep=False):
        # before flatten_mapping: keys merged in with `<<` may be overridden, keys written twice may not
        if isinstance(node, yaml.MappingNode):
            seen = {}
            for key_node, _ in node.value:
                if key_node.tag == _MERGE or not isinstance(key_node, yaml.ScalarNode):
                    continue
                key = self.construct_object(key_node)
                if key in seen:
                    raise RefusedYAML(key_node.start_mark, key,
                                      f"key given twice in one mapping (first on line {seen[key].line + 1}): each "
                                      "key is given once (YAML would keep the last one silently)", first=seen[key])
                seen[key] = key_node.start_mark
        return super().construct_mapping(node, deep=deep)


ConfigLoader.add_implicit_resolver("tag:yaml.org,2002:float", EXPONENT_FLOAT, list("-+0123456789."))


def _children(node):
    if isinstance(node, yaml.SequenceNode):
        return node.value
    if isinstance(node, yaml.MappingNode):
        return [child for pair in node.value for child in pair]
    return ()


def _check_expansion(root):
    """Refuse aliases that add more than MAX_ALIAS_EXPANSION values, or that refer to a value holding them.

    Linear in the distinct nodes: an alias is the same node object as its
    anchor, so each node's expanded size is computed once.
    """
    if root is None:
        return
    distinct, stack = set(), [root]
    while stack:
        node = stack.pop()
        if id(node) not in distinct:
            distinct.add(id(node))
            stack.extend(_children(node))
    limit = len(distinct) + MAX_ALIAS_EXPANSION
    sizes, open_ = {}, set()

    def size(node):
        if id(node) in sizes:
            return sizes[id(node)]
        if id(node) in open_:
            raise RefusedYAML(node.start_mark, None,
                              "an alias refers to a value that contains it: a config is a tree, not a cycle")
        open_.add(id(node))
        total = 1
        for child in _children(node):
            total += size(child)
            if total > limit:
                raise RefusedYAML(node.start_mark, None,
                                  f"its aliases expand the file by more than {MAX_ALIAS_EXPANSION} values "
                                  "(an alias bomb?): a config needs a few aliases at most")
        open_.discard(id(node))
        sizes[id(node)] = total
        return total

    size(root)


def parse_value(text):
    """One YAML value (as ``--set key=value`` gives it), read by :class:`ConfigLoader`."""
    return yaml.load(text, Loader=ConfigLoader)


def read_text(path):
    """The text of the UTF-8 file ``path``: other bytes are refused naming the byte offset; ``OSError`` passes."""
    with open(path, "rb") as fh:
        raw = fh.read(MAX_BYTES + 1)
    if len(raw) > MAX_BYTES:
        raise ParameterError(str(path), f"more than {MAX_BYTES} bytes",
                             "too large for a config file (a config is a small UTF-8 text file)")
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as err:
        utf16 = raw[:2] in (b"\xff\xfe", b"\xfe\xff")
        what = "UTF-16 text (save it as UTF-8)" if utf16 else "not UTF-8 text (a binary file, or another encoding?)"
        line = raw.count(b"\n", 0, err.start) + 1
        raise ParameterError(f"{path}, byte {err.start} (line {line})",
                             raw[err.start:err.start + 4], f"{what}: a config file is UTF-8 text") from None


def load_yaml(path, allow_empty=False):
    """The content of the YAML file ``path``, read by :class:`ConfigLoader`.

    A syntax error raises :class:`ParameterError` naming the file, the line
    and the column; so do bytes that are not UTF-8 text (the byte offset),
    a key given twice (both lines) and an alias bomb; an empty (or
    comment-only) file is refused unless ``allow_empty`` (then ``{}``).
    ``OSError`` passes through.
    """
    text = read_text(path)
    try:
        data = yaml.load(text, Loader=ConfigLoader)
    except RefusedYAML as err:
        lines = text.splitlines()
        value = err.value if err.value is not None else lines[err.line - 1].strip()[:60] if err.line else None
        raise ParameterError(f"{path}, line {err.line}", value, err.rule) from None
    except yaml.MarkedYAMLError as err:
        mark = err.problem_mark or err.context_mark
        lines = text.splitlines()
        line = lines[mark.line].strip() if mark is not None and mark.line < len(lines) else ""
        where = f", line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        raise ParameterError(f"{path}{where}", line, f"not valid YAML ({err.problem or err.context})") from None
    except yaml.reader.ReaderError as err:     # a control character: str(err) takes two lines
        line = text.count("\n", 0, err.position) + 1
        raise ParameterError(f"{path}, line {line}", chr(err.character),
                             f"not YAML text: {err.reason} (a binary file?)") from None
    except yaml.YAMLError as err:
        raise ParameterError(str(path), None, f"not valid YAML ({' '.join(str(err).split())})") from None
    except RecursionError:
        raise ParameterError(str(path), None, "nested too deeply: a config is a few levels of mappings") from None
    if data is None:
        if allow_empty:
            return {}
        raise ParameterError(str(path), text.strip()[:80], "the file is empty or has only comments: "
                             "a config must be a mapping of settings")
    return data


def numbers_from_strings(data):
    """``data`` (mappings and lists, changed in place) with every string like ``1e-3`` made a float."""
    items = data.items() if isinstance(data, dict) else enumerate(data) if isinstance(data, list) else ()
    for key, value in list(items):
        if isinstance(value, str) and EXPONENT_FLOAT.match(value):
            data[key] = float(value.replace("_", ""))
        elif isinstance(value, (dict, list)):
            numbers_from_strings(value)
    return data
