"""Pose completion: edited cells stay, only companions change, valid codes, the expected row."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from como_core.codebook import PAPER_CODEBOOK as CB
from como_core.editing.grid import posebank as C
from como_core.editing.grid.ops import apply_plan
from como_core.editing.interpret.interpreter import interpret
from como_core.editing.plan import EditPlan, Operation
from como_core.paths import SAMPLES

K = CB.num_categories


def cid(type_name: str, name: str) -> int:
    return next(c.id for c in CB.categories if c.type.name == type_name and c.name == name)


def random_grid(steps: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return (rng.random((steps, K)) * CB.sizes).astype(np.int64)


@pytest.fixture(scope="module")
def bank() -> C.PoseBank:
    """A small bank of random poses (the real one comes from the dataset, see test_default_bank)."""
    return C.build_bank(random_grid(400, 7), CB, source="test")


@st.composite
def edits(draw):
    """A grid and an edited mask: a few categories over a window, set to random levels."""
    g = random_grid(draw(st.integers(1, 12)), draw(st.integers(0, 2**32 - 1)))
    s = draw(st.integers(0, len(g) - 1))
    e = draw(st.integers(s + 1, len(g)))
    cats = draw(st.lists(st.integers(0, K - 1), min_size=1, max_size=6, unique=True))
    mask = np.zeros(g.shape, bool)
    mask[s:e, cats] = True
    g[mask] = random_grid(len(g), draw(st.integers(0, 99)))[mask]
    return g, mask


@settings(max_examples=60, deadline=None)
@given(edits())
def test_completion_keeps_edits_touches_only_companions_and_gives_valid_codes(bank, case):
    grid, mask = case
    before = grid.copy()
    out = C.complete_steps(grid, mask, bank, CB)
    assert np.array_equal(grid, before), "complete_steps changed its input"
    assert ((out >= 0) & (out < CB.sizes)).all()
    assert np.array_equal(out[mask], grid[mask]), "an edited cell changed"
    changed = out != grid
    assert not (changed & ~C.companion_mask(mask, CB)).any(), "a non-companion cell changed"
    assert not changed[~mask.any(1)].any(), "a step without edits changed"
    assert np.array_equal(C.complete_steps(grid, mask, bank, CB), out)      # deterministic


def test_companions_share_a_body_part_with_the_edit():
    mask = np.zeros((2, K), bool)
    mask[0, cid("angle", "L-knee")] = True
    comp = C.companion_mask(mask, CB)
    assert not comp[1].any() and not comp[0, cid("angle", "L-knee")]
    assert set(np.flatnonzero(comp[0])) == set(CB.categories_for_part("left leg")) - {
        cid("angle", "L-knee")}
    assert not comp[0, cid("angle", "R-elbow")]


def test_picks_the_row_that_agrees_with_the_edit_and_is_closest_to_the_rest():
    knee, hip = cid("angle", "L-knee"), cid("orientation", "L-hip vs L-knee")
    elbow = cid("angle", "R-elbow")                     # right arm: not a companion of the knee
    step = np.zeros(K, np.int64)
    rows = np.repeat(step[None], 4, axis=0)
    rows[0, knee] = 1                                   # disagrees with the edit
    rows[1, [knee, hip]] = [3, 2]                       # agrees; hip differs from the step
    rows[2, [knee, hip, elbow]] = [3, 1, 1]             # agrees; hip and elbow differ: farther
    rows[3, [knee, hip]] = [3, 2]
    rows[3, cid("ground", "L-knee")] = 1                # agrees, one cell farther than row 1
    bank = C.PoseBank(rows.astype(np.int8), np.ones(4, np.int64),
                      tuple(c.meaning for c in CB.categories), CB.sizes.copy())
    grid = step[None].copy()
    grid[0, knee] = 3
    mask = np.zeros((1, K), bool)
    mask[0, knee] = True
    assert C.nearest_row(bank, grid[0], mask[0]) == 1
    out = C.complete_steps(grid, mask, bank, CB)
    assert out[0, knee] == 3 and out[0, hip] == 2       # the companion comes from row 1
    assert (np.delete(out[0], [knee, hip]) == 0).all()


def test_without_a_full_match_the_row_with_most_edited_cells_wins():
    a, b = cid("angle", "L-knee"), cid("angle", "R-knee")
    rows = np.zeros((3, K), np.int64)
    rows[0, a] = 5                                      # one of the two edited cells
    rows[1, [a, b]] = [5, 1]
    rows[1, cid("ground", "R-foot")] = 1                # the same, one cell farther
    rows[2] = 0
    rows[2, cid("ground", "L-foot")] = 1                # none, but closest to the rest
    bank = C.PoseBank(rows.astype(np.int8), np.ones(3, np.int64),
                      tuple(c.meaning for c in CB.categories), CB.sizes.copy())
    step = np.zeros(K, np.int64)
    step[[a, b]] = [5, 6]                               # no row has both
    fixed = np.zeros(K, bool)
    fixed[[a, b]] = True
    assert C.nearest_row(bank, step, fixed) == 0        # 1 agreement, closest among those


def test_smoothing_keeps_consecutive_steps_alike():
    knee, hip = cid("angle", "L-knee"), cid("orientation", "L-hip vs L-knee")
    ground = cid("ground", "L-knee")
    rows = np.zeros((2, K), np.int64)
    rows[:, knee] = 3
    rows[0, hip], rows[1, ground] = 2, 1                # equally far from an all-zero step
    bank = C.PoseBank(rows.astype(np.int8), np.ones(2, np.int64),
                      tuple(c.meaning for c in CB.categories), CB.sizes.copy())
    step = np.zeros(K, np.int64)
    step[knee] = 3
    fixed = np.zeros(K, bool)
    fixed[knee] = True
    comp = C.companion_mask(fixed[None], CB)[0]
    assert C.nearest_row(bank, step, fixed) == 0        # a tie: the first row
    previous = step.copy()
    previous[ground] = 1
    assert C.nearest_row(bank, step, fixed, previous, comp) == 1
    assert C.nearest_row(bank, step, fixed, previous, comp, smooth=0) == 0


def test_bank_round_trip_and_build_order(tmp_path):
    levels = random_grid(5, 1)
    levels = np.concatenate([levels, levels[[2, 2, 4]]])          # row 2 three times, 4 twice
    bank = C.build_bank(levels, CB, source="five rows")
    assert len(bank.rows) == 5 and list(bank.counts[:2]) == [3, 2]
    assert np.array_equal(bank.rows[0], levels[2]) and np.array_equal(bank.rows[1], levels[4])
    C.save_bank(bank, tmp_path / "b.npz")
    again = C.read_bank(tmp_path / "b.npz")
    assert np.array_equal(again.rows, bank.rows) and again.source == "five rows"
    assert again.fits(CB) and np.array_equal(again.bits, bank.bits)


def test_default_bank_is_small_and_fits_the_paper_codebook():
    assert C.BANK_PATH.is_file() and C.BANK_PATH.stat().st_size < 2_000_000
    bank = C.bank_for(CB)
    assert bank is not None and bank.rows.dtype == np.int8 and len(bank.rows) > 10_000
    assert ((bank.rows >= 0) & (bank.rows < CB.sizes)).all()
    assert len(np.unique(bank.rows, axis=0)) == len(bank.rows)
    assert "CC BY-NC" in bank.source


def test_interpreter_appends_completion_and_opt_out_leaves_it_out():
    grid = C.bank_for(CB).rows[:12].astype(np.int64)
    plan = interpret("keep both knees deeply bent", grid)
    raw = interpret("keep both knees deeply bent", grid, complete=False)
    assert [op.name for op in plan.operations] == [op.name for op in raw.operations] + [
        "complete_pose"]
    assert any(line.startswith("complete the pose") for line in plan.summary)
    edited, asked = apply_plan(grid, plan), apply_plan(grid, raw)
    knees = [cid("angle", "L-knee"), cid("angle", "R-knee")]
    assert np.array_equal(edited[:, knees], asked[:, knees])
    changed = edited != asked
    assert changed.any() and not changed[:, CB.categories_for_part("right arm")].any()


def test_completion_comes_before_length_changes():
    grid = C.bank_for(CB).rows[:20].astype(np.int64)
    plan = interpret("walk energetically", grid)
    names = [op.name for op in plan.operations]
    assert "complete_pose" in names and names[-1] == "time_stretch"
    assert names.index("complete_pose") < names.index("time_stretch")


def test_complete_pose_operation_checks_its_cells():
    grid = C.bank_for(CB).rows[:4].astype(np.int64)
    plan = EditPlan("x", (0, 4), (Operation("complete_pose", {"cells": [[9, 0]]}),))
    with pytest.raises(ValueError, match="outside"):
        apply_plan(grid, plan)
    with pytest.raises(ValueError, match="pairs"):
        apply_plan(grid, EditPlan("x", (0, 4), (Operation("complete_pose", {"cells": [1, 2]}),)))
    assert np.array_equal(
        apply_plan(grid, EditPlan("x", (0, 4), (Operation("complete_pose", {"cells": []}),))),
        grid)


def test_cli_dry_run_shows_the_completion_and_no_complete_leaves_it_out(capsys):
    from app.cli import main

    walk = str(SAMPLES / "deepmimic_walk.txt")
    assert main(["edit", walk, "keep both knees deeply bent", "--dry-run"]) == 0
    assert "complete the pose" in capsys.readouterr().out
    assert main(["edit", walk, "keep both knees deeply bent", "--dry-run", "--no-complete"]) == 0
    assert "complete the pose" not in capsys.readouterr().out
