"""Canonical placement of a motion: floor at y = 0, root at the origin, facing +Z, 20 fps."""

from __future__ import annotations

import numpy as np

from .skeleton import SMPL22, Skeleton


def facing_directions(joints: np.ndarray, skeleton: Skeleton = SMPL22) -> np.ndarray:
    """(T, 3) unit forward vectors on the ground plane, from the hips and shoulders.

    Forward is across × up, where across points from the right side of the body to the left.
    """
    r_hip, l_hip, r_sh, l_sh = skeleton.face_joints
    across = (joints[:, l_hip] - joints[:, r_hip]) + (joints[:, l_sh] - joints[:, r_sh])
    forward = np.stack([-across[:, 2], np.zeros(len(across)), across[:, 0]], axis=-1)
    norm = np.linalg.norm(forward, axis=-1, keepdims=True)
    return forward / np.maximum(norm, 1e-9)


def heading_angles(joints: np.ndarray, skeleton: Skeleton = SMPL22) -> np.ndarray:
    """(T,) yaw in radians of the body's forward direction, measured from +Z towards +X."""
    fwd = facing_directions(joints, skeleton)
    return np.arctan2(fwd[:, 0], fwd[:, 2])


def canonicalize(joints: np.ndarray, skeleton: Skeleton = SMPL22, floor: str = "feet",
                 dtype=np.float32) -> np.ndarray:
    """Put the floor on y = 0, the first root at x = z = 0, and face +Z at frame 0.

    floor="feet": the lowest foot point of the clip (DESIGN §3); floor="all": the lowest joint,
    as HumanML3D measured it before computing its features.
    """
    from scipy.spatial.transform import Rotation  # here: scipy costs `como generate` 0.4 s CPU at start

    out = np.asarray(joints, dtype=np.float64)
    yaw, offset = placement(out, skeleton, floor)
    turn = Rotation.from_rotvec([0.0, -yaw, 0.0])
    out = turn.apply((out - offset).reshape(-1, 3)).reshape(out.shape)
    return out.astype(dtype, copy=False)


def placement(joints: np.ndarray, skeleton: Skeleton = SMPL22, floor: str = "feet") -> tuple[float, np.ndarray]:
    """(yaw, offset) of canonicalize: canonical = R_y(-yaw) (joints - offset), offset (3,) the
    first root's ground point at floor height. Kept by importers that export back (same rig)."""
    out = np.asarray(joints, dtype=np.float64)
    feet = [j for side in skeleton.feet for j in side] if floor == "feet" else slice(None)
    offset = np.array([out[0, 0, 0], out[:, feet, 1].min(), out[0, 0, 2]])
    return float(heading_angles(out[:1] - offset, skeleton)[0]), offset


def uncanonicalize(joints: np.ndarray, yaw: float, offset: np.ndarray) -> np.ndarray:
    """The inverse of canonicalize with this placement: R_y(yaw) joints + offset."""
    from scipy.spatial.transform import Rotation  # as in canonicalize

    turn = Rotation.from_rotvec([0.0, yaw, 0.0])
    j = np.asarray(joints, dtype=np.float64)
    return turn.apply(j.reshape(-1, 3)).reshape(j.shape) + offset


def resample_positions(joints: np.ndarray, fps_in: float, fps_out: float) -> np.ndarray:
    """Linear resampling of joint positions in time (for inputs that carry no rotations)."""
    if abs(fps_in - fps_out) < 1e-6 or len(joints) < 2:
        return joints
    t_in = np.arange(len(joints)) / fps_in
    n_out = max(1, int(np.floor(t_in[-1] * fps_out + 1e-6)) + 1)
    pos = np.arange(n_out) * fps_in / fps_out
    i0 = np.minimum(np.floor(pos).astype(int), len(joints) - 2)
    w = (pos - i0)[:, None, None]
    return ((1 - w) * joints[i0] + w * joints[i0 + 1]).astype(joints.dtype)
