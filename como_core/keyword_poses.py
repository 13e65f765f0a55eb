"""Keyword states put into the decoded joints where the decoder leaves them out (numpy, no model).

A keyword can name a state the decoder never learned to produce in that context: both knees
bent under a standing raise (the data shows bent knees only mid-stride in runs), so the grid says
"knees bent" on every step and the decoded knees stay at 120-140°. This pass reads, for each
named state (keyword_states.PartState), the steps of the *grid* that show it and makes the joints
show the grid's code there, analytically, per condition type (``REALIZERS``, a table: a type
without an entry, distances, is left to the decoder):

- **angle** at a limb's middle joint (knee, elbow): the grid's level is a target angle (its bin's
  middle, a median over nearby steps so that one odd step does not bob the body). A leg keeps its
  foot where it was and the body is lowered until the knee bends that far (a person bends the
  knees by sinking, not by lifting the feet); then each leg is solved by two-bone IK to its
  unmoved ankle. An arm keeps its shoulder and folds the forearm to the angle. A limb already as
  bent as the grid says is left alone: the pass only ever moves towards the state.
- **relpos_x/y/z, ground** (one joint left of / above / in front of another, a foot off the
  ground): the joint further from the root moves by the shortfall into the grid's level, a
  wrist or an ankle by two-bone IK, a knee or an elbow by turning its upper bone, the neck by
  turning the upper body about the pelvis.
- **orientation** of a bone (upper arm, forearm, thigh, shin): the bone and what hangs below it
  turned about its upper joint, in its vertical plane, to vertical or horizontal.

Weights ease in and out over ``EASE`` frames (a body sinks in about 0.4 s) round the state's
steps; the drop is smoothed so that it stays at least what each state frame needs; the feet are
never moved, so never below the floor, and the body is never lowered below it.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .codebook import PAPER_CODEBOOK, Category, Codebook
from .editing.motion.footing import two_bone
from .keyword_states import STATE_BY_KEY, Condition, step_mask
from .limb_moves import FLAT, angle_at, body_basis, chord, move_joint, pole, turn_below
from .units import STEP

MEDIAN_STEPS = 5            # target angle: median of the grid's levels over ±this many steps (±1 s)
MAX_DROP = 0.45             # share of the leg's length the body may sink (a deep squat)
EASE = 8                    # frames (0.4 s) over which a limb goes into the state and out again


def realize_states(joints: np.ndarray, grid: np.ndarray, keys: list[str],
                   codebook: Codebook = PAPER_CODEBOOK, ease: int = EASE) -> np.ndarray:
    """(T, J, 3) ``joints`` (decoded from ``grid``, STEP frames per step) with the named states'
    conditions realized on the grid steps that show each state (see the module docstring)."""
    out = np.asarray(joints, np.float64).copy()
    for key in keys:
        state = STATE_BY_KEY[key]
        mask = step_mask(grid, state, codebook)
        if not mask.any():
            continue
        weight = eased(np.repeat(mask, STEP)[: len(out)], ease)
        if len(weight) < len(out):
            weight = np.pad(weight, (0, len(out) - len(weight)))
        by_type: dict[str, list[Condition]] = {}
        for c in state.conditions:
            by_type.setdefault(c.type, []).append(c)
        for type_name, conditions in by_type.items():
            if type_name in REALIZERS:
                out = REALIZERS[type_name](out, grid, mask, conditions, weight, codebook, ease)
    return out.astype(np.float32)


def eased(mask: np.ndarray, ease: int) -> np.ndarray:
    """(T,) 1 on the mask's frames, a smoothstep down to 0 over ``ease`` frames beside them."""
    if not mask.any():
        return np.zeros(len(mask))
    on = np.flatnonzero(mask)
    t = np.arange(len(mask))
    gap = np.abs(t[:, None] - on[None]).min(axis=1)                          # frames to the mask
    x = np.clip(1.0 - gap / (ease + 1), 0.0, 1.0)
    return x * x * (3 - 2 * x)


def _category(codebook: Codebook, c: Condition) -> Category:
    return next(cat for cat in codebook.categories if cat.type.name == c.type and cat.name == c.name)


def target_angles(grid: np.ndarray, cat: Category, steps: np.ndarray, num_frames: int,
                  radius: int = MEDIAN_STEPS) -> np.ndarray:
    """(T,) degrees: the middle of each step's level bin in the grid, a running median over the
    state's ``steps`` (L,) bool within ±``radius``, held over the step's frames (a step off the
    state takes its nearest state step's)."""
    cuts = np.asarray(cat.type.cuts, np.float64)
    width = np.diff(cuts).mean() if len(cuts) > 1 else 10.0
    edges = np.concatenate([[cuts[0] - width], cuts, [cuts[-1] + width]])
    levels = np.asarray(grid)[:, cat.id]
    centre = np.where(steps, (edges[levels] + edges[levels + 1]) / 2, np.nan)     # (L,)
    windows = np.lib.stride_tricks.sliding_window_view(
        np.pad(centre, radius, constant_values=np.nan), 2 * radius + 1)
    on = np.flatnonzero(steps)
    smooth = np.full(len(centre), np.nan)
    smooth[on] = np.nanmedian(windows[on], axis=1)
    smooth = np.interp(np.arange(len(centre)), on, smooth[on])
    frames = np.repeat(smooth, STEP)
    return np.pad(frames, (0, max(0, num_frames - len(frames))), mode="edge")[:num_frames]


def _smooth_drop(need: np.ndarray, radius: int) -> np.ndarray:
    """A running max then a moving mean over ±radius frames: smooth, and at least ``need``
    (each frame's window of maxima holds its own need), so no state frame falls short."""
    k = 2 * radius + 1
    peak = np.lib.stride_tricks.sliding_window_view(np.pad(need, radius), k).max(axis=1)
    return np.convolve(np.pad(peak, radius, mode="edge"), np.ones(k) / k, mode="valid")


def realize_angles(j: np.ndarray, grid: np.ndarray, steps: np.ndarray, conditions: list[Condition],
                   weight: np.ndarray, codebook: Codebook, ease: int) -> np.ndarray:
    """Angle conditions: legs by lowering the body over fixed feet, arms by folding the forearm."""
    sk = codebook.skeleton
    ankles = {foot[0] for foot in sk.feet}
    legs: list[tuple] = []
    arms: list[tuple] = []
    for c in conditions:
        cat = _category(codebook, c)
        a, b, e = (sk.index(n) for n in cat.joints)
        want = np.minimum(angle_at(j, a, b, e), target_angles(grid, cat, steps, len(j)))
        (legs if e in ankles else arms).append((a, b, e, want))
    if legs:
        j = _sink(j, legs, weight, sk, ease)
    for a, b, e, want in arms:
        j = _fold(j, a, b, e, want, weight, sk)
    return j


def _sink(j: np.ndarray, legs, weight: np.ndarray, sk, ease: int) -> np.ndarray:
    """The body above the legs lowered (feet fixed) until each named knee bends to its angle,
    then every leg solved to its unmoved ankle."""
    need = np.zeros(len(j))
    for hip, knee, ankle, want in legs:
        reach = chord(j, hip, knee, ankle, want)
        gap = j[:, hip] - j[:, ankle]
        flat2 = (gap[:, [0, 2]] ** 2).sum(-1)
        reachable = reach * reach > flat2                 # a wide stride cannot bend by sinking
        drop = gap[:, 1] - np.sqrt(np.clip(reach * reach - flat2, 0, None))
        need = np.maximum(need, np.where(reachable, np.clip(drop, 0, None), 0.0))
    leg_joints = {k for foot in sk.feet for k in foot}
    leg_joints |= {sk.parents[foot[0]] for foot in sk.feet}                # the knees
    body = np.array([k for k in range(len(sk.joints)) if k not in leg_joints])
    length = min(np.linalg.norm(j[:, sk.parents[k]] - j[:, k], axis=-1).mean()
                 + np.linalg.norm(j[:, sk.parents[sk.parents[k]]] - j[:, sk.parents[k]], axis=-1).mean()
                 for k in (foot[0] for foot in sk.feet))
    floor_room = j[:, body, 1].min(axis=1)                # never below the floor
    need = np.where(weight >= 1, np.minimum(need, MAX_DROP * length), 0.0)   # on the state's frames
    drop = np.minimum(weight * _smooth_drop(need, ease), np.clip(floor_room, 0, None))
    if not drop.any():
        return j
    moved = drop > 0
    out = j.copy()
    out[:, body, 1] -= drop[:, None]
    for foot in sk.feet:
        ankle = foot[0]
        knee, hip = sk.parents[ankle], sk.parents[sk.parents[ankle]]
        # solved in the unlowered body (bone lengths as decoded), towards the ankle raised by
        # the drop, then lowered: the same as reaching the unmoved ankle from the lowered hip
        down = drop[:, None] * [0.0, 1.0, 0.0]
        new_knee, new_ankle = two_bone(j[:, hip], j[:, knee], j[:, ankle], j[:, ankle] + down,
                                       pole(j, knee, sk.joints[knee], sk))
        new_knee, new_ankle = new_knee - down, new_ankle - down
        out[moved, knee] = new_knee[moved]
        for k in foot:                                    # unmoved unless the leg fell short
            out[moved, k] = j[moved, k] + (new_ankle - j[:, ankle])[moved]
    return out


def _fold(j: np.ndarray, root: int, mid: int, end: int, want: np.ndarray, weight: np.ndarray,
          sk) -> np.ndarray:
    """The end joint moved towards the root (its direction kept) until the middle joint bends to
    ``want`` (eased by ``weight``), the segment below the end moved with it."""
    now = angle_at(j, root, mid, end)
    angle = now + weight * (want - now)
    moved = np.abs(angle - now) > 1e-6
    if not moved.any():
        return j
    reach = j[:, end] - j[:, root]
    unit = reach / np.linalg.norm(reach, axis=-1, keepdims=True).clip(1e-9)
    target = j[:, root] + unit * chord(j, root, mid, end, angle)[:, None]
    return move_joint(j, sk.joints[end], np.where(moved[:, None], target - j[:, end], 0.0), sk)


# ---------------------------------------------------------------------------------- offsets

OFFSET_MARGIN = 0.05        # meters inside the grid's level bin an offset is taken to


def _point(j: np.ndarray, name: str, codebook: Codebook) -> np.ndarray:
    names = codebook.virtual_joints.get(name, (name,))
    return j[:, [codebook.skeleton.index(n) for n in names]].mean(axis=1)


def state_levels(grid: np.ndarray, cat: Category, steps: np.ndarray, num_frames: int) -> np.ndarray:
    """(T,) the grid's level of ``cat`` at each frame's nearest step among the state's ``steps``."""
    frames = np.minimum(np.arange(num_frames) // STEP, len(grid) - 1)
    on = np.flatnonzero(steps)
    return np.asarray(grid)[on[np.abs(frames[:, None] - on[None]).argmin(axis=1)], cat.id]


def into_bin(value: np.ndarray, cat: Category, levels: np.ndarray, margin: float,
             lowest: float = -np.inf, highest: float = np.inf) -> np.ndarray:
    """(T,) each frame's value moved (least) into its level's bin, ``margin`` inside the bin's
    bounded ends (``lowest`` / ``highest``: the measure's own range)."""
    cuts = np.asarray(cat.type.cuts, np.float64)
    lo = np.where(levels > 0, cuts[np.maximum(levels - 1, 0)] + margin, lowest)
    hi = np.where(levels < len(cuts), cuts[np.minimum(levels, len(cuts) - 1)] - margin, highest)
    return np.clip(value, lo, np.maximum(lo, hi))


def realize_offsets(j: np.ndarray, grid: np.ndarray, steps: np.ndarray, conditions: list[Condition],
                    weight: np.ndarray, codebook: Codebook, ease: int) -> np.ndarray:
    """Offset conditions (one joint left of / above / in front of another by at least 15 cm) and
    heights (a foot off the ground): of the joints, the one furthest from the root moves by the
    shortfall along the axis (the world's up for a height), a wrist or an ankle (a foot: its
    ankle) by two-bone IK of its limb, a knee or an elbow by turning its upper bone about its
    root, the neck by turning the whole upper body about the pelvis (a lean); any other joint is
    left to the decoder."""
    sk = codebook.skeleton
    for c in conditions:
        cat = _category(codebook, c)
        if cat.type.axis is None:                                              # a height
            axis = np.broadcast_to([0.0, 1.0, 0.0], (len(j), 3))
            value = _point(j, cat.joints[0], codebook)[:, 1]
        else:
            axis = body_basis(j, sk)[:, cat.type.axis]                             # (T, 3)
            value = ((_point(j, cat.joints[0], codebook) - _point(j, cat.joints[1], codebook))
                     * axis).sum(-1)
        goal = into_bin(value, cat, state_levels(grid, cat, steps, len(j)), OFFSET_MARGIN)
        need = weight * (goal - value)
        if not np.abs(need).max() > 1e-6:
            continue
        depth = [_depth(n, sk) for n in cat.joints]
        mover = int(np.argmax(depth))
        sign = 1.0 if mover == 0 else -1.0
        j = move_joint(j, cat.joints[mover], sign * need[:, None] * axis, sk)
    return j


def _depth(name: str, sk) -> int:
    if name not in sk.joints:
        return -1                                         # a virtual joint (the torso) stays
    k, d = sk.index(name), 0
    while k >= 0:
        k, d = sk.parents[k], d + 1
    return d


# ---------------------------------------------------------------------------------- orientations

ORIENT_MARGIN = 5.0         # degrees inside the grid's level bin a segment is turned to


def realize_orientations(j: np.ndarray, grid: np.ndarray, steps: np.ndarray,
                         conditions: list[Condition], weight: np.ndarray, codebook: Codebook,
                         ease: int) -> np.ndarray:
    """Orientation conditions on a bone (upper arm, forearm, thigh, shin: a segment from a joint
    to its child): the bone and everything below it turned about its upper joint, in the
    vertical plane it lies in, to the grid's level (vertical / horizontal); a bone that hangs
    straight swings out to its side (forward on the midline). Other segments: the decoder's."""
    sk = codebook.skeleton
    for c in conditions:
        cat = _category(codebook, c)
        if not all(n in sk.joints for n in cat.joints):
            continue
        a, b = (sk.index(n) for n in cat.joints)
        if sk.parents[b] != a:
            continue
        seg = j[:, b] - j[:, a]
        length = np.linalg.norm(seg, axis=-1).clip(1e-9)
        now = np.degrees(np.arccos(np.clip(np.abs(seg[:, 1]) / length, 0, 1)))      # to vertical
        goal = into_bin(now, cat, state_levels(grid, cat, steps, len(j)), ORIENT_MARGIN, 0.0, 90.0)
        angle = now + weight * (goal - now)
        if not np.abs(angle - now).max() > 1e-6:
            continue
        basis = body_basis(j, sk)
        flat = seg * [1.0, 0.0, 1.0]
        side = np.sign(((j[:, b] - j[:, sk.mirror[b]]) * basis[:, 0]).sum(-1))[:, None]
        outward = np.where(side != 0, side * basis[:, 0], basis[:, 2])
        across = np.where((np.linalg.norm(flat, axis=-1) > FLAT * length)[:, None],
                          flat / np.linalg.norm(flat, axis=-1, keepdims=True).clip(1e-9), outward)
        vertical = np.where(seg[:, 1] < 0, -1.0, 1.0)[:, None] * [0.0, 1.0, 0.0]
        rad = np.radians(angle)[:, None]
        want = across * np.sin(rad) + vertical * np.cos(rad)                    # (T, 3) unit
        j = turn_below(j, a, b, seg / length[:, None], want, sk)
    return j


Realizer = Callable[[np.ndarray, np.ndarray, np.ndarray, list[Condition], np.ndarray, Codebook, int],
                    np.ndarray]
# threshold type → how its conditions are put into the joints (types not here: the decoder's)
REALIZERS: dict[str, Realizer] = {"angle": realize_angles, "relpos_x": realize_offsets,
                                  "relpos_y": realize_offsets, "relpos_z": realize_offsets,
                                  "ground": realize_offsets, "orientation": realize_orientations}
