"""Code-consistent refinement: nudge a decoded motion until the parser reads the edited codes.

The decoder realizes about 70 % of an edited grid's angle codes (docs/EDIT_BENCHMARK.md): it has
seen only real code combinations, and an edit makes new ones. Refinement closes the gap the
way an animator would with IK: it moves the joints of the edited frames, keeping bone lengths,
until each static measurement of the parser (angles, distances, offsets, orientations, heights,
as in posecodes.py, here in torch so it has gradients) falls inside its code's interval, with a
smooth, small correction that fades out at the window's edges. Trajectory codes are left to the
decoder.
"""

from __future__ import annotations

import numpy as np
import torch

from ..codebook import Codebook
from ..kinematics import bone_lengths
from ..posecodes import OFFSET, STEP, _basis, _points, sample_indices

# measurement scale per measure: hinge losses are in these units, margins a fraction of them
SCALES = {"angle": 10.0, "distance": 0.1, "offset": 0.1, "orientation": 10.0, "height": 0.05}
MARGIN = 0.15                     # stay this share of a scale inside the interval


def _dot(a, b):
    return (a * b).sum(dim=-2)


def _angle(p, t, basis):
    a, b = p[:, 0] - p[:, 1], p[:, 2] - p[:, 1]
    cos = _dot(a, b) / torch.sqrt(_dot(a, a) * _dot(b, b)).clamp_min(1e-9)
    return torch.rad2deg(torch.arccos(cos.clamp(-1 + 1e-6, 1 - 1e-6)))


def _distance(p, t, basis):
    d = p[:, 0] - p[:, 1]
    return torch.sqrt(_dot(d, d).clamp_min(1e-12))


def _offset(p, t, basis):
    return _dot(p[:, 0] - p[:, 1], basis[t.axis])


def _orientation(p, t, basis):
    d = p[:, 1] - p[:, 0]
    cos = d[:, 1].abs() / torch.sqrt(_dot(d, d)).clamp_min(1e-9)
    return torch.rad2deg(torch.arccos(cos.clamp(max=1 - 1e-6)))


def _height(p, t, basis):
    return p[:, 0, 1]


MEASURES = {"angle": _angle, "distance": _distance, "offset": _offset,
            "orientation": _orientation, "height": _height}


def _intervals(codebook: Codebook, grid: np.ndarray, columns: np.ndarray, t) -> tuple[np.ndarray, np.ndarray]:
    """(C, L) lower and upper bounds of each cell's code (±inf at the ends)."""
    cuts = np.concatenate([[-np.inf], np.asarray(t.cuts, dtype=np.float64), [np.inf]])
    lv = grid[:, columns].T                                                   # (C, L)
    return cuts[lv], cuts[lv + 1]


def _levels(parents) -> list[tuple[torch.Tensor, torch.Tensor]]:
    """(children, their parents) per depth below the root: FK runs one depth at a time."""
    depth = [0] * len(parents)
    for c in range(1, len(parents)):
        depth[c] = depth[parents[c]] + 1
    out = []
    for d in range(1, max(depth) + 1):
        ch = [c for c in range(len(parents)) if depth[c] == d]
        out.append((torch.tensor(ch), torch.tensor([parents[c] for c in ch])))
    return out


def _fk(root, dirs, lengths, levels):
    """root (W, 3), dirs (W, J, 3) (the root's row unused) → joints (W, J, 3)."""
    bones = dirs / dirs.norm(dim=-1, keepdim=True).clamp_min(1e-9) * lengths[:, None]
    pos = root[:, None].expand(-1, dirs.shape[1], -1)
    for ch, par in levels:       # a joint is its parent plus its bone, one depth at a time
        pos = pos.index_copy(1, ch, pos[:, par] + bones[:, ch])
    return pos


def refine(joints: np.ndarray, grid: np.ndarray, steps: tuple[int, int], codebook: Codebook,
           iterations: int = 40, lr: float = 0.02, fade: int = 6, smooth: float = 1.0,
           stay: float = 0.5, focus: np.ndarray | None = None, others: float = 0.1) -> np.ndarray:
    """(T, J, 3) joints whose code steps [start, end) are moved towards ``grid``'s codes.

    ``focus`` (L, K) marks the cells the user changed: they weigh 1, the other cells of the
    steps ``others`` (a painted elbow must win over the unchanged hand codes that contradict
    it; without a focus every cell weighs 1). Frames outside the steps (beyond a ``fade``-frame
    ramp) are returned unchanged.
    """
    j0 = np.asarray(joints, dtype=np.float64)
    T = len(j0)
    index = sample_indices(T)
    a, b = steps
    b = min(b, len(index))
    if a >= b:
        return np.asarray(joints, np.float32)
    parents = list(codebook.skeleton.parents)
    lengths = torch.as_tensor(bone_lengths(j0, parents))
    # frames the correction may touch, with a smoothstep ramp at both ends
    f0, f1 = max(0, int(index[a]) - OFFSET - fade), min(T, int(index[b - 1]) - OFFSET + STEP + fade)
    t = np.arange(f0, f1)
    # fade in and out where the window meets unchanged frames; a clip's own ends need none
    rise = (t - f0) / max(fade, 1) if f0 > 0 else np.ones(len(t))
    fall = (f1 - 1 - t) / max(fade, 1) if f1 < T else np.ones(len(t))
    ramp = np.clip(np.minimum(rise, fall), 0, 1)
    ramp = torch.as_tensor(ramp * ramp * (3 - 2 * ramp))[:, None, None]            # (W, 1, 1)
    levels = _levels(parents)

    base = torch.as_tensor(j0[f0:f1])                                               # (W, J, 3)
    dirs0 = torch.zeros_like(base)
    dirs0[:, 1:] = base[:, 1:] - base[:, parents[1:]]
    root = base[:, 0].clone().requires_grad_(True)
    dirs = dirs0.clone().requires_grad_(True)
    # Bones that leave a branching joint (pelvis → hips and spine, upper spine → neck and
    # collars) keep their directions: they are rigid triangles in a real skeleton (and in BVH).
    counts = np.bincount([q for q in parents if q >= 0], minlength=len(parents))
    free = torch.as_tensor([[0.0] if q >= 0 and counts[q] > 1 else [1.0] for q in parents])   # (J, 1)
    # the heading frame of the input: held fixed so the correction cannot turn the body to cheat
    sampled = index[a:b]
    local = torch.as_tensor(sampled - f0)
    pts0 = _points(j0[sampled], codebook)                                            # (J+V, 3, S)
    basis = torch.as_tensor(_basis(pts0, codebook, "heading"))
    virtual = [list(v) for v in codebook.virtual_index]
    targets = []
    for g in codebook.groups:
        if g.type.measure not in MEASURES:
            continue
        lo, hi = _intervals(codebook, np.asarray(grid)[a:b], g.columns, g.type)
        scale = SCALES[g.type.measure]
        w = np.ones(lo.shape) if focus is None else np.where(np.asarray(focus)[a:b, g.columns].T, 1.0, others)
        targets.append((g, torch.as_tensor(lo + MARGIN * scale), torch.as_tensor(hi - MARGIN * scale), scale,
                        torch.as_tensor(w)))
    opt = torch.optim.Adam([root, dirs], lr=lr)
    for _ in range(iterations):
        opt.zero_grad()
        moved = _fk(root, dirs0 + (dirs - dirs0) * free, lengths, levels)
        out = base + (moved - base) * ramp
        frames = out[local]                                                          # (S, J, 3)
        pts = torch.cat([frames] + [frames[:, v].mean(dim=1, keepdim=True) for v in virtual], dim=1)
        pts = pts.permute(1, 2, 0)                                                   # (J+V, 3, S)
        loss = 0.0
        for g, lo, hi, scale, w in targets:
            m = MEASURES[g.type.measure](pts[torch.as_tensor(g.joint_index)], g.type, basis)  # (C, S)
            loss = loss + (w * ((torch.relu(lo - m) + torch.relu(m - hi)) / scale).pow(2)).sum()
        delta = out - base
        acc = delta[2:] - 2 * delta[1:-1] + delta[:-2]
        loss = loss + smooth * acc.pow(2).sum() + stay * delta.pow(2).sum()
        loss.backward()
        opt.step()
    with torch.no_grad():
        out = base + (_fk(root, dirs0 + (dirs - dirs0) * free, lengths, levels) - base) * ramp
    result = j0.copy()
    result[f0:f1] = out.numpy()
    return result.astype(np.float32)
