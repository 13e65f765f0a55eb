"""Instruction → plan latency of the offline interpreter, in-process, after warm-up.

    .venv/bin/python benchmarks/bench_interpreter.py [--repeats N]

On the shared Bandai walk sample (trajectory codebook, as the studio and `como edit` read it),
each of the phrasings below is planned with pose completion on, every time from scratch: the
pose-bank search is forgotten and the clause embeddings are dropped before each call, so a
phrasing's MiniLM embedding is computed anew (the exemplars stay embedded, as after warm-up).
Two rows: with the meaning matcher loaded, and with the word tables alone (the path the studio
takes while the encoder is still loading). One torch thread.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from benchmarks.common import default_walk_path  # noqa: E402

# our own phrasings (none is a case of benchmarks/edits), a mix of the classes
PHRASINGS = (
    "raise the left hand at the end", "keep both knees deeply bent", "walk faster at the start",
    "halt", "come to a stop at the end", "lift the arms overhead", "arms out to the sides",
    "crouch in the middle", "put both hands on the hips", "touch the left knee",
    "feet together for the first two seconds", "bow deeper", "spread the arms wider",
    "use the right hand instead", "only the left arm goes up", "wave with the other hand",
    "stop waving halfway", "bend the knees while walking", "no longer swing the arms",
    "slower and more tired", "mirror the motion", "pause for a second in the middle",
    "rest the right hand on the head", "stand still after 3 seconds", "lean back a little",
    "make it purple",
)


def measure(interpret, grid, codebook, matcher, repeats: int) -> list[float]:
    from como_core.editing.grid.posebank import forget_completions
    from como_core.editing.plan import EditNotUnderstood

    times = []
    for _ in range(repeats):
        for text in PHRASINGS:
            forget_completions()
            matcher.forget()
            t = time.perf_counter()
            try:
                interpret(text, grid, codebook=codebook, wait=False)
            except EditNotUnderstood:
                pass
            times.append(1000 * (time.perf_counter() - t))
    return times


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    import torch

    torch.set_num_threads(1)
    from como_core.codebook import TRAJECTORY_CODEBOOK
    from como_core.editing.interpret import interpreter as I
    from como_core.editing.interpret.semantic import IntentMatcher, shared_matcher
    from como_core.formats import load_motion
    from como_core.posecodes import encode

    grid = encode(load_motion(default_walk_path()).joints, codebook=TRAJECTORY_CODEBOOK)
    t = time.perf_counter()
    matcher = shared_matcher().load()
    load_s = time.perf_counter() - t
    loaded = I.Interpreter(TRAJECTORY_CODEBOOK, matcher)
    tables = I.Interpreter(TRAJECTORY_CODEBOOK, IntentMatcher())      # never loaded
    tables.matcher.start = lambda: None                             # keep it unloaded
    calls = []
    embed = matcher.embed
    matcher.embed = lambda texts: calls.append(len(texts)) or embed(texts)
    rows = []
    for name, it in (("meaning matcher loaded", loaded), ("word tables only", tables)):
        def call(text, grid, codebook, wait, it=it):
            return it.interpret(text, grid, None, True, wait)
        measure(call, grid, TRAJECTORY_CODEBOOK, it.matcher, 1)          # warm-up
        ms = np.array(measure(call, grid, TRAJECTORY_CODEBOOK, it.matcher, args.repeats))
        rows.append((name, np.median(ms), np.percentile(ms, 95), ms.max()))
    matcher.embed = embed
    one = []
    for _ in range(10):
        matcher.forget()
        t = time.perf_counter()
        matcher.embed(["come to a stop at the end"])
        one.append(1000 * (time.perf_counter() - t))
    needed = len(calls) // (args.repeats + 1)
    print(f"clip: {default_walk_path().name}, {len(grid)} steps; {len(PHRASINGS)} phrasings x "
          f"{args.repeats}; encoder + exemplars loaded in {load_s:.1f} s; {needed} of "
          f"{len(PHRASINGS)} phrasings need the encoder; one short clause embeds in "
          f"{np.median(one):.1f} ms (median of 10)")
    print("| path | median ms | p95 ms | max ms |\n|---|---|---|---|")
    for name, med, p95, mx in rows:
        print(f"| {name} | {med:.1f} | {p95:.1f} | {mx:.1f} |")


if __name__ == "__main__":
    main()
