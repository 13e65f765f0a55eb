"""A first reach for the plan's joint goals, by two-bone IK (numpy, no model).

Refinement (refine.py) moves joints by small gradient steps from the draft; a pose far from the
draft's ("arms out to the sides" from arms hanging down, "hands behind the back") is more than
its few steps can travel. So before it, each JointGoal on the end of a two-bone limb (a wrist:
shoulder, elbow, wrist; an ankle: hip, knee, ankle) puts that limb on its target by the same
two-bone IK the foot lock uses (footing.py), eased in and out at the goal's frames; the elbow
or knee bends towards the pose's own aim for it where the plan has one, else where it bent.
Refinement then polishes: bone lengths, the codes, the feet, the floor.
"""

from __future__ import annotations

import numpy as np

from ...canonical import facing_directions
from ...codebook import VIRTUAL_JOINTS
from ...posecodes import encode, sample_indices
from ...skeleton import SMPL22, Skeleton
from ..plan import JointGoal, MeasureGoal, PoseGoal
from .footing import EASE, reach_drop, spacing, two_bone

LIMB_ENDS = ("_wrist", "_ankle")       # the ends of the two-bone limbs (shoulder/hip, elbow/knee)
LIMB_MIDDLES = ("_elbow", "_knee")
CARRYING = ("leg", "foot")             # body parts that stand on the floor (skeleton.BODY_PARTS)


def heading_basis(joints: np.ndarray, skeleton: Skeleton) -> np.ndarray:
    """(T, 3, 3) rows: the body's left, up and forward directions in world coordinates."""
    fwd = facing_directions(joints, skeleton)                                # (T, 3)
    left = np.stack([fwd[:, 2], np.zeros(len(fwd)), -fwd[:, 0]], axis=-1)
    up = np.broadcast_to([0.0, 1.0, 0.0], fwd.shape)
    return np.stack([left, up, fwd], axis=1)


def goal_points(joints: np.ndarray, goal: JointGoal, skeleton: Skeleton = SMPL22,
                share: float = 1.0) -> np.ndarray:
    """(T, 3) where the goal wants its joint at each frame: its target point plus the offset.
    A goal that spaces the feet (footing.spacing) moves its ankle sideways only, by ``share``
    of the way (a half when the other ankle has the mirror goal: each foot goes half the way)."""
    j = np.asarray(joints, np.float64)
    if goal.target == "floor":
        base = j[:, skeleton.index(goal.joint)] * [1.0, 0.0, 1.0]
    elif goal.target in VIRTUAL_JOINTS:
        base = j[:, [skeleton.index(n) for n in VIRTUAL_JOINTS[goal.target]]].mean(axis=1)
    else:
        base = j[:, skeleton.index(goal.target)]
    basis = heading_basis(j, skeleton)
    point = base + np.einsum("k,tkd->td", np.asarray(goal.offset, np.float64), basis)
    if spacing(goal):
        own, side = j[:, skeleton.index(goal.joint)], basis[:, 0]
        point = own + share * ((point - own) * side).sum(-1, keepdims=True) * side
    return point


def eased_weights(frames: tuple[int, int], T: int, ease: int) -> np.ndarray:
    """(T,) 1 over [a, b), a smoothstep down to 0 over ``ease`` frames each side."""
    t = np.arange(T)
    a, b = frames
    x = np.clip(np.minimum((t - a + ease) / max(ease, 1), (b - 1 + ease - t) / max(ease, 1)), 0, 1)
    x = np.where((t >= a) & (t < b), 1.0, x)
    return x * x * (3 - 2 * x)


def reach_goals(joints: np.ndarray, goals, movable: np.ndarray, codebook=None,
                step: int = 4, ease: int = EASE) -> np.ndarray:
    """(T, J, 3) with each limb that a goal names put on the goal's point over its frames
    (``step`` frames per code step): a JointGoal on a wrist or an ankle by two-bone IK, one on an
    elbow or a knee alone by swinging it about its limb's root-to-end axis (the hand or foot
    stays), and a MeasureGoal on the distance between a left and a right joint ("knees further
    apart") as each joint moved half the margin outward, the same ways. ``movable`` (J,) bool:
    the joints the plan may move; a limb with a fixed joint is left to refinement."""
    skeleton = codebook.skeleton if codebook is not None else SMPL22
    j = np.asarray(joints, np.float64).copy()
    T = len(j)
    parents = skeleton.parents
    joint_goals = [g for g in goals if isinstance(g, JointGoal)]
    aimed = {g.joint for g in joint_goals}
    pairs = {(g.joint, g.target) for g in joint_goals}
    placements = [(g.joint, g.steps, lambda j, g=g: goal_points(
        j, g, skeleton, 0.5 if (g.target, g.joint) in pairs else 1.0)) for g in joint_goals]
    placements += _apart(goals, codebook, skeleton)
    placements = _lower_for_feet(j, placements, movable, skeleton, step, ease)
    for name, steps, where in placements:
        if name not in skeleton.joints:
            continue
        end = skeleton.index(name)
        mid = parents[end]
        a, b = max(0, step * steps[0]), min(T, step * steps[1])
        if a >= b or not movable[end]:
            continue
        w = eased_weights((a, b), T, ease)[:, None]                                   # (T, 1)
        if name.endswith(LIMB_ENDS) and movable[mid]:
            # bend towards the plan's aim for the middle joint, if it has one, else as it bent
            bend = next((h for h in joint_goals if h.joint == skeleton.joints[mid]), None)
            pole = goal_points(j, bend, skeleton) if bend is not None else j[:, mid]
            new_mid, new_end = two_bone(j[:, parents[mid]], j[:, mid], j[:, end], where(j), pole)
            move_joint(j, mid, w * (new_mid - j[:, mid]), parents, keep=end)
            move_joint(j, end, w * (new_end - j[:, end]), parents)
        elif name.endswith(LIMB_MIDDLES) and not any(c in aimed for c in _children(end, parents)):
            tip = _children(end, parents)[0]
            move_joint(j, end, w * (_swing(j[:, mid], j[:, end], j[:, tip], where(j)) - j[:, end]),
                  parents, keep=tip)
    return j


def place_mirrored(joints: np.ndarray, reference: np.ndarray, goals, movable: np.ndarray,
                   skeleton: Skeleton = SMPL22, step: int = 4, ease: int = EASE) -> np.ndarray:
    """(T, J, 3) with the parts of each mirrored PoseGoal put where the goal wants them: each
    joint, relative to the pelvis in the heading frame, as the ``reference``'s (the source on the
    output's clock) mirror joint, x negated, eased in and out over ``ease`` frames. Refinement's
    few steps left a side swap 5-6 cm off the mirror (a mirrored punch lost its reach in front).
    Legs and feet are left to the foot passes (footing.py): they carry the body, and placed
    from the pelvis they fought the contacts (a mirrored kick lost its kick, its feet slid)."""
    j = np.asarray(joints, np.float64).copy()
    ref = np.asarray(reference, np.float64)
    T = min(len(j), len(ref))
    mirror = np.asarray(skeleton.mirror)
    for g in goals:
        if not isinstance(g, PoseGoal) or not g.mirror or g.hold_step is not None:
            continue
        named = np.asarray([k for k, p in enumerate(skeleton.body_part)
                            if p in g.parts and not p.endswith(CARRYING) and k and movable[k]], int)
        a, b = max(0, step * g.steps[0]), min(T, step * g.steps[1])
        if not len(named) or a >= b:
            continue
        w = eased_weights((a, b), T, ease)[:, None, None]                       # (T, 1, 1)
        local = np.einsum("tkd,tjd->tjk", heading_basis(ref[:T], skeleton),
                          ref[:T, mirror[named]] - ref[:T, :1])                  # (T, n, 3)
        local[..., 0] *= -1                                         # x is the body's left
        target = j[:T, :1] + np.einsum("tjk,tkd->tjd", local, heading_basis(j[:T], skeleton))
        j[:T, named] += w * (target - j[:T, named])
    return j


def _lower_for_feet(j: np.ndarray, placements, movable, skeleton, step: int, ease: int) -> list:
    """Ankle placements fixed where they are asked for now, and the body lowered (in place)
    where a leg cannot reach its place from the hip (feet set wide apart): the pelvis drops
    as a person's does."""
    T = len(j)
    ankles = [foot[0] for foot in skeleton.feet]
    targets = [j[:, k].copy() for k in ankles]
    masks = [np.zeros(T, bool) for _ in ankles]
    out = []
    for name, steps, where in placements:
        k = skeleton.index(name) if name in skeleton.joints else -1
        if k in ankles and movable[k]:
            point = where(j)
            a, b = max(0, step * steps[0]), min(T, step * steps[1])
            i = ankles.index(k)
            targets[i][a:b], masks[i][a:b] = point[a:b], True
            out.append((name, steps, lambda _j, point=point: point))
        else:
            out.append((name, steps, where))
    if any(m.any() for m in masks) and all(movable[skeleton.parents[k]] for k in ankles):
        j[..., 1] -= reach_drop(j, targets, masks, skeleton, ease)[:, None]
    return out


def _children(k: int, parents) -> list[int]:
    return [c for c in range(len(parents)) if parents[c] == k]


def move_joint(j: np.ndarray, k: int, delta: np.ndarray, parents, keep: int | None = None) -> None:
    """Joint ``k`` moved by ``delta`` (T, 3) with everything below it, except the subtree from
    ``keep`` (a child the caller places itself, or holds)."""
    j[:, k] += delta
    for c in range(len(parents)):
        held = keep is not None and (c == keep or descends(c, keep, parents))
        if descends(c, k, parents) and not held:
            j[:, c] += delta


def _swing(root, mid, end, target):
    """The middle joint (T, 3) turned about the root-to-end axis (so both bones keep their
    lengths and the end stays) to where it comes nearest ``target``."""
    u = end - root
    u = u / np.linalg.norm(u, axis=-1, keepdims=True).clip(1e-9)
    centre = root + ((mid - root) * u).sum(-1, keepdims=True) * u
    radius = np.linalg.norm(mid - centre, axis=-1, keepdims=True)
    want = (target - centre) - ((target - centre) * u).sum(-1, keepdims=True) * u
    norm = np.linalg.norm(want, axis=-1, keepdims=True)
    return np.where(norm > 1e-6, centre + want / norm.clip(1e-9) * radius, mid)


def _limb_joint(k: int, skeleton) -> int:
    """A toe stands for its ankle (the end of the leg the IK moves)."""
    name, parent = skeleton.joints[k], skeleton.parents[k]
    if not name.endswith(LIMB_ENDS + LIMB_MIDDLES) and parent >= 0 \
            and skeleton.joints[parent].endswith(LIMB_ENDS):
        return parent
    return k


def _apart(goals, codebook, skeleton) -> list:
    """MeasureGoals on the distance between a left and a right joint, as one placement per
    joint: half the margin further out (or in) along the line between them."""
    if codebook is None:
        return []
    out = []
    for g in goals:
        if not isinstance(g, MeasureGoal):
            continue
        cat = codebook.categories[g.category]
        if cat.type.name != "distance" or not all(n in skeleton.joints for n in cat.joints):
            continue
        ia, ib = (_limb_joint(skeleton.index(n), skeleton) for n in cat.joints)
        if skeleton.mirror[ia] != ib:
            continue
        for me, other in ((ia, ib), (ib, ia)):
            def where(j, me=me, other=other, g=g):
                line = j[:, me] - j[:, other]
                unit = line / np.linalg.norm(line, axis=-1, keepdims=True).clip(1e-9)
                return j[:, me] + unit * (g.direction * g.margin / 2)
            out.append((skeleton.joints[me], g.steps, where))
    return out


def descends(c: int, k: int, parents) -> bool:
    """Whether joint ``c`` lies below joint ``k`` in the tree."""
    while c >= 0:
        c = parents[c]
        if c == k:
            return True
    return False


def reached_codes(reached: np.ndarray, draft: np.ndarray, grid: np.ndarray, codebook) -> np.ndarray:
    """``grid`` with the cells of the categories whose joints the reach moved, over the steps it
    moved them, read off the reached motion instead (posecodes.encode)."""
    moved = np.abs(np.asarray(reached) - np.asarray(draft)).max(axis=2) > 1e-6        # (T, J)
    if not moved.any():
        return grid
    new = encode(np.asarray(reached, np.float32), codebook=codebook)
    if new.shape != np.shape(grid):
        return grid
    index = sample_indices(len(reached))
    out = np.array(grid, copy=True)
    for cat in codebook.categories:
        joints = [n for name in cat.joints for n in codebook.virtual_joints.get(name, (name,))]
        cols = [codebook.skeleton.index(n) for n in joints if n in codebook.skeleton.joints]
        steps = moved[index][:, cols].any(axis=1)
        out[steps, cat.id] = new[steps, cat.id]
    return out
