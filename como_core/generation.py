"""Text (+ per-part keywords) → code grid → motion, with the embedded default models.

The models load once (``load_models``); the text encoder loads on first use. Everything here is
pure given the models: no files are written.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from .models.decoder import Decoder, load_decoder
from .models.generator import KEYWORD_PARTS, Generator, load_generator
from .models.text_encoder import CachedEncoder, make_text_encoder
from .motion import Motion
from .paths import MODELS
from .units import CANONICAL_FPS, STEPS_PER_SECOND

DEFAULT_MODEL_DIR = MODELS


@dataclass
class MotionModels:
    decoder: Decoder
    generator: Generator
    text_encoder: CachedEncoder


def load_models(model_dir: str | Path | None = None, text_encoder: CachedEncoder | None = None) -> MotionModels:
    """The decoder and generator checkpoints ``<dir>/decoder`` and ``<dir>/generator``."""
    model_dir = Path(model_dir or DEFAULT_MODEL_DIR)
    return MotionModels(load_decoder(model_dir / "decoder"), load_generator(model_dir / "generator"),
                        text_encoder or make_text_encoder())


def parse_keywords(pairs: list[str]) -> dict[str, str]:
    """['left hand=raised high', ...] → {'left hand': 'raised high'}; parts from KEYWORD_PARTS."""
    out = {}
    for pair in pairs:
        part, sep, phrase = pair.partition("=")
        part = part.strip().lower().replace("_", " ").replace("-", " ")
        if not sep or part not in KEYWORD_PARTS or not phrase.strip():
            raise ValueError(f"keyword '{pair}': expected PART=PHRASE with PART one of "
                             f"{', '.join(KEYWORD_PARTS)}")
        out[part] = phrase.strip()
    return out


def generate_grids(models: MotionModels, text: str, keywords: dict[str, str] | None = None,
                   seconds: float | None = None, num_samples: int = 1, temperature: float = 1.0,
                   top_k: int = 0, seed: int | None = 0) -> list[np.ndarray]:
    """(L, 70) level grids for one text; keywords not given are masked.

    Sampling each category's code (temperature 1, a fixed seed) is the default: taking every
    category's most likely code (temperature 0) is myopic and can settle on the wrong mode
    ("walk forward" walked backwards in 1 of 3 phrasings; sampling got 39 of 39 checks right).
    """
    keywords = keywords or {}
    strings = [text] + [keywords[p] for p in KEYWORD_PARTS if keywords.get(p)]
    vectors = torch.from_numpy(models.text_encoder.encode(strings))
    models.text_encoder.save()
    dim = vectors.shape[1]
    kw = torch.zeros(len(KEYWORD_PARTS), dim)
    present = torch.zeros(len(KEYWORD_PARTS), dtype=torch.bool)
    row = 1
    for k, part in enumerate(KEYWORD_PARTS):
        if keywords.get(part):
            kw[k], present[k], row = vectors[row], True, row + 1
    steps = None if seconds is None else max(2, int(round(seconds * STEPS_PER_SECOND)))
    n = num_samples
    return models.generator.generate(vectors[:1].expand(n, -1), kw[None].expand(n, -1, -1),
                                     present[None].expand(n, -1), num_steps=steps,
                                     temperature=temperature, top_k=top_k, seed=seed)


def decode_grid(models: MotionModels, levels: np.ndarray, text: str = "") -> Motion:
    """A grid decoded to a canonical 20 fps motion (4 frames per step)."""
    joints = models.decoder.decode_levels(levels)
    return Motion(joints=joints.astype(np.float32), fps=CANONICAL_FPS, text=text,
                  source="generated", source_format="generated", levels=np.asarray(levels),
                  provenance={"format": "generated", "text": text})


def generate_motions(models: MotionModels, text: str, **options) -> list[Motion]:
    return [decode_grid(models, grid, text) for grid in generate_grids(models, text, **options)]
