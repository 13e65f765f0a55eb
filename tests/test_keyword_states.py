"""Keyword states, compositional grids and held-out pairs; guided generation; keyword input."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from como_core import keyword_states as ks
from como_core.codebook import PAPER_CODEBOOK as CB
from como_core.codebook import TRAJECTORY_CODEBOOK
from como_core.content_checks import CONTENT_CHECKS, recognizable
from como_core.formats import load_motion
from como_core.generation_options import MAX_KEYWORD_CHARS, parse_keywords
from como_core.keyword_states import ping_pong
from como_core.models.generator import Generator, GeneratorConfig
from como_core.posecodes import encode
from como_core.skeleton import KEYWORD_PARTS
from como_core.training.compose import Composer, held_out
from como_core.training.dataset import DatasetSplit
from como_core.training.texts import bare_label

CAT = {(c.type.name, c.name): c.id for c in CB.categories}
RAISED = CAT[("relpos_y", "L-wrist vs neck")]


def test_right_side_states_mirror_the_left_ones():
    right = ks.STATE_BY_KEY["right-hand-raised"]
    assert right.parts == ("right hand",) and right.conditions[0].name == "R-wrist vs neck"
    assert all("right" in p and "left" not in p for p in right.phrasings)
    assert ks.mirror_state("left-leg-kick") == "right-leg-kick"
    assert len({s.key for s in ks.STATES}) == len(ks.STATES)
    # every keyword phrase fits the keyword length limit
    assert max(len(p) for p in ks.all_phrasings()) <= MAX_KEYWORD_CHARS


def test_a_state_is_read_from_the_codes_and_phrased():
    levels = np.ones((10, CB.num_categories), dtype=np.int64)       # "ignored" levels, straight-ish
    levels[:, :4] = 17                                             # knees and elbows straight
    levels[3:8, RAISED] = 2                                        # left wrist above the neck
    state = ks.STATE_BY_KEY["left-hand-raised"]
    assert ks.step_mask(levels, state).tolist() == [False] * 3 + [True] * 5 + [False] * 2
    assert "left-hand-raised" in ks.present_states(levels)
    kw = ks.clip_keywords(levels)
    assert kw["left hand"] == state.phrasings[0] and kw["right hand"] == "" and kw["mood"] == ""
    rng_kw = ks.clip_keywords(levels, np.random.default_rng(1))
    assert rng_kw["left hand"] in state.phrasings


def test_real_clips_get_the_keywords_a_user_would_write(bandai_samples):
    raise_both = load_motion(next(p for p in bandai_samples if "raise-up-both-hands" in p.name))
    kw = ks.clip_keywords(encode(raise_both.joints))
    assert kw["left hand"] in ks.STATE_BY_KEY["left-hand-raised"].phrasings
    assert kw["right hand"] in ks.STATE_BY_KEY["right-hand-raised"].phrasings
    walk = load_motion(next(p for p in bandai_samples if "_walk_" in p.name))
    assert "left-hand-raised" not in ks.present_states(encode(walk.joints))


def _split(grids: list[np.ndarray], contents: list[str]) -> DatasetSplit:
    steps = np.array([len(g) for g in grids])
    start = np.concatenate([[0], np.cumsum(steps)[:-1]])
    clips = [{"name": f"c{i}", "content": c, "texts": [f"a person does {c}"],
              "keywords": {"mood": ""}} for i, c in enumerate(contents)]
    frames = np.zeros((4 * steps.sum(), 263), np.float32)
    joints = np.zeros((4 * steps.sum(), 22, 3), np.float32)
    return DatasetSplit("train", frames, joints, np.concatenate(grids).astype(np.int8), 4 * start,
                        start, steps, clips, TRAJECTORY_CODEBOOK)


def test_composites_take_one_limb_from_a_donor_and_never_a_held_out_pair():
    rng = np.random.default_rng(0)
    k = TRAJECTORY_CODEBOOK.num_categories
    walk = np.ones((12, k), dtype=np.int64)
    walk[:, 70] = 3                                      # root forward at walking speed
    raise_ = np.ones((8, k), dtype=np.int64)
    raise_[2:6, RAISED] = 2
    split = _split([walk, walk.copy(), raise_], ["dataset-2_walk", "walk-turn-left", "raise-up-left-hand"])
    comp = Composer(split)
    assert ("walk", "right-hand-raised") in held_out() and ("walk-turn-right", "lean-forward") in held_out()
    # the plain walk may not borrow a raised hand (held out); it has nothing else to borrow
    for _ in range(20):
        out, key = comp.compose(0, walk, rng)
        assert key is None and np.array_equal(out, walk)
    out, key = comp.compose(1, walk, rng)                # a turning walk may
    assert key == "left-hand-raised"
    assert (out[:, RAISED] == 2).all()                   # the donor's raised span, played back and forth
    assert (out[:, 70] == 3).all()                       # the trajectory stays the walk's
    arm = set(ks.swap_categories(ks.STATE_BY_KEY[key], TRAJECTORY_CODEBOOK).tolist())
    untouched = [c for c in range(k) if c not in arm]
    assert np.array_equal(out[:, untouched], walk[:, untouched])
    assert ping_pong(np.array([4, 5, 6]), 7).tolist() == [4, 5, 6, 5, 4, 5, 6]


def test_held_out_pairs_never_occur_in_the_training_data():
    from como_core.training.dataset import default_data_dir, load_split

    data = default_data_dir()
    if not (data / "manifest.json").is_file():
        pytest.skip("no dataset cache (`como data build`)")
    split = load_split(data, "train")
    for i, record in enumerate(split.clips):
        content = bare_label(record["content"])
        present = ks.present_states(split.clip(i)[0])
        assert not any((content, key) in held_out() for key in present), record["name"]


TINY = GeneratorConfig(width=32, layers=2, heads=2, max_steps=12, dropout=0.0, length_hidden=16)


def test_guided_generation_is_the_guided_argmax_of_full_forward_passes():
    torch.manual_seed(0)
    model = Generator(TINY).eval()
    text = torch.randn(2, TINY.text_dim)
    kw = torch.randn(2, TINY.num_keywords, TINY.text_dim)
    present = torch.rand(2, TINY.num_keywords) > 0.5
    g = 3.0
    grids = model.generate(text, kw, present, num_steps=6, guidance=g)
    inputs = model.khot_input(torch.as_tensor(np.stack(grids)))
    with torch.no_grad():
        cond = model(text, kw, present, inputs)[:, :-1]
        uncond = model(torch.zeros_like(text), kw, torch.zeros_like(present), inputs)[:, :-1]
    guided = uncond + g * (cond - uncond)
    best = model._category_choice(guided[..., :-1].reshape(12, -1), 0, 0, None).view(2, 6, -1)
    assert np.array_equal(best.numpy(), np.stack(grids))
    plain = model.generate(text, kw, present, num_steps=6)
    assert not np.array_equal(np.stack(plain), np.stack(grids))        # guidance changes the grid
    steps = model.predict_steps(text)
    assert steps.shape == (2,) and ((steps >= 2) & (steps <= TINY.max_steps)).all()


def test_keyword_input_errors_name_the_problem():
    assert parse_keywords(["Left_Hand= raised high "]) == {"left hand": "raised high"}
    for bad, words in ((["tail=long"], "unknown body part 'tail'"), (["left hand=  "], "empty phrase"),
                       (["left hand"], "PART=PHRASE")):
        with pytest.raises(ValueError, match=words) as err:
            parse_keywords(bad)
        assert "left hand, right hand" in str(err.value)
    with pytest.raises(ValueError, match=f"limit is {MAX_KEYWORD_CHARS}"):
        parse_keywords(["torso=" + "very " * 30])


def test_real_clips_pass_their_content_check(bandai_samples, deepmimic_clips):
    checked = 0
    for path in list(bandai_samples) + list(deepmimic_clips):
        content = bare_label(path.stem.split("_")[1] if path.suffix == ".bvh" else path.stem)
        if content in CONTENT_CHECKS:
            joints = load_motion(path).joints[:196]
            assert recognizable(content, joints), path.name
            checked += 1
    assert checked >= 12
    walk = load_motion(next(p for p in bandai_samples if "_walk_" in p.name)).joints[:196]
    assert not recognizable("bow", walk) and not recognizable("raise-up-left-hand", walk)


def test_state_profiles_and_their_logit_bias():
    levels = np.ones((20, CB.num_categories), dtype=np.int64)
    levels[5:15, RAISED] = 2
    levels[5:15, CAT[("angle", "L-elbow")]] = 12
    profiles = ks.state_profiles(levels, CB)
    prof = profiles["left-hand-raised"]
    assert set(prof) == set(ks.swap_categories(ks.STATE_BY_KEY["left-hand-raised"], CB).tolist())
    assert int(np.argmax(prof[RAISED])) == 2 and int(np.argmax(prof[CAT[("angle", "L-elbow")]])) == 12
    # measured on the mirror images too: the right hand's profile is the left one's mirror
    right = profiles["right-hand-raised"]
    assert int(np.argmax(right[CAT[("relpos_y", "R-wrist vs neck")]])) == 2
    assert int(np.argmax(right[CAT[("angle", "R-elbow")]])) == 12
    assert "left-knee-bent" not in profiles                        # never shown: no profile
    bias = ks.profile_bias(profiles, ["left-hand-raised"], CB, strength=2.0)
    cat = CB.categories[RAISED]
    assert np.allclose(bias[cat.offset:cat.offset + cat.size], 2.0 * np.asarray(prof[RAISED]), atol=1e-5)
    knee = CB.categories[CAT[("angle", "L-knee")]]
    assert not bias[knee.offset:knee.offset + knee.size].any()    # the legs are left alone


def test_a_one_sided_profile_leaves_out_the_steps_where_both_sides_show_it():
    """A raised left hand measured on a raise-both clip would say "level with the right hand"."""
    level = CAT[("relpos_y", "L-hand vs R-hand")]
    levels = np.ones((20, CB.num_categories), dtype=np.int64)
    levels[:, level] = 1
    levels[:12, RAISED] = 2                                        # left hand up on 12 steps ...
    levels[:8, CAT[("relpos_y", "R-wrist vs neck")]] = 2           # ... the right one too on 8
    levels[8:12, level] = 2                                        # left above right on the 4 others
    state = ks.STATE_BY_KEY["left-hand-raised"]
    assert ks.profile_steps(levels, state, CB).tolist() == [False] * 8 + [True] * 4 + [False] * 8
    prof = ks.state_profiles(levels, CB)["left-hand-raised"]
    assert int(np.argmax(prof[level])) == 2
    # a keyword sets the limb's own categories and the shared ones its profile settles
    cats = ks.keyword_categories({"left-hand-raised": prof}, ["left-hand-raised"], CB).tolist()
    assert RAISED in cats and level in cats
    assert set(cats) <= set(ks.swap_categories(state, CB).tolist())
    open_ = {**prof, level: np.log(np.full(3, 1 / 3)).tolist()}   # not settled: left to the text
    assert level not in ks.keyword_categories({"left-hand-raised": open_}, ["left-hand-raised"], CB)



def test_a_named_state_sets_its_limb_and_leaves_the_rest_of_the_grid_to_the_text():
    from como_core.generation import generate_steered

    torch.manual_seed(0)
    model = Generator(TINY).eval()
    text = torch.randn(2, TINY.text_dim)
    kw = torch.randn(2, TINY.num_keywords, TINY.text_dim)
    present = torch.rand(2, TINY.num_keywords) > 0.5
    profiles = {"left-hand-raised": {RAISED: [0.0, -30.0, -30.0]}}   # a profile that says "below"
    # row 0 names the state, row 1 names none
    out = generate_steered(model, profiles, [["left-hand-raised"], []], text, kw, present, 1.0,
                           num_steps=6)
    plain = model.generate(text, kw, present, num_steps=6)
    assert np.array_equal(out[1], plain[1])
    assert (out[0][:, RAISED] == 0).all() and not (plain[0][:, RAISED] == 0).all()
    # the rest is what the network writes with the state's slot masked (it speaks for the left hand)
    masked = present.clone()
    masked[0, KEYWORD_PARTS.index("left hand")] = False
    unnamed = model.generate(text, kw, masked, num_steps=6)
    cats = ks.keyword_categories(profiles, ["left-hand-raised"], CB)
    rest = np.setdiff1d(np.arange(CB.num_categories), cats)
    assert np.array_equal(out[0][:, rest], unnamed[0][:, rest])
    off = generate_steered(model, profiles, [["left-hand-raised"], []], text, kw, present, 0.0,
                           num_steps=6)                                   # strength 0: the network alone
    assert all(np.array_equal(a, b) for a, b in zip(off, plain))
