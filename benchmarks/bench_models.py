"""Model speed at batch 1 on the CPU: decode, generate (+ decode), load times, parameter counts.

    .venv/bin/python benchmarks/bench_models.py [--models como_core/assets/models] [--threads N]

196 frames = 49 code steps. Generation writes exactly 49 steps (End ignored) so that runs compare;
it is timed with classifier-free guidance on (the default scale: the conditional and the
unconditional pass batched) and off (scale 1), without keywords and with one that names a keyword
state (its limb set to the state's likeliest codes: generation.generate_steered; until issue 11's
fourth pass a steered copy of the sequence rode in the batch), and with side contrast (the
mirrored text's pass in the batch, for this text that names a side), in the same run.
Also times decoding only an edited window (with context) against decoding the whole grid.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from benchmarks.common import best_of  # noqa: E402
from como_core.generation import (  # noqa: E402
    DEFAULT_GUIDANCE,
    DEFAULT_MODEL_DIR,
    DEFAULT_SIDE_CONTRAST,
    generate_grids,
    load_models,
)
from como_core.models.decoder import load_decoder  # noqa: E402
from como_core.models.generator import load_generator  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--models", default=str(DEFAULT_MODEL_DIR))
    parser.add_argument("--threads", type=int, default=1)
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    print(f"torch {torch.__version__}, {args.threads} thread(s), models {args.models}")
    d = Path(args.models)
    t = best_of(lambda: load_decoder(d / "decoder"), repeats=3)
    print(f"load decoder: {t * 1e3:.0f} ms")
    t = best_of(lambda: load_generator(d / "generator"), repeats=3)
    print(f"load generator: {t * 1e3:.0f} ms")
    tic = time.perf_counter()
    models = load_models(d)
    models.text_encoder.encoder.encode(["warm up"])
    print(f"load text encoder (first use): {time.perf_counter() - tic:.1f} s")
    print(f"parameters: decoder {models.decoder.num_parameters():,}, "
          f"generator {models.generator.num_parameters():,}")

    rng = np.random.default_rng(0)
    book = models.generator.codebook          # the decoder reads the same codebook's grids
    grid = rng.integers(0, book.sizes, size=(49, book.num_categories))
    t = best_of(lambda: models.decoder.decode_levels(grid), repeats=20)
    print(f"decode 49 random steps -> 196 frames (incl. features -> joints): {t * 1e3:.1f} ms (target <= 20 ms)")
    text = "a person waves with the left hand"
    torch.manual_seed(0)                      # the same generated grid every run, 49 steps
    generated = generate_grids(models, text, seconds=49 / 5)[0]  # embeds the text once (cached afterwards)
    # a generated grid is coherent, as real ones are: the passes' cost on what users decode
    # CPU time too: on the shared machine wall time is mostly waiting for a core
    for conform, label in ((False, "the network alone"), (("turns",), "+ turns (the studio's live path)"),
                           (True, "+ turns + poses (como decode, generation)")):
        def decode(conform=conform):
            return models.decoder.decode_levels(generated, conform=conform)
        t = best_of(decode, repeats=20)
        cpu = best_of(decode, repeats=20, clock=time.process_time)
        print(f"decode a generated {len(generated)}-step grid, {label}: {t * 1e3:.1f} ms, CPU {cpu * 1e3:.1f} ms "
              f"(target <= 20 ms)")
    cpu = best_of(lambda: models.decoder.decode_levels(grid), repeats=20, clock=time.process_time)
    print(f"decode 49 random steps, CPU: {cpu * 1e3:.1f} ms")
    named = {"left hand": "left hand raised above the head"}   # names a state: its limb's codes set
    # the text names a side: with side contrast on, the mirrored text's sequence joins the batch
    for label, keywords, guidance, contrast in (
            ("no keywords, no side contrast", {}, DEFAULT_GUIDANCE, 0.0),
            ("no keywords, side contrast 1", {}, DEFAULT_GUIDANCE, 1.0),
            ("a keyword naming a state", named, DEFAULT_GUIDANCE, DEFAULT_SIDE_CONTRAST),
            ("a keyword naming a state", named, 1.0, DEFAULT_SIDE_CONTRAST)):
        def generate(keywords=keywords, guidance=guidance, contrast=contrast):
            return generate_grids(models, text, keywords, seconds=49 / 5, guidance=guidance,
                                  side_contrast=contrast)

        g = best_of(generate, repeats=5)
        t = best_of(lambda generate=generate: models.decoder.decode_levels(generate()[0]), repeats=5)
        cpu = best_of(lambda generate=generate: models.decoder.decode_levels(generate()[0]),
                      repeats=5, clock=time.process_time)
        print(f"guidance {guidance:g}, {label}: generate 49 steps {g * 1e3:.1f} ms; + decode 196 "
              f"frames {t * 1e3:.1f} ms, CPU {cpu * 1e3:.1f} ms (target <= 150 ms with guidance on)")
    window = grid[20:28]
    context = 4
    t_win = best_of(lambda: models.decoder.decode_levels(grid[20 - context:28 + context]), repeats=20)
    print(f"decode an 8-step edited window with {context} steps of context each side: "
          f"{t_win * 1e3:.1f} ms ({len(window)} steps of 49)")


if __name__ == "__main__":
    main()
