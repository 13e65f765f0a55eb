"""Text (+ per-part keywords) → code grid → motion, with the embedded default models.

The models load once (``load_models``); the text encoder loads on first use. Everything here is
pure given the models: no files are written.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from .codebook import TRAJECTORY_TYPES, Codebook
from .generation_options import (  # noqa: F401
    DEFAULT_GUIDANCE,
    DEFAULT_PATH_EMPHASIS,
    DEFAULT_PROFILE_STRENGTH,
    DEFAULT_SIDE_CONTRAST,
    MAX_GUIDANCE,
    MAX_KEYWORD_CHARS,
    check_keyword,
    parse_keywords,
)
from .keyword_poses import realize_states
from .keyword_states import STATE_BY_KEY, STATES, keyword_categories, profile_bias
from .mirroring import mirror_text
from .models.checkpoint import read_checkpoint
from .models.decoder import Decoder, load_decoder
from .models.generator import KEYWORD_PARTS, Generator, load_generator
from .models.text_encoder import CachedEncoder, make_text_encoder
from .motion import Motion
from .paths import MODELS
from .units import CANONICAL_FPS, STEPS_PER_SECOND

DEFAULT_MODEL_DIR = MODELS


STATE_MATCH = 0.8            # cosine similarity at which a keyword names a table state


@dataclass
class MotionModels:
    decoder: Decoder
    generator: Generator
    text_encoder: CachedEncoder
    keyword_profiles: dict | None = None   # state key → {category: log p}, from generator.json


def load_models(model_dir: str | Path | None = None, text_encoder: CachedEncoder | None = None,
                decoder: Decoder | None = None) -> MotionModels:
    """The decoder and generator checkpoints ``<dir>/decoder`` and ``<dir>/generator`` (the
    decoder given, where one is already loaded), with the generator's keyword profiles."""
    model_dir = Path(model_dir or DEFAULT_MODEL_DIR)
    profiles = read_checkpoint(model_dir / "generator")[0].get("keyword_profiles")
    return MotionModels(decoder or load_decoder(model_dir / "decoder"),
                        load_generator(model_dir / "generator"), text_encoder or make_text_encoder(),
                        profiles)


def named_states(models: MotionModels, keywords: dict[str, str]) -> list[str]:
    """The table states the keywords name: per keyword, the state of that slot whose phrasing is
    nearest in the text encoder (cosine ≥ STATE_MATCH), so "left hand held high" finds
    "left hand raised above the head" while "left hand on fire" finds nothing."""
    said = [(p, w) for p, w in keywords.items() if w and p != "mood"]
    if not said:
        return []
    # a phrase is read as written and with its part ("raised high" → "left hand raised high"),
    # the nearer reading counting: "knees bent" for the left leg is the two-legged state, not
    # "left knee bent", which only the prefixed reading would suggest
    readings = [w for _, w in said] + [w if p in w.lower() else f"{p} {w}" for p, w in said]
    rows = [(s.key, phrase) for s in STATES for phrase in s.phrasings]
    vec = models.text_encoder.encode(readings + [phrase for _, phrase in rows])
    vec = vec / np.maximum(np.linalg.norm(vec, axis=1, keepdims=True), 1e-9)
    n = len(said)
    sim = vec[:2 * n] @ vec[2 * n:].T                                      # (2 keywords, phrasings)
    sim = np.maximum(sim[:n], sim[n:])                                     # (keywords, phrasings)
    out: list[str] = []
    for i, (part, _) in enumerate(said):
        fits = [(sim[i, j], key) for j, (key, _) in enumerate(rows) if part in STATE_BY_KEY[key].parts]
        score, best = max(fits, default=(0.0, None))
        if best is not None and score >= STATE_MATCH and best not in out:
            out.append(best)
    return out


def generate_grids(models: MotionModels, text: str, keywords: dict[str, str] | None = None,
                   seconds: float | None = None, num_samples: int = 1, temperature: float = 1.0,
                   top_k: int = 0, seed: int | None = 0,
                   guidance: float = DEFAULT_GUIDANCE,
                   profile_strength: float = DEFAULT_PROFILE_STRENGTH,
                   side_contrast: float = DEFAULT_SIDE_CONTRAST,
                   path_emphasis: float = DEFAULT_PATH_EMPHASIS) -> list[np.ndarray]:
    """(L, 70) level grids for one text; keywords not given are masked.

    Sampling each category's code (temperature 1, a fixed seed) is the default: taking every
    category's most likely code (temperature 0) is myopic and can settle on the wrong mode
    ("walk forward" walked backwards in 1 of 3 phrasings; sampling got 39 of 39 checks right).
    Without ``seconds`` the length is the generator's length head's for the text (a generator
    without one stops at End). ``guidance``: the classifier-free guidance scale (1: none).
    ``profile_strength``: a keyword that names a table state (named_states) sets that state's
    limb: the state's categories (keyword_states.keyword_categories) take, on every step, their
    likeliest codes while the state holds (its code profile, measured on the training data and
    carried in generator.json); any value above 0 turns this on. The rest of the grid is the
    network's for the text and keywords, so the text's action (a walk's legs and path) is not
    pulled towards the clips that show the state (raised hands stand still), the same
    composition as in training (training/compose.py). 0 leaves keywords to the network alone.
    ``path_emphasis``: the path
    categories' guidance and side-contrast terms are this many times the others' (guidance_scales).
    """
    keywords = keywords or {}
    strings = [text] + [keywords[p] for p in KEYWORD_PARTS if keywords.get(p)]
    mirrored = mirror_text(text)
    sided = side_contrast > 0 and mirrored != text
    vectors = torch.from_numpy(models.text_encoder.encode(strings + [mirrored] * sided))
    models.text_encoder.save()
    dim = vectors.shape[1]
    kw = torch.zeros(len(KEYWORD_PARTS), dim)
    present = torch.zeros(len(KEYWORD_PARTS), dtype=torch.bool)
    row = 1
    for k, part in enumerate(KEYWORD_PARTS):
        if keywords.get(part):
            kw[k], present[k], row = vectors[row], True, row + 1
    if seconds is None:
        predicted = models.generator.predict_steps(vectors[:1])
        steps = None if predicted is None else int(predicted[0])
    else:
        steps = max(2, int(round(seconds * STEPS_PER_SECOND)))
    keys = named_states(models, keywords) if profile_strength > 0 and models.keyword_profiles else []
    n = num_samples
    guidance_s, contrast_s = guidance_scales(models.generator.codebook, guidance,
                                             side_contrast, path_emphasis)
    contrast = {"contrast_text": vectors[-1:].expand(n, -1), "contrast": contrast_s} if sided else {}
    return generate_steered(models.generator, models.keyword_profiles, [keys] * n,
                            vectors[:1].expand(n, -1), kw[None].expand(n, -1, -1),
                            present[None].expand(n, -1), profile_strength, num_steps=steps,
                            temperature=temperature, top_k=top_k, seed=seed, guidance=guidance_s,
                            **contrast)


def path_codes(book: Codebook) -> np.ndarray:
    """Code ids of the codebook's path categories (the trajectory types': forward, sideways,
    turn and vertical speed of the root); none in a codebook without them."""
    return np.array([code for c in book.categories if c.type.name in TRAJECTORY_TYPES
                     for code in range(c.offset, c.offset + c.size)], dtype=np.int64)


def guidance_scales(book: Codebook, guidance: float, side_contrast: float,
                    path_emphasis: float = DEFAULT_PATH_EMPHASIS):
    """The generator's guidance and contrast scales: the plain numbers, or per code (K+1,)
    where the path categories' terms are ``path_emphasis`` times the others'. In logits,
    u + s (c - u) = c + (s - 1)(c - u): the path codes get s' = 1 + e (s - 1) and contrast e × k.
    At guidance 1 (no unconditional sequence) and side contrast 0 those terms are absent.
    Why: the text encoder puts "turns left" next to "turns right", so the path is where the
    text's direction is faintest in the logits: "a person makes a right turn while walking"
    drew right-turn codes on 15 % of its steps and left-turn ones on 5-8 % at guidance 2 (its
    training clips: about 30 % and 4 %), too few and too mixed to turn; a larger scale for every
    category overshoots the limbs (val FID 30-55 % worse at guidance 4)."""
    codes = path_codes(book)
    if path_emphasis == 1 or not len(codes):
        return guidance, side_contrast
    g = torch.full((book.num_codes + 1,), float(guidance))
    g[codes] = 1 + path_emphasis * (guidance - 1)
    k = torch.full((book.num_codes + 1,), float(side_contrast))
    k[codes] = path_emphasis * side_contrast
    return (g if guidance != 1 else guidance), (k if side_contrast > 0 else side_contrast)


def generate_steered(generator: Generator, profiles: dict | None, keys: list[list[str]],
                     text: torch.Tensor, keywords: torch.Tensor, present: torch.Tensor,
                     strength: float = DEFAULT_PROFILE_STRENGTH, **options) -> list[np.ndarray]:
    """``generator.generate`` for a batch (B rows) whose row i names the keyword states
    ``keys[i]``: with ``strength`` above 0, each such row's grid has those states' categories
    (keyword_categories) set to the states' likeliest codes on every step (state_codes), and the
    keyword slots the states speak for are masked for the network, so the rest of the grid is
    what it writes for the text as without them (the network alone does not follow keywords,
    docs/RESULTS.md, and two bent-knee phrases in the leg slots kept a raise's hand down on 3
    of 6 seeds where it went up on 5 of 6 without them)."""
    if profiles and strength > 0 and any(keys):
        present = present.clone()
        for i, named in enumerate(keys):
            slots = {part for key in named for part in STATE_BY_KEY[key].parts}
            present[i] &= torch.tensor([part not in slots for part in KEYWORD_PARTS])
    grids = generator.generate(text, keywords, present, **options)
    if not profiles or strength <= 0:
        return grids
    for i, named in enumerate(keys):
        if named:
            cats, codes = state_codes(profiles, named, generator.codebook)
            grids[i] = grids[i].copy()
            grids[i][:, cats] = codes
    return grids


def state_codes(profiles: dict, keys: list[str], book: Codebook) -> tuple[np.ndarray, np.ndarray]:
    """The categories the named states set (keyword_categories) and, per category, its likeliest
    level under the states' summed code profiles (log p of each level while the state holds, on
    the training grids and their mirror images)."""
    cats = keyword_categories(profiles, keys, book)
    bias = profile_bias(profiles, keys, book)
    codes = [int(np.argmax(bias[book.categories[c].offset:book.categories[c].offset
                                + book.categories[c].size])) for c in cats.tolist()]
    return cats, np.array(codes, dtype=np.int64)


def decode_grid(models: MotionModels, levels: np.ndarray, text: str = "",
                states: list[str] | tuple[str, ...] = ()) -> Motion:
    """A grid decoded to a canonical 20 fps motion (4 frames per step); the keyword ``states``
    (table keys, named_states) put into the joints where the grid shows them and the decoder
    did not (keyword_poses.realize_states: bent knees under a standing raise)."""
    joints = models.decoder.decode_levels(levels)
    if states:
        joints = realize_states(joints, levels, list(states), models.decoder.codebook)
    return Motion(joints=joints.astype(np.float32), fps=CANONICAL_FPS, text=text,
                  source="generated", source_format="generated", levels=np.asarray(levels),
                  provenance={"format": "generated", "text": text})


def generate_motions(models: MotionModels, text: str, keywords: dict[str, str] | None = None,
                     realize: bool = True, **options) -> list[Motion]:
    """generate_grids, decoded; with ``realize`` the states the keywords name are put into the
    joints on the steps whose codes show them (decode_grid)."""
    grids = generate_grids(models, text, keywords, **options)
    states = named_states(models, keywords or {}) if realize else []
    return [decode_grid(models, grid, text, states) for grid in grids]
