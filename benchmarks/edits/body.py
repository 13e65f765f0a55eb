"""Measurements on canonical joints (T, 22, 3): y up, floor at 0, 20 fps, the body's left +X at frame 0.

Everything the checks and the physics metrics read off a motion: named points (joints and a few
body points), the body's heading frame per frame, joint angles, trunk lean, root speed, and the
motion's progress (how much has moved so far), which lets two motions of different lengths be
compared frame to frame.
"""

from __future__ import annotations

import numpy as np

from como_core.canonical import facing_directions
from como_core.motion import CANONICAL_FPS
from como_core.skeleton import SMPL22

FPS = CANONICAL_FPS
JOINT = {name: i for i, name in enumerate(SMPL22.joints)}
# body points besides the joints: centres the instructions name ("torso" as in the codebook)
CENTRES = {"torso": ("spine1", "spine2", "spine3"), "hips": ("L_hip", "R_hip"), "chest": ("spine3",),
           "belly": ("spine1",)}
# the middle joint of an angle -> (outer joint, middle, outer joint)
ANGLES = {"L_knee": ("L_hip", "L_knee", "L_ankle"), "R_knee": ("R_hip", "R_knee", "R_ankle"),
          "L_elbow": ("L_shoulder", "L_elbow", "L_wrist"), "R_elbow": ("R_shoulder", "R_elbow", "R_wrist")}
PARTS = tuple(dict.fromkeys(SMPL22.body_part))            # head, torso, left leg, ...
PART_JOINTS = {p: [i for i, q in enumerate(SMPL22.body_part) if q == p] for p in PARTS}
AXES = {"x": 0, "y": 1, "z": 2}                            # heading frame: x left, y up, z forward


def point(joints: np.ndarray, name: str) -> np.ndarray:
    """(T, 3) positions of a joint or a body point ("floor" depends on the joint: see ``relative``)."""
    if name in JOINT:
        return joints[:, JOINT[name]]
    if name in CENTRES:
        return joints[:, [JOINT[j] for j in CENTRES[name]]].mean(axis=1)
    raise KeyError(f"unknown joint or body point {name!r}")


def relative(joints: np.ndarray, joint: str, ref: str) -> np.ndarray:
    """(T, 3) joint - ref in the heading frame (x: the body's left, y: up, z: forward)."""
    p = point(joints, joint)
    if ref == "floor":
        q = p * np.array([1.0, 0.0, 1.0])
    else:
        q = point(joints, ref)
    return to_heading(p - q, joints)


def frames(joints: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(T, 3) forward and left unit vectors of each frame's heading."""
    fwd = facing_directions(joints)
    left = np.cross(np.array([0.0, 1.0, 0.0]), fwd)
    return fwd, left


def to_heading(v: np.ndarray, joints: np.ndarray) -> np.ndarray:
    """World vectors (T, ..., 3) in each frame's heading frame."""
    fwd, left = frames(joints)
    shape = (len(v),) + (1,) * (v.ndim - 2) + (3,)
    x = (v * left.reshape(shape)).sum(-1)
    z = (v * fwd.reshape(shape)).sum(-1)
    return np.stack([x, v[..., 1], z], axis=-1)


def body_pose(joints: np.ndarray) -> np.ndarray:
    """(T, 22, 3) joints relative to the pelvis in the heading frame: the pose without the path."""
    return to_heading(joints - joints[:, :1], joints)


def angle(joints: np.ndarray, middle: str) -> np.ndarray:
    """(T,) degrees at a knee or elbow: 180 straight, smaller is more bent."""
    a, b, c = (point(joints, n) for n in ANGLES[middle])
    u, w = a - b, c - b
    cos = (u * w).sum(-1) / np.maximum(np.linalg.norm(u, axis=-1) * np.linalg.norm(w, axis=-1), 1e-9)
    return np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))


def lean(joints: np.ndarray) -> np.ndarray:
    """(T,) degrees between the trunk (pelvis -> neck) and the vertical."""
    t = point(joints, "neck") - point(joints, "pelvis")
    return np.degrees(np.arccos(np.clip(t[:, 1] / np.maximum(np.linalg.norm(t, axis=-1), 1e-9), -1, 1)))


def smooth(x: np.ndarray, width: int = 5) -> np.ndarray:
    """Moving average along time (edge-padded), so that per-frame speeds are not decoder jitter."""
    if len(x) < 2 or width <= 1:
        return x
    pad = width // 2
    xp = np.concatenate([np.repeat(x[:1], pad, 0), x, np.repeat(x[-1:], pad, 0)])
    kernel = np.ones(width) / width
    return np.apply_along_axis(lambda s: np.convolve(s, kernel, mode="valid"), 0, xp)


def velocity(p: np.ndarray) -> np.ndarray:
    """(T, ...) per-frame velocity in m/s (central differences)."""
    if len(p) < 2:
        return np.zeros_like(p)
    return np.gradient(p, axis=0) * FPS


def root_velocity(joints: np.ndarray) -> np.ndarray:
    """(T, 3) the pelvis's horizontal velocity (y zeroed), smoothed over 5 frames."""
    v = velocity(smooth(joints[:, 0]))
    v[:, 1] = 0.0
    return v


def heading_yaw(joints: np.ndarray) -> np.ndarray:
    """(T,) unwrapped heading angle about y, radians."""
    fwd = facing_directions(joints)
    return np.unwrap(np.arctan2(fwd[:, 0], fwd[:, 2]))


def progress(joints: np.ndarray) -> np.ndarray:
    """(T,) how far the motion has come by each frame: cumulative path length of the root plus the
    mean path length of the posed joints (smoothed), so that walks and in-place actions both move
    it forward. A slowed-down motion covers the same progress in more frames."""
    pose = smooth(body_pose(joints))
    root = smooth(joints[:, 0] * np.array([1.0, 0.0, 1.0]))
    step = np.linalg.norm(np.diff(root, axis=0), axis=-1) + np.linalg.norm(np.diff(pose, axis=0), axis=-1).mean(-1)
    return np.concatenate([[0.0], np.cumsum(step)])


def align(source: np.ndarray, edit: np.ndarray) -> np.ndarray:
    """(T_source,) the edit frame that plays each source frame: the identity when the lengths agree
    (an edit that does not retime keeps its frames), else dynamic time warping of the poses
    (pelvis on pelvis, heading frame), so a stretched or cut window lines up step for step.
    An edit up to 3 frames shorter is the same clock too: the editor returns whole code steps
    (4 frames each), so a clip's last partial step is dropped, not retimed (warping such a pair
    by pose slid its frames against each other wherever the edit changed the pose)."""
    if 0 <= len(source) - len(edit) < 4:
        return np.minimum(np.arange(len(source)), len(edit) - 1)
    a, b = body_pose(source).reshape(len(source), -1), body_pose(edit).reshape(len(edit), -1)
    cost = np.sqrt(((a[:, None] - b[None]) ** 2).sum(-1))                 # (T, T')
    acc = np.empty_like(cost)
    acc[0] = np.cumsum(cost[0])
    for i in range(1, len(a)):
        diag = np.concatenate([[np.inf], acc[i - 1, :-1]])
        lead = cost[i] + np.minimum(acc[i - 1], diag)                      # from the row above
        run = np.cumsum(cost[i])                                           # then along the row
        acc[i] = np.minimum.accumulate(lead - run) + run
    # backtrack: for each source frame, the first edit frame of its path
    i, j, out = len(a) - 1, len(b) - 1, np.zeros(len(a), int)
    while i > 0 or j > 0:
        out[i] = j
        moves = [(acc[i - 1, j - 1] if i and j else np.inf, i - 1, j - 1),
                 (acc[i - 1, j] if i else np.inf, i - 1, j), (acc[i, j - 1] if j else np.inf, i, j - 1)]
        _, i, j = min(moves)
    out[0] = 0
    return out
