"""Per-part keywords for the generator from an LLM (as in the paper), parsed strictly.

``llm_keywords(text, client)`` asks once (re-asking on an invalid answer) for a phrase per body
part and mood, with the answer's schema (every part a key; "" for a part the text says nothing
of); parts the answer leaves out or leaves empty stay "" (the generator masks them). Offline, the
keywords come from the user (``generation.parse_keywords``) or from a grid's captions
(``captions.keywords``); :func:`resolve_keywords` puts the three together.
"""

from __future__ import annotations

from ...models.generator import KEYWORD_PARTS
from . import prompts, schemas
from .protocol import AnswerError, ChatBackend, Deadline, ask, parse_json_object

MAX_WORDS = 10        # a keyword phrase is short; the prompt asks for at most this many words
MAX_CHARS = 100


def _part_name(key: str) -> str:
    return key.strip().lower().replace("_", " ").replace("-", " ")


def parse_keywords_answer(answer: str, parts: tuple[str, ...] = KEYWORD_PARTS) -> dict[str, str]:
    obj = parse_json_object(answer)
    out = {p: "" for p in parts}
    unknown = 0
    for key, value in obj.items():
        part = _part_name(key)
        if part not in out:
            unknown += 1
            continue
        if value is None:
            continue
        if not isinstance(value, str):
            raise AnswerError(f"the value for {part!r} must be a string")
        phrase = " ".join(value.split())
        if len(phrase) > MAX_CHARS or len(phrase.split()) > MAX_WORDS:
            raise AnswerError(f"the phrase for {part!r} is too long: at most {MAX_WORDS} words")
        if out[part] and phrase:
            raise AnswerError(f"{part!r} is given twice")
        out[part] = phrase
    if unknown:
        # counted, not quoted: answer text never goes back into a prompt
        raise AnswerError(f"{unknown} key{'s are' if unknown > 1 else ' is'} not a part name; "
                          f"use only: {', '.join(parts)}")
    return out


def llm_keywords(text: str, client: ChatBackend, max_retries: int = 2,
                 transcript: list[dict] | None = None) -> dict[str, str]:
    """Body part (KEYWORD_PARTS) → phrase, "" for the parts the LLM left out.

    Raises protocol.LLMAnswerError when no valid answer comes after the re-asks, and the
    client's LLMError when the endpoint cannot be used.
    """
    if not text or not text.strip():
        return {p: "" for p in KEYWORD_PARTS}
    seconds = getattr(client, "deadline", None)
    return ask(client, prompts.keywords_prompt(text, KEYWORD_PARTS, MAX_WORDS),
               parse_keywords_answer, prompts.KEYWORDS_FORMAT, "keywords",
               [] if transcript is None else transcript, max_retries,
               schema=schemas.keywords_schema(KEYWORD_PARTS),
               max_tokens=prompts.ANSWER_TOKENS["keywords"],
               deadline=Deadline.after(seconds) if seconds else None)


def resolve_keywords(text: str, user: dict[str, str] | None = None,
                     client: ChatBackend | None = None) -> dict[str, str]:
    """The generator's keywords: the LLM's when a client is given, the user's on top."""
    out = llm_keywords(text, client) if client is not None else {}
    out.update({p: v for p, v in (user or {}).items() if v})
    return {p: v for p, v in out.items() if v}
