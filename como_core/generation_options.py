"""What a user may ask of the generator, checked without loading a model: keywords, guidance.

Kept free of torch so that the CLI's parser and the studio's widgets can use the limits cheaply.
"""

from __future__ import annotations

from .skeleton import KEYWORD_PARTS

DEFAULT_GUIDANCE = 2.0       # classifier-free guidance scale of `como generate` and the studio
MAX_GUIDANCE = 6.0           # the studio slider's top; larger scales only add artifacts
MAX_KEYWORD_CHARS = 80       # a keyword is a short phrase per body part
# a named keyword state sets its limb's codes to the likeliest under its code profile
# (generation.generate_steered) when this is above 0; 0 leaves keywords to the network alone
DEFAULT_PROFILE_STRENGTH = 2.0
# guidance away from the text with left and right swapped (generation.generate_grids), for texts
# that name a side; 0: off. 1, chosen on the training sentences (benchmarks/sweep_contents.py) and
# the val split's Table 1 (top-1 0.607 -> 0.648, FID 0.047 -> 0.045; docs/RESULTS.md)
DEFAULT_SIDE_CONTRAST = 1.0
# the path categories' (trajectory codes') guidance and side-contrast terms, times the others'
# (generation.guidance_scales); 1: the same. 3 (path guidance 4 and contrast 3 at the defaults),
# chosen on the training sentences (benchmarks/sweep_contents.py --path-emphasis 1 3: 16 -> 19 of
# 33 contents, none lower; on six seeds the turning walks 6/6 and 6/6 at path guidance 4 /
# contrast 3, 5/6 and 5/6 at 4 / 2, 6/6 and 4/6 at 3 / 3, 2/6 and 3/6 before) and checked on the
# val split's quick Table 1 (docs/RESULTS.md)
DEFAULT_PATH_EMPHASIS = 3.0


def check_keyword(part: str, phrase: str) -> tuple[str, str]:
    """(part, phrase) normalized ("left_hand" → "left hand", phrase stripped), or ValueError naming
    the problem: an unknown part or an empty phrase (with the list of parts), an over-long one."""
    part = part.strip().lower().replace("_", " ").replace("-", " ")
    phrase = phrase.strip()
    if part not in KEYWORD_PARTS:
        raise ValueError(f"unknown body part {part!r}; parts: {', '.join(KEYWORD_PARTS)}")
    if not phrase:
        raise ValueError(f"empty phrase for {part!r}; write PART=PHRASE with PART one of "
                         f"{', '.join(KEYWORD_PARTS)}")
    if len(phrase) > MAX_KEYWORD_CHARS:
        raise ValueError(f"the {part} phrase is {len(phrase)} characters; the limit is "
                         f"{MAX_KEYWORD_CHARS}")
    return part, phrase


def parse_keywords(pairs: list[str]) -> dict[str, str]:
    """['left hand=raised high', ...] → {'left hand': 'raised high'}; parts from KEYWORD_PARTS."""
    out = {}
    for pair in pairs:
        part, sep, phrase = pair.partition("=")
        if not sep:
            raise ValueError(f"keyword {pair!r}: expected PART=PHRASE with PART one of "
                             f"{', '.join(KEYWORD_PARTS)}")
        try:
            part, phrase = check_keyword(part, phrase)
        except ValueError as exc:
            raise ValueError(f"keyword {pair!r}: {exc}") from None
        out[part] = phrase
    return out
