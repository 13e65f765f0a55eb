"""Edit operations on code grids: properties (valid codes, inverses, purity) and their errors."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from como_core.codebook import PAPER_CODEBOOK as CB
from como_core.editing.grid import ops
from como_core.editing.plan import EditPlan, Operation

K = CB.num_categories


def random_grid(steps: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return (rng.random((steps, K)) * CB.sizes).astype(np.int64)


grids = st.builds(random_grid, st.integers(1, 24), st.integers(0, 2**32 - 1))
categories = st.lists(st.integers(0, K - 1), min_size=1, max_size=8, unique=True)


@st.composite
def grid_and_window(draw):
    g = draw(grids)
    start = draw(st.integers(0, len(g) - 1))
    end = draw(st.integers(start + 1, len(g)))
    return g, start, end


def assert_valid(g):
    assert g.ndim == 2 and g.shape[1] == K and len(g) >= 1
    assert ((g >= 0) & (g < CB.sizes)).all()


# -- one random operation, for the properties that hold for all of them -------------------------

@st.composite
def operations(draw, g):
    L = len(g)
    start = draw(st.integers(0, L - 1))
    end = draw(st.integers(start + 1, L))
    name = draw(st.sampled_from(sorted(ops.OPERATIONS)))
    if name == "set_codes":
        c = draw(st.integers(0, K - 1))
        n = draw(st.integers(1, L - start))
        args = {"category": c, "start": start,
                "levels": draw(st.lists(st.integers(0, int(CB.sizes[c]) - 1), min_size=n,
                                        max_size=n))}
    elif name == "shift_levels":
        args = {"categories": draw(categories), "start": start, "end": end,
                "delta": draw(st.integers(-20, 20))}
    elif name == "scale_range":
        args = {"categories": draw(categories), "start": start, "end": end,
                "factor": draw(st.floats(0, 3))}
    elif name == "time_stretch":
        args = {"start": start, "end": end, "factor": draw(st.floats(0.2, 4))}
    elif name == "insert_steps":
        args = {"start": draw(st.integers(0, L)),
                "steps": draw(st.one_of(st.integers(1, 5),
                                        st.builds(random_grid, st.integers(1, 5),
                                                  st.integers(0, 99)).map(np.ndarray.tolist)))}
    elif name == "delete_steps":
        if L == 1:
            return Operation("mirror_window", {"start": 0, "end": 1})
        end = min(end, start + L - 1) if start == 0 else end
        args = {"start": start, "end": max(end, start + 1)}
    elif name == "paste_steps":
        n = draw(st.integers(1, L - start))
        args = {"start": start, "steps": random_grid(n, draw(st.integers(0, 99))).tolist(),
                "categories": draw(st.one_of(st.none(), categories))}
    else:
        args = {"start": start, "end": end}
    return Operation(name, args)


@settings(max_examples=200, deadline=None)
@given(st.data())
def test_every_operation_gives_valid_codes_and_never_mutates(data):
    g = data.draw(grids)
    before = g.copy()
    plan = EditPlan("random", (0, len(g)),
                    tuple(data.draw(operations(g)) for _ in range(data.draw(st.integers(1, 4)))))
    try:
        out = ops.apply_plan(g, plan)
    except ValueError:      # a later operation's window may no longer fit after a delete/stretch
        assert np.array_equal(g, before)
        return
    assert_valid(out)
    assert np.array_equal(g, before), "apply_plan changed its input"
    assert out is not g


@settings(max_examples=100, deadline=None)
@given(grid_and_window(), categories, st.integers(-30, 30))
def test_shift_clamps_to_each_categorys_range(gw, cats, delta):
    g, s, e = gw
    out = ops.shift_levels(g, cats, s, e, delta)
    assert_valid(out)
    expect = np.clip(g[s:e][:, cats] + delta, 0, CB.sizes[cats] - 1)
    assert np.array_equal(out[s:e][:, cats], expect)
    rest = np.ones_like(g, dtype=bool)
    rest[s:e, cats] = False
    assert np.array_equal(out[rest], g[rest])


@settings(max_examples=100, deadline=None)
@given(grid_and_window())
def test_mirror_twice_is_the_identity(gw):
    g, s, e = gw
    once = ops.mirror_window(g, s, e)
    assert_valid(once)
    assert np.array_equal(ops.mirror_window(once, s, e), g)


@settings(max_examples=100, deadline=None)
@given(grids, st.data())
def test_insert_then_delete_is_the_identity(g, data):
    at = data.draw(st.integers(0, len(g)))
    block = data.draw(st.one_of(st.integers(1, 6), st.builds(random_grid, st.integers(1, 6),
                                                             st.integers(0, 999))))
    n = block if isinstance(block, int) else len(block)
    grown = ops.insert_steps(g, at, block)
    assert len(grown) == len(g) + n
    assert_valid(grown)
    assert np.array_equal(ops.delete_steps(grown, at, at + n), g)


@settings(max_examples=150, deadline=None)
@given(grid_and_window(), st.floats(1.0, 5.0))
def test_stretch_by_f_then_one_over_f_restores_the_grid(gw, f):
    g, s, e = gw
    slow = ops.time_stretch(g, s, e, f)
    m = ops.stretched_length(e - s, f)
    assert len(slow) == len(g) - (e - s) + m
    assert np.array_equal(slow[:s], g[:s]) and np.array_equal(slow[s + m:], g[e:])
    assert np.array_equal(ops.time_stretch(slow, s, s + m, 1 / f), g)


@settings(max_examples=100, deadline=None)
@given(grids, st.data())
def test_speeding_up_then_slowing_down_restores_the_length(g, data):
    k = data.draw(st.integers(1, 4))
    n = data.draw(st.integers(1, max(1, len(g) // k))) * k
    if n > len(g):
        return
    s = data.draw(st.integers(0, len(g) - n))
    fast = ops.time_stretch(g, s, s + n, 1 / k)
    assert len(fast) == len(g) - n + n // k
    assert len(ops.time_stretch(fast, s, s + n // k, k)) == len(g)


@settings(max_examples=100, deadline=None)
@given(grid_and_window(), st.floats(0, 3))
def test_scale_range_keeps_codes_valid_and_one_keeps_them(gw, f):
    g, s, e = gw
    cats = list(range(K))
    assert_valid(ops.scale_range(g, cats, s, e, f))
    assert np.array_equal(ops.scale_range(g, cats, s, e, 1.0), g)


@settings(max_examples=100, deadline=None)
@given(grid_and_window(), grids)
def test_copy_then_paste_round_trips(gw, other):
    g, s, e = gw
    clip = ops.copy_steps(g, s, e)
    assert np.array_equal(ops.paste_steps(g, s, clip), g)
    if len(other) >= e - s:
        pasted = ops.paste_steps(other, 0, clip)
        assert np.array_equal(pasted[:e - s], clip) and np.array_equal(pasted[e - s:], other[e - s:])


def test_set_codes_writes_one_category_over_its_levels():
    g = random_grid(10, 1)
    out = ops.set_codes(g, 0, 3, [8, 8, 9])
    assert out[3:6, 0].tolist() == [8, 8, 9]
    assert np.array_equal(np.delete(out, 0, axis=1), np.delete(g, 0, axis=1))
    assert np.array_equal(np.r_[out[:3, 0], out[6:, 0]], np.r_[g[:3, 0], g[6:, 0]])


def test_time_stretch_changes_the_length_and_shifts_the_rest():
    g = np.repeat(np.arange(6)[:, None], K, axis=1) % 2     # steps alternate 0/1 per row
    g[:, 0] = np.arange(6)                                    # L-knee: 0..5 marks the steps
    out = ops.time_stretch(g, 1, 3, 2.0)
    assert out[:, 0].tolist() == [0, 1, 1, 2, 2, 3, 4, 5]
    out = ops.time_stretch(g, 0, 4, 0.5)
    assert out[:, 0].tolist() == [1, 3, 4, 5]          # the middle of each pair of steps


def test_mirror_swaps_left_and_right_through_the_codebook():
    g = np.zeros((2, K), dtype=np.int64)
    l_knee, r_knee = CB.categories[0], CB.categories[1]
    g[:, l_knee.id] = 5
    relx = next(c for c in CB.categories if c.type.name == "relpos_x" and c.name == "L-hand vs L-shoulder")
    g[:, relx.id] = 2                                          # at the left of
    out = ops.mirror_window(g, 0, 2)
    assert out[0, r_knee.id] == 5 and out[0, l_knee.id] == 0
    mirror_x = CB.categories[int(CB.mirror_categories[relx.id])]
    assert mirror_x.name == "R-hand vs R-shoulder" and out[0, mirror_x.id] == 0   # at the right of


@pytest.mark.parametrize("call, message", [
    (lambda g: ops.set_codes(g, 0, 0, [18]), "levels 0..17"),
    (lambda g: ops.set_codes(g, 70, 0, [1]), "category 70 does not exist"),
    (lambda g: ops.set_codes(g, 0, 4, [1, 1]), "not inside"),
    (lambda g: ops.shift_levels(g, [0], 3, 3, 1), "not inside"),
    (lambda g: ops.shift_levels(g, [0], 0, 2, 0.5), "integers"),
    (lambda g: ops.time_stretch(g, 0, 2, 0), "> 0"),
    (lambda g: ops.time_stretch(g, 0, 2, float("nan")), "> 0"),
    (lambda g: ops.delete_steps(g, 0, 5), "every step"),
    (lambda g: ops.insert_steps(g, 6, 1), "cannot insert"),
    (lambda g: ops.paste_steps(g, 4, random_grid(2, 0)), "not inside"),
    (lambda g: ops.mirror_window(g, -1, 2), "not inside"),
    (lambda g: ops.apply_plan(g, EditPlan("x", (0, 1), (Operation("explode", {}),))),
     "unknown edit operation"),
    (lambda g: ops.apply_plan(g, EditPlan("x", (0, 1), (Operation("mirror_window", {"start": 0}),))),
     "bad arguments"),
    (lambda g: ops.apply_plan(g[:, :5], EditPlan("x", (0, 1), ())), "shape"),
])
def test_bad_arguments_raise_clear_errors(call, message):
    g = random_grid(5, 3)
    before = g.copy()
    with pytest.raises(ValueError, match=message):
        call(g)
    assert np.array_equal(g, before)
