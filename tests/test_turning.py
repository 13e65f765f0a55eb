"""Decoded turning held to the turn codes (turning.py), on the bundled HumanML3D clip (a jump
with a 155-degree turn in half a second, then a crouch) and the embedded decoder."""

import numpy as np
import pytest

from como_core.canonical import heading_angles
from como_core.codebook import PAPER_CODEBOOK, TRAJECTORY_CODEBOOK
from como_core.models.decoder import load_decoder
from como_core.paths import MODELS, REFERENCE_SAMPLE
from como_core.posecodes import encode
from como_core.turning import conform_turns, step_turn_rates, turn_frames

TURN = next(c.id for c in TRAJECTORY_CODEBOOK.categories if c.type.measure == "yaw_rate")
PAPER = PAPER_CODEBOOK.num_categories


@pytest.fixture(scope="module")
def clip():
    return np.load(REFERENCE_SAMPLE).astype(np.float32)


def test_an_under_turned_motion_gets_its_turn_codes_back_and_keeps_its_poses(clip):
    levels = encode(clip, TRAJECTORY_CODEBOOK)
    h = np.unwrap(heading_angles(clip).astype(np.float64))
    slow = turn_frames(clip, -0.6 * (h - h[0]))                 # every turn 60 % short
    assert (encode(slow, TRAJECTORY_CODEBOOK)[:, TURN] != levels[:, TURN]).sum() >= 3
    fixed = conform_turns(slow, levels, TRAJECTORY_CODEBOOK)
    again = encode(fixed, TRAJECTORY_CODEBOOK)
    np.testing.assert_array_equal(again[:, TURN], levels[:, TURN])
    # a turn about the vertical: heights, and every code read in the heading frame, unchanged
    np.testing.assert_array_equal(again[:, :PAPER], encode(slow, TRAJECTORY_CODEBOOK)[:, :PAPER])
    np.testing.assert_allclose(fixed[..., 1], slow[..., 1])
    bones = np.linalg.norm(fixed[:, 1:] - fixed[:, :1], axis=-1)
    np.testing.assert_allclose(bones, np.linalg.norm(slow[:, 1:] - slow[:, :1], axis=-1), atol=1e-5)


def test_a_motion_that_realizes_its_codes_keeps_them(clip):
    levels = encode(clip, TRAJECTORY_CODEBOOK)
    rates = step_turn_rates(clip, len(levels))[0]
    short = np.flatnonzero(np.isin(levels[:, TURN], (0, 4)) & (np.abs(rates) < 254))
    assert len(short) == 1                    # one "fast" step at 196 degrees/s: raised to 254
    fixed = conform_turns(clip, levels, TRAJECTORY_CODEBOOK)
    first = 4 * short[0] + 1                  # the frames before that step's window are untouched
    np.testing.assert_allclose(fixed[:first], clip[:first], atol=1e-6)
    assert np.abs(fixed - clip).max() > 0.01
    np.testing.assert_array_equal(encode(fixed, TRAJECTORY_CODEBOOK), levels)


def test_the_decoder_obeys_its_turn_codes_and_the_paper_codebook_is_untouched(clip):
    decoder = load_decoder(MODELS / "decoder")
    levels = encode(clip, decoder.codebook)
    raw, held = decoder.decode_levels(levels, conform=False), decoder.decode_levels(levels, conform="turns")
    np.testing.assert_array_equal(encode(held, decoder.codebook)[:, TURN], levels[:len(held) // 4, TURN])
    both = decoder.decode_levels(levels)                     # the poses pass too: turns still held
    np.testing.assert_array_equal(encode(both, decoder.codebook)[:, TURN], levels[:len(both) // 4, TURN])
    np.testing.assert_array_equal(encode(held, decoder.codebook)[:, :PAPER], encode(raw, decoder.codebook)[:, :PAPER])
    assert conform_turns(raw, levels[:, :PAPER], PAPER_CODEBOOK) is raw
