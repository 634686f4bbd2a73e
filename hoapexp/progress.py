"""Progress of long work: a tqdm bar where the output is a terminal, one log line per stage where it is not.

A log file or a pipe would otherwise fill with the bar's redrawn frames (``\\r`` lines). Every component
that shows progress takes ``progress`` (the run's ``progress=true|false``) and draws through
:func:`progress_bar`; :func:`bars_shown` tells code that draws its own bars whether to.
"""

from __future__ import annotations

import logging
import sys
import time
from collections.abc import Iterable

log = logging.getLogger("hoapexp")


def on_terminal(stream=None) -> bool:
    """Whether ``stream`` (default: stderr, where tqdm draws) is a terminal."""
    stream = sys.stderr if stream is None else stream
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):  # closed or replaced by an object without isatty
        return False


def bars_shown(progress: bool) -> bool:
    """Progress bars are drawn: ``progress`` is on and stderr is a terminal."""
    return bool(progress) and on_terminal()


def progress_bar(iterable: Iterable | None = None, *, total: int | None = None, desc: str = "",
                 unit: str = "it", progress: bool = True, **tqdm_args):
    """A tqdm bar on a terminal; elsewhere a :class:`StageLog` with the same calls (iterate, ``update``,
    ``set_postfix``, ``with``) that logs one line when the stage ends; nothing at all without ``progress``."""
    if bars_shown(progress):
        from tqdm import tqdm

        return tqdm(iterable, total=total, desc=desc, unit=unit, **tqdm_args)
    return StageLog(iterable, total=total, desc=desc, unit=unit, enabled=bool(progress))


class StageLog:
    """tqdm's interface without a bar: counts, and logs ``<desc>: <n> <unit> in <s> s[, postfix]`` once, when
    the stage ends (the loop finishes or the ``with`` block exits without an error)."""

    def __init__(self, iterable: Iterable | None = None, total: int | None = None, desc: str = "",
                 unit: str = "it", enabled: bool = True):
        self.iterable, self.total, self.desc, self.unit, self.enabled = iterable, total, desc, unit, enabled
        self.n = 0
        self.postfix = ""
        self.closed = False
        self._t0 = time.perf_counter()

    def __iter__(self):
        for x in self.iterable if self.iterable is not None else ():
            yield x
            self.n += 1
        self.close()

    def __enter__(self) -> StageLog:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is None:
            self.close()
        self.closed = True

    def update(self, n: int = 1) -> None:
        self.n += n

    def set_postfix(self, **values) -> None:
        self.postfix = ", ".join(f"{k}={v}" for k, v in values.items())

    def close(self) -> None:
        if self.closed:
            return
        self.closed = True
        if self.enabled:
            log.info("%s: %d %s in %.1f s%s", self.desc, self.n, self.unit, time.perf_counter() - self._t0,
                     f", {self.postfix}" if self.postfix else "")
