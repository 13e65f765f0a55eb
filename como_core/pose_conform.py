"""Holding decoded poses to the grid's pose codes: a code-conformance pass after the network.

On content it has rarely seen (kicks, spins, another lab's captures) the decoder gets the
coarse pose right and the fine codes wrong: a knee at 130 degrees where the grid says 110, a
hand 0.42 m from the shoulder where it says 0.3-0.4. ``conform_poses`` moves each limb on every
code step whose codes it breaks to a pose that keeps them, and puts the limb there by two-bone
IK: bone lengths are kept and the elbow or knee bends in a plane of its own.

Everything comes from the codebook's rows. The limbs are the angle categories' joint chains
(root, middle, end); an end's followers are the joints below it (the foot). Every category that
names a limb's middle joint, end or follower becomes a rule on that joint by the shape its
measure takes (``SHAPES``): a distance is a shell about the other joint, a relative position a
slab across the body's heading axis, a height a slab across the vertical, an orientation a tilt
towards or away from the vertical; the limb's own bend is a shell about its root (the law of
cosines). The rules are solved together on the frames the parser reads, from where the network
put the joints, by averaged projections; where they contradict each other (the torso is the
network's, and the source's codes need not fit together on it) each joint group's worst rule
gives way and the solve goes on without it (``solve``). A rule of a code that holds keeps a hair inside
its level, so a step whose codes all hold is not moved. A rule between two moving joints (hand
vs hand) moves each by half.

Feet: a foot the network planted (physics.contacts) stays, its knee only swinging about the
hip-ankle axis; a planted leg whose bend is broken bends as a standing person's does, by the
whole body going down or up (``stance_drop``) while the foot stays. No joint is put below the
floor. Hips and shoulders move only with that stance, straight up or down, so the heading, the
path and every heading-frame measurement stay the network's.

The corrections found on the sampled frames are spread to the frames between them by a monotone
cubic (PCHIP) in the body's heading frame, so each sampled frame gets exactly its solved pose.
"""

from __future__ import annotations

import numpy as np

from .canonical import facing_directions
from .codebook import Codebook
from .editing.motion.footing import two_bone
from .editing.motion.physics import contacts, foot_joints
from .pose_rules import ConformConfig, Limb, LimbSet, bend_bounds, levels_of, limbs, points_of, solve
from .posecodes import OFFSET, sample_indices
from .units import STEP

__all__ = ["ConformConfig", "conform_poses", "limbs", "stance_drop"]


def _heading_basis(joints: np.ndarray, codebook: Codebook) -> np.ndarray:
    """(T, 3, 3) rows: left, up, forward of each frame (as the parser's heading frame)."""
    fwd = facing_directions(joints, codebook.skeleton)
    left = np.stack([fwd[:, 2], np.zeros(len(fwd)), -fwd[:, 0]], axis=-1)
    return np.stack([left, np.broadcast_to([0.0, 1.0, 0.0], fwd.shape), fwd], axis=1)


def _smooth_between(t: np.ndarray, index: np.ndarray, values: np.ndarray) -> np.ndarray:
    """(S, D) values on the sampled frames -> (T, D) on frames t: through every sampled value,
    with a continuous velocity and no overshoot between them (monotone cubic, PCHIP), held
    before the first and after the last."""
    if len(index) < 2:
        return np.repeat(values[:1], len(t), axis=0)
    return pchip(index, values, np.clip(t, index[0], index[-1]))


def _pchip_slopes(h: np.ndarray, delta: np.ndarray) -> np.ndarray:
    """(S, D) knot slopes of the Fritsch-Carlson monotone cubic (SciPy's PchipInterpolator):
    weighted harmonic means inside, zero at a local extremum, a shape-preserving end formula."""
    if len(delta) == 1:
        return np.repeat(delta, 2, axis=0)
    d = np.zeros((len(delta) + 1, delta.shape[1]))
    w1 = (2 * h[1:] + h[:-1])[:, None]
    w2 = (h[1:] + 2 * h[:-1])[:, None]
    same = np.sign(delta[:-1]) * np.sign(delta[1:]) > 0
    with np.errstate(divide="ignore", invalid="ignore"):
        d[1:-1] = np.where(same, (w1 + w2) / (w1 / delta[:-1] + w2 / delta[1:]), 0.0)
    for end, h0, h1, m0, m1 in ((0, h[0], h[1], delta[0], delta[1]), (-1, h[-1], h[-2], delta[-1], delta[-2])):
        e = ((2 * h0 + h1) * m0 - h0 * m1) / (h0 + h1)
        e = np.where(np.sign(e) != np.sign(m0), 0.0, e)
        d[end] = np.where((np.sign(m0) != np.sign(m1)) & (np.abs(e) > 3 * np.abs(m0)), 3 * m0, e)
    return d


def pchip(x: np.ndarray, y: np.ndarray, t: np.ndarray) -> np.ndarray:
    """(S,) increasing knots, (S, D) values -> (T, D) at t within [x[0], x[-1]]: SciPy's
    PchipInterpolator, written out because importing scipy.interpolate costs `como generate`
    about 0.35 s of start-up (tests/test_pose_conform.py checks it against SciPy's)."""
    x, y, t = np.asarray(x, np.float64), np.asarray(y, np.float64), np.asarray(t, np.float64)
    h = np.diff(x)
    d = _pchip_slopes(h, np.diff(y, axis=0) / h[:, None])
    i = np.clip(np.searchsorted(x, t, side="right") - 1, 0, len(x) - 2)
    s = ((t - x[i]) / h[i])[:, None]
    hi = h[i][:, None]
    return ((2 * s**3 - 3 * s**2 + 1) * y[i] + (s**3 - 2 * s**2 + s) * hi * d[i]
            + (-2 * s**3 + 3 * s**2) * y[i + 1] + (s**3 - s**2) * hi * d[i + 1])


def _spread(delta: np.ndarray, index: np.ndarray, basis_s: np.ndarray,
            basis_t: np.ndarray) -> np.ndarray:
    """(P, S, 3) world displacements on the sampled frames -> (P, T, 3) on every frame, smooth
    between them in the heading frame and held before the first and after the last."""
    local = np.einsum("sij,psj->spi", basis_s, delta)                        # (S, P, 3)
    t = np.arange(len(basis_t))
    spread = _smooth_between(t, index, local.reshape(len(index), -1)).reshape(len(t), *local.shape[1:])
    return np.einsum("tji,tpj->pti", basis_t, spread)                       # back to world


def _apply(joints: np.ndarray, ls: LimbSet, mid: np.ndarray, end: np.ndarray, bend: np.ndarray) -> None:
    """Every limb moved at once, in place, by two-bone IK so that its end moves by ``end``
    (T, n, 3) and its middle joint towards its own move ``mid`` (bone lengths kept); ``bend``
    (T, n, 3) is the way the middle joint goes where the limb is straight (no bending plane of
    its own). A frame (between the solved ones) where that would put a limb's joint under the
    floor takes a smaller share of that limb's move, or none. (The limbs share no joint.)"""
    todo = (np.abs(end).max(axis=-1) > 1e-7) | (np.abs(mid).max(axis=-1) > 1e-7)   # (T, n)
    for share in SHARES:
        if not todo.any():
            return
        root, m, e = joints[:, ls.root], joints[:, ls.mid], joints[:, ls.end]
        pole = m + share * mid
        target = e + share * end
        axis = target - root
        axis = axis / np.linalg.norm(axis, axis=-1, keepdims=True).clip(1e-9)
        side = (pole - root) - ((pole - root) * axis).sum(-1, keepdims=True) * axis
        pole = np.where(np.linalg.norm(side, axis=-1, keepdims=True) < 0.01, pole + 0.1 * bend, pole)
        new_mid, new_end = two_bone(root, m, e, target, pole)
        carried = joints[:, ls.follower] + (new_end - e)[:, ls.carrier]
        floor = lambda before: np.minimum(before[..., 1], 0.0) - 1e-6       # noqa: E731
        under = (new_mid[..., 1] < floor(m)) | (new_end[..., 1] < floor(e))
        sunk = carried[..., 1] < floor(joints[:, ls.follower])
        np.logical_or.at(under.T, ls.carrier, sunk.T)                         # a follower sunk: its limb's
        ok = todo & ~under                                                    # (T, n)
        joints[:, ls.mid] = np.where(ok[..., None], new_mid, m)
        joints[:, ls.end] = np.where(ok[..., None], new_end, e)
        joints[:, ls.follower] = np.where(ok[:, ls.carrier, None], carried, joints[:, ls.follower])
        todo &= under


SHARES = (1.0, 0.5, 0.25)   # of a frame's move tried in turn where the whole would go under the floor


def _bend_direction(joints: np.ndarray, ls: LimbSet, basis_t: np.ndarray) -> np.ndarray:
    """(T, n, 3) each limb's mean bending direction over the clip (in the heading frame), per frame."""
    root, mid, end = joints[:, ls.root], joints[:, ls.mid], joints[:, ls.end]
    axis = end - root
    axis = axis / np.linalg.norm(axis, axis=-1, keepdims=True).clip(1e-9)
    side = (mid - root) - ((mid - root) * axis).sum(-1, keepdims=True) * axis
    mean = np.einsum("tij,tnj->ni", basis_t, side)
    mean = mean / np.linalg.norm(mean, axis=-1, keepdims=True).clip(1e-9)
    return np.einsum("tji,nj->tni", basis_t, mean)


def stance_drop(frames: np.ndarray, grid: np.ndarray, parts: tuple[Limb, ...], planted: np.ndarray,
                codebook: Codebook, now: np.ndarray | None = None) -> np.ndarray:
    """(S,) how far to lower the body (m, negative: raise it) on each sampled frame (S, J, 3) so
    that the planted legs (``planted`` (limbs, S)) bend as their codes say, their feet staying:
    with the foot fixed a knee bends only as the hip comes down. Each planted leg allows an
    interval of drops (its bend level as a hip-to-ankle distance); a step takes the drop nearest
    0 in all of them, or where they do not meet the smallest that satisfies one leg, and none
    where nothing is broken."""
    p = points_of(np.asarray(frames, np.float64), codebook)
    s = p.shape[1]
    now = levels_of(frames, codebook) if now is None else now                # (S, K) the frames' levels
    los, his, need = [], [], np.zeros(s, bool)
    for limb, on in zip(parts, planted):
        if not on.any():
            continue
        cat = codebook.categories[limb.category]
        b = bend_bounds(limb, grid[:, cat.id], now[:, cat.id], np.ones(s, bool), cat.type.cuts, p)
        gap = p[limb.root] - p[limb.end]
        flat2 = (gap[:, [0, 2]] ** 2).sum(-1)
        top = np.sqrt(np.maximum(b.hi ** 2 - flat2, 0.0))
        bottom = np.sqrt(np.maximum(b.lo ** 2 - flat2, 0.0))
        reach = on & (b.hi ** 2 >= flat2)
        los.append(np.where(reach, np.maximum(gap[:, 1] - top, -MAX_DROP), np.where(on, np.inf, -np.inf)))
        his.append(np.where(reach, np.minimum(gap[:, 1] - bottom, MAX_DROP), np.where(on, -np.inf, np.inf)))
        need |= on & (now[:, cat.id] != grid[:, cat.id])
    if not los:
        return np.zeros(s)
    lo, hi = np.array(los), np.array(his)                                   # (legs, S)
    both = np.where(lo.max(0) <= hi.min(0), np.clip(0.0, lo.max(0), hi.min(0)), np.nan)
    one = np.where(lo <= hi, np.clip(0.0, lo, hi), np.inf)                  # each leg alone
    alone = np.take_along_axis(one, np.abs(one).argmin(0)[None], 0)[0]
    drop = np.where(np.isnan(both), np.where(np.isfinite(alone), alone, 0.0), both)
    return np.where(need, drop, 0.0)


MAX_DROP = 0.3              # m the stance may lower or raise the body


def _lower(joints: np.ndarray, drop: np.ndarray, parts: tuple[Limb, ...], planted: np.ndarray) -> np.ndarray:
    """(T, J, 3) lowered by drop (T,), each leg's end put back (two-bone IK) where its foot is
    planted (``planted`` (limbs, T)) or would go under the floor. No frame is lowered further
    than its lowest other joint stands above the floor (a knee or a hand on the ground), and a
    frame whose legs would still put a joint under it keeps its place."""
    ends = [k for limb in parts for k in limb.carried]
    others = [k for k in range(joints.shape[1]) if k not in ends]
    drop = np.minimum(drop, np.maximum(joints[:, others, 1], 0.0).min(axis=1))
    out = joints.copy()
    out[..., 1] -= drop[:, None]
    for limb, on in zip(parts, planted):
        keep = on | (out[:, limb.end, 1] < np.minimum(joints[:, limb.end, 1], 0.0))
        if not (keep & (drop != 0)).any():
            continue
        rows = np.flatnonzero(keep & (drop != 0))
        j = out[rows]
        new_mid, new_end = two_bone(j[:, limb.root], j[:, limb.mid], j[:, limb.end],
                                    joints[rows, limb.end], j[:, limb.mid])
        j[:, list(limb.followers)] += (new_end - j[:, limb.end])[:, None]
        j[:, limb.mid], j[:, limb.end] = new_mid, new_end
        out[rows] = j
    under = (out[..., 1] < np.minimum(joints[..., 1], 0.0) - 1e-6).any(axis=1)
    out[under] = joints[under]
    return out


def conform_poses(joints: np.ndarray, levels: np.ndarray, codebook: Codebook,
                  config: ConformConfig = ConformConfig()) -> np.ndarray:
    """Decoded joints (T, J, 3) with every limb held to the codes of the grid (L, K) it was
    decoded from (module doc). A codebook without limbs returns the joints as they are."""
    parts = limbs(codebook)
    if not parts or len(joints) < 1:
        return joints
    out = np.asarray(joints, np.float64).copy()
    grid = np.asarray(levels)
    index = sample_indices(len(out), STEP, OFFSET)[:len(grid)]
    grid = grid[:len(index)]
    feet = list(foot_joints(codebook.skeleton))
    basis_t = _heading_basis(out, codebook)
    planted_t = contacts(out, codebook.skeleton)                              # (T, F)
    on_floor = np.array([planted_t[:, [feet.index(k) for k in limb.carried if k in feet]].any(axis=1)
                         for limb in parts])                                  # (limbs, T)
    frozen = on_floor[:, index]
    now = levels_of(out[index], codebook)
    drop = stance_drop(out[index], grid, parts, frozen, codebook, now)
    if drop.any():
        out = _lower(out, _smooth_between(np.arange(len(out)), index, drop[:, None])[:, 0], parts, on_floor)
        now = levels_of(out[index], codebook)
    delta = solve(codebook, grid, out[index], basis_t[index], parts, frozen, config, now)
    ls = LimbSet.of(parts)
    moving = np.concatenate([ls.mid, ls.end])
    spread = _spread(delta[moving], index, basis_t[index], basis_t).transpose(1, 0, 2)   # (T, 2n, 3)
    _apply(out, ls, spread[:, :len(parts)], spread[:, len(parts):], _bend_direction(out, ls, basis_t))
    return out.astype(np.asarray(joints).dtype)
