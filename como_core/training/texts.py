"""Texts and moods for labelled clips, from small tables of paraphrases (behaviour as data).

A clip labelled (content, style) gets several sentences, each one template filled with one of the
content's action phrases and one of the style's manner phrases, e.g. "a person waves with the left
hand, looking exhausted." The choice is seeded by the clip's name, so a rebuild gives the same
texts. ``TEST_TEMPLATES`` are used for the test split only and ``TRAIN_TEMPLATES`` never there,
so that evaluation does not reward sentences the generator has memorized.

Contents are keyed by their bare name (Bandai's "dataset-2_wave-left-hand" and the file name part
"wave-left-hand" are both "wave-left-hand"; DeepMimic's "humanoid3d_backflip" is "backflip").
An unknown label still gets a text, built from its words.
"""

from __future__ import annotations

import hashlib
import re

import numpy as np

# content → (present tense, -ing form) action phrases for "a person ..."
CONTENT_PHRASES: dict[str, tuple[tuple[str, str], ...]] = {
    "walk": (
        ("walks forward", "walking forward"),
        ("walks straight ahead", "walking straight ahead"),
        ("takes a walk forward", "taking a walk forward"),
        ("strolls forward", "strolling forward"),
    ),
    "run": (
        ("runs forward", "running forward"),
        ("jogs straight ahead", "jogging straight ahead"),
        ("runs in a straight line", "running in a straight line"),
    ),
    "dash": (
        ("sprints forward", "sprinting forward"),
        ("dashes ahead", "dashing ahead"),
        ("breaks into a fast sprint", "breaking into a fast sprint"),
    ),
    "walk-back": (
        ("walks backwards", "walking backwards"),
        ("steps backward", "stepping backward"),
        ("walks back without turning around", "walking back without turning around"),
    ),
    "walk-left": (
        ("walks to the left", "walking to the left"),
        ("moves to the left on foot", "moving to the left on foot"),
        ("walks toward the left", "walking toward the left"),
    ),
    "walk-right": (
        ("walks to the right", "walking to the right"),
        ("moves to the right on foot", "moving to the right on foot"),
        ("walks toward the right", "walking toward the right"),
    ),
    "walk-turn-left": (
        ("walks and turns left", "walking and turning left"),
        ("walks forward, then turns to the left", "walking forward, then turning to the left"),
        ("makes a left turn while walking", "making a left turn while walking"),
    ),
    "walk-turn-right": (
        ("walks and turns right", "walking and turning right"),
        ("walks forward, then turns to the right", "walking forward, then turning to the right"),
        ("makes a right turn while walking", "making a right turn while walking"),
    ),
    "bow": (
        ("bows", "bowing"),
        ("takes a bow", "taking a bow"),
        ("bends forward in a bow", "bending forward in a bow"),
    ),
    "bye": (
        ("waves goodbye", "waving goodbye"),
        ("waves a hand to say bye", "waving a hand to say bye"),
        ("says goodbye with a wave", "saying goodbye with a wave"),
    ),
    "byebye": (
        ("waves bye-bye", "waving bye-bye"),
        ("keeps waving goodbye", "waving goodbye again and again"),
        ("waves farewell", "waving farewell"),
    ),
    "guide": (
        ("shows the way with a gesture of the arm", "showing the way with a gesture of the arm"),
        ("guides someone with a hand gesture", "guiding someone with a hand gesture"),
        ("points the way", "pointing the way"),
    ),
    "respond": (
        ("responds to someone", "responding to someone"),
        ("answers someone with a gesture", "answering someone with a gesture"),
        ("reacts as if replying to a call", "reacting as if replying to a call"),
    ),
    "call": (
        ("calls out to someone", "calling out to someone"),
        ("calls someone over", "calling someone over"),
        ("hails someone", "hailing someone"),
    ),
    "punch": (
        ("throws a punch", "throwing a punch"),
        ("punches forward", "punching forward"),
        ("strikes with a fist", "striking with a fist"),
    ),
    "kick": (
        ("kicks", "kicking"),
        ("kicks with one leg", "kicking with one leg"),
        ("delivers a kick", "delivering a kick"),
    ),
    "slash": (
        ("slashes with a sword", "slashing with a sword"),
        ("swings a blade", "swinging a blade"),
        ("cuts through the air with a sword", "cutting through the air with a sword"),
    ),
    "dance-long": (
        ("dances", "dancing"),
        ("performs a long dance", "performing a long dance"),
        ("dances a whole routine", "dancing a whole routine"),
    ),
    "dance-short": (
        ("dances briefly", "dancing briefly"),
        ("does a short dance", "doing a short dance"),
        ("performs a few dance moves", "performing a few dance moves"),
    ),
    "wave-both-hands": (
        ("waves both hands", "waving both hands"),
        ("waves with both hands", "waving with both hands"),
        ("waves with both arms", "waving with both arms"),
    ),
    "wave-left-hand": (
        ("waves with the left hand", "waving with the left hand"),
        ("waves the left hand", "waving the left hand"),
        ("lifts the left hand and waves", "lifting the left hand and waving"),
    ),
    "wave-right-hand": (
        ("waves with the right hand", "waving with the right hand"),
        ("waves the right hand", "waving the right hand"),
        ("lifts the right hand and waves", "lifting the right hand and waving"),
    ),
    "raise-up-both-hands": (
        ("raises both hands", "raising both hands"),
        ("lifts both arms up", "lifting both arms up"),
        ("puts both hands up in the air", "putting both hands up in the air"),
    ),
    "raise-up-left-hand": (
        ("raises the left hand", "raising the left hand"),
        ("lifts the left arm up", "lifting the left arm up"),
        ("puts the left hand up", "putting the left hand up"),
    ),
    "raise-up-right-hand": (
        ("raises the right hand", "raising the right hand"),
        ("lifts the right arm up", "lifting the right arm up"),
        ("puts the right hand up", "putting the right hand up"),
    ),
    # DeepMimic
    "jump": (
        ("jumps", "jumping"),
        ("jumps forward", "jumping forward"),
        ("leaps", "leaping"),
    ),
    "spin": (
        ("spins around", "spinning around"),
        ("turns around in place", "turning around in place"),
        ("does a full spin", "doing a full spin"),
    ),
    "spinkick": (
        ("does a spinning kick", "doing a spinning kick"),
        ("spins and kicks", "spinning and kicking"),
        ("kicks while turning around", "kicking while turning around"),
    ),
    "backflip": (
        ("does a backflip", "doing a backflip"),
        ("flips backwards", "flipping backwards"),
        ("jumps into a back somersault", "jumping into a back somersault"),
    ),
    "cartwheel": (
        ("does a cartwheel", "doing a cartwheel"),
        ("turns a cartwheel", "turning a cartwheel"),
        ("wheels sideways over the hands", "wheeling sideways over the hands"),
    ),
    "crawl": (
        ("crawls on all fours", "crawling on all fours"),
        ("crawls forward", "crawling forward"),
        ("moves forward on hands and knees", "moving forward on hands and knees"),
    ),
    "roll": (
        ("rolls on the ground", "rolling on the ground"),
        ("does a forward roll", "doing a forward roll"),
        ("tumbles over", "tumbling over"),
    ),
    "dance_a": (
        ("dances", "dancing"),
        ("does a dance", "doing a dance"),
        ("moves to a beat", "moving to a beat"),
    ),
    "dance_b": (
        ("dances energetically", "dancing energetically"),
        ("performs a dance", "performing a dance"),
        ("dances with big moves", "dancing with big moves"),
    ),
    "getup_facedown": (
        ("gets up from lying face down", "getting up from lying face down"),
        ("stands up from the floor, starting on the belly", "standing up from the floor, starting on the belly"),
        ("rises from a face-down position", "rising from a face-down position"),
    ),
    "getup_faceup": (
        ("gets up from lying on the back", "getting up from lying on the back"),
        ("stands up from the floor, starting on the back", "standing up from the floor, starting on the back"),
        ("rises from a face-up position", "rising from a face-up position"),
    ),
}

# style → manner phrases appended to the action ("" = say nothing about the style); a leading
# comma is kept, a phrase without one follows after a space
STYLE_PHRASES: dict[str, tuple[str, ...]] = {
    "normal": ("", "", "", " in a relaxed way", " normally"),
    "happy": (", looking happy", " in a cheerful mood", " happily", ", full of joy"),
    "sad": (", looking sad", " sadly", " in a gloomy mood", ", downcast"),
    "angry": (", looking angry", " angrily", " in a furious mood", ", full of rage"),
    "proud": (" proudly", ", chest out with pride", ", looking proud", " in a self-important way"),
    "not-confident": (" timidly", ", lacking confidence", " hesitantly", ", looking unsure"),
    "masculinity": (" in a masculine way", ", with a manly bearing", " in a strong, masculine manner"),
    "masculine": (" in a masculine way", ", with a manly bearing", " in a strong, masculine manner"),
    "feminine": (" in a feminine way", ", with a graceful feminine manner", " elegantly, in a feminine style"),
    "childish": (" like a child", " in a childish way", ", as playful as a kid"),
    "children": (" like a child", " in a childish way", ", as playful as a kid"),
    "youthful": (" youthfully", ", full of youthful energy", " like a young person"),
    "old": (" like an old person", ", moving stiffly with age", " like an elderly man"),
    "elderly": (" like an elderly person", ", moving stiffly with age", " slowly, like an old person"),
    "tired": (", looking tired", " wearily", ", worn out"),
    "exhausted": (", looking exhausted", " as if completely worn out", ", out of energy"),
    "active": (" energetically", " in an active, lively way", ", full of energy"),
    "musical": (" theatrically, like in a musical", " in a musical style", ", as if performing on a stage"),
    "giant": (" like a giant", ", with heavy, giant steps", " like a huge, heavy creature"),
    "chimpira": (" like a street thug", " with a swaggering, thuggish attitude", ", acting like a punk"),
}

# style → the "mood" keyword of the generator's conditions
MOODS: dict[str, str] = {
    "normal": "neutral", "happy": "happy", "sad": "sad", "angry": "angry", "proud": "proud",
    "not-confident": "unsure", "masculinity": "masculine", "masculine": "masculine",
    "feminine": "feminine", "childish": "childish", "children": "childish", "youthful": "youthful",
    "old": "old", "elderly": "elderly", "tired": "tired", "exhausted": "exhausted",
    "active": "energetic", "musical": "theatrical", "giant": "heavy", "chimpira": "thuggish",
}

# {act}: present-tense action, {ing}: -ing action, {manner}: manner phrase (may be empty),
# {Manner}: the manner phrase fronted and capitalized (templates using it need a non-empty one)
TRAIN_TEMPLATES: tuple[str, ...] = (
    "a person {act}{manner}.",
    "someone {act}{manner}.",
    "the person {act}{manner}.",
    "a character {act}{manner}.",
    "{Manner}, a person {act}.",
    "a person is {ing}{manner}.",
)
TEST_TEMPLATES: tuple[str, ...] = (
    "here someone is {ing}{manner}.",
    "the motion shows a person {ing}{manner}.",
    "{Manner}, someone {act}.",
    "an actor {act}{manner}.",
)

TEXTS_PER_CLIP = 5


def bare_label(label: str) -> str:
    """'dataset-2_wave-left-hand' -> 'wave-left-hand', 'humanoid3d_backflip' -> 'backflip'."""
    return re.sub(r"^(dataset-\d+|humanoid3d)_", "", label.strip())


def _fallback_action(content: str) -> tuple[str, str]:
    words = re.sub(r"[-_]+", " ", content).strip() or "something"
    return (f"performs a {words} motion", f"performing a {words} motion")


def _seed(key: str) -> int:
    return int.from_bytes(hashlib.sha1(key.encode()).digest()[:8], "little")


def _fill(template: str, action: tuple[str, str], manner: str) -> str:
    fronted = manner.lstrip(", ").strip()
    text = template.format(act=action[0], ing=action[1], manner=manner,
                           Manner=fronted[:1].upper() + fronted[1:])
    return text[:1].upper() + text[1:] if template.startswith("{Manner}") else text


def clip_texts(content: str, style: str | None, key: str, test: bool,
               count: int = TEXTS_PER_CLIP) -> list[str]:
    """``count`` distinct sentences for a clip (fewer if the tables cannot make that many).

    ``key`` seeds the choice (the clip's name); ``test`` picks the test-only templates.
    """
    content, style = bare_label(content), bare_label(style) if style else None
    actions = CONTENT_PHRASES.get(content) or (_fallback_action(content),)
    manners = STYLE_PHRASES.get(style, ("",)) if style else ("",)
    templates = TEST_TEMPLATES if test else TRAIN_TEMPLATES
    combos = [(t, a, m) for t in templates for a in actions for m in manners
              if m or "{Manner}" not in t]
    rng = np.random.default_rng(_seed(key))
    out: list[str] = []
    for i in rng.permutation(len(combos)):
        text = _fill(*combos[i])
        if text not in out:
            out.append(text)
        if len(out) == count:
            break
    return out


def mood(style: str | None) -> str:
    """The mood keyword of a style label ("" when the clip has no style: masked in training)."""
    if not style:
        return ""
    style = bare_label(style)
    return MOODS.get(style, re.sub(r"[-_]+", " ", style))
