"""ClaSP (the ``claspy`` package, Ermshaus, Schaefer and Leser): a peer segmenter run in its own environment.

claspy pins numpy, scipy and scikit-learn to versions older than the project's, so it cannot share the
project's environment; ``benchmarks/bench_recognition.py --claspy-python PATH`` runs this script with that
environment's Python (PATH: e.g. a venv made with ``python -m venv V && V/bin/pip install claspy==0.2.8``,
which brings numpy 2.2, scipy 1.15 and scikit-learn 1.7).

    PYTHON benchmarks/claspy_peer.py IN.npy STEP

IN.npy: a (T, d) sequence (the benchmark gives the latent, and the z-scored channels); STEP: every STEP-th
sample is given to ClaSP (its cost grows quickly with the length). claspy 0.2.8 segments a multivariate
series as one: a window size per channel (SuSS), the smallest of them kept, and one ClaSP profile from the
nearest neighbours under the channels' (standardised) distances averaged. Prints one JSON line,
``{"cuts": [...], "claspy": VERSION}``, the cuts in samples of IN.npy. Only numpy and claspy are
imported here.
"""

from __future__ import annotations

import json
import sys
import warnings

import numpy as np


def main() -> int:
    from importlib.metadata import version

    from claspy.segmentation import BinaryClaSPSegmentation

    Z = np.load(sys.argv[1])
    step = int(sys.argv[2])
    X = np.ascontiguousarray(Z[::step], dtype=np.float64)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        seg = BinaryClaSPSegmentation(n_segments="learn", n_jobs=1).fit(X)
    cuts = sorted(int(c) * step for c in np.asarray(seg.change_points).reshape(-1))
    print(json.dumps({"cuts": [c for c in cuts if 0 < c < len(Z)], "claspy": version("claspy")}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
