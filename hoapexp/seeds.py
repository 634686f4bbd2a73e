"""Seeds of a run's parts, drawn from the run's seed with numpy's ``SeedSequence``.

Each part (an exploration run, an ensemble's network, one of the re-timed curve's two networks) takes a
child of the run's seed sequence, ``SeedSequence(seed).spawn(...)``'s child at its key, so the parts of one
seed never share a random stream with each other nor with the parts of another seed (``seed + i`` would
give run 1 of seed s the stream of run 0 of seed s + 1).
"""

from __future__ import annotations

import numpy as np


def child_seed(seed: int, *key: int) -> int:
    """The 32-bit seed of part ``key`` (a path of non-negative integers) of a run seeded ``seed``: the state
    of ``SeedSequence(seed, spawn_key=key)``, the child ``spawn`` gives at that key."""
    return int(np.random.SeedSequence(int(seed), spawn_key=tuple(int(k) for k in key)).generate_state(1)[0])
