"""Moving one joint of a body and what hangs below it, bone lengths kept (numpy, no model).

The geometry the keyword joint pass (keyword_poses.py) is made of: a limb's end put on a point by
two-bone IK (editing/motion/footing.two_bone), a bone turned about its upper joint with its
subtree, the angle at a middle joint and the reach that gives it, the body's heading frame.
"""

from __future__ import annotations

import numpy as np

from .canonical import facing_directions
from .editing.motion.footing import two_bone

# which way a middle joint bends when its limb is (nearly) straight, along the body's forward
# direction: knees go forward, elbows back (the pole of the two-bone IK)
BEND_FORWARD = {"_knee": 1.0, "_elbow": -1.0}
POLE_NUDGE = 0.1            # meters the pole sits off the middle joint, along BEND_FORWARD
FLAT = 0.2                  # share of a bone's length under which its sideways part counts as none


def angle_at(j: np.ndarray, a: int, b: int, c: int) -> np.ndarray:
    """(T,) degrees at joint b between the bones to a and c (180: straight)."""
    u, v = j[:, a] - j[:, b], j[:, c] - j[:, b]
    cos = (u * v).sum(-1) / np.maximum(np.linalg.norm(u, axis=-1) * np.linalg.norm(v, axis=-1), 1e-9)
    return np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))


def chord(j: np.ndarray, a: int, b: int, c: int, degrees: np.ndarray) -> np.ndarray:
    """(T,) root-to-end distance at which the limb a-b-c bends to ``degrees`` (law of cosines)."""
    la = np.linalg.norm(j[:, b] - j[:, a], axis=-1)
    lb = np.linalg.norm(j[:, c] - j[:, b], axis=-1)
    return np.sqrt(np.clip(la * la + lb * lb - 2 * la * lb * np.cos(np.radians(degrees)), 0, None))


def pole(j: np.ndarray, mid: int, name: str, skeleton) -> np.ndarray:
    sign = next((s for suffix, s in BEND_FORWARD.items() if name.endswith(suffix)), 0.0)
    return j[:, mid] + sign * POLE_NUDGE * facing_directions(j, skeleton)


def subtree(k: int, parents) -> list[int]:
    """Joint k and every joint below it (parents come before their children)."""
    out = [k]
    for c in range(k + 1, len(parents)):
        if parents[c] in out:
            out.append(c)
    return out


def body_basis(j: np.ndarray, sk) -> np.ndarray:
    """(T, 3, 3) rows: the body's left, up and forward directions (the parser's heading frame)."""
    fwd = facing_directions(j, sk)
    left = np.stack([fwd[:, 2], np.zeros(len(fwd)), -fwd[:, 0]], axis=-1)
    return np.stack([left, np.broadcast_to([0.0, 1.0, 0.0], fwd.shape), fwd], axis=1)


def move_joint(j: np.ndarray, name: str, delta: np.ndarray, sk) -> np.ndarray:
    """``name`` moved by ``delta`` (T, 3): a limb's end by two-bone IK (what hangs below it
    following), a knee or an elbow by turning its upper bone (and all below) about its root
    (towards the aim, the bone's length kept), the neck by a turn of the upper body about the
    pelvis; others unmoved."""
    k = sk.index(name)
    ends = {foot[0] for foot in sk.feet}
    if any(k in foot[1:] for foot in sk.feet):            # a toe: its ankle carries it
        k = sk.parents[k]
    if sk.joints[k].endswith(("_wrist", "_ankle")) or k in ends:
        mid = sk.parents[k]
        root = sk.parents[mid]
        new_mid, new_end = two_bone(j[:, root], j[:, mid], j[:, k], j[:, k] + delta,
                                    pole(j, mid, sk.joints[mid], sk))
        moved = np.abs(delta).max(axis=1) > 1e-9
        out = j.copy()
        below = subtree(k, sk.parents)[1:]
        out[np.ix_(moved, below)] += (new_end - j[:, k])[moved, None]
        out[moved, mid], out[moved, k] = new_mid[moved], new_end[moved]
        return out
    if sk.joints[k].endswith(("_knee", "_elbow")):       # the upper bone turns about its root
        return turn_by(j, sk.parents[k], k, delta, sk)
    if sk.joints[k] == "neck":                            # a lean: the spine and all above it
        return turn_by(j, sk.parents[sk.index("spine1")], k, delta, sk, top=sk.index("spine1"))
    return j


def turn_by(j: np.ndarray, root: int, k: int, delta: np.ndarray, sk, top: int | None = None) -> np.ndarray:
    """Joint k and all below ``top`` (default k) turned about ``root`` so that k moves by
    ``delta``'s length along ``delta``'s direction, its distance to root kept: the part of
    root→k across that direction keeps its heading (forward where there is none: a knee lifts
    to the front)."""
    bone = j[:, k] - j[:, root]
    length = np.linalg.norm(bone, axis=-1, keepdims=True).clip(1e-9)
    size = np.linalg.norm(delta, axis=-1, keepdims=True)
    axis = delta / size.clip(1e-12)
    along = (bone * axis).sum(-1, keepdims=True)
    across = bone - along * axis
    fwd = facing_directions(j, sk)
    fwd = fwd - (fwd * axis).sum(-1, keepdims=True) * axis
    across = np.where(np.linalg.norm(across, axis=-1, keepdims=True) > FLAT * length, across, fwd)
    across = across / np.linalg.norm(across, axis=-1, keepdims=True).clip(1e-9)
    new_along = np.clip(along + size, -0.98 * length, 0.98 * length)
    new = new_along * axis + np.sqrt(length ** 2 - new_along ** 2) * across
    moved = size[:, 0] > 1e-9
    out = turn_below(j, root, k if top is None else top, bone / length, new / length, sk)
    return np.where(moved[:, None, None], out, j)


def turn_below(j: np.ndarray, a: int, b: int, old: np.ndarray, new: np.ndarray, sk) -> np.ndarray:
    """Joint b and its subtree turned about joint a by the rotation taking ``old`` to ``new``
    (unit (T, 3) directions; Rodrigues about their cross product)."""
    axis = np.cross(old, new)
    sin = np.linalg.norm(axis, axis=-1, keepdims=True)
    cos = (old * new).sum(-1, keepdims=True)
    k = axis / sin.clip(1e-12)
    below = subtree(b, sk.parents)
    rel = j[:, below] - j[:, a, None]                                         # (T, n, 3)
    k, sin, cos = k[:, None], sin[:, None], cos[:, None]
    turned = rel * cos + np.cross(k, rel) * sin + k * (rel * k).sum(-1, keepdims=True) * (1 - cos)
    out = j.copy()
    out[:, below] = j[:, a, None] + turned
    return out


# (joints, grid, the state's steps, its conditions of the type, frame weights, codebook, ease)
