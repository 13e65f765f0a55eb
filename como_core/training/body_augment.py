"""Other bodies and extra turning for decoder training windows, recomputed from scaled joints.

The dataset gives every clip one body (HumanML3D's bone lengths, dataset.py), so a decoder
trained on it alone has only seen one stature: a foreign rig's codes (a taller person's hands
are farther from the shoulders, its strides longer) ask for poses it never made. Two
augmentations, both done on joints, then features and codes recomputed from the new joints so
that the three always agree:

- **Body**: every segment's length scaled by its own factor (uniform in ±``jitter``, the same
  factor for a left bone and its mirror image), then the whole body scaled to a stature drawn
  uniformly from ``stature`` metres (features.uniform_skeleton: bone directions kept, the root
  path scaled by the leg ratio so strides fit the new legs).
- **Turning**: a constant extra yaw rate (``min_turn`` to ``max_turn`` degrees/s, either way)
  added to the window: the body turns about its pelvis and its path bends with it, so the
  decoder sees every kind of motion while turning and the turn codes keep their meaning on any
  content. The rate stays out of the "goes straight" band (±35 degrees/s): a window that turned
  steadily while its codes said "straight" would teach the decoder to drift.

A window is cut from the augmented clip with context each side (features read frame t + 1 and a
smoothed heading), its features placed on the clip's floor (not the window's lowest joint, which a jump would move),
and its grid parsed from the same joints.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..codebook import Codebook
from ..features import feature_blocks, joints_to_features, reference_bone_lengths, uniform_skeleton
from ..motion import CANONICAL_FPS
from ..posecodes import STEP, encode
from ..skeleton import SMPL22, Skeleton
from ..turning import turn_frames

HEAD_TO_STATURE = 0.92   # the SMPL head joint sits at about 92 % of the standing height
CONTEXT = 40             # frames of context each side (twice the IK's heading smoothing sigma)


@dataclass(frozen=True)
class BodyAugment:
    jitter: float = 0.15                     # per-segment length factor in 1 ± jitter
    stature: tuple[float, float] = (1.4, 2.0)  # standing height range, metres
    min_turn: float = 45.0                   # extra yaw rate, degrees/s, either way: at least
    max_turn: float = 120.0                  # ... and at most this
    turn_prob: float = 0.3                   # chance an augmented window also turns


def rest_stature(lengths: np.ndarray, skeleton: Skeleton = SMPL22) -> float:
    """Standing height (m) of a body with these bone lengths ((J-1,), bones() order): the head
    joint's height above the lowest joint in the rest pose (skeleton.raw_offsets), over
    HEAD_TO_STATURE."""
    pos = np.zeros((skeleton.num_joints, 3))
    for k, (parent, child) in enumerate(skeleton.bones()):
        pos[child] = pos[parent] + skeleton.raw_offsets[child] * lengths[k]
    head = skeleton.chains[2][-1]                      # the spine chain ends at the head
    return float((pos[head, 1] - pos[:, 1].min()) / HEAD_TO_STATURE)


def random_bone_lengths(rng: np.random.Generator, reference: np.ndarray, aug: BodyAugment,
                        skeleton: Skeleton = SMPL22) -> np.ndarray:
    """(J-1,) bone lengths of a random body: segments jittered (mirror pairs alike), then
    scaled to a stature drawn from aug.stature."""
    children = [c for _, c in skeleton.bones()]
    segment = [min(c, skeleton.mirror[c]) for c in children]        # a bone and its mirror
    factor = {s: rng.uniform(1 - aug.jitter, 1 + aug.jitter) for s in sorted(set(segment))}
    lengths = reference * np.array([factor[s] for s in segment])
    return lengths * rng.uniform(*aug.stature) / rest_stature(lengths, skeleton)


def add_turning(joints: np.ndarray, degrees_per_second: float, fps: float = CANONICAL_FPS,
                root: int = 0) -> np.ndarray:
    """(T, J, 3) -> (T, J, 3): the motion turning an extra constant rate about the vertical,
    the body about its root and each root step along with it (heights unchanged)."""
    return turn_frames(joints, np.radians(degrees_per_second) / fps * np.arange(len(joints)), root)


def augmented_window(clip_joints: np.ndarray, start_step: int, window: int, rng: np.random.Generator,
                     aug: BodyAugment, codebook: Codebook, reference: np.ndarray | None = None):
    """One training window of a clip on a random body, maybe turning.

    clip_joints: (4n, J, 3) the clip's stored joints (floor at y = 0). Returns levels (W, K)
    int64, features (4W, D) float32 and mask (4W,) bool, W = window; rows past the clip's end
    repeat its last row with mask False, as DatasetSplit.sample_windows pads.
    """
    reference = reference_bone_lengths() if reference is None else reference
    lengths = random_bone_lengths(rng, reference, aug)
    rows = STEP * window
    a = STEP * start_step
    # the window (one frame to spare) with context on both sides, so that the smoothed heading
    # the features are measured in is the one the whole clip gives; and the clip's lowest frame,
    # whose lowest joint on the new body is the clip's floor (scaling the whole clip to find it
    # would cost several times more)
    lo, hi = max(a - CONTEXT, 0), min(a + rows + 1 + CONTEXT, len(clip_joints))
    lowest = int(np.argmin(clip_joints[..., 1].min(axis=1)))
    picked = np.concatenate([clip_joints[lo:hi], clip_joints[lowest:lowest + 1]])
    body = uniform_skeleton(picked, lengths).astype(np.float64)
    body[..., 1] -= body[-1, :, 1].min()
    body = body[:-1]
    if rng.random() < aug.turn_prob:
        body = add_turning(body, rng.choice([-1.0, 1.0]) * rng.uniform(aug.min_turn, aug.max_turn))
    feats = joints_to_features(body)[a - lo:a - lo + rows]                  # (<= 4W, D)
    # joints_to_features floors at the segment's lowest joint; put it back on the clip's floor
    lift = body[..., 1].min()
    b = feature_blocks()
    feats[:, 3] += lift
    feats[:, b.positions.start + 1:b.positions.stop:3] += lift
    levels = encode(body[a - lo:a - lo + rows + 1], codebook)[:window]
    n = min(len(feats), rows)
    mask = np.arange(rows) < n
    feats = feats[np.minimum(np.arange(rows), n - 1)]
    levels = levels[np.minimum(np.arange(window), len(levels) - 1)]
    return levels.astype(np.int64), feats.astype(np.float32), mask
