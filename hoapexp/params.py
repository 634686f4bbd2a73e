"""Hyper-parameters declared once per class: a table of constraints and one validator.

A component class (a segmenter, a reducer) lists every ``__init__`` parameter with its constraint in
``params``; :meth:`Component.check_params` checks them in order and raises :class:`ConfigError` naming the
first bad one (the runner prefixes the group: ``alpha`` -> ``segmenter.alpha``). Checks that tie several
parameters together go in :meth:`Component._check_together`. Each constraint also gives values it refuses,
so the contract tests can try a bad value of every parameter.
"""

from __future__ import annotations

import inspect
import math
from collections.abc import Callable, Sequence
from typing import ClassVar

import numpy as np

from hoapexp.errors import ConfigError

#: a value no numeric, flag, choice or list constraint takes
_WORD = "bad!"


class Constraint:
    """What a parameter may hold: ``ok(value)``, the words that say it (``allowed``), refused examples."""

    allowed = ""

    def ok(self, value: object) -> bool:
        raise NotImplementedError

    def refused(self) -> tuple:
        return (_WORD,)


def _is_int(v: object) -> bool:
    return isinstance(v, int | np.integer) and not isinstance(v, bool | np.bool_)


def _is_real(v: object) -> bool:
    return isinstance(v, int | float | np.integer | np.floating) and not isinstance(v, bool | np.bool_) \
        and math.isfinite(float(v))


class Number(Constraint):
    """A finite real number (or an integer), within [low, high] (an end open where asked), or null where
    ``none`` says what null means."""

    def __init__(self, low: float | None = None, high: float | None = None, *, low_open: bool = False,
                 high_open: bool = False, integer: bool = False, none: str | None = None, note: str = ""):
        self.low, self.high, self.low_open, self.high_open = low, high, low_open, high_open
        self.integer, self.none = integer, none
        kind = "an integer" if integer else "a number"
        if low is not None and high is not None:
            rng = f" in {'(' if low_open else '['}{low:g}, {high:g}{')' if high_open else ']'}"
        elif low is not None:
            rng = f" {'>' if low_open else '>='} {low:g}"
        elif high is not None:
            rng = f" {'<' if high_open else '<='} {high:g}"
        else:
            rng = ""
        text = kind + rng + (f" ({note})" if note else "")
        self.allowed = f"null ({none}) or {text}" if none is not None else text

    def ok(self, v: object) -> bool:
        if v is None:
            return self.none is not None
        if not (_is_int(v) if self.integer else _is_real(v)):
            return False
        x = float(v)
        if self.low is not None and (x <= self.low if self.low_open else x < self.low):
            return False
        return not (self.high is not None and (x >= self.high if self.high_open else x > self.high))

    def refused(self) -> tuple:
        out: list = [_WORD]
        if self.low is not None:
            out.append(self.low if self.low_open else self.low - 1)
        if self.high is not None:
            out.append(self.high if self.high_open else self.high + 1)
        if self.integer:
            out.append(1.5 if (self.low is None or self.low < 1.5) and (self.high is None or self.high > 1.5)
                       else float(self.low) + 0.5)
        if self.none is None:
            out.append(None)
        return tuple(out)


class OneOf(Constraint):
    """One of a few words."""

    def __init__(self, *choices: str):
        self.choices = choices
        self.allowed = "one of: " + ", ".join(choices)

    def ok(self, v: object) -> bool:
        return isinstance(v, str) and v in self.choices


class Flag(Constraint):
    """true or false."""

    allowed = "true or false"

    def ok(self, v: object) -> bool:
        return isinstance(v, bool | np.bool_)

    def refused(self) -> tuple:
        return (_WORD, 1)


class Names(Constraint):
    """A list of distinct words from ``choices`` (``required`` among them)."""

    def __init__(self, choices: Sequence[str], required: str | None = None):
        self.choices, self.required = tuple(choices), required
        self.allowed = f"distinct names from [{', '.join(self.choices)}]" + (
            f", {required} among them" if required else "")

    def ok(self, v: object) -> bool:
        if isinstance(v, str) or not isinstance(v, Sequence):
            return False
        names = list(v)
        return bool(names) and all(n in self.choices for n in names) and len(set(names)) == len(names) and \
            (self.required is None or self.required in names)

    def refused(self) -> tuple:
        others = [c for c in self.choices if c != self.required][:1]
        return (_WORD, [_WORD], *([others] if self.required and others else ()))


class Check(Constraint):
    """Any rule: ``test(value)``, in words ``allowed``, with the values it refuses."""

    def __init__(self, test: Callable[[object], bool], allowed: str, refused: tuple = (_WORD,)):
        self.test, self.allowed, self._refused = test, allowed, refused

    def ok(self, v: object) -> bool:
        return bool(self.test(v))

    def refused(self) -> tuple:
        return self._refused


class Component:
    """A configured component: hyper-parameters stored by ``__init__`` and declared in ``params``."""

    #: each ``__init__`` parameter and its constraint
    params: ClassVar[dict[str, Constraint]] = {}

    @classmethod
    def param_names(cls) -> list[str]:
        """The ``__init__`` parameters, in order."""
        sig = inspect.signature(cls.__init__)
        return [n for n, p in sig.parameters.items() if n != "self" and p.kind is not p.VAR_KEYWORD]

    def get_params(self) -> dict:
        """The hyper-parameters as stored (scikit-learn's ``get_params``, without nesting)."""
        return {n: getattr(self, n) for n in self.param_names()}

    def check_params(self) -> None:
        """Raise :class:`ConfigError` for the first parameter its constraint refuses, then run the checks
        that tie parameters together. The runner calls this before any work; ``fit`` calls it too."""
        for name, rule in self.params.items():
            value = getattr(self, name)
            if not rule.ok(value):
                raise ConfigError(name, value, rule.allowed)
        self._check_together()

    def _check_together(self) -> None:
        """Checks of several parameters at once (none by default)."""
