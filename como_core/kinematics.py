"""Forward kinematics over local rotations, and resampling motions in rotation space.

Shared by every format that stores joint rotations (BVH, DeepMimic): resampling rotations and then
running forward kinematics keeps bone lengths exact, which resampling positions would not.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation


def forward_kinematics(parents, local_quat: np.ndarray, local_trans: np.ndarray,
                       tips: list[tuple[int, np.ndarray]] | None = None,
                       world: list | None = None) -> np.ndarray:
    """World joint positions (T, J, 3), or (T, J + len(tips), 3) with ``tips``.

    parents: parent index per joint (parents come before children, -1 for roots).
    local_quat: (T, J, 4) scalar-last unit quaternions, rotation of each joint in its parent's frame.
    local_trans: (T, J, 3) translation of each joint in its parent's frame (the root's is world).
    tips: (joint, offset (3,)) points fixed in a joint's frame (BVH End Sites), appended.
    world: a list that receives each joint's world Rotation (T frames).
    """
    num_frames, num_joints = local_quat.shape[:2]
    world_rot: list[Rotation] = []
    world_pos = np.empty((num_frames, num_joints, 3))
    for j, p in enumerate(parents):
        rot = Rotation.from_quat(local_quat[:, j])
        if p < 0:
            world_rot.append(rot)
            world_pos[:, j] = local_trans[:, j]
        else:
            world_rot.append(world_rot[p] * rot)
            world_pos[:, j] = world_pos[:, p] + world_rot[p].apply(local_trans[:, j])
    if world is not None:
        world.extend(world_rot)
    if tips:
        ends = [world_pos[:, j] + world_rot[j].apply(np.broadcast_to(off, (num_frames, 3)))
                for j, off in tips]
        world_pos = np.concatenate([world_pos, np.stack(ends, axis=1)], axis=1)
    return world_pos


def resample_times(num_frames: int, fps_in: float, fps_out: float) -> np.ndarray:
    """Fractional source frame indices of the output frames, covering the same duration.

    Frame times in files are rounded (0.0333333 s), so a thousandth of a frame counts as whole.
    """
    duration = (num_frames - 1) / fps_in
    n_out = int(np.floor(duration * fps_out + 1e-3)) + 1
    return np.minimum(np.arange(n_out) * (fps_in / fps_out), num_frames - 1)


def resample_local(local_quat: np.ndarray, local_trans: np.ndarray, fps_in: float,
                   fps_out: float) -> tuple[np.ndarray, np.ndarray]:
    """Resample (T, J, 4) quaternions (normalized lerp on the short arc) and (T, J, 3) translations."""
    num_frames = len(local_quat)
    if abs(fps_in - fps_out) < 1e-6 or num_frames < 2:
        return local_quat, local_trans
    pos = resample_times(num_frames, fps_in, fps_out)
    i0 = np.minimum(np.floor(pos).astype(int), num_frames - 2)
    w = (pos - i0)[:, None, None]
    q0, q1 = local_quat[i0], local_quat[i0 + 1]
    q1 = np.where((q0 * q1).sum(-1, keepdims=True) < 0, -q1, q1)
    q = (1 - w) * q0 + w * q1
    q /= np.linalg.norm(q, axis=-1, keepdims=True)
    t = (1 - w) * local_trans[i0] + w * local_trans[i0 + 1]
    return q, t


def bone_lengths(joints: np.ndarray, parents) -> np.ndarray:
    """(J,) median length of each joint's bone to its parent (0 for the root)."""
    parents = np.asarray(parents)
    j = np.asarray(joints, dtype=np.float64)
    lengths = np.zeros(j.shape[1])
    child = np.flatnonzero(parents >= 0)
    lengths[child] = np.median(np.linalg.norm(j[:, child] - j[:, parents[child]], axis=-1), axis=0)
    return lengths


def with_bone_lengths(joints: np.ndarray, parents, lengths: np.ndarray) -> np.ndarray:
    """Joints moved along their bone directions so every bone has the given length.

    Decoded motions stretch bones by a centimetre or two from frame to frame; a rigid skeleton
    (the viewport's, a BVH file's) cannot follow that, so the studio fixes the lengths to the
    source's. Parents come before children in ``parents`` (true for SMPL-22 and KIT-21).
    """
    j = np.asarray(joints, dtype=np.float64)
    out = j.copy()
    for c, p in enumerate(parents):
        if p < 0:
            continue
        d = j[:, c] - j[:, p]                                             # (T, 3)
        n = np.linalg.norm(d, axis=-1, keepdims=True)
        out[:, c] = out[:, p] + d / np.maximum(n, 1e-9) * lengths[c]
    return out.astype(np.float32)
