"""Skeleton definitions as data: joint names, parents, kinematic chains, body parts, mirror map.

The canonical skeleton is SMPL-22 in HumanML3D's joint order; KIT-ML's 21-joint skeleton is a second
definition read by the same code. ``raw_offsets`` are the unit rest directions HumanML3D's inverse
kinematics measures joint rotations against (they define the 6D rotation block of the features).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

BODY_PARTS = ("head", "torso", "left arm", "right arm", "left hand", "right hand",
              "left leg", "right leg", "left foot", "right foot")
# the generator's keyword slots (DESIGN §5): one phrase per body part, then the mood
KEYWORD_PARTS = BODY_PARTS + ("mood",)


@dataclass(frozen=True)
class Skeleton:
    name: str
    joints: tuple[str, ...]            # joint names in array order
    parents: tuple[int, ...]           # parent index per joint, -1 for the root
    chains: tuple[tuple[int, ...], ...]  # kinematic chains from a branching joint to a leaf
    raw_offsets: np.ndarray = field(repr=False)  # (J, 3) unit rest directions for IK
    body_part: tuple[str, ...] = ()    # body part per joint (one of BODY_PARTS)
    mirror: tuple[int, ...] = ()       # index of the mirrored joint (itself on the midline)
    face_joints: tuple[int, int, int, int] = (0, 0, 0, 0)  # r_hip, l_hip, r_shoulder, l_shoulder
    feet: tuple[tuple[int, ...], tuple[int, ...]] = ((), ())  # (left, right) contact joints

    @property
    def num_joints(self) -> int:
        return len(self.joints)

    @property
    def feature_dim(self) -> int:
        """HumanML3D feature size: root 4, positions, 6D rotations, velocities, contacts 4."""
        j = self.num_joints
        return 4 + (j - 1) * 3 + (j - 1) * 6 + j * 3 + 4

    def index(self, name: str) -> int:
        return self.joints.index(name)

    def bones(self) -> list[tuple[int, int]]:
        """(parent, child) pairs in topological order."""
        return [(p, c) for c, p in enumerate(self.parents) if p >= 0]

    def bone_lengths(self, joints: np.ndarray) -> np.ndarray:
        """(T, J-1) lengths of every bone per frame."""
        par, chi = np.array(self.bones()).T
        return np.linalg.norm(joints[:, chi] - joints[:, par], axis=-1)


def _from_chains(chains):
    parents = {chains[0][0]: -1}
    for chain in chains:
        for p, c in zip(chain[:-1], chain[1:]):
            parents[c] = p
    return tuple(parents[j] for j in range(len(parents)))


def _mirror(names, left="L_", right="R_"):
    swap = {left: right, right: left}
    out = []
    for n in names:
        pre = n[:2]
        out.append(names.index(swap[pre] + n[2:]) if pre in swap else names.index(n))
    return tuple(out)


_SMPL_NAMES = ("pelvis", "L_hip", "R_hip", "spine1", "L_knee", "R_knee", "spine2", "L_ankle",
               "R_ankle", "spine3", "L_foot", "R_foot", "neck", "L_collar", "R_collar", "head",
               "L_shoulder", "R_shoulder", "L_elbow", "R_elbow", "L_wrist", "R_wrist")
_SMPL_CHAINS = ((0, 2, 5, 8, 11), (0, 1, 4, 7, 10), (0, 3, 6, 9, 12, 15),
                (9, 14, 17, 19, 21), (9, 13, 16, 18, 20))
_SMPL_RAW = np.array([[0, 0, 0], [1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, -1, 0],
                      [0, 1, 0], [0, -1, 0], [0, -1, 0], [0, 1, 0], [0, 0, 1], [0, 0, 1],
                      [0, 1, 0], [1, 0, 0], [-1, 0, 0], [0, 0, 1], [0, -1, 0], [0, -1, 0],
                      [0, -1, 0], [0, -1, 0], [0, -1, 0], [0, -1, 0]], dtype=np.float64)
_SMPL_PARTS = ("torso", "left leg", "right leg", "torso", "left leg", "right leg", "torso",
               "left foot", "right foot", "torso", "left foot", "right foot", "head", "torso",
               "torso", "head", "left arm", "right arm", "left arm", "right arm", "left hand",
               "right hand")

SMPL22 = Skeleton(
    name="smpl22",
    joints=_SMPL_NAMES,
    parents=_from_chains(_SMPL_CHAINS),
    chains=_SMPL_CHAINS,
    raw_offsets=_SMPL_RAW,
    body_part=_SMPL_PARTS,
    mirror=_mirror(_SMPL_NAMES),
    face_joints=(2, 1, 17, 16),
    feet=((7, 10), (8, 11)),
)

# KIT-ML (HumanML3D's processed KIT layout): 0 root, spine 1-4 (4 = head), right arm 5-7,
# left arm 8-10, right leg 11-15, left leg 16-20.
_KIT_NAMES = ("root", "BP", "BT", "BLN", "BUN", "R_shoulder", "R_elbow", "R_wrist",
              "L_shoulder", "L_elbow", "L_wrist", "R_hip", "R_knee", "R_ankle", "R_mtoe",
              "R_foot", "L_hip", "L_knee", "L_ankle", "L_mtoe", "L_foot")
_KIT_CHAINS = ((0, 11, 12, 13, 14, 15), (0, 16, 17, 18, 19, 20), (0, 1, 2, 3, 4),
               (3, 5, 6, 7), (3, 8, 9, 10))
_KIT_RAW = np.array([[0, 0, 0], [0, 1, 0], [0, 1, 0], [0, 1, 0], [0, 1, 0], [1, 0, 0],
                     [0, -1, 0], [0, -1, 0], [-1, 0, 0], [0, -1, 0], [0, -1, 0], [1, 0, 0],
                     [0, -1, 0], [0, -1, 0], [0, 0, 1], [0, 0, 1], [-1, 0, 0], [0, -1, 0],
                     [0, -1, 0], [0, 0, 1], [0, 0, 1]], dtype=np.float64)
_KIT_PARTS = ("torso", "torso", "torso", "head", "head", "right arm", "right arm", "right hand",
              "left arm", "left arm", "left hand", "right leg", "right leg", "right foot",
              "right foot", "right foot", "left leg", "left leg", "left foot", "left foot",
              "left foot")

KIT21 = Skeleton(
    name="kit21",
    joints=_KIT_NAMES,
    parents=_from_chains(_KIT_CHAINS),
    chains=_KIT_CHAINS,
    raw_offsets=_KIT_RAW,
    body_part=_KIT_PARTS,
    mirror=_mirror(_KIT_NAMES),
    face_joints=(11, 16, 5, 8),
    feet=((19, 20), (14, 15)),
)

SKELETONS = {s.name: s for s in (SMPL22, KIT21)}


def skeleton_for_joint_count(num_joints: int) -> Skeleton | None:
    """The built-in skeleton with this many joints (22 → SMPL, 21 → KIT), else None."""
    return next((s for s in SKELETONS.values() if s.num_joints == num_joints), None)


def mirror_joints(joints: np.ndarray, skeleton: Skeleton = SMPL22) -> np.ndarray:
    """Mirror a motion left/right: swap paired joints and negate X (the body's left axis)."""
    out = joints[..., list(skeleton.mirror), :].copy()
    out[..., 0] *= -1
    return out
