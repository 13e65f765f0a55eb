"""Code-consistent refinement: the parser reads more of the edited codes, nothing else moves."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from como_core.codebook import codebook_named
from como_core.editing.grid.ops import apply_plan
from como_core.editing.interpret.interpreter import interpret
from como_core.editing.motion.refine import refine
from como_core.editing.motion.splice import changed_steps, splice
from como_core.formats import load_motion
from como_core.kinematics import bone_lengths
from como_core.models.decoder import load_decoder
from como_core.paths import MODELS, SAMPLES
from como_core.posecodes import encode
from como_core.skeleton import SMPL22

ROOT = Path(__file__).resolve().parents[1]
CB = codebook_named("trajectory")


@pytest.fixture(scope="module")
def clip():
    joints = load_motion(SAMPLES / "humanml3d_012314.npy").joints
    return joints, encode(joints, codebook=CB), load_decoder(MODELS / "decoder")


@pytest.mark.parametrize("instruction", ["bend the right elbow more in the middle",
                                         "raise the right arm higher at the start"])
def test_refinement_realizes_more_edited_codes(clip, instruction, one_thread):
    joints, grid, decoder = clip
    edited = apply_plan(grid, interpret(instruction, grid, codebook=CB), CB)
    draft = splice("crossfade", decoder, joints, grid, edited)
    p, q = changed_steps(grid, edited)
    out = refine(draft, edited, (p, len(edited) - q), CB)
    cells = edited != grid

    def adherence(motion):
        return (encode(motion, codebook=CB)[cells] == edited[cells]).mean()

    before, after = adherence(draft), adherence(out)
    assert after >= before + 0.1 and after >= 0.8, (before, after)
    untouched = ~cells
    assert (encode(out, codebook=CB)[untouched] == edited[untouched]).mean() >= \
        (encode(draft, codebook=CB)[untouched] == edited[untouched]).mean() - 0.01
    # only the edited steps' frames (and a 6-frame fade around them) move
    moved = np.flatnonzero(np.abs(out - draft).max(axis=(1, 2)) > 0)
    assert len(moved) and moved.min() >= 4 * p - 8 and moved.max() < 4 * (len(edited) - q) + 8
    # bone lengths stay the draft's
    np.testing.assert_allclose(bone_lengths(out, SMPL22.parents), bone_lengths(draft, SMPL22.parents), atol=1e-4)


def test_nothing_to_refine_returns_the_input(clip):
    joints, grid, decoder = clip
    out = refine(joints, grid, (5, 5), CB)
    assert np.array_equal(out, joints.astype(np.float32))
