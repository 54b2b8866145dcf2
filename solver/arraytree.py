"""A tree of numbers, strings, arrays and listed dataclasses as a file that cannot run code (``.npz``).

A checkpoint is such a tree (:mod:`solver.collapse.checkpoint`).  Pickle
would store it in one call, but loading a pickle runs whatever the file
says, so a file from elsewhere could run a command.  Here the tree's
structure goes to JSON and its arrays to the members of an uncompressed
``npz`` archive, read back with ``allow_pickle=False``: loading a file
can only give numbers, strings and the dataclasses the reader lists.

The JSON form of a node:

* ``None``, ``bool``, ``int``, ``float`` (NaN and infinity as JSON's
  ``NaN`` / ``Infinity``), ``str`` and lists as themselves; a mapping with
  string keys that do not start with ``__`` as itself;
* ``{"__array__": i}`` for a numeric array (member ``a<i>`` of the archive);
* ``{"__scalar__": dtype, "value": v}`` for a numpy number (its type kept);
* ``{"__tuple__": [...]}``, ``{"__items__": [[key, value], ...]}`` for a
  mapping with other keys, ``{"__dataclass__": name, "fields": {...}}``
  for an instance of a listed dataclass.

Floats go through ``repr``, which Python reads back to the same double, so
a tree read back is equal bit for bit to the one written.
"""
from __future__ import annotations

import dataclasses
import json
import zipfile

import numpy as np

#: The member of the archive that holds the tree's JSON.
TREE_MEMBER = "tree"
#: dtype kinds an array may have: booleans, signed and unsigned integers, floats.
NUMERIC_KINDS = "biuf"


class TreeError(ValueError):
    """A file or a tree that is not a tree of this module (the message says what is wrong, in one line)."""


def encode(tree, classes=()):
    """``(json_text, arrays)`` of ``tree``; ``classes``: the dataclasses it may hold. TypeError on anything else."""
    names = {cls.__name__: cls for cls in classes}
    arrays = []

    def node(value):
        if value is None or isinstance(value, (bool, int, float, str)):
            return value
        if isinstance(value, np.ndarray):
            if value.dtype.kind not in NUMERIC_KINDS:
                raise TypeError(f"an array of dtype {value.dtype} cannot be stored (numbers only)")
            arrays.append(value)
            return {"__array__": len(arrays) - 1}
        if isinstance(value, np.generic):
            if value.dtype.kind not in NUMERIC_KINDS:
                raise TypeError(f"a numpy {value.dtype} cannot be stored (numbers only)")
            return {"__scalar__": value.dtype.str, "value": value.item()}
        if isinstance(value, list):
            return [node(v) for v in value]
        if isinstance(value, tuple):
            return {"__tuple__": [node(v) for v in value]}
        if isinstance(value, dict):
            if all(isinstance(k, str) and not k.startswith("__") for k in value):
                return {k: node(v) for k, v in value.items()}
            return {"__items__": [[node(k), node(v)] for k, v in value.items()]}
        if dataclasses.is_dataclass(value) and names.get(type(value).__name__) is type(value):
            return {"__dataclass__": type(value).__name__,
                    "fields": {f.name: node(getattr(value, f.name)) for f in dataclasses.fields(value)}}
        raise TypeError(f"a {type(value).__name__} cannot be stored in an array tree")

    return json.dumps(node(tree)), arrays


def decode(text, arrays, classes=()):
    """The tree of :func:`encode`'s ``(text, arrays)``; :class:`TreeError` names what does not fit."""
    names = {cls.__name__: cls for cls in classes}
    try:
        tree = json.loads(text)
    except ValueError as err:
        raise TreeError(f"its tree is not JSON ({err})") from None

    def node(value):
        if value is None or isinstance(value, (bool, int, float, str)):
            return value
        if isinstance(value, list):
            return [node(v) for v in value]
        if not isinstance(value, dict):
            raise TreeError(f"a node of type {type(value).__name__}")
        tags = [k for k in value if k.startswith("__")]
        if not tags:
            return {k: node(v) for k, v in value.items()}
        tag = tags[0]
        if tag == "__array__" and set(value) == {tag}:
            index = value[tag]
            if not (isinstance(index, int) and not isinstance(index, bool) and 0 <= index < len(arrays)):
                raise TreeError(f"array index {index!r} out of range (the file has {len(arrays)} arrays)")
            return arrays[index]
        if tag == "__scalar__" and set(value) == {tag, "value"}:
            try:
                dtype = np.dtype(value[tag])
            except TypeError:
                raise TreeError(f"scalar dtype {value[tag]!r} is not a dtype") from None
            if dtype.kind not in NUMERIC_KINDS or not isinstance(value["value"], (bool, int, float)):
                raise TreeError(f"scalar {value!r} is not a number")
            return dtype.type(value["value"])
        if tag == "__tuple__" and set(value) == {tag} and isinstance(value[tag], list):
            return tuple(node(v) for v in value[tag])
        if tag == "__items__" and set(value) == {tag} and isinstance(value[tag], list):
            pairs = [node(pair) for pair in value[tag]]
            if not all(isinstance(p, list) and len(p) == 2 for p in pairs):
                raise TreeError("an __items__ node that is not a list of [key, value] pairs")
            try:
                return {k: v for k, v in pairs}
            except TypeError:
                raise TreeError("an __items__ key that cannot be a key") from None
        if tag == "__dataclass__" and set(value) == {tag, "fields"} and isinstance(value["fields"], dict):
            cls = names.get(value[tag])
            if cls is None:
                raise TreeError(f"a dataclass {value[tag]!r} this file may not hold")
            fields = {f.name for f in dataclasses.fields(cls)}
            if set(value["fields"]) != fields:
                raise TreeError(f"{value[tag]} with fields {sorted(value['fields'])}, not {sorted(fields)}")
            return cls(**{k: node(v) for k, v in value["fields"].items()})
        raise TreeError(f"a node tagged {tag!r} of the wrong form")

    return node(tree)


def write(fh, tree, classes=()):
    """Write ``tree`` to the open binary file ``fh`` as an uncompressed npz archive."""
    text, arrays = encode(tree, classes)
    np.savez(fh, **{TREE_MEMBER: np.array(text)}, **{f"a{i}": a for i, a in enumerate(arrays)})


def read(path, classes=()):
    """The tree in the npz archive ``path``; :class:`TreeError` (one line) if it is not one, ``OSError`` passes.

    Members are loaded with ``allow_pickle=False``; a compressed member
    (which :func:`write` never makes, and which could expand a small file
    to gigabytes) is refused before it is read.
    """
    with open(path, "rb") as fh:
        head = fh.read(4)
    if head[:1] == b"\x80":
        raise TreeError("it is a pickle file (an earlier checkpoint format): pickles are never loaded, "
                        "since loading one can run code")
    if head != b"PK\x03\x04":
        raise TreeError("it is not an npz archive")
    try:
        with zipfile.ZipFile(path) as archive:
            members = archive.infolist()
        packed = [m.filename for m in members if m.compress_type != zipfile.ZIP_STORED]
        if packed:
            raise TreeError(f"compressed members {packed[:3]} (this format stores its arrays uncompressed)")
        names = {m.filename[:-len(".npy")] for m in members}
        count = len(names) - 1
        if TREE_MEMBER not in names or names != {TREE_MEMBER, *(f"a{i}" for i in range(count))}:
            raise TreeError(f"members {sorted(names)[:5]}... are not 'tree' and a0..a{count - 1}")
        with np.load(path, allow_pickle=False) as data:
            text = data[TREE_MEMBER]
            if text.dtype.kind != "U" or text.shape != ():
                raise TreeError("its tree member is not a string")
            arrays = [data[f"a{i}"] for i in range(count)]
    except (zipfile.BadZipFile, ValueError, EOFError, KeyError) as err:
        if isinstance(err, TreeError):
            raise
        raise TreeError(f"a damaged npz archive ({type(err).__name__}: {err})") from None
    if any(a.dtype.kind not in NUMERIC_KINDS for a in arrays):
        raise TreeError("an array that is not numeric")
    return decode(str(text), arrays, classes)
