"""Exceptions of the solver library; messages name the key, the value and the rule broken."""


class ParameterError(ValueError):
    """A parameter value breaks a documented rule."""

    def __init__(self, key, value, rule):
        self.key, self.value, self.rule = key, value, rule
        super().__init__(f"{key} = {value!r}: {rule}")


class ConvergenceError(RuntimeError):
    """The augmented Lagrangian iteration did not meet its tolerance."""

    def __init__(self, message, result=None):
        super().__init__(message)
        self.result = result


class FactorisationError(RuntimeError):
    """The step-1 operator could not be factorised (MUMPS' error code in the message)."""


def require(condition, key, value, rule):
    """Raise :class:`ParameterError` naming ``key``, ``value`` and ``rule`` unless ``condition``."""
    if not condition:
        raise ParameterError(key, value, rule)


def require_positive(key, value):
    require(_is_number(value) and value > 0, key, value, "must be a number > 0")


def require_non_negative(key, value):
    require(_is_number(value) and value >= 0, key, value, "must be a number >= 0")


def _is_number(value):
    import math
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def require_field_types(instance):
    """Every field of a dataclass ``instance`` has the type its annotation names.

    ``float`` accepts a finite int or float (not NaN, infinity or a bool), ``int`` an int but not a
    bool, ``bool`` only true/false, ``str`` a string, ``tuple`` a list or
    tuple of numbers; ``Optional[...]`` also accepts None.  The message
    names the key, the value and the expected type.
    """
    import dataclasses

    for f in dataclasses.fields(instance):
        annotation = f.type if isinstance(f.type, str) else getattr(f.type, "__name__", str(f.type))
        value = getattr(instance, f.name)
        optional = annotation.startswith("Optional[")
        kind = annotation[len("Optional["):-1] if optional else annotation
        if optional and value is None:
            continue
        check, words = _TYPE_CHECKS.get(kind, (None, None))
        if check is not None:
            finite = ", finite (not NaN or infinity)" if kind in ("float", "tuple") else ""
            require(check(value), f.name, value, f"must be {words}" + (" or null" if optional else "") + finite)


_TYPE_CHECKS = {
    "float": (_is_number, "a number"),
    "int": (lambda v: isinstance(v, int) and not isinstance(v, bool), "an integer"),
    "bool": (lambda v: isinstance(v, bool), "true or false"),
    "str": (lambda v: isinstance(v, str), "a string"),
    "tuple": (lambda v: isinstance(v, (list, tuple)) and all(_is_number(t) for t in v), "a list of numbers"),
}
