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
