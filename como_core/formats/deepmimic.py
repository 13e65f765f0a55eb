"""DeepMimic humanoid clips (pybullet's ``humanoid3d_*.txt`` with ``humanoid.urdf``).

A frame is [duration, root position (3), root quaternion (w first), then per URDF joint in
``FRAME_JOINTS`` order a quaternion (spherical) or one angle (revolute)]. The URDF is drawn at
4× scale (pybullet loads it with globalScaling 0.25); clip positions are in meters. Y is up.
SMPL-22 joints are markers on the URDF's links (``MARKERS``), in unscaled URDF units.
"""

from __future__ import annotations

import json
import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from ..errors import MotionFormatError
from ..kinematics import forward_kinematics, resample_local
from ..limits import MAX_FPS, MAX_JSON_BYTES, MIN_FPS, MiB, check_duration
from ..motion import CANONICAL_FPS, Motion
from ..paths import DEEPMIMIC_URDF
from ..skeleton import SMPL22
from .common import MAX_ABS_VALUE, finish_import

URDF_SCALE = 0.25
FRAME_JOINTS = ("chest", "neck", "right_hip", "right_knee", "right_ankle", "right_shoulder",
                "right_elbow", "left_hip", "left_knee", "left_ankle", "left_shoulder", "left_elbow")

# SMPL-22 joint → (URDF link, offset in that link's frame). The humanoid faces +X, left is -Z.
MARKERS: dict[str, tuple[str, tuple[float, float, float]]] = {
    "pelvis": ("root", (0, 0, 0)),
    "spine1": ("root", (0, 0.44, 0)),
    "spine2": ("chest", (0, 0, 0)),
    "spine3": ("chest", (0, 0.22, 0)),
    "neck": ("neck", (0, 0, 0)),
    "head": ("neck", (0, 0.40, 0)),
    "L_collar": ("chest", (-0.05, 0.85, -0.32)),
    "R_collar": ("chest", (-0.05, 0.85, 0.32)),
    **{f"{s}_{part}": (f"{side}_{link}", (0, 0, 0))
       for s, side in (("L", "left"), ("R", "right"))
       for part, link in (("hip", "hip"), ("knee", "knee"), ("ankle", "ankle"),
                          ("shoulder", "shoulder"), ("elbow", "elbow"), ("wrist", "wrist"))},
    "L_foot": ("left_ankle", (0.50, -0.15, 0)),
    "R_foot": ("right_ankle", (0.50, -0.15, 0)),
}


@dataclass(frozen=True)
class UrdfJoint:
    name: str
    kind: str                   # spherical, revolute, fixed
    parent: str                 # parent link
    child: str                  # child link
    origin: np.ndarray          # (3,) child frame origin in the parent link frame, URDF units
    axis: np.ndarray            # (3,) revolute axis


def _link(joint: ET.Element, tag: str) -> str:
    """The link a URDF joint's <parent> or <child> names (KeyError when it is missing)."""
    element = joint.find(tag)
    if element is None:
        raise KeyError(f"no <{tag}>")
    return element.attrib["link"]


def read_urdf(path: str | Path) -> list[UrdfJoint]:
    """Joints of a URDF, parents before children."""
    try:
        # pybullet's copy ends in a NUL byte, which XML parsers reject.
        root = ET.fromstring(Path(path).read_bytes().rstrip(b"\x00 \t\r\n"))
    except (OSError, ET.ParseError) as exc:
        raise MotionFormatError(path, f"cannot read the URDF ({exc})") from None
    joints = []
    for el in root.iter("joint"):
        try:
            origin = el.find("origin")
            axis = el.find("axis")
            joints.append(UrdfJoint(
                name=el.attrib["name"], kind=el.attrib.get("type", "fixed"),
                parent=_link(el, "parent"), child=_link(el, "child"),
                origin=np.array([float(v) for v in origin.attrib.get("xyz", "0 0 0").split()])
                if origin is not None else np.zeros(3),
                axis=np.array([float(v) for v in axis.attrib["xyz"].split()])
                if axis is not None else np.array([0.0, 0.0, 1.0])))
        except (AttributeError, KeyError, ValueError) as exc:
            raise MotionFormatError(path, f"joint '{el.attrib.get('name', '?')}' is malformed ({exc})") from None
    order: list[UrdfJoint] = []
    placed = {j.parent for j in joints} - {j.child for j in joints}
    while len(order) < len(joints):
        ready = [j for j in joints if j.parent in placed and j not in order]
        if not ready:
            raise MotionFormatError(path, "the URDF's joints do not form a tree")
        order += ready
        placed |= {j.child for j in ready}
    return order


def default_urdf() -> Path:
    return DEEPMIMIC_URDF


def _read_frames(path: Path) -> np.ndarray:
    try:
        with open(path, "rb") as fh:
            size = os.fstat(fh.fileno()).st_size
            if size > MAX_JSON_BYTES:   # json holds several times a file's size as Python objects
                raise MotionFormatError(path, f"the file is {size / MiB:.0f} MiB; DeepMimic clips up to "
                                              f"{MAX_JSON_BYTES // MiB} MiB are read")
            data = json.loads(fh.read())
    except OSError as exc:
        raise MotionFormatError(path, f"cannot read file ({exc.strerror or exc})") from None
    except ValueError as exc:  # JSONDecodeError, UnicodeDecodeError, an int of 4300+ digits
        raise MotionFormatError(path, f"not valid JSON ({exc})", getattr(exc, "lineno", None)) from None
    except RecursionError:
        raise MotionFormatError(path, "not valid JSON (nested too deeply)") from None
    frames = data.get("Frames") if isinstance(data, dict) else None
    if not isinstance(frames, list) or not frames:
        raise MotionFormatError(path, "no 'Frames' list, or it is empty")
    width = 1 + 3 + 4 + 4 * 8 + 1 * 4  # duration, root, 8 spherical and 4 revolute joints
    for i, frame in enumerate(frames):
        if not isinstance(frame, list) or len(frame) != width:
            raise MotionFormatError(path, f"Frames[{i}] must be a list of {width} numbers")
        # np.array(..., float) would take "1.5" and true silently; bool is an int subclass.
        if not all(type(v) in (int, float) for v in frame):
            raise MotionFormatError(path, f"Frames[{i}] holds values that are not numbers")
    try:
        arr = np.array(frames, dtype=np.float64)
    except OverflowError:  # JSON integers have no size limit
        raise MotionFormatError(path, "Frames hold an integer too large for a float") from None
    if not np.isfinite(arr).all():
        raise MotionFormatError(path, f"Frames[{int(np.argwhere(~np.isfinite(arr))[0][0])}] holds NaN or infinity")
    huge = np.abs(arr) > MAX_ABS_VALUE
    if huge.any():
        raise MotionFormatError(path, f"Frames[{int(np.argwhere(huge)[0][0])}] holds an absurdly large value")
    # Bounded like a BVH Frame Time: a huge duration would make resampling allocate without end.
    if not 1 / MAX_FPS <= arr[0, 0] <= 1 / MIN_FPS:
        raise MotionFormatError(path, f"Frames[0] has a frame duration of {arr[0, 0]:g} s "
                                      f"(expected {1 / MAX_FPS:g} to {1 / MIN_FPS:g})")
    problem = check_duration(len(arr), 1.0 / arr[0, 0])
    if problem:
        raise MotionFormatError(path, problem)
    return arr


def load_deepmimic(path: str | Path, urdf: str | Path | None = None,
                   fps: float = CANONICAL_FPS, canonical: bool = True) -> Motion:
    path = Path(path)
    frames = _read_frames(path)
    urdf_joints = read_urdf(urdf or default_urdf())
    by_name = {j.name: j for j in urdf_joints}
    missing = [n for n in FRAME_JOINTS if n not in by_name]
    if missing:
        raise MotionFormatError(urdf or default_urdf(), f"URDF lacks the joints {missing}")

    # Local transforms per URDF joint; the base→root joint carries the root motion.
    num_frames = len(frames)
    links = ["root"] + [j.child for j in urdf_joints if j.child != "root"]
    link_joint = {j.child: j for j in urdf_joints}
    quats = np.tile([0.0, 0.0, 0.0, 1.0], (num_frames, len(links), 1))
    trans = np.zeros((num_frames, len(links), 3))
    trans[:, 0] = frames[:, 1:4] / URDF_SCALE
    quats[:, 0] = frames[:, [5, 6, 7, 4]]       # w-first in the file
    col = 8
    for name in FRAME_JOINTS:
        j = by_name[name]
        k = links.index(j.child)
        if j.kind == "revolute":
            quats[:, k] = Rotation.from_rotvec(frames[:, col, None] * j.axis).as_quat()
            col += 1
        else:
            quats[:, k] = frames[:, [col + 1, col + 2, col + 3, col]]
            col += 4
    for k, link in enumerate(links[1:], 1):
        trans[:, k] = link_joint[link].origin
    norms = np.linalg.norm(quats, axis=-1, keepdims=True)
    if (norms < 1e-6).any():  # normalizing it would give NaN joints
        raise MotionFormatError(path, f"Frames[{int(np.argwhere(norms < 1e-6)[0][0])}] holds a zero quaternion")
    quats /= norms
    source_fps = 1.0 / frames[0, 0]
    quats, trans = resample_local(quats, trans, source_fps, fps)

    # Markers are extra leaf joints hung on their links, so one FK pass places everything.
    parents = [-1] + [links.index(link_joint[link].parent) for link in links[1:]]
    marker_names = list(SMPL22.joints)
    for name in marker_names:
        link, offset = MARKERS[name]
        parents.append(links.index(link))
    n = len(quats)
    quats = np.concatenate([quats, np.tile([0.0, 0.0, 0.0, 1.0], (n, len(marker_names), 1))], axis=1)
    offsets = np.array([MARKERS[name][1] for name in marker_names], dtype=np.float64)
    trans = np.concatenate([trans, np.broadcast_to(offsets, (n, len(marker_names), 3))], axis=1)
    world = forward_kinematics(parents, quats, trans) * URDF_SCALE
    joints = world[:, len(links):]
    provenance = {"format": "deepmimic", "source_fps": round(source_fps, 4),
                  "source_frames": num_frames}
    return finish_import(joints, str(path), "deepmimic", provenance, canonical, fps)
