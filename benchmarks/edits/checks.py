"""Joint-level checks: a table of check types, each judged on the edited motion's joints.

A case's check is data, e.g. ``{"type": "offset", "joint": "R_wrist", "ref": "head", "axis": "y",
"min": 0.0, "share": 0.7, "window": "end"}``: the right wrist above the head on >= 70 % of the
frames of the last third. ``CHECKS`` maps each type to one function; thresholds live in the cases,
never here. Windows are read on the **source** motion and mapped onto the edit by ``align``
(the identity unless the edit retimed the motion):

- ``"all"``, ``"start"`` / ``"middle"`` / ``"end"`` (thirds), ``"frac:A:B"`` (fractions),
  ``"first:N"`` / ``"last:N"`` (frames), ``[A, B]`` (frames, B may be null: to the end),
- ``"anchor:ACTION"``: the longest run of the action in the source, by our own detector
  (actions.py), e.g. "anchor:wave" for "while waving".

A window that ends at the source's end ends at the edit's end (a stop appended at the end is in
"end"); one that starts at 0 starts at the edit's start.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from como_core.skeleton import SMPL22

from . import body
from .actions import anchor, present, runs

WINDOW_WORDS = {"all": (0.0, 1.0), "start": (0.0, 1 / 3), "middle": (1 / 3, 2 / 3), "end": (2 / 3, 1.0)}


class CaseError(ValueError):
    """A case that cannot be judged on its clip (e.g. its anchor action is not in the source)."""


@dataclass
class Pair:
    """A source motion and its edit, with the source window resolved and mapped."""

    source: np.ndarray                       # (T, 22, 3)
    edit: np.ndarray                         # (T', 22, 3)
    frame_map: np.ndarray = field(init=False)  # (T,) edit frame playing each source frame

    def __post_init__(self):
        self.frame_map = body.align(self.source, self.edit)

    def source_window(self, expr) -> tuple[int, int]:
        return resolve_window(expr, self.source)

    def edit_window(self, expr) -> tuple[int, int]:
        a, b = self.source_window(expr)
        n, m = len(self.source), len(self.edit)
        ea = 0 if a == 0 else int(self.frame_map[a])
        eb = m if b == n else int(self.frame_map[b - 1]) + 1
        return ea, max(eb, ea + 1)


def resolve_window(expr, joints: np.ndarray) -> tuple[int, int]:
    """[start, end) frames of a window expression on a motion (see the module docstring)."""
    n = len(joints)
    if isinstance(expr, (list, tuple)):
        a, b = int(expr[0]), n if expr[1] is None else int(expr[1])
    elif expr in WINDOW_WORDS:
        fa, fb = WINDOW_WORDS[expr]
        a, b = round(fa * n), round(fb * n)
    elif expr.startswith("frac:"):
        _, fa, fb = expr.split(":")
        a, b = round(float(fa) * n), round(float(fb) * n)
    elif expr.startswith("first:"):
        a, b = 0, int(expr.split(":")[1])
    elif expr.startswith("last:"):
        a, b = n - int(expr.split(":")[1]), n
    elif expr.startswith("anchor:"):
        name = expr.split(":", 1)[1]
        found = anchor(joints, name)
        if found is None:
            raise CaseError(f"window {expr}: the source shows no {name}")
        a, b = found
    else:
        raise CaseError(f"unknown window {expr!r}")
    a, b = max(0, min(a, n - 1)), min(n, b)
    if b <= a:
        raise CaseError(f"window {expr!r} is empty on a {n}-frame clip")
    return a, b


# ---------- helpers ----------
def _bounds(x: np.ndarray, check: dict) -> np.ndarray:
    ok = np.ones(len(x), bool)
    if "min" in check:
        ok &= x >= check["min"]
    if "max" in check:
        ok &= x <= check["max"]
    return ok


def _within(value: float, check: dict) -> bool:
    return bool(_bounds(np.array([value]), check)[0])


def _share(x: np.ndarray, check: dict) -> tuple[bool, float]:
    """Per-frame values x in the window: the share within [min, max] against the case's share."""
    s = float(_bounds(x, check).mean())
    return s >= check.get("share", 0.7), s


def _stat(x: np.ndarray, how: str) -> float:
    return float({"mean": np.mean, "max": lambda v: np.percentile(v, 95), "min": lambda v: np.percentile(v, 5)}[how](x))


def _change(pair: Pair, measure, check: dict) -> tuple[bool, float]:
    """A measure's stat over the window, edit minus source, against the case's signed delta."""
    a, b = pair.source_window(check["window"])
    ea, eb = pair.edit_window(check["window"])
    how = check.get("stat", "mean")
    d = _stat(measure(pair.edit)[ea:eb], how) - _stat(measure(pair.source)[a:b], how)
    delta = check["delta"]
    return (d >= delta) if delta >= 0 else (d <= delta), d


def _edit_slice(pair: Pair, check: dict, values) -> np.ndarray:
    ea, eb = pair.edit_window(check["window"])
    return values(pair.edit)[ea:eb]


def _part_displacement(pair: Pair, check: dict) -> float:
    """Mean displacement (m) of the named parts' joints in the heading frame, pelvis on pelvis,
    frame by frame over the window; "trajectory" compares the root's path (start on start)."""
    a, b = pair.source_window(check["window"])
    idx = pair.frame_map[a:b]
    out = []
    joints = sorted({j for p in check["parts"] if p != "trajectory" for j in body.PART_JOINTS[p]})
    if joints:
        ps, pe = body.body_pose(pair.source)[a:b], body.body_pose(pair.edit)[idx]
        out.append(np.linalg.norm(ps[:, joints] - pe[:, joints], axis=-1).mean())
    if "trajectory" in check["parts"]:
        out.append(trajectory_change(pair, a, b))
    return float(np.mean(out)) if out else 0.0


def trajectory_change(pair: Pair, a: int = 0, b: int | None = None) -> float:
    """Mean horizontal distance (m) between the source's root path and the edit's, both from frame 0."""
    b = len(pair.source) if b is None else b
    rs = pair.source[:, 0, [0, 2]] - pair.source[0, 0, [0, 2]]
    re = pair.edit[:, 0, [0, 2]] - pair.edit[0, 0, [0, 2]]
    return float(np.linalg.norm(rs[a:b] - re[pair.frame_map[a:b]], axis=-1).mean())


# ---------- the check types ----------
def check_offset(pair: Pair, c: dict):
    """Joint minus reference along one heading axis (x left, y up, z forward), per frame."""
    return _share(_edit_slice(pair, c, lambda j: body.relative(j, c["joint"], c["ref"])[:, body.AXES[c["axis"]]]), c)


def check_near(pair: Pair, c: dict):
    """Joint within ``within`` m of a joint or body point, per frame."""
    d = _edit_slice(pair, c, lambda j: np.linalg.norm(body.relative(j, c["joint"], c["target"]), axis=-1))
    return _share(d, {"max": c["within"], "share": c.get("share", 0.7)})


def check_distance(pair: Pair, c: dict):
    return _share(_edit_slice(pair, c, lambda j: np.linalg.norm(body.relative(j, c["a"], c["b"]), axis=-1)), c)


def check_distance_change(pair: Pair, c: dict):
    return _change(pair, lambda j: np.linalg.norm(body.relative(j, c["a"], c["b"]), axis=-1), c)


def check_angle(pair: Pair, c: dict):
    return _share(_edit_slice(pair, c, lambda j: body.angle(j, c["joint"])), c)


def check_angle_change(pair: Pair, c: dict):
    return _change(pair, lambda j: body.angle(j, c["joint"]), c)


def check_lean(pair: Pair, c: dict):
    return _share(_edit_slice(pair, c, body.lean), c)


def check_lean_change(pair: Pair, c: dict):
    return _change(pair, body.lean, c)


def check_height_change(pair: Pair, c: dict):
    return _change(pair, lambda j: body.point(j, c["joint"])[:, 1], c)


def _root_speed(joints: np.ndarray, axis: str) -> np.ndarray:
    v = body.root_velocity(joints)
    if axis == "forward":
        return (v * body.frames(joints)[0]).sum(-1)
    return np.linalg.norm(v, axis=-1)


def check_root_speed(pair: Pair, c: dict):
    """The pelvis's horizontal speed (or its forward component), m/s, per frame."""
    return _share(_edit_slice(pair, c, lambda j: _root_speed(j, c.get("axis", "horizontal"))), c)


def check_still_span(pair: Pair, c: dict):
    """Somewhere in the window, >= min_frames consecutive frames with root speed <= max_speed."""
    slow = _edit_slice(pair, c, lambda j: _root_speed(j, "horizontal")) <= c.get("max_speed", 0.2)
    longest = max((b - a for a, b in runs(slow)), default=0)
    return longest >= c["min_frames"], float(longest)


def check_feet_planted(pair: Pair, c: dict):
    """Both feet (ankle and toe joints) slower than max_speed, per frame."""
    def slowest_ok(j):
        feet = [body.JOINT[n] for n in ("L_ankle", "L_foot", "R_ankle", "R_foot")]
        sp = np.linalg.norm(body.velocity(body.smooth(j[:, feet])), axis=-1)
        return sp.max(axis=-1)
    return _share(_edit_slice(pair, c, slowest_ok), {"max": c.get("max_speed", 0.15), "share": c.get("share", 0.7)})


def check_duration_ratio(pair: Pair, c: dict):
    """How long the edit takes to play the window's motion, over the source's window length.

    Timing is read off the motion: the edit frames between which it covers the same progress
    (body.progress) as the source window. A window that ends at the source's end is measured back
    from the edit's end. An edit that drops motion (covers < 85 % of the source's progress) fails.
    """
    a, b = pair.source_window(c["window"])
    ps, pe = body.progress(pair.source), body.progress(pair.edit)
    if pe[-1] < 0.85 * ps[-1]:
        return False, float("nan")
    frames_e = np.arange(len(pe), dtype=float)
    pe_m = pe + frames_e * 1e-9                     # strictly increasing for interp
    if b == len(pair.source):                        # measure back from the end
        rem_s, rem_e = ps[-1] - ps, pe[-1] - pe
        ta = float(np.interp(rem_s[a], rem_e[::-1] + frames_e * 1e-9, frames_e[::-1]))
        tb = float(len(pe))
    else:
        ta = float(np.interp(ps[a], pe_m, frames_e))
        tb = float(np.interp(ps[min(b, len(ps) - 1)], pe_m, frames_e))
    ratio = (tb - ta) / max(b - a, 1)
    return _within(ratio, c), ratio


def check_activity_ratio(pair: Pair, c: dict):
    """Mean speed of the (named parts') posed joints in the heading frame, edit / source."""
    joints = sorted({j for p in c.get("parts", body.PARTS) if p in body.PART_JOINTS for j in body.PART_JOINTS[p]})
    joints = [j for j in joints if j != 0] or list(range(1, 22))
    a, b = pair.source_window(c["window"])
    ea, eb = pair.edit_window(c["window"])
    speed = lambda m: np.linalg.norm(body.velocity(body.smooth(body.body_pose(m)[:, joints])), axis=-1)  # noqa: E731
    ratio = float(speed(pair.edit)[ea:eb].mean() / max(speed(pair.source)[a:b].mean(), 1e-6))
    return _within(ratio, c), ratio


def check_action(pair: Pair, c: dict):
    """The action shown (present: true) or not shown (false) in the edit's window, by our detector."""
    ea, eb = pair.edit_window(c["window"])
    shown = present(pair.edit[ea:eb], c["action"], c.get("side", "any"))
    return shown == c["present"], float(shown)


def check_mirror_of(pair: Pair, c: dict):
    """The named parts do what the source's other side did: their posed joints (heading frame,
    pelvis on pelvis) within ``within`` m mean of the source's mirror image."""
    a, b = pair.source_window(c["window"])
    joints = sorted({j for p in c["parts"] if p in body.PART_JOINTS for j in body.PART_JOINTS[p]})
    mirrored = body.body_pose(pair.source)[a:b][:, list(SMPL22.mirror)] * np.array([-1.0, 1.0, 1.0])
    edit = body.body_pose(pair.edit)[pair.frame_map[a:b]]
    d = float(np.linalg.norm(edit[:, joints] - mirrored[:, joints], axis=-1).mean())
    return d <= c["within"], d


def check_unchanged(pair: Pair, c: dict):
    d = _part_displacement(pair, c)
    return d <= c["within"], d


def check_changed(pair: Pair, c: dict):
    d = _part_displacement(pair, c)
    return d >= c["min"], d


CHECKS = {
    "offset": check_offset, "near": check_near, "distance": check_distance,
    "distance_change": check_distance_change, "angle": check_angle, "angle_change": check_angle_change,
    "lean": check_lean, "lean_change": check_lean_change, "height_change": check_height_change,
    "root_speed": check_root_speed, "still_span": check_still_span, "feet_planted": check_feet_planted,
    "duration_ratio": check_duration_ratio, "activity_ratio": check_activity_ratio, "action": check_action,
    "mirror_of": check_mirror_of, "unchanged": check_unchanged, "changed": check_changed,
}


def run_check(pair: Pair, check: dict) -> tuple[bool, float]:
    """(passed, the measured value) of one check on a source/edit pair."""
    if check["type"] not in CHECKS:
        raise CaseError(f"unknown check type {check['type']!r}")
    ok, value = CHECKS[check["type"]](pair, check)
    return bool(ok), float(value)
