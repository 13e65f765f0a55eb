"""A/B in one process: generation with a keyword that names a state, as it was against as it
is (issue 11's speed target: 196 frames + decode <= 150 ms with guidance on).

    .venv/bin/python benchmarks/bench_steered_ab.py [--rounds 8] [--threads 1]

"before": a steered copy of the sequence in the batch with the state's profile on its logits and
its own unconditional partner (5 sequences for a text that names a side: text, copy, two
unconditional, the side contrast), the state's categories spliced from the copy, torch.multinomial
per step, as the code was; "after": generation.generate_steered (3 sequences: the state's
categories set to their likeliest codes under the profile, no copy; the sampler's own draw, the
same numbers as torch.multinomial). Both decode the grid as `como generate` does (decode_levels
with its passes). Rounds alternate A and B so that the shared machine's load falls on both alike;
the best CPU time (time.process_time) of each is reported, with the ratio. The no-keyword case (3
sequences, only the sampler differs) is timed the same way.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import torch
import torch.nn.functional as F

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from como_core.generation import generate_steered, load_models, named_states  # noqa: E402
from como_core.keyword_states import keyword_categories, profile_bias  # noqa: E402
from como_core.mirroring import mirror_text  # noqa: E402
from como_core.models.generator import KEYWORD_PARTS, Generator  # noqa: E402

TEXT = "a person waves with the left hand"          # names a side: a contrast sequence rides too
KEYWORDS = {"left hand": "left hand raised above the head"}   # names a state: a steered copy


def multinomial_choice(self, logits, temperature, top_k, generator):
    """The sampler as it was (torch.multinomial, its checks included), for the 'before' arm."""
    z = logits[:, self.code_grid.clamp(min=0)]
    z = z.masked_fill(self.code_grid < 0, -math.inf)
    z = z / temperature
    probs = F.softmax(z, -1).flatten(0, 1)
    return torch.multinomial(probs, 1, generator=generator).view(logits.shape[0], -1)


def inputs(models, keywords):
    vec = torch.from_numpy(models.text_encoder.encode([TEXT, mirror_text(TEXT)]
                                                      + [keywords[p] for p in keywords]))
    kw = torch.zeros(1, len(KEYWORD_PARTS), vec.shape[1])
    present = torch.zeros(1, len(KEYWORD_PARTS), dtype=torch.bool)
    for j, part in enumerate(keywords):
        kw[0, KEYWORD_PARTS.index(part)], present[0, KEYWORD_PARTS.index(part)] = vec[2 + j], True
    return vec[:1], vec[1:2], kw, present


def run(models, keywords, arm: str):
    """One generation of 49 steps (+ decode) the way ``arm`` batches and samples it."""
    text, mirrored, kw, present = inputs(models, keywords)
    gen, book = models.generator, models.generator.codebook
    options = dict(num_steps=49, temperature=1.0, seed=0, guidance=2.0, contrast_text=mirrored,
                   contrast=1.0)
    keys = named_states(models, keywords)
    if arm == "after":
        grid = generate_steered(gen, models.keyword_profiles, [keys], text, kw, present, **options)[0]
        return models.decoder.decode_levels(grid)
    original = Generator._category_choice
    Generator._category_choice = multinomial_choice   # type: ignore[method-assign]
    try:
        if keys:
            rows = torch.tensor([0, 0])
            bias = torch.zeros(2, book.num_codes)
            bias[1] = torch.from_numpy(profile_bias(models.keyword_profiles, keys, book, 2.0))
            plain, copy = gen.generate(text[rows], kw[rows], present[rows], code_bias=bias, **options)
            cats = keyword_categories(models.keyword_profiles, keys, book)
            grid = plain.copy()
            grid[:, cats] = copy[:, cats]
        else:
            grid = gen.generate(text, kw, present, **options)[0]
    finally:
        Generator._category_choice = original   # type: ignore[method-assign]
    return models.decoder.decode_levels(grid)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--rounds", type=int, default=8)
    parser.add_argument("--threads", type=int, default=1)
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    models = load_models()
    for label, keywords in (("a keyword naming a state", KEYWORDS), ("no keywords", {})):
        best = {"before": math.inf, "after": math.inf}
        for arm in best:
            run(models, keywords, arm)                   # warm up (embeddings cached)
        for _ in range(args.rounds):
            for arm in best:
                tic = time.process_time()
                run(models, keywords, arm)
                best[arm] = min(best[arm], time.process_time() - tic)
        print(f"guidance 2, side contrast 1, {label}: generate 49 steps + decode 196 frames, CPU "
              f"before {best['before'] * 1e3:.1f} ms, after {best['after'] * 1e3:.1f} ms "
              f"(after/before {best['after'] / best['before']:.3f}; best of {args.rounds})")


if __name__ == "__main__":
    main()
