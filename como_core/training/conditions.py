"""The sentence embeddings a trainer conditions on, computed once per run.

Both the generator (texts and keyword phrases) and the evaluator (texts) look every string up
in one table built before the first step, through the text encoder's disk cache, so a second run
embeds nothing.
"""

from __future__ import annotations

import time

import torch

from ..dataset_cache import DatasetSplit
from ..keyword_states import all_phrasings
from ..mirroring import mirror_text
from ..models.text_encoder import make_text_encoder


class Conditions:
    """Every text and keyword string of the splits (and their mirrors), embedded once."""

    def __init__(self, splits: list[DatasetSplit], encoder=None, log=print):
        strings = {p for phrase in all_phrasings() for p in (phrase, mirror_text(phrase))}
        for split in splits:
            for clip in split.clips:
                for s in list(clip["texts"]) + [v for v in clip["keywords"].values() if v]:
                    strings |= {s, mirror_text(s)}
        self.strings = sorted(strings)
        self.index = {s: i for i, s in enumerate(self.strings)}
        encoder = encoder or make_text_encoder()
        tic = time.perf_counter()
        self.vectors = torch.from_numpy(encoder.encode(self.strings))        # (S, E)
        encoder.save()
        log(f"embedded {len(self.strings)} distinct texts and keywords in {time.perf_counter() - tic:.1f} s")

    def of(self, text: str) -> torch.Tensor:
        return self.vectors[self.index[text]]
