"""Figures of the regeneration study: gyro traces (paper 2 Fig 10), the visited points on the action's curve
(paper 1 Fig 10) and frames of the walks side by side (paper 1 Fig 11)."""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from hoapexp.errors import HoapexpError  # noqa: E402
from hoapexp.plots import save_figure  # noqa: E402


def _walk(run):
    w = np.asarray(run.extras["walking"], bool)
    return run.recording.t[w], run.recording.gyro[w]


def plot_gyro(base, opt: dict, path: Path) -> Path:
    """Three panels (x, y, z gyro), the baseline and each optimised run, RMS in the legend."""
    fig, axes = plt.subplots(3, 1, figsize=(10, 7), sharex=True)
    runs = [("plain replay", base)] + list(opt.items())
    for name, run in runs:
        t, g = _walk(run)
        for i, ax in enumerate(axes):
            rms = float(np.sqrt(np.mean(g[:, i] ** 2)))
            ax.plot(t, g[:, i], lw=0.8, label=f"{name} ({run.name}) RMS {rms:.3f}")
    for i, ax in enumerate(axes):
        ax.set_ylabel(f"gyro {'xyz'[i]} (rad/s)")
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.005, 1.0), frameon=False)  # beside the data
    axes[-1].set_xlabel("t (s)")
    fig.suptitle("gyro while walking: the plain replay against each optimiser's last walk (paper 2 Fig 10)")
    fig.tight_layout()
    return save_figure(fig, path)


def plot_phase_curve(replay, run, path: Path, title: str = "") -> Path:
    """Where a run went on the action's curve (paper 1 Fig 10): left, the action's latent points, its curve
    and the latent points the run sent, coloured by their phase; right, how many control steps the run
    spent at each phase, against an even advance."""
    th = np.linspace(0, 2 * np.pi, 400)
    c = replay.z_of_theta(th)
    w = np.asarray(run.extras["walking"], bool)
    z = np.asarray(run.extras["z"])[w]
    theta = np.asarray(run.extras["theta"])[w]
    t = np.asarray(getattr(getattr(run, "recording", None), "t", []), float)
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 0.01  # the control step
    fig = plt.figure(figsize=(12, 4.8))
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    d = replay.z_data[:: max(1, len(replay.z_data) // 1500)]
    ax.scatter(*d.T, s=1, c="0.7", label="the action's recorded points")
    ax.plot(*c.T, "k-", lw=1.5, label="its curve (theta from 0 to 2 pi)")
    sc = ax.scatter(*z.T, s=4, c=np.mod(theta, 2 * np.pi), cmap="hsv", vmin=0, vmax=2 * np.pi,
                    label="points the run sent")
    fig.colorbar(sc, ax=ax, shrink=0.7, pad=0.12, label="phase theta of the points sent (rad)")
    ax.set_xlabel("latent z1")
    ax.set_ylabel("latent z2")
    ax.set_zlabel("latent z3")
    ax.legend(fontsize=7, loc="upper left")
    ax.set_title("the action's latent curve and the points the run sent", fontsize=9)
    a2 = fig.add_subplot(1, 2, 2)
    steps = np.diff(theta)
    bins = 60
    a2.hist(np.mod(theta, 2 * np.pi), bins=bins, range=(0, 2 * np.pi), color="C1", alpha=0.8,
            label="control steps at each phase")
    a2.axhline(len(theta) / bins, color="k", ls="--", lw=1, label="the same steps at an even advance")
    a2.set_xlim(0, 2 * np.pi)
    a2.set_xlabel("phase theta mod 2 pi (rad)")
    a2.set_ylabel(f"control steps per {2 * np.pi / bins:.3f} rad bin")
    mean = f"{steps.mean():.4f}" if len(steps) else "-"
    a2.set_title(f"time spent along the cycle: a mean phase step of {mean} rad a {dt * 1e3:.0f} ms step "
                 f"(the replay's {replay.phase_rate * dt:.4f})", fontsize=9)
    a2.legend(fontsize=7)
    fig.suptitle(title or run.name, fontsize=10)
    fig.tight_layout()
    return save_figure(fig, path)


def _frames_here(robot: str, npzs: list[str], names: list[str], path: str, n: int) -> None:
    import mujoco

    from hoapexp.data.recording import Recording
    from hoapexp.robot.loader import load_robot

    r = load_robot(robot)
    m = r.mj_model
    d = mujoco.MjData(m)
    ren = mujoco.Renderer(m, height=240, width=320)
    jid = int(m.body_jntadr[r.base_body_id])
    root = int(m.jnt_qposadr[jid])
    qadr = np.array([r.mj_qpos_adr[j] for j in r.spec.joints])
    fig, axes = plt.subplots(len(npzs), n, figsize=(2.6 * n, 2.2 * len(npzs)), squeeze=False)
    for row, (f, name) in enumerate(zip(npzs, names, strict=True)):
        rec = Recording.load(f)
        idx = np.linspace(0, rec.n_samples - 1, n).astype(int)
        for col, i in enumerate(idx):
            qpos = r.home_qpos()
            qpos[root : root + 3] = rec.base_pos[i]
            qpos[root + 3 : root + 7] = rec.base_quat[i]
            qpos[qadr] = rec.q[i]
            d.qpos[:] = qpos
            mujoco.mj_forward(m, d)
            ren.update_scene(d, camera="track")
            ren.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = False
            ren.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = False
            axes[row, col].imshow(ren.render())
            axes[row, col].set_axis_off()
            axes[row, col].set_title(f"{name} t={rec.t[i]:.1f}s x={rec.base_pos[i, 0]:.2f}", fontsize=7)
    ren.close()
    fig.tight_layout()
    save_figure(fig, path, dpi=100)


def plot_frames(robot: str, base, opt: dict, path: Path, n: int = 4) -> Path:
    """Frames of the baseline and each optimised walk, one row each (paper 1 Fig 11). Rendered offscreen in
    a child process with ``MUJOCO_GL=egl`` (MuJoCo fixes its GL backend at import)."""
    with tempfile.TemporaryDirectory() as tmp:
        files, names = [], []
        for name, run in [("baseline", base)] + list(opt.items()):
            f = Path(tmp) / f"{name}.npz"
            run.recording.save(f)
            files.append(str(f))
            names.append(name)
        env = dict(os.environ, MUJOCO_GL=os.environ.get("MUJOCO_GL", "egl"))
        env.setdefault("PYOPENGL_PLATFORM", env["MUJOCO_GL"])
        cmd = [sys.executable, "-m", "hoapexp.plots.regen", str(path), robot, str(n), *files, "--", *names]
        res = subprocess.run(cmd, env=env, capture_output=True, text=True)
        if res.returncode != 0 or not Path(path).is_file():
            tail = (res.stderr.strip().splitlines() or ["?"])[-1]
            raise HoapexpError(f"frames: offscreen rendering failed ({tail}); set regen.frames=false")
    return Path(path)


if __name__ == "__main__":
    a = sys.argv[1:]
    sep = a.index("--")
    _frames_here(a[1], a[3:sep], a[sep + 1 :], a[0], int(a[2]))
