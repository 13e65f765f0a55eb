"""Passes that put an edited motion back on its feet (numpy, no model): the floor, the root's
speed bounds, planted feet and the source's contacts (definitions in physics.py).

The splices (splice.py) run them on the draft and again after the refinement: a two-bone leg IK
(hip, knee, ankle; the knee stays in its bending plane) moves ankles to their targets, toes turn
about their ankles, and the body is lowered where a leg cannot reach.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ...motion import CANONICAL_FPS
from ...skeleton import SMPL22, Skeleton
from ..plan import JointGoal, MeasureGoal, shift_goal
from .physics import contacts, floor_heights, foot_joints


def lift_above_floor(joints: np.ndarray, radius: int = 3) -> np.ndarray:
    """The motion raised where a joint went below the floor, by as much as it went under,
    eased over ``radius`` frames each side (a running max, then a moving mean, which stays at or
    above each frame's need). Frames that need no lift nearby are returned unchanged."""
    j = np.asarray(joints, dtype=np.float64)
    need = np.clip(-j[..., 1].min(axis=1), 0, None)                     # (T,)
    if not need.any():
        return np.asarray(joints, np.float32)
    k = 2 * radius + 1
    padded = np.pad(need, radius)
    peak = np.lib.stride_tricks.sliding_window_view(padded, k).max(axis=1)
    lift = np.convolve(np.pad(peak, radius, mode="edge"), np.ones(k) / k, mode="valid")
    out = j.copy()
    out[..., 1] += lift[:, None]
    return out.astype(np.float32)


def bound_root_speed(joints: np.ndarray, frames: tuple[int, int], low: float | None = None,
                     high: float | None = None, fps: float = CANONICAL_FPS) -> np.ndarray:
    """The motion moved on the floor so that over frames [a, b) the root's horizontal speed lies
    in [low, high] m/s: each frame's step is shortened (or lengthened, along its direction) to
    fit and the whole body follows; the frames after keep the offset the window ends with."""
    j = np.asarray(joints, dtype=np.float64)
    a, b = max(0, frames[0]), min(len(j), frames[1])
    if b - a < 2:
        return j.astype(np.float32)
    root = j[a:b, 0, [0, 2]]
    step = np.diff(root, axis=0)                                       # (n-1, 2)
    length = np.linalg.norm(step, axis=-1)
    lo = 0.0 if low is None else low / fps
    hi = np.inf if high is None else high / fps
    scale = np.where(length > 1e-9, np.clip(length, lo, hi) / np.maximum(length, 1e-9), 1.0)
    moved = root[0] + np.concatenate([np.zeros((1, 2)), np.cumsum(step * scale[:, None], axis=0)])
    shift = np.zeros((len(j), 3))
    shift[a:b, [0, 2]] = moved - root
    shift[b:, [0, 2]] = moved[-1] - root[-1]
    return (j + shift[:, None]).astype(np.float32)


def plant_feet(joints: np.ndarray, frames: tuple[int, int], floor: np.ndarray,
               skeleton: Skeleton = SMPL22, ease: int = 3) -> np.ndarray:
    """Over frames [a, b): the body lowered until its lower ankle stands at its floor height,
    each ankle put (two-bone IK) on the floor where it is ``ease`` frames in and held there, and
    each toe turned about its ankle (bone length kept) down to its own floor height: a standing
    figure on flat, still feet instead of hovering on tiptoe."""
    j = np.asarray(joints, dtype=np.float64).copy()
    a, b = max(0, frames[0]), min(len(j), frames[1])
    if a >= b:
        return j.astype(np.float32)
    ankles = [foot[0] for foot in skeleton.feet]
    f = list(foot_joints(skeleton))
    lower = (j[a:b, ankles, 1] - np.asarray(floor)[[f.index(k) for k in ankles]]).min(axis=1)
    j[a:b, :, 1] -= np.clip(lower, 0, None)[:, None]
    w = np.clip((np.arange(a, b) - a + 1) / (ease + 1), 0, 1)[:, None]            # (n, 1) ease in
    parents = skeleton.parents
    goals = []
    for foot in skeleton.feet:
        target = j[min(a + ease, b - 1), foot[0]].copy()
        target[1] = floor[f.index(foot[0])]
        goals.append(j[a:b, foot[0]] + w * (target - j[a:b, foot[0]]))
    window = j[a:b]                                       # a view: lowered in place where legs fall short
    window[..., 1] -= reach_drop(window, goals, [np.ones(b - a, bool)] * len(goals), skeleton, ease)[:, None]
    for foot, goal in zip(skeleton.feet, goals):
        ankle = foot[0]
        knee, hip = parents[ankle], parents[parents[ankle]]
        new_knee, new_ankle = two_bone(j[a:b, hip], j[a:b, knee], j[a:b, ankle], goal, j[a:b, knee])
        for toe in foot[1:]:
            j[a:b, toe] += new_ankle - j[a:b, ankle]
        j[a:b, knee], j[a:b, ankle] = new_knee, new_ankle
    for foot in skeleton.feet:
        if len(foot) > 1:                 # the toe held where it points once planted, too
            aim = np.repeat(j[min(a + ease, b - 1), foot[-1], [0, 2]][None], b - a, axis=0)
            j[a:b] = _toe_to(j[a:b], foot[0], foot[-1], np.full(b - a, floor[f.index(foot[-1])]), aim)
    return j.astype(np.float32)


def _toe_to(j: np.ndarray, ankle: int, toe: int, height: np.ndarray, aim: np.ndarray | None = None) -> np.ndarray:
    """(T, J, 3) with each frame's toe turned about its ankle (bone length kept) to ``height``
    (T,), as near as the bone reaches, pointing where it pointed or, where ``aim`` (T, 2) is
    finite, towards that place on the floor (x, z); NaN heights keep the frame's height."""
    j = j.copy()
    bone = j[:, toe] - j[:, ankle]
    length = np.linalg.norm(bone, axis=-1)
    want = np.where(np.isnan(height), j[:, toe, 1], height)
    drop = np.clip(want - j[:, ankle, 1], -length, length)                # toe height - ankle's
    ahead = bone[:, [0, 2]]
    if aim is not None:
        ahead = np.where(np.isfinite(aim).all(axis=-1)[:, None], aim - j[:, ankle][:, [0, 2]], ahead)
    reach = np.sqrt(np.clip(length ** 2 - drop ** 2, 0, None)) / np.linalg.norm(ahead, axis=-1).clip(1e-9)
    j[:, toe, 0] = j[:, ankle, 0] + ahead[:, 0] * reach
    j[:, toe, 2] = j[:, ankle, 2] + ahead[:, 1] * reach
    j[:, toe, 1] = j[:, ankle, 1] + drop
    return j


def _segments(mask: np.ndarray) -> list[tuple[int, int]]:
    """[start, end) runs of True in a (T,) bool array."""
    edges = np.flatnonzero(np.diff(np.concatenate([[0], mask.astype(np.int8), [0]])))
    return list(zip(edges[::2], edges[1::2]))


def _bridged(mask: np.ndarray, gap: int) -> np.ndarray:
    """``mask`` with its gaps of at most ``gap`` frames between two runs filled in (a foot whose
    contact flickers off for a frame or two stays where it stood)."""
    out = mask.copy()
    runs = _segments(mask)
    for (_, e), (s, _) in zip(runs, runs[1:]):
        if s - e <= gap:
            out[e:s] = True
    return out


def _eased_offsets(offset: np.ndarray, contact: np.ndarray) -> np.ndarray:
    """(T, D) a contact's correction carried onto the frames around it: each frame off contact
    takes the offset of its nearest contact frame (the caller's ease weight fades it). With the
    correction on contact frames alone the ease had nothing to fade, and a landing foot jumped
    from its own swing onto the contact's place in one frame (a skate at every heel strike)."""
    at = np.flatnonzero(contact)
    if not len(at) or contact.all():
        return offset
    frames = np.arange(len(offset))
    hi = np.minimum(np.searchsorted(at, frames), len(at) - 1)
    lo = np.maximum(hi - 1, 0)
    nearest = np.where(np.abs(frames - at[lo]) <= np.abs(at[hi] - frames), at[lo], at[hi])
    return np.where(contact[:, None], offset, offset[nearest])


def two_bone(root, mid, end, target, pole):
    """Middle and end joints (T, 3) moved so the end reaches ``target`` (as near as the limb
    allows), bone lengths kept, the middle joint bending towards ``pole``."""
    a = np.linalg.norm(mid - root, axis=-1, keepdims=True)
    b = np.linalg.norm(end - mid, axis=-1, keepdims=True)
    reach = target - root
    d = np.linalg.norm(reach, axis=-1, keepdims=True).clip(1e-9)
    u = reach / d
    d = np.clip(d, np.abs(a - b) + 1e-6, a + b - 1e-6)
    side = (pole - root) - ((pole - root) * u).sum(-1, keepdims=True) * u
    v = side / np.linalg.norm(side, axis=-1, keepdims=True).clip(1e-9)
    x = (a * a - b * b + d * d) / (2 * d)
    r = np.sqrt(np.clip(a * a - x * x, 0, None))
    return root + x * u + r * v, root + d * u


def reach_drop(j: np.ndarray, targets, masks, skeleton: Skeleton, ease: int) -> np.ndarray:
    """(T,) how far to lower the body so that each leg reaches its ankle target (T, 3) on the
    frames of its mask, eased over ``ease`` frames (running max, then moving mean)."""
    parents = skeleton.parents
    drop = np.zeros(len(j))
    for foot, target, mask in zip(skeleton.feet, targets, masks):
        ankle = foot[0]
        knee, hip = parents[ankle], parents[parents[ankle]]
        length = (np.linalg.norm(j[:, knee] - j[:, hip], axis=-1)
                  + np.linalg.norm(j[:, ankle] - j[:, knee], axis=-1)) * 0.995
        gap = target - j[:, hip]
        flat = np.linalg.norm(gap[:, [0, 2]], axis=-1)
        need = np.clip(np.abs(gap[:, 1]) - np.sqrt(np.clip(length ** 2 - flat ** 2, 0, None)), 0, None)
        drop = np.maximum(drop, np.where(mask, need, 0.0))
    if not drop.any():
        return drop
    k = 2 * ease + 1
    peak = np.lib.stride_tricks.sliding_window_view(np.pad(drop, ease), k).max(axis=1)
    return np.convolve(np.pad(peak, ease, mode="edge"), np.ones(k) / k, mode="valid")


def paced(path: np.ndarray, pace: np.ndarray | None) -> np.ndarray:
    """A contact's (n, 2) floor path with each frame's slide divided by its ``pace`` (n,) where
    that is above 1: a foot played faster than the source slides no faster than it did."""
    if pace is None or len(path) < 2:
        return path
    step = np.diff(path, axis=0) / np.maximum(np.asarray(pace, np.float64)[1:], 1.0)[:, None]
    return path[0] + np.concatenate([np.zeros((1, path.shape[1])), np.cumsum(step, axis=0)])


def lock_feet(joints: np.ndarray, reference: np.ndarray, skeleton: Skeleton = SMPL22,
              follow: bool = True, ease: int = 3, grounded: np.ndarray | None = None,
              frames: np.ndarray | None = None, pace: np.ndarray | None = None,
              placed: np.ndarray | None = None, moving: np.ndarray | None = None,
              stand: np.ndarray | None = None) -> np.ndarray:
    """The feet put back on the reference's contacts with two-bone IK (hip, knee, ankle; the
    toe follows its ankle): at each contact frame of ``reference`` (same length, NaN rows where
    none aligns) an ankle goes to the reference's height and, with ``follow`` (the root's path is
    the reference's), to its place on the floor; otherwise each contact starts where the foot
    is at its first frame and slides no more than the reference's does. Where a leg cannot reach,
    the body is lowered first.
    The correction eases in and out over ``ease`` frames around each contact. ``grounded`` (T,
    feet) bool: where the edit's codes still have each foot on the ground (default: everywhere);
    elsewhere the edit lifted it on purpose and it is left where it is. ``frames`` (T,) bool:
    the frames that may change (default: all). ``pace`` (T,): source frames per frame (a retimed
    reference, retime.py); where above 1 a contact slides that much less than the reference.
    ``placed`` and ``moving`` (T, F) bool (released_feet): where a goal placed a foot joint, each
    contact starts where the foot is (as without ``follow``); where it travels there, only its
    height is kept. ``stand`` (T, F) bool (placed_feet): where a goal set where the foot stands,
    over each stance (heel or toe down) the foot does what the reference's did, moved to where
    the edit put it."""
    j = np.asarray(joints, dtype=np.float64).copy()
    ref = np.asarray(reference, dtype=np.float64)
    T = len(j)
    known = np.asarray(np.isfinite(ref).all(axis=(1, 2)), dtype=bool)
    if not known.any():
        return j.astype(np.float32)
    floor = floor_heights(ref[known], skeleton)
    on = np.zeros((T, len(foot_joints(skeleton))), bool)
    seen = np.where(known[:, None, None], ref, 0.0)
    on[known] = contacts(seen, skeleton, floor, pace)[known]
    f = list(foot_joints(skeleton))
    if grounded is not None:
        on &= np.repeat(np.asarray(grounded, bool)[:T], [len(foot) for foot in skeleton.feet], axis=1)
    parents = skeleton.parents
    targets, weights, shifts = [], [], []
    for foot in skeleton.feet:
        ankle = foot[0]
        c = on[:, f.index(ankle)]
        target = j[:, ankle].copy()
        target[c, 1] = ref[c, ankle, 1]
        here = np.zeros(T, bool) if placed is None else np.asarray(placed, bool)[:T, f.index(ankle)]
        travel = np.zeros(T, bool) if moving is None else np.asarray(moving, bool)[:T, f.index(ankle)]
        for s, e in _segments(c & ~here):
            slide = paced(ref[s:e, ankle][:, [0, 2]], None if pace is None else pace[s:e])
            target[s:e, [0, 2]] = slide if follow else j[s, ankle, [0, 2]] + slide - slide[0]
        # where a goal set the foot's place: over the whole stance (heel or toe down) the foot
        # does what the source's did, moved to where the edit put it at the stance's start, so
        # the toe stays where it pivots while the heel rises (an ankle held alone left the toe
        # to swing with the placed ankle's path)
        shift = np.full((T, 2), np.nan)
        stood = np.zeros(T, bool) if stand is None else np.asarray(stand, bool)[:T, f.index(ankle)]
        stance = _bridged((c | on[:, f.index(foot[-1])]) & stood, 2 * ease) & stood
        for s, e in _segments(stance):
            shift[s:e] = j[s, ankle, [0, 2]] - ref[s, ankle, [0, 2]]
            target[s:e, [0, 2]] = ref[s:e, ankle][:, [0, 2]] + shift[s:e]
            target[s:e, 1] = ref[s:e, ankle, 1]
        c = c | stance
        target[travel, 0], target[travel, 2] = j[travel, ankle, 0], j[travel, ankle, 2]
        # a foot travelling to a goal's place (free there) eases into its stance's correction too.
        # Around a contact the foot follows the reference's own path, moved as the contact is:
        # it leaves and meets the footprint as the source's did. Carrying the contact's offset
        # onto the edit's own swing instead let a swing that differs from the source's (a
        # crouch-walk's folded leg) pull the foot off its print in a frame (a skate at toe-off)
        along = np.where(known[:, None], ref[:, ankle][:, [0, 2]], j[:, ankle][:, [0, 2]])
        target[:, [0, 2]] = along + _eased_offsets(target[:, [0, 2]] - along, c & ~travel)
        shifts.append(shift)
        w = np.convolve(c.astype(np.float64), np.ones(2 * ease + 1) / (2 * ease + 1), mode="same")
        w = np.clip(np.maximum(w * 2, c), 0, 1)                            # full weight on contact
        if frames is not None:
            w = w * frames
        targets.append(target)
        weights.append(w)
    # lower the body where a leg cannot reach its target
    masks = [on[:, f.index(foot[0])] & (True if frames is None else frames) for foot in skeleton.feet]
    # the ankles' goals from where they were: lowering the body must not push a foot under
    goals = [j[:, foot[0]] + w[:, None] * (target - j[:, foot[0]]) for foot, target, w in
             zip(skeleton.feet, targets, weights)]
    j[..., 1] -= reach_drop(j, targets, masks, skeleton, ease)[:, None]
    for foot, goal, shift in zip(skeleton.feet, goals, shifts):
        ankle = foot[0]
        knee, hip = parents[ankle], parents[parents[ankle]]
        new_knee, new_ankle = two_bone(j[:, hip], j[:, knee], j[:, ankle], goal, j[:, knee])
        moved = new_ankle - j[:, ankle]
        j[:, knee] = new_knee
        for toe in foot[1:]:
            j[:, toe] += moved
        j[:, ankle] = new_ankle
        # the toe: down to the reference's height at its contacts, and never under the floor
        toe = foot[-1]
        if toe != ankle:
            free = np.ones(T, bool) if frames is None else np.asarray(frames, bool)
            c = on[:, f.index(toe)] & free
            height = np.where(c, ref[:, toe, 1], np.nan)
            under = (j[:, toe, 1] < floor[f.index(toe)]) & free
            height = np.where(~c & under, floor[f.index(toe)], height)
            aim = np.full((T, 2), np.nan)                     # a toe on the floor slides no more
            here = np.zeros(T, bool) if placed is None else np.asarray(placed, bool)[:T, f.index(toe)]
            for s, e in _segments(c):                         # than the reference's does
                slide = paced(ref[s:e, toe][:, [0, 2]], None if pace is None else pace[s:e])
                aim[s:e] = slide if follow and not here[s:e].any() else \
                    j[s, toe, [0, 2]] + slide - slide[0]
            stood = c & np.isfinite(shift).all(axis=1)        # a placed stance: the source's, moved
            aim[stood] = ref[stood, toe][:, [0, 2]] + shift[stood]
            if moving is not None:
                aim[np.asarray(moving, bool)[:T, f.index(toe)]] = np.nan
            j = _toe_to(j, ankle, toe, height, aim)
    return j.astype(np.float32)


def spacing(goal) -> bool:
    """A JointGoal that puts one ankle beside the other ("feet apart") spaces the feet
    sideways: it holds along the heading frame's x axis only (reach.py, refine.py), so a walk
    keeps its stride and its lift; as a goal in all three axes it pulled a walking figure's feet
    side by side during each swing, and the landing foot jumped forward onto its contact."""
    return (isinstance(goal, JointGoal) and goal.joint.endswith("_ankle")
            and goal.target.endswith("_ankle") and goal.joint != goal.target
            and abs(goal.offset[0]) > 0)      # feet together (no offset) close in full


LIFT = 0.05      # m: a leg goal this far above the floor lifts its foot off it
EASE = 4         # frames over which a goal's limb travels to its place and back (reach.py)


def placed_feet(goals, num_frames: int, skeleton: Skeleton = SMPL22, step: int = 4,
                codebook=None, floor: np.ndarray | None = None) -> np.ndarray:
    """(T, F) where goals set where a foot stands: a JointGoal on a foot joint, or a MeasureGoal
    on a distance to one ("a wider stance"); not a bend's angle, which moves the knee and
    leaves the feet to the contact lock."""
    def sets_place(g) -> bool:
        if isinstance(g, MeasureGoal):
            return codebook is not None and codebook.categories[g.category].type.name == "distance"
        return isinstance(g, JointGoal)
    return released_feet([g for g in goals if sets_place(g)], num_frames, skeleton, step, codebook, floor)[1]


# measures that bend a leg without moving its foot ("bend the knees more": the knee's angle)
STILL_FEET = ("angle",)


def released_feet(goals, num_frames: int, skeleton: Skeleton = SMPL22, step: int = 4,
                  codebook=None, floor: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Where the plan's goals move the feet themselves: (T, F) ``moving`` (the EASE frames
    either side of a goal's window, where the foot travels to its new place: no slide limit, no
    place on the floor), (T, F) ``placed`` (the window: the foot stands where the goal put it,
    at the source's height, sliding no more than the source's does) and (T, feet) ``lifted``
    per foot (the window and its ease: a goal holds the leg above the floor).

    A JointGoal whose joint or target is a foot's ankle or toe places that foot ("feet apart",
    "feet together", "stand on one leg"); one aimed at the floor more than LIFT above where
    that joint stands (``floor``: physics.floor_heights, (F,); default 0) lifts it; one at its
    standing height holds the foot on the floor where it is (a kick taken away, a crouch-walk's
    swing put down) and releases nothing: freed, the lock let the stance around such a goal
    slide (the ease frames before and after it are the source's toe-off and heel strike). A
    MeasureGoal on a distance to a foot joint ("a wider stance"; with the ``codebook`` that
    names its joints) places the foot too. Goals on the knees alone (a crouch: a knee aimed at a
    point above its ankle, a knee's angle) leave the feet where they stand. ``step``: frames per code step."""
    stands = np.zeros(len(foot_joints(skeleton))) if floor is None else np.asarray(floor, np.float64)
    feet = [j for foot in skeleton.feet for j in foot]
    foot_names = {skeleton.joints[j] for j in feet}
    moving = np.zeros((num_frames, len(feet)), bool)
    placed = np.zeros_like(moving)
    lifted = np.zeros((num_frames, len(skeleton.feet)), bool)
    for k, foot in enumerate(skeleton.feet):
        leg = {skeleton.joints[j] for j in foot}
        cols = [feet.index(j) for j in foot]
        for g in goals:
            # a knee aimed at a point above its own ankle (a crouch) moves the knee, not the foot
            named = (({g.joint, g.target} if g.joint in foot_names else {g.joint})
                     if isinstance(g, JointGoal) else
                     set(codebook.categories[g.category].joints)
                     if isinstance(g, MeasureGoal) and codebook is not None
                     and codebook.categories[g.category].type.measure not in STILL_FEET else set())
            if not named & leg:
                continue
            on_floor = isinstance(g, JointGoal) and g.target == "floor" and g.joint in leg
            if on_floor and g.offset[1] <= stands[feet.index(skeleton.index(g.joint))] + LIFT:
                continue                                   # held where it stands
            a, b = max(0, step * g.steps[0]), min(num_frames, step * g.steps[1])
            placed[a:b, cols] = True
            # a lift on one swing of a walk (per_swing) eases within the swing: the stances
            # either side stay the lock's
            ease = 0 if isinstance(g, JointGoal) and g.swings else EASE
            for lo, hi in ((a - ease, a), (b, b + ease)):
                moving[max(0, lo):max(0, min(num_frames, hi)), cols] = True
            if on_floor:
                lifted[max(0, a - ease):min(num_frames, b + ease), k] = True
    return moving & ~placed, placed, lifted


def per_swing(goals, reference: np.ndarray, skeleton: Skeleton = SMPL22, step: int = 4) -> tuple:
    """The goals with each ``swings`` JointGoal (plan.py: "lift the knee high on every step")
    split into one goal per swing of its leg in ``reference`` (the source on the edit's clock):
    the code steps inside each run of frames where neither the ankle nor the toe of that leg's
    foot is in contact (the middle step of a swing shorter than two), within the goal's own
    steps; each keeps ``swings`` (released_feet frees the foot over its steps only, so the
    lock holds the stances on either side). A reference whose foot never leaves the floor
    keeps the goal whole (a march in place from a standing clip: it holds the leg up)."""
    if not any(isinstance(g, JointGoal) and g.swings for g in goals):
        return tuple(goals)
    ref = np.asarray(reference, np.float64)
    on = contacts(ref, skeleton, floor_heights(ref, skeleton))                 # (T, F)
    f = list(foot_joints(skeleton))
    out = []
    for g in goals:
        if not (isinstance(g, JointGoal) and g.swings):
            out.append(g)
            continue
        foot = next(foot for foot in skeleton.feet if skeleton.joints[foot[0]][:2] == g.joint[:2])
        swing = np.asarray(~on[:, [f.index(k) for k in foot]].any(axis=1))
        runs = []
        for a, b in _segments(swing):
            s0, s1 = -(-a // step), b // step                                  # whole steps inside
            if s1 <= s0:
                s0 = s1 = (a + b) // 2 // step
                s1 += 1
            s0, s1 = max(s0, g.steps[0]), min(s1, g.steps[1])
            if s1 > s0:
                runs.append((s0, s1))
        out += [shift_goal(g, a, b) for a, b in runs] if runs else [replace(g, swings=False)]
    return tuple(out)
