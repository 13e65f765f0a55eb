"""The parser (motion encoder): joints (T, J, 3) → measurements (L, K) → code grid (L, K).

Everything the parser does per category comes from the codebook's rows: each threshold type names
a measurement in ``MEASURES`` and the joints of its categories; the parser gathers all joint tuples
of a type with one fancy index and measures them at once, then bins per type (one comparison
pass per cut, see ThresholdType.quantize). No Python loop runs over frames.

Time sampling: step ``i`` reads frame ``offset + step * i`` for ``i in range(T // step)``, i.e.
frames 2, 6, 10, ... for l = 4. Step ``i`` stands for the 4-frame window 4i..4i+3 the decoder
produces from it, and frame 4i + 2 is (one of) its two middle frames. A clip shorter than one
window (T < step) still gets one step, at frame ``min(offset, T - 1)``, so that every non-empty
motion has a grid; trailing frames that do not fill a window are not read.

Frames: by default measurements are taken in the body's heading frame (each sampled frame turned
about Y so the body faces +Z; canonical.facing_directions gives the forward vector (sin h, 0, cos h)
of canonical.heading_angles h directly, without the trigonometric round trip). Only horizontal
relative positions depend on it; distances, angles, heights and angles to the vertical do not, so
the parser projects only those differences instead of rotating every joint. ``frame="world"``
reads world X/Z instead. Heights are relative to y = 0, the floor of a canonical motion.

Temporal measures (the trajectory categories of codebook.TRAJECTORY_CODEBOOK) read the motion
over each step's window instead of one frame: frames ``index - offset`` to ``+ step`` (4i..4i+4
for l = 4, centred on the sampled frame 4i + 2), shifted back to end on the last frame at the clip
end, so that every window but a one-frame clip's has its full length. They see the points at the
window's two ends, its duration and the sampled frame's basis (``StepWindow``). A measure
declares itself temporal in ``MEASURES``; a codebook without temporal categories never builds a
window, so the paper's parser runs exactly as before.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .canonical import facing_directions, resample_positions
from .codebook import PAPER_CODEBOOK, Codebook
from .motion import Motion
from .units import CANONICAL_FPS, STEP

OFFSET = 2    # frame read within each step's window

_EPS = 1e-9


def sample_indices(num_frames: int, step: int = STEP, offset: int = OFFSET) -> np.ndarray:
    """Frame index of every code step: offset + step * i, i < T // step (at least one step)."""
    if step < 1 or not 0 <= offset < step:
        raise ValueError(f"need step >= 1 and 0 <= offset < step, got step={step}, "
                         f"offset={offset}")
    if num_frames < 1:
        raise ValueError("the motion has zero frames")
    n = max(1, num_frames // step)
    return np.minimum(offset + step * np.arange(n), num_frames - 1)


# ----------------------------------------------------------------------------------------------
# Measurements: f(points (C, arity, 3, S), type, basis (3, 3, S)) → (C, S)
# Joint-major layout, so that gathering a type's joints copies whole blocks and every arithmetic
# step runs on contiguous (C, S) rows. ``basis[a]`` is the frame's left (a = 0), up (1) or
# forward (2) unit vector per sampled frame, in world coordinates.


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Dot product over the component axis (-2) of (..., 3, S) arrays."""
    return a[..., 0, :] * b[..., 0, :] + a[..., 1, :] * b[..., 1, :] + a[..., 2, :] * b[..., 2, :]


def _angle(p, t, basis):
    """Degrees at the middle joint between the two bones, 0..180 (180 = straight)."""
    a = p[:, 0] - p[:, 1]
    b = p[:, 2] - p[:, 1]
    cos = _dot(a, b) / np.maximum(np.sqrt(_dot(a, a) * _dot(b, b)), _EPS)
    return np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))


def _distance(p, t, basis):
    d = p[:, 0] - p[:, 1]
    return np.sqrt(_dot(d, d))


def _offset(p, t, basis):
    """joint1 − joint2 along the type's axis of the (heading or world) frame, meters."""
    return _dot(p[:, 0] - p[:, 1], basis[t.axis])


def _orientation(p, t, basis):
    """Angle of the undirected segment joint1→joint2 to the vertical, 0..90 degrees."""
    d = p[:, 1] - p[:, 0]
    cos = np.abs(d[:, 1]) / np.maximum(np.sqrt(_dot(d, d)), _EPS)
    return np.degrees(np.arccos(np.minimum(cos, 1.0)))


def _height(p, t, basis):
    return p[:, 0, 1]


# ----------------------------------------------------------------------------------------------
# Temporal measurements: f(start (C, arity, 3, S), end (C, arity, 3, S), type, window) → (C, S)


@dataclass(frozen=True)
class StepWindow:
    """What a temporal measure sees of each code step's window (S steps)."""
    start: np.ndarray             # (J + V, 3, S) points at each window's first frame
    end: np.ndarray               # (J + V, 3, S) points at its last frame
    seconds: np.ndarray           # (S,) window duration; 0 only for a one-frame clip
    basis: np.ndarray             # (3, 3, S) the sampled frame's basis (as for static measures)
    forward_start: np.ndarray     # (3, S) facing direction at the first frame
    forward_end: np.ndarray       # (3, S) facing direction at the last frame

    def rate(self, change: np.ndarray) -> np.ndarray:
        """change (C, S) over each window → per second (0 where the window has no length)."""
        sec = self.seconds
        return np.where(sec > 0, change / np.where(sec > 0, sec, 1.0), 0.0).astype(change.dtype)


def _velocity(start, end, t, window):
    """Displacement of the joint over the window along the type's axis, m/s."""
    return window.rate(_dot(end[:, 0] - start[:, 0], window.basis[t.axis]))


def _yaw_rate(start, end, t, window):
    """Turn of the facing direction over the window, degrees/s, positive to the left (about +Y,
    from +Z towards +X). The same for every category: it is the body's yaw, not a joint's."""
    f0, f1 = window.forward_start, window.forward_end                      # (3, S)
    turn = np.degrees(np.arctan2(f0[2] * f1[0] - f0[0] * f1[2], f0[0] * f1[0] + f0[2] * f1[2]))
    return np.broadcast_to(window.rate(turn), (len(start), len(turn)))


@dataclass(frozen=True)
class Measure:
    fn: Callable[..., np.ndarray]  # f(points, type, basis); temporal: f(start, end, type, window)
    temporal: bool = False         # reads each step's window of the sequence, not its one frame


MEASURES: dict[str, Measure] = {
    "angle": Measure(_angle),
    "distance": Measure(_distance),
    "offset": Measure(_offset),
    "orientation": Measure(_orientation),
    "height": Measure(_height),
    "velocity": Measure(_velocity, temporal=True),
    "yaw_rate": Measure(_yaw_rate, temporal=True),
}


def has_temporal(codebook: Codebook) -> bool:
    """Whether some category of the codebook reads the motion over time."""
    return any(MEASURES[g.type.measure].temporal for g in codebook.groups)


def _basis(points: np.ndarray, codebook: Codebook, frame: str) -> np.ndarray:
    """(3, 3, S): rows left, up, forward of each sampled frame; points is (J, 3, S)."""
    s = points.shape[-1]
    if frame == "world":
        return np.broadcast_to(np.eye(3, dtype=points.dtype)[:, :, None], (3, 3, s))
    if frame != "heading":
        raise ValueError(f"frame must be 'heading' or 'world', got {frame!r}")
    # facing_directions is the forward of canonical.heading_angles: (sin yaw, 0, cos yaw)
    fwd = facing_directions(points.transpose(2, 0, 1), codebook.skeleton).T  # (3, S), y = 0
    out = np.zeros((3, 3, s), dtype=points.dtype)
    out[0, 0], out[0, 2] = fwd[2], -fwd[0]      # left = up × forward
    out[1, 1] = 1.0
    out[2] = fwd
    return out


def _points(frames: np.ndarray, codebook: Codebook) -> np.ndarray:
    """(S, J, 3) frames → (J + V, 3, S) joint-major points with the virtual joints appended."""
    j = codebook.skeleton.num_joints
    if frames.ndim != 3 or frames.shape[1:] != (j, 3):
        raise ValueError(f"joints must have shape (T, {j}, 3), got {frames.shape}")
    dtype = frames.dtype if np.issubdtype(frames.dtype, np.floating) else np.float64
    v = len(codebook.virtual_index)
    points = np.empty((j + v, 3, len(frames)), dtype=dtype)
    points[:j] = frames.transpose(1, 2, 0)
    for k, idx in enumerate(codebook.virtual_index):
        points[j + k] = points[list(idx)].mean(axis=0)
    return points


def window_frames(num_frames: int, index: np.ndarray, step: int = STEP,
                  offset: int = OFFSET) -> tuple[np.ndarray, np.ndarray]:
    """First and last frame of each step's window: index - offset .. + step, shifted back at the
    clip end so that it ends on the last frame (and clamped to the clip when it is shorter)."""
    end = np.minimum(index - offset + step, num_frames - 1)
    start = np.maximum(np.minimum(index - offset, end - step), 0)
    return start, end


def _step_window(joints: np.ndarray, index: np.ndarray, step: int, offset: int,
                 codebook: Codebook, basis: np.ndarray) -> StepWindow:
    start, end = window_frames(len(joints), index, step, offset)
    p0, p1 = _points(joints[start], codebook), _points(joints[end], codebook)
    skeleton = codebook.skeleton
    return StepWindow(p0, p1, ((end - start) / CANONICAL_FPS).astype(p0.dtype), basis,
                      facing_directions(joints[start], skeleton).T.astype(p0.dtype),
                      facing_directions(joints[end], skeleton).T.astype(p0.dtype))


def _measure_points(points: np.ndarray, codebook: Codebook, frame: str,
                    window: Callable[[np.ndarray], StepWindow] | None = None) -> np.ndarray:
    """(J + V, 3, S) points → (K, S) measurements; ``window(basis)`` builds the StepWindow that
    temporal measures read (only called when the codebook has some)."""
    basis = _basis(points, codebook, frame)
    out = np.empty((codebook.num_categories, points.shape[-1]), dtype=points.dtype)
    seen = None
    for g in codebook.groups:
        m = MEASURES[g.type.measure]
        if not m.temporal:
            out[g.columns] = m.fn(points[g.joint_index], g.type, basis)
            continue
        if window is None:
            cat = codebook.categories[g.columns[0]]
            raise ValueError(f"category {cat.id} ({cat.meaning}) is measured over time: parse "
                             f"the whole joint sequence (measure or encode), not sampled frames")
        if seen is None:
            seen = window(basis)
        out[g.columns] = m.fn(seen.start[g.joint_index], seen.end[g.joint_index], g.type, seen)
    return out


def measure_frames(frames: np.ndarray, codebook: Codebook = PAPER_CODEBOOK,
                   frame: str = "heading") -> np.ndarray:
    """(S, J, 3) already-sampled frames → (S, K) float measurements, one column per category.
    Static categories only: a temporal one needs the sequence around each frame."""
    return _measure_points(_points(np.asarray(frames), codebook), codebook, frame).T


def _sampled_points(motion_or_joints, codebook: Codebook, step: int, offset: int):
    """(J + V, 3, S) points of the sampled frames, their indices, and the StepWindow builder."""
    joints = _joints_of(motion_or_joints, codebook)
    if joints.ndim != 3:
        raise ValueError(f"joints must have shape (T, J, 3), got {joints.shape}")
    index = sample_indices(len(joints), step, offset)
    # a strided slice reads the sampled frames without an intermediate copy
    frames = joints[index[0]::step][:len(index)] if len(joints) >= step else joints[index]
    points = _points(frames, codebook)

    def window(basis: np.ndarray) -> StepWindow:
        return _step_window(joints, index, step, offset, codebook, basis)

    return points, index, window


def _check_finite(m: np.ndarray, index: np.ndarray, codebook: Codebook) -> None:
    """m is (K, S)."""
    bad = ~np.isfinite(m)
    if bad.any():
        k, s = (int(i) for i in np.argwhere(bad)[0])
        raise ValueError(f"step {s} (frame {index[s]}), category {k} "
                         f"({codebook.categories[k].meaning}): the joints give a non-finite "
                         f"measurement (NaN or infinite input?)")


def _joints_of(motion_or_joints, codebook: Codebook) -> np.ndarray:
    if isinstance(motion_or_joints, Motion):
        m = motion_or_joints
        if m.skeleton.joints != codebook.skeleton.joints:
            raise ValueError(f"the codebook reads the {codebook.skeleton.name} skeleton, "
                             f"the motion has {m.skeleton.name}")
        return resample_positions(m.joints, m.fps, CANONICAL_FPS)
    return np.asarray(motion_or_joints)


def measure(motion_or_joints, codebook: Codebook = PAPER_CODEBOOK, frame: str = "heading",
            step: int = STEP, offset: int = OFFSET) -> np.ndarray:
    """(L, K) float measurements of the sampled frames (step=1, offset=0 for every frame).

    Units follow each category's type: degrees for angles and orientations, meters otherwise,
    m/s and degrees/s for the temporal (trajectory) ones.
    A Motion at another frame rate is first resampled to 20 fps.
    """
    points, index, window = _sampled_points(motion_or_joints, codebook, step, offset)
    m = _measure_points(points, codebook, frame, window)
    _check_finite(m, index, codebook)
    return np.ascontiguousarray(m.T)


def encode(motion_or_joints, codebook: Codebook = PAPER_CODEBOOK, frame: str = "heading",
           step: int = STEP, offset: int = OFFSET) -> np.ndarray:
    """Motion or (T, J, 3) joints → (L, K) int64 code grid, L = max(1, T // step)."""
    points, index, window = _sampled_points(motion_or_joints, codebook, step, offset)
    m = _measure_points(points, codebook, frame, window)                 # (K, L)
    _check_finite(m, index, codebook)
    small = np.int8 if codebook.sizes.max() <= 127 else np.int64         # int8 halves the time
    levels = np.empty(m.shape, dtype=small)                              # (K, L)
    for g in codebook.groups:
        levels[g.columns] = g.type.quantize(m[g.columns], dtype=small)
    return levels.T.astype(np.int64)
