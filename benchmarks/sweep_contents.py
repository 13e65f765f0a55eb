"""Generation settings chosen on the *training* sentences: which guidance scale and temperature
make the most contents recognizable (content_checks.py), measured without touching the test-split
sentences that `como eval keywords` reports on.

    nice -n 10 .venv/bin/python benchmarks/sweep_contents.py [--guidance 1.5 2 3] [--temperature 1]
        [--side-contrast 0 1] [--path-emphasis 1 3] [--seeds 3] [--json OUT]

Per setting and content: the generator's own length, seeds 0..N-1, each seed a different
train-template sentence of the content (training/texts.py, ``test=False``); a content counts when
it passes its check on at least 2/3 of the seeds.
"""

from __future__ import annotations

import argparse
import itertools
import json
import sys
import time
from pathlib import Path

import torch

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from como_core.content_checks import CONTENT_CHECKS, recognizable  # noqa: E402
from como_core.generation import generate_motions, load_models  # noqa: E402
from como_core.training.texts import clip_texts  # noqa: E402


def sweep(models, guidances, temperatures, contrasts, seeds: int, emphases=(1.0,)) -> list[dict]:
    rows = []
    for guidance, temperature, contrast, emphasis in itertools.product(guidances, temperatures,
                                                                       contrasts, emphases):
        passed = {}
        for content in sorted(CONTENT_CHECKS):
            texts = clip_texts(content, None, key=f"sweep/{content}", test=False, count=seeds)
            passed[content] = sum(
                recognizable(content, generate_motions(models, texts[s % len(texts)], seed=s,
                                                       guidance=guidance, temperature=temperature,
                                                       side_contrast=contrast,
                                                       path_emphasis=emphasis)[0].joints)
                for s in range(seeds))
        ok = sorted(c for c, n in passed.items() if 3 * n >= 2 * seeds)
        rows.append({"guidance": guidance, "temperature": temperature, "side_contrast": contrast,
                     "path_emphasis": emphasis,
                     "recognizable": len(ok),
                     "checks_passed": sum(passed.values()), "passed": passed})
        print(f"guidance {guidance:g}, temperature {temperature:g}, side contrast {contrast:g}, "
              f"path emphasis {emphasis:g}: "
              f"{len(ok)} of {len(passed)} "
              f"contents on >= 2/3 seeds, {sum(passed.values())} of {seeds * len(passed)} checks",
              flush=True)
    return rows


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--guidance", type=float, nargs="+", default=[1.5, 2.0, 3.0])
    parser.add_argument("--temperature", type=float, nargs="+", default=[1.0])
    parser.add_argument("--side-contrast", type=float, nargs="+", default=[0.0])
    parser.add_argument("--path-emphasis", type=float, nargs="+", default=[1.0])
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--models", default=None)
    parser.add_argument("--json", default=None)
    args = parser.parse_args()
    torch.set_num_threads(1)
    models = load_models(args.models)
    tic = time.process_time()
    rows = sweep(models, args.guidance, args.temperature, args.side_contrast, args.seeds,
                 args.path_emphasis)
    print(f"CPU {time.process_time() - tic:.0f} s")
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
