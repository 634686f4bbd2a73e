"""Child seeds: deterministic, distinct across the parts of one seed and across neighbouring seeds."""

from __future__ import annotations

import numpy as np

from hoapexp.seeds import child_seed


def test_child_seeds_are_spawned_children_and_never_shared_by_neighbouring_seeds():
    assert child_seed(3, 0, 2) == child_seed(3, 0, 2)
    spawned = np.random.SeedSequence(3).spawn(4)
    assert [child_seed(3, i) for i in range(4)] == [int(c.generate_state(1)[0]) for c in spawned]
    parts = {(s, k, i): child_seed(s, k, i) for s in range(8) for k in range(3) for i in range(4)}
    assert len(set(parts.values())) == len(parts)  # seed s's run i+1 is not seed s+1's run i
