"""The edit benchmark's joint checks and physics on constructed motions whose answer is known."""

from __future__ import annotations

import numpy as np
import pytest

from benchmarks.edits import body
from benchmarks.edits.actions import anchor, present
from benchmarks.edits.checks import CHECKS, CaseError, Pair, resolve_window, run_check
from benchmarks.edits.physics import physics

# a standing figure facing +Z, the body's left at +X, feet on the floor (meters)
STAND = {
    "pelvis": (0, 0.9, 0), "L_hip": (0.1, 0.85, 0), "R_hip": (-0.1, 0.85, 0), "spine1": (0, 1.0, 0),
    "L_knee": (0.1, 0.48, 0), "R_knee": (-0.1, 0.48, 0), "spine2": (0, 1.12, 0), "L_ankle": (0.1, 0.08, 0),
    "R_ankle": (-0.1, 0.08, 0), "spine3": (0, 1.25, 0), "L_foot": (0.1, 0.0, 0.12), "R_foot": (-0.1, 0.0, 0.12),
    "neck": (0, 1.45, 0), "L_collar": (0.08, 1.4, 0), "R_collar": (-0.08, 1.4, 0), "head": (0, 1.6, 0.02),
    "L_shoulder": (0.18, 1.4, 0), "R_shoulder": (-0.18, 1.4, 0), "L_elbow": (0.2, 1.12, 0),
    "R_elbow": (-0.2, 1.12, 0), "L_wrist": (0.22, 0.86, 0.02), "R_wrist": (-0.22, 0.86, 0.02),
}
J = body.JOINT


def standing(frames: int = 60) -> np.ndarray:
    pose = np.array([STAND[n] for n in body.JOINT], np.float64)
    return np.repeat(pose[None], frames, axis=0)


def with_joint(m: np.ndarray, name: str, pos, frames=slice(None)) -> np.ndarray:
    out = m.copy()
    out[frames, J[name]] = pos
    return out


def walking(frames: int = 60, speed: float = 1.0) -> np.ndarray:
    """The standing figure carried forward at ``speed`` m/s with its legs swinging (so it has
    progress of its own), feet sliding with it: enough for speed and timing checks."""
    m = standing(frames)
    t = np.arange(frames) / body.FPS
    m[:, :, 2] += speed * t[:, None]
    swing = 0.15 * np.sin(2 * np.pi * 1.0 * t)
    for n, sgn in (("L_knee", 1), ("L_ankle", 1), ("L_foot", 1), ("R_knee", -1), ("R_ankle", -1), ("R_foot", -1)):
        m[:, J[n], 2] += sgn * swing
    return m


def retime(m: np.ndarray, factor: float) -> np.ndarray:
    """The same motion played ``factor`` times as long (linear interpolation in time)."""
    n = len(m)
    t = np.linspace(0, n - 1, round(n * factor))
    i = np.clip(np.floor(t).astype(int), 0, n - 2)
    w = (t - i)[:, None, None]
    return m[i] * (1 - w) + m[i + 1] * w


def check(type_, **kw):
    return {"type": type_, "window": kw.pop("window", "all"), **kw}


def test_offset_above_head_both_ways():
    src = standing()
    up = with_joint(src, "R_wrist", (-0.2, 1.85, 0.05))
    c = check("offset", joint="R_wrist", ref="head", axis="y", min=0.0, share=0.7)
    assert run_check(Pair(src, up), c)[0]
    assert not run_check(Pair(src, src), c)[0]
    # only in the last third: passes on "end", fails on "all"
    late = with_joint(src, "R_wrist", (-0.2, 1.85, 0.05), slice(40, None))
    assert run_check(Pair(src, late), {**c, "window": "end"})[0]
    assert not run_check(Pair(src, late), c)[0]


def test_near_and_distance():
    src = standing()
    on_hip = with_joint(with_joint(src, "L_wrist", (0.16, 0.9, 0.02)), "R_wrist", (-0.16, 0.9, 0.02))
    c = check("near", joint="L_wrist", target="L_hip", within=0.15)
    assert run_check(Pair(src, on_hip), c)[0] and not run_check(Pair(src, src), {**c, "within": 0.03})[0]
    apart = check("distance", a="L_ankle", b="R_ankle", max=0.15)
    together = with_joint(with_joint(src, "L_ankle", (0.04, 0.08, 0)), "R_ankle", (-0.04, 0.08, 0))
    assert run_check(Pair(src, together), apart)[0] and not run_check(Pair(src, src), apart)[0]
    wider = check("distance_change", a="L_ankle", b="R_ankle", delta=0.15)
    spread = with_joint(with_joint(src, "L_ankle", (0.25, 0.08, 0)), "R_ankle", (-0.25, 0.08, 0))
    assert run_check(Pair(src, spread), wider)[0] and not run_check(Pair(src, together), wider)[0]


def test_angle_and_lean():
    src = standing()
    assert body.angle(src, "L_knee")[0] > 175                       # straight leg
    bent = with_joint(src, "L_knee", (0.1, 0.48, 0.25))             # knee pushed forward
    assert run_check(Pair(src, bent), check("angle", joint="L_knee", max=130))[0]
    assert not run_check(Pair(src, src), check("angle", joint="L_knee", max=130))[0]
    assert run_check(Pair(src, bent), check("angle_change", joint="L_knee", delta=-20))[0]
    assert not run_check(Pair(bent, src), check("angle_change", joint="L_knee", delta=-20))[0]
    bow = src.copy()
    bow[:, J["neck"]] = (0, 0.9 + 0.55 * np.cos(np.radians(40)), 0.55 * np.sin(np.radians(40)))
    assert abs(body.lean(bow)[0] - 40) < 1
    assert run_check(Pair(src, bow), check("lean", min=30))[0]
    assert run_check(Pair(src, bow), check("lean_change", delta=30))[0]
    assert not run_check(Pair(bow, src), check("lean_change", delta=30))[0]


def test_root_speed_still_span_and_planted_feet():
    walk, stand = walking(), standing()
    stop = check("root_speed", max=0.2, window="end")
    assert run_check(Pair(walk, stand), stop)[0] and not run_check(Pair(walk, walk), stop)[0]
    back = check("root_speed", axis="forward", max=-0.3)
    assert run_check(Pair(walk, walk[::-1].copy()), back)[0] and not run_check(Pair(walk, walk), back)[0]
    pause = walk.copy()
    pause[25:40] = pause[25]                                         # frozen for 15 frames
    assert run_check(Pair(walk, pause), check("still_span", min_frames=10, window="middle"))[0]
    assert not run_check(Pair(walk, walk), check("still_span", min_frames=10, window="middle"))[0]
    planted = check("feet_planted", max_speed=0.15, window="end")
    assert run_check(Pair(walk, stand), planted)[0] and not run_check(Pair(walk, walk), planted)[0]


def test_duration_ratio_reads_the_motion_not_the_length():
    walk = walking(60)
    slow = retime(walk, 1.5)
    assert run_check(Pair(walk, slow), check("duration_ratio", min=1.3))[0]
    assert abs(run_check(Pair(walk, slow), check("duration_ratio", min=1.3))[1] - 1.5) < 0.1
    assert not run_check(Pair(walk, walk), check("duration_ratio", min=1.3))[0]
    # the first third slowed down
    first = np.concatenate([retime(walk[:21], 1.6), walk[21:] + (retime(walk[:21], 1.6)[-1] - walk[20])])
    assert run_check(Pair(walk, first), check("duration_ratio", min=1.3, window="start"))[0]
    assert not run_check(Pair(walk, first), check("duration_ratio", min=1.3, window="end"))[0]
    # a cut is not "faster": it drops motion
    assert not run_check(Pair(walk, walk[:30].copy()), check("duration_ratio", max=0.8))[0]


def waving(frames: int = 60, side: str = "L") -> np.ndarray:
    m = standing(frames)
    s = 1 if side == "L" else -1
    t = np.arange(frames) / body.FPS
    m[:, J[f"{side}_elbow"]] = (s * 0.3, 1.45, 0.05)
    m[:, J[f"{side}_wrist"], 0] = s * 0.3 + 0.1 * np.sin(2 * np.pi * 1.5 * t)
    m[:, J[f"{side}_wrist"], 1] = 1.7
    m[:, J[f"{side}_wrist"], 2] = 0.05
    return m


def test_action_detectors_and_anchor():
    wave, stand = waving(), standing()
    assert present(wave, "wave", "left") and not present(wave, "wave", "right") and not present(stand, "wave")
    c = check("action", action="wave", side="left", present=True)
    assert run_check(Pair(stand, wave), c)[0] and not run_check(Pair(stand, stand), c)[0]
    part = np.concatenate([standing(30), waving(40), standing(30)])
    a, b = anchor(part, "wave")
    assert 25 <= a <= 35 and 65 <= b <= 75
    assert resolve_window("anchor:wave", part) == (a, b)
    with pytest.raises(CaseError):
        resolve_window("anchor:wave", stand)


def test_unchanged_changed_and_mirror():
    src = waving(side="L")
    other = waving(side="R")                                         # the wave moved to the right hand
    left = ["left arm", "left hand"]
    right = ["right arm", "right hand"]
    assert run_check(Pair(src, src), check("unchanged", parts=right, within=0.02))[0]
    assert run_check(Pair(src, other), check("changed", parts=left, min=0.05))[0]
    assert not run_check(Pair(src, other), check("unchanged", parts=left, within=0.02))[0]
    assert run_check(Pair(src, other), check("mirror_of", parts=right, within=0.05))[0]
    assert not run_check(Pair(src, src), check("mirror_of", parts=right, within=0.05))[0]


def test_every_check_type_is_exercised_here():
    exercised = {"offset", "near", "distance", "distance_change", "angle", "angle_change", "lean",
                 "lean_change", "root_speed", "still_span", "feet_planted", "duration_ratio", "action",
                 "unchanged", "changed", "mirror_of"}
    assert set(CHECKS) - exercised == {"height_change", "activity_ratio"}
    src = standing()
    lifted = src.copy()
    lifted[:, J["R_wrist"], 1] += 0.1
    assert run_check(Pair(src, lifted), check("height_change", joint="R_wrist", delta=0.08))[0]
    assert not run_check(Pair(src, src), check("height_change", joint="R_wrist", delta=0.08))[0]
    busy, calm = waving(), waving()
    calm[:, J["L_wrist"], 0] = 0.3 + 0.03 * np.sin(2 * np.pi * 1.5 * np.arange(60) / body.FPS)
    assert run_check(Pair(calm, busy), check("activity_ratio", min=1.5))[0]
    assert not run_check(Pair(busy, calm), check("activity_ratio", min=1.5))[0]


def test_physics_on_constructed_feet():
    src = standing()
    same = physics(Pair(src, src.copy()), [])
    assert same["contacts"] > 0 and same["float_p95_cm"] == 0 and same["penetration_cm"] == 0
    assert same["unnamed_cm"] == 0 and same["trajectory_cm"] == 0
    floating = src.copy()
    floating[:, :, 1] += 0.05                                        # the whole figure 5 cm up
    p = physics(Pair(src, floating), [])
    assert abs(p["float_p95_cm"] - 5.0) < 0.01
    sunk = src.copy()
    sunk[:, :, 1] -= 0.03
    assert abs(physics(Pair(src, sunk), [])["penetration_cm"] + 3.0) < 0.01
    sliding = src.copy()
    sliding[:, J["L_foot"], 0] += 0.5 * np.arange(60) / body.FPS      # the left toe slides at 0.5 m/s
    p = physics(Pair(src, sliding), ["left foot"])
    assert p["skate_edit_ms"] > 0.1 and p["skate_src_ms"] < 0.01
    assert p["unnamed_cm"] == 0                                       # only the named foot moved
    assert physics(Pair(src, sliding), [])["unnamed_cm"] > 0
    assert physics(Pair(src, src), ["trajectory"])["trajectory_cm"] is None


def test_align_matches_a_retimed_motion_frame_for_frame():
    walk = walking(60)
    assert (body.align(walk, walk) == np.arange(60)).all()
    slow = retime(walk, 1.5)                                          # 90 frames
    fmap = body.align(walk, slow)
    assert len(fmap) == 60 and (np.diff(fmap) >= 0).all()
    assert np.abs(fmap - np.arange(60) * 1.5).max() <= 3             # within a few frames of the truth
    # so a pose comparison across the retiming sees no change
    assert physics(Pair(walk, slow), ["trajectory"])["unnamed_cm"] < 1.0
