"""MP4 of a recording replayed on the robot model (offscreen ``mujoco.Renderer``, imageio/ffmpeg).

MuJoCo picks its OpenGL backend from ``MUJOCO_GL`` once, when it is imported. When that variable is set,
frames are rendered in this process; when it is not (the default, GLFW, needs a display), the rendering
runs in a child process with ``MUJOCO_GL=egl`` and then ``osmesa``, and a clear :class:`HoapexpError` says
so if neither works.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from hoapexp.data.recording import Recording
from hoapexp.errors import DataError, HoapexpError
from hoapexp.robot.registry import get_robot

BACKENDS = ("egl", "osmesa")


def _render_here(
    robot: str,
    rec: Recording,
    path: Path,
    fps: float,
    width: int,
    height: int,
    camera: str,
    shadows: bool = False,
    progress: bool = False,
) -> Path:
    import imageio.v2 as imageio
    import mujoco

    from hoapexp.progress import progress_bar
    from hoapexp.robot.loader import load_robot

    r = load_robot(robot)
    m = r.mj_model
    d = mujoco.MjData(m)
    renderer = mujoco.Renderer(m, height=height, width=width)
    tmp = path.with_name(path.stem + ".part.mp4")
    try:
        jid = int(m.body_jntadr[r.base_body_id])
        root = int(m.jnt_qposadr[jid])
        qadr = np.array([r.mj_qpos_adr[n] for n in r.spec.joints])
        cols = [rec.joint_names.index(n) for n in r.spec.joints]
        frames = np.unique(np.round(np.arange(0, rec.t[-1] + 1e-9, 1.0 / fps) / rec.dt).astype(int))
        frames = frames[frames < rec.n_samples]
        qpos = r.home_qpos()
        path.parent.mkdir(parents=True, exist_ok=True)
        # written under a temporary name and renamed when complete: never a half-written video
        with imageio.get_writer(tmp, fps=fps, codec="libx264", quality=7, macro_block_size=8) as w:
            for i in progress_bar(frames, progress=progress, desc="video", unit="frame", mininterval=2.0):
                qpos[root : root + 3] = rec.base_pos[i]
                qpos[root + 3 : root + 7] = rec.base_quat[i]
                qpos[qadr] = rec.q[i, cols]
                d.qpos[:] = qpos
                mujoco.mj_forward(m, d)
                renderer.update_scene(d, camera=camera)
                # shadows and the floor reflection only when asked for: software OpenGL spends most of a
                # frame's time on them
                renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = shadows
                renderer.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = shadows
                w.append_data(renderer.render())
        os.replace(tmp, path)
    finally:
        renderer.close()
        if tmp.exists():
            tmp.unlink()
    return path


def render_video(
    robot: str,
    recording: Recording,
    path: str | os.PathLike,
    fps: float = 30,
    width: int = 480,
    height: int = 360,
    camera: str = "track",
    shadows: bool = False,
    progress: bool = True,
) -> Path:
    """Write an MP4 of ``recording`` (needs q in canonical joint names, base_pos, base_quat) to ``path``.

    Each frame is rendered offscreen: with ``MUJOCO_GL`` set, in this process; otherwise in a child process
    per OpenGL backend of ``BACKENDS`` until one works.
    """
    rec, path = recording, Path(path)
    if rec.base_pos is None or rec.base_quat is None:
        raise DataError(
            rec.source, "a video needs the base pose (base_pos, base_quat)", "only simulated sessions have it"
        )
    missing = [n for n in get_robot(robot).joints if n not in rec.joint_names]
    if missing:
        raise DataError(rec.source, f"joint channels missing for a video: {', '.join(missing[:5])}")
    if os.environ.get("MUJOCO_GL"):
        try:
            return _render_here(robot, rec, path, fps, width, height, camera, shadows, progress)
        except Exception as e:  # a GL failure deep in MuJoCo: say what to do
            raise HoapexpError(
                f"video: offscreen rendering with MUJOCO_GL={os.environ['MUJOCO_GL']} failed "
                f"({type(e).__name__}: {e}); try MUJOCO_GL=egl or osmesa"
            ) from e
    errors = []
    with tempfile.TemporaryDirectory() as tmp:
        npz = rec.save(Path(tmp) / "rec.npz")
        err = Path(tmp) / "error.txt"
        args = ["--robot", robot, "--fps", str(fps), "--width", str(width), "--height", str(height),
                "--camera", camera, "--error-file", str(err)]
        args += (["--shadows"] if shadows else []) + (["--progress"] if progress else [])
        for backend in BACKENDS:
            env = dict(os.environ, MUJOCO_GL=backend, PYOPENGL_PLATFORM=backend)
            cmd = [sys.executable, "-m", "hoapexp.sim.video", str(npz), str(path), *args]
            # stdout/stderr pass through (progress bar); the child writes its error to err
            out = subprocess.run(cmd, env=env, stdout=subprocess.DEVNULL)
            if out.returncode == 0 and path.is_file():
                return path
            errors.append(f"{backend}: {err.read_text().strip() if err.is_file() else out.returncode}")
    raise HoapexpError(
        "video: no offscreen OpenGL backend works here (" + "; ".join(errors) + "); "
        "install EGL or OSMesa, or run with video=false"
    )


def _main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description="render a recording.npz to MP4 (used by render_video)")
    p.add_argument("npz")
    p.add_argument("out")
    p.add_argument("--robot", default="hoap2")
    p.add_argument("--fps", type=float, default=30)
    p.add_argument("--width", type=int, default=640)
    p.add_argument("--height", type=int, default=480)
    p.add_argument("--camera", default="track")
    p.add_argument("--shadows", action="store_true")
    p.add_argument("--progress", action="store_true")
    p.add_argument("--error-file", default=None)
    a = p.parse_args(argv)
    try:
        _render_here(
            a.robot,
            Recording.load(a.npz),
            Path(a.out),
            a.fps,
            a.width,
            a.height,
            a.camera,
            a.shadows,
            a.progress,
        )
    except Exception as e:  # reported to the parent, which tries the next backend
        if a.error_file:
            Path(a.error_file).write_text(f"{type(e).__name__}: {e}".splitlines()[0])
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(_main())
