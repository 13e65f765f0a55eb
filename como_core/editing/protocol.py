"""The three-step LLM protocol (DESIGN §6): frames → categories → codes, each answer validated.

``plan_with_llm`` asks three small questions (prompts.py), parses every answer strictly and
re-asks with the error stated, at most ``max_retries`` times per question; after that it raises
:class:`EditFailed`. It only reads the caller's grid and returns an :class:`EditPlan` of
``set_codes`` operations, one per changed category, with the full transcript.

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
import re
from typing import Any, Callable, Protocol

import numpy as np

from ..codebook import PAPER_CODEBOOK, TRAJECTORY_CODEBOOK, Codebook
from . import prompts
from .plan import EditNotUnderstood, EditPlan, Operation

MAX_ANSWER_CHARS = 20_000      # longer answers are rejected unread
HISTORY_ANSWER_CHARS = 4_000   # an invalid answer is resent in the re-ask history cut to this


class ChatBackend(Protocol):
    model: str

    def complete(self, messages: list[dict]) -> str: ...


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


STEP_TITLES = {"frames": "step 1 (which steps)", "categories": "step 2 (which categories)",
               "codes": "step 3 (new codes)", "keywords": "keywords"}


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


def parse_categories(answer: str, codebook: Codebook, max_categories: int) -> list[int]:
    obj = parse_json_object(answer)
    _expect_keys(obj, ("categories",))
    ids = _integer_list(obj["categories"], '"categories"')
    if not ids:
        raise AnswerError("the list of categories is empty; name at least one id")
    if len(ids) > max_categories:
        raise AnswerError(f"{len(ids)} categories listed, at most {max_categories} allowed")
    seen = set()
    for cid in ids:
        if not 0 <= cid < codebook.num_categories:
            raise AnswerError(f"category {cid} does not exist; ids are 0 to "
                              f"{codebook.num_categories - 1}")
        if cid in seen:
            raise AnswerError(f"category {cid} is listed twice")
        seen.add(cid)
    return sorted(ids)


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
        error: type[LLMAnswerError] = LLMAnswerError, label: str = ""):
    """One question in its own conversation: ask, parse, re-ask with the error, give up."""
    messages = [{"role": "system", "content": prompts.SYSTEM},
                {"role": "user", "content": prompt}]
    transcript.extend({"step": step, "role": m["role"], "content": m["content"]}
                      for m in messages)
    problem = ""
    for attempt in range(max_retries + 1):
        try:
            answer = client.complete(list(messages))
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
                  codebook: Codebook | None = None, max_categories: int = 12) -> EditPlan:
    """An EditPlan of set_codes operations for ``instruction`` on ``grid`` (L, K), asked of an LLM.

    ``window`` (start, end) is the user's own selection of code steps and skips step 1.
    Raises EditFailed when a question gets no valid answer after ``max_retries`` re-asks,
    EditNotUnderstood for an empty instruction or a window outside the grid, and LLMError
    when the endpoint cannot be used. The grid is only read.
    """
    if not instruction or not instruction.strip():
        raise EditNotUnderstood("the instruction is empty")
    codebook = codebook or codebook_for(grid)
    levels = codebook.validate_levels(np.array(grid, copy=True))      # our own copy
    if levels.ndim != 2 or len(levels) == 0:
        raise EditNotUnderstood(f"the motion has no code steps to edit (shape {levels.shape})")
    length = len(levels)
    transcript: list[dict] = []

    if window is None:
        window = ask(client, prompts.frames_prompt(instruction, levels, codebook),
                     lambda a: parse_frames(a, length), prompts.FRAMES_FORMAT, "frames",
                     transcript, max_retries, EditFailed)
    else:
        window = check_window(tuple(int(v) for v in window), length)
        transcript.append({"step": "frames", "role": "selection",
                           "content": f"steps {window[0]} to {window[1] - 1}, chosen by the user"})
    start, end = window

    chosen = ask(client, prompts.categories_prompt(instruction, levels, window, codebook,
                                                   max_categories),
                 lambda a: parse_categories(a, codebook, max_categories),
                 prompts.CATEGORIES_FORMAT, "categories", transcript, max_retries, EditFailed)

    operations, summary = [], []
    for cid in chosen:
        cat = codebook.categories[cid]
        new = ask(client, prompts.codes_prompt(instruction, levels, window, cat),
                  lambda a, cid=cid: parse_codes(a, codebook, cid, end - start),
                  prompts.CODES_FORMAT, "codes", transcript, max_retries, EditFailed,
                  label=f"category {cid} ({cat.meaning})")
        if new == levels[start:end, cid].tolist():
            summary.append(f"{cat.meaning}: unchanged over steps {start}-{end}")
            continue
        operations.append(Operation("set_codes", {"category": cid, "start": start,
                                                  "levels": [int(k) for k in new]}))
        summary.append(f"{cat.meaning}: {_runs_words(new, cat, start)}")

    return EditPlan(instruction=instruction, window=(start, end), operations=tuple(operations),
                    summary=tuple(summary), backend=str(getattr(client, "model", "llm")),
                    transcript=tuple(transcript))
