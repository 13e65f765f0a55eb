"""Forward kinematics over local rotations, and resampling motions in rotation space.

Shared by every format that stores joint rotations (BVH, DeepMimic): resampling rotations and then
running forward kinematics keeps bone lengths exact, which resampling positions would not.
"""

from __future__ import annotations

import numpy as np


def forward_kinematics(parents, local_quat: np.ndarray, local_trans: np.ndarray,
                       tips: list[tuple[int, np.ndarray]] | None = None,
                       world: list | None = None) -> np.ndarray:
    """World joint positions (T, J, 3), or (T, J + len(tips), 3) with ``tips``.

    parents: parent index per joint (parents come before children, -1 for roots).
    local_quat: (T, J, 4) scalar-last unit quaternions, rotation of each joint in its parent's frame.
    local_trans: (T, J, 3) translation of each joint in its parent's frame (the root's is world).
    tips: (joint, offset (3,)) points fixed in a joint's frame (BVH End Sites), appended.
    world: a list that receives each joint's (T, 4) world rotation quaternion.
    """
    num_frames, num_joints = local_quat.shape[:2]
    world_rot = np.empty((num_frames, num_joints, 4))
    world_pos = np.empty((num_frames, num_joints, 3))
    # one pass per depth in the tree, all its joints at once: a rig with fingers has ~80 joints
    # but ~10 levels, and numpy's per-call cost dominates arrays this small
    for level in _levels(parents):
        p = np.asarray([parents[j] for j in level])
        if p[0] < 0:                                  # the roots (depth 0)
            world_rot[:, level] = local_quat[:, level]
            world_pos[:, level] = local_trans[:, level]
            continue
        parent_rot = world_rot[:, p]
        world_rot[:, level] = _qmul_xyzw(parent_rot, local_quat[:, level])
        world_pos[:, level] = world_pos[:, p] + quat_apply(parent_rot, local_trans[:, level])
    if world is not None:
        world.extend(world_rot[:, j] for j in range(num_joints))
    if tips:
        joints = [j for j, _ in tips]
        offsets = np.broadcast_to(np.array([off for _, off in tips], dtype=np.float64), (num_frames, len(tips), 3))
        ends = world_pos[:, joints] + quat_apply(world_rot[:, joints], offsets)
        world_pos = np.concatenate([world_pos, ends], axis=1)
    return world_pos


def _levels(parents) -> list[list[int]]:
    """Joint indices grouped by depth (roots first); parents come before their children."""
    depth: list[int] = []
    for p in parents:
        depth.append(depth[p] + 1 if p >= 0 else 0)
    levels: list[list[int]] = [[] for _ in range(max(depth, default=-1) + 1)]
    for j, d in enumerate(depth):
        levels[d].append(j)
    return levels


def quat_apply(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotate vectors v (..., 3) by unit scalar-last quaternions q (..., 4)."""
    x, y, z, w = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    vx, vy, vz = v[..., 0], v[..., 1], v[..., 2]
    tx, ty, tz = 2.0 * (y * vz - z * vy), 2.0 * (z * vx - x * vz), 2.0 * (x * vy - y * vx)   # 2 u × v
    return np.stack([vx + w * tx + y * tz - z * ty,
                     vy + w * ty + z * tx - x * tz,
                     vz + w * tz + x * ty - y * tx], axis=-1)


def euler_to_quat(order: str, degrees: np.ndarray) -> np.ndarray:
    """(..., 3) intrinsic Euler angles in ``order`` (e.g. "ZXY": R = Rz Rx Ry) → (..., 4)
    scalar-last quaternions; scipy's from_euler, several times faster on long clips."""
    half = np.radians(np.asarray(degrees, dtype=np.float64)) / 2.0
    out = np.zeros(half.shape[:-1] + (4,))
    out[..., 3] = 1.0
    for k, axis in enumerate(order.upper()):          # intrinsic: multiply on the right
        q = np.zeros_like(out)
        q[..., "XYZ".index(axis)] = np.sin(half[..., k])
        q[..., 3] = np.cos(half[..., k])
        out = _qmul_xyzw(out, q)
    return out


def _qmul_xyzw(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ax, ay, az, aw = np.moveaxis(a, -1, 0)
    bx, by, bz, bw = np.moveaxis(b, -1, 0)
    return np.stack([aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw,
                     aw * bw - ax * bx - ay * by - az * bz], axis=-1)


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
    i0, w = resample_pairs(num_frames, fps_in, fps_out)
    return blend_local(local_quat, local_trans, i0, i0 + 1, w)


def resample_pairs(num_frames: int, fps_in: float, fps_out: float) -> tuple[np.ndarray, np.ndarray]:
    """For each output frame, the source frame before it and the weight of the one after."""
    pos = resample_times(num_frames, fps_in, fps_out)
    i0 = np.minimum(np.floor(pos).astype(int), num_frames - 2)
    return i0, pos - i0


def blend_local(local_quat: np.ndarray, local_trans: np.ndarray, a: np.ndarray, b: np.ndarray,
                w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Frames a and b blended by w (N,): normalized lerp on the short arc, linear translations."""
    w = w[:, None, None]
    q0, q1 = local_quat[a], local_quat[b]
    q1 = np.where((q0 * q1).sum(-1, keepdims=True) < 0, -q1, q1)
    q = (1 - w) * q0 + w * q1
    q /= np.linalg.norm(q, axis=-1, keepdims=True)
    t = (1 - w) * local_trans[a] + w * local_trans[b]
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
