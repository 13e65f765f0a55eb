"""Trunk and spread edits in words of our own (a curled back, a hunch beside a mood, hands
further apart), judged on the edited motion's joints: the real interpreter, the bundled
decoder, the HumanML3D sample's walk, the refine splice."""

from __future__ import annotations

import numpy as np
import pytest

from como_core.codebook import codebook_named
from como_core.skeleton import SMPL22

from support import refined_edit

CB = codebook_named("trajectory")
pytestmark = pytest.mark.usefixtures("one_thread")


def _edited(decoder, walk, instruction):
    return refined_edit(decoder, walk, instruction, CB)


def _lean(x):
    v = x[:, SMPL22.index("neck")] - x[:, 0]
    return np.degrees(np.arccos(v[:, 1] / np.linalg.norm(v, axis=-1)))


def _height(x, joint):
    """The joint's height over the neck (the trunk's lean moves both)."""
    return x[:, SMPL22.index(joint), 1] - x[:, SMPL22.index("neck"), 1]


def _gap(x):
    return np.linalg.norm(x[:, SMPL22.index("L_wrist")] - x[:, SMPL22.index("R_wrist")], axis=-1)


@pytest.mark.parametrize("instruction", ["spine all curled over, u know, like grandpa",
                                         "Hunch forward as an exhausted old man would."])
def test_a_curled_back_or_a_hunch_beside_a_mood_leans_the_trunk(bundled_decoder, trajectory_walk,
                                                                instruction):
    plan, src, out = _edited(bundled_decoder, trajectory_walk, instruction)
    assert "torso" in plan.parts
    # the stoop of a mood alone is about 12 degrees; the hunch said beside it goes further
    assert _lean(out).mean() >= _lean(src).mean() + 20


def test_hands_further_apart_keep_their_height(bundled_decoder, trajectory_walk):
    plan, src, out = _edited(bundled_decoder, trajectory_walk, "hands further apart from each other thx")
    n = min(len(src), len(out))
    src, out = src[:n], out[:n]
    assert _gap(out).mean() >= _gap(src).mean() + 0.2
    for wrist in ("L_wrist", "R_wrist"):     # sideways, not down
        assert _height(out, wrist).mean() >= _height(src, wrist).mean() - 0.03, wrist


def _head(x):
    """The head's offset from the neck: (forward, up) in the body's heading frame."""
    v = x[:, SMPL22.index("head")] - x[:, SMPL22.index("neck")]
    fwd = x[:, SMPL22.index("L_hip")] - x[:, SMPL22.index("R_hip")]   # the body's left
    fwd = np.stack([-fwd[:, 2], np.zeros(len(x)), fwd[:, 0]], axis=-1)  # left × up: forward
    fwd /= np.linalg.norm(fwd, axis=-1, keepdims=True)
    return (v * fwd).sum(-1), v[:, 1]


@pytest.mark.parametrize("instruction, sign", [("let his head droop down toward the chest", 1),
                                               ("Chin up! Head held up, tipped back.", -1),
                                               ("slumped shoulders n head hanging low", 1)])
def test_the_head_goes_down_or_up_from_the_neck(bundled_decoder, trajectory_walk, instruction, sign):
    plan, src, out = _edited(bundled_decoder, trajectory_walk, instruction)
    assert "head" in plan.parts
    (f0, u0), (f1, u1) = _head(src), _head(out[:len(src)])
    # this walk's head joint is 10 cm from the neck, already 7 cm ahead of it: a nod brings it
    # further ahead and down, a tip back behind and up
    assert sign * (f1.mean() - f0.mean()) >= 0.025
    assert sign * (u1.mean() - u0.mean()) <= -0.01
