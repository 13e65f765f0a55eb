"""The parser on real Bandai clips: what the codes say must be what the actor did."""

from __future__ import annotations

import numpy as np

from como_core.codebook import PAPER_CODEBOOK
from como_core.formats import load_motion
from como_core.posecodes import encode, measure

CATEGORY = {c.name + "/" + c.type.name: i for i, c in enumerate(PAPER_CODEBOOK.categories)}


def _sample(bandai_samples, content):
    return load_motion(next(p for p in bandai_samples if f"_{content}_" in p.name))


def test_raise_up_both_hands_puts_both_wrists_above_the_neck(bandai_samples):
    levels = encode(_sample(bandai_samples, "raise-up-both-hands").joints)
    above = PAPER_CODEBOOK.categories[CATEGORY["L-wrist vs neck/relpos_y"]].type.words.index("above")
    left = levels[:, CATEGORY["L-wrist vs neck/relpos_y"]]
    right = levels[:, CATEGORY["R-wrist vs neck/relpos_y"]]
    middle = slice(len(levels) // 2 - 1, len(levels) // 2 + 1)  # the clip is 1.3 s: 6 steps
    assert (left[middle] == above).all() and (right[middle] == above).all()
    assert left[0] != above and right[0] != above and left[-1] != above  # hands start and end low


def test_walk_alternates_the_feet(bandai_samples):
    joints = _sample(bandai_samples, "walk").joints
    levels = encode(joints)
    words = PAPER_CODEBOOK.categories[CATEGORY["L-foot vs torso/relpos_z"]].type.words
    front, behind = words.index("in front of"), words.index("behind")
    left = levels[:, CATEGORY["L-foot vs torso/relpos_z"]]
    right = levels[:, CATEGORY["R-foot vs torso/relpos_z"]]
    # one foot ahead while the other trails, and the roles swap at every step
    opposite = ((left == front) & (right == behind)) | ((left == behind) & (right == front))
    assert opposite.mean() > 0.3
    leader = np.sign(left.astype(int) - right.astype(int))
    leader = leader[leader != 0]
    assert (np.diff(leader) != 0).sum() >= 6
    # contacts: the lower foot changes side many times (the paper's 0.1 m cut marks both feet
    # "on the ground" for most of a normal walk, so the alternation is checked on the heights)
    heights = measure(joints)
    lower = np.sign(heights[:, CATEGORY["L-foot/ground"]] - heights[:, CATEGORY["R-foot/ground"]])
    lower = lower[lower != 0]
    assert (np.diff(lower) != 0).sum() >= 6


def test_wave_left_hand_moves_the_left_wrist_more(bandai_samples):
    levels = encode(_sample(bandai_samples, "wave-left-hand").joints)
    changes = lambda name: int((np.diff(levels[:, CATEGORY[name]]) != 0).sum())  # noqa: E731
    assert levels[:, CATEGORY["L-wrist vs neck/relpos_y"]].max() == 2  # the left hand goes up
    assert (levels[:, CATEGORY["R-wrist vs neck/relpos_y"]] == 2).mean() < 0.2
    assert changes("L-elbow/angle") > changes("R-elbow/angle")
