"""Every left-side / sides-free keyword state on a standing raise and on a walk: the share of
the generated grid's steps that show it, the share of the decoded (and joint-passed) motion's
re-parsed steps, and whether the text's action still happens. Outside the held-out pairs of
`como eval keywords`, so a probe, not a benchmark of generalization.

    nice -n 10 .venv/bin/python benchmarks/probe_keyword_states.py [--decoder-only] [--seeds 2]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from como_core.content_checks import recognizable  # noqa: E402
from como_core.generation import generate_motions, load_models  # noqa: E402
from como_core.keyword_states import STATES, step_mask  # noqa: E402
from como_core.posecodes import encode  # noqa: E402

CASES = (("a person raises the right hand", "raise-up-right-hand"), ("a person walks forward", "walk"))


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--seeds", type=int, default=2)
    parser.add_argument("--decoder-only", action="store_true", help="no keyword joint pass")
    args = parser.parse_args()
    torch.set_num_threads(1)
    models = load_models()
    for text, content in CASES:
        for state in STATES:
            if state.key.startswith("right-"):
                continue
            keywords = {p: state.phrasings[0] for p in state.parts}
            grid, joints, acts = [], [], []
            for seed in range(args.seeds):
                motion = generate_motions(models, text, keywords, realize=not args.decoder_only,
                                          seconds=4.0, seed=seed)[0]
                grid.append(step_mask(motion.levels, state).mean())
                joints.append(step_mask(encode(motion.joints), state).mean())
                acts.append(recognizable(content, motion.joints))
            print(f"{content:20s} {state.key:18s} grid {np.mean(grid):4.2f}  joints {np.mean(joints):4.2f}  "
                  f"action {sum(acts)}/{len(acts)}", flush=True)


if __name__ == "__main__":
    main()
