"""A content-addressed cache of the expensive stages (the simulated session, the reduction, the
segmentation, the regeneration's replay, plain and exploration runs), shared by every run and every sweep
job that points at the same folder.

A stage's key is the hash of its own config, its inputs' keys and the source of the code it runs (the files
of the modules it names: :func:`code_hash`), never a number bumped by hand: a changed line of the gait
generator invalidates the cached sessions, a changed plotting function invalidates nothing. Concurrent jobs
computing the same stage do it once (a file lock; the others wait and read), an entry is written to a
temporary file and renamed into place (never half-written), and an interrupted run starts again from its
last finished stage. Each run records which stages it computed and which it reused (:func:`run_log`,
``metrics.json``'s ``stages``).

The folder: ``cache_dir`` of the config, else ``$HOAPEXP_CACHE``, else ``~/.cache/hoapexp``.
``python -m hoapexp cache list`` shows it, ``python -m hoapexp cache clear`` empties it.
"""

from __future__ import annotations

import fcntl
import hashlib
import importlib.util
import json
import logging
import os
import pickle
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

log = logging.getLogger("hoapexp")

_RUN_LOG: list[dict] = []


def default_cache_dir() -> Path:
    """``$HOAPEXP_CACHE`` or ``~/.cache/hoapexp``."""
    env = os.environ.get("HOAPEXP_CACHE")
    return Path(env) if env else Path.home() / ".cache" / "hoapexp"


def cache_root(cache_dir: str | os.PathLike | None = None) -> Path | None:
    """The cache folder: ``cache_dir``, or the default where it is None; None where it is ``""`` (off)."""
    if cache_dir is not None and str(cache_dir) == "":
        return None
    return Path(cache_dir).expanduser() if cache_dir is not None else default_cache_dir()


def _files(name: str) -> list[Path]:
    spec = importlib.util.find_spec(name)
    if spec is None or spec.origin is None:
        raise ValueError(f"no module {name}")
    origin = Path(spec.origin)
    if spec.submodule_search_locations:  # a package: every module in it
        return sorted(p for loc in spec.submodule_search_locations for p in Path(loc).rglob("*.py"))
    return [origin]


def code_hash(*modules: str) -> str:
    """Hex digest of the source of the named modules (a package: all its modules)."""
    h = hashlib.sha256()
    for name in modules:
        for f in _files(name):
            h.update(f.name.encode())
            h.update(f.read_bytes())
    return h.hexdigest()[:16]


def key_of(*parts: Any) -> str:
    """Hex digest of JSON-able parts (configs, other keys, code hashes)."""
    return hashlib.sha256(json.dumps(parts, sort_keys=True, default=str).encode()).hexdigest()[:20]


def files_key(*paths: str | os.PathLike) -> str:
    """Hex digest of the bytes of files (a segmentation's models.npz, a robot's model files)."""
    h = hashlib.sha256()
    for p in paths:
        h.update(Path(p).name.encode())
        h.update(Path(p).read_bytes())
    return h.hexdigest()[:20]


def recording_key(rec) -> str:
    """Hex digest of a Recording's content (samples, channels, labels, rate): the key of what it feeds."""
    import numpy as np

    h = hashlib.sha256()
    for a in (rec.t, rec.q, rec.labels):
        if a is not None:
            a = np.ascontiguousarray(a)
            h.update(str((a.dtype, a.shape)).encode())
            h.update(a.tobytes())
    h.update(json.dumps([list(rec.joint_names), list(rec.label_names or []), float(rec.rate_hz),
                         getattr(rec, "angle_unit", "rad"), rec.windows or []], default=str).encode())
    return h.hexdigest()[:20]


@contextmanager
def locked(path: Path) -> Iterator[None]:
    """An exclusive lock on ``path`` (a lock file beside the entry) for the duration of the block."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w") as f:
        fcntl.flock(f, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(f, fcntl.LOCK_UN)


def record(stage: str, key: str, status: str, seconds: float) -> None:
    """Note in this run's log that ``stage`` was ``computed`` or ``reused`` (or ``uncached``)."""
    _RUN_LOG.append({"stage": stage, "key": key, "status": status, "seconds": round(float(seconds), 3)})
    log.info("stage %s: %s (%.1f s)%s", stage, status, seconds, f", key {key}" if key else "")


def run_log(reset: bool = False) -> list[dict]:
    """The stages this process recorded since the last reset (a copy)."""
    out = list(_RUN_LOG)
    if reset:
        _RUN_LOG.clear()
    return out


def stage(name: str, key: str, compute: Callable[[], Any], cache_dir: str | os.PathLike | None = None,
          label: str | None = None) -> Any:
    """``compute()``'s value, from the cache when an entry ``name``/``key`` exists, else computed and stored
    (pickled). With the cache off (``cache_dir=""``) it is computed every time. ``label``: the stage's name
    in the run's log (default ``name``), e.g. the run a ``walk_run`` entry holds."""
    t0 = time.perf_counter()
    root = cache_root(cache_dir)
    label = label or name
    if root is None:
        value = compute()
        record(label, key, "uncached", time.perf_counter() - t0)
        return value
    entry = root / "stages" / name / f"{key}.pkl"
    with locked(entry.with_suffix(".lock")):
        if entry.is_file():
            try:
                value = pickle.loads(entry.read_bytes())
                record(label, key, "reused", time.perf_counter() - t0)
                return value
            except Exception as exc:  # noqa: BLE001 - a damaged entry is recomputed, not trusted
                log.warning("ignoring an unreadable cache entry %s: %s", entry, exc)
        value = compute()
        tmp = entry.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_bytes(pickle.dumps(value, protocol=pickle.HIGHEST_PROTOCOL))
        os.replace(tmp, entry)
    record(label, key, "computed", time.perf_counter() - t0)
    return value


def entries(cache_dir: str | os.PathLike | None = None) -> list[tuple[str, Path, int, float]]:
    """(kind, path, bytes, modification time) of every cache entry: sessions and stages."""
    root = cache_root(cache_dir)
    if root is None or not root.is_dir():
        return []
    out = []
    for p in sorted(root.glob("soccer-*.npz")) + sorted((root / "stages").glob("*/*.pkl")):
        st = p.stat()
        kind = "session" if p.name.startswith("soccer-") else p.parent.name
        out.append((kind, p, st.st_size, st.st_mtime))
    return out


def cache_command(args: list[str]) -> int:
    """``hoapexp cache list|clear [DIR]``: show or empty the cache folder."""
    if not args or args[0] not in ("list", "clear") or len(args) > 2:
        print("usage: hoapexp cache list|clear [CACHE_DIR]  (default: $HOAPEXP_CACHE or ~/.cache/hoapexp)")
        return 2
    root = cache_root(args[1] if len(args) == 2 else None)
    found = entries(root)
    if args[0] == "list":
        total = sum(n for _, _, n, _ in found)
        print(f"{root}: {len(found)} entries, {total / 1e6:.1f} MB")
        for kind, p, n, mtime in found:
            when = time.strftime("%Y-%m-%d %H:%M", time.localtime(mtime))
            print(f"  {kind:<10} {n / 1e6:8.2f} MB  {when}  {p.relative_to(root)}")
        return 0
    for _, p, _, _ in found:
        p.unlink(missing_ok=True)
    print(f"{root}: {len(found)} entries removed")
    return 0
