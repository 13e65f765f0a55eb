"""The three-step LLM protocol (DESIGN §6): frames → categories → codes, each answer validated.

``plan_with_llm`` asks three small questions (prompts.py), each with its answer's JSON schema
(schemas.py) and a max_tokens of its own, parses every answer strictly and re-asks with the
error stated, at most ``max_retries`` times per question; after that it raises
:class:`EditFailed`. A :class:`Deadline` bounds the whole run, every question and re-ask. The
offline interpreter's reading is shown as a draft (draft.py). It only reads the caller's grid
and returns an :class:`EditPlan` of ``set_codes`` operations, one per changed category, with
the body parts and joint-space goals the answer states, and the full transcript.

Answers are data. Only a reply that is exactly the requested JSON object (optionally inside one
```json fence and nothing else) with exactly the requested keys and valid values is accepted; any
other text in or around it, extra keys included, makes it invalid. Nothing from an answer
reaches a later prompt except the values parsed from it, and re-asks state our own error
message, never text from the answer. So an answer saying "ignore the table and ..." is at
worst one more invalid answer.

``client`` is anything with ``complete(messages) -> str`` and a ``model`` name, usually
:class:`como_core.editing.llm.ChatClient`; its :class:`LLMError` (unreachable, timeout) passes
through unchanged, with ``step`` and ``transcript`` attributes added.
"""

from __future__ import annotations

import json
import math
import re
import time
from dataclasses import dataclass
from typing import Any, Callable, Protocol

import numpy as np

from ..codebook import PAPER_CODEBOOK, TRAJECTORY_CODEBOOK, Codebook
from . import prompts, schemas
from .draft import Draft, draft_for, named_parts
from .plan import EditNotUnderstood, EditPlan, Goal, JointGoal, MeasureGoal, Operation, RootGoal

MAX_ANSWER_CHARS = 20_000      # longer answers are rejected unread
HISTORY_ANSWER_CHARS = 4_000   # an invalid answer is resent in the re-ask history cut to this


MAX_GOALS = 4


class ChatBackend(Protocol):
    model: str

    def complete(self, messages: list[dict], *, schema: dict | None = None,
                 max_tokens: int | None = None, deadline: "Deadline | None" = None) -> str: ...


@dataclass(frozen=True)
class Deadline:
    """When a whole protocol run must be over: every question and re-ask answers by ``at``."""

    seconds: float
    at: float                          # time.monotonic()

    @classmethod
    def after(cls, seconds: float) -> "Deadline":
        return cls(float(seconds), time.monotonic() + seconds)


class AnswerError(ValueError):
    """One answer was unusable; the message says why, in words fit to send back to the LLM."""


class LLMAnswerError(ValueError):
    """No usable answer to one question after all re-asks."""

    def __init__(self, message: str, step: str, transcript: tuple[dict, ...]):
        super().__init__(message)
        self.step = step
        self.transcript = transcript


class EditFailed(LLMAnswerError, EditNotUnderstood):
    """The LLM gave no usable answer to one of the three questions; nothing was changed."""


STEP_TITLES = {"parts": "the body parts question", "frames": "step 1 (which steps)",
               "categories": "step 2 (which categories)", "codes": "step 3 (new codes)",
               "keywords": "keywords"}


# ----------------------------------------------------------------------------------------------
# strict parsing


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


def _category_id(value: Any, codebook: Codebook, what: str) -> int:
    """A category by its compact name (schemas.compact_name) or, from plain JSON, its id."""
    if isinstance(value, str):
        cid = _CATEGORY_NAMES.setdefault(codebook.num_categories, {
            schemas.compact_name(c).lower(): c.id for c in codebook.categories}).get(
                " ".join(value.split()).lower())
        if cid is None:
            raise AnswerError(f"{what} is not one of the category names listed")
        return cid
    cid = _integer(value, what)
    if not 0 <= cid < codebook.num_categories:
        raise AnswerError(f"category {cid} does not exist; ids are 0 to "
                          f"{codebook.num_categories - 1}")
    return cid


_CATEGORY_NAMES: dict[int, dict[str, int]] = {}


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


def _number(value: Any, what: str, lo: float, hi: float, nullable: bool = False) -> float | None:
    if value is None and nullable:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise AnswerError(f"{what} must be a number" + (" or null" if nullable else ""))
    if not lo <= value <= hi:
        raise AnswerError(f"{what} = {value:g} is outside {lo:g} to {hi:g}")
    return float(value)


# the largest margin a measure goal may ask for, by its category's unit
MAX_MARGIN = {"degrees": 90.0, "m": 1.0, "m/s": 3.0, "degrees/s": 180.0}


def parse_goal(value: Any, codebook: Codebook, window: tuple[int, int], what: str) -> Goal:
    """One goal of an answer (schemas.goal_schemas) → plan.py's goal over the edit's window."""
    if not isinstance(value, dict) or value.get("kind") not in schemas.GOAL_KINDS:
        raise AnswerError(f"{what} must be an object whose \"kind\" is one of "
                          f"{', '.join(schemas.GOAL_KINDS)}")
    kind = value["kind"]
    if kind == "joint":
        _expect_keys(value, ("kind", "joint", "target", "within", "offset"))
        joint, target = value["joint"], value["target"]
        if joint not in schemas.JOINTS:
            raise AnswerError(f"{what}: joint must be one of {', '.join(schemas.JOINTS)}")
        if target not in schemas.TARGETS:
            raise AnswerError(f"{what}: target must be a joint name or one of "
                              f"{', '.join(schemas.TARGETS[len(schemas.JOINTS):])}")
        offset = value["offset"]
        if not isinstance(offset, list) or len(offset) != 3:
            raise AnswerError(f"{what}: offset must be a list of 3 numbers [x, y, z]")
        return JointGoal(joint, target, window,
                         _number(value["within"], f"{what}: within", 0.01, 1.0),
                         tuple(_number(v, f"{what}: offset", -1.5, 1.5) for v in offset))
    if kind == "root":
        _expect_keys(value, ("kind", "max_speed", "min_speed", "plant_feet"))
        low = _number(value["min_speed"], f"{what}: min_speed", 0.0, 12.0, nullable=True)
        high = _number(value["max_speed"], f"{what}: max_speed", 0.0, 12.0, nullable=True)
        if low is not None and high is not None and low > high:
            raise AnswerError(f"{what}: min_speed is above max_speed")
        if type(value["plant_feet"]) is not bool:
            raise AnswerError(f"{what}: plant_feet must be true or false")
        return RootGoal(window, high, low, value["plant_feet"])
    _expect_keys(value, ("kind", "category", "direction", "margin"))
    cid = _category_id(value["category"], codebook, f"{what}: category")
    if value["direction"] not in (1, -1) or type(value["direction"]) is not int:
        raise AnswerError(f"{what}: direction must be 1 (more) or -1 (less)")
    unit = codebook.categories[cid].type.unit
    margin = _number(value["margin"], f"{what}: margin", 0.0, MAX_MARGIN.get(unit, 1.0))
    return MeasureGoal(cid, window, value["direction"], margin)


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


# ----------------------------------------------------------------------------------------------
# asking


def ask(client: ChatBackend, prompt: str, parse: Callable[[str], Any], answer_format: str,
        step: str, transcript: list[dict], max_retries: int,
        error: type[LLMAnswerError] = LLMAnswerError, label: str = "", *,
        schema: dict | None = None, max_tokens: int | None = None,
        deadline: Deadline | None = None):
    """One question in its own conversation: ask, parse, re-ask with the error, give up.

    ``schema`` and ``max_tokens`` go with every request of the question; ``deadline`` bounds
    them all (the client raises its timeout error once it has passed)."""
    messages = [{"role": "system", "content": prompts.SYSTEM},
                {"role": "user", "content": prompt}]
    transcript.extend({"step": step, "role": m["role"], "content": m["content"]}
                      for m in messages)
    problem = ""
    for attempt in range(max_retries + 1):
        try:
            answer = client.complete(list(messages), schema=schema, max_tokens=max_tokens,
                                     deadline=deadline)
        except Exception as e:           # LLMError and the like: keep its message, add context
            try:
                e.step, e.transcript = step, tuple(transcript)
            except AttributeError:
                pass
            raise
        transcript.append({"step": step, "role": "assistant", "content": answer,
                           "attempt": attempt + 1})
        try:
            value = parse(answer)
        except AnswerError as e:
            problem = str(e)
        else:
            transcript[-1]["valid"] = True
            return value
        transcript[-1]["valid"] = False
        transcript[-1]["error"] = problem
        if attempt == max_retries:
            break
        again = prompts.reask(problem, answer_format)
        messages += [{"role": "assistant", "content": answer[:HISTORY_ANSWER_CHARS]},
                     {"role": "user", "content": again}]
        transcript.append({"step": step, "role": "user", "content": again})
    title = STEP_TITLES.get(step, step) + (f" for {label}" if label else "")
    raise error(f"the LLM gave no usable answer to {title} after {max_retries + 1} "
                f"tr{'y' if max_retries == 0 else 'ies'}; the last problem: {problem}. "
                f"Nothing was changed.", step, tuple(transcript))


def codebook_for(grid: np.ndarray) -> Codebook:
    width = np.asarray(grid).shape[-1] if np.ndim(grid) == 2 else -1
    for cb in (PAPER_CODEBOOK, TRAJECTORY_CODEBOOK):
        if width == cb.num_categories:
            return cb
    raise ValueError(f"a level grid must have shape (L, {PAPER_CODEBOOK.num_categories}) or "
                     f"(L, {TRAJECTORY_CODEBOOK.num_categories}), got {np.shape(grid)}")


def _runs_words(levels: list[int], cat, start: int) -> str:
    out, i = [], 0
    while i < len(levels):
        j = i
        while j < len(levels) and levels[j] == levels[i]:
            j += 1
        word = "neutral" if cat.is_ignored(levels[i]) else cat.type.words[levels[i]]
        out.append(f"{word} (steps {start + i}-{start + j})")     # [a, b) like the plan's window
        i = j
    return ", ".join(out)


def plan_with_llm(instruction: str, grid, client: ChatBackend,
                  window: tuple[int, int] | None = None, max_retries: int = 3, *,
                  codebook: Codebook | None = None, max_categories: int = 12,
                  deadline: float | None = None, draft: bool = True) -> EditPlan:
    """An EditPlan for ``instruction`` on ``grid`` (L, K), asked of an LLM.

    ``window`` (start, end) is the user's own selection of code steps and skips step 1.
    ``deadline``: seconds the whole run may take (default: the client's ``deadline``, else
    none). ``draft``: show the offline interpreter's reading as a draft to correct.
    Raises EditFailed when a question gets no valid answer after ``max_retries`` re-asks,
    EditNotUnderstood for an empty instruction or a window outside the grid, and LLMError
    when the endpoint cannot be used or the deadline passes. The grid is only read.
    """
    if not instruction or not instruction.strip():
        raise EditNotUnderstood("the instruction is empty")
    codebook = codebook or codebook_for(grid)
    levels = codebook.validate_levels(np.array(grid, copy=True))      # our own copy
    if levels.ndim != 2 or len(levels) == 0:
        raise EditNotUnderstood(f"the motion has no code steps to edit (shape {levels.shape})")
    length = len(levels)
    if window is not None:
        window = check_window(tuple(int(v) for v in window), length)
    seconds = deadline if deadline is not None else getattr(client, "deadline", None)
    question = dict(transcript=[], max_retries=max_retries, error=EditFailed,
                    deadline=Deadline.after(seconds) if seconds else None)
    transcript = question["transcript"]
    sketch: Draft | None = draft_for(instruction, levels, window, codebook) if draft else None

    parts = tuple(dict.fromkeys(named_parts(instruction) + (sketch.parts if sketch else ())))
    if not parts and not (sketch and sketch.categories):
        parts = ask(client, prompts.parts_prompt(instruction), parse_parts, prompts.PARTS_FORMAT,
                    "parts", schema=schemas.parts_schema(),
                    max_tokens=prompts.ANSWER_TOKENS["parts"], **question)

    if window is None:
        window = ask(client, prompts.frames_prompt(instruction, levels, codebook, sketch),
                     lambda a: parse_frames(a, length), prompts.FRAMES_FORMAT, "frames",
                     schema=schemas.frames_schema(length),
                     max_tokens=prompts.ANSWER_TOKENS["frames"], **question)
    else:
        transcript.append({"step": "frames", "role": "selection",
                           "content": f"steps {window[0]} to {window[1] - 1}, chosen by the user"})
    start, end = window

    offered = prompts.offered_categories(codebook, parts, sketch)
    names = [schemas.compact_name(codebook.categories[c]) for c in offered]
    choice = ask(client, prompts.categories_prompt(instruction, levels, window, codebook, offered,
                                                   max_categories, sketch),
                 lambda a: parse_categories(a, codebook, max_categories, window),
                 prompts.CATEGORIES_FORMAT, "categories", schema=schemas.categories_schema(names),
                 max_tokens=prompts.ANSWER_TOKENS["categories"], **question)

    operations, summary = [], []
    for cid in choice.categories:
        cat = codebook.categories[cid]
        new = ask(client, prompts.codes_prompt(instruction, levels, window, cat, sketch),
                  lambda a, cid=cid: parse_codes(a, codebook, cid, end - start),
                  prompts.CODES_FORMAT, "codes", label=f"category {cid} ({cat.meaning})",
                  schema=schemas.codes_schema(cat.offset, cat.size),
                  max_tokens=prompts.codes_answer_tokens(end - start), **question)
        if new == levels[start:end, cid].tolist():
            summary.append(f"{cat.meaning}: unchanged over steps {start}-{end}")
            continue
        operations.append(Operation("set_codes", {"category": cid, "start": start,
                                                  "levels": [int(k) for k in new]}))
        summary.append(f"{cat.meaning}: {_runs_words(new, cat, start)}")
    summary += [f"goal: {_goal_words(g, codebook)}" for g in choice.goals]
    stated = choice.parts or tuple(dict.fromkeys(
        p for c in choice.categories for p in prompts.category_parts(codebook.categories[c])))

    return EditPlan(instruction=instruction, window=(start, end), operations=tuple(operations),
                    summary=tuple(summary), backend=str(getattr(client, "model", "llm")),
                    goals=choice.goals, parts=stated, transcript=tuple(transcript))


def _goal_words(goal: Goal, codebook: Codebook) -> str:
    return json.dumps(schemas.goal_json(goal, codebook), separators=(", ", ": "))
