"""Does a motion show its content label? One joint-level check per content, as a table.

Each check is a measure of the joints (meters, Y up, 20 fps, the body facing +Z at frame 0,
+X its left) and a bound: a bow leans the trunk at least 30°, a kick lifts an ankle at least
35 cm, a left-hand raise puts the left wrist above the head, a walk travels at least 1 m every
2 s. The bounds were set so that the real training clips of a content pass (``tests/
test_content_checks.py`` holds them to it) and the clips of the contents it is confused with
mostly do not. Measures are plain functions of the joints; the table says which one and how much.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .skeleton import SMPL22

FPS = 20.0
_J = {name: i for i, name in enumerate(SMPL22.joints)}


def _heading(joints: np.ndarray) -> np.ndarray:
    """(T,) facing angle about Y in degrees, unwrapped; 0 = +Z, growing as the body turns left."""
    across = joints[:, _J["L_hip"]] - joints[:, _J["R_hip"]]
    forward = np.cross(across, np.array([0.0, 1.0, 0.0]))
    return np.degrees(np.unwrap(np.arctan2(forward[:, 0], forward[:, 2])))


def _root_xz(joints: np.ndarray) -> np.ndarray:
    """(T, 2) pelvis (x, z) relative to frame 0, in the frame-0 heading frame (x left, z forward)."""
    a = np.radians(_heading(joints[:1])[0])
    xz = joints[:, _J["pelvis"], [0, 2]] - joints[0, _J["pelvis"], [0, 2]]
    c, s = np.cos(a), np.sin(a)
    return np.stack([c * xz[:, 0] - s * xz[:, 1], s * xz[:, 0] + c * xz[:, 1]], axis=1)


def _seconds(joints: np.ndarray) -> float:
    return max(len(joints) - 1, 1) / FPS


def travel_per_2s(j):          # meters of net horizontal travel every 2 s
    return float(np.linalg.norm(_root_xz(j)[-1])) / _seconds(j) * 2.0


def forward_m(j):              # net travel along the first facing (negative: backward)
    return float(_root_xz(j)[-1, 1])


def leftward_m(j):             # net travel to the body's first left (negative: to the right)
    return float(_root_xz(j)[-1, 0])


def turn_deg(j):               # net heading change (positive: to the left)
    h = _heading(j)
    return float(h[-1] - h[0])


def spin_deg(j):               # largest heading change from the start, either way
    h = _heading(j)
    return float(np.abs(h - h[0]).max())


def trunk_lean_deg(j):         # largest angle of pelvis → neck from the vertical
    v = j[:, _J["neck"]] - j[:, _J["pelvis"]]
    cos = v[:, 1] / np.maximum(np.linalg.norm(v, axis=1), 1e-9)
    return float(np.degrees(np.arccos(np.clip(cos, -1, 1))).max())


def ankle_lift_m(j):           # highest either ankle gets above its own lowest point
    y = j[:, [_J["L_ankle"], _J["R_ankle"]], 1]
    return float((y.max(0) - y.min(0)).max())


def _share_above(*pairs: tuple[str, str], either: bool = False):
    """A measure: the share of frames on which each (joint, reference) pair has the joint above
    the reference (all pairs, or with ``either`` at least one)."""
    def share(j):
        above = np.stack([j[:, _J[a], 1] > j[:, _J[b], 1] for a, b in pairs])
        return float((above.any(0) if either else above.all(0)).mean())
    return share


_LW, _RW, _LS, _RS = ("L_wrist", "head"), ("R_wrist", "head"), ("L_wrist", "L_shoulder"), ("R_wrist", "R_shoulder")
WRIST_MEASURES = {   # name → share of frames with that wrist (those wrists) above the head/shoulder
    "left_wrist_over_head": _share_above(_LW), "right_wrist_over_head": _share_above(_RW),
    "both_wrists_over_head": _share_above(_LW, _RW),
    "left_wrist_over_shoulder": _share_above(_LS), "right_wrist_over_shoulder": _share_above(_RS),
    "both_wrists_over_shoulders": _share_above(_LS, _RS),
    "a_wrist_over_shoulder": _share_above(_LS, _RS, either=True),
}


def hand_reach_m(j):           # farthest either wrist gets from the spine top, horizontally
    d = j[:, [_J["L_wrist"], _J["R_wrist"]]][..., [0, 2]] - j[:, _J["spine3"], None][..., [0, 2]]
    return float(np.linalg.norm(d, axis=-1).max())


def wrist_swing_m(j):          # largest vertical range of either wrist relative to the pelvis
    y = j[:, [_J["L_wrist"], _J["R_wrist"]], 1] - j[:, _J["pelvis"], None, 1]
    return float((y.max(0) - y.min(0)).max())


def joint_speed(j):            # mean joint speed, m/s (how much the body moves)
    return float(np.linalg.norm(np.diff(j, axis=0), axis=-1).mean() * FPS)


def pelvis_rise_m(j):          # highest the pelvis gets above its height at the start
    y = j[:, _J["pelvis"], 1]
    return float(y.max() - y[0])


def inverted(j):               # lowest head height relative to the pelvis (negative: upside down)
    return float((j[:, _J["head"], 1] - j[:, _J["pelvis"], 1]).min())


def head_height_median(j):
    return float(np.median(j[:, _J["head"], 1]))


def head_rise_m(j):            # head height at the end minus its lowest point before
    y = j[:, _J["head"], 1]
    return float(y[-len(y) // 4:].max() - y[: len(y) // 2].min())


MEASURES: dict[str, Callable[[np.ndarray], float]] = {**{f.__name__: f for f in (
    travel_per_2s, forward_m, leftward_m, turn_deg, spin_deg, trunk_lean_deg, ankle_lift_m,
    hand_reach_m, wrist_swing_m, joint_speed, pelvis_rise_m, inverted, head_height_median,
    head_rise_m)}, **WRIST_MEASURES}


@dataclass(frozen=True)
class Check:
    measure: str                       # key of MEASURES
    at_least: float | None = None      # the motion passes with measure >= at_least
    at_most: float | None = None       # ... and measure <= at_most

    def passes(self, value: float) -> bool:
        return ((self.at_least is None or value >= self.at_least)
                and (self.at_most is None or value <= self.at_most))

    def describe(self) -> str:
        bound = (f">= {self.at_least:g}" if self.at_least is not None else "") + \
                (" and " if self.at_least is not None and self.at_most is not None else "") + \
                (f"<= {self.at_most:g}" if self.at_most is not None else "")
        return f"{self.measure} {bound}"


# content label → the checks its motion must pass (all of them)
CONTENT_CHECKS: dict[str, tuple[Check, ...]] = {
    "walk": (Check("travel_per_2s", 1.0), Check("forward_m", 0.5)),
    "run": (Check("travel_per_2s", 2.0),),
    "dash": (Check("travel_per_2s", 2.5),),
    "walk-back": (Check("forward_m", at_most=-0.5),),
    "walk-left": (Check("leftward_m", 0.5),),
    "walk-right": (Check("leftward_m", at_most=-0.5),),
    "walk-turn-left": (Check("turn_deg", 45.0),),
    "walk-turn-right": (Check("turn_deg", at_most=-45.0),),
    "bow": (Check("trunk_lean_deg", 30.0),),
    "kick": (Check("ankle_lift_m", 0.35),),
    "spinkick": (Check("ankle_lift_m", 0.35), Check("spin_deg", 90.0)),
    "spin": (Check("spin_deg", 180.0),),
    "raise-up-left-hand": (Check("left_wrist_over_head", 0.1),),
    "raise-up-right-hand": (Check("right_wrist_over_head", 0.1),),
    "raise-up-both-hands": (Check("both_wrists_over_head", 0.1),),
    "wave-left-hand": (Check("left_wrist_over_shoulder", 0.2),),
    "wave-right-hand": (Check("right_wrist_over_shoulder", 0.2),),
    "wave-both-hands": (Check("both_wrists_over_shoulders", 0.2),),
    "bye": (Check("a_wrist_over_shoulder", 0.2),),
    "byebye": (Check("a_wrist_over_shoulder", 0.2),),
    "call": (Check("a_wrist_over_shoulder", 0.1),),
    "respond": (Check("a_wrist_over_shoulder", 0.1),),
    "guide": (Check("hand_reach_m", 0.45),),
    "punch": (Check("hand_reach_m", 0.5),),
    "slash": (Check("wrist_swing_m", 0.7),),
    "dance-short": (Check("ankle_lift_m", 0.3),),
    "dance_a": (Check("joint_speed", 0.5),),
    "jump": (Check("pelvis_rise_m", 0.15),),
    "backflip": (Check("inverted", at_most=0.0),),
    "cartwheel": (Check("inverted", at_most=0.0),),
    "crawl": (Check("head_height_median", at_most=0.9),),
    "roll": (Check("inverted", at_most=0.0),),
    "getup_faceup": (Check("head_rise_m", 0.7),),
}


def measure(joints: np.ndarray, checks: tuple[Check, ...]) -> list[float]:
    return [MEASURES[c.measure](np.asarray(joints, dtype=np.float64)) for c in checks]


def recognizable(content: str, joints: np.ndarray) -> bool:
    """Whether the joints pass every check of the content (KeyError for a content without one)."""
    checks = CONTENT_CHECKS[content]
    return all(c.passes(v) for c, v in zip(checks, measure(joints, checks)))
