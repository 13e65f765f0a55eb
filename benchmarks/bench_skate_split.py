"""Where the edit benchmark's skate ratio comes from: the judge (benchmarks/edits/physics.py)
pools the foot speed at every contact frame of the source, mapped onto the edit; this script
splits those frames, per kind, by what moves the foot there:

- ``lifted``: the edit's foot is more than 2 cm above the source's (the instruction lifts it:
  a knee raised, a hop, a kick moved to the other leg);
- ``placed``: the plan's goals move that foot there (footing.released_feet: feet apart or
  together, their travel and their stance), on the floor;
- ``retimed``: the rest of a case whose clock the edit changed (a faster window plays the same
  slide in less time, and the judge's 3-frame smoothing reaches into the swings);
- ``planted``: everything else, where the foot should stand as the source's did.

Each class gives its frames, its ratio and its excess (edit minus source speed, summed, m/s ·
frames: what it adds to the judge's numerator); ``own`` is the mean speed on the edit's own
contacts over the source's on its own.

    .venv/bin/python benchmarks/bench_skate_split.py --split dev2 [--kind K ...] [--cases]

``--retimed``: the retimed cases alone, judged with the warp and with the editor's exact frame
map (retime.py's clock) instead. Dev splits only: this reads no test case.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from benchmarks.edits import physics as judge  # noqa: E402
from benchmarks.edits.cases import load_clip  # noqa: E402
from benchmarks.edits.checks import Pair  # noqa: E402
from benchmarks.edits.harness import REFINED, BenchConfig, Editor, _selection, select_cases  # noqa: E402
from como_core.editing.grid.ops import apply_plan  # noqa: E402
from como_core.editing.motion.footing import released_feet  # noqa: E402
from como_core.editing.motion.physics import floor_heights, foot_joints  # noqa: E402
from como_core.editing.motion.retime import common_ends  # noqa: E402
from como_core.posecodes import STEP, encode  # noqa: E402

PLANTED_CM = 2.0      # the edit's foot within this of the source's height: still planted


CLASSES = ("planted", "lifted", "placed", "retimed")


def split_case(source: np.ndarray, edit: np.ndarray, placed: np.ndarray | None = None,
               retimed: bool = False) -> np.ndarray:
    """(4, 3) per class (CLASSES) over one case: judged frames, source and edit speed summed
    there; ``placed`` (T', F) bool over the edit's frames in physics.foot_joints' order (the
    foot joints a goal moves, footing.released_feet)."""
    pair = Pair(source, edit)
    on = judge.contacts(source)
    if 0 < len(source) - len(edit) < 4:        # the clip's last partial step, as the judge drops it
        on[len(edit):] = False
    t, k = np.nonzero(on)
    at = pair.frame_map[t]
    rise = (edit[:, judge.FOOT_JOINTS, 1][at, k] - source[:, judge.FOOT_JOINTS, 1][t, k]) * 100
    s, e = judge.foot_speed(source)[t, k], judge.foot_speed(edit)[at, k]
    order = [list(foot_joints()).index(j) for j in judge.FOOT_JOINTS]       # judge's → lock's order
    moved = np.zeros(len(t), bool) if placed is None else np.asarray(placed)[:, order][at, k]
    cls = np.where(rise >= PLANTED_CM, 1, np.where(moved, 2, 3 if retimed else 0))
    return np.array([[(cls == c).sum(), s[cls == c].sum(), e[cls == c].sum()] for c in range(len(CLASSES))])


def own_contacts(source: np.ndarray, edit: np.ndarray) -> tuple[float, float]:
    """Mean foot speed on each motion's own contacts (the judge's rule): source, edit."""
    own_s, own_e = judge.foot_speed(source)[judge.contacts(source)], judge.foot_speed(edit)[judge.contacts(edit)]
    return float(own_s.mean()) if len(own_s) else 0.0, float(own_e.mean()) if len(own_e) else 0.0


def exact_map(num_frames: int, source_grid: np.ndarray, edited_grid: np.ndarray) -> np.ndarray:
    """(T,) the edit frame that plays each source frame on the retimed clock (retime._play's
    sampling inverted), clipped to the edit."""
    p, q = common_ends(source_grid, edited_grid)
    n, m = len(source_grid) - q - p, len(edited_grid) - q - p
    t, a = np.arange(num_frames), STEP * p
    inside = a + np.round((t - a + 0.5) * m / max(n, 1) - 0.5) if n else np.full(num_frames, a)
    out = np.where(t < a, t, np.where(t < a + STEP * n, inside, t - STEP * (n - m)))
    return np.clip(out, 0, STEP * len(edited_grid) - 1).astype(int)


def retimed_sums(source: np.ndarray, edit: np.ndarray, fmap: np.ndarray) -> np.ndarray:
    """(3,) the source's speed at its contacts, the edit's at the warp's frames, at ``fmap``'s."""
    t, k = np.nonzero(judge.contacts(source))
    fmap = np.minimum(fmap, len(edit) - 1)
    e = judge.foot_speed(edit)
    return np.array([judge.foot_speed(source)[t, k].sum(), e[Pair(source, edit).frame_map[t], k].sum(),
                     e[fmap[t], k].sum()])


def ratios(v: np.ndarray, own: tuple[float, float], n: int) -> str:
    """One line: the judge's ratio, each class's frames, ratio and excess, the own-contact ratio."""
    total = v.sum(axis=0)
    parts = [f"{name} {f:5.0f} fr {b / a if a else 0:5.2f}x {b - a:+6.1f}" for name, (f, a, b) in zip(CLASSES, v)]
    tail = f" | own {own[1] / max(own[0], 1e-9):4.2f} ({n})"
    return f"judge {total[2] / total[1]:5.2f} | " + " | ".join(parts) + tail


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--split", choices=("dev", "dev2", "dev3"), required=True)
    ap.add_argument("--kind", action="append", default=[])
    ap.add_argument("--cases", action="store_true", help="a line per case too")
    ap.add_argument("--retimed", action="store_true", help="retimed cases: the warp against the exact map")
    args = ap.parse_args(argv)
    torch.set_num_threads(1)
    cfg = BenchConfig(split=args.split, kinds=tuple(args.kind))
    editor = Editor(cfg)
    per_kind: dict[str, list] = {}
    retimed = np.zeros(3)
    for case in select_cases(cfg):
        if case["expect"] == "refuse":
            continue
        source = load_clip(case["clip"])
        grid = encode(source, codebook=editor.codebook)
        try:
            result = editor.edit(case["instruction"], source, grid, _selection(case, len(grid)))
        except Exception:                        # refused (or the editor failed): no motion to judge
            continue
        edit = result[REFINED][0]
        edited = apply_plan(grid, result["plan"], editor.codebook)
        if args.retimed:
            if len(edited) != len(grid):
                v = retimed_sums(source, edit, exact_map(len(source), grid, edited))
                retimed += v
                if args.cases:
                    print(f"{case['id']:26s} warp {v[1] / v[0]:5.2f}  exact {v[2] / v[0]:5.2f}", flush=True)
            continue
        moving, placed, _ = released_feet(result["plan"].goals, len(edit), codebook=editor.codebook,
                                          floor=floor_heights(source))
        v = split_case(source, edit, moving | placed, len(edited) != len(grid))
        own = own_contacts(source, edit)
        per_kind.setdefault(case["kind"], []).append((v, own))
        if args.cases and v[:, 0].sum():
            print(f"{case['id']:26s} {ratios(v, own, 1)}  {case['instruction'][:48]!r}", flush=True)
    if args.retimed:
        print(f"retimed cases: warp {retimed[1] / retimed[0]:.2f}  exact map {retimed[2] / retimed[0]:.2f}")
        return 0
    total = []
    for kind, rows in per_kind.items():
        rows = [r for r in rows if r[0][:, 0].sum()]
        if rows:
            print(f"{kind:13s} {ratios(*_pooled(rows), len(rows))}")
            total += rows
    v, own = _pooled(total)
    print(f"{'all':13s} {ratios(v, own, len(total))}")
    planted = v[0]
    print(f"planted frames alone: {planted[2] / planted[1]:.3f}x; with the retimed ones: "
          f"{(planted[2] + v[3, 2]) / (planted[1] + v[3, 1]):.3f}x")
    return 0


def _pooled(rows: list) -> tuple[np.ndarray, tuple[float, float]]:
    """The class sums added over cases; the own-contact means averaged, weighted by judged frames."""
    v = np.sum([r[0] for r in rows], axis=0)
    w = np.array([r[0][:, 0].sum() for r in rows], float)
    own = np.array([r[1] for r in rows])
    return v, tuple((own * w[:, None]).sum(axis=0) / w.sum())


if __name__ == "__main__":
    sys.exit(main())
