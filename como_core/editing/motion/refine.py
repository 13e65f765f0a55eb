"""Refinement: nudge a spliced motion until the parser reads the edited codes, the plan's goals
hold, and the feet stay on the floor.

The decoder realizes about 70 % of an edited grid's angle codes (docs/EDIT_BENCHMARK.md): it has
seen only real code combinations, and an edit makes new ones. Refinement closes the gap the
way an animator would with IK: it moves the joints of the edited frames, keeping bone lengths,
with a smooth, small correction that fades out at the window's edges, until

- each static measurement of the parser (angles, distances, offsets, orientations, heights, as in
  posecodes.py, here in torch so it has gradients) falls inside its code's interval;
- the plan's goals hold (plan.py): a joint near a joint or body point (JointGoal), the root's
  horizontal speed within bounds with the feet planted (RootGoal), a category's measure past
  the source's by a margin (MeasureGoal), body parts playing the source's pose, mirrored or
  held at one step (PoseGoal);
- the feet keep the source's contacts (physics.py): at the heights the source had and sliding
  no faster than it did; in a retimed window, where the reference has no frame, a foot near the
  floor slides no faster than the source's feet do on average; and no joint goes below the floor.

Only the joints of the parts the plan names move (parts.py), and the root only where its path or
height is the edit's. Trajectory codes are left to the decoder.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from ...codebook import Codebook
from ...kinematics import bone_lengths
from ...motion import CANONICAL_FPS
from ...posecodes import OFFSET, STEP, _basis, _points, sample_indices
from ..parts import Hold
from ..plan import JointGoal, MeasureGoal, PoseGoal, RootGoal
from . import physics
from .footing import released_feet, spacing

# measurement scale per measure: hinge losses are in these units, margins a fraction of them
SCALES = {"angle": 10.0, "distance": 0.1, "offset": 0.1, "orientation": 10.0, "height": 0.05}
MARGIN = 0.15                     # stay this share of a scale inside the interval
HEIGHT_SCALE = 0.05               # m: contact heights, the floor, planted feet
SLIDE_SCALE = 0.01                # m per frame of foot slide beyond the allowed
SPEED_SCALE = 0.1                 # m/s: root speed bounds
REACH_SCALE = 0.05                # m: joint goals


@dataclass(frozen=True)
class RefineConfig:
    iterations: int = 20          # Adam steps (40 gain 2 points of adherence for twice the time)
    lr: float = 0.03              # Adam step size (meters of bone direction, root position)
    fade: int = 6                 # frames of ramp where the window meets unchanged frames
    smooth: float = 1.0           # weight of the correction's acceleration
    stay: float = 0.5             # weight of the correction's size
    others: float = 0.1           # weight of unchanged cells when a focus is given
    goal: float = 4.0             # weight of the plan's goals
    contact: float = 1.0          # weight of the feet's contact heights and slide
    floor: float = 10.0           # weight of joints below the floor
    # frames the correction is averaged over (triangular, centred): the codes weigh on one
    # sampled frame per step, and Adam moves every frame's own parameters by about its step
    # size, so unsmoothed corrections made a sawtooth at the code rate (jerky, busier motion)
    window: int = 9


DEFAULT = RefineConfig()


DTYPE = torch.float32        # single precision: millimetres are plenty, and it runs faster


def _f(x) -> torch.Tensor:
    """A float tensor of the refinement's dtype from numbers, bools or an array."""
    return torch.as_tensor(np.asarray(x, dtype=np.float64), dtype=DTYPE)


def _dot(a, b):
    return (a * b).sum(dim=-2)


def _angle(p, t, basis):
    a, b = p[:, 0] - p[:, 1], p[:, 2] - p[:, 1]
    cos = _dot(a, b) / torch.sqrt((_dot(a, a) * _dot(b, b)).clamp_min(1e-18))   # no inf gradient at 0
    return torch.rad2deg(torch.arccos(cos.clamp(-1 + 1e-6, 1 - 1e-6)))


def _distance(p, t, basis):
    d = p[:, 0] - p[:, 1]
    return torch.sqrt(_dot(d, d).clamp_min(1e-12))


def _offset(p, t, basis):
    return _dot(p[:, 0] - p[:, 1], basis[t.axis])


def _orientation(p, t, basis):
    d = p[:, 1] - p[:, 0]
    cos = d[:, 1].abs() / torch.sqrt(_dot(d, d).clamp_min(1e-18))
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


def _ancestry(parents) -> np.ndarray:
    """(J, J) A[j, k] = 1 when bone k (the bone into joint k) lies on the path from the root to
    joint j: forward kinematics is then one matrix product, joints = root + A @ bones."""
    J = len(parents)
    A = np.zeros((J, J))
    for j in range(1, J):
        k = j
        while k > 0:
            A[j, k] = 1.0
            k = parents[k]
    return A


def _fk(root, dirs, lengths, ancestry):
    """root (W, 3), dirs (W, J, 3) (the root's row unused) → joints (W, J, 3)."""
    bones = dirs / dirs.norm(dim=-1, keepdim=True).clamp_min(1e-9) * lengths[:, None]
    return root[:, None] + torch.einsum("jk,wkd->wjd", ancestry, bones)


def _lowpass(width: int, frames: int) -> torch.Tensor | None:
    """(W, W) rows averaging each frame with its neighbours (a triangle ``width`` frames wide,
    rows renormalized at the window's ends); None when there is nothing to average."""
    half = max(width, 1) // 2
    if half == 0 or frames < 2:
        return None
    t = np.arange(frames)
    w = np.clip(half + 1 - np.abs(t[:, None] - t[None, :]), 0, None).astype(np.float64)
    return _f(w / w.sum(axis=1, keepdims=True))


def _smoothed(x: torch.Tensor, m: torch.Tensor | None) -> torch.Tensor:
    """(W, ...) averaged along time by the rows of ``m`` (_lowpass)."""
    return x if m is None else (m @ x.reshape(len(x), -1)).reshape(x.shape)


def _step_frames(steps: tuple[int, int], index: np.ndarray, f0: int, f1: int) -> np.ndarray:
    """Window-relative frames of code steps [s0, s1) that fall inside [f0, f1)."""
    s0, s1 = max(0, steps[0]), min(len(index), steps[1])
    if s0 >= s1:
        return np.zeros(0, np.int64)
    lo, hi = int(index[s0]) - OFFSET, int(index[s1 - 1]) - OFFSET + STEP
    return np.arange(max(lo, f0), min(hi, f1)) - f0


def _span(steps: tuple[int, int], goals, num_steps: int) -> tuple[int, int]:
    """The code steps to refine: the edited ones and every goal's."""
    spans = [tuple(steps)] + [tuple(g.steps) for g in goals]
    spans = [(max(0, a), min(num_steps, b)) for a, b in spans if min(num_steps, b) > max(0, a)]
    if not spans:
        return 0, 0
    return min(a for a, _ in spans), max(b for _, b in spans)


class _Terms:
    """The loss terms of one refinement, set up once (numpy, indices, targets) and evaluated
    each iteration on the moved window ``out`` (W, J, 3)."""

    def __init__(self, base: np.ndarray, f0: int, f1: int, index: np.ndarray, a: int, b: int,
                 grid: np.ndarray, codebook: Codebook, focus, goals, reference, moving: np.ndarray,
                 lifts: bool, feet_move: bool, cfg: RefineConfig, pace=None):
        self.cfg = cfg
        skeleton = codebook.skeleton
        W = len(base)
        basis_all = _basis(_points(base, codebook), codebook, "heading")          # (3, 3, W)
        self.local = torch.as_tensor(index[a:b] - f0)
        self.basis = _f(basis_all[:, :, index[a:b] - f0])
        self.virtual = [list(v) for v in codebook.virtual_index]
        self.codebook = codebook
        self.codes = []
        for g in codebook.groups:
            if g.type.measure not in MEASURES:
                continue
            live = moving[g.joint_index].any(axis=1) | (lifts and g.type.measure == "height")   # (C,)
            if not live.any():
                continue
            cols, joint_index = g.columns[live], g.joint_index[live]
            lo, hi = _intervals(codebook, np.asarray(grid)[a:b], cols, g.type)
            scale = SCALES[g.type.measure]
            w = np.ones(lo.shape) if focus is None else np.where(np.asarray(focus)[a:b, cols].T, 1.0, cfg.others)
            self.codes.append((g, torch.as_tensor(joint_index), _f(lo + MARGIN * scale),
                               _f(hi - MARGIN * scale), scale, _f(w)))
        self.feet = physics.foot_joints(skeleton)
        ref = None if reference is None else np.asarray(reference, np.float64)
        aligned = np.zeros(len(base), bool) if ref is None else np.isfinite(ref[f0:f1]).all(axis=(1, 2))
        known = ref[np.isfinite(ref).all(axis=(1, 2))] if ref is not None else base
        floor = physics.floor_heights(known if len(known) else base, skeleton)            # (F,)
        self.floor_h = _f(floor)
        self.contact = None
        if feet_move:
            free, _, lifted = released_feet(goals, f1, skeleton, STEP, codebook, floor)   # placed: as the source
            self.contact = self._contacts(base, ref, f0, f1, aligned, known, floor, skeleton,
                                          None if pace is None else np.asarray(pace)[f0:f1],
                                          free[f0:f1], lifted[f0:f1])
        self.goals = [self._goal(g, base, f0, f1, index, basis_all, ref, aligned, codebook, skeleton)
                      for g in goals]
        self.goals = [g for g in self.goals if g is not None]
        del W

    def _contacts(self, base, ref, f0, f1, aligned, known, floor, skeleton, pace=None,
                  free=None, lifted=None):
        """Where each foot joint keeps a height and how far it may slide per frame: at the
        reference's contacts its height and its slide there (divided by the ``pace`` where the
        reference plays the source faster); where there is no reference a foot near the floor
        slides no more than the source's feet do on average. Where a goal moves a foot to a new
        place (footing.released_feet: ``free``) it may slide; where one lifts it, it is free."""
        on = physics.near_floor(base, floor, skeleton)                                   # (W, F)
        keep = np.zeros(on.shape, bool)
        y = np.broadcast_to(floor, on.shape).copy()
        limit = np.full(on.shape, physics.skate(known, floor, skeleton) / CANONICAL_FPS)
        if aligned.any():
            full = np.where(np.isfinite(ref).all(axis=(1, 2))[:, None, None], ref, 0.0)
            c = physics.contacts(full, skeleton, floor)[f0:f1]
            on[aligned] = keep[aligned] = c[aligned]
            y[aligned] = ref[f0:f1][aligned][:, self.feet, 1]
            step = np.linalg.norm(np.diff(ref[f0:f1][:, self.feet][..., [0, 2]], axis=0), axis=-1)  # (W-1, F)
            step = np.concatenate([step, step[-1:]]) if len(step) else np.zeros_like(y)
            if pace is not None:
                step = step / np.maximum(pace, 1.0)[:, None]
            limit[aligned] = np.nan_to_num(step[aligned], nan=0.0)
        if lifted is not None:
            per_joint = np.repeat(lifted, [len(foot) for foot in skeleton.feet], axis=1)
            on &= ~per_joint
            keep &= ~per_joint
        if free is not None:
            limit[free] = np.inf
        if not on.any():
            return None
        both = on[1:] & on[:-1]                                                          # (W-1, F)
        return (_f(keep), _f(y), _f(both),
                _f(np.minimum(limit[1:], limit[:-1])))

    def _goal(self, goal, base, f0, f1, index, basis_all, ref, aligned, codebook, skeleton):
        frames = _step_frames(goal.steps, index, f0, f1)
        if isinstance(goal, JointGoal):
            if not len(frames):
                return None
            off = np.einsum("k,kdw->wd", np.asarray(goal.offset, np.float64), basis_all[:, :, frames])
            target = goal.target
            kind = target if target in ("torso", "floor") else "joint"
            tj = (skeleton.index(target) if kind == "joint"
                  else [skeleton.index(n) for n in codebook.virtual_joints["torso"]] if kind == "torso" else None)
            # a goal spacing the feet holds sideways only (footing.spacing): the heading's x axis
            side = _f(basis_all[0][:, frames].T) if spacing(goal) else None
            return ("joint", torch.as_tensor(frames), skeleton.index(goal.joint), kind, tj,
                    _f(off), goal.within * (1 - MARGIN), side)
        if isinstance(goal, RootGoal):
            if len(frames) < 2:
                return None
            return ("root", torch.as_tensor(frames), goal.min_speed, goal.max_speed, goal.plant_feet)
        if isinstance(goal, PoseGoal):
            return self._pose_goal(goal, frames, f0, index, basis_all, ref, aligned, codebook, skeleton)
        if isinstance(goal, MeasureGoal):
            g, col = next((g, list(g.columns).index(goal.category)) for g in codebook.groups
                          if goal.category in g.columns)
            if g.type.measure not in MEASURES:
                return None                               # temporal measures: RootGoal's job
            # every frame of its steps, not only the sampled ones the codes weigh on: pushed at
            # one frame in four, a stoop rocked the trunk at the code rate
            rel = frames
            if not len(rel):
                return None
            sampled = max(1, min(goal.steps[1], len(index)) - max(goal.steps[0], 0))
            source = ref[f0:f1] if ref is not None and aligned[rel].all() else base
            joints = torch.as_tensor(g.joint_index[col:col + 1])
            basis = _f(basis_all[:, :, rel])
            start = MEASURES[g.type.measure](self._points(_f(source[rel]))[joints], g.type, basis)
            return ("measure", torch.as_tensor(rel), g, joints, basis, start.detach(),
                    goal.direction, goal.margin, SCALES[g.type.measure], sampled / len(rel))
        raise ValueError(f"unknown goal {goal!r}")

    @staticmethod
    def _pose_goal(goal, frames, f0, index, basis_all, ref, aligned, codebook, skeleton):
        """The parts' joints as the source's, read in the source's heading frame and put into
        the moving motion's: mirrored frame by frame, relative to the pelvis (the judge of a
        side swap is the whole body's mirror image); held at one step, relative to the joint
        the limb hangs from (the collar, the pelvis), so the torso still carries it."""
        named = [j for j, p in enumerate(skeleton.body_part) if p in goal.parts and j]
        if goal.hold_step is not None:      # the limb's root (the shoulder) stays as it is: it
            named = [j for j in named if skeleton.parents[j] in named]   # turns the heading
        if ref is None or not len(frames) or not named:
            return None
        joints = np.asarray(named)
        anchors = np.zeros_like(joints)
        for k in range(len(named) if goal.hold_step is not None else 0):
            anchors[k] = joints[k]
            while anchors[k] in named:
                anchors[k] = skeleton.parents[anchors[k]]
        if goal.hold_step is None:
            frames = frames[aligned[frames]]
            at = frames + f0
        else:
            at = np.full(len(frames), int(index[min(goal.hold_step, len(index) - 1)]))
        if not len(frames) or not np.isfinite(ref[at]).all():
            return None
        mirror = np.asarray(skeleton.mirror)
        src, src_anchor = (mirror[joints], mirror[anchors]) if goal.mirror else (joints, anchors)
        pose = ref[at]                                                              # (n, J, 3)
        local = np.einsum("kdn,njd->njk", _basis(_points(pose, codebook), codebook, "heading"),
                          pose[:, src] - pose[:, src_anchor])                       # (n, j, 3)
        if goal.mirror:
            local[..., 0] *= -1                                     # x is the body's left
        target = np.einsum("njk,kdn->njd", local, basis_all[:, :, frames])
        return ("pose", torch.as_tensor(frames), torch.as_tensor(joints), torch.as_tensor(anchors),
                _f(target), goal.within)

    def _points(self, frames):
        """(S, J, 3) → (J + V, 3, S), the codebook's virtual joints appended."""
        pts = torch.cat([frames] + [frames[:, v].mean(dim=1, keepdim=True) for v in self.virtual], dim=1)
        return pts.permute(1, 2, 0)

    def loss(self, out):
        cfg = self.cfg
        loss: torch.Tensor | float = 0.0
        if self.codes:
            pts = self._points(out[self.local])                                           # (J+V, 3, S)
            for g, joints, lo, hi, scale, w in self.codes:
                m = MEASURES[g.type.measure](pts[joints], g.type, self.basis)             # (C, S)
                loss = loss + (w * ((torch.relu(lo - m) + torch.relu(m - hi)) / scale).pow(2)).sum()
        y = out[..., 1]
        loss = loss + cfg.floor * (torch.relu(-y) / HEIGHT_SCALE).pow(2).sum()
        if self.contact is not None:
            keep, height, both, limit = self.contact
            feet = out[:, self.feet]                                                     # (W, F, 3)
            loss = loss + cfg.contact * (keep * ((feet[..., 1] - height) / HEIGHT_SCALE).pow(2)).sum()
            d = feet[1:, :, [0, 2]] - feet[:-1, :, [0, 2]]
            slide = torch.sqrt((d * d).sum(-1) + 1e-12)
            loss = loss + cfg.contact * (both * (torch.relu(slide - limit) / SLIDE_SCALE).pow(2)).sum()
        for goal in self.goals:
            loss = loss + cfg.goal * getattr(self, f"_{goal[0]}_loss")(out, *goal[1:])
        return loss

    def _joint_loss(self, out, frames, joint, kind, target, offset, within, side=None):
        o = out[frames]
        p = o[:, joint]
        if kind == "joint":
            t = o[:, target]
        elif kind == "torso":
            t = o[:, target].mean(dim=1)
        else:                                                   # the floor below the joint
            t = p * torch.as_tensor([1.0, 0.0, 1.0], dtype=p.dtype)
        d = p - t - offset
        if side is not None:                                    # along that axis only
            d = (d * side).sum(-1, keepdim=True)
        dist = torch.sqrt((d ** 2).sum(-1) + 1e-12)
        return (torch.relu(dist - within) / REACH_SCALE).pow(2).sum()

    def _pose_loss(self, out, frames, joints, anchors, target, within):
        o = out[frames]
        d = o[:, joints] - o[:, anchors] - target
        dist = torch.sqrt((d * d).sum(-1) + 1e-12)
        return (torch.relu(dist - within) / REACH_SCALE).pow(2).sum()

    def _root_loss(self, out, frames, low, high, plant):
        o = out[frames]
        d = o[1:, 0, [0, 2]] - o[:-1, 0, [0, 2]]
        speed = torch.sqrt((d * d).sum(-1) + 1e-12) * CANONICAL_FPS
        loss: torch.Tensor | float = 0.0
        if high is not None:
            loss = loss + (torch.relu(speed - high) / SPEED_SCALE).pow(2).sum()
        if low is not None:
            loss = loss + (torch.relu(low - speed) / SPEED_SCALE).pow(2).sum()
        if plant:
            feet = o[:, self.feet]
            f = feet[1:, :, [0, 2]] - feet[:-1, :, [0, 2]]
            loss = loss + (torch.sqrt((f * f).sum(-1) + 1e-12) * CANONICAL_FPS / SPEED_SCALE).pow(2).sum()
            loss = loss + ((feet[..., 1] - self.floor_h) / HEIGHT_SCALE).pow(2).sum()
        return loss

    def _measure_loss(self, out, frames, g, joints, basis, start, direction, margin, scale, weight):
        m = MEASURES[g.type.measure](self._points(out[frames])[joints], g.type, basis)
        # weighed as if on the sampled frames, so the goal counts as much as before beside the codes
        return weight * (torch.relu(margin - direction * (m - start)) / scale).pow(2).sum()


class _Adam:
    """Adam (Kingma & Ba) on a few tensors, in place: torch.optim's bookkeeping costs more than
    the arithmetic at these sizes, and refinement runs it a few dozen times per edit."""

    def __init__(self, params, lr: float, betas=(0.9, 0.999), eps: float = 1e-8):
        self.params, self.lr, self.betas, self.eps, self.t = params, lr, betas, eps, 0
        self.m = [torch.zeros_like(p) for p in params]
        self.v = [torch.zeros_like(p) for p in params]

    @torch.no_grad()
    def step(self, grads) -> None:
        b1, b2 = self.betas
        self.t += 1
        size = self.lr / (1 - b1 ** self.t)
        root = (1 - b2 ** self.t) ** 0.5
        for p, g, m, v in zip(self.params, grads, self.m, self.v):
            m.mul_(b1).add_(g, alpha=1 - b1)
            v.mul_(b2).addcmul_(g, g, value=1 - b2)
            p.addcdiv_(m, v.sqrt().div_(root).add_(self.eps), value=-size)


def refine(joints: np.ndarray, grid: np.ndarray, steps: tuple[int, int], codebook: Codebook,
           focus: np.ndarray | None = None, goals=(), parts=(), reference: np.ndarray | None = None,
           config: RefineConfig = DEFAULT, pace: np.ndarray | None = None) -> np.ndarray:
    """(T, J, 3) joints whose code steps [start, end) (and the goals' steps) are moved towards
    ``grid``'s codes and the ``goals``.

    ``focus`` (L, K) marks the cells the user changed: they weigh 1, the other cells of the
    steps ``config.others`` (a painted elbow must win over the unchanged hand codes that
    contradict it; without a focus every cell weighs 1). ``parts``: the body parts the edit
    names (parts.py); the others do not move. ``reference`` (T, J, 3): the source frame that
    each frame plays (splice.aligned_source; NaN rows: none), for the feet's contacts and the
    measure goals; ``pace`` (T,): source frames per frame of the reference (retime.py), which
    scales the slide a contact may keep. Frames outside the steps (beyond a ``fade``-frame ramp) are returned unchanged.
    """
    cfg = config
    j0 = np.asarray(joints, dtype=np.float64)
    T = len(j0)
    index = sample_indices(T)
    a, b = _span(steps, goals, len(index))
    if a >= b:
        return np.asarray(joints, np.float32)
    parents = list(codebook.skeleton.parents)
    lengths = _f(bone_lengths(j0, parents))
    fade = cfg.fade
    # frames the correction may touch, with a smoothstep ramp at both ends
    f0, f1 = max(0, int(index[a]) - OFFSET - fade), min(T, int(index[b - 1]) - OFFSET + STEP + fade)
    t = np.arange(f0, f1)
    # fade in and out where the window meets unchanged frames; a clip's own ends need none
    rise = (t - f0) / max(fade, 1) if f0 > 0 else np.ones(len(t))
    fall = (f1 - 1 - t) / max(fade, 1) if f1 < T else np.ones(len(t))
    ease = np.clip(np.minimum(rise, fall), 0, 1)
    ramp = _f(ease * ease * (3 - 2 * ease))[:, None, None]            # (W, 1, 1)
    hold = Hold(parts, codebook.skeleton)
    path_free = not hold.path or any(isinstance(g, RootGoal) for g in goals)
    root_axes = _f([path_free, not hold.height, path_free])
    # Bones that leave a branching joint (pelvis → hips and spine, upper spine → neck and
    # collars) keep their directions: they are rigid triangles in a real skeleton (and in BVH).
    counts = np.bincount([q for q in parents if q >= 0], minlength=len(parents))
    # The spine's first bone is the exception: a bow bends at the hips, and the lumbar bone
    # stands in for that hinge (the hips stay where they are).
    spine = [j for j, q in enumerate(parents) if q == 0 and codebook.skeleton.body_part[j] == "torso"]
    rigid = np.asarray([q >= 0 and counts[q] > 1 and j not in spine for j, q in enumerate(parents)])
    free = _f(~rigid & hold.joints)[:, None]         # (J, 1)
    tree = _ancestry(parents)
    bent = tree @ free.numpy()[:, 0] > 0                 # (J,) joints a free bone moves
    # the codes' measures are all translation-free but the heights: a category whose joints
    # nothing moves need not be evaluated
    moving = np.concatenate([bent, [bent[list(v)].any() for v in codebook.virtual_index]])
    feet = physics.foot_joints(codebook.skeleton)
    feet_move = bool(root_axes.any()) or bool(bent[feet].any())
    ancestry = _f(tree)

    base = _f(j0[f0:f1])                                               # (W, J, 3)
    terms = _Terms(j0[f0:f1], f0, f1, index, a, b, grid, codebook, focus, goals, reference,
                   moving, bool(root_axes[1]), feet_move, cfg, pace)
    dirs0 = torch.zeros_like(base)
    dirs0[:, 1:] = base[:, 1:] - base[:, parents[1:]]
    root0 = base[:, 0]
    root = root0.clone().requires_grad_(True)
    dirs = dirs0.clone().requires_grad_(True)

    lowpass = _lowpass(cfg.window, len(base))

    def moved():
        return _fk(root0 + _smoothed(root - root0, lowpass) * root_axes,
                   dirs0 + _smoothed(dirs - dirs0, lowpass) * free, lengths, ancestry)

    adam = _Adam((root, dirs), cfg.lr)
    for _ in range(cfg.iterations):
        out = base + (moved() - base) * ramp
        delta = out - base
        acc = delta[2:] - 2 * delta[1:-1] + delta[:-2]
        loss = terms.loss(out) + cfg.smooth * acc.pow(2).sum() + cfg.stay * delta.pow(2).sum()
        adam.step(torch.autograd.grad(loss, (root, dirs)))
    with torch.no_grad():
        out = base + (moved() - base) * ramp
    result = j0.copy()
    result[f0:f1] = out.numpy()
    return result.astype(np.float32)
