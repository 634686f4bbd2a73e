"""task=data: make (or load) the configured Recording, save it as recording.npz and draw it."""

from __future__ import annotations

import logging
from pathlib import Path

from omegaconf import DictConfig

from hoapexp.components import instantiate_checked
from hoapexp.data.recording import Recording

log = logging.getLogger("hoapexp")


def load_recording(cfg: DictConfig) -> Recording:
    """The configured data source's Recording, validated."""
    source = instantiate_checked("data", cfg.data)
    rec = source.load()
    rec.validate()
    cached = getattr(source, "from_cache_", None)
    log.info("recording: %d samples, %.1f s at %.0f Hz, %d channels%s", rec.n_samples,
             rec.n_samples * rec.dt, rec.rate_hz, rec.q.shape[1], " (from the cache)" if cached else "")
    return rec


def run_data(cfg: DictConfig, out: Path) -> dict:
    rec = load_recording(cfg)
    rec.save(out / "recording.npz")
    figures: list[str] = []
    if cfg.figures:
        from hoapexp.plots.recording import plot_recording

        figures = [str(p) for p in plot_recording(rec, out)]
    if cfg.video:
        from hoapexp.sim.video import render_video

        spec = instantiate_checked("robot", cfg.robot)
        figures.append(str(render_video(spec.name, rec, out / "session.mp4")))
    summary = {
        "samples": rec.n_samples,
        "seconds": rec.n_samples * rec.dt,
        "rate_hz": rec.rate_hz,
        "label_names": rec.label_names,
        "files": ["recording.npz", *[Path(f).name for f in figures]],
    }
    return summary
