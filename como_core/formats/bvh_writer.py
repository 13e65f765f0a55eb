"""BVH writing: canonical SMPL-22 joints → a BVH file whose forward kinematics gives them back.

The parser's mirror (``bvh.py``): the hierarchy is SMPL-22 with the canonical joint names, so
``load_bvh`` maps it back through the ``smpl`` naming scheme, and Blender's bundled importer loads
it as an armature.

Units: **meters**. Blender works in meters and imports BVH at scale 1.0 by default, so a clip
arrives life-size; and ``guess_units`` reads meters back with the most margin (the next candidate
unit is 10× away, while centimeters sit only 2.54× from inches). Tools that expect centimeters
(Maya, MotionBuilder) take a scale factor on import.

Rotation orders: per joint (``ROTATION_ORDERS``), chosen so that the middle Euler angle, the one
limited to ±90° and where gimbal lock lives, is the one the joint turns least about. Our solved
rotations are swings without twist about the bone's rest direction, so a limb's middle axis is
its own rest axis: ZXY for the arms (bones along ±X), ZYX for the legs, spine and neck (along
±Y), YZX for the ankles (the foot points along +Z) and for pelvis and spine3, where heading (Y)
comes first and sideways lean (Z) sits in the middle. On the shared clips this cuts Euler flips
(a channel stepping more than twice the joint's true turn plus 10° in one frame) from 84-123 with
any single order to none. ``bvh_text(order=...)`` writes one order for every joint, for tools that need
that. Channels are intrinsic (BVH semantics: ``Zrotation Xrotation Yrotation`` is v' = Rz Rx Ry
v), the convention of our parser and of Blender's importer.

Rest pose: T-pose-like (legs down, spine and head up, arms out along ±X, feet forward along +Z),
with each bone's length the clip's mean. The two branching joints (pelvis: hips + spine1;
spine3: neck + collars) take their children's rest offsets from the clip itself: the mean of the
child vectors in a body frame built from the across and up vectors, since no fixed table matches
every body.

Rotations: the root and spine3 fit their rest child offsets to the observed child vectors per
frame (Kabsch, a batched SVD); single-child joints take the minimal (swing) rotation that points
their rest bone at the child; leaves (head, wrists, feet) keep the parent's rotation. Bones are
aimed from the joint's *reconstructed* position, so the error a chain picks up where the clip's
bone lengths vary (decoded or edited motion, noisy captures) does not add up along the chain.
All of it is vectorized over frames; the loops run over the 22 joints.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from ..atomic import atomic_path
from ..errors import MotionFormatError
from ..motion import Motion, check_joints
from ..skeleton import SMPL22
from .common import check_exportable

NUMBER_FORMAT = "%.6g"   # 6 significant digits: ≤ 5 µm under 1 m, ≤ 0.0005° under 100°

# Rest direction of each bone whose parent has one child, keyed by the child joint.
_L, _R, _UP, _DOWN, _FWD = (1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1)
REST_DIRECTIONS = {
    "L_knee": _DOWN, "R_knee": _DOWN, "L_ankle": _DOWN, "R_ankle": _DOWN,
    "L_foot": _FWD, "R_foot": _FWD,
    "spine2": _UP, "spine3": _UP, "head": _UP,
    "L_shoulder": _L, "L_elbow": _L, "L_wrist": _L,
    "R_shoulder": _R, "R_elbow": _R, "R_wrist": _R,
}
# Branching joint → (the two joints whose difference points to the body's left, the up joint).
BODY_FRAMES = {"pelvis": (("L_hip", "R_hip"), "spine1"),
               "spine3": (("L_collar", "R_collar"), "neck")}
# Leaf joint → (End Site direction, its length as a fraction of the leaf's own bone).
END_SITES = {"head": (_UP, 1.0), "L_wrist": (_L, 0.4), "R_wrist": (_R, 0.4),
             "L_foot": (_FWD, 0.4), "R_foot": (_FWD, 0.4)}

# Rotation channel order → the joints that use it; the middle axis is the one the joint turns
# least about (a limb's own rest axis, lean for pelvis and spine3).
_ORDER_GROUPS = {
    "ZXY": ("L_collar", "R_collar", "L_shoulder", "R_shoulder", "L_elbow", "R_elbow",
            "L_wrist", "R_wrist"),
    "ZYX": ("L_hip", "R_hip", "L_knee", "R_knee", "spine1", "spine2", "neck", "head"),
    "YZX": ("pelvis", "spine3", "L_ankle", "R_ankle", "L_foot", "R_foot"),
}
ROTATION_ORDERS = {name: order for order, names in _ORDER_GROUPS.items() for name in names}
assert sorted(ROTATION_ORDERS) == sorted(SMPL22.joints)

_PARENTS = SMPL22.parents
_CHILDREN = [[c for c, p in enumerate(_PARENTS) if p == j] for j in range(SMPL22.num_joints)]


def _depth_first(j: int = 0) -> list[int]:
    return [j] + [k for c in _CHILDREN[j] for k in _depth_first(c)]


FILE_ORDER = _depth_first()   # joints in the order the nested hierarchy lists them (and channels)


# ---------------------------------------------------------------- rest pose


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-12)


def _body_frames(joints: np.ndarray, joint: str) -> np.ndarray:
    """(T, 3, 3) rotations whose columns are the body's left, up and forward axes at ``joint``."""
    (left, right), up_joint = BODY_FRAMES[joint]
    ix = SMPL22.index
    x = _unit(joints[:, ix(left)] - joints[:, ix(right)])
    up = joints[:, ix(up_joint)] - joints[:, ix(joint)]
    z = _unit(np.cross(x, up))
    y = np.cross(z, x)
    return np.stack([x, y, z], axis=-1)


def rest_offsets(joints: np.ndarray) -> np.ndarray:
    """(22, 3) rest offset of every joint from its parent (the root's is zero), in meters."""
    joints = np.asarray(joints, dtype=np.float64)
    offsets = np.zeros((SMPL22.num_joints, 3))
    for name, direction in REST_DIRECTIONS.items():
        c = SMPL22.index(name)
        length = np.linalg.norm(joints[:, c] - joints[:, _PARENTS[c]], axis=-1).mean()
        offsets[c] = length * np.asarray(direction, dtype=np.float64)
    for name in BODY_FRAMES:
        j = SMPL22.index(name)
        frames = _body_frames(joints, name)                               # (T, 3, 3)
        for c in _CHILDREN[j]:
            vec = joints[:, c] - joints[:, j]                             # (T, 3) world
            local = np.einsum("tij,ti->tj", frames, vec).mean(axis=0)     # mean in the body frame
            offsets[c] = _unit(local) * np.linalg.norm(vec, axis=-1).mean()
    return offsets


# ---------------------------------------------------------------- rotations


def _swing(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """(T, 3, 3) minimal rotations turning direction u (3,) onto directions v (T, 3)."""
    u, v = np.broadcast_arrays(_unit(u), _unit(v))
    axis = np.cross(u, v)
    sin, cos = np.linalg.norm(axis, axis=-1), (u * v).sum(-1)
    # Opposite directions: any axis perpendicular to u will do.
    other = np.where(np.abs(u[:, :1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
    fallback = _unit(np.cross(u, other))
    axis = np.where((sin < 1e-9)[:, None], fallback, axis / np.maximum(sin, 1e-12)[:, None])
    return Rotation.from_rotvec(axis * np.arctan2(sin, cos)[:, None]).as_matrix()


def _kabsch(rest: np.ndarray, observed: np.ndarray) -> np.ndarray:
    """(T, 3, 3) rotations that best map rest vectors (K, 3) onto observed vectors (T, K, 3)."""
    h = np.einsum("kd,tke->tde", rest, observed)                         # (T, 3, 3)
    u, _, vt = np.linalg.svd(h)
    v, ut = vt.transpose(0, 2, 1), u.transpose(0, 2, 1)
    fix = np.ones((len(h), 3))
    fix[:, 2] = np.where(np.linalg.det(v @ ut) < 0, -1.0, 1.0)       # a rotation, not a reflection
    return v @ (fix[:, :, None] * ut)


def solve_rotations(joints: np.ndarray, offsets: np.ndarray) -> np.ndarray:
    """(T, 22, 4) local rotations, scalar-last, so that FK of ``offsets`` follows ``joints``."""
    joints = np.asarray(joints, dtype=np.float64)
    num_frames, num_joints = len(joints), SMPL22.num_joints
    local = np.tile(np.eye(3), (num_frames, num_joints, 1, 1))        # (T, J, 3, 3)
    world = np.empty_like(local)
    recon = np.empty_like(joints)                  # FK positions, filled parent before child
    recon[:, 0] = joints[:, 0]
    no_parent = np.broadcast_to(np.eye(3), (num_frames, 3, 3))
    for j, p in enumerate(_PARENTS):               # leaves keep the identity: End Sites follow
        parent = world[:, p] if p >= 0 else no_parent                    # (T, 3, 3)
        kids = _CHILDREN[j]
        # Observed child bones in the parent's frame, aimed from where FK put this joint.
        if len(kids) == 1:
            seen = np.einsum("tji,tj->ti", parent, joints[:, kids[0]] - recon[:, j])
            local[:, j] = _swing(offsets[kids[0]], seen)
        elif kids:
            seen = np.einsum("tji,tkj->tki", parent, joints[:, kids] - recon[:, j, None])
            local[:, j] = _kabsch(offsets[kids], seen)
        world[:, j] = parent @ local[:, j]
        for c in kids:
            recon[:, c] = recon[:, j] + world[:, j] @ offsets[c]
    return Rotation.from_matrix(local.reshape(-1, 3, 3)).as_quat().reshape(num_frames, num_joints, 4)


def euler_channels(local_quat: np.ndarray, orders: list[str]) -> np.ndarray:
    """(T, J, 3) Euler angles in degrees, in each joint's channel order, continuous across frames.

    Every rotation has two Euler triples, (a, b, c) and (a + 180, 180 - b, c + 180); per frame the
    one nearer the previous frame's is kept (a parity scan, so no loop over frames), then each
    channel is unwrapped so that no value jumps by 360.
    """
    num_frames, num_joints = local_quat.shape[:2]
    first = np.empty((num_frames, num_joints, 3))
    for order in set(orders):
        cols = [j for j, o in enumerate(orders) if o == order]
        order = order.upper()                      # upper case: intrinsic, as BVH means it
        with warnings.catch_warnings():            # gimbal lock still gives an exact rotation
            warnings.simplefilter("ignore", UserWarning)
            euler = Rotation.from_quat(local_quat[:, cols].reshape(-1, 4)).as_euler(order, degrees=True)
        first[:, cols] = euler.reshape(num_frames, len(cols), 3)
    second = first * (1.0, -1.0, 1.0) + (180.0, 180.0, 180.0)
    pair = np.stack([first, second])                                    # (2, T, J, 3)
    if num_frames > 1:
        # Frame t swaps the two solutions when frame t-1's first triple is nearer its second one.
        swap = _angle_distance(first[:-1], second[1:]) < _angle_distance(first[:-1], first[1:])
        pick = np.concatenate([np.zeros((1, num_joints), int), np.cumsum(swap, axis=0) % 2])
        # Keep the middle angle within ±90 on most frames: flip the whole track where it is not.
        pick ^= (pick.mean(axis=0) > 0.5)[None]
        angles = np.take_along_axis(pair, pick[None, :, :, None], axis=0)[0]
    else:
        angles = first
    return np.unwrap(angles, period=360.0, axis=0)


def _angle_distance(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Summed per-axis distance of Euler triples (..., 3) in degrees, modulo 360."""
    return np.abs((a - b + 180.0) % 360.0 - 180.0).sum(axis=-1)


# ---------------------------------------------------------------- text


def _hierarchy(offsets: np.ndarray, orders: list[str]) -> list[str]:
    fmt = lambda v: " ".join(NUMBER_FORMAT % x for x in _clean(v))   # noqa: E731
    lines = ["HIERARCHY"]

    def emit(j: int, depth: int) -> None:
        pad = "  " * depth
        name = SMPL22.joints[j]
        rot_channels = " ".join(f"{axis}rotation" for axis in orders[j].upper())
        if j == 0:
            lines.append(f"ROOT {name}")
            channels = f"CHANNELS 6 Xposition Yposition Zposition {rot_channels}"
        else:
            lines.append(f"{pad}JOINT {name}")
            channels = f"CHANNELS 3 {rot_channels}"
        lines.extend([f"{pad}{{", f"{pad}  OFFSET {fmt(offsets[j])}", f"{pad}  {channels}"])
        for c in _CHILDREN[j]:
            emit(c, depth + 1)
        if not _CHILDREN[j]:
            direction, fraction = END_SITES[name]
            end = np.asarray(direction) * fraction * np.linalg.norm(offsets[j])
            lines.extend([f"{pad}  End Site", f"{pad}  {{", f"{pad}    OFFSET {fmt(end)}", f"{pad}  }}"])
        lines.append(f"{pad}}}")

    emit(0, 0)
    return lines


def _clean(values: np.ndarray) -> np.ndarray:
    """Round float noise to exact zeros so that files read '0', not '-1.2e-17'."""
    values = np.asarray(values, dtype=np.float64)
    return np.where(np.abs(values) < 5e-7, 0.0, values)


def bvh_text(joints: np.ndarray, fps: float, order: str | None = None) -> str:
    """BVH text for SMPL-22 joints (T, 22, 3) in meters at ``fps``.

    ``order`` (e.g. "ZXY") writes that rotation order for every joint instead of ``ROTATION_ORDERS``.
    """
    joints = check_joints(joints, "joints", SMPL22.num_joints).astype(np.float64)
    if not (np.isfinite(fps) and fps > 0):
        raise ValueError(f"fps must be positive, got {fps}")
    orders = [order.upper() if order else ROTATION_ORDERS[name] for name in SMPL22.joints]
    if any(sorted(o) != ["X", "Y", "Z"] for o in orders):
        raise ValueError(f"a rotation order names each of X, Y, Z once, got {order!r}")
    offsets = rest_offsets(joints)
    angles = euler_channels(solve_rotations(joints, offsets), orders)   # (T, 22, 3)
    angles = angles[:, FILE_ORDER].reshape(len(joints), -1)
    values = _clean(np.concatenate([joints[:, 0], angles], axis=1))
    row = " ".join([NUMBER_FORMAT] * values.shape[1]) + "\n"
    lines = _hierarchy(offsets, orders)
    lines += ["MOTION", f"Frames: {len(values)}", f"Frame Time: {1.0 / fps:.9g}"]
    return "\n".join(lines) + "\n" + (row * len(values)) % tuple(values.ravel().tolist())


def save_bvh(motion: Motion, path: str | Path) -> None:
    """Write a canonical SMPL-22 motion as BVH (meters, Y up), atomically."""
    if motion.skeleton.name != SMPL22.name:
        raise MotionFormatError(path, f"BVH export needs the SMPL-22 skeleton, not {motion.skeleton.name}")
    check_exportable(motion, str(path))
    text = bvh_text(motion.joints, motion.fps)
    with atomic_path(path) as tmp:
        Path(tmp).write_text(text)
