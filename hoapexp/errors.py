"""User-facing errors: one clear line (which input, what is wrong, what to do), never a deep traceback.

The Hydra entry point catches :class:`HoapexpError` and prints ``error: <message>`` and exits with code 2.
Components raise these for bad data or bad configuration; anything else is a bug and keeps its traceback.
"""

from __future__ import annotations


class HoapexpError(Exception):
    """Base class of errors whose message is meant for the user."""


class ConfigError(HoapexpError, ValueError):
    """A configuration value is wrong. The message names the key, the value and what is allowed."""

    def __init__(self, key: str, value: object, allowed: str):
        self.key, self.value, self.allowed = key, value, allowed
        super().__init__(f"config '{key}' = {value!r} is not allowed: {allowed}")

    def __reduce__(self):  # raised in a worker process (a sweep job, a pool), it reaches the parent whole
        return type(self), (self.key, self.value, self.allowed)


class DataError(HoapexpError, ValueError):
    """Input data is wrong. The message names the file (or source) and the problem."""

    def __init__(self, source: str, problem: str, hint: str = ""):
        self.source, self.problem, self.hint = source, problem, hint
        msg = f"{source}: {problem}"
        if hint:
            msg += f" ({hint})"
        super().__init__(msg)

    def __reduce__(self):
        return type(self), (self.source, self.problem, self.hint)


def is_number(v: object) -> bool:
    """A real number given in a config: an int or a float, not a bool (YAML's true is an int to Python)."""
    return isinstance(v, int | float) and not isinstance(v, bool)


def require(cond: bool, key: str, value: object, allowed: str) -> None:
    """Raise :class:`ConfigError` unless ``cond`` holds."""
    if not cond:
        raise ConfigError(key, value, allowed)


def is_path(v: object) -> bool:
    """A file or folder named in a config: a non-empty string or an ``os.PathLike``."""
    import os

    return (isinstance(v, str) and bool(v.strip())) or isinstance(v, os.PathLike)


def is_names(v: object) -> bool:
    """A list of names in a config (Hydra passes a ListConfig): a sequence of strings, not one string."""
    from collections.abc import Sequence

    return isinstance(v, Sequence) and not isinstance(v, str) and all(isinstance(x, str) for x in v)


def require_number(key: str, value: object, allowed: str, low: float | None = None,
                   high: float | None = None) -> None:
    """Raise :class:`ConfigError` unless ``value`` is a finite real number (not a bool) in [low, high]."""
    import math

    ok = is_number(value) and math.isfinite(value)
    ok = ok and (low is None or value >= low) and (high is None or value <= high)
    require(ok, key, value, allowed)


class ExtraError(HoapexpError):
    """An optional part of the package (an extra of ``pyproject.toml``) is needed and not installed."""

    def __init__(self, what: str, needs: str, extra: str):
        self.what, self.needs, self.extra = what, needs, extra
        super().__init__(f"{what} needs {needs}, which is not installed: pip install \"hoapexp[{extra}]\" "
                         f"(in a clone: pip install -e \".[dev,{extra}]\")")

    def __reduce__(self):
        return type(self), (self.what, self.needs, self.extra)


class InstallError(HoapexpError):
    """The package's own files (configs, robots) are missing: the install is broken."""
