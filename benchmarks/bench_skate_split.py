"""Where the edit benchmark's skate ratio comes from: the judge (benchmarks/edits/physics.py)
pools the foot speed at every contact frame of the source, mapped onto the edit; this script
splits those frames, per kind, into the ones where the edit keeps the foot planted (within 2 cm
of the source's height) and the ones the edit lifts, and also gives each motion's skate on its
own contacts (the judge's contact rule applied to the edit, against the source on its own).

    .venv/bin/python benchmarks/bench_skate_split.py --split dev2 [--kind K ...] [--cases]

Columns: ``judge`` the benchmark's ratio; ``planted`` the same over the planted frames only
(the frames the instruction lifts removed); ``own`` the mean speed on the edit's own contacts
over the source's on its own (a retimed edit's contacts are its own frames, not the source's
frames warped onto it). ``--retimed``: the retimed cases alone, judged with the warp and with
the editor's exact frame map (retime.py's clock) instead. Dev splits only: this reads no test case.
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
from como_core.editing.motion.retime import common_ends  # noqa: E402
from como_core.posecodes import STEP, encode  # noqa: E402

PLANTED_CM = 2.0      # the edit's foot within this of the source's height: still planted


def split_case(source: np.ndarray, edit: np.ndarray) -> np.ndarray:
    """(8,) sums over one case: judged frames, source and edit speed there, planted frames,
    source and edit speed there; the source's own contacts' speed sum and count, the edit's."""
    pair = Pair(source, edit)
    on = judge.contacts(source)
    if 0 < len(source) - len(edit) < 4:        # the clip's last partial step, as the judge drops it
        on[len(edit):] = False
    t, k = np.nonzero(on)
    rise = (edit[:, judge.FOOT_JOINTS, 1][pair.frame_map[t], k] - source[:, judge.FOOT_JOINTS, 1][t, k]) * 100
    s, e = judge.foot_speed(source)[t, k], judge.foot_speed(edit)[pair.frame_map[t], k]
    planted = rise < PLANTED_CM
    own_s, own_e = judge.foot_speed(source)[on], judge.foot_speed(edit)[judge.contacts(edit)]
    return np.array([len(t), s.sum(), e.sum(), planted.sum(), s[planted].sum(), e[planted].sum(),
                     own_s.sum() / max(len(own_s), 1), own_e.sum() / max(len(own_e), 1)])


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


def ratios(v: np.ndarray, n: int) -> str:
    return (f"judge {v[2] / v[1]:5.2f}  planted {v[5] / v[4]:5.2f} ({v[3] / v[0]:4.0%} of frames)  "
            f"own {v[7] / max(v[6], 1e-9):5.2f}  ({n} cases)")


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
    per_kind: dict[str, list[np.ndarray]] = {}
    retimed = np.zeros(3)
    for case in select_cases(cfg):
        if case["expect"] == "refuse":
            continue
        source = load_clip(case["clip"])
        grid = encode(source, codebook=editor.codebook)
        try:
            result = editor.edit(case["instruction"], source, grid, _selection(case, len(grid)))
        except ValueError:                       # refused: no motion to judge
            continue
        edit = result[REFINED][0]
        if args.retimed:
            edited = apply_plan(grid, result["plan"], editor.codebook)
            if len(edited) != len(grid):
                v = retimed_sums(source, edit, exact_map(len(source), grid, edited))
                retimed += v
                if args.cases:
                    print(f"{case['id']:26s} warp {v[1] / v[0]:5.2f}  exact {v[2] / v[0]:5.2f}", flush=True)
            continue
        v = split_case(source, edit)
        per_kind.setdefault(case["kind"], []).append(v)
        if args.cases and v[0]:
            print(f"{case['id']:26s} {ratios(v, 1)}  {case['instruction'][:48]!r}", flush=True)
    if args.retimed:
        print(f"retimed cases: warp {retimed[1] / retimed[0]:.2f}  exact map {retimed[2] / retimed[0]:.2f}")
        return 0
    total = []
    for kind, rows in per_kind.items():
        rows = [r for r in rows if r[0]]
        if rows:
            print(f"{kind:14s} {ratios(_pooled(rows), len(rows))}")
            total += rows
    print(f"{'all':14s} {ratios(_pooled(total), len(total))}")
    return 0


def _pooled(rows: list[np.ndarray]) -> np.ndarray:
    """The sums added over cases; the own-contact means averaged, weighted by judged frames."""
    a = np.sum(rows, axis=0)
    w = np.array([r[0] for r in rows])
    a[6:] = (np.array([r[6:] for r in rows]) * w[:, None]).sum(axis=0) / w.sum()
    return a


if __name__ == "__main__":
    sys.exit(main())
