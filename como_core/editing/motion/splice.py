"""Edited grid → motion, two ways with one signature (the edit benchmark measures which is better).

- ``decode_whole``: decode the whole edited grid (the paper's way); the source motion is unused.
- ``refine``: ``crossfade``, then the edited steps' joints moved (bone lengths kept) until the
  parser's measurements fall in the edited codes' intervals, the plan's goals hold and the feet
  keep the source's contacts (refine.py).
- ``crossfade``: keep the source motion where the grid is unchanged and take the decoded motion
  over the edited steps. The decoded motion is moved (turned about Y and shifted on the floor) to
  meet the source where the edit begins, the source after the edit is moved to continue from the
  decoded motion where it ends, and each seam is blended over ``margin`` frames: root position
  linearly, heading by the shorter angle, and the root-relative pose in each motion's own heading
  frame (so that a blend of two slightly turned poses does not shrink the body).

The edited steps are found by comparing the grids (common first and last steps), so a time
stretch, an insert or a delete is handled: the source after the edit shifts by the change in
length. Both return (4 L', J, 3) joints for an edited grid of L' steps at 20 fps.

``parts`` (the body parts the plan names, parts.py) hold the rest of the body at the source's in
``crossfade`` and ``refine`` when the edit keeps the clip's length: over the edited steps, the
bones of the named parts come from the decoded motion (in its heading frame) and every other
bone, the root's path and heading (unless "trajectory" is named) and the pelvis height (unless
a leg is) from the source. So an edited arm no longer slows the walk the decoder re-synthesized
around it. ``goals`` (plan.py) are realized by ``refine``.

``decoder`` is anything with ``decode_levels(levels, conform=...) -> (4L, J, 3) joints``
(models.decoder). The splices decode with the turns held to the turn codes but not the limbs to
the pose codes (``EDIT_CONFORM``): the refinement already moves the edited limbs to their codes,
and the pose pass would cost more than the draft's latency budget (docs/RESULTS.md).
"""

from __future__ import annotations

import numpy as np

from ...canonical import facing_directions
from ...codebook import codebook_for, codebook_named
from ...kinematics import bone_lengths, with_bone_lengths
from ...posecodes import STEP
from ...skeleton import SMPL22
from ..parts import Hold
from ..plan import JointGoal, RootGoal
from .bend import bend_hinges, lean_trunk
from .footing import bound_root_speed, lift_above_floor, lock_feet, per_swing, placed_feet, plant_feet, released_feet
from .physics import floor_heights
from .reach import place_mirrored, reach_goals, reached_codes
from .retime import common_ends, fit_steps, retime

DEFAULT_MARGIN = 6     # frames blended at each seam (0.3 s)
EDIT_CONFORM = ("turns",)   # decode_levels' conformance passes for edits (module doc)


changed_steps = common_ends      # (p, q): the grids' common first and last steps


def decode_whole(decoder, source_joints: np.ndarray, source_grid: np.ndarray,
                 edited_grid: np.ndarray, margin: int = DEFAULT_MARGIN, goals=(), parts=()) -> np.ndarray:
    """The decoder's motion for the whole edited grid (the paper's way: nothing held)."""
    return np.asarray(decoder.decode_levels(edited_grid, conform=EDIT_CONFORM), dtype=np.float32)


def _yaw(joints: np.ndarray) -> np.ndarray:
    """(T,) heading angle per frame, from +Z towards +X (canonical.heading_angles' convention)."""
    fwd = facing_directions(joints)
    return np.arctan2(fwd[:, 0], fwd[:, 2])


def _turn(points: np.ndarray, yaw) -> np.ndarray:
    """Turn points (..., 3) about Y by ``yaw`` (broadcast over leading axes), heading += yaw."""
    c, s = np.cos(yaw), np.sin(yaw)
    x, y, z = points[..., 0], points[..., 1], points[..., 2]
    return np.stack([c * x + s * z, y, -s * x + c * z], axis=-1)


def _heading_near(joints: np.ndarray, frame: int, radius: int = 2) -> float:
    """Heading around one frame (a few frames' forward vectors averaged, for steadiness)."""
    lo, hi = max(0, frame - radius), min(len(joints), frame + radius + 1)
    fwd = facing_directions(joints[lo:hi]).mean(axis=0)
    return float(np.arctan2(fwd[0], fwd[2]))


def _place(motion: np.ndarray, frame: int, onto: np.ndarray, onto_frame: int) -> np.ndarray:
    """``motion`` turned and shifted on the floor so that at ``frame`` its root and heading are
    those of ``onto`` at ``onto_frame``."""
    yaw = _heading_near(onto, onto_frame) - _heading_near(motion, frame)
    pivot = motion[frame, 0] * np.array([1.0, 0.0, 1.0])
    target = onto[onto_frame, 0] * np.array([1.0, 0.0, 1.0])
    return _turn(motion - pivot, yaw) + target


def _blend(a: np.ndarray, b: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Per-frame blend of two (T, J, 3) motions, w = 0 → a, 1 → b (see the module notes)."""
    ya, yb = _yaw(a), _yaw(b)
    dyaw = (yb - ya + np.pi) % (2 * np.pi) - np.pi
    ra, rb = a[:, :1] * [1.0, 0.0, 1.0], b[:, :1] * [1.0, 0.0, 1.0]    # (T, 1, 3) root on floor
    pose_a = _turn(a - ra, -ya[:, None])                                # (T, J, 3) heading frame
    pose_b = _turn(b - rb, -yb[:, None])
    w3 = w[:, None, None]
    pose = (1 - w3) * pose_a + w3 * pose_b
    yaw = ya + w * dyaw
    return _turn(pose, yaw[:, None]) + (1 - w3) * ra + w3 * rb


def _ramp(x: np.ndarray) -> np.ndarray:
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3 - 2 * x)                                          # smoothstep


def _leg(joints: np.ndarray, skeleton) -> float:
    """Mean length of the bone chains from the pelvis down to each ankle."""
    lengths, parents = bone_lengths(joints, skeleton.parents), skeleton.parents
    total = []
    for foot in skeleton.feet:
        j, n = foot[0], 0.0
        while parents[j] >= 0:
            j, n = parents[j], n + lengths[j]
        total.append(n)
    return max(float(np.mean(total)), 1e-6)


def hold_parts(source: np.ndarray, edited: np.ndarray, hold: Hold, skeleton=SMPL22) -> np.ndarray:
    """(T, J, 3): ``edited``'s bones for the joints ``hold`` lets move, the source's for the
    others, each in its own motion's heading frame, chained from the source's root (or the
    edited one's where the edit owns the path or the height). Same length."""
    src, out = np.asarray(source, np.float64), np.asarray(edited, np.float64)
    if not hold.anything:
        return out
    parents = np.asarray(skeleton.parents)
    ys, ye = _yaw(src), _yaw(out)
    moved = out[:, 1:] - out[:, parents[1:]]                           # (T, J-1, 3)
    # the decoder's bones, at the source's lengths: one figure, whichever motion a bone is from
    moved *= bone_lengths(src, parents)[1:, None] / np.linalg.norm(moved, axis=-1, keepdims=True).clip(1e-9)
    bones = np.zeros_like(src)
    bones[:, 1:] = np.where(hold.joints[1:, None], _turn(moved, -ye[:, None]),
                            _turn(src[:, 1:] - src[:, parents[1:]], -ys[:, None]))
    root = (src if hold.path else out)[:, 0].copy()
    # the decoder's pelvis height, scaled by how much longer the source's legs are than its
    root[:, 1] = src[:, 0, 1] if hold.height else out[:, 0, 1] * _leg(src, skeleton) / _leg(out, skeleton)
    bones = _turn(bones, (ys if hold.path else ye)[:, None])
    pos = np.empty_like(src)
    pos[:, 0] = root
    for parent, child in skeleton.bones():                             # parents come first
        pos[:, child] = pos[:, parent] + bones[:, child]
    return pos


def _played(source_joints, source_grid, edited_grid):
    """The retiming of the source (retime.py), and the motion and grid the edit's cell changes
    are spliced onto: the retimed source where the edit changed the length by playing a window
    at another rate or holding it, else the source itself (a cut has nothing to play)."""
    rt = retime(source_joints, source_grid, edited_grid)
    if len(source_grid) != len(edited_grid) and rt.window[1] > rt.window[0]:
        return rt, rt.joints, rt.grid
    return rt, fit_steps(source_joints, len(source_grid)), np.asarray(source_grid)


def crossfade(decoder, source_joints: np.ndarray, source_grid: np.ndarray,
              edited_grid: np.ndarray, margin: int = DEFAULT_MARGIN, goals=(), parts=()) -> np.ndarray:
    """The source outside the edited steps, the decoded motion inside, blended at the seams; a
    retimed window is the source's own frames played at the new rate (retime.py)."""
    rt, src, base = _played(source_joints, source_grid, edited_grid)
    Ls, Le = len(base), len(edited_grid)
    p, q = changed_steps(base, edited_grid)
    if Ls == Le and p + q >= Ls:                   # no code changed (beyond a retiming)
        if not rt.retimed.any():
            return lift_above_floor(with_root_goals(src, goals, floor_heights(src)))
        return grounded(src, source_joints, source_grid, edited_grid, goals, parts)
    n = STEP * Le
    shift = STEP * (Le - Ls)                       # source frame of output frame t after the edit
    entry, exit_out = STEP * p, STEP * (Le - q)    # edited frames [entry, exit_out) of the output
    dec = np.asarray(decoder.decode_levels(edited_grid, conform=EDIT_CONFORM), dtype=np.float64)[:n]
    dec = _place(dec, min(entry, n - 1), src, min(entry, len(src) - 1))
    hold = Hold(parts)
    if Ls == Le and hold.anything:
        dec = hold_parts(src, dec, hold)
    # after the edit the source goes on from where the edit left the body (a stop in the middle
    # must not catch up with the source's path), unless the path is the source's own
    tail = src if Ls == Le and hold.anything and hold.path else \
        _place(src, min(exit_out - shift, len(src) - 1), dec, min(exit_out, n - 1))

    t = np.arange(n, dtype=np.float64)
    m = max(float(margin), 1e-6)
    w_in = _ramp((t - entry) / m + 0.5) if p > 0 else np.ones(n)
    w_out = _ramp((exit_out - t) / m + 0.5) if q > 0 else np.ones(n)
    w = np.minimum(w_in, w_out)
    head = src[np.clip(t.astype(int), 0, len(src) - 1)]
    back = tail[np.clip(t.astype(int) - shift, 0, len(src) - 1)]
    ref = np.where((t < (entry + exit_out) / 2)[:, None, None], head, back)
    # the source's bone lengths first (where the decoded motion is blended in): fixing them later
    # (the studio does) would move the feet again
    out = _blend(ref, dec, w)
    fixed = with_bone_lengths(out, SMPL22.parents, bone_lengths(src, SMPL22.parents))
    out = np.where((w > 0)[:, None, None], fixed, out)
    return grounded(out, source_joints, source_grid, edited_grid, goals, parts)


def grounded(joints: np.ndarray, source_joints: np.ndarray, source_grid: np.ndarray,
             edited_grid: np.ndarray, goals=(), parts=()) -> np.ndarray:
    """A spliced motion with its feet back on the source's contacts (footing.lock_feet, unless
    the legs are held and cannot have left them; in a retimed window sliding no faster than the
    source's feet did), the root's goals met and nothing under the floor."""
    src = fit_steps(source_joints, len(source_grid))
    hold = Hold(parts)
    rt = retime(source_joints, source_grid, edited_grid)
    out = joints
    legs_held = hold.path and hold.height and not hold.joints[list(SMPL22.feet[0] + SMPL22.feet[1])].any()
    if rt.retimed.any() or not legs_held:
        ref = rt.joints
        # only where the motion is not the source's own (a retimed frame is not)
        moved = rt.retimed | ~np.isfinite(ref).all(axis=(1, 2)) \
            | (np.abs(out - np.nan_to_num(ref)).max(axis=(1, 2)) > 1e-6)
        for g in goals:                            # planted feet are held by their goal instead
            if isinstance(g, RootGoal) and g.plant_feet:
                moved[STEP * g.steps[0]:STEP * g.steps[1]] = False
        # feet the goals place (apart, together, lifted) stand where they put them, or are free
        codebook = codebook_for(edited_grid)
        floor = floor_heights(src)
        moving, placed, lifted = released_feet(goals, len(out), codebook=codebook, floor=floor)
        on_ground = feet_on_ground(edited_grid, base=rt.grid) & ~lifted
        out = lock_feet(out, ref, follow=hold.path, grounded=on_ground, frames=moved,
                        pace=rt.pace, placed=placed, moving=moving,
                        stand=placed_feet(goals, len(out), codebook=codebook, floor=floor))
    return lift_above_floor(with_root_goals(out, goals, floor_heights(src)))


def feet_on_ground(grid: np.ndarray, skeleton=SMPL22, base: np.ndarray | None = None) -> np.ndarray:
    """(4 L, feet) bool: where the grid's ground-contact codes of each foot's joints say it is on
    the ground (True where the codebook has no such code for a foot). With ``base`` (the codes
    of the motion the edit starts from, same length), only where the edit itself lifted a foot
    is it False: a step's code samples one frame of four, and a foot the source plants between
    two lifted samples (a quick walk's stance) is still on the floor."""

    codebook = codebook_for(grid)
    out = np.ones((len(grid), len(skeleton.feet)), bool)
    for g in codebook.groups:
        if g.type.measure != "height":
            continue
        touching = int(g.type.quantize(np.zeros(1))[0])               # the level of height 0
        for col, joints in zip(g.columns, g.joint_index):
            for k, foot in enumerate(skeleton.feet):
                if joints[0] in foot:
                    on = np.asarray(grid)[:, col] == touching
                    if base is not None:
                        on |= np.asarray(base)[:, col] != touching
                    out[:, k] &= on
    return np.repeat(out, STEP, axis=0)


def with_root_goals(joints: np.ndarray, goals, floor: np.ndarray) -> np.ndarray:
    """The motion with each RootGoal's speed bounds met by moving the body on the floor (a stop
    stops at once) and, where it asks, the feet put flat on the floor (``floor``: the source's
    foot floor heights); the refinement then holds the feet still."""
    for g in goals:
        if not isinstance(g, RootGoal):
            continue
        frames = (STEP * g.steps[0], STEP * g.steps[1])
        if g.min_speed is not None or g.max_speed is not None:
            joints = bound_root_speed(joints, frames, g.min_speed, g.max_speed)
        if g.plant_feet:
            joints = plant_feet(joints, frames, floor)
    return joints


def aligned_source(source_joints: np.ndarray, source_grid: np.ndarray, edited_grid: np.ndarray) -> np.ndarray:
    """(4 L', J, 3): the source frame each frame of the edited motion plays (retime.py): over a
    window whose length the edit changed, the source's window played at the new length (an
    inserted pause holds the frame before it)."""
    return retime(source_joints, source_grid, edited_grid).joints


def refine_spliced(draft: np.ndarray, source_joints: np.ndarray, source_grid: np.ndarray,
                   edited_grid: np.ndarray, codebook_name: str | None = None, goals=(), parts=()) -> np.ndarray:
    """A spliced draft with its edited steps (and its goals' steps) refined (refine.py); a
    retimed window counts as edited only where its codes differ from what the retimed source
    shows."""
    from .refine import refine

    rt, _, base = _played(source_joints, source_grid, edited_grid)
    p, q = changed_steps(base, edited_grid)
    L = len(edited_grid)
    if len(base) == L and p + q >= L and not goals:
        return np.asarray(draft, np.float32)       # nothing changed (but the clock)
    same = np.shape(base) == np.shape(edited_grid)
    focus = np.asarray(edited_grid) != np.asarray(base) if same else None   # the cells it asked for lead
    steps = (p, L - q) if p + q < L else (0, 0)    # (0, 0): goals only, no code step changed
    if codebook_name is None:
        codebook = codebook_for(edited_grid)
    else:
        codebook = codebook_named(codebook_name)
    # limbs that goals place far from the draft are put near their targets first (reach.py);
    # where they moved, refinement holds the codes the reached pose reads as (the goal decides
    # where the hand goes, the codes only said roughly)
    hold = Hold(parts, codebook.skeleton)
    reached = reach_goals(place_mirrored(draft, rt.joints, goals, hold.joints, codebook.skeleton, STEP),
                          goals, hold.joints, codebook, STEP)
    target_grid = reached_codes(reached, draft, edited_grid, codebook)
    # knees and elbows the edit bends far are set there first (bend.py): refinement's steps
    # are short, and a straightened stance knee needs the pelvis to rise
    reached = lean_trunk(reached, rt.joints, goals, hold.joints, codebook, STEP)
    reached = bend_hinges(reached, rt.joints, target_grid, focus, goals, hold.joints, codebook,
                          STEP, height_free=not hold.height)
    out = refine(reached, target_grid, steps, codebook, focus=focus, goals=tuple(goals),
                 parts=tuple(parts), reference=rt.joints, pace=rt.pace)
    # the goals' limbs back on their targets (refinement's first steps jostle a pose that
    # already holds), then the contacts and the root's goals once more: the codes may have
    # pulled a foot up
    out = reach_goals(place_mirrored(out, rt.joints, goals, hold.joints, codebook.skeleton, STEP),
                      goals, hold.joints, codebook, STEP)
    out = grounded(out, source_joints, source_grid, edited_grid, goals, parts)
    # the foot lock bends a straightened stance knee again (its hip stays): once more, the
    # feet kept where the lock put them
    bent = bend_hinges(out, rt.joints, target_grid, focus, goals, hold.joints, codebook, STEP,
                       height_free=not hold.height, on_prints=hold.path)
    return out if bent is out else lift_above_floor(bent)


def crossfade_refined(decoder, source_joints: np.ndarray, source_grid: np.ndarray,
                      edited_grid: np.ndarray, margin: int = DEFAULT_MARGIN, goals=(), parts=()) -> np.ndarray:
    """crossfade, then refined until the parser reads the edited codes and the goals hold."""
    out = crossfade(decoder, source_joints, source_grid, edited_grid, margin, goals=goals, parts=parts)
    return refine_spliced(out, source_joints, source_grid, edited_grid, goals=goals, parts=parts)


SPLICES = {"decode": decode_whole, "crossfade": crossfade, "refine": crossfade_refined}


def with_source_tail(joints: np.ndarray, source_joints: np.ndarray, source_grid: np.ndarray,
                     edited_grid: np.ndarray, edited_to: int) -> np.ndarray:
    """``joints`` (the motion of the edited grid's whole steps) with the source's last frames that
    no whole code step holds (up to STEP - 1) appended, continuing from its last frame: so an
    edit that ends before the clip's end (``edited_to``: the end of its window in the source's
    steps) keeps every frame of it. An edit that reaches the last step gets no tail: the source's
    frames would undo what it asked for there (a stop, a slower pace)."""
    whole = len(source_grid) * STEP
    if (len(source_joints) <= whole or not len(joints) or edited_to >= len(source_grid)
            or changed_steps(source_grid, edited_grid)[1] == 0):
        return joints
    placed = _place(np.asarray(source_joints[whole - 1:], np.float64), 0, joints, len(joints) - 1)
    return np.concatenate([joints, placed[1:]]).astype(np.float32)


def splice(method: str, decoder, source_joints, source_grid, edited_grid,
           margin: int = DEFAULT_MARGIN, goals=(), parts=(), plan=None) -> np.ndarray:
    """The motion of ``edited_grid`` by one of SPLICES; ``goals`` and ``parts`` are an EditPlan's
    (or give the ``plan``)."""
    if plan is not None:
        goals, parts = plan.goals, plan.parts
    if method not in SPLICES:
        raise ValueError(f"unknown splice {method!r} (known: {', '.join(SPLICES)})")
    if any(isinstance(g, JointGoal) and g.swings for g in goals):       # "on every step"
        goals = per_swing(goals, retime(source_joints, source_grid, edited_grid).joints, step=STEP)
    return SPLICES[method](decoder, source_joints, source_grid, edited_grid, margin, goals=goals, parts=parts)
