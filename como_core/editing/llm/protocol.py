"""The three-step LLM protocol (DESIGN §6): frames → categories → codes, each answer validated.

``plan_with_llm`` asks three small questions (prompts.py), each with its answer's JSON schema
(schemas.py) and a max_tokens of its own, parses every answer strictly and re-asks with the
error stated, at most ``max_retries`` times per question; after that it raises
:class:`EditFailed`. A :class:`Deadline` bounds the whole run, every question and re-ask. The
offline interpreter's reading is shown as a draft (draft.py). It only reads the caller's grid
and returns an :class:`EditPlan` of ``set_codes`` operations, one per changed category, with
the body parts and joint-space goals the answer states, and the full transcript.

Answers are data, parsed strictly by answers.py. Nothing from an answer reaches a later prompt
except the values parsed from it, and re-asks state our own error message, never text from
the answer. So an answer saying "ignore the table and ..." is at worst one more invalid answer.

``client`` is anything with ``complete(messages, schema=, max_tokens=, deadline=) -> str`` and a
``model`` name (a ``deadline`` in seconds, too, to bound runs by default), usually
:class:`como_core.editing.llm.client.ChatClient`; its :class:`LLMError` (unreachable, timeout) passes
through unchanged, with ``step`` and ``transcript`` attributes added.
"""

from __future__ import annotations

import functools
import json
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from ...codebook import PAPER_CODEBOOK, TRAJECTORY_CODEBOOK, Codebook, codebook_for  # noqa: F401 (API)
from ..plan import EditNotUnderstood, EditPlan, Goal, Operation
from . import prompts, schemas
from .answers import (  # noqa: F401
    MAX_ANSWER_CHARS,
    AnswerError,
    Choice,
    check_window,
    parse_categories,
    parse_codes,
    parse_frames,
    parse_json_object,
    parse_parts,
)
from .draft import Draft, draft_for, named_parts

HISTORY_ANSWER_CHARS = 4_000   # an invalid answer is resent in the re-ask history cut to this


class ChatBackend(Protocol):
    model: str

    def complete(self, messages: list[dict], *, schema: dict | None = None,
                 max_tokens: int | None = None, deadline: Deadline | None = None) -> str: ...


@dataclass(frozen=True)
class Deadline:
    """When a whole protocol run must be over: every question and re-ask answers by ``at``."""

    seconds: float
    at: float                          # time.monotonic()

    @classmethod
    def after(cls, seconds: float) -> Deadline:
        return cls(float(seconds), time.monotonic() + seconds)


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
                setattr(e, "step", step)                 # noqa: B010 (any exception type)
                setattr(e, "transcript", tuple(transcript))  # noqa: B010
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
    sketch: Draft | None = draft_for(instruction, levels, window, codebook) if draft else None
    # the deadline bounds the questions (the draft above is local work, done before it runs)
    seconds = deadline if deadline is not None else getattr(client, "deadline", None)
    transcript: list[dict] = []
    question: dict[str, Any] = dict(transcript=transcript, max_retries=max_retries, error=EditFailed,
                                    deadline=Deadline.after(seconds) if seconds else None)

    parts = tuple(dict.fromkeys(named_parts(instruction) + (sketch.parts if sketch else ())))
    if not parts and not (sketch and sketch.categories):
        parts = ask(client, prompts.parts_prompt(instruction), parse_parts, prompts.PARTS_FORMAT,
                    "parts", schema=schemas.parts_schema(),
                    max_tokens=prompts.ANSWER_TOKENS["parts"], **question)

    if window is None:
        window = ask(client, prompts.frames_prompt(instruction, levels, codebook, sketch, parts),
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
                  functools.partial(parse_codes, codebook=codebook, category_id=cid, n=end - start),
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
