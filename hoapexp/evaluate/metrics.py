"""How well a segmentation matches hand labels (paper 1 section 4, Barbic et al.'s cut precision).

Definitions (T frames, labels (T,) with -1 for unlabelled frames, segments tiling [0, T)):

- True cuts: the frames where the label changes (runs of -1 count as runs of their own).
- Cut precision / recall (:func:`cut_scores`): ruptures' ``precision_recall``; a reported cut is correct when
  it lies within ``tolerance_s`` of a true cut (inclusive: ruptures' test is strict, so its margin is
  floor(tolerance_s * rate_hz) + 1 frames), each reported cut counts once. Precision = correct / reported,
  recall = true cuts found / true cuts. With no true cuts, recall is 1 and precision is 1 when nothing is
  reported, else 0; with no reported cut (but true ones) both are 0. ``cut_offset_s``: the mean over the
  true cuts of the time to the nearest reported cut (what a precision of 0 hides: cuts 0.6 s or 5 s off).
- With annotated transition windows (``windows``: (start, cut, end) per labelled cut), ``precision_window``
  and ``recall_window`` count a reported cut as correct also when it falls inside the window of a true
  cut (one-to-one: each true cut takes the nearest unused reported cut inside its window or tolerance).
- ARI: scikit-learn's adjusted Rand index of the actions against the labels (labelled frames).
- Contingency ``counts[a, l]``: frames of action a carrying label l (labelled frames only).
- Majority vote: each action gets the label most of its frames carry.
- Hungarian matching: the one-to-one assignment of actions to labels maximising the matched frames
  (``scipy.optimize.linear_sum_assignment`` on -counts); unmatched actions (more actions than labels) map
  to no label.
- Frame accuracy: the fraction of labelled frames whose action's Hungarian label is their label; the
  majority-vote accuracy likewise with the majority map (a many-to-one map: always >= the Hungarian one).
- A behaviour type l is captured when the action a matched to it one-to-one (i) has more than half of its own
  labelled frames labelled l and (ii) holds more of l's frames than any other action. Both ways it is "its own
  action": not a fragment of l, and not mostly another behaviour.
- Point allocation (Figs 8-9): ``allocation[l, a]`` = counts[a, l] / frames labelled l; rows sum to 1.
- Distance table (Figs 6-7): ``distance[a, l]`` = mean over the latent points z of pattern l of
  ||z - model_a.reconstruct(z)||, for the automatic actions' phase models.
- Margins (:func:`behaviour_margins`): given a distance between the found segments (e.g. the curve
  segmenter's same-behaviour D), the largest between two segments of one behaviour (each segment's majority
  label), the smallest between segments of different behaviours, and their difference (positive: one
  threshold separates them).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import ruptures.metrics
from scipy.optimize import linear_sum_assignment

from hoapexp.errors import DataError
from hoapexp.segment.base import PhaseModel, Segment, bkps


def true_bkps(labels: np.ndarray) -> list[int]:
    """ruptures' breakpoints of the label runs: the frames where the label changes, then T."""
    lab = np.asarray(labels)
    return [int(c) for c in np.flatnonzero(np.diff(lab) != 0) + 1] + [len(lab)]


def frame_actions(segments: Sequence[Segment], n: int) -> np.ndarray:
    """(n,) action id per frame."""
    out = np.full(n, -1, dtype=np.int64)
    for s in segments:
        out[s.start:s.end] = s.action
    return out


def _check(segments: Sequence[Segment], labels: np.ndarray, label_names: Sequence[str]) -> np.ndarray:
    lab = np.asarray(labels, dtype=np.int64)
    if lab.ndim != 1:
        raise DataError("evaluation", f"labels must be (T,), got shape {lab.shape}")
    T = len(lab)
    if not segments or segments[0].start != 0 or segments[-1].end != T or any(
            a.end != b.start or a.start >= a.end for a, b in zip(segments[:-1], segments[1:], strict=True)):
        raise DataError("evaluation", f"the segments do not tile the {T} labelled frames [0, {T})")
    if lab.max(initial=-1) >= len(label_names) or lab.min(initial=-1) < -1:
        raise DataError("evaluation", f"labels outside [-1, {len(label_names) - 1}] for {len(label_names)} "
                        "label names")
    return lab


def cut_scores(segments: Sequence[Segment], labels: np.ndarray, rate_hz: float, tolerance_s: float = 0.5
               ) -> dict:
    """Cut precision, recall and F1 within ``tolerance_s`` (see the module doc), with the cut lists."""
    lab = np.asarray(labels)
    T = len(lab)
    truth = true_bkps(lab)
    mine = bkps(list(segments))
    margin = int(np.floor(tolerance_s * rate_hz + 1e-9)) + 1
    if len(truth) == 1:
        p, r = (1.0 if len(mine) == 1 else 0.0), 1.0
    else:
        p, r = ruptures.metrics.precision_recall(truth, mine, margin=margin)
    f1 = 2 * p * r / (p + r) if p + r > 0 else 0.0
    found = np.asarray(mine[:-1], float)
    offset = float(np.mean([np.min(np.abs(found - c)) for c in truth[:-1]]) / rate_hz) \
        if len(found) and len(truth) > 1 else None
    return {"precision": float(p), "recall": float(r), "f1": float(f1), "margin_frames": margin,
            "cut_offset_s": offset,
            "true_cuts": truth[:-1], "cuts": mine[:-1], "n_true_cuts": len(truth) - 1,
            "n_cuts": len(mine) - 1, "n_samples": T}


def window_scores(cuts: Sequence[int], true_cuts: Sequence[int], windows: Sequence[tuple[int, int, int]],
                  margin: int) -> dict:
    """Cut precision / recall where a cut inside a true cut's annotated window counts (module doc)."""
    spans = []
    for c in true_cuts:
        w = [x for x in windows if x[1] == c]
        lo, hi = (min(w[0][0], c - margin), max(w[0][2], c + margin)) if w else (c - margin, c + margin)
        spans.append((lo, hi))
    used: set[int] = set()
    hit = 0
    for c, (lo, hi) in sorted(zip(true_cuts, spans, strict=True), key=lambda x: x[1][1] - x[1][0]):
        inside = [(abs(m - c), j) for j, m in enumerate(cuts) if j not in used and lo <= m <= hi]
        if inside:
            used.add(min(inside)[1])
            hit += 1
    n, nt = len(cuts), len(true_cuts)
    p = hit / n if n else (1.0 if nt == 0 else 0.0)
    r = hit / nt if nt else 1.0
    return {"precision_window": float(p), "recall_window": float(r),
            "f1_window": float(2 * p * r / (p + r)) if p + r > 0 else 0.0}


def behaviour_margins(D: np.ndarray, segments: Sequence[Segment], labels: np.ndarray) -> dict:
    """Largest same-behaviour and smallest different-behaviour distance among the segments (module doc)."""
    lab = np.asarray(labels)
    major = []
    for s in segments:
        part = lab[s.start:s.end]
        part = part[part >= 0]
        major.append(int(np.bincount(part).argmax()) if len(part) else -1)
    same, diff = [], []
    for i in range(len(segments)):
        for j in range(i + 1, len(segments)):
            if major[i] < 0 or major[j] < 0:
                continue
            (same if major[i] == major[j] else diff).append(float(D[i, j]))
    out = {"max_same": max(same) if same else None, "min_different": min(diff) if diff else None}
    out["margin"] = out["min_different"] - out["max_same"] if same and diff else None
    return out


def contingency(segments: Sequence[Segment], labels: np.ndarray, n_labels: int
                ) -> tuple[np.ndarray, list[int]]:
    """``counts`` (A, L): labelled frames of each action per label, and the action ids (rows) in order."""
    lab = np.asarray(labels, dtype=np.int64)
    act = frame_actions(segments, len(lab))
    ids = sorted({s.action for s in segments})
    row = {a: i for i, a in enumerate(ids)}
    counts = np.zeros((len(ids), n_labels), dtype=np.int64)
    ok = lab >= 0
    np.add.at(counts, (np.array([row[a] for a in act[ok]], dtype=np.int64), lab[ok]), 1)
    return counts, ids


def matching(counts: np.ndarray) -> dict:
    """Majority vote and Hungarian matching of the actions (rows) to labels (columns) of ``counts``."""
    A, L = counts.shape
    majority = [int(np.argmax(c)) if c.sum() > 0 else -1 for c in counts]
    rows, cols = linear_sum_assignment(-counts) if A and L else (np.array([], int), np.array([], int))
    hungarian = [-1] * A
    for r, c in zip(rows, cols, strict=True):
        if counts[r, c] > 0:
            hungarian[int(r)] = int(c)
    total = counts.sum()
    acc_h = sum(counts[a, l] for a, l in enumerate(hungarian) if l >= 0) / total if total else 0.0
    acc_m = sum(counts[a, l] for a, l in enumerate(majority) if l >= 0) / total if total else 0.0
    captured = []
    for l in range(L):
        a = hungarian.index(l) if l in hungarian else -1
        if a < 0:
            continue
        own = counts[a].sum()
        if own and counts[a, l] > own / 2 and counts[a, l] == counts[:, l].max() and \
                np.sum(counts[:, l] == counts[a, l]) == 1:
            captured.append(l)
    return {"majority": majority, "hungarian": hungarian, "frame_accuracy": float(acc_h),
            "frame_accuracy_majority": float(acc_m), "captured": captured}


def allocation_table(counts: np.ndarray) -> np.ndarray:
    """(L, A): fraction of each label's frames allocated to each action (rows sum to 1; 0: no frames)."""
    per_label = counts.sum(axis=0)
    return np.divide(counts.T, per_label[:, None], out=np.zeros(counts.T.shape), where=per_label[:, None] > 0)


def distance_table(models: Sequence[PhaseModel], Z: np.ndarray, labels: np.ndarray, n_labels: int
                   ) -> np.ndarray:
    """(A, L): mean ||z - model_a.reconstruct(z)|| over the latent points of each label (NaN: no points)."""
    Z = np.asarray(Z, float)
    lab = np.asarray(labels)
    if len(Z) != len(lab):
        raise DataError("evaluation", f"Z has {len(Z)} points but labels {len(lab)}")
    out = np.full((len(models), n_labels), np.nan)
    for l in range(n_labels):
        pts = Z[lab == l]
        if len(pts) == 0:
            continue
        for a, m in enumerate(models):
            out[a, l] = float(np.mean(np.linalg.norm(pts - np.asarray(m.reconstruct(pts)), axis=1)))
    return out


def label_model_table(fit_model: Callable[[np.ndarray], PhaseModel], segments: Sequence[Segment],
                      Z: np.ndarray, labels: np.ndarray, n_labels: int) -> np.ndarray:
    """(A, L): a phase model fitted on each labelled pattern, tried on each automatic action's points.

    ``out[a, l]`` = mean over the points z of action a of ||z - m_l.reconstruct(z)|| with m_l =
    ``fit_model(Z[labels == l])``: the distance between the hand-labelled networks and the automatic data.
    """
    Z = np.asarray(Z, float)
    lab = np.asarray(labels)
    act = frame_actions(segments, len(Z))
    ids = sorted({s.action for s in segments})
    out = np.full((len(ids), n_labels), np.nan)
    for l in range(n_labels):
        if not np.any(lab == l):
            continue
        m = fit_model(Z[lab == l])
        for i, a in enumerate(ids):
            pts = Z[act == a]
            out[i, l] = float(np.mean(np.linalg.norm(pts - np.asarray(m.reconstruct(pts)), axis=1)))
    return out


def evaluate_segmentation(segments: Sequence[Segment], labels: np.ndarray, label_names: Sequence[str],
                          rate_hz: float, tolerance_s: float = 0.5, Z: np.ndarray | None = None,
                          models: Sequence[PhaseModel] | None = None,
                          fit_model: Callable[[np.ndarray], PhaseModel] | None = None,
                          windows: Sequence[tuple[int, int, int]] | None = None) -> dict:
    """Everything above as one JSON-serialisable dict (plain floats, ints, lists).

    Keys: precision, recall, f1, precision_window, recall_window, f1_window (without ``windows``: the
    one-to-one match within the tolerance alone), ari, margin_frames, cut_offset_s, true_cuts, cuts,
    n_true_cuts, n_cuts, n_samples, n_segments, n_actions, action_ids (the rows of the tables), label_names,
    counts (A x L), majority and hungarian (label per action row, -1: none), frame_accuracy,
    frame_accuracy_majority, types_captured, n_types, captured (names), allocation (L x A); with Z and models
    (one per action id, indexed by id): distance (A x L); with Z and fit_model: label_model_distance (A x L).
    """
    lab = _check(segments, labels, label_names)
    names = [str(n) for n in label_names]
    L = len(names)
    out = cut_scores(segments, lab, rate_hz, tolerance_s)
    out.update(window_scores(out["cuts"], out["true_cuts"], windows or [], out["margin_frames"]))
    counts, ids = contingency(segments, lab, L)
    m = matching(counts)
    present = [l for l in range(L) if np.any(lab == l)]
    out.update({
        "tolerance_s": float(tolerance_s), "n_segments": len(segments), "n_actions": len(ids),
        "action_ids": [int(a) for a in ids], "label_names": names, "counts": counts.tolist(),
        "majority": m["majority"], "hungarian": m["hungarian"], "frame_accuracy": m["frame_accuracy"],
        "frame_accuracy_majority": m["frame_accuracy_majority"], "types_captured": len(m["captured"]),
        "n_types": len(present), "captured": [names[l] for l in m["captured"]],
        "allocation": allocation_table(counts).tolist(), "ari": _ari(segments, lab),
    })
    if Z is not None and models is not None:
        if len(models) <= max(ids):
            raise DataError("evaluation", f"{len(models)} phase models for action ids up to {max(ids)}")
        out["distance"] = _nan_to_none(distance_table([models[a] for a in ids], Z, lab, L))
    if Z is not None and fit_model is not None:
        out["label_model_distance"] = _nan_to_none(label_model_table(fit_model, segments, Z, lab, L))
    return out


def matched_names(ev: dict, by: str = "hungarian") -> dict[int, str]:
    """Action id -> the behaviour it was matched to, from an evaluation dict: ``by="hungarian"`` the one-to-
    one match (the frame accuracy's), ``by="majority"`` the label most of its frames carry (several actions
    may share one: the segments before merging, each its own action)."""
    pairs = zip(ev["action_ids"], ev[by], strict=True)
    return {int(a): ev["label_names"][h] for a, h in pairs if h is not None and h >= 0}


def _ari(segments: Sequence[Segment], lab: np.ndarray) -> float:
    from sklearn.metrics import adjusted_rand_score

    ok = lab >= 0
    return float(adjusted_rand_score(lab[ok], frame_actions(segments, len(lab))[ok])) if ok.any() else 0.0


def _nan_to_none(a: np.ndarray) -> list:
    return [[None if not np.isfinite(v) else float(v) for v in row] for row in a]
