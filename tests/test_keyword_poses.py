"""Keyword states put into the joints (keyword_poses.py), on a standing body built from the
skeleton's rest directions: legs straight, arms hanging, feet on the floor."""

from __future__ import annotations

import numpy as np

from como_core.codebook import PAPER_CODEBOOK
from como_core.keyword_poses import REALIZERS, angle_at, realize_states
from como_core.keyword_states import STATE_BY_KEY, step_mask
from como_core.posecodes import encode
from como_core.skeleton import SMPL22

BOOK = PAPER_CODEBOOK
J = {name: i for i, name in enumerate(SMPL22.joints)}
CAT = {(c.type.name, c.name): c.id for c in BOOK.categories}
STEPS, ON = 14, slice(4, 9)                  # the state on steps 4..8 of 14
FEET = [k for foot in SMPL22.feet for k in foot]


def standing(frames: int = 4 * STEPS) -> np.ndarray:
    """(T, 22, 3) a still standing body: bone lengths of a 1.75 m person, the lowest foot at y = 0,
    swaying a little so that frames differ."""
    lengths = np.full(len(SMPL22.joints), 0.12)
    for name, length in (("L_knee", 0.40), ("R_knee", 0.40), ("L_ankle", 0.42), ("R_ankle", 0.42),
                         ("L_hip", 0.09), ("R_hip", 0.09), ("L_elbow", 0.27), ("R_elbow", 0.27),
                         ("L_wrist", 0.25), ("R_wrist", 0.25), ("L_foot", 0.14), ("R_foot", 0.14)):
        lengths[J[name]] = length
    rest = np.zeros((len(SMPL22.joints), 3))
    for child, parent in enumerate(SMPL22.parents):
        if parent >= 0:
            rest[child] = rest[parent] + SMPL22.raw_offsets[child] * lengths[child]
    rest[[J["L_elbow"], J["L_wrist"], J["R_elbow"], J["R_wrist"]], 2] += 0.02   # arms not dead straight
    rest[:, 1] -= rest[FEET, 1].min()
    sway = 0.01 * np.sin(np.linspace(0, 3, frames))[:, None] * [1.0, 0.0, 0.0]
    return rest[None] + sway[:, None]


def grid_with(joints: np.ndarray, cells: dict[tuple[str, str], int]) -> np.ndarray:
    grid = encode(joints)
    for key, level in cells.items():
        grid[ON, CAT[key]] = level
    return grid


def test_bent_knees_sink_the_body_over_fixed_feet():
    joints = standing()
    grid = grid_with(joints, {("angle", "L-knee"): 9, ("angle", "R-knee"): 9})   # 90-100°
    state = STATE_BY_KEY["knees-bent"]
    assert step_mask(grid, state).tolist() == [4 <= s <= 8 for s in range(STEPS)]
    out = realize_states(joints, grid, ["knees-bent"])
    again = encode(out)
    assert step_mask(again, state)[ON].all()
    assert (again[ON, CAT[("angle", "L-knee")]] == 9).all()          # the grid's own level
    np.testing.assert_allclose(out[:, FEET], joints[:, FEET], atol=1e-6)   # feet never move
    assert out[..., 1].min() >= joints[..., 1].min() - 1e-6           # nothing below the floor
    for child in (J["L_knee"], J["L_ankle"], J["R_knee"], J["R_ankle"]):
        parent = SMPL22.parents[child]
        np.testing.assert_allclose(np.linalg.norm(out[:, child] - out[:, parent], axis=-1),
                                   np.linalg.norm(joints[:, child] - joints[:, parent], axis=-1),
                                   atol=1e-5)
    knee = angle_at(out, J["L_hip"], J["L_knee"], J["L_ankle"])
    forward = out[:, J["L_knee"], 2] - joints[:, J["L_knee"], 2]
    assert (forward[4 * 4:4 * 9] > 0.1).all()                        # knees go forward
    # eased in and out: the steps well away from the state are the decoded ones exactly
    np.testing.assert_array_equal(out[:8], joints[:8].astype(np.float32))
    np.testing.assert_array_equal(out[-8:], joints[-8:].astype(np.float32))
    assert np.abs(np.diff(out[:, J["pelvis"], 1])).max() < 0.05      # no jump
    assert knee[:8].min() > 170


def test_a_knee_already_bent_enough_is_left_alone():
    joints = standing()
    grid = grid_with(joints, {("angle", "L-knee"): 11, ("angle", "R-knee"): 11})  # 110-120°
    bent = realize_states(joints, grid, ["knees-bent"])
    # asking again for the same state on an already bent body changes nothing
    np.testing.assert_allclose(realize_states(bent, grid, ["knees-bent"]), bent, atol=1e-5)


def test_a_bent_elbow_folds_the_forearm_with_the_shoulder_kept():
    joints = standing()
    grid = grid_with(joints, {("angle", "L-elbow"): 6})                 # 60-70°
    out = realize_states(joints, grid, ["left-elbow-bent"])
    again = encode(out)
    assert (again[ON, CAT[("angle", "L-elbow")]] == 6).all()
    np.testing.assert_allclose(out[:, J["L_shoulder"]], joints[:, J["L_shoulder"]], atol=1e-6)
    right = [J[n] for n in ("R_elbow", "R_wrist")]
    np.testing.assert_allclose(out[:, right], joints[:, right], atol=1e-6)   # the other arm stays
    forearm = np.linalg.norm(out[:, J["L_wrist"]] - out[:, J["L_elbow"]], axis=-1)
    np.testing.assert_allclose(forearm, 0.25, atol=1e-4)


def test_a_lean_turns_the_upper_body_about_the_pelvis():
    joints = standing()
    grid = grid_with(joints, {("relpos_z", "neck vs pelvis"): 2})          # neck in front
    out = realize_states(joints, grid, ["lean-forward"])
    assert step_mask(encode(out), STATE_BY_KEY["lean-forward"])[ON].all()
    legs = [J[n] for n in ("pelvis", "L_hip", "R_hip", "L_knee", "R_knee")] + FEET
    np.testing.assert_allclose(out[:, legs], joints[:, legs], atol=1e-6)   # below the spine stays
    def reach(j):
        return np.linalg.norm(j[:, J["neck"]] - j[:, J["pelvis"]], axis=-1)
    np.testing.assert_allclose(reach(out), reach(joints), atol=1e-5)       # a turn, not a stretch
    assert (out[4 * 5:4 * 8, J["head"], 2] > joints[4 * 5:4 * 8, J["head"], 2] + 0.1).all()


def test_a_kick_puts_the_foot_forward_and_off_the_ground_by_leg_ik():
    joints = standing()
    grid = grid_with(joints, {("relpos_z", "L-foot vs torso"): 2, ("ground", "L-foot"): 1})
    out = realize_states(joints, grid, ["left-leg-kick"])
    assert step_mask(encode(out), STATE_BY_KEY["left-leg-kick"])[ON].all()
    still = [J[n] for n in ("pelvis", "L_hip", "R_knee", "R_ankle", "R_foot")]
    np.testing.assert_allclose(out[:, still], joints[:, still], atol=1e-6)
    for child in (J["L_knee"], J["L_ankle"], J["L_foot"]):
        parent = SMPL22.parents[child]
        np.testing.assert_allclose(np.linalg.norm(out[:, child] - out[:, parent], axis=-1),
                                   np.linalg.norm(joints[:, child] - joints[:, parent], axis=-1),
                                   atol=1e-5)


def test_a_lifted_knee_turns_the_thigh_forward_about_the_hip():
    joints = standing()
    grid = grid_with(joints, {("relpos_y", "L-hip vs L-knee"): 1})          # knee not below the hip
    out = realize_states(joints, grid, ["left-knee-lifted"])
    assert step_mask(encode(out), STATE_BY_KEY["left-knee-lifted"])[ON].all()
    mid = slice(4 * 5, 4 * 8)
    assert (out[mid, J["L_knee"], 2] > joints[mid, J["L_knee"], 2] + 0.2).all()     # to the front
    thigh = np.linalg.norm(out[:, J["L_knee"]] - out[:, J["L_hip"]], axis=-1)
    np.testing.assert_allclose(thigh, 0.40, atol=1e-4)
    other = [J[n] for n in ("pelvis", "R_knee", "R_ankle", "R_foot", "head")]
    np.testing.assert_allclose(out[:, other], joints[:, other], atol=1e-6)


def test_an_arm_out_swings_the_hanging_arm_up_to_its_side():
    joints = standing()
    grid = grid_with(joints, {("orientation", "L-shoulder vs L-elbow"): 2})   # horizontal
    out = realize_states(joints, grid, ["left-arm-out"])
    assert step_mask(encode(out), STATE_BY_KEY["left-arm-out"])[ON].all()
    mid = slice(4 * 5, 4 * 8)
    shoulder, elbow = out[mid, J["L_shoulder"]], out[mid, J["L_elbow"]]
    assert (np.abs(elbow[:, 1] - shoulder[:, 1]) < 0.03).all()              # at shoulder height
    assert (elbow[:, 0] - shoulder[:, 0] > 0.25).all()                      # out to the left (+X)
    rest = [k for k in range(len(SMPL22.joints)) if k not in (J["L_elbow"], J["L_wrist"])]
    np.testing.assert_allclose(out[:, rest], joints[:, rest], atol=1e-6)
    forearm = np.linalg.norm(out[:, J["L_wrist"]] - out[:, J["L_elbow"]], axis=-1)
    np.testing.assert_allclose(forearm, 0.25, atol=1e-4)                    # turned, not bent


def test_a_condition_of_a_type_without_a_realizer_is_left_to_the_decoder():
    """Distances ("hands far apart") have no entry: a state's other conditions still act."""
    assert "distance" not in REALIZERS
    joints = standing()
    grid = encode(joints)
    for c in STATE_BY_KEY["arms-spread"].conditions:
        grid[ON, CAT[(c.type, c.name)]] = c.levels[0]
    out = realize_states(joints, grid, ["arms-spread"])
    again = encode(out)
    for side in "LR":
        assert (again[ON, CAT[("orientation", f"{side}-shoulder vs {side}-elbow")]] == 2).all()


def test_no_state_steps_no_change():
    joints = standing()
    np.testing.assert_array_equal(realize_states(joints, encode(joints), ["knees-bent"]),
                                  joints.astype(np.float32))
