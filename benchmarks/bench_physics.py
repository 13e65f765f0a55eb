"""Edits that stay physical: latency of instruction → draft → refined, and the physics of the
result (foot float, skate, penetration, held parts, root speed) on validation-split clips.

    .venv/bin/python benchmarks/bench_physics.py [--data ~/.cache/como/dataset] [--clips 4]

Latency: real instructions through the offline interpreter, in-process, one torch thread;
"draft" is interpret + apply + crossfade (what the studio shows first), "refined" adds the
refinement (what follows). Physics: plans written by hand the way the interpreter states them
(operations, goals, parts), each on the first ``--clips`` validation clips of a content label.
Metrics as in como_core/editing/motion/physics.py; skate is the edited motion's over the source's.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from como_core.codebook import codebook_named  # noqa: E402
from como_core.editing.grid.ops import apply_plan  # noqa: E402
from como_core.editing.interpret.interpreter import interpret  # noqa: E402
from como_core.editing.motion import physics
from como_core.editing.motion.splice import crossfade, refine_spliced  # noqa: E402
from como_core.editing.parts import Hold  # noqa: E402
from como_core.editing.plan import EditPlan, JointGoal, Operation, RootGoal  # noqa: E402
from como_core.models.decoder import load_decoder  # noqa: E402
from como_core.paths import MODELS  # noqa: E402
from como_core.training.dataset import load_split  # noqa: E402

CB = codebook_named("trajectory")
ROOT = Path(__file__).resolve().parents[1]
LEGS = ("left leg", "right leg", "left foot", "right foot")
# (content label of the clips, instruction) for the latency rows
TIMED = [("walk", "raise the left hand"), ("walk", "bend the right elbow more"),
         ("run", "run slower"), ("raise-up-left-hand", "raise the right hand"),
         ("wave-right-hand", "keep both knees bent"), ("walk-turn-left", "walk faster at the start")]


def _cat(meaning: str) -> int:
    return next(i for i, c in enumerate(CB.categories) if c.meaning == meaning)


def arm_plan(grid):
    L = len(grid)
    op = Operation("set_codes", {"category": _cat("R-elbow bend angle"), "start": 2, "levels": [6] * (L - 4)})
    return EditPlan("bend the right elbow", (2, L - 2), (op,), parts=("right arm",))


def knees_plan(grid):
    L = len(grid)
    op = Operation("shift_levels", {"categories": [_cat("L-knee bend angle"), _cat("R-knee bend angle")],
                                    "start": 0, "end": L, "delta": -2})
    return EditPlan("keep both knees more bent", (0, L), (op,), parts=("left leg", "right leg"))


def goal_plan(grid):
    L = len(grid)
    goal = JointGoal("R_wrist", "R_hip", (L // 4, L - L // 4), within=0.10)
    return EditPlan("put the right hand on the hip", goal.steps, (), goals=(goal,), parts=("right arm",))


def stop_plan(grid):
    L = len(grid)
    a = L // 2
    still = {_cat("root forward speed"): 1, _cat("root sideways speed"): 1, _cat("root turn rate"): 2,
             _cat("root vertical speed"): 1, _cat("L-knee bend angle"): 17, _cat("R-knee bend angle"): 17}
    ops = tuple(Operation("set_codes", {"category": c, "start": a, "levels": [v] * (L - a)})
                for c, v in still.items())
    return EditPlan("stop and stand still", (a, L), ops, goals=(RootGoal((a + 2, L), 0.1, None, True),),
                    parts=("trajectory",) + LEGS)


def slow_plan(grid):
    L = len(grid)
    return EditPlan("run slower", (0, L), (Operation("time_stretch", {"start": 0, "end": L, "factor": 2.0}),),
                    parts=("trajectory",))


# kind → (content labels, plan)
PHYSICS = {"arm edit on a walk": (("walk",), arm_plan), "knees bent on a walk": (("walk",), knees_plan),
           "hand on the hip": (("raise-up-left-hand", "wave-left-hand"), goal_plan),
           "stop at the end": (("walk", "run"), stop_plan), "run slowed ×2": (("run",), slow_plan)}


def clips(split, contents, n):
    return [i for c in contents for i in [k for k, r in enumerate(split.clips) if r["content"] == c][:n]]


def measure(source, grid, edited, out, plan) -> dict:
    floor = physics.floor_heights(source)
    row = {"skate": physics.skate(out, floor) / max(physics.skate(source, floor), 0.05),
           "penetration": physics.penetration(out)}
    if len(out) == len(source):
        row["float_p95"] = float(np.percentile(physics.foot_float(source, out), 95))
        hold = Hold(plan.parts)
        if hold.path:
            # about the pelvis where the edit moves it (bent knees lower the whole body)
            rel = (lambda m: m) if hold.height else (lambda m: m - m[:, :1])
            row["held"] = physics.held_change(rel(source), rel(out), np.flatnonzero(~hold.joints))
            row["root_speed_change"] = abs(physics.root_speed(out).mean() / physics.root_speed(source).mean() - 1)
    for g in plan.goals:
        frames = slice(4 * g.steps[0] + 1, 4 * g.steps[1])
        if isinstance(g, RootGoal):
            row["stop_speed"] = float(physics.root_speed(out)[frames].max())
        if isinstance(g, JointGoal):
            a, b = CB.skeleton.index(g.joint), CB.skeleton.index(g.target)
            row["reach"] = float(np.linalg.norm(out[frames, a] - out[frames, b], axis=-1).max())
    return row


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--data", default=str(Path.home() / ".cache" / "como" / "dataset"))
    parser.add_argument("--clips", type=int, default=4, help="clips per content label")
    args = parser.parse_args()
    torch.set_num_threads(1)
    split = load_split(args.data, "val", CB)
    decoder = load_decoder(MODELS / "decoder")
    print(f"torch {torch.__version__}, 1 thread, validation split of {args.data}")

    draft_ms, refined_ms, refine_only, cpu_draft, cpu_refined = [], [], [], [], []
    for content, instruction in TIMED:
        for i in clips(split, (content,), args.clips):
            grid, _, source = split.clip(i)
            for warm in (True, False):      # the first call of each edit warms the caches
                t0, c0 = time.perf_counter(), time.process_time()
                plan = interpret(instruction, grid, codebook=CB)
                edited = apply_plan(grid, plan, CB)
                draft = crossfade(decoder, source, grid, edited, goals=plan.goals, parts=plan.parts)
                t1, c1 = time.perf_counter(), time.process_time()
                refine_spliced(draft, source, grid, edited, goals=plan.goals, parts=plan.parts)
                t2, c2 = time.perf_counter(), time.process_time()
                if not warm:
                    draft_ms.append(1e3 * (t1 - t0))
                    refined_ms.append(1e3 * (t2 - t0))
                    refine_only.append(1e3 * (t2 - t1))
                    cpu_draft.append(1e3 * (c1 - c0))
                    cpu_refined.append(1e3 * (c2 - c0))
    print(f"\ninstruction → draft: median {np.median(draft_ms):.1f} ms, p95 {np.percentile(draft_ms, 95):.1f} "
          f"(target ≤ 30 ms); → refined: median {np.median(refined_ms):.1f} ms, p95 "
          f"{np.percentile(refined_ms, 95):.1f} (target ≤ 100 ms); refinement alone: median "
          f"{np.median(refine_only):.1f} ms; {len(draft_ms)} edits")
    # on a shared machine the wall clock counts the other jobs' turns; the process's CPU time
    # (one thread) is what the edit itself costs
    print(f"CPU time of the process: draft median {np.median(cpu_draft):.1f} ms, refined median "
          f"{np.median(cpu_refined):.1f} ms, p95 {np.percentile(cpu_refined, 95):.1f} ms")

    keys = ("float_p95", "skate", "penetration", "held", "root_speed_change", "stop_speed", "reach")
    print("\n| edit | clips | " + " | ".join(keys) + " |\n|---|---|" + "---|" * len(keys))
    for kind, (contents, make) in PHYSICS.items():
        for method in ("crossfade", "refine"):
            rows = []
            for i in clips(split, contents, args.clips):
                grid, _, source = split.clip(i)
                plan = make(grid)
                edited = apply_plan(grid, plan, CB)
                out = crossfade(decoder, source, grid, edited, goals=plan.goals, parts=plan.parts)
                if method == "refine":
                    out = refine_spliced(out, source, grid, edited, goals=plan.goals, parts=plan.parts)
                rows.append(measure(source, grid, edited, out, plan))
            cells = []
            for k in keys:
                v = [r[k] for r in rows if k in r]
                worst = (min(v) if k == "penetration" else max(v)) if v else None
                cells.append("—" if worst is None else f"{worst:.3f}")
            print(f"| {kind} ({method}) | {len(rows)} | " + " | ".join(cells) + " |")
    print("\n(worst clip per column: float p95 and held change in m, skate as a ratio to the source's "
          "(source floor 0.05 m/s), penetration the lowest joint in m, root speed change as a share, "
          "stop speed the max root speed in m/s over the stop, reach the max wrist-hip distance in m)")


if __name__ == "__main__":
    main()
