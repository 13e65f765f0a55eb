"""The codebook tables and everything derived from them (DESIGN §4)."""

from collections import Counter

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from como_core import codebook as cbm
from como_core.codebook import (
    NUM_CATEGORIES,
    NUM_CODES,
    PAPER_CODEBOOK,
    THRESHOLD_TYPES,
    CategoryRow,
    Codebook,
    ThresholdType,
)
from como_core.skeleton import BODY_PARTS

CB = PAPER_CODEBOOK


def cat_id(type_name: str, name: str) -> int:
    (cid,) = [c.id for c in CB.categories if c.type.name == type_name and c.name == name]
    return cid


# -- counts and order ----------------------------------------------------------------------------

def test_counts():
    assert NUM_CATEGORIES == 70 and NUM_CODES == 392
    assert CB.num_categories == 70 and CB.num_codes == 392
    per_type = Counter(c.type.name for c in CB.categories)
    assert per_type == {"angle": 4, "distance": 18, "relpos_x": 6, "relpos_y": 16,
                        "relpos_z": 9, "orientation": 13, "ground": 4}
    levels = {name: t.num_levels for name, t in THRESHOLD_TYPES.items()}
    assert levels == {"angle": 18, "distance": 10, "relpos_x": 3, "relpos_y": 3, "relpos_z": 3,
                      "orientation": 3, "ground": 2}
    assert sum(per_type[t] * levels[t] for t in per_type) == 392
    assert CB.sizes.sum() == 392


def test_types_appear_in_design_order_as_contiguous_blocks():
    order = [c.type.name for c in CB.categories]
    blocks = [t for i, t in enumerate(order) if i == 0 or order[i - 1] != t]
    assert blocks == ["angle", "distance", "relpos_x", "relpos_y", "relpos_z", "orientation",
                      "ground"]


@pytest.mark.parametrize("cid, type_name, name, joints", [
    (0, "angle", "L-knee", ("L_hip", "L_knee", "L_ankle")),
    (3, "angle", "R-elbow", ("R_shoulder", "R_elbow", "R_wrist")),
    (4, "distance", "L-elbow vs R-elbow", ("L_elbow", "R_elbow")),
    (5, "distance", "L-hand vs R-hand", ("L_wrist", "R_wrist")),
    (21, "distance", "R-hand vs L-foot", ("R_wrist", "L_foot")),
    (22, "relpos_x", "L-hand vs R-hand", ("L_wrist", "R_wrist")),
    (23, "relpos_x", "neck vs pelvis", ("neck", "pelvis")),
    (28, "relpos_y", "L-shoulder vs R-shoulder", ("L_shoulder", "R_shoulder")),
    (31, "relpos_y", "L-ankle vs neck", ("L_ankle", "neck")),
    (40, "relpos_y", "L-wrist vs neck", ("L_wrist", "neck")),
    (43, "relpos_y", "R-hand vs R-hip", ("R_wrist", "R_hip")),
    (44, "relpos_z", "L-shoulder vs R-shoulder", ("L_shoulder", "R_shoulder")),
    (49, "relpos_z", "L-hand vs torso", ("L_wrist", "torso")),
    (52, "relpos_z", "R-foot vs torso", ("R_foot", "torso")),
    (53, "orientation", "L-hip vs L-knee", ("L_hip", "L_knee")),
    (63, "orientation", "pelvis vs neck", ("pelvis", "neck")),
    (65, "orientation", "L-foot vs R-foot", ("L_foot", "R_foot")),
    (66, "ground", "L-knee", ("L_knee",)),
    (69, "ground", "R-foot", ("R_foot",)),
])
def test_id_order_spot_checks(cid, type_name, name, joints):
    c = CB.categories[cid]
    assert (c.type.name, c.name, c.joints) == (type_name, name, joints)


def test_code_ids_run_category_by_category():
    assert CB.offsets[0] == 0
    assert CB.offsets[4] == 4 * 18                      # after the angles
    assert CB.offsets[22] == 4 * 18 + 18 * 10           # after the distances
    assert CB.offsets[69] == 392 - 2
    assert (np.diff(CB.offsets) == CB.sizes[:-1]).all()
    assert CB.code_category[0] == 0 and CB.code_category[391] == 69
    assert CB.code_level[CB.offsets[5] + 7] == 7


def test_meanings():
    codes = CB.code_table()
    cats = CB.category_table()
    assert len(codes) == 392 and len(cats) == 70
    assert codes[0] == "L-knee bent to almost 10 degrees"
    assert codes[8] == "L-knee bent to almost 90 degrees"
    assert codes[17] == "L-knee straight"
    assert codes[CB.code_id(5, 9)] == "L-hand vs R-hand: very wide"
    assert codes[CB.code_id(22, 0)] == "L-hand vs R-hand: at the right of"
    assert codes[CB.code_id(22, 2)] == "L-hand vs R-hand: at the left of"
    assert codes[CB.code_id(41, 2)] == "R-wrist vs neck: above"
    assert codes[CB.code_id(49, 2)] == "L-hand vs torso: in front of"
    assert codes[CB.code_id(64, 2)] == "L-hand vs R-hand: horizontal"
    assert codes[CB.code_id(68, 0)] == "L-foot on the ground"
    assert codes[391] == "R-foot ground-ignored"
    assert cats[0] == "L-knee bend angle"
    assert cats[22] == "L-hand vs R-hand left/right position"
    words = THRESHOLD_TYPES["distance"].words
    assert words[3] == "almost shoulder width apart" and words[9] == "very wide"
    assert THRESHOLD_TYPES["angle"].words[-1] == "straight"


def test_codebook_json():
    data = cbm.codebook_json()
    assert [d["id"] for d in data] == list(range(70))
    assert data[22]["name"] == "L-hand vs R-hand" and data[22]["type"] == "relpos_x"
    assert data[22]["body_parts"] == ["left hand", "right hand"]
    assert [c["id"] for c in data[22]["codes"]] == [252, 253, 254]
    flat = [c["id"] for d in data for c in d["codes"]]
    assert flat == list(range(392))
    assert data[69]["codes"][0]["meaning"] == "R-foot on the ground"


def test_body_parts_and_lookup():
    for c in CB.categories:
        assert c.body_parts and set(c.body_parts) <= set(BODY_PARTS)
    left_leg = CB.categories_for_part("left leg", primary_only=True)
    assert left_leg == (0, 6, 31, 33, 34, 47, 53, 55, 66)
    assert 5 in CB.categories_for_part("right hand") and 5 not in CB.categories_for_part(
        "right hand", primary_only=True)
    with pytest.raises(ValueError, match="unknown body part"):
        CB.categories_for_part("tail")


# -- binning ---------------------------------------------------------------------------------------

def test_boundaries_go_to_the_lower_level():
    angle = THRESHOLD_TYPES["angle"]
    got = angle.quantize(np.array([0.0, 10.0, 10.0001, 89.9, 90.0, 90.01, 170.0, 170.0001, 180.0]))
    assert got.tolist() == [0, 0, 1, 8, 8, 9, 16, 17, 17]
    dist = THRESHOLD_TYPES["distance"]
    assert dist.quantize(np.array([0.0, 0.1, 0.10001, 0.9, 0.90001, 3.0])).tolist() == \
        [0, 0, 1, 8, 9, 9]
    # float32 measurements exactly on a float32 cut stay on the lower level too
    assert dist.quantize(np.array([0.1, 0.3, 0.7], dtype=np.float32)).tolist() == [0, 2, 6]
    rel = THRESHOLD_TYPES["relpos_y"]
    assert rel.quantize(np.array([-0.2, -0.15, -0.1499, 0.15, 0.1501])).tolist() == [0, 0, 1, 1, 2]
    ori = THRESHOLD_TYPES["orientation"]
    assert ori.quantize(np.array([0.0, 10.0, 10.5, 80.0, 80.01, 90.0])).tolist() == \
        [0, 0, 1, 1, 2, 2]
    ground = THRESHOLD_TYPES["ground"]
    assert ground.quantize(np.array([0.0, 0.1, 0.1001, 0.3])).tolist() == [0, 0, 1, 1]


def test_codebook_quantize_uses_each_columns_type():
    m = np.zeros((1, 70))
    m[0, 0] = 95.0        # angle
    m[0, 5] = 0.95        # distance
    m[0, 22] = 0.2        # relpos x
    m[0, 53] = 85.0       # orientation
    m[0, 66] = 0.05       # ground
    lv = CB.quantize(m)[0]
    assert (lv[0], lv[5], lv[22], lv[53], lv[66]) == (9, 9, 2, 2, 0)
    assert lv[1] == 0 and lv[23] == 1


# -- K-hot ---------------------------------------------------------------------------------------

@st.composite
def level_grids(draw):
    steps = draw(st.integers(1, 12))
    rows = [[draw(st.integers(0, int(s) - 1)) for s in CB.sizes] for _ in range(steps)]
    return np.array(rows, dtype=np.int64)


@settings(max_examples=60, deadline=None)
@given(level_grids())
def test_khot_round_trip(levels):
    khot = cbm.levels_to_khot(levels)
    assert khot.shape == (len(levels), 392)
    assert (khot.sum(axis=1) == 70).all()
    for k in range(70):
        block = khot[:, CB.offsets[k]:CB.offsets[k] + CB.sizes[k]]
        assert (block.sum(axis=1) == 1).all()
    assert (cbm.khot_to_levels(khot) == levels).all()
    assert (cbm.khot_to_levels(khot, strict=True) == levels).all()


def test_khot_to_levels_takes_argmax_of_scores():
    rng = np.random.default_rng(0)
    scores = rng.random((3, 392))
    lv = cbm.khot_to_levels(scores)
    for k in (0, 5, 69):
        block = scores[:, CB.offsets[k]:CB.offsets[k] + CB.sizes[k]]
        assert (lv[:, k] == block.argmax(axis=1)).all()


def test_khot_malformed_input():
    with pytest.raises(ValueError, match="392"):
        cbm.khot_to_levels(np.zeros((2, 391)))
    bad = np.zeros((2, 392))
    bad[1, 7] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        cbm.khot_to_levels(bad)
    two = cbm.levels_to_khot(np.zeros((2, 70), dtype=int))
    two[1, CB.offsets[5] + 3] = 1
    with pytest.raises(ValueError, match="step 1, category 5"):
        cbm.khot_to_levels(two, strict=True)


def test_validate_levels_names_step_and_category():
    lv = np.zeros((4, 70), dtype=int)
    assert cbm.validate_levels(lv).dtype == np.int64
    lv[3, 22] = 3
    with pytest.raises(ValueError, match=r"step 3, category 22 .*level 3 is out of range 0\.\.2"):
        cbm.validate_levels(lv)
    lv[3, 22] = -1
    with pytest.raises(ValueError, match="step 3, category 22"):
        cbm.validate_levels(lv)
    with pytest.raises(ValueError, match=r"shape \(L, 70\)"):
        cbm.validate_levels(np.zeros((4, 69), dtype=int))
    with pytest.raises(ValueError, match="not an integer"):
        cbm.validate_levels(np.full((1, 70), 0.5))
    assert cbm.validate_levels(np.full((2, 70), 1.0)).tolist() == [[1] * 70] * 2
    ok = np.zeros((1, 70), dtype=int)
    ok[0, 0] = 17
    cbm.validate_levels(ok)


# -- mirror ---------------------------------------------------------------------------------------

def _swap_side(text: str) -> str:
    return text.replace("L-", "\0").replace("R-", "L-").replace("\0", "R-") \
        .replace("left", "\0").replace("right", "left").replace("\0", "right")


def test_mirror_is_an_involution():
    assert (CB.mirror_categories[CB.mirror_categories] == np.arange(70)).all()
    assert (CB.mirror_codes[CB.mirror_codes] == np.arange(392)).all()
    # codes map into the mirrored category
    assert (CB.code_category[CB.mirror_codes] == CB.mirror_categories[CB.code_category]).all()
    rng = np.random.default_rng(1)
    lv = rng.integers(0, CB.sizes, size=(5, 70))
    assert (CB.mirror_levels(CB.mirror_levels(lv)) == lv).all()


def test_mirror_map_values():
    m = CB.mirror_categories
    assert m[0] == 1 and m[2] == 3                       # L-knee <-> R-knee angle
    assert m[8] == 10 and m[9] == 11                      # L-hand vs L/R-shoulder distance
    assert m[22] == 22 and m[23] == 23 and m[24] == 25
    assert m[61] == 62 and m[66] == 67 and m[69] == 68
    def lv(cid, code):
        return int(CB.mirror_codes[CB.offsets[cid] + code] - CB.offsets[m[cid]])

    # relpos X across the midline: "L-hand left of L-shoulder" -> "R-hand right of R-shoulder"
    assert lv(24, 2) == 0 and lv(23, 0) == 2
    # L-hand vs R-hand along X maps onto itself with its level kept: hands uncrossed stay
    # uncrossed (mirroring negates X and swaps the two hands, the two sign changes cancel)
    assert lv(22, 2) == 2
    # ... but along Y and Z it flips: "L-hand above R-hand" -> "L-hand below R-hand"
    assert lv(30, 2) == 0 and lv(46, 0) == 2
    # same-side pairs keep their level: "L-hand above L-shoulder" -> "R-hand above R-shoulder"
    assert lv(36, 2) == 2 and lv(0, 8) == 8


def test_mirror_swaps_names_and_body_parts():
    for c in CB.categories:
        mc = CB.categories[CB.mirror_categories[c.id]]
        assert mc.type is c.type
        same = mc.name == _swap_side(c.name)
        reversed_pair = " vs ".join(reversed(mc.name.split(" vs "))) == _swap_side(c.name)
        assert same or reversed_pair, (c.name, mc.name)
        assert set(mc.body_parts) == {_swap_side(p) for p in c.body_parts}


# -- extension ------------------------------------------------------------------------------------

def test_extended_codebook_is_another_instance():
    hand_height = ThresholdType("hand_height", "height", 1, (1.0, 1.6),
                                ("low", "chest high", "overhead"), "m", "{name} height",
                                template="{name} {word}")
    extra = [CategoryRow("hand_height", "L-hand", ("L_wrist",), ("left hand",)),
             CategoryRow("hand_height", "R-hand", ("R_wrist",), ("right hand",))]
    big = PAPER_CODEBOOK.extended(extra, {"hand_height": hand_height})
    assert big.num_categories == 72 and big.num_codes == 398
    assert PAPER_CODEBOOK.num_categories == 70            # the default is untouched
    assert big.code_meaning(397) == "R-hand overhead"
    assert big.mirror_categories[70] == 71
    assert big.categories[5].name == "L-hand vs R-hand"


def test_bad_rows_are_rejected():
    with pytest.raises(ValueError, match="unknown threshold type"):
        Codebook([CategoryRow("nope", "x", ("L_wrist",), ("left hand",))])
    with pytest.raises(ValueError, match="needs 3 joints"):
        Codebook([CategoryRow("angle", "x", ("L_wrist",), ("left hand",))])
    with pytest.raises(ValueError, match="unknown joints"):
        Codebook([CategoryRow("ground", "x", ("L_toe",), ("left foot",))])
    with pytest.raises(ValueError, match="mirror"):
        Codebook([CategoryRow("ground", "L-foot", ("L_foot",), ("left foot",))])
