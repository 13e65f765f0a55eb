"""How close to the source's heading can any decoder come from the codes alone?

    .venv/bin/python benchmarks/bench_heading_bound.py [--json OUT]

The turn code says only "turns left" (35-150 degrees/s) or "turns left fast" (> 150); the heading
error of a decoder that reads it is bounded by how well the step's rate can be guessed from the
grid. This script guesses every step's turn rate from more and more of the grid, with tables
measured on the training split (mirrored: left and right pooled), and reports the heading error
each guess leaves on every set of bench_rigs.py (mean over frames of the angle between the
guessed and the true facing turns since frame 0, as bench_rigs.py scores a decoder):

- ``level``: the turn level's mean rate (what turning.py holds a decoded step to);
- ``level+run``: the mean rate of steps with that level in a run of that many steps of it;
- ``level+run+trajectory``: and with the same forward, sideways and vertical speed levels;
- ``oracle level`` / ``oracle level+run``: the same tables measured on the set itself (not a
  decoder: it has seen the answers);
- ``best level``: the two rates ("turns", "turns fast") searched on a grid for the lowest
  heading error on the set itself: the floor of every decoder that turns each step at a rate
  its turn level alone decides.

A table cell with fewer than 20 training steps falls back to the coarser table.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from benchmarks.bench_rigs import _turn_error, foreign_sets, turn_category  # noqa: E402
from como_core.codebook import TRAJECTORY_CODEBOOK  # noqa: E402
from como_core.posecodes import STEP, encode, measure  # noqa: E402
from como_core.training.dataset import default_data_dir, load_split  # noqa: E402

MIN_STEPS = 20
RUN_BUCKETS = (1, 2, 3, 5, 8)          # run lengths 1, 2, 3-4, 5-7, 8+


def _runs(levels: np.ndarray) -> np.ndarray:
    """(S,) the length of the run of equal levels each step lies in, bucketed."""
    edges = np.flatnonzero(np.diff(levels)) + 1
    starts = np.concatenate([[0], edges])
    lengths = np.diff(np.concatenate([starts, [len(levels)]]))
    per_step = np.repeat(lengths, lengths)
    return np.searchsorted(RUN_BUCKETS, per_step, side="right") - 1


def step_keys(grid: np.ndarray) -> dict[str, list[tuple]]:
    """Estimator name -> one table key per step (the turn level made left-handed: mirrored)."""
    cat = turn_category(TRAJECTORY_CODEBOOK)
    turn = grid[:, cat.id]
    centre = cat.type.ignored[0]
    side = np.sign(turn - centre)                            # -1 right, 0 straight, +1 left
    level = np.abs(turn - centre)
    run = _runs(turn)
    others = [c.id for c in TRAJECTORY_CODEBOOK.categories if c.type.measure == "velocity"]
    traj = [tuple(row) for row in grid[:, others]]
    return {"level": [(int(a),) for a in level],
            "level+run": [(int(a), int(r)) for a, r in zip(level, run)],
            "level+run+trajectory": [(int(a), int(r)) + t for a, r, t in zip(level, run, traj)],
            "_side": list(side)}


def tables(clips: list[np.ndarray]) -> dict[str, dict[tuple, tuple[float, int]]]:
    """Estimator -> key -> (mean left-handed rate, steps) over the clips' steps."""
    cat = turn_category(TRAJECTORY_CODEBOOK)
    sums: dict[str, dict] = defaultdict(lambda: defaultdict(lambda: [0.0, 0]))
    for joints in clips:
        grid = encode(joints, TRAJECTORY_CODEBOOK)
        rate = measure(joints, TRAJECTORY_CODEBOOK)[:, cat.id]
        keys = step_keys(grid)
        for name, ks in keys.items():
            if name == "_side":
                continue
            for k, r, s in zip(ks, rate, keys["_side"]):
                cell = sums[name][k]
                cell[0] += r * s if s else 0.0
                cell[1] += 1
    return {name: {k: (v[0] / v[1], v[1]) for k, v in t.items()} for name, t in sums.items()}


def guess(grid: np.ndarray, table: dict, coarser: list[dict], name: str) -> np.ndarray:
    """(S,) guessed rates (degrees/s), falling back to coarser tables for thin cells."""
    keys = step_keys(grid)
    out = np.zeros(len(grid))
    for i, (k, s) in enumerate(zip(keys[name], keys["_side"])):
        value, n = table.get(k, (0.0, 0))
        for fallback, fname in coarser:
            if n >= MIN_STEPS:
                break
            value, n = fallback.get(keys[fname][i], (0.0, 0))
        out[i] = value * s
    return out


def heading_error(clips: list[np.ndarray], rates_of, grids: list[np.ndarray] | None = None) -> float:
    err, frames = 0.0, 0
    for n, joints in enumerate(clips):
        grid = encode(joints, TRAJECTORY_CODEBOOK) if grids is None else grids[n]
        src = joints[:STEP * len(grid)]
        per_frame = np.radians(np.repeat(rates_of(grid), STEP)) / 20.0
        heading = np.concatenate([[0.0], np.cumsum(per_frame[:len(src) - 1])])
        err += float(_turn_error(src, heading)[0].sum())
        frames += len(src)
    return err / frames


def best_level(clips: list[np.ndarray]) -> tuple[float, float, float]:
    """(error, turn rate, fast rate): the per-level rates with the lowest heading error."""
    cat = turn_category(TRAJECTORY_CODEBOOK)
    grids = [encode(j, TRAJECTORY_CODEBOOK) for j in clips]
    centre = cat.type.ignored[0]
    best = (np.inf, 0.0, 0.0)
    for slow in np.arange(35.0, 151.0, 5.0):
        for fast in np.arange(150.0, 451.0, 10.0):
            table = np.array([0.0, slow, fast])

            def rates(g, table=table):
                t = g[:, cat.id] - centre
                return np.sign(t) * table[np.abs(t)]
            e = heading_error(clips, rates, grids)
            if e < best[0]:
                best = (e, float(slow), float(fast))
    return best


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--data", help="dataset cache (default ~/.cache/como/dataset)")
    p.add_argument("--json", help="write the results here")
    args = p.parse_args(argv)
    data_dir = Path(args.data) if args.data else default_data_dir()
    train = load_split(data_dir, "train")
    learned = tables([train.clip_joints(i) for i in range(len(train))])
    sets = foreign_sets(data_dir)
    names = ("level", "level+run", "level+run+trajectory")
    results: dict = {}
    print(f"{'set':<22} " + " ".join(f"{n:>21}" for n in names)
          + f" {'oracle level':>13} {'oracle level+run':>17} {'best level':>11} (rates)")
    for set_name, clips in sets.items():
        row = {}
        for i, name in enumerate(names):
            coarser = [(learned[n], n) for n in names[:i][::-1]]
            row[name] = heading_error(clips, lambda g, name=name, coarser=coarser:
                                      guess(g, learned[name], coarser, name))
        own = tables(clips)
        for name in names[:2]:
            row[f"oracle {name}"] = heading_error(clips, lambda g, name=name, own=own: guess(g, own[name], [], name))
        row["best level"], slow, fast = best_level(clips) if len(clips) < 50 else (np.nan, 0.0, 0.0)
        row["best level rates"] = [slow, fast]
        results[set_name] = row
        print(f"{set_name:<22} " + " ".join(f"{row[n]:21.1f}" for n in names)
              + f" {row['oracle level']:13.1f} {row['oracle level+run']:17.1f} {row['best level']:11.1f}"
              f" ({slow:.0f}, {fast:.0f})", flush=True)
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
