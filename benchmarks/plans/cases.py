"""The edit benchmark's cases: edit types, targets, which clips suit which instruction.

A case is one instruction, its edit type and the content labels of the test clips it makes sense
on; ``pick_clips`` chooses clips deterministically (by a hash of instruction and clip name).
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass

KINDS = ("body part", "speed", "add/remove action", "style/mood")
TARGETS = {"adherence": 0.90, "preservation": 0.95, "time_ms": 100.0}

_WAVE = ("wave-left-hand", "wave-right-hand", "wave-both-hands", "bye", "byebye")
_RAISE = ("raise-up-left-hand", "raise-up-right-hand", "raise-up-both-hands")
_WALK = ("walk", "walk-turn-left", "walk-turn-right", "walk-right", "walk-back")
# Content labels of the clips a case suits; None: any clip.
CLIP_GROUPS: dict[str, tuple[str, ...] | None] = {
    "walk": _WALK, "run": ("run",), "gait": _WALK + ("run",), "wave": _WAVE,
    "wave-left": ("wave-left-hand", "wave-both-hands"), "raise": _RAISE,
    "raise-left": ("raise-up-left-hand",), "raise-right": ("raise-up-right-hand",),
    "arm": _WAVE + _RAISE + ("call", "guide"), "bow": ("bow",), "any": None,
}


@dataclass(frozen=True)
class EditCase:
    instruction: str
    kind: str            # one of KINDS
    suits: str           # a key of CLIP_GROUPS
    min_steps: int = 0   # clips at least this long (time phrases in seconds; 5 steps a second)


C = EditCase
CASES: tuple[EditCase, ...] = (
    # body-part modification
    C("keep both knees deeply bent", "body part", "walk"),
    C("raise the right arm higher", "body part", "arm"),
    C("bend the left elbow more", "body part", "arm"),
    C("spread the feet wider", "body part", "walk"),
    C("straighten the arms", "body part", "wave"),
    C("move the left hand closer to the right shoulder", "body part", "arm"),
    C("put the right hand above the head", "body part", "walk"),
    C("lean forward", "body part", "walk"),
    C("bend the right knee more at the end", "body part", "gait"),
    C("keep the left arm straight", "body part", "wave-left"),
    C("lower the left hand", "body part", "raise-left"),
    C("bend both elbows slightly in the first half", "body part", "arm"),
    C("straighten the legs", "body part", "run"),
    # speed
    C("walk faster at the start", "speed", "walk"),
    C("walk slower at the end", "speed", "walk"),
    C("bend down slower", "speed", "bow"),
    C("twice as fast", "speed", "any"),
    C("3 times slower in the middle", "speed", "any"),
    C("run slightly faster", "speed", "run"),
    C("half speed for the first 2 seconds", "speed", "any", 15),
    C("wave slower", "speed", "wave"),
    C("raise the left hand faster", "speed", "raise-left"),
    C("run faster in the second half", "speed", "run"),
    C("speed up after 2 seconds", "speed", "gait", 15),
    C("slow down halfway", "speed", "arm"),
    C("wave twice as fast", "speed", "wave"),
    # adding or removing an action
    C("raise the left hand at the end", "add/remove action", "walk"),
    C("wave the right hand for 2 seconds", "add/remove action", "walk", 15),
    C("clap in the middle", "add/remove action", "walk"),
    C("jump at the end", "add/remove action", "walk"),
    C("squat at the start", "add/remove action", "wave"),
    C("kick with the right leg in the middle", "add/remove action", "wave"),
    C("wave the left hand halfway", "add/remove action", "raise-right"),
    C("stop waving halfway", "add/remove action", "wave"),
    C("don't wave at the start", "add/remove action", "wave"),
    C("stop walking at the end", "add/remove action", "walk"),
    C("stop moving the left arm after 3 seconds", "add/remove action", "wave-left", 20),
    C("stop raising the right hand halfway", "add/remove action", "raise-right"),
    C("don't move the legs in the first half", "add/remove action", "wave"),
    # style or mood
    C("more energetic", "style/mood", "walk"),
    C("walk tiredly", "style/mood", "walk"),
    C("wave more calmly", "style/mood", "wave"),
    C("walk angrily", "style/mood", "walk"),
    C("walk cautiously", "style/mood", "walk"),
    C("less energetic", "style/mood", "run"),
    C("swing the arms more", "style/mood", "walk"),
    C("wave sadly", "style/mood", "wave"),
    C("more cheerful", "style/mood", "raise"),
    C("move gently", "style/mood", "arm"),
    C("swing the arms less", "style/mood", "walk"),
    C("excited at the end", "style/mood", "any"),
    C("sluggish in the second half", "style/mood", "walk"),
)
del C


def pick_clips(split, case: EditCase, n: int) -> list[int]:
    """Up to n clip indices of the split that suit the case (deterministic)."""
    labels = CLIP_GROUPS[case.suits]
    fits = [i for i, r in enumerate(split.clips) if split.steps[i] >= max(case.min_steps, 2)
            and (labels is None or r.get("content") in labels)]

    def key(i):
        return hashlib.sha1(f"{case.instruction}\0{split.clips[i]['name']}".encode()).digest()
    return sorted(fits, key=key)[:n]


# ---------------------------------------------------------------------------------- scoring
# How each length-changing operation moves steps: (source step per output step, -1 for a new
# one; retimed) → the same after the operation. The others keep every step where it is.


def variant(method: str, complete: bool) -> str:
    """The report's key of a splice method and completion mode: "crossfade", "crossfade, no
    completion"."""
    return method if complete else f"{method}, no completion"
