"""The generator: cache-consistent decoding, valid grids, End handling, training, checkpoints."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from como_core.codebook import PAPER_CODEBOOK as CB
from como_core.models.checkpoint import save_checkpoint
from como_core.models.generator import Generator, GeneratorConfig, generator_loss, load_generator
from como_core.training.conditions import Conditions
from como_core.training.dataset import load_split
from como_core.training.train_generator import TrainConfig, evaluate, make_batch, train_generator

TINY = GeneratorConfig(width=32, layers=2, heads=2, max_steps=20, dropout=0.0)


pytestmark = pytest.mark.usefixtures("one_thread")


def conditions(batch, seed=0):
    g = torch.Generator().manual_seed(seed)
    return (torch.randn(batch, 384, generator=g), torch.randn(batch, 11, 384, generator=g),
            torch.rand(batch, 11, generator=g) > 0.5)


def test_cached_generation_equals_teacher_forced_argmax():
    torch.manual_seed(0)
    model = Generator(TINY).eval()
    cond = conditions(3)
    grids = model.generate(*cond, num_steps=12)
    levels = torch.as_tensor(np.stack(grids))                                 # (3, 12, 70)
    logits = model(*cond, model.khot_input(levels))                           # (3, 13, K+1)
    again = model._category_choice(logits[:, :-1, :-1].reshape(36, -1), 0, 0, None).view(3, 12, 70)
    assert torch.equal(again, levels)


def test_grids_are_valid_and_sampling_is_seeded():
    torch.manual_seed(1)
    model = Generator(TINY).eval()
    cond = conditions(2)
    a = model.generate(*cond, num_steps=10, temperature=1.0, top_k=3, seed=7)
    b = model.generate(*cond, num_steps=10, temperature=1.0, top_k=3, seed=7)
    c = model.generate(*cond, num_steps=10, temperature=1.0, top_k=3, seed=8)
    assert all(np.array_equal(x, y) for x, y in zip(a, b))
    assert not all(np.array_equal(x, y) for x, y in zip(a, c))
    for grid in a + c:
        assert grid.shape == (10, 70)
        CB.validate_levels(grid)


def test_side_contrast_moves_logits_away_from_the_contrast_text_only():
    """With the contrast text equal to the text the term is exactly zero (a side-free text); with
    another text it changes the grids; the guided and unguided paths both carry it."""
    torch.manual_seed(3)
    model = Generator(TINY).eval()
    text, kw, present = conditions(2)
    other = conditions(2, seed=9)[0]
    for guidance in (1.0, 3.0):
        plain = model.generate(text, kw, present, num_steps=8, temperature=1.0, seed=4, guidance=guidance)
        same = model.generate(text, kw, present, num_steps=8, temperature=1.0, seed=4, guidance=guidance,
                              contrast_text=text, contrast=2.0)
        away = model.generate(text, kw, present, num_steps=8, temperature=0.0, guidance=guidance,
                              contrast_text=other, contrast=4.0)
        assert all(np.array_equal(a, b) for a, b in zip(plain, same))
        # a contrast text for the first row only: the second row is its plain self
        first = model.generate(text, kw, present, num_steps=8, temperature=0.0, guidance=guidance,
                               contrast_text=other[:1], contrast=4.0)
        base2 = model.generate(text, kw, present, num_steps=8, temperature=0.0, guidance=guidance)
        assert np.array_equal(first[1], base2[1]) and not np.array_equal(first[0], base2[0])
        base = model.generate(text, kw, present, num_steps=8, temperature=0.0, guidance=guidance)
        assert not all(np.array_equal(a, b) for a, b in zip(base, away))
        for grid in away:
            CB.validate_levels(grid)


def test_sampling_draws_what_torch_multinomial_draws():
    """The per-category draw is torch.multinomial's own (the same generator, the same numbers),
    without its per-call checks."""
    torch.manual_seed(6)
    model = Generator(TINY).eval()
    logits = torch.randn(3, CB.num_codes) * 3
    z = logits[:, model.code_grid.clamp(min=0)].masked_fill(model.code_grid < 0, -float("inf"))
    probs = torch.softmax(z, -1).flatten(0, 1)
    for seed in range(5):
        want = torch.multinomial(probs, 1, generator=torch.Generator().manual_seed(seed)).view(3, -1)
        got = model._category_choice(logits, 1.0, 0, torch.Generator().manual_seed(seed))
        assert torch.equal(got, want)


def test_path_emphasis_scales_only_the_path_codes_guidance_terms():
    from como_core.codebook import PAPER_CODEBOOK, TRAJECTORY_CODEBOOK
    from como_core.generation import guidance_scales, path_codes

    book = TRAJECTORY_CODEBOOK
    path = path_codes(book)
    assert len(path) == sum(c.size for c in book.categories[PAPER_CODEBOOK.num_categories:])
    g, k = guidance_scales(book, 2.0, 1.0, 3.0)
    others = np.setdiff1d(np.arange(book.num_codes + 1), path)          # the limbs and End
    assert torch.all(g[path] == 4.0) and torch.all(g[others] == 2.0)    # u + 4 (c - u) = c + 3 (c - u)
    assert torch.all(k[path] == 3.0) and torch.all(k[others] == 1.0)
    assert guidance_scales(book, 2.0, 1.0, 1.0) == (2.0, 1.0)           # 1: as before, plain numbers
    g, k = guidance_scales(book, 1.0, 0.0, 3.0)                          # no terms to scale
    assert (g, k) == (1.0, 0.0)
    assert len(path_codes(PAPER_CODEBOOK)) == 0 and guidance_scales(PAPER_CODEBOOK, 2.0, 1.0, 3.0) == (2.0, 1.0)


def test_end_bit_stops_generation():
    torch.manual_seed(2)
    model = Generator(TINY).eval()
    with torch.no_grad():                 # make End certain: generation stops at min_steps
        model.head.bias[-1] = 50.0
    assert [len(g) for g in model.generate(*conditions(2), min_steps=3)] == [3, 3]
    with torch.no_grad():
        model.head.bias[-1] = -50.0       # never End: runs to max_steps
    assert [len(g) for g in model.generate(*conditions(1))] == [TINY.max_steps]


def test_loss_scores_codes_before_end_and_only_end_after():
    logits = torch.zeros(1, 3, CB.num_codes + 1)
    targets = torch.zeros(1, 3, CB.num_codes + 1)
    targets[0, 2, -1] = 1.0
    step_mask, end_mask = torch.tensor([[1.0, 1.0, 0.0]]), torch.tensor([[0.0, 0.0, 1.0]])
    total, parts = generator_loss(logits, targets, step_mask, end_mask)
    assert parts["codes"] == pytest.approx(np.log(2), abs=1e-6)
    assert parts["end"] == pytest.approx(np.log(2), abs=1e-6)
    logits[0, 2, :-1] = 100.0             # codes at the End position are not scored
    assert generator_loss(logits, targets, step_mask, end_mask)[1]["codes"] == pytest.approx(np.log(2), abs=1e-6)


def test_batches_mirror_corrupt_and_mask(tiny_dataset, cached_minilm):
    split = load_split(tiny_dataset, "train")
    conds = Conditions([split], cached_minilm, log=lambda _: None)
    model = Generator(TINY)
    rng = np.random.default_rng(0)
    cfg = TrainConfig(batch_size=8, corrupt_max=0.5)
    (text, kw, present, steps_in), targets, step_mask, end_mask, log_steps = make_batch(
        split, conds, rng, cfg, model)
    assert log_steps.shape == (8,) and (log_steps >= 0).all()
    assert targets.shape[:2] == step_mask.shape and steps_in.shape[1] + 1 == targets.shape[1]
    # corruption touches inputs only: targets stay the clip's own (valid) codes
    assert (targets[..., :-1].sum(-1)[step_mask.bool()] == CB.num_categories).all()
    assert (steps_in[..., :-1] != targets[:, :-1, :-1]).any()
    assert (end_mask.sum(1) <= 1).all() and end_mask.sum() > 0
    assert 0 < present.float().mean() < 1


def test_training_reduces_loss_and_checkpoints_round_trip(tiny_dataset, cached_minilm, tmp_path):
    # uniform clips, no composites or dropped conditions: a 40-step run on a tiny set shows learning plainly
    cfg = TrainConfig(steps=40, batch_size=8, val_every=20, log_every=20, warmup_steps=5, lr=2e-3,
                      threads=1, compose_prob=0.0, cond_drop=0.0, balance=0.0)
    encoder = cached_minilm
    torch.manual_seed(cfg.seed)                      # the initial weights the trainer starts from
    untrained = Generator(TINY)
    val = load_split(tiny_dataset, "val")
    val = val if len(val) else load_split(tiny_dataset, "train")
    before = evaluate(untrained, val, Conditions([val], encoder, log=lambda _: None))["loss"]
    summary = train_generator(tiny_dataset, tmp_path / "gen", cfg, TINY, progress=False,
                              echo=lambda _: None, encoder=encoder)
    log = (tmp_path / "gen" / "train.log").read_text().splitlines()
    losses = [float(line.split(" loss ")[1].split()[0]) for line in log if " val step " in line]
    assert len(losses) == 2 and summary["best"]["loss"] < 0.8 * before
    assert summary["best"]["cell_accuracy"] > 0.3
    model = load_generator(tmp_path / "gen" / "best")
    cond = conditions(1)
    save_checkpoint(tmp_path / "copy", model, {"config": model.config_dict()})
    again = load_generator(tmp_path / "copy")
    assert np.array_equal(model.generate(*cond, num_steps=5)[0], again.generate(*cond, num_steps=5)[0])
    # package-default with only a generator writes only the generator, in float16
    from como_core.models.checkpoint import read_checkpoint
    from como_core.training.package import package_default

    report = package_default(None, tmp_path / "gen" / "best", tmp_path / "pkg")
    assert sorted(p.name for p in (tmp_path / "pkg").iterdir()) == ["generator.json", "generator.safetensors"]
    assert report["half_precision_error_mm"] is None
    meta, tensors = read_checkpoint(tmp_path / "pkg" / "generator")
    assert meta["dtype"] == "float16" and tensors["model.head.weight"].dtype == torch.float16


def test_length_head_fit_learns_clip_lengths_from_texts(tiny_dataset, cached_minilm):
    from como_core.training.train_generator import fit_length_head, length_pairs

    split = load_split(tiny_dataset, "train")
    conds = Conditions([split], cached_minilm, log=lambda _: None)
    model = Generator(GeneratorConfig(width=32, layers=1, heads=2, max_steps=50, length_hidden=16))
    x, y = length_pairs(split, conds, 50)
    before = float(((model.length_head(x)[:, 0] - y) ** 2).mean())
    after = fit_length_head(model, split, conds, iters=200)
    assert after < 0.5 * before
    assert len(x) == 2 * sum(len(c["texts"]) for c in split.clips)
