"""BVH writing onto the source's own rig: its joint names, offsets, channels, rotation orders, fps.

An imported BVH keeps its file and joint mapping (``rig.SourceRig``). Exporting an edited motion
writes that file back with new channel values:

- frames the edit left alone (the canonical joints within half a millimetre of the imported ones
  at both 20 fps samples around the frame) are the source's rows, copied;
- other frames are posed from the source's own pose at that time: each joint's world rotation is
  the source's, turned by the smallest rotation (a swing, or a Kabsch fit where several mapped
  joints hang below it) that points it from where forward kinematics has put it at the edited
  positions of the mapped joints below it. Twist, fingers, props and End Sites ride along with
  their parents; joints above the pelvis keep their channels; the joint carrying the root
  translation moves the pelvis onto its edited path. Targets are the source's full-rate positions
  plus the edit's change (interpolated from 20 fps), so an edit does not flatten what 20 fps
  cannot hold;
- a motion whose length changed (time stretch, inserted steps) is posed on every frame at the
  source's frame rate, each frame from the source frame at the same time (clamped); one that
  only lost the frames after its last whole code step (a decoded grid) keeps the source's there.

Euler angles are written in each joint's own channel order, each triple the one of its two
equivalent solutions nearest the source's values at that frame, unwrapped towards them.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from ..atomic import atomic_path
from ..errors import MotionFormatError
from ..kinematics import forward_kinematics
from ..motion import Motion
from ..posecodes import STEP
from ..skeleton import SMPL22
from .bvh import AXES, BvhFile, dump_bvh, local_transforms
from .bvh_writer import _kabsch, _swing

# A frame whose canonical joints all stay this close to the imported ones is the source's row:
# the editor's foot passes nudge single frames outside an edit by a fraction of a millimetre,
# which is not worth re-posing (and would lose the source's exact rows).
UNTOUCHED_M = 5e-4


def _aims(bvh: BvhFile, targets: set[int]) -> list[list[int]]:
    """Per joint, the target joints it points at: for each child, the child itself when it is a
    target, else the shallowest target in the child's subtree."""
    children: list[list[int]] = [[] for _ in bvh.joints]
    for j, p in enumerate(bvh.parents):
        if p >= 0:
            children[p].append(j)

    def first_target(c: int) -> int | None:
        level = [c]
        while level:
            hit = [j for j in level if j in targets]
            if hit:
                return hit[0]
            level = [k for j in level for k in children[j]]
        return None

    return [[t for t in (first_target(c) for c in children[j]) if t is not None] for j in range(len(bvh.joints))]


def pose_rig(bvh: BvhFile, ref_quat: np.ndarray, ref_trans: np.ndarray, targets: dict[int, np.ndarray],
             pelvis: int) -> tuple[np.ndarray, np.ndarray]:
    """New local rotations (T, J, 4) and translations (T, J, 3) that put the ``targets`` joints
    (joint → (T, 3) file-space positions) where asked, starting from the reference pose."""
    parents = bvh.parents
    num_frames, num_joints = ref_quat.shape[:2]
    world_ref: list[np.ndarray] = []
    pos_ref = forward_kinematics(parents, ref_quat, ref_trans, world=world_ref)
    w_ref = Rotation.from_quat(np.stack(world_ref, axis=1).reshape(-1, 4)).as_matrix().reshape(
        num_frames, num_joints, 3, 3)                                       # (T, J, 3, 3)
    l_ref = Rotation.from_quat(ref_quat.reshape(-1, 4)).as_matrix().reshape(num_frames, num_joints, 3, 3)
    above_pelvis = set()
    j = parents[pelvis]
    while j >= 0:
        above_pelvis.add(j)
        j = parents[j]
    carrier = next((a for a in [pelvis] + sorted(above_pelvis, reverse=True)
                    if any(c[1:].lower() == "position" for c in bvh.joints[a].channels)), None)
    aims = _aims(bvh, set(targets))
    trans = ref_trans.copy()
    if carrier is not None and pelvis in targets:
        shift = targets[pelvis] - pos_ref[:, pelvis]                          # (T, 3) world
        p = parents[carrier]
        local = np.einsum("tji,tj->ti", w_ref[:, p], shift) if p >= 0 else shift
        trans[:, carrier] += local
    w_new = np.empty_like(w_ref)
    l_new = l_ref.copy()
    pos = np.empty_like(pos_ref)
    eye = np.broadcast_to(np.eye(3), (num_frames, 3, 3))
    for j, p in enumerate(parents):
        parent = w_new[:, p] if p >= 0 else eye
        pos[:, j] = (pos[:, p] + np.einsum("tij,tj->ti", parent, trans[:, j])) if p >= 0 else trans[:, j]
        if j in above_pelvis or not aims[j]:
            w_new[:, j] = parent @ l_ref[:, j]
        else:
            src = pos_ref[:, aims[j]] - pos_ref[:, j, None]                   # (T, K, 3)
            dst = np.stack([targets[a] for a in aims[j]], axis=1) - pos[:, j, None]
            turn = _swing(src[:, 0], dst[:, 0]) if len(aims[j]) == 1 else _kabsch(src, dst)
            w_new[:, j] = turn @ w_ref[:, j]
        l_new[:, j] = np.swapaxes(parent, -1, -2) @ w_new[:, j]
    quat = Rotation.from_matrix(l_new.reshape(-1, 3, 3)).as_quat().reshape(num_frames, num_joints, 4)
    return quat, trans


def _euler_near(rot: Rotation, order: str, near: np.ndarray) -> np.ndarray:
    """(T, 3) Euler angles (degrees, intrinsic ``order``) of ``rot``, the solution nearest
    ``near`` (T, 3), unwrapped towards it."""
    with warnings.catch_warnings():            # gimbal lock still gives an exact rotation
        warnings.simplefilter("ignore", UserWarning)
        first = rot.as_euler(order.upper(), degrees=True)
    second = first * (1.0, -1.0, 1.0) + (180.0, 180.0, 180.0)
    dist = lambda e: np.abs((e - near + 180.0) % 360.0 - 180.0).sum(-1)   # noqa: E731
    pick = np.where((dist(second) < dist(first))[:, None], second, first)
    return pick + 360.0 * np.round((near - pick) / 360.0)


def channel_values(bvh: BvhFile, quat: np.ndarray, trans: np.ndarray, near: np.ndarray) -> np.ndarray:
    """(T, C) channel rows for local rotations/translations, angles nearest the rows ``near``."""
    out = near.copy()
    for j, (joint, start) in enumerate(zip(bvh.joints, bvh.channel_starts())):
        rot_cols = [start + k for k, c in enumerate(joint.channels) if c[1:].lower() == "rotation"]
        for k, c in enumerate(joint.channels):
            if c[1:].lower() == "position":
                out[:, start + k] = trans[:, j, AXES[c[0].lower()]]
        if rot_cols:
            out[:, rot_cols] = _euler_near(Rotation.from_quat(quat[:, j]), joint.rotation_order,
                                           near[:, rot_cols])
    return out


def rig_bvh(motion: Motion) -> BvhFile:
    """The source's BvhFile with the motion's (edited) frames, at the source's frame rate."""
    rig = motion.rig
    if rig is None:
        raise MotionFormatError(motion.source or "motion", "no source rig to export onto "
                                "(not imported from a BVH file): export with --rig smpl")
    bvh = rig.bvh
    fps_src, n_src = bvh.fps, len(bvh.motion)
    joints = motion.joints
    if 0 < len(rig.joints) - len(joints) < STEP:
        # a decoded grid ends on its last whole code step: the frames after it were never edited
        joints = np.concatenate([joints, rig.joints[len(joints):]])
        motion = motion.with_(joints=joints)
    edited = rig.to_file(joints)                                              # (T20, 22, 3)
    same_length = motion.num_frames == len(rig.joints)
    n_out = n_src if same_length else int(np.floor((motion.num_frames - 1) / motion.fps * fps_src + 1e-3)) + 1
    u = np.minimum(np.arange(n_out) * motion.fps / fps_src, motion.num_frames - 1)   # 20 fps index
    i0 = np.minimum(np.floor(u).astype(int), max(motion.num_frames - 2, 0))
    i1 = np.minimum(i0 + 1, motion.num_frames - 1)
    w = (u - i0)[:, None, None]
    ref = np.minimum(np.arange(n_out), n_src - 1)                             # source frame per output frame
    mapped = {SMPL22.index(c): j for c, j in rig.mapping.joints.items()}
    if same_length:
        change = edited - rig.to_file(rig.joints)                             # (T20, 22, 3)
        moved = np.abs(change).max(axis=(1, 2)) * rig.scale > UNTOUCHED_M     # (T20,)
        todo = np.flatnonzero(moved[i0] | moved[i1])
        delta = (1 - w) * change[i0] + w * change[i1]                         # (n_out, 22, 3)
    else:
        todo = np.arange(n_out)
    rows = bvh.motion[ref].copy()
    if len(todo):
        quats, trans = local_transforms(BvhFile(bvh.joints, bvh.frame_time, bvh.motion[ref[todo]], bvh.source))
        if same_length:
            src = forward_kinematics(bvh.parents, quats, trans)               # (K, J, 3)
            targets = {j: src[:, j] + delta[todo, c] for c, j in mapped.items()}
        else:
            at = (1 - w[todo]) * edited[i0[todo]] + w[todo] * edited[i1[todo]]
            targets = {j: at[:, c] for c, j in mapped.items()}
        pelvis = rig.mapping.joints["pelvis"]
        q, t = pose_rig(bvh, quats, trans, targets, pelvis)
        rows[todo] = channel_values(bvh, q, t, rows[todo])
    return BvhFile(bvh.joints, bvh.frame_time, rows, bvh.source)


def save_rig_bvh(motion: Motion, path: str | Path) -> None:
    """Write the motion onto its source rig (see the module docstring), atomically."""
    text = dump_bvh(rig_bvh(motion))
    with atomic_path(path) as tmp:
        Path(tmp).write_text(text)
