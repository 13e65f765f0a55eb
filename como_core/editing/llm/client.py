"""A chat client for any OpenAI-compatible endpoint (OpenAI, Ollama, llama.cpp server, vLLM,
LM Studio, llama-cpp-python: all serve POST {base_url}/chat/completions).

Settings come from llm_config.py (arguments, environment, the user's config file).

- **Answers in a JSON schema.** ``complete(messages, schema=S)`` sends S as the request's
  ``response_format`` in the configured dialect (llm_config.DIALECTS). When the first request
  that carries a response_format is refused (HTTP 400, 422 or 500: llama-cpp-python answers
  500 to a dialect it does not take), the client asks once more without it and sends no
  response_format from then on; that 500 is never retried as a server fault.
- **Bounded.** Each request ends within ``timeout`` seconds of wall-clock, headers and body
  together, however slowly the server sends; its reply is refused past ``max_reply_bytes``,
  decoded or not (llm_http.py). ``total_timeout`` bounds one question with its retries, and
  the caller's ``deadline`` (protocol.Deadline) bounds a whole edit.
- **Retries** (exponential back-off, honouring Retry-After) only for HTTP 429 and 5xx; a
  timeout, a refused connection or another 4xx fails at once with an :class:`LLMError`.
- **The key** is held by :class:`LLMConfig` outside its repr, sent only in the request's
  Authorization header, and scrubbed (redact.py: whole, split, partial, URL- or
  base64-encoded) from every message this module logs or raises and from every reply it
  returns; errors name the endpoint URL (without any user:password part), never the key.
"""

from __future__ import annotations

import json
import logging
import time
from collections.abc import Callable
from typing import Any

import httpx2
import openai

from . import transport as llm_http
from .config import (  # noqa: F401 (API)
    DIALECTS,
    ENV_API_KEY,
    ENV_BASE_URL,
    ENV_CONFIG,
    ENV_MODEL,
    ENV_OPENAI_KEY,
    ENV_TIMEOUT,
    LLMConfig,
    LLMConfigError,
    LLMError,
    LLMHTTPError,
    LLMReplyError,
    LLMTimeout,
    LLMUnreachable,
    config_path,
    display_url,
    load_config,
    normalize_base_url,
    read_config_file,
)
from .redact import redact

log = logging.getLogger("como.llm")

NO_KEY = "no-key"            # sent when no key is configured (the openai client requires one)


def response_format(dialect: str, name: str, schema: dict) -> dict | None:
    """The ``response_format`` that asks a server of this dialect for JSON in ``schema``."""
    formats: dict[str, Callable[[], dict | None]] = {
        "json_schema": lambda: {"type": "json_schema",
                                "json_schema": {"name": name, "strict": True, "schema": schema}},
        "json_object+schema": lambda: {"type": "json_object", "schema": schema},
        "json_object": lambda: {"type": "json_object"},
        "plain": lambda: None,
    }
    return formats[dialect]()


FORMAT_REJECTED = (400, 422, 500)   # what servers answer to a response_format they do not take
# a 400 naming one of these request fields: ask again without it (None) or under another name
FIELD_FALLBACKS = {"temperature": None, "max_tokens": "max_completion_tokens"}


class ChatClient:
    """``complete(messages, schema=..., max_tokens=..., deadline=...) -> str``: one chat
    completion, bounded in time and size, with our own bounded retry loop."""

    def __init__(self, config: LLMConfig, sleep: Callable[[float], None] = time.sleep):
        self.config = config
        self.model = config.model
        self._sleep = sleep
        self._openai = openai.OpenAI(base_url=normalize_base_url(config.base_url),
                                     api_key=config.api_key or NO_KEY,
                                     timeout=config.timeout, max_retries=0,
                                     http_client=llm_http.bounded_client(config.max_reply_bytes))
        self._dropped: dict[str, str | None] = {}   # request field → replacement name or None
        self._format = config.dialect != "plain"    # False once the server refused it
        self._format_accepted = False
        self._usage = None                          # the last answer's token counts, if sent

    @classmethod
    def from_config(cls, **overrides) -> ChatClient:
        """A client from load_config(**overrides); LLMConfigError when nothing is configured."""
        cfg = load_config(**overrides)
        if cfg is None:
            raise LLMConfigError(f"no LLM is configured: set {ENV_BASE_URL} and {ENV_MODEL}, "
                                 f"or write ~/.config/como/llm.toml")
        return cls(cfg)

    @property
    def deadline(self) -> float:
        """Seconds a whole edit may take (the protocol's default deadline)."""
        return self.config.deadline

    def __repr__(self) -> str:
        return f"ChatClient(model={self.model!r}, base_url={self.config.display_url!r})"

    def _scrub(self, text: str) -> str:
        return redact(text, self.config.api_key)

    def complete(self, messages: list[dict], *, schema: dict | None = None,
                 max_tokens: int | None = None, deadline=None) -> str:
        """The assistant's reply text ("" when the server sent no content).

        ``schema``: the JSON schema the answer must follow (its "title" names it);
        ``max_tokens``: the longest answer wanted; ``deadline``: a protocol.Deadline (or any
        object with ``at``, a time.monotonic() value, and ``seconds``) the answer must beat.
        """
        cfg, url = self.config, self.config.display_url
        end = time.monotonic() + cfg.total_timeout
        if deadline is not None and deadline.at < end:
            end = deadline.at
        tries = 0
        while True:
            tries += 1
            now = time.monotonic()
            if now >= end:
                raise self._out_of_time(deadline, end, tries - 1)
            log.debug("LLM request to %s: model %s, %d messages, try %d", url, self.model,
                      len(messages), tries)
            until = min(now + cfg.timeout, end)
            failure, wait = self._try_once(lambda: self._body(messages, schema, max_tokens),
                                           until, until - now)
            if isinstance(failure, str):
                self._log_usage((schema or {}).get("title", "answer"), time.monotonic() - now)
                return failure
            if isinstance(failure, LLMTimeout) and until == end:
                raise self._out_of_time(deadline, end, tries)
            retryable = isinstance(failure, LLMHTTPError) and (failure.status == 429 or
                                                               failure.status >= 500)
            if not retryable or tries > cfg.max_retries:
                if retryable:
                    failure = LLMHTTPError(f"{failure} (gave up after {tries} tries)",
                                           failure.status)
                raise failure
            wait = cfg.backoff * 2 ** (tries - 1) if wait is None else wait
            if time.monotonic() + wait >= end:
                raise LLMHTTPError(f"{failure} (gave up after {tries} tries: waiting "
                                   f"{wait:.1f} s more would pass the "
                                   f"{self._bound_words(deadline, end)})", failure.status)
            log.warning("%s; trying again in %.1f s (try %d of %d)", failure, wait, tries + 1,
                        cfg.max_retries + 1)
            self._sleep(wait)

    def _log_usage(self, question: str, seconds: float) -> None:
        """One answered request, with the token counts the server reports (``usage``), as a
        debug record whose fields benchmarks read (benchmarks/bench_local_llm.py)."""
        usage = self._usage
        fields = {"question": question, "seconds": seconds,
                  "prompt_tokens": getattr(usage, "prompt_tokens", None),
                  "answer_tokens": getattr(usage, "completion_tokens", None)}
        log.debug("LLM answer to the %s question in %.1f s (%s prompt tokens, %s answer tokens)",
                  question, seconds, fields["prompt_tokens"], fields["answer_tokens"],
                  extra={"llm_usage": fields})

    def _bound_words(self, deadline, end: float) -> str:
        if deadline is not None and end == deadline.at:
            return f"edit's {deadline.seconds:g} s deadline"
        return f"{self.config.total_timeout:g} s bound on one question"

    def _out_of_time(self, deadline, end: float, tries: int) -> LLMTimeout:
        return LLMTimeout(f"the LLM at {self.config.display_url} gave no answer within the "
                          f"{self._bound_words(deadline, end)} ({tries} "
                          f"tr{'y' if tries == 1 else 'ies'})")

    def _body(self, messages: list[dict], schema: dict | None, max_tokens: int | None) -> dict:
        body: dict[str, Any] = {"model": self.model, "messages": list(messages)}
        if self.config.temperature is not None:
            body["temperature"] = self.config.temperature
        if max_tokens is not None:
            body["max_tokens"] = max_tokens
        if schema is not None and self._format:
            # the title names the schema; strict servers take only the shape itself
            shape = {k: v for k, v in schema.items() if k != "title"}
            fmt = response_format(self.config.dialect, schema.get("title", "answer"), shape)
            if fmt is not None:
                body["response_format"] = fmt
        for name, new in self._dropped.items():
            if name in body:
                value = body.pop(name)
                if new is not None:
                    body[new] = value
        return body

    def _fallback(self, body: dict, status: int, detail: str) -> bool:
        """Whether the request should be sent again with a field dropped (recorded here): a
        400 naming a field of FIELD_FALLBACKS, else a refused response_format (only until the
        server has once taken one)."""
        if status == 400:
            for name, new in FIELD_FALLBACKS.items():
                if name in body and name in detail.lower() and name not in self._dropped:
                    self._dropped[name] = new
                    log.info("the model %s takes no %s; asking without it", self.model, name)
                    return True
        if "response_format" in body and not self._format_accepted and status in FORMAT_REJECTED:
            self._format = False
            log.info("the LLM at %s refused response_format (HTTP %d); asking for plain JSON "
                     "from now on", self.config.display_url, status)
            return True
        return False

    def _try_once(self, build: Callable[[], dict], until: float, budget: float):
        """(reply text, None) or (LLMError, seconds to wait before retrying or None).

        ``build()`` gives the request body; it is built again after a fallback drops a field.

        The error is built here and raised by the caller outside any ``except`` block, so no
        exception of the openai/httpx stack (whose request objects hold the Authorization
        header) is chained to what we raise.
        """
        url, body = self.config.display_url, build()
        # ``budget`` is the time this try was given (named in the error: what is left when the
        # request goes out is a little less, and depends on how busy the machine is)
        timeout = max(until - time.monotonic(), 0.001)
        try:
            with llm_http.deadline(until):
                response = self._openai.chat.completions.create(**body, timeout=timeout)
        except openai.APITimeoutError:
            return LLMTimeout(f"the LLM at {url} did not answer within {budget:.3g} s"), None
        except openai.APIConnectionError as e:
            cause = e.__cause__
            if isinstance(cause, llm_http.ReplyTooLarge):
                return LLMReplyError(f"the LLM at {url} sent a reply too large to read: "
                                     f"{cause}; refused"), None
            if isinstance(cause, httpx2.DecodingError):
                return LLMReplyError(f"the LLM at {url} sent a reply that cannot be read "
                                     f"({self._scrub(str(cause))[:200]})"), None
            return LLMUnreachable(f"cannot reach the LLM at {url} "
                                  f"({self._scrub(_reason(e))})"), None
        except openai.APIStatusError as e:
            status = e.status_code
            # scrubbed whole before it is cut, so no part of a key survives at the cut
            detail = self._scrub(_server_message(e))[:200]
            if self._fallback(body, status, detail):
                return self._try_once(build, until, budget)
            if status in (401, 403):
                msg = (f"the LLM at {url} refused the request (HTTP {status}): check the API "
                       f"key ({ENV_API_KEY} or the config file)")
            elif status == 404:
                msg = (f"the LLM at {url} answered HTTP 404 ({detail}): check the base URL "
                       f"(it usually ends in /v1) and the model name {self.model!r}")
            else:
                msg = f"the LLM at {url} answered HTTP {status} ({detail})"
            return LLMHTTPError(msg, status), _retry_after(e)
        except openai.OpenAIError as e:
            return LLMError(f"the LLM at {url} failed ({type(e).__name__})"), None
        if "response_format" in body:
            self._format_accepted = True
        self._usage = getattr(response, "usage", None)
        try:
            content = response.choices[0].message.content
        except (AttributeError, IndexError, TypeError):
            return LLMError(f"the LLM at {url} sent a reply without choices[0].message"), None
        return self._scrub(content or ""), None


def _reason(e: Exception) -> str:
    cause = e.__cause__ or e.__context__
    text = str(cause or e) or type(cause or e).__name__
    return text[:200]


def _server_message(e: openai.APIStatusError) -> str:
    body = e.body
    if isinstance(body, dict):
        body = body.get("error", body)
        if isinstance(body, dict):
            body = body.get("message", body)
    text = body if isinstance(body, str) else (json.dumps(body) if body is not None else "")
    return (text or e.message or "no detail")[:2000]


def _retry_after(e: openai.APIStatusError, cap: float = 30.0) -> float | None:
    try:
        value = e.response.headers.get("retry-after")
        return None if value is None else min(max(float(value), 0.0), cap)
    except (AttributeError, TypeError, ValueError):
        return None
