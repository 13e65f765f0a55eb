"""Rigs made here: BVH files with other names, topologies, rotation orders and frame rates, written
from canonical SMPL-22 joints so that what an importer gets back can be checked.

A rig is a list of joints ``(name, parent name, point)``; a point is an SMPL joint name, a blend
``("lerp", a, b, t)`` (a + t (b - a)), or a rigid extension ``("beyond", a, b, t)`` (b + t (b - a):
fingers past the wrist, toe tips, a prop). The file's rest pose is frame 0 (identity rotations);
every frame's rotations are solved so that forward kinematics lands each joint on its point.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from como_core.formats.bvh import BvhFile, BvhJoint, dump_bvh
from como_core.formats.bvh_rig_writer import pose_rig
from como_core.formats.bvh_writer import euler_channels
from como_core.skeleton import SMPL22


def _point(joints: np.ndarray, spec) -> np.ndarray:
    if isinstance(spec, str):
        return joints[:, SMPL22.index(spec)]
    kind, a, b, t = spec
    pa, pb = joints[:, SMPL22.index(a)], joints[:, SMPL22.index(b)]
    return pa + t * (pb - pa) if kind == "lerp" else pb + t * (pb - pa)


def rig_file(joints: np.ndarray, rig: list[tuple], fps: float = 20.0, order: str = "ZXY",
             units: float = 100.0, end_sites: bool = True) -> BvhFile:
    """A BvhFile of this rig following ``joints`` (T, 22, 3) metres at 20 fps, resampled to
    ``fps`` (positions, linearly), in ``units`` per metre."""
    t = np.arange(int(np.floor((len(joints) - 1) / 20.0 * fps + 1e-6)) + 1) * 20.0 / fps
    i0 = np.minimum(np.floor(t).astype(int), len(joints) - 2)
    w = (t - i0)[:, None, None]
    joints = ((1 - w) * joints[i0] + w * joints[i0 + 1]) * units
    names = [r[0] for r in rig]
    parents = [names.index(r[1]) if r[1] else -1 for r in rig]
    pos = np.stack([_point(joints, r[2]) for r in rig], axis=1)               # (T, J, 3)
    children = {j for j in parents if j >= 0}
    offsets = [pos[0, j] - (pos[0, p] if p >= 0 else 0) for j, p in enumerate(parents)]
    bvh_joints = tuple(
        BvhJoint(name, p, np.asarray(offsets[j]),
                 (("Xposition", "Yposition", "Zposition") if p < 0 else ()) + tuple(f"{a}rotation" for a in order),
                 (np.array([0.0, 2.0, 0.0]) if end_sites and j not in children else None), j + 1)
        for j, (name, p) in enumerate(zip(names, parents)))
    n = len(pos)
    rest_q = np.tile([0.0, 0.0, 0.0, 1.0], (n, len(rig), 1))
    rest_t = np.broadcast_to(np.array(offsets), (n, len(rig), 3)).copy()
    skeleton = BvhFile(bvh_joints, 1.0 / fps, np.zeros((n, 3 + 3 * len(rig))), "rig")
    quat, trans = pose_rig(skeleton, rest_q, rest_t, {j: pos[:, j] for j in range(len(rig))}, 0)
    angles = euler_channels(quat, [order] * len(rig))                         # (T, J, 3)
    rows = np.concatenate([trans[:, 0], angles.reshape(n, -1)], axis=1)
    # channels follow the joints in file order, which is this list's (parents first, depth first)
    return BvhFile(bvh_joints, 1.0 / fps, rows, "rig")


def write_rig(path: Path, joints: np.ndarray, rig: list[tuple], **kw) -> Path:
    Path(path).write_text(dump_bvh(rig_file(joints, rig, **kw)))
    return Path(path)


def _side(side: str, pairs) -> list[tuple]:
    return [(n.format(s=side), p.format(s=side) if p else p,
             pt if not isinstance(pt, (str, tuple)) else _sided(pt, side)) for n, p, pt in pairs]


def _sided(pt, side):
    if isinstance(pt, str):
        return pt.replace("*", side)
    return (pt[0], pt[1].replace("*", side), pt[2].replace("*", side), pt[3])


def issue_rig() -> list[tuple]:
    """The issue's rig: Mixamo-like names, one spine joint, no neck, fingers, a prop."""
    rig = [("Hips", None, "pelvis"), ("Spine", "Hips", "spine3"), ("Head", "Spine", "head"),
           ("HeadTop_End", "Head", ("beyond", "neck", "head", 0.8))]
    for side, s in (("L", "Left"), ("R", "Right")):
        rig += _side(side, [
            (f"{s}UpLeg", "Hips", "*_hip"), (f"{s}Leg", f"{s}UpLeg", "*_knee"),
            (f"{s}Foot", f"{s}Leg", "*_ankle"), (f"{s}ToeBase", f"{s}Foot", "*_foot"),
            (f"{s}Shoulder", "Spine", "*_collar"), (f"{s}Arm", f"{s}Shoulder", "*_shoulder"),
            (f"{s}ForeArm", f"{s}Arm", "*_elbow"), (f"{s}Hand", f"{s}ForeArm", "*_wrist"),
            (f"{s}HandIndex1", f"{s}Hand", ("beyond", "*_elbow", "*_wrist", 0.3)),
            (f"{s}HandIndex2", f"{s}HandIndex1", ("beyond", "*_elbow", "*_wrist", 0.4)),
            (f"{s}HandThumb1", f"{s}Hand", ("beyond", "*_elbow", "*_wrist", 0.2))])
    rig.append(("Prop_Sword", "RightHand", ("beyond", "R_elbow", "R_wrist", 1.5)))
    return _depth_first(rig)


def biped_rig() -> list[tuple]:
    """3ds Max Biped names (``Bip01 L Thigh``), thighs off the first spine joint, twist bones."""
    rig = [("Bip01", None, ("lerp", "pelvis", "pelvis", 0.0)), ("Bip01 Pelvis", "Bip01", "pelvis"),
           ("Bip01 Spine", "Bip01 Pelvis", "spine1"), ("Bip01 Spine1", "Bip01 Spine", "spine2"),
           ("Bip01 Spine2", "Bip01 Spine1", "spine3"), ("Bip01 Neck", "Bip01 Spine2", "neck"),
           ("Bip01 Head", "Bip01 Neck", "head")]
    for side in "LR":
        rig += _side(side, [
            ("Bip01 {s} Thigh", "Bip01 Spine", "*_hip"), ("Bip01 {s} Calf", "Bip01 {s} Thigh", "*_knee"),
            ("Bip01 {s} Foot", "Bip01 {s} Calf", "*_ankle"), ("Bip01 {s} Toe0", "Bip01 {s} Foot", "*_foot"),
            ("Bip01 {s} Clavicle", "Bip01 Neck", "*_collar"),
            ("Bip01 {s} UpperArm", "Bip01 {s} Clavicle", "*_shoulder"),
            ("Bip01 {s} UpArmTwist", "Bip01 {s} UpperArm", ("lerp", "*_shoulder", "*_elbow", 0.5)),
            ("Bip01 {s} Forearm", "Bip01 {s} UpperArm", "*_elbow"),
            ("Bip01 {s} ForeTwist", "Bip01 {s} Forearm", ("lerp", "*_elbow", "*_wrist", 0.5)),
            ("Bip01 {s} Hand", "Bip01 {s} ForeTwist", "*_wrist"),
            ("Bip01 {s} Finger0", "Bip01 {s} Hand", ("beyond", "*_elbow", "*_wrist", 0.25))])
    return _depth_first(rig)


def cc_rig() -> list[tuple]:
    """Character Creator names (``CC_Base_L_Thigh``), a four-joint spine, "NeckTwist" necks."""
    rig = [("CC_Base_BoneRoot", None, ("lerp", "pelvis", "pelvis", 0.0)), ("CC_Base_Hip", "CC_Base_BoneRoot", "pelvis"),
           ("CC_Base_Pelvis", "CC_Base_Hip", ("lerp", "pelvis", "spine1", -0.1)),
           ("CC_Base_Waist", "CC_Base_Hip", "spine1"), ("CC_Base_Spine01", "CC_Base_Waist", "spine2"),
           ("CC_Base_Spine02", "CC_Base_Spine01", ("lerp", "spine2", "spine3", 0.5)),
           ("CC_Base_Spine03", "CC_Base_Spine02", "spine3"),
           ("CC_Base_NeckTwist01", "CC_Base_Spine03", "neck"),
           ("CC_Base_NeckTwist02", "CC_Base_NeckTwist01", ("lerp", "neck", "head", 0.5)),
           ("CC_Base_Head", "CC_Base_NeckTwist02", "head")]
    for side in "LR":
        rig += _side(side, [
            ("CC_Base_{s}_Thigh", "CC_Base_Pelvis", "*_hip"), ("CC_Base_{s}_Calf", "CC_Base_{s}_Thigh", "*_knee"),
            ("CC_Base_{s}_Foot", "CC_Base_{s}_Calf", "*_ankle"), ("CC_Base_{s}_ToeBase", "CC_Base_{s}_Foot", "*_foot"),
            ("CC_Base_{s}_Clavicle", "CC_Base_Spine03", "*_collar"),
            ("CC_Base_{s}_Upperarm", "CC_Base_{s}_Clavicle", "*_shoulder"),
            ("CC_Base_{s}_UpperarmTwist01", "CC_Base_{s}_Upperarm", ("lerp", "*_shoulder", "*_elbow", 0.3)),
            ("CC_Base_{s}_Forearm", "CC_Base_{s}_Upperarm", "*_elbow"),
            ("CC_Base_{s}_Hand", "CC_Base_{s}_Forearm", "*_wrist")])
    return _depth_first(rig)


def _depth_first(rig: list[tuple]) -> list[tuple]:
    """The rig in BVH file order: each joint followed by its subtree."""
    kids: dict = {}
    for r in rig:
        kids.setdefault(r[1], []).append(r)
    out, stack = [], list(reversed(kids[None]))
    while stack:
        r = stack.pop()
        out.append(r)
        stack.extend(reversed(kids.get(r[0], [])))
    return out

