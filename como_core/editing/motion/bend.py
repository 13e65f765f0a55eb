"""A bend for the plan's hinge joints (knees, elbows), set analytically (numpy, no model).

Refinement (refine.py) moves joints by small gradient steps from the draft: a knee the plan
straightens by 40 degrees, or a crouch, is more than its few steps travel; and the foot lock
(footing.lock_feet) bends a straightened stance knee back, because the hip stays where it was
and the ankle must reach its footprint. So each hinge whose angle the edit changed (its codes,
or a MeasureGoal on it) is set to the angle they ask for, before refinement and once more after
the foot lock (splice.refine_spliced):

- a free limb (an arm, a swinging leg) turns its lower bone about the hinge, in the plane the
  limb bends in, and everything below follows;
- a leg whose foot stands on the floor (a contact of the reference, a stop's planted feet)
  keeps its foot; the pelvis rises (a straighter knee) or drops (a deeper one, or as far as a
  crouch's pelvis goal asks) until the hip is as far from the ankle as the asked angle makes
  the leg, taking the smaller of the two stance legs' changes, and the knee is solved by
  two-bone IK;
- a foot that ends under its floor height folds up (IK) instead of the body rising.

The angle asked for at a frame is the motion's own, moved into its code's interval (a few
degrees inside) and past the source's by a MeasureGoal's margin. Refinement then polishes.
"""

from __future__ import annotations

import numpy as np

from ..plan import JointGoal, MeasureGoal, PoseGoal, RootGoal
from .footing import EASE, two_bone
from .physics import FLOOR_QUANTILE, contacts, floor_heights, foot_joints
from .reach import descends, heading_basis, move_joint

INSIDE = 3.0                   # degrees inside a code's interval
FLOOR_SLACK = 0.01             # m: a foot this far under its usual low point is not under the floor
LIMITS = (15.0, 178.0)         # degrees: the hinge never folds or opens past these
# where the lower bone goes when a hinge bends from straight (no plane to bend in): the knee
# folds the shin backwards, the elbow the forearm forwards (heading-frame z)
BEND_TOWARD = {"_knee": -1.0, "_elbow": 1.0}


def _angle(a, m, e) -> np.ndarray:
    u, v = a - m, e - m
    cos = (u * v).sum(-1) / np.maximum(np.linalg.norm(u, axis=-1) * np.linalg.norm(v, axis=-1), 1e-9)
    return np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))


def _rotate(v, axis, phi):
    """Rodrigues: (T, 3) vectors about unit (T, 3) axes by (T,) radians."""
    c, s = np.cos(phi)[:, None], np.sin(phi)[:, None]
    return v * c + np.cross(axis, v) * s + axis * (axis * v).sum(-1, keepdims=True) * (1 - c)


def _hinges(codebook):
    """(category, root, middle, end) for each angle category whose joints form a chain."""
    skeleton = codebook.skeleton
    out = []
    for cat in codebook.categories:
        if cat.type.measure != "angle" or not all(n in skeleton.joints for n in cat.joints):
            continue
        a, m, e = (skeleton.index(n) for n in cat.joints)
        if skeleton.parents[e] == m and skeleton.parents[m] == a:
            out.append((cat, a, m, e))
    return out


def wanted_angles(draft, reference, grid, focus, goals, codebook, step: int = 4) -> dict:
    """{middle joint: (T,) degrees or NaN where nothing is asked}: for each hinge whose codes
    the edit changed (``focus``) or that a MeasureGoal names, the draft's angle moved into the
    code's interval and past the reference's by the goal's margin."""
    T = len(draft)
    steps = np.minimum(np.arange(T) // step, len(grid) - 1)
    out = {}
    for cat, a, m, e in _hinges(codebook):
        measure = [g for g in goals if isinstance(g, MeasureGoal) and g.category == cat.id]
        asked = np.zeros(T, bool)
        if focus is not None:
            asked |= np.asarray(focus)[steps, cat.id]
        for g in measure:
            asked[max(0, step * g.steps[0]):min(T, step * g.steps[1])] = True
        if not asked.any():
            continue
        now = _angle(draft[:, a], draft[:, m], draft[:, e])
        cuts = np.concatenate([[-np.inf], np.asarray(cat.type.cuts, np.float64), [np.inf]])
        level = np.asarray(grid)[steps, cat.id]
        want = np.clip(now, cuts[level] + INSIDE, cuts[level + 1] - INSIDE)
        known = np.isfinite(reference).all(axis=(1, 2)) if reference is not None else np.zeros(T, bool)
        for g in measure:
            f = np.arange(max(0, step * g.steps[0]), min(T, step * g.steps[1]))
            f = f[known[f]]
            src = _angle(reference[f, a], reference[f, m], reference[f, e])
            past = src + g.direction * g.margin
            want[f] = np.maximum(want[f], past) if g.direction > 0 else np.minimum(want[f], past)
        out[m] = np.where(asked, np.clip(want, *LIMITS), np.nan)
    return out


def bend_hinges(draft: np.ndarray, reference, grid, focus, goals, movable: np.ndarray,
                codebook, step: int = 4, ease: int = EASE, height_free: bool = True,
                on_prints: bool = False) -> np.ndarray:
    """(T, J, 3): ``draft`` with its asked hinges set (module doc). ``movable`` (J,) bool: the
    joints the plan may move (a hinge with a fixed joint is left alone); ``height_free``: the
    pelvis may rise and drop (the plan names a leg); ``on_prints``: a standing foot goes where
    the reference's stands (the path is the reference's), else it stays where it is."""
    skeleton = codebook.skeleton
    j = np.asarray(draft, np.float64).copy()
    want = wanted_angles(j, reference, grid, focus, goals, codebook, step)
    placed = _placed_limbs(goals, codebook)
    want = {m: w for m, w in want.items() if movable[m] and m not in placed and np.isfinite(w).any()}
    if not want:
        return np.asarray(draft, np.float32)
    parents = skeleton.parents
    basis = heading_basis(j, skeleton)                                       # (T, 3, 3)
    on = _stance(j, reference, skeleton)                                       # (T, F)
    for g in goals:                        # a stop's planted feet stand where the goal put them
        if isinstance(g, RootGoal) and g.plant_feet:
            on[max(0, step * g.steps[0]):step * g.steps[1]] = True
    f = list(foot_joints(skeleton))
    ankles = {skeleton.parents[foot[0]]: foot[0] for foot in skeleton.feet}   # knee → ankle
    floor = {k: np.percentile(j[:, k, 1], FLOOR_QUANTILE) for foot in skeleton.feet for k in foot}
    stance = {}
    for m, w in want.items():
        if m in ankles and height_free:
            ankle = ankles[m]
            foot_of = next(foot for foot in skeleton.feet if foot[0] == ankle)
            # a heel up on its toe still stands: its foot stays where it is
            planted = on[:, [f.index(k) for k in foot_of]].any(axis=1) & np.isfinite(w)
            if planted.any():
                foot = j[:, ankle].copy()             # the ankle stays where it stands
                prints = _prints(reference, planted) if on_prints else np.zeros(len(j), bool)
                foot[prints] = np.asarray(reference)[prints, ankle]
                stance[ankle] = (planted, foot, _lift_for(j, m, foot, w, parents))
    if stance:
        _stand_at_bend(j, stance, want, skeleton, ease, _pelvis_lift(j, goals, step))
    for ankle, (planted, _, _) in stance.items() if on_prints else ():
        # the toes as the reference's on its prints: the foot stands as it stood, not sliding
        prints = _prints(reference, planted)
        for toe in next(foot for foot in skeleton.feet if foot[0] == ankle)[1:]:
            ref = np.asarray(reference, np.float64)
            j[prints, toe] = j[prints, ankle] + ref[prints, toe] - ref[prints, ankle]
    for m, w in want.items():
        a, e = parents[m], next(c for c in range(len(parents)) if parents[c] == m)
        free = np.isfinite(w)
        if m in ankles and ankles[m] in stance:
            free &= ~stance[ankles[m]][0]
        if not free.any():
            continue
        now = _angle(j[:, a], j[:, m], j[:, e])
        u, v = j[:, a] - j[:, m], j[:, e] - j[:, m]
        axis = np.cross(u, v)
        norm = np.linalg.norm(axis, axis=-1, keepdims=True)
        toward = next((s for k, s in BEND_TOWARD.items() if skeleton.joints[m].endswith(k)), 1.0)
        # from straight: the plane holding the upper bone and the way the lower bone folds
        fold = np.cross(u, toward * basis[:, 2])
        axis = np.where(norm > 1e-3 * np.linalg.norm(u, axis=-1, keepdims=True) *
                        np.linalg.norm(v, axis=-1, keepdims=True), axis, fold)
        axis = axis / np.maximum(np.linalg.norm(axis, axis=-1, keepdims=True), 1e-9)
        # turning v about u × v by +phi opens the angle between u and v
        phi = np.radians(np.where(free, np.nan_to_num(w) - now, 0.0))
        weight = _weights_of(free, ease)
        if m in ankles and ankles[m] in stance:       # no jump where the foot leaves the floor
            weight = weight * (1.0 - _weights_of(stance[ankles[m]][0], ease))
        new = _rotate(v, axis, phi * weight)
        move_joint(j, e, j[:, m] + new - j[:, e], parents)
        # the lower bone's own children turn with it (a forearm's hand, a shin's foot)
        below = [c for c in range(len(parents)) if descends(c, e, parents)]
        if below:
            j[:, below] = j[:, e, None] + np.stack(
                [_rotate(j[:, c] - j[:, e], axis, phi * weight) for c in below], axis=1)
    standing = {ankle: planted for ankle, (planted, _, _) in stance.items()}
    _above_floor(j, floor, parents, standing)
    return j.astype(np.float32)


def _above_floor(j, floor, parents, standing) -> None:
    """In place: a foot the bend (or a lowered body) put under its floor heights (``floor``:
    foot joint → height, less FLOOR_SLACK) raised to them by two-bone IK on its ankle (a
    swinging foot folds up rather than the whole body rising, which would lift the standing
    foot too); a standing foot (``standing``: ankle → (T,) bool) stays where it stands."""
    for foot in _feet(parents, floor):
        ankle = foot[0]
        under = np.max([floor[k] - FLOOR_SLACK - j[:, k, 1] for k in foot], axis=0)
        under[standing.get(ankle, np.zeros(len(j), bool))] = 0.0
        if not (under > 0).any():
            continue
        knee, hip = parents[ankle], parents[parents[ankle]]
        goal = j[:, ankle].copy()
        goal[:, 1] += np.maximum(under, 0.0)
        new_knee, new_ankle = two_bone(j[:, hip], j[:, knee], j[:, ankle], goal, j[:, knee])
        move_joint(j, knee, new_knee - j[:, knee], parents, keep=ankle)
        move_joint(j, ankle, new_ankle - j[:, ankle], parents)


def lean_trunk(draft: np.ndarray, reference, goals, movable: np.ndarray, codebook,
               step: int = 4, ease: int = EASE) -> np.ndarray:
    """(T, J, 3): ``draft`` with the trunk turned forward or back about the pelvis (the body
    above the hips: a bow bends there) until the neck is as far ahead of the pelvis as each
    MeasureGoal on that offset asks (the reference's offset plus its margin, at most nearly
    horizontal); the legs stay. Refinement's small steps fall short of a deep bow."""
    skeleton = codebook.skeleton
    j = np.asarray(draft, np.float64).copy()
    T = len(j)
    neck = skeleton.index("neck")
    ref = None if reference is None else np.asarray(reference, np.float64)
    trunk = [k for k in range(len(skeleton.joints)) if k == skeleton.index("spine1")
             or descends(k, skeleton.index("spine1"), skeleton.parents)]
    turn = np.zeros(T)
    for g in goals:
        cat = codebook.categories[g.category] if isinstance(g, MeasureGoal) else None
        if cat is None or cat.type.name not in ("relpos_z", "orientation") \
                or set(cat.joints) != {"neck", "pelvis"} or ref is None \
                or not movable[[neck, trunk[0]]].all():
            continue
        frames = np.arange(max(0, step * g.steps[0]), min(T, step * g.steps[1]))
        frames = frames[np.isfinite(ref[frames]).all(axis=(1, 2))]
        if not len(frames):
            continue
        basis = heading_basis(j, skeleton)                                   # (T, 3, 3)
        v = j[frames, neck] - j[frames, 0]
        ahead, up = (v * basis[frames, 2]).sum(-1), (v * basis[frames, 1]).sum(-1)
        length = np.hypot(ahead, up)
        now = np.arctan2(ahead, up)                           # the trunk's forward tilt
        w = ref[frames, neck] - ref[frames, 0]
        was_ahead = (w * heading_basis(ref[frames], skeleton)[:, 2]).sum(-1)
        if cat.type.name == "relpos_z":                       # the neck's offset ahead
            sign = 1.0 if cat.joints[0] == "neck" else -1.0
            goal = np.clip(was_ahead + sign * g.direction * g.margin, -0.5 * length, 0.97 * length)
            aim = np.arcsin(goal / length)
            want = g.direction * sign
        else:                                                 # the tilt from the vertical
            tilt = np.degrees(np.arccos(np.clip(w[:, 1] / np.linalg.norm(w, axis=-1), -1, 1)))
            aim = np.sign(was_ahead) * np.radians(np.clip(tilt + g.direction * g.margin, 0, 85))
            want = -np.sign(now) if g.direction < 0 else np.sign(now)
        more = (aim - now) * want > 0                          # only where it falls short
        turn[frames] = np.where(more, aim - now, turn[frames])
    if not turn.any():
        return np.asarray(draft, np.float32)
    w = np.zeros(T)
    w = np.maximum(w, _weights_of(turn != 0, ease))
    turn = np.interp(np.arange(T), np.flatnonzero(turn != 0), turn[turn != 0]) * w
    axis = heading_basis(j, skeleton)[:, 0]                  # the body's left: up turns forward
    pivot = j[:, 0]
    for k in trunk:
        j[:, k] = pivot + _rotate(j[:, k] - pivot, axis, turn)
    return j.astype(np.float32)


def _placed_limbs(goals, codebook) -> set[int]:
    """The hinges whose limb a goal places: a JointGoal on its end (reach.py puts the wrist or
    ankle there), a MeasureGoal on a distance to its joints (reach.py moves them apart or
    together) or a PoseGoal on its part (the source's pose plays there)."""
    skeleton = codebook.skeleton
    spread = {n for g in goals if isinstance(g, MeasureGoal)
              and codebook.categories[g.category].type.name == "distance"
              for n in codebook.categories[g.category].joints}
    out = set()
    for k, name in enumerate(skeleton.joints):
        below = [c for c in range(len(skeleton.parents)) if skeleton.parents[c] == k]
        if not name.endswith(tuple(BEND_TOWARD)) or not below:
            continue
        end = skeleton.joints[below[0]]
        aimed = any(isinstance(g, JointGoal) and (g.joint == end or g.target == end and g.joint != name)
                    for g in goals)
        posed = any(isinstance(g, PoseGoal) and skeleton.body_part[k] in g.parts for g in goals)
        if aimed or posed or {name, end} & spread:
            out.add(k)
    return out


def _feet(parents, floor) -> list[list[int]]:
    """The feet among ``floor``'s joints, each as [ankle, joints below it]."""
    return [[k] + [c for c in floor if descends(c, k, parents)] for k in floor
            if not any(descends(k, o, parents) for o in floor)]


def _prints(reference, planted) -> np.ndarray:
    """(T,) the planted frames where the reference has a frame."""
    if reference is None:
        return np.zeros(len(planted), bool)
    return planted & np.isfinite(np.asarray(reference, np.float64)).all(axis=(1, 2))


def _stance(j, reference, skeleton) -> np.ndarray:
    """(T, F) the foot joints on the floor: the reference's contacts where a reference frame
    aligns (the foot lock puts the feet back on those), else the motion's own."""
    on = contacts(j, skeleton, floor_heights(j, skeleton))
    if reference is None:
        return on
    ref = np.asarray(reference, np.float64)
    known = np.asarray(np.isfinite(ref).all(axis=(1, 2)), bool)
    if known.any():
        seen = np.where(known[:, None, None], ref, 0.0)
        on[known] = contacts(seen, skeleton, floor_heights(ref[known], skeleton))[known]
    return on


def _lift_for(j, knee, foot, want, parents) -> np.ndarray:
    """(T,) how far the hip must rise (or drop) for the ankle to stand at ``foot`` (T, 3) with
    the knee at the wanted angle: the leg then reaches sqrt(a² + b² - 2ab cos θ) from the hip."""
    hip = parents[knee]
    ankle = next(c for c in range(len(parents)) if parents[c] == knee)
    thigh = np.linalg.norm(j[:, knee] - j[:, hip], axis=-1)
    shin = np.linalg.norm(j[:, ankle] - j[:, knee], axis=-1)
    cos = np.cos(np.radians(np.nan_to_num(want, nan=90.0)))
    reach = np.sqrt(np.maximum(thigh ** 2 + shin ** 2 - 2 * thigh * shin * cos, 1e-9))
    flat = np.linalg.norm((j[:, hip] - foot)[:, [0, 2]], axis=-1)
    return foot[:, 1] + np.sqrt(np.maximum(reach ** 2 - flat ** 2, 0.0)) - j[:, hip, 1]


def _pelvis_lift(j, goals, step) -> np.ndarray:
    """(T,) how far a JointGoal on the pelvis above the floor (a crouch) moves it; NaN where
    there is none."""
    T = len(j)
    out = np.full(T, np.nan)
    for g in goals:
        if isinstance(g, JointGoal) and g.joint == "pelvis" and g.target == "floor":
            a, b = max(0, step * g.steps[0]), min(T, step * g.steps[1])
            out[a:b] = g.offset[1] - j[a:b, 0, 1]
    return out


def _stand_at_bend(j, stance, want, skeleton, ease, pelvis) -> None:
    """In place: the body raised or lowered by the stance legs' lifts (the smaller of two that
    agree in sign, none where they disagree; between stances, and in the air, the lift runs
    on linearly) or, where a goal puts the pelvis at a height (``pelvis``, NaN elsewhere), by
    that; then each stance leg's ankle put back where it stood by two-bone IK."""
    T = len(j)
    parents = skeleton.parents
    ups = np.stack([np.where(planted, lift, np.nan) for planted, _, lift in stance.values()])
    signs = np.nan_to_num(np.sign(ups), nan=0.0)
    agree = np.all(signs >= 0, axis=0) | np.all(signs <= 0, axis=0)
    smallest = np.where(np.isnan(ups), np.inf, np.abs(ups)).argmin(axis=0)
    lift = np.take_along_axis(np.nan_to_num(ups), smallest[None], axis=0)[0] * agree
    lift = np.where(np.isfinite(pelvis), pelvis, lift)
    known = ~np.isnan(ups).all(axis=0) | np.isfinite(pelvis)
    t = np.arange(T)
    lift = np.interp(t, t[known], lift[known])
    asked = np.zeros(T, bool)
    for w in want.values():
        asked |= np.isfinite(w)
    lift = np.convolve(np.pad(lift, 1, mode="edge"), np.ones(3) / 3, mode="valid")
    lift *= _weights_of(asked, ease)
    j[..., 1] += lift[:, None]
    for ankle, (planted, foot, _) in stance.items():
        knee, hip = parents[ankle], parents[parents[ankle]]
        w = _weights_of(planted, ease)[:, None]
        goal = j[:, ankle] + w * (foot - j[:, ankle])
        new_knee, new_ankle = two_bone(j[:, hip], j[:, knee], j[:, ankle], goal, j[:, knee])
        move_joint(j, knee, new_knee - j[:, knee], parents, keep=ankle)
        move_joint(j, ankle, new_ankle - j[:, ankle], parents)


def _weights_of(mask: np.ndarray, ease: int) -> np.ndarray:
    """(T,) 1 on the mask's frames, a smoothstep down to 0 over ``ease`` frames around them."""
    idx = np.flatnonzero(mask)
    if not len(idx):
        return np.zeros(len(mask))
    t = np.arange(len(mask))
    k = np.clip(np.searchsorted(idx, t), 1, len(idx)) - 1                  # the mask frame before
    gap = np.minimum(np.abs(t - idx[k]), np.abs(idx[np.minimum(k + 1, len(idx) - 1)] - t))
    x = np.clip(1.0 - gap / max(ease, 1), 0.0, 1.0)                         # as reach.eased_weights
    return x * x * (3 - 2 * x)

