"""The rules a grid's pose codes put on a body's limbs, and their solve (pose_conform.py's core).

The limbs are the codebook's angle categories' joint chains (root, middle, end; the end's
followers are the joints below it). Every category that names a limb's middle joint, end or
follower is a rule on that joint, by the shape its measure takes (``SHAPES``): a distance is a
shell about the other joint, a relative position a slab across the body's heading axis, a height
a slab across the vertical, an orientation a tilt towards or away from the vertical; the limb's
own bend is a shell about its root (the law of cosines), held exactly by closing the limb after
every sweep. ``solve`` finds the joints that keep them on each sampled frame (averaged
projections, the worst contradicting rule of each joint group giving way round by round, each
round going on from the last). The rows are read once per codebook into one table
(``rule_table``), so a sweep is one numpy call per projection for every rule of the body; per
grid only the levels' bounds are gathered.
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


@lru_cache(maxsize=8)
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


# The solve keeps its vectors component first, (3, n, S): numpy broadcasts an (n, S) factor over
# a leading axis of 3 several times faster than over a trailing one, and a dot product is one
# einsum over contiguous planes (measured: ~5 against ~20 us per call on the rules' arrays).

def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(3, n, S) . (3, n, S) -> (n, S)."""
    return np.einsum("irs,irs->rs", a, b)


def _length(d: np.ndarray) -> np.ndarray:
    return np.sqrt(_dot(d, d))


def _clip(x: np.ndarray, lo, hi) -> np.ndarray:
    """np.clip as two ufunc calls (np.clip's own checks cost several times more on these sizes)."""
    return np.minimum(np.maximum(x, lo), hi)


# Each projection takes the rules' segments d = me - other (3, R, S), their limits (R, S) in the
# projection's own terms (Shape.limits) and normals (3, R, S), and returns how far to move ``me``.

def _shell(d, lo, hi, normal):
    """The move that puts |d| in [lo, hi] (lo >= 0), along d."""
    r = _length(d)
    return d * ((_clip(r, lo, hi) - r) / np.maximum(r, 1e-9))


def _slab(d, lo, hi, normal):
    """The move along the unit normal that puts d . normal in [lo, hi]."""
    v = _dot(d, normal)
    return normal * (_clip(v, lo, hi) - v)


def _tilt(d, lo, hi, normal):
    """The turn of d in its vertical plane (length kept) that puts the cosine of its angle to
    the vertical (undirected) in [lo, hi]; a vertical segment leans along ``normal``."""
    f2 = d[0] * d[0] + d[2] * d[2]
    f = np.sqrt(f2)
    r = np.sqrt(f2 + d[1] * d[1])
    c = np.abs(d[1]) / np.maximum(r, 1e-9)
    want = _clip(c, lo, hi)
    level = np.sqrt(1.0 - want * want) * r / np.maximum(f, 1e-9)    # the horizontal part's new length / f
    lean = f <= 1e-6
    h = d * level
    if lean.any():
        h = np.where(lean, normal * (np.sqrt(1.0 - want * want) * r), h)
    h[1] = np.copysign(want * r, d[1])
    return np.where(want != c, h - d, 0.0)


def _tilt_limits(lo, hi):
    """Degrees from the vertical -> cosines (a larger angle, a smaller cosine)."""
    return np.cos(np.radians(np.clip(hi, 0.0, 90.0))), np.cos(np.radians(np.clip(lo, 0.0, 90.0)))


def _same(lo, hi):
    return lo, hi


@dataclass(frozen=True)
class Shape:
    """How a category of one measure binds a moving joint."""
    margin: float                  # pulled this far inside the level, in the measure's unit
    project: Callable[..., np.ndarray]   # (d, lo, hi, normal) (R, S, 3) -> move of the joint
    normal: str                    # what ``normal`` is: the type's heading axis, up, or forward
    signed: bool                   # swapping the joints negates the measurement
    limits: Callable[..., tuple] = _same   # a level's range (lo, hi) in project's own terms


# measure -> shape; measures not here (the trajectory) are left to the network, and "angle"
# binds the limb's own end through the law of cosines (``_bend_bounds``)
SHAPES: dict[str, Shape] = {
    "distance": Shape(0.015, _shell, "forward", False, lambda lo, hi: (np.maximum(lo, 0.0), hi)),
    "offset": Shape(0.015, _slab, "axis", True),
    "height": Shape(0.01, _slab, "up", False),
    "orientation": Shape(2.0, _tilt, "forward", False, _tilt_limits),
}
BEND_MARGIN = 2.0           # degrees inside a bend level


# Shape.normal -> which row of a step's heading frame (left, up, forward) a rule's normal is;
# "axis" is the type's own heading axis, signed (swapping the joints negates the measurement)
NORMAL_ROW = {"up": 1, "forward": 2}


@dataclass(frozen=True)
class RuleTable:
    """Every rule a codebook's rows give, one row each (the same for every grid): rule r moves
    joint me[r] towards keeping its category's level with joint other[r] (-1: the floor's
    origin, the points' last row). The rows of one projection lie together (``spans``), so a
    sweep projects every rule of the body in one numpy call per projection."""
    spans: tuple[tuple[tuple[Callable, Callable], slice], ...]   # (Shape.project, .limits), rows
    category: np.ndarray           # (R,) category of each rule (-1: the floor rule of a joint)
    me: np.ndarray                 # (R,) the joint it moves
    other: np.ndarray              # (R,) the joint it is measured against
    normal: np.ndarray             # (R,) row of the heading frame its normal is (NORMAL_ROW)
    sign: np.ndarray               # (R,) -1 where ``me`` is the category's second joint
    weight: np.ndarray             # (R,) 1/2 where ``other`` moves too
    margin: np.ndarray             # (R,) its shape's margin inside a level
    lower: np.ndarray              # (R, levels) each level's lower edge (-inf for the first)
    upper: np.ndarray              # (R, levels) and upper edge (inf for the last)
    group: np.ndarray              # (R,) the joint group (``_groups``) it moves
    scatter: np.ndarray            # (G, R) one-hot: the rules of each group

    def bounds(self, levels: np.ndarray, now: np.ndarray, broken: np.ndarray,
               floor: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(R, S) lowest and highest measurement each rule allows on each step: its level shrunk
        by its margin (``_margin``), by at most a quarter of the level's width; a floor rule's
        joint no lower than the floor or than it already is. ``now`` (S, K) the levels the
        frames show before any move, ``broken`` (S,) the steps where one of them is not the
        grid's, ``floor`` (P, S) the points' heights before any move."""
        want = levels[:, self.category].T                                     # (R, S)
        rows = np.arange(len(want))[:, None]
        lo, hi = self.lower[rows, want], self.upper[rows, want]
        quarter = np.where(np.isfinite(hi - lo), (hi - lo) / 4, np.inf)
        m = np.minimum(_margin(self.margin[:, None], now[:, self.category].T, want, broken[None]), quarter)
        floor_rule = (self.category < 0)[:, None]
        lo = np.where(floor_rule, np.minimum(floor[self.me], 0.0), lo + m)
        hi = np.where(floor_rule, np.inf, hi - m)
        for (_, limits), span in self.spans:       # into each projection's own terms
            lo[span], hi[span] = limits(lo[span], hi[span])
        return lo, hi

    def moves(self, p: np.ndarray, lo: np.ndarray, hi: np.ndarray, normal: np.ndarray) -> np.ndarray:
        """(3, R, S) how far each rule wants its joint moved on each step, the points being
        p (3, P, S), lo and hi the limits ``bounds`` gives and normal (3, R, S)."""
        d = p[:, self.me] - p[:, self.other]
        out = np.empty_like(d)
        for (project, _), rows in self.spans:
            out[:, rows] = project(d[:, rows], lo[rows], hi[rows], normal[:, rows])
        return out


def _margin(margin, now: np.ndarray, levels: np.ndarray, broken: np.ndarray):
    """The margin kept inside the level: all of it where the category's code is broken, a
    share of it where the code holds on a step that moves anyway (``broken``: some code of the
    step is), a hair where nothing on the step is broken, so such a step stays as it is."""
    return np.where(now != levels, margin, np.where(broken, HELD * margin, HAIR))


HELD = 0.25                 # share of the margin kept inside a level that holds on a moving step
HAIR = 1e-6                 # inside a level on a step whose codes all hold (the measure's unit)


@lru_cache(maxsize=8)
def rule_table(codebook: Codebook, parts: tuple[Limb, ...]) -> RuleTable:
    """The codebook's rows as rules on the limbs' joints (module doc), and a floor rule for
    every moving joint (none goes under the floor, or lower than it already is)."""
    groups, group = _groups(parts)
    width = int(codebook.sizes.max())
    rows = []                      # (shape, category, me, other, normal, sign, weight, margin, lower, upper)
    for c in codebook.categories:
        shape = SHAPES.get(c.type.measure)
        if shape is None:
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
            rows.append((shape, c.id, me, other, NORMAL_ROW.get(shape.normal, c.type.axis or 0),
                         sign if shape.signed else 1.0, 0.5 if other in group else 1.0, shape.margin,
                         lower, upper))
    free = (np.full(width, -np.inf), np.full(width, np.inf))
    rows += [(SHAPES["height"], -1, k, -1, NORMAL_ROW["up"], 1.0, 1.0, 0.0, *free) for k in sorted(group)]
    kinds = [(r[0].project, r[0].limits) for r in rows]    # shapes that project alike share a call
    order = list(dict.fromkeys(kinds))                                       # first seen first
    rows = [r for _, r in sorted(zip(kinds, rows), key=lambda kr: order.index(kr[0]))]   # stable
    kinds.sort(key=order.index)
    names = ("category", "me", "other", "normal", "sign", "weight", "margin", "lower", "upper")
    cols: dict[str, np.ndarray] = {n: np.array(c) for n, c in zip(names, list(zip(*rows))[1:])}
    spans = tuple((f, slice(kinds.index(f), len(kinds) - kinds[::-1].index(f))) for f in order)
    gid = np.array([group[int(k)] for k in cols["me"]])
    return RuleTable(spans, **cols, group=gid, scatter=np.eye(len(groups))[gid].T.copy())


def _groups(parts: tuple[Limb, ...]) -> tuple[list[tuple[int, ...]], dict[int, int]]:
    """The joint groups that move as one (each middle joint; each end with its followers) and
    the group of every moving joint."""
    groups = [(limb.mid,) for limb in parts] + [limb.carried for limb in parts]
    return groups, {k: g for g, members in enumerate(groups) for k in members}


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


def _keep_limbs(p: np.ndarray, ls: LimbSet, reach: Bounds, lengths: tuple[np.ndarray, np.ndarray]) -> None:
    """Each limb put back together, in place (p: (3, P, S)): its end within ``reach`` of the
    root (its bend's range of root-to-end distances, within what the bones reach; all of it
    where the end is held), then the middle joint where both bones (``lengths``: squared, (n, S)
    each) keep their lengths, on the side the sweep moved it to (the two-bone closure: the bend
    is then exactly the one the root-to-end distance gives)."""
    root, end0 = p[:, ls.root], p[:, ls.end]
    e = end0 - root
    dist = _length(e)
    want = _clip(dist, reach.lo, reach.hi)
    u = e / np.maximum(dist, 1e-9)
    moved = want != dist
    if moved.any():
        end = np.where(moved, root + u * want, end0)
        p[:, ls.end] = end
        p[:, ls.follower] += (end - end0)[:, ls.carrier]
    a2, b2 = lengths
    side = p[:, ls.mid] - root
    side -= u * _dot(side, u)
    x = (a2 - b2 + want * want) / (2 * np.maximum(want, 1e-9))
    h = np.sqrt(np.maximum(a2 - x * x, 0.0)) / np.maximum(_length(side), 1e-9)
    p[:, ls.mid] = root + u * x + side * h


# ----------------------------------------------------------------------------------------------
# The solve


@dataclass(frozen=True)
class ConformConfig:
    iterations: int = 8            # sweeps of averaged projections in the first round
    later: int = 4                 # and in each later one (it goes on from the last round's joints)
    rounds: int = 5                # rounds, each after the first without the worst contradicting rules
    relax: float = 2.5             # over-relaxation of each sweep's mean move (averaged projections creep)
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
    ids = np.array([c.id for c in static])
    for g in sub.groups:                       # one quantize per threshold type
        out[:, ids[g.columns]] = g.type.quantize(m[:, g.columns])
    return out


def solve(codebook: Codebook, levels: np.ndarray, frames: np.ndarray, basis: np.ndarray,
          parts: tuple[Limb, ...], frozen: np.ndarray, config: ConformConfig,
          now: np.ndarray | None = None) -> np.ndarray:
    """(P, S, 3) displacements of the parser's points on the sampled frames (S, J, 3) that keep
    the codes (module doc); ``frozen`` (len(parts), S) bool: limbs that stay on a step; ``now``
    the frames' levels where the caller has them (levels_of).

    Averaged projections: every sweep moves each joint group by the mean of what its violated
    rules ask, then puts the limbs back together. Where the rules contradict each other (the
    fixed joints are not where the source had them), each joint group's worst rule on each step
    gives way and the next round goes on from where the last one left the joints, so as many
    codes as possible hold rather than none quite. Each step is solved on its own (the rules
    bind joints of one frame), so a round solves only the steps the last one left with a rule
    off, and a step whose codes all hold is skipped."""
    points = points_of(np.asarray(frames, np.float64), codebook)
    p0 = np.concatenate([points, np.zeros((1,) + points.shape[1:])])         # the floor's origin last
    out = np.zeros_like(p0)
    now = levels_of(frames, codebook) if now is None else now
    broken = ((now != levels) & (now >= 0)).any(axis=1)                       # (S,)
    table = rule_table(codebook, parts)
    groups, group = _groups(parts)
    moving = np.array(sorted(group))
    moving_group = np.array([group[k] for k in moving])
    ls = LimbSet.of(parts)
    steps = np.flatnonzero(broken)
    if not len(steps):
        return out[:-1]
    p0, frozen, basis, levels, now = p0[:, steps], frozen[:, steps], basis[steps], levels[steps], now[steps]
    lo, hi = table.bounds(levels, now, np.ones(len(steps), bool), p0[..., 1])
    normal = basis[:, table.normal].transpose(2, 1, 0) * table.sign[:, None]   # (3, R, S)
    upper, lower = (np.linalg.norm(p0[ls.mid] - p0[ls.root], axis=-1), np.linalg.norm(p0[ls.end] - p0[ls.mid], axis=-1))
    bends = [bend_bounds(limb, levels[:, limb.category], now[:, limb.category], np.ones(len(steps), bool),
                         codebook.categories[limb.category].type.cuts, p0) for limb in parts]
    # each end's allowed distance from its root: the bend's range (all of it where the end is
    # planted), within what the two bones reach
    reach = Bounds(np.clip(np.where(frozen, 0.0, [b.lo for b in bends]), np.abs(upper - lower), upper + lower),
                   np.clip(np.where(frozen, np.inf, [b.hi for b in bends]), np.abs(upper - lower), upper + lower))
    lengths = (upper * upper, lower * lower)
    still = np.concatenate([np.zeros_like(frozen), frozen])                   # (G, S): planted knees swing
    active = ~still[table.group]                                              # (R, S)
    owned = [np.flatnonzero(table.group == g) for g in range(len(groups))]   # each group's rules
    cols = np.arange(len(steps))           # the steps still being solved, into the arrays above
    p0 = np.ascontiguousarray(p0.transpose(2, 0, 1))                         # (3, P, S) from here on
    p = p0.copy()
    for round_ in range(config.rounds):
        on = active[:, cols]
        share = table.weight[:, None] * on                                    # (R, S')
        sub = (lo[:, cols], hi[:, cols], normal[:, :, cols])
        limb_reach = Bounds(reach.lo[:, cols], reach.hi[:, cols])
        limb_len = (lengths[0][:, cols], lengths[1][:, cols])
        for _ in range(config.later if round_ else config.iterations):
            d = table.moves(p, *sub) * share                                  # (3, R, S')
            count = table.scatter @ (_dot(d, d) > 1e-12)                      # rules that move it (over 1 um)
            step = table.scatter @ d * (config.relax / np.maximum(count, 1))  # (3, G, S')
            p[:, moving] += step[:, moving_group]
            _keep_limbs(p, ls, limb_reach, limb_len)
            if np.abs(step).max() < 1e-4:   # settled (0.1 mm)
                break
        out[:, steps[cols]] = (p - p0[:, :, cols]).transpose(1, 2, 0)
        res = np.where(on, _length(table.moves(p, *sub)), 0.0)               # (R, S')
        off = (res > config.tolerance).any(axis=0)
        if not off.any():
            break
        drop = np.zeros(res.shape, bool)
        for rows in owned:                 # each group's worst rule on each step gives way
            k = res[rows].argmax(axis=0)
            worst = res[rows[k], np.arange(len(cols))]
            drop[rows[k], np.arange(len(cols))] = worst > config.tolerance
        active[:, cols] &= ~drop
        cols, p = cols[off], p[:, :, off]    # the next round goes on from here, without those rules
    return out[:-1]
