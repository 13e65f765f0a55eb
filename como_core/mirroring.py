"""Left/right mirroring of a motion sample (training batches, keyword states), in every
representation it has.

Mirroring a body swaps its left and right joints and negates X (the body's left axis). The
HumanML3D features of the mirrored motion are a signed permutation of the original features, so
a training batch is mirrored with one gather and one multiply instead of re-running the inverse
kinematics:

    root         angular velocity about Y changes sign, the lateral (X) velocity changes sign
    positions    joints swap, X changes sign
    rotations    joints swap; a rotation R becomes M R M with M = diag(-1, 1, 1), so its first
                 column (x, y, z) becomes (x, -y, -z) and its second column (-x, y, z)
    velocities   joints swap, X changes sign
    contacts     the left pair and the right pair swap

(The IK is mirror-equivariant: shortest arcs and the smoothed heading commute with M, and
HumanML3D's rest directions are mirror images of each other.) Level grids mirror through the
codebook's mirror map; texts swap the words "left" and "right".
"""

from __future__ import annotations

import re
from functools import cache

import numpy as np

from .features import feature_blocks
from .skeleton import SKELETONS, SMPL22, Skeleton


def feature_mirror_map(skeleton: Skeleton = SMPL22) -> tuple[np.ndarray, np.ndarray]:
    """(D,) source index and (D,) sign: mirrored[..., i] = sign[i] * features[..., index[i]]."""
    return _feature_mirror_map(skeleton.name)


@cache
def _feature_mirror_map(name: str) -> tuple[np.ndarray, np.ndarray]:
    skeleton = SKELETONS[name]
    b = feature_blocks(skeleton)
    mirror = np.asarray(skeleton.mirror)
    index = np.arange(b.dim)
    sign = np.ones(b.dim, dtype=np.float32)
    sign[0] = -1.0                                      # angular velocity about Y
    sign[1] = -1.0                                      # X velocity in the facing frame

    def joint_block(start: int, joints: np.ndarray, width: int, signs) -> None:
        # feature rows list joints in order; joint j's values sit at start + width * k
        for k, j in enumerate(joints):
            src = int(np.flatnonzero(joints == mirror[j])[0])
            index[start + width * k:start + width * (k + 1)] = start + width * src + np.arange(width)
            sign[start + width * k:start + width * (k + 1)] = signs

    non_root = np.arange(1, skeleton.num_joints)        # positions and rotations skip the root
    joint_block(b.positions.start, non_root, 3, (-1, 1, 1))
    joint_block(b.rotations.start, non_root, 6, (1, -1, -1, -1, 1, 1))
    joint_block(b.velocities.start, np.arange(skeleton.num_joints), 3, (-1, 1, 1))
    c = b.contacts.start
    index[c:c + 4] = c + np.array([2, 3, 0, 1])         # (left two, right two) swap
    index.setflags(write=False)
    sign.setflags(write=False)
    return index, sign


def mirror_features(features: np.ndarray, skeleton: Skeleton = SMPL22) -> np.ndarray:
    """(..., D) HumanML3D features -> the features of the left/right mirrored motion."""
    index, sign = feature_mirror_map(skeleton)
    return np.asarray(features)[..., index] * sign.astype(np.asarray(features).dtype)


_SIDE = re.compile(r"\b(left|right|Left|Right|LEFT|RIGHT|clockwise|counterclockwise|"
                   r"counter-clockwise|anticlockwise|L|R)\b")
_SWAP = {"left": "right", "right": "left", "Left": "Right", "Right": "Left", "LEFT": "RIGHT",
         "RIGHT": "LEFT", "clockwise": "counterclockwise", "counterclockwise": "clockwise",
         "counter-clockwise": "clockwise", "anticlockwise": "clockwise", "L": "R", "R": "L"}


def mirror_text(text: str) -> str:
    """Swap the sides a text names: left <-> right, clockwise <-> counterclockwise, L- <-> R-."""
    return _SIDE.sub(lambda m: _SWAP[m.group(0)], text)
