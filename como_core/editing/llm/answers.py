"""Strict parsers of the LLM's answers: each returns the parsed values or raises AnswerError.

Only a reply that is exactly the requested JSON object (optionally inside one ```json fence and
nothing else) with exactly the requested keys and valid values is accepted; any other text in
or around it, extra keys included, makes it invalid. AnswerError messages are ours, fit to send
back to the LLM: they count unexpected keys and name ranges, never quote the answer.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

from ...codebook import Codebook
from ...skeleton import BODY_PARTS
from ..plan import EditNotUnderstood, Goal, JointGoal, MeasureGoal, PoseGoal, RootGoal
from . import schemas

MAX_ANSWER_CHARS = 20_000      # longer answers are rejected unread
MAX_GOALS = 4


class AnswerError(ValueError):
    """One answer was unusable; the message says why, in words fit to send back to the LLM."""


_FENCE = re.compile(r"```(?:json)?[ \t]*\n?(.*?)\n?[ \t]*```", re.DOTALL | re.IGNORECASE)


def _no_duplicates(pairs):
    keys = [k for k, _ in pairs]
    if len(set(keys)) != len(keys):
        raise AnswerError("a key appears twice in the object")
    return dict(pairs)


def _no_constant(name):
    raise AnswerError(f"{name} is not a JSON number")


def parse_json_object(answer: str) -> dict:
    """The one JSON object that is the whole answer (or the whole of one ```json fence)."""
    if not isinstance(answer, str) or not answer.strip():
        raise AnswerError("the answer was empty")
    if len(answer) > MAX_ANSWER_CHARS:
        raise AnswerError(f"the answer is longer than {MAX_ANSWER_CHARS} characters")
    text = answer.strip()
    fenced = _FENCE.fullmatch(text)
    if fenced:
        text = fenced.group(1).strip()
    try:
        obj = json.loads(text, object_pairs_hook=_no_duplicates, parse_constant=_no_constant)
    except json.JSONDecodeError as e:
        where = "text after the JSON object" if e.msg == "Extra data" else e.msg
        raise AnswerError(f"the answer is not a single JSON object ({where} at line {e.lineno} "
                          f"column {e.colno}); send the object alone, with no other text") from None
    except (ValueError, RecursionError) as e:
        if isinstance(e, AnswerError):
            raise
        raise AnswerError("the answer is not a usable JSON object") from None
    if not isinstance(obj, dict):
        raise AnswerError(f"the answer is a JSON {type(obj).__name__}, not an object {{...}}")
    return obj


def _expect_keys(obj: dict, keys: tuple[str, ...]) -> None:
    missing = [k for k in keys if k not in obj]
    extra = len(set(obj) - set(keys))
    if missing or extra:
        # unexpected keys are counted, not quoted: answer text never goes back into a prompt
        problems = ([f"missing {', '.join(repr(k) for k in missing)}"] if missing else []) + (
            [f"{extra} unexpected key{'s' if extra > 1 else ''}"] if extra else [])
        raise AnswerError(f"{' and '.join(problems)}; the object must have exactly the "
                          f"key{'s' if len(keys) > 1 else ''} {', '.join(map(repr, keys))}")


def _integer(value: Any, what: str) -> int:
    if type(value) is not int:                    # bool, float, str, None all rejected
        kind = "true/false" if isinstance(value, bool) else type(value).__name__
        raise AnswerError(f"{what} must be a whole number, got a {kind}")
    return value


def _integer_list(value: Any, what: str) -> list[int]:
    if not isinstance(value, list):
        raise AnswerError(f"{what} must be a JSON list of whole numbers")
    return [_integer(v, f"{what}[{i}]") for i, v in enumerate(value)]


def parse_frames(answer: str, length: int) -> tuple[int, int]:
    obj = parse_json_object(answer)
    _expect_keys(obj, ("start", "end"))
    start, end = _integer(obj["start"], '"start"'), _integer(obj["end"], '"end"')
    check_window((start, end), length, AnswerError)
    return start, end


def check_window(window, length: int, error: type[Exception] = EditNotUnderstood):
    start, end = window
    if start < 0:
        raise error(f"start {start} is before the first step (0)")
    if end > length:
        raise error(f"end {end} is past the motion: it has {length} steps, so end is at most "
                    f"{length} (end is one past the last changed step)")
    if start >= end:
        raise error(f"start {start} must be smaller than end {end} (the range is [start, end), "
                    f"at least one step)")
    return int(start), int(end)


def _expect_some_keys(obj: dict, required: tuple[str, ...], optional: tuple[str, ...]) -> None:
    """Like _expect_keys, where ``optional`` keys may be left out (answers in plain JSON)."""
    _expect_keys({k: v for k, v in obj.items() if k not in optional or k in required},
                 required)


@lru_cache(maxsize=4)
def _category_names(codebook: Codebook) -> dict[str, int]:
    return {schemas.compact_name(c).lower(): c.id for c in codebook.categories}


def _category_id(value: Any, codebook: Codebook, what: str) -> int:
    """A category by its compact name (schemas.compact_name) or, from plain JSON, its id."""
    if isinstance(value, str):
        cid = _category_names(codebook).get(" ".join(value.split()).lower())
        if cid is None:
            raise AnswerError(f"{what} is not one of the category names listed")
        return cid
    cid = _integer(value, what)
    if not 0 <= cid < codebook.num_categories:
        raise AnswerError(f"category {cid} does not exist; ids are 0 to "
                          f"{codebook.num_categories - 1}")
    return cid


def _names(value: Any, allowed: tuple[str, ...], what: str) -> tuple[str, ...]:
    if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
        raise AnswerError(f"{what} must be a JSON list of strings")
    out = []
    for v in value:
        name = " ".join(v.split()).lower()
        if name not in allowed:
            raise AnswerError(f"{what} has a name that is not one of: {', '.join(allowed)}")
        if name not in out:
            out.append(name)
    return tuple(out)


def parse_parts(answer: str) -> tuple[str, ...]:
    obj = parse_json_object(answer)
    _expect_keys(obj, ("parts",))
    parts = _names(obj["parts"], schemas.PARTS, '"parts"')
    if not parts:
        raise AnswerError("the list of parts is empty; name at least one")
    return parts


def _number(value: Any, what: str, lo: float, hi: float, nullable: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise AnswerError(f"{what} must be a number" + (" or null" if nullable else ""))
    if not lo <= value <= hi:
        raise AnswerError(f"{what} = {value:g} is outside {lo:g} to {hi:g}")
    return float(value)


def _optional_number(value: Any, what: str, lo: float, hi: float) -> float | None:
    return None if value is None else _number(value, what, lo, hi, nullable=True)


# the largest margin a measure goal may ask for, by its category's unit
MAX_MARGIN = {"degrees": 90.0, "m": 1.0, "m/s": 3.0, "degrees/s": 180.0}


def _joint_goal(value: dict, codebook: Codebook, window, what: str) -> JointGoal:
    _expect_keys(value, ("kind", "joint", "target", "within", "offset"))
    joint, target, offset = value["joint"], value["target"], value["offset"]
    if joint not in schemas.JOINTS:
        raise AnswerError(f"{what}: joint must be one of {', '.join(schemas.JOINTS)}")
    if target not in schemas.TARGETS:
        raise AnswerError(f"{what}: target must be a joint name or one of "
                          f"{', '.join(schemas.TARGETS[len(schemas.JOINTS):])}")
    if not isinstance(offset, list) or len(offset) != 3:
        raise AnswerError(f"{what}: offset must be a list of 3 numbers [x, y, z]")
    return JointGoal(joint, target, window,
                     _number(value["within"], f"{what}: within", 0.01, 1.0),
                     (_number(offset[0], f"{what}: offset", -1.5, 1.5),
                      _number(offset[1], f"{what}: offset", -1.5, 1.5),
                      _number(offset[2], f"{what}: offset", -1.5, 1.5)))


def _root_goal(value: dict, codebook: Codebook, window, what: str) -> RootGoal:
    _expect_keys(value, ("kind", "max_speed", "min_speed", "plant_feet"))
    low = _optional_number(value["min_speed"], f"{what}: min_speed", 0.0, 12.0)
    high = _optional_number(value["max_speed"], f"{what}: max_speed", 0.0, 12.0)
    if low is not None and high is not None and low > high:
        raise AnswerError(f"{what}: min_speed is above max_speed")
    if type(value["plant_feet"]) is not bool:
        raise AnswerError(f"{what}: plant_feet must be true or false")
    return RootGoal(window, high, low, value["plant_feet"])


def _measure_goal(value: dict, codebook: Codebook, window, what: str) -> MeasureGoal:
    _expect_keys(value, ("kind", "category", "direction", "margin"))
    cid = _category_id(value["category"], codebook, f"{what}: category")
    if type(value["direction"]) is not int or value["direction"] not in (1, -1):
        raise AnswerError(f"{what}: direction must be 1 (more) or -1 (less)")
    unit = codebook.categories[cid].type.unit
    margin = _number(value["margin"], f"{what}: margin", 0.0, MAX_MARGIN.get(unit, 1.0))
    return MeasureGoal(cid, window, value["direction"], margin)


def _pose_goal(value: dict, codebook: Codebook, window, what: str) -> PoseGoal:
    """Parts that play the source (mirrored, or held as at one step of it up to the window's
    end: "instead", "only")."""
    _expect_keys(value, ("kind", "parts", "mirror", "hold_step", "within"))
    parts, hold = value["parts"], value["hold_step"]
    if not isinstance(parts, list) or not parts or any(p not in BODY_PARTS for p in parts):
        raise AnswerError(f"{what}: parts must be a list of {', '.join(BODY_PARTS)}")
    if len(set(parts)) != len(parts):
        raise AnswerError(f"{what}: parts names one twice")
    if type(value["mirror"]) is not bool:
        raise AnswerError(f"{what}: mirror must be true or false")
    if hold is not None and (type(hold) is not int or not 0 <= hold < window[1]):
        raise AnswerError(f"{what}: hold_step must be null or a step from 0 to {window[1] - 1}")
    return PoseGoal(tuple(parts), window, value["mirror"], hold,
                    _number(value["within"], f"{what}: within", 0.01, 0.5))


# "kind" of an answer's goal → its parser (the kinds of schemas.GOAL_KINDS)
GOAL_PARSERS: dict[str, Callable[..., Goal]] = {"joint": _joint_goal, "root": _root_goal,
                                                "measure": _measure_goal, "pose": _pose_goal}


def parse_goal(value: Any, codebook: Codebook, window: tuple[int, int], what: str) -> Goal:
    """One goal of an answer (schemas.goal_schemas) → plan.py's goal over the edit's window."""
    if not isinstance(value, dict) or value.get("kind") not in GOAL_PARSERS:
        raise AnswerError(f"{what} must be an object whose \"kind\" is one of "
                          f"{', '.join(GOAL_PARSERS)}")
    return GOAL_PARSERS[value["kind"]](value, codebook, window, what)


@dataclass(frozen=True)
class Choice:
    """The categories question's answer."""

    categories: tuple[int, ...]
    parts: tuple[str, ...] = ()
    goals: tuple[Goal, ...] = ()


def parse_categories(answer: str, codebook: Codebook, max_categories: int,
                     window: tuple[int, int] = (0, 1)) -> Choice:
    """Categories by name (or id), and optionally the parts and goals (schemas.py)."""
    obj = parse_json_object(answer)
    _expect_some_keys(obj, ("categories",), ("parts", "goals"))
    if not isinstance(obj["categories"], list):
        raise AnswerError('"categories" must be a JSON list of category names')
    ids = [_category_id(v, codebook, f'"categories"[{i}]')
           for i, v in enumerate(obj["categories"])]
    goals_in = obj.get("goals", [])
    if not isinstance(goals_in, list):
        raise AnswerError('"goals" must be a JSON list (empty when there is none)')
    if not ids and not goals_in:
        raise AnswerError("the list of categories is empty; name at least one")
    if len(ids) > max_categories:
        raise AnswerError(f"{len(ids)} categories listed, at most {max_categories} allowed")
    if len(set(ids)) != len(ids):
        twice = next(c for c in ids if ids.count(c) > 1)
        raise AnswerError(f"category {schemas.compact_name(codebook.categories[twice])!r} "
                          f"is listed twice")
    if len(goals_in) > MAX_GOALS:
        raise AnswerError(f"{len(goals_in)} goals given, at most {MAX_GOALS} allowed")
    goals = tuple(parse_goal(g, codebook, window, f'"goals"[{i}]')
                  for i, g in enumerate(goals_in))
    parts = _names(obj.get("parts", []), schemas.PARTS, '"parts"')
    return Choice(tuple(sorted(ids)), parts, goals)


def parse_codes(answer: str, codebook: Codebook, category_id: int, n: int) -> list[int]:
    """The answer's code ids → levels of that category (exactly n of them)."""
    cat = codebook.categories[category_id]
    lo, hi = cat.offset, cat.offset + cat.size - 1
    obj = parse_json_object(answer)
    _expect_keys(obj, ("codes",))
    ids = _integer_list(obj["codes"], '"codes"')
    if len(ids) != n:
        raise AnswerError(f"{len(ids)} codes given, but the span has {n} steps: give exactly "
                          f"{n} ids")
    for i, code in enumerate(ids):
        if not lo <= code <= hi:
            if 0 <= code < codebook.num_codes:
                owner = int(codebook.code_category[code])
                why = f"is a code of category {owner}, not of category {category_id}"
            else:
                why = "is not a code id"
            raise AnswerError(f"codes[{i}] = {code} {why}; use only ids {lo} to {hi}")
    return [code - cat.offset for code in ids]
