"""Acclaim ASF/AMC motion capture (the CMU database's format): skeleton (.asf) and motion (.amc) readers.

The ``.asf`` gives each bone's degrees of freedom (``dof rx ry rz``) and the units; the ``.amc`` gives, per
frame, one line ``bone v1 v2 ...`` per moving bone. Channel names are ``<bone>_<dof>`` (``rfemur_rx``) in the
order the bones appear in the first frame of the ``.amc`` (the file order), the root first.

The root's translation (``root_tx, root_ty, root_tz``) is a position, not an angle, and its rotation is the
subject's heading in the room (it wraps around as the subject turns): neither describes the posture, so
:func:`read_amc` returns them apart from the joint angles (see :class:`AmcMotion`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from hoapexp.errors import DataError

#: one ASF length unit in metres for ``length 1``; CMU's ``:units length 0.45`` means 1/0.45 inch per unit
_INCH = 0.0254


@dataclass(frozen=True)
class Skeleton:
    """What an ``.asf`` says about the channels: dofs per bone (root first), units and root order."""

    dofs: dict[str, list[str]]
    length_scale: float
    degrees: bool
    root_order: list[str]
    root_axis: str


@dataclass
class AmcMotion:
    """A parsed ``.amc``.

    Attributes:
        angles: (T, J) joint angles in radians (the root excluded), column j named ``names[j]``.
        names: J channel names ``<bone>_<dof>``.
        root_pos: (T, 3) root translation in metres (x, y, z of the ASF frame: y is up in CMU data).
        root_quat: (T, 4) root orientation (w, x, y, z) from the root's Euler angles in the ASF's axis order.
        root_angles: (T, 3) the root's rx, ry, rz in radians (kept for callers that want them as channels).
    """

    angles: np.ndarray
    names: list[str]
    root_pos: np.ndarray
    root_quat: np.ndarray
    root_angles: np.ndarray


def read_asf(path: str | Path) -> Skeleton:
    """Parse the ``:units``, ``:root`` and ``:bonedata`` sections of an ``.asf`` skeleton."""
    path = Path(path)
    if not path.is_file():
        raise DataError(str(path), "skeleton file not found",
                        "put the .asf next to the .amc (86.asf for 86_01.amc) or pass asf=PATH")
    st: dict = {"dofs": {}, "length": 1.0, "degrees": True, "root_order": [], "root_axis": "XYZ",
                "bone": None}
    section = ""
    for raw in path.read_text(errors="replace").splitlines():
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        if line.startswith(":"):
            section = line.split()[0][1:].lower()
            continue
        words = line.split()
        handler = _ASF_SECTIONS.get(section)
        if handler is not None:
            handler(st, words[0].lower(), words)
    if not st["root_order"] or not st["dofs"]:
        raise DataError(str(path), "not an ASF skeleton (no ':root order' or no ':bonedata')")
    # CMU: lengths are in units of 1/length inches (length 0.45 -> 1 unit = 1/0.45 inch)
    scale = _INCH / st["length"]
    return Skeleton({"root": st["root_order"], **st["dofs"]}, scale, st["degrees"], st["root_order"],
                    st["root_axis"])


def _asf_units(st: dict, key: str, words: list[str]) -> None:
    if key == "length":
        st["length"] = float(words[1])
    elif key == "angle":
        st["degrees"] = words[1].lower().startswith("deg")


def _asf_root(st: dict, key: str, words: list[str]) -> None:
    if key == "order":
        st["root_order"] = [w.lower() for w in words[1:]]
    elif key == "axis":
        st["root_axis"] = words[1].upper()


def _asf_bone(st: dict, key: str, words: list[str]) -> None:
    if key == "begin":
        st["bone"] = None
    elif key == "name":
        st["bone"] = words[1]
        st["dofs"][words[1]] = []
    elif key == "dof" and st["bone"] is not None:
        st["dofs"][st["bone"]] = [w.lower() for w in words[1:]]


#: what a line of each ASF section sets
_ASF_SECTIONS = {"units": _asf_units, "root": _asf_root, "bonedata": _asf_bone}


def find_asf(amc_path: Path) -> Path:
    """The skeleton beside an ``.amc``: same stem, or the stem's prefix before ``_`` (86.asf for 86_01)."""
    for cand in (amc_path.with_suffix(".asf"), amc_path.with_name(amc_path.stem.split("_")[0] + ".asf")):
        if cand.is_file():
            return cand
    raise DataError(str(amc_path), "no skeleton (.asf) found beside the motion file",
                    f"expected {amc_path.with_name(amc_path.stem.split('_')[0] + '.asf')} or pass asf=PATH")


def read_amc(path: str | Path, skeleton: Skeleton) -> AmcMotion:
    """Parse an ``.amc`` against its skeleton; every frame must list the same bones with their dof counts."""
    path = Path(path)
    src = str(path)
    frames = _AmcFrames(src)
    for lineno, raw in enumerate(path.read_text(errors="replace").splitlines(), start=1):
        line = raw.strip()
        if not line or line.startswith("#") or line.startswith(":"):
            continue
        words = line.split()
        if len(words) == 1 and words[0].isdigit():
            frames.start(int(words[0]), lineno)
            continue
        if frames.frame_no is None:
            raise DataError(src, f"line {lineno}: data before the first frame number")
        frames.add(words[0], _bone_values(words, lineno, skeleton, src))
    frames.close()
    if not frames.frames or frames.order is None:
        raise DataError(src, "no frames in the motion file", "an .amc lists a frame number, then bone lines")
    return _motion(np.asarray(frames.frames, float), frames.order, skeleton, src)


class _AmcFrames:
    """The frames of an ``.amc`` as they are read: each must list the bones of the first, in its order."""

    def __init__(self, src: str):
        self.src = src
        self.frames: list[list[float]] = []
        self.order: list[str] | None = None
        self.current: list[str] = []
        self.values: list[float] = []
        self.frame_no: int | None = None
        self.frame_line = 0

    def start(self, frame_no: int, lineno: int) -> None:
        """A frame number at ``lineno``: the frame before it closes."""
        self.close()
        self.frame_no, self.current, self.values, self.frame_line = frame_no, [], [], lineno

    def add(self, bone: str, values: list[float]) -> None:
        self.values.extend(values)
        self.current.append(bone)

    def close(self) -> None:
        if self.frame_no is None:
            return
        if self.order is None:
            self.order = list(self.current)
        elif self.current != self.order:
            missing = [b for b in self.order if b not in self.current]
            extra = [b for b in self.current if b not in self.order]
            what = (f"lacks bone(s) {', '.join(missing)}" if missing else
                    f"has extra bone(s) {', '.join(extra)}" if extra else "lists its bones in another order")
            raise DataError(self.src, f"frame {self.frame_no} (line {self.frame_line}) {what}",
                            "is the file cut short or edited?")
        self.frames.append(self.values.copy())


def _bone_values(words: list[str], lineno: int, skeleton: Skeleton, src: str) -> list[float]:
    """The values of one bone line, checked against the skeleton's dofs of that bone."""
    bone = words[0]
    if bone not in skeleton.dofs:
        raise DataError(src, f"line {lineno}: bone '{bone}' is not in the skeleton")
    n = len(skeleton.dofs[bone])
    if len(words) - 1 != n:
        raise DataError(src, f"line {lineno}: bone '{bone}' has {len(words) - 1} values, the skeleton "
                        f"gives it {n} dofs")
    try:
        return [float(w) for w in words[1:]]
    except ValueError:
        raise DataError(src, f"line {lineno}: a value of bone '{bone}' is not a number") from None


def _motion(data: np.ndarray, order: list[str], skeleton: Skeleton, src: str) -> AmcMotion:
    """The frames' values (T, channels) as joint angles in radians and the root's position and rotation."""
    names = [f"{b}_{d}" for b in order for d in skeleton.dofs[b]]
    to_rad = np.pi / 180.0 if skeleton.degrees else 1.0
    col = {n: i for i, n in enumerate(names)}
    root_t = [col.get(f"root_t{a}") for a in "xyz"]
    root_r = [col.get(f"root_r{a}") for a in "xyz"]
    if None in root_t or None in root_r:
        raise DataError(src, "the root does not have the six dofs tx ty tz rx ry rz")
    root_pos = data[:, root_t] * skeleton.length_scale
    root_angles = data[:, root_r] * to_rad
    # ASF "axis XYZ": rotate about x, then y, then z in the fixed frame (R = Rz Ry Rx)
    seq = skeleton.root_axis.lower()
    root_quat = Rotation.from_euler(seq, root_angles[:, ["xyz".index(a) for a in seq]]).as_quat(
        scalar_first=True)
    keep = [i for i, n in enumerate(names) if not n.startswith("root_")]
    return AmcMotion(angles=data[:, keep] * to_rad, names=[names[i] for i in keep], root_pos=root_pos,
                     root_quat=root_quat, root_angles=root_angles)
