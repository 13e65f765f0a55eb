"""The rules a grid's pose codes put on a body's limbs, and their solve (pose_conform.py's core).

The limbs are the codebook's angle categories' joint chains (root, middle, end; the end's
followers are the joints below it). Every category that names a limb's middle joint, end or
follower is a rule on that joint, by the shape its measure takes (``SHAPES``): a distance is a
shell about the other joint, a relative position a slab across the body's heading axis, a height
a slab across the vertical, an orientation a tilt towards or away from the vertical; the limb's
own bend is a shell about its root (the law of cosines). ``solve`` finds the joints that keep
them on each sampled frame (averaged projections, the worst contradicting rule of each joint
group giving way round by round). The rows are read once per codebook (``Layout``); per grid
only the levels' bounds are gathered.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from .codebook import Codebook
from .posecodes import measure_frames


@dataclass(frozen=True)
class Limb:
    """A two-bone limb read off an angle category (joint indices into the parser's points)."""
    category: int
    root: int
    mid: int
    end: int
    followers: tuple[int, ...]     # joints below the end, carried along with it

    @property
    def carried(self) -> tuple[int, ...]:
        return (self.end,) + self.followers


def limbs(codebook: Codebook) -> tuple[Limb, ...]:
    """One Limb per angle category whose three joints are a chain of the skeleton."""
    parents = codebook.skeleton.parents
    out = []
    for c in codebook.categories:
        if c.type.measure != "angle":
            continue
        r, m, e = (codebook.joint_names.index(j) for j in c.joints)
        if max(r, m, e) >= len(parents) or parents[e] != m or parents[m] != r:
            continue
        out.append(Limb(c.id, r, m, e, _below(e, parents)))
    return tuple(out)


def _below(top: int, parents) -> tuple[int, ...]:
    """The joints under ``top`` in the tree, in index order (parents precede children)."""
    under: set[int] = set()
    for k, p in enumerate(parents):
        if p == top or p in under:
            under.add(k)
    return tuple(sorted(under))


# ----------------------------------------------------------------------------------------------
# Projections of a moving joint (R, S, 3) into its rule's range, one range per code step


@dataclass(frozen=True)
class Bounds:
    lo: np.ndarray                 # (S,) lowest allowed measurement (-inf: none)
    hi: np.ndarray                 # (S,) highest


def level_bounds(cuts, levels: np.ndarray, margin) -> Bounds:
    """Each step's level range (cuts[k-1], cuts[k]], shrunk by ``margin`` (scalar or (S,)) at
    each finite cut (by at most a quarter of the level's width), so the re-parse lands inside."""
    c = np.asarray(cuts, np.float64)
    lo = np.concatenate([[-np.inf], c])[levels]
    hi = np.concatenate([c, [np.inf]])[levels]
    m = np.minimum(margin, np.where(np.isfinite(hi - lo), (hi - lo) / 4, np.inf))
    return Bounds(lo + m, hi - m)


def _shell(pm, po, lo, hi, normal):
    """pm moved radially so that |pm - po| lies in [lo, hi]."""
    d = pm - po
    r = np.linalg.norm(d, axis=-1)
    want = np.clip(r, np.maximum(lo, 0.0), hi)
    return po + d * (want / np.maximum(r, 1e-9))[..., None]


def _slab(pm, po, lo, hi, normal):
    """pm moved along the unit normal so that (pm - po) . normal lies in [lo, hi]."""
    v = ((pm - po) * normal).sum(-1)
    return pm + (np.clip(v, lo, hi) - v)[..., None] * normal


def _tilt(pm, po, lo, hi, normal):
    """pm turned about po in their vertical plane (distance kept) so that the segment's angle
    to the vertical (undirected, degrees) lies in [lo, hi]."""
    d = pm - po
    r = np.linalg.norm(d, axis=-1, keepdims=True)
    flat = np.linalg.norm(d[..., [0, 2]], axis=-1)
    tilt = np.degrees(np.arctan2(flat, np.abs(d[..., 1])))
    want = np.radians(np.clip(tilt, lo, hi))
    h = np.where(flat[..., None] > 1e-6, d * [1.0, 0.0, 1.0] / np.maximum(flat, 1e-9)[..., None],
                 normal)                       # a vertical segment leans forward
    up = np.where(d[..., 1] < 0, -1.0, 1.0)[..., None] * [0.0, 1.0, 0.0]
    new = po + (np.sin(want)[..., None] * h + np.cos(want)[..., None] * up) * r
    return np.where((np.abs(np.degrees(want) - tilt) < 1e-9)[..., None], pm, new)


@dataclass(frozen=True)
class Shape:
    """How a category of one measure binds a moving joint."""
    margin: float                  # pulled this far inside the level, in the measure's unit
    project: Callable[..., np.ndarray]   # (pm, po, lo, hi, normal) (R, S, 3) -> target of pm
    normal: str                    # what ``normal`` is: the type's heading axis, up, or forward
    signed: bool                   # swapping the joints negates the measurement


# measure -> shape; measures not here (the trajectory) are left to the network, and "angle"
# binds the limb's own end through the law of cosines (``_bend_bounds``)
SHAPES: dict[str, Shape] = {
    "distance": Shape(0.015, _shell, "forward", False),
    "offset": Shape(0.015, _slab, "axis", True),
    "height": Shape(0.01, _slab, "up", False),
    "orientation": Shape(2.0, _tilt, "forward", False),
}
BEND_MARGIN = 2.0           # degrees inside a bend level


@dataclass
class Rules:
    """The rules of one shape: rule r moves joint me[r] towards keeping its category's level
    with the joint other[r] (-1: the floor, the points' last row) where it stands; all (R,),
    (R, S) or (R, S, 3)."""
    shape: Shape
    category: np.ndarray
    me: np.ndarray
    other: np.ndarray
    weight: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    normal: np.ndarray             # (R, S, 3) the slab's normal, or a vertical segment's lean

    def targets(self, p: np.ndarray) -> np.ndarray:
        """(R, S, 3) where each rule wants its joint on each step."""
        return self.shape.project(p[self.me], p[self.other], self.lo, self.hi, self.normal)


# Shape.normal -> (basis (S, 3, 3), axis (R,), sign (R,)) -> (R, S, 3)
NORMALS: dict[str, Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]] = {
    "axis": lambda basis, axis, sign: basis[:, axis].transpose(1, 0, 2) * sign[:, None, None],
    "up": lambda basis, axis, sign: np.broadcast_to([0.0, 1.0, 0.0], (len(axis), len(basis), 3)),
    "forward": lambda basis, axis, sign: np.broadcast_to(basis[None, :, 2], (len(axis), len(basis), 3)),
}


def _margin(margin: float, now: np.ndarray, levels: np.ndarray, broken: np.ndarray):
    """(S,) the margin kept inside the level: all of it where the category's code is broken, a
    share of it where the code holds on a step that moves anyway (``broken`` (S,): some code
    of the step is), a hair where nothing on the step is broken, so such a step stays as it is."""
    return np.where(now != levels, margin, np.where(broken, HELD * margin, HAIR))


HELD = 0.25                 # share of the margin kept inside a level that holds on a moving step
HAIR = 1e-6                 # inside a level on a step whose codes all hold (the measure's unit)


@dataclass(frozen=True)
class Layout:
    """The rules of one shape that a codebook's rows give (the same for every grid)."""
    shape: Shape
    category: np.ndarray           # (R,) category of each rule
    me: np.ndarray                 # (R,) the joint it moves
    other: np.ndarray              # (R,) the joint it is measured against
    sign: np.ndarray               # (R,) -1 where ``me`` is the category's second joint
    axis: np.ndarray               # (R,) heading axis of a relative position
    weight: np.ndarray             # (R,) 1/2 where ``other`` moves too
    lower: np.ndarray              # (R, levels) each level's lower edge (-inf for the first)
    upper: np.ndarray              # (R, levels) and upper edge (inf for the last)


@lru_cache(maxsize=8)
def _layouts(codebook: Codebook, parts: tuple[Limb, ...]) -> tuple[Layout, ...]:
    group = _groups(parts)[1]
    width = int(codebook.sizes.max())
    out = []
    for measure, shape in SHAPES.items():
        rows = []
        for c in codebook.categories:
            if c.type.measure != measure:
                continue
            idx = [codebook.joint_names.index(j) for j in c.joints] + [-1]
            cuts = np.asarray(c.type.cuts, np.float64)
            lower = np.full(width, np.inf)
            upper = np.full(width, np.inf)
            lower[:len(cuts) + 1] = np.concatenate([[-np.inf], cuts])
            upper[:len(cuts) + 1] = np.concatenate([cuts, [np.inf]])
            for me, other, sign in ((idx[0], idx[1], 1.0), (idx[1], idx[0], -1.0)):
                if me not in group or (other in group and group[other] == group[me]) or (other < 0 and sign < 0):
                    continue
                rows.append((c.id, me, other, sign if shape.signed else 1.0, c.type.axis or 0,
                             0.5 if other in group else 1.0, lower, upper))
        if rows:
            cols = list(zip(*rows))
            out.append(Layout(shape, *(np.array(col) for col in cols)))
    return tuple(out)


def _groups(parts: tuple[Limb, ...]) -> tuple[list[tuple[int, ...]], dict[int, int]]:
    """The joint groups that move as one (each middle joint; each end with its followers) and
    the group of every moving joint."""
    groups = [(limb.mid,) for limb in parts] + [limb.carried for limb in parts]
    return groups, {k: g for g, members in enumerate(groups) for k in members}


def build_rules(codebook: Codebook, levels: np.ndarray, now: np.ndarray, broken: np.ndarray,
                parts: tuple[Limb, ...], floor: np.ndarray, basis: np.ndarray) -> list[Rules]:
    """Every category that names a moving joint, as rules (module doc), grouped by shape;
    ``now`` (S, K) the levels the frames show before any move, ``broken`` (S,) the steps where
    one of them is not the grid's; ``floor`` (P, S) the points' heights before any move;
    ``basis`` (S, 3, 3) each step's heading frame."""
    out = []
    for lay in _layouts(codebook, parts):
        want = levels[:, lay.category].T                                      # (R, S)
        rows = np.arange(len(want))[:, None]
        lo, hi = lay.lower[rows, want], lay.upper[rows, want]
        span = np.where(np.isfinite(hi - lo), (hi - lo) / 4, np.inf)
        m = np.minimum(_margin(lay.shape.margin, now[:, lay.category].T, want, broken[None]), span)
        out.append(Rules(lay.shape, lay.category, lay.me, lay.other, lay.weight, lo + m, hi - m,
                         NORMALS[lay.shape.normal](basis, lay.axis, lay.sign)))
    # and no moving joint under the floor (or lower than it already is)
    moving = np.array(sorted(_groups(parts)[1]))
    ones = np.ones(len(moving))
    out.append(Rules(SHAPES["height"], np.full(len(moving), -1), moving, np.full(len(moving), -1), ones,
                     np.minimum(floor[moving], 0.0), np.full(floor[moving].shape, np.inf),
                     NORMALS["up"](basis, moving, ones)))
    return out


def bend_bounds(limb: Limb, levels: np.ndarray, now: np.ndarray, broken: np.ndarray, cuts,
                 p: np.ndarray) -> Bounds:
    """The limb's bend level as a range of root-to-end distances (law of cosines)."""
    b = level_bounds(cuts, levels, _margin(BEND_MARGIN, now, levels, broken))
    u = np.linalg.norm(p[limb.mid] - p[limb.root], axis=-1)
    v = np.linalg.norm(p[limb.end] - p[limb.mid], axis=-1)

    def reach(deg):
        cos = np.cos(np.radians(np.clip(deg, 0.0, 180.0)))
        return np.sqrt(np.maximum(u * u + v * v - 2 * u * v * cos, 0.0))
    return Bounds(reach(b.lo), reach(b.hi))


@dataclass(frozen=True)
class LimbSet:
    """The limbs' joints as index arrays, to put them all back together at once."""
    root: np.ndarray               # (n,)
    mid: np.ndarray
    end: np.ndarray
    follower: np.ndarray           # (F,) joints carried by an end ...
    carrier: np.ndarray            # (F,) ... and the limb (0..n-1) whose end carries each

    @classmethod
    def of(cls, parts: tuple[Limb, ...]) -> LimbSet:
        fol = [(k, i) for i, limb in enumerate(parts) for k in limb.followers]
        return cls(np.array([x.root for x in parts]), np.array([x.mid for x in parts]),
                   np.array([x.end for x in parts]), np.array([k for k, _ in fol], dtype=np.intp),
                   np.array([i for _, i in fol], dtype=np.intp))


def _keep_limbs(p: np.ndarray, ls: LimbSet, bend: Bounds, lengths: tuple[np.ndarray, np.ndarray],
                held: np.ndarray) -> None:
    """Each limb's end within its bend's reach of the root, then both bones at their lengths
    (the middle joint about the root, the end with its followers about the middle), in place;
    bend, lengths and ``held`` (ends that stay: the middle joint only swings about the
    root-to-end axis there) are (n, S)."""
    end0 = p[ls.end]
    end = _shell(end0, p[ls.root], bend.lo, bend.hi, None)
    mid = _shell(p[ls.mid], p[ls.root], lengths[0], lengths[0], None)
    for _ in range(2):                  # onto the circle where both bones keep their lengths
        mid = np.where(held[..., None], _shell(_shell(mid, end0, lengths[1], lengths[1], None),
                                               p[ls.root], lengths[0], lengths[0], None), mid)
    p[ls.mid] = mid
    end = np.where(held[..., None], end0, _shell(end, mid, lengths[1], lengths[1], None))
    p[ls.end] = end
    p[ls.follower] += (end - end0)[ls.carrier]


# ----------------------------------------------------------------------------------------------
# The solve


@dataclass(frozen=True)
class ConformConfig:
    iterations: int = 8            # sweeps of averaged projections per round
    rounds: int = 3                # solves, each giving up the worst contradicting rules
    relax: float = 2.0             # over-relaxation of each sweep's mean move (averaged projections creep)
    tolerance: float = 1e-3        # m (or degrees) a rule may still be off when solved


def points_of(frames: np.ndarray, codebook: Codebook) -> np.ndarray:
    """(S, J, 3) -> (J + V, S, 3) with the codebook's virtual joints appended."""
    p = frames.transpose(1, 0, 2)
    virtual = [p[list(ix)].mean(axis=0) for ix in codebook.virtual_index]
    return np.concatenate([p] + [v[None] for v in virtual]) if virtual else p.copy()


@lru_cache(maxsize=8)
def _static_part(codebook: Codebook) -> tuple[list, Codebook]:
    """The categories this pass reads (one frame each) and a codebook of them alone."""
    static = [c for c in codebook.categories if c.type.measure in SHAPES or c.type.measure == "angle"]
    return static, Codebook([c.row for c in static], codebook.types, codebook.skeleton,
                            codebook.virtual_joints, codebook.body_parts)


def levels_of(frames: np.ndarray, codebook: Codebook) -> np.ndarray:
    """(S, K) the static categories' levels of sampled frames (S, J, 3); -1 for temporal ones."""
    static, sub = _static_part(codebook)
    m = measure_frames(np.asarray(frames, np.float32), sub)                  # (S, K')
    out = np.full((len(frames), codebook.num_categories), -1, np.int64)
    for k, c in enumerate(static):
        out[:, c.id] = c.type.quantize(m[:, k])
    return out


def solve(codebook: Codebook, levels: np.ndarray, frames: np.ndarray, basis: np.ndarray,
          parts: tuple[Limb, ...], frozen: np.ndarray, config: ConformConfig) -> np.ndarray:
    """(P, S, 3) displacements of the parser's points on the sampled frames (S, J, 3) that keep
    the codes (module doc); ``frozen`` (len(parts), S) bool: limbs that stay on a step.

    Averaged projections: every sweep moves each joint group by the mean of what its violated
    rules ask, then puts the limbs back together. Where the rules contradict each other (the
    fixed joints are not where the source had them), a round gives up each group's worst rule
    on each step and solves again, so as many codes as possible hold rather than none quite."""
    points = points_of(np.asarray(frames, np.float64), codebook)
    p0 = np.concatenate([points, np.zeros((1,) + points.shape[1:])])         # the floor's origin last
    s = p0.shape[1]
    groups, group = _groups(parts)
    still = np.concatenate([np.zeros_like(frozen), frozen])                   # (G, S): planted knees swing
    now = levels_of(frames, codebook)
    broken = ((now != levels) & (now >= 0)).any(axis=1)                       # (S,)
    rules = build_rules(codebook, levels, now, broken, parts, p0[..., 1], basis)
    ls = LimbSet.of(parts)
    lengths = (np.linalg.norm(p0[ls.mid] - p0[ls.root], axis=-1), np.linalg.norm(p0[ls.end] - p0[ls.mid], axis=-1))
    bends = [bend_bounds(limb, levels[:, limb.category], now[:, limb.category], broken,
                          codebook.categories[limb.category].type.cuts, p0)
             for limb in parts]
    bend = Bounds(np.where(frozen, 0.0, [b.lo for b in bends]), np.where(frozen, np.inf, [b.hi for b in bends]))
    members = [np.array(m) for m in groups]
    gid = [np.array([group[k] for k in r.me]) for r in rules]
    scatter = [np.eye(len(groups))[g].T for g in gid]                          # (G, R) one-hot each
    active = [~still[g] for g in gid]                                         # (R, S) each
    owner = np.concatenate(gid)
    owned = [np.flatnonzero(owner == g) for g in range(len(groups))]       # each group's rules
    splits = np.cumsum([len(g) for g in gid])[:-1]
    p = p0
    for _ in range(config.rounds):
        p = p0.copy()
        for _ in range(config.iterations):
            move = np.zeros((len(groups), s, 3))
            count = np.zeros((len(groups), s))
            for r, to, on in zip(rules, scatter, active):
                d = (r.targets(p) - p[r.me]) * (r.weight[:, None] * on)[..., None]
                move += np.einsum("gr,rsc->gsc", to, d)
                count += to @ (on & (np.abs(d).max(-1) > 1e-6))
            step = config.relax * move / np.maximum(count, 1)[..., None]
            for g, m in enumerate(members):
                p[m] += step[g][None]
            _keep_limbs(p, ls, bend, lengths, frozen)
            if np.abs(step).max() < 1e-4:   # settled (0.1 mm)
                break
        res = np.concatenate([np.where(on, np.linalg.norm(r.targets(p) - p[r.me], axis=-1), 0.0)
                              for r, on in zip(rules, active)])                   # (R, S)
        if not (res > config.tolerance).any():
            break
        drop = np.zeros(res.shape, bool)
        for rows in owned:                 # each group's worst rule on each step gives way
            if len(rows):
                k = res[rows].argmax(axis=0)
                worst = res[rows[k], np.arange(s)]
                drop[rows[k], np.arange(s)] = worst > config.tolerance
        active = [a & ~d for a, d in zip(active, np.split(drop, splits))]
    return (p - p0)[:-1]
