"""task=segment: recording -> preprocessing -> reducer -> segmenter (and the peers that ``baselines`` names)
-> evaluation -> outputs.

Outputs in the run folder: ``segments.csv`` (``start,end,action,kind,behaviour``: frames, end exclusive, time
order; ``kind`` the action's model, cycle, stroke or still; ``behaviour`` the label the action was matched to,
when the recording is labelled) and ``segments_before_merge.csv`` (the same columns), ``latent.npz``,
``models.npz`` (what regeneration needs to replay an action), ``metrics.json`` and the figures.
"""

from __future__ import annotations

import inspect
import logging
import time
from pathlib import Path

import numpy as np
from omegaconf import DictConfig, OmegaConf

from hoapexp.cache import code_hash, key_of, recording_key, run_log, stage
from hoapexp.components import instantiate_checked, named_under
from hoapexp.data.recording import Recording
from hoapexp.evaluate.metrics import behaviour_margins, evaluate_segmentation, frame_actions, matched_names
from hoapexp.io import save_npz, versions, write_csv, write_json
from hoapexp.reduce.report import joint_space_rmse
from hoapexp.segment.base import Segment, Segmenter, check_segments
from hoapexp.tasks.data import load_recording

log = logging.getLogger("hoapexp")


def _with_runtime_args(target_cls, **runtime) -> dict:
    """The runtime arguments (rate_hz, seed, progress) that this component's class accepts."""
    params = inspect.signature(target_cls).parameters
    return {k: v for k, v in runtime.items() if k in params}


def make_component(group: str, node: DictConfig, **runtime):
    from hydra.utils import get_object

    cls = get_object(node._target_)
    given = set(node.keys())
    extra = {k: v for k, v in _with_runtime_args(cls, **runtime).items() if k not in given}
    return instantiate_checked(group, node, **extra)


def preprocess(cfg: DictConfig, rec: Recording, motion_joints: list[str]):
    """The configured preprocessing, fitted: without channels of its own it takes the robot's motion joints
    when the recording has them all, otherwise every channel (less the excluded ones)."""
    node = cfg.preprocess
    extra = {}
    if node.get("channels") is None and set(motion_joints) <= set(rec.joint_names):
        extra["channels"] = list(motion_joints)
    pre = instantiate_checked("preprocess", node, **extra).fit(rec)
    return pre, pre.transform(rec)


def segments_rows(segments: list[Segment], kinds: list[str] | None = None,
                  names: dict[int, str] | None = None) -> list[tuple]:
    """(start, end, action, kind, behaviour) rows; kind "" where the segmenter has none, behaviour "" where
    the action was matched to no label."""
    names = names or {}
    return [(s.start, s.end, s.action, kinds[s.action] if kinds and s.action < len(kinds) else "",
             names.get(s.action, "")) for s in segments]


def _plain(node) -> dict:
    """A config group as a plain dict, its ``progress`` left out (it changes no result)."""
    d = OmegaConf.to_container(node, resolve=True)
    return {k: v for k, v in d.items() if k != "progress"} if isinstance(d, dict) else d


def run_segment(cfg: DictConfig, out: Path) -> dict:
    """The task: the outputs of the module doc in ``out``; returns the metrics."""
    from hoapexp.data.checks import check_segmentable

    robot = instantiate_checked("robot", cfg.robot)
    rec = load_recording(cfg)
    pre, X = preprocess(cfg, rec, list(robot.motion_joints))
    runtime = {"rate_hz": rec.rate_hz, "seed": int(cfg.seed), "progress": bool(cfg.progress)}
    seg = make_component("segmenter", cfg.segmenter, **runtime)
    check_segmentable(rec, seg.min_samples())  # a recording too short to segment stops here, before any work
    red_key, reducer, Z, t_reduce = _reduce(cfg, rec, pre, X, runtime)
    recon_rms = joint_space_rmse(pre, reducer, X) if pre.invertible else None
    rms = f", joint-space reconstruction RMS {recon_rms:.4f} {pre.unit_}" if recon_rms is not None else ""
    log.info("reducer %s: %d -> %d dims in %.1f s%s", type(reducer).__name__, X.shape[1], Z.shape[1],
             t_reduce, rms)
    seg, t_segment = _segment(cfg, seg, Z, red_key, rec.rate_hz)
    after, before = list(seg.segments_), list(seg.segments_before_merge_)
    log.info("segmenter %s: %d segments before merging, %d after, %d actions, in %.1f s",
             type(seg).__name__, len(before), len(after), len({s.action for s in after}), t_segment)
    metrics: dict = {
        "recording": {"samples": rec.n_samples, "seconds": rec.n_samples * rec.dt, "rate_hz": rec.rate_hz,
                      "channels": pre.channels_, "features": pre.feature_names_, "angle_unit": pre.unit_,
                      "unwrapped": pre.unwrapped_, "dropped_constant": pre.dropped_, "source": rec.source},
        "reducer": {"name": type(reducer).__name__, "dims": int(Z.shape[1]), "joint_rms": recon_rms,
                    "joint_rms_unit": pre.unit_, "seconds": t_reduce},
        "segmenter": {"name": type(seg).__name__, "seconds": t_segment, "n_before_merge": len(before),
                      "n_after_merge": len(after), "n_actions": len({s.action for s in after}),
                      "kinds": list(seg.kinds_), "estimates": seg.estimates_,
                      "transitions": [[int(a), int(b)] for a, b in getattr(seg, "transitions_", [])]},
    }
    peers: dict[str, list[Segment]] = {}
    if rec.labels is not None:
        peers = _evaluate(cfg, metrics, seg, Z, rec, runtime)
    _write(out, metrics, seg, Z, rec, pre, reducer, peers, bool(cfg.figures))
    return metrics


def _reduce(cfg: DictConfig, rec: Recording, pre, X: np.ndarray, runtime: dict):
    """The reducer fitted on X, a stage of the cache (hoapexp.cache): keyed by the recording's content, the
    preprocessing, the reducer's config and the source of the code it runs, so a sweep computes it once.
    Returns (its key, the reducer, the latent Z, seconds)."""
    import torch

    red_key = key_of("reduce", recording_key(rec), _plain(cfg.preprocess), pre.channels_, _plain(cfg.reducer),
                     int(cfg.seed), torch.__version__, np.__version__, code_hash("hoapexp.reduce"))

    def fit_reducer():
        t0 = time.perf_counter()
        red = make_component("reducer", cfg.reducer, **runtime)
        with named_under("reducer"):
            red.fit(X)
        return red, np.asarray(red.transform(X), float), time.perf_counter() - t0

    reducer, Z, t_reduce = stage("reduce", red_key, fit_reducer, cfg.get("cache_dir"))
    return red_key, reducer, Z, t_reduce


def _segment(cfg: DictConfig, seg: Segmenter, Z: np.ndarray, red_key: str, rate_hz: float):
    """The segmenter fitted on Z, a stage of the cache keyed by the reduction, its config and its code;
    (the fitted segmenter, seconds)."""
    def fit_segmenter():
        t0 = time.perf_counter()
        with named_under("segmenter"):
            seg.fit(Z)
        return seg, time.perf_counter() - t0

    seg_key = key_of("segment", red_key, _plain(cfg.segmenter), rate_hz, int(cfg.seed),
                     code_hash("hoapexp.segment"))
    seg, t_segment = stage("segment", seg_key, fit_segmenter, cfg.get("cache_dir"))
    check_segments(list(seg.segments_), len(Z))
    return seg, t_segment


def _evaluate(cfg: DictConfig, metrics: dict, seg: Segmenter, Z: np.ndarray, rec: Recording,
              runtime: dict) -> dict[str, list[Segment]]:
    """The segmentation before and after merging and each peer against the labels, into ``metrics``; the
    table logged; returns each peer's segments."""
    after, before = list(seg.segments_), list(seg.segments_before_merge_)
    ev = {"tolerance_s": float(cfg.tolerance_s), "rate_hz": rec.rate_hz, "windows": rec.windows}
    models = list(seg.actions_)
    metrics["after_merge"] = evaluate_segmentation(after, rec.labels, rec.label_names, Z=Z,
                                                   models=models if all(models) else None, **ev)
    nets_before = list(seg.nets_before_merge_)
    metrics["before_merge"] = evaluate_segmentation(before, rec.labels, rec.label_names, Z=Z,
                                                    models=nets_before if nets_before and all(nets_before)
                                                    else None, **ev)
    D = seg.segment_distances()
    if D is not None:
        metrics["after_merge"]["margins"] = behaviour_margins(D, after, rec.labels)
    metrics["baselines"] = {}
    peers: dict[str, list[Segment]] = {}
    for name in cfg.baselines or []:
        t0 = time.perf_counter()
        b = make_component(f"peers.{name}", cfg.peers[name], **runtime)
        with named_under(f"peers.{name}"):
            b.fit(Z)
        res = evaluate_segmentation(list(b.segments_), rec.labels, rec.label_names, **ev)
        res["seconds"] = time.perf_counter() - t0
        metrics["baselines"][name] = res
        peers[name] = list(b.segments_)
    _log_table(metrics, type(seg).before_merge_note)
    return peers


def _write(out: Path, metrics: dict, seg: Segmenter, Z: np.ndarray, rec: Recording, pre, reducer,
           peers: dict[str, list[Segment]], figures: bool) -> None:
    """segments.csv, segments_before_merge.csv, latent.npz, models.npz, the figures and metrics.json."""
    from hoapexp.models_io import save_models

    after, before = list(seg.segments_), list(seg.segments_before_merge_)
    action_labels = matched_names(metrics["after_merge"]) if "after_merge" in metrics else {}
    header = ["start", "end", "action", "kind", "behaviour"]
    # before merging each segment is its own action: its kind is the model it has then (the curve and the
    # incremental segmenter give every candidate a closed curve), its behaviour the label most of its frames
    # carry (several segments of one behaviour each name it)
    kinds_before = [getattr(net, "kind", "") or "" for net in seg.nets_before_merge_]
    names_before = matched_names(metrics["before_merge"], by="majority") if "before_merge" in metrics else {}
    kinds = list(seg.kinds_)
    write_csv(out / "segments_before_merge.csv", header, segments_rows(before, kinds_before, names_before))
    write_csv(out / "segments.csv", header, segments_rows(after, kinds, action_labels))
    save_npz(out / "latent.npz", t=rec.t, Z=Z, labels=rec.labels if rec.labels is not None else
             np.full(len(Z), -1), label_names=np.asarray(rec.label_names or [], dtype=str),
             action=frame_actions(after, len(Z)), action_before_merge=frame_actions(before, len(Z)))
    save_models(out / "models.npz", pre, reducer, list(seg.actions_), after, joint_names=rec.joint_names,
                rate_hz=rec.rate_hz, action_labels=action_labels)
    if figures:
        _figures(metrics, out, Z, rec, after, action_labels, kinds, before, peers, names_before)
    metrics["versions"] = versions()
    metrics["stages"] = run_log()
    write_json(out / "metrics.json", metrics)


def _figures(metrics: dict, out: Path, Z: np.ndarray, rec: Recording, after: list[Segment],
             action_labels: dict[int, str], kinds: list[str] | None, before: list[Segment],
             peers: dict[str, list[Segment]], names_before: dict[int, str]) -> None:
    from hoapexp.plots.latent import plot_latent_actions
    from hoapexp.plots.timeline import plot_timeline

    others, note = [], ""
    if "before_merge" in metrics:  # with labels: the segments before merging and the peers, named too
        others.append(("before merging", before, names_before))
        others += [(name, segs, matched_names(metrics["baselines"][name])) for name, segs in peers.items()]
        note = ("found and peers: each action in the colour of the behaviour it is matched to one to one; "
                "before merging: each segment in the colour of the label most of its frames carry")
    plot_timeline(after, out / "timeline.png", rec.rate_hz, labels=rec.labels, label_names=rec.label_names,
                  action_names=action_labels, kinds=kinds, windows=rec.windows, others=others, note=note)
    if Z.shape[1] >= 3:
        plot_latent_actions(Z[:, :3], after, out / "latent_actions.png", labels=rec.labels,
                            label_names=rec.label_names, action_names=action_labels)
    if "after_merge" in metrics:
        from hoapexp.plots.tables import plot_segmentation_tables

        plot_segmentation_tables(metrics["after_merge"], out)  # paper 1 Figs 7 and 9
        plot_segmentation_tables(metrics["before_merge"], out, prefix="before_merge_",
                                 names_by="majority")  # Figs 6 and 8


#: what each column of the segmentation table means (printed under it; docs/metrics.md says the same)
TABLE_COLUMNS = {
    "segmenter": "the main segmenter before and after merging redundant segments, then each peer "
                 "(baselines) on the same latent curve",
    "segments": "segments in time order (a behaviour met twice counts twice)",
    "precision": "found cuts within tolerance_s of a labelled cut, over found cuts (matched one to one)",
    "recall": "labelled cuts with a found cut within tolerance_s, over labelled cuts",
    "P (windows)": "precision where a cut inside the annotated transition window counts too",
    "R (windows)": "recall where a cut inside the annotated transition window counts too",
    "cut offset s": "mean over the labelled cuts of the time to the nearest found cut",
    "frame acc": "labelled frames whose action is matched to their behaviour, one action per behaviour "
                 "(Hungarian)",
    "ARI": "adjusted Rand index of the frames' actions against their labels (1: the same partition, 0: "
           "chance)",
    "types": "behaviours with an action of their own (matched to it, more than half its frames theirs, "
             "holding more of them than any other action)",
}


def _log_table(metrics: dict, note: str = "") -> None:
    """The scores of the segmentation and its peers, each column explained under the table; ``note``: what
    the main segmenter's segments before merging are."""
    from tabulate import tabulate

    seg = metrics["segmenter"]["name"]
    results = [(f"{seg} (before merging)", metrics["before_merge"]),
               (f"{seg} (after merging)", metrics["after_merge"]), *metrics.get("baselines", {}).items()]
    win = any(r.get("precision_window") != r.get("precision") for _, r in results)
    rows = []
    for name, res in results:
        row = [name, res.get("n_segments"), res.get("precision"), res.get("recall")]
        row += [res.get("precision_window"), res.get("recall_window")] if win else []
        rows.append(row + [res.get("cut_offset_s"), res.get("frame_accuracy"), res.get("ari"),
                           res.get("types_captured")])
    head = ["segmenter", "segments", "precision", "recall"] + (["P (windows)", "R (windows)"] if win else [])
    head += ["cut offset s", "frame acc", "ARI", "types"]
    tol = metrics["after_merge"].get("tolerance_s")
    keys = "\n".join(f"  {h}: {TABLE_COLUMNS[h]}" for h in head)
    b = metrics["before_merge"]
    before = (f"\n{seg} (before merging): the segments before redundant ones merge, each its own action"
              + (f" ({note})" if note else "") + f"; its nearest cuts lie {_f(b.get('cut_offset_s'))} s from "
              f"the labelled ones on average, against a tolerance of {_f(tol)} s")
    log.info("\n%s\ncolumns (tolerance_s = %s s):\n%s%s", tabulate(rows, headers=head, floatfmt=".2f"),
             _f(tol), keys, before)


def _f(x) -> str:
    return "-" if x is None else f"{x:.2f}" if isinstance(x, float) else str(x)
