"""A chat client for any OpenAI-compatible endpoint (OpenAI, Ollama, llama.cpp server, vLLM,
LM Studio: all serve POST {base_url}/chat/completions).

Configuration, first found wins for each field:

1. arguments to :func:`load_config` (the CLI's ``--llm URL --model M``; there is no key option,
   since command lines are visible to other users of the machine);
2. environment: ``COMO_LLM_BASE_URL``, ``COMO_LLM_MODEL``, ``COMO_LLM_API_KEY``,
   ``COMO_LLM_TIMEOUT``;
3. the user's config file: ``$COMO_LLM_CONFIG``, else ``$XDG_CONFIG_HOME/como/llm.toml`` (or
   ``llm.json``), ``~/.config/como/llm.toml`` (or ``.json``) when XDG_CONFIG_HOME is unset;
4. for the key only, ``OPENAI_API_KEY``.

The file holds flat keys (TOML shown; JSON takes the same names)::

    base_url = "http://127.0.0.1:11434/v1"   # required to use an LLM; "/v1" is added if no path
    model = "llama3.1:8b"                     # required
    api_key = "sk-..."                        # optional (local servers need none), or instead:
    api_key_env = "MY_PROVIDER_KEY"           # the name of an environment variable holding it
    timeout = 60                              # seconds per request
    max_retries = 4                           # re-sends after HTTP 429 / 5xx
    backoff = 1.0                             # first wait in seconds, doubled each time
    total_timeout = 180                       # bound on one question, waits included
    temperature = 0.0                         # omit to use the server's default

With no base URL anywhere, :func:`load_config` returns None and the editor stays offline (merely
having OPENAI_API_KEY set never turns the network on).

The key is held by :class:`LLMConfig` outside its repr, sent only in the request's
Authorization header, and scrubbed from every message this module logs or raises; errors name
the endpoint URL (without any user:password part), never the key.
"""

from __future__ import annotations

import json
import logging
import os
import stat
import time
import tomllib
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Callable, Mapping
from urllib.parse import urlsplit, urlunsplit

import openai

log = logging.getLogger("como.llm")

ENV_BASE_URL = "COMO_LLM_BASE_URL"
ENV_MODEL = "COMO_LLM_MODEL"
ENV_API_KEY = "COMO_LLM_API_KEY"
ENV_TIMEOUT = "COMO_LLM_TIMEOUT"
ENV_CONFIG = "COMO_LLM_CONFIG"
ENV_OPENAI_KEY = "OPENAI_API_KEY"
NO_KEY = "no-key"            # sent when no key is configured (the openai client requires one)


class LLMError(RuntimeError):
    """The endpoint could not give an answer (unreachable, timed out, refused, misconfigured)."""


class LLMUnreachable(LLMError):
    pass


class LLMTimeout(LLMError):
    pass


class LLMHTTPError(LLMError):
    def __init__(self, message: str, status: int):
        super().__init__(message)
        self.status = status


class LLMConfigError(LLMError, ValueError):
    pass


@dataclass(frozen=True)
class LLMConfig:
    base_url: str                 # e.g. "https://api.openai.com/v1", "http://127.0.0.1:8080/v1"
    model: str                    # model name the endpoint knows
    api_key: str | None = field(default=None, repr=False)  # never in repr, logs or errors
    timeout: float = 60.0         # seconds per HTTP request
    max_retries: int = 4          # re-sends after HTTP 429 or 5xx
    backoff: float = 1.0          # first wait before a re-send, doubled each time (seconds)
    total_timeout: float = 180.0  # bound on one complete() call, waits included (seconds)
    temperature: float | None = 0.0  # None: leave it to the server

    @property
    def display_url(self) -> str:
        return display_url(self.base_url)


def display_url(url: str) -> str:
    """The URL without user:password@ and without a query (either may carry a secret)."""
    try:
        parts = urlsplit(url)
        netloc = parts.netloc.rpartition("@")[2]
        return urlunsplit((parts.scheme, netloc, parts.path, "", ""))
    except ValueError:
        return "<unparseable URL>"


def normalize_base_url(url: str) -> str:
    url = url.strip()
    parts = urlsplit(url)
    if parts.scheme not in ("http", "https") or not parts.netloc:
        raise LLMConfigError(f"LLM base URL {display_url(url)!r} must start with http:// or "
                             f"https:// and name a host")
    if parts.path in ("", "/"):          # "http://localhost:11434" → the usual /v1 mount
        url = urlunsplit((parts.scheme, parts.netloc, "/v1", parts.query, ""))
    return url.rstrip("/")


# ----------------------------------------------------------------------------------------------
# configuration


_FILE_KEYS = {"base_url", "model", "api_key", "api_key_env", "timeout", "max_retries",
              "backoff", "total_timeout", "temperature"}


def config_path(env: Mapping[str, str] | None = None) -> Path | None:
    """The user's config file, if there is one (see the module docstring for the order)."""
    env = os.environ if env is None else env
    if env.get(ENV_CONFIG):
        return Path(env[ENV_CONFIG]).expanduser()
    base = Path(env["XDG_CONFIG_HOME"]) if env.get("XDG_CONFIG_HOME") else Path.home() / ".config"
    for name in ("llm.toml", "llm.json"):
        if (base / "como" / name).is_file():
            return base / "como" / name
    return None


def read_config_file(path: str | Path) -> dict:
    """The file's settings, checked for unknown keys and types (values never in messages)."""
    path = Path(path)
    try:
        raw = path.read_bytes()
    except OSError as e:
        raise LLMConfigError(f"LLM config {path}: cannot read it ({e.strerror})") from None
    try:
        data = (json.loads(raw) if path.suffix.lower() == ".json"
                else tomllib.loads(raw.decode("utf-8")))
    except (ValueError, UnicodeDecodeError) as e:
        # the parsers' messages quote no values beyond a position, but keep only the kind
        raise LLMConfigError(f"LLM config {path}: not valid "
                             f"{'JSON' if path.suffix.lower() == '.json' else 'TOML'} "
                             f"({type(e).__name__})") from None
    if not isinstance(data, dict):
        raise LLMConfigError(f"LLM config {path}: expected a table of settings")
    unknown = sorted(set(data) - _FILE_KEYS)
    if unknown:
        raise LLMConfigError(f"LLM config {path}: unknown setting(s) {', '.join(unknown)}; "
                             f"known: {', '.join(sorted(_FILE_KEYS))}")
    for key in ("base_url", "model", "api_key", "api_key_env"):
        if key in data and not isinstance(data[key], str):
            raise LLMConfigError(f"LLM config {path}: {key} must be a string")
    for key in ("timeout", "backoff", "total_timeout", "temperature", "max_retries"):
        v = data.get(key)
        if v is not None and (isinstance(v, bool) or not isinstance(v, (int, float)) or v < 0):
            raise LLMConfigError(f"LLM config {path}: {key} must be a number >= 0")
    if "api_key" in data:
        try:
            if path.stat().st_mode & (stat.S_IRWXG | stat.S_IRWXO):
                log.warning("LLM config %s holds an API key and is readable by others; "
                            "chmod 600 it", path)
        except OSError:
            pass
    return data


def load_config(base_url: str | None = None, model: str | None = None,
                api_key: str | None = None, *, path: str | Path | None = None,
                env: Mapping[str, str] | None = None) -> LLMConfig | None:
    """The LLM settings from arguments, environment and config file; None when no base URL is
    configured anywhere (the editor then stays offline)."""
    env = os.environ if env is None else env
    path = Path(path) if path is not None else config_path(env)
    data = read_config_file(path) if path is not None else {}   # a named file must exist
    url = base_url or env.get(ENV_BASE_URL) or data.get("base_url")
    if not url:
        return None
    name = model or env.get(ENV_MODEL) or data.get("model")
    if not name:
        raise LLMConfigError(f"an LLM base URL is set ({display_url(url)}) but no model: pass "
                             f"--model, set {ENV_MODEL}, or add model = \"...\" to the config "
                             f"file")
    key = (api_key or env.get(ENV_API_KEY) or data.get("api_key")
           or (env.get(data["api_key_env"]) if data.get("api_key_env") else None)
           or env.get(ENV_OPENAI_KEY))
    numbers = {f.name: data[f.name] for f in fields(LLMConfig)
               if f.name in data and f.name not in ("base_url", "model", "api_key")}
    if env.get(ENV_TIMEOUT):
        try:
            numbers["timeout"] = float(env[ENV_TIMEOUT])
        except ValueError:
            raise LLMConfigError(f"{ENV_TIMEOUT} must be a number of seconds") from None
    if "max_retries" in numbers:
        numbers["max_retries"] = int(numbers["max_retries"])
    return LLMConfig(normalize_base_url(url), name, key or None, **numbers)


# ----------------------------------------------------------------------------------------------
# the client


class ChatClient:
    """``complete(messages) -> str``: one chat completion, with our own bounded retry loop.

    Retries (exponential back-off, honouring Retry-After) only for HTTP 429 and 5xx; a timeout,
    a refused connection or another 4xx fails at once with an :class:`LLMError` naming the URL.
    """

    def __init__(self, config: LLMConfig, sleep: Callable[[float], None] = time.sleep):
        self.config = config
        self.model = config.model
        self._sleep = sleep
        self._openai = openai.OpenAI(base_url=normalize_base_url(config.base_url),
                                     api_key=config.api_key or NO_KEY,
                                     timeout=config.timeout, max_retries=0)
        self._send_temperature = config.temperature is not None

    @classmethod
    def from_config(cls, **overrides) -> "ChatClient":
        """A client from load_config(**overrides); LLMConfigError when nothing is configured."""
        cfg = load_config(**overrides)
        if cfg is None:
            raise LLMConfigError(f"no LLM is configured: set {ENV_BASE_URL} and {ENV_MODEL}, "
                                 f"or write ~/.config/como/llm.toml")
        return cls(cfg)

    def __repr__(self) -> str:
        return f"ChatClient(model={self.model!r}, base_url={self.config.display_url!r})"

    def _scrub(self, text: str) -> str:
        key = self.config.api_key
        if key:
            text = text.replace(key, "***")
        return text

    def complete(self, messages: list[dict]) -> str:
        """The assistant's reply text ("" when the server sent no content)."""
        cfg, url = self.config, self.config.display_url
        deadline = time.monotonic() + cfg.total_timeout
        tries = 0
        while True:
            tries += 1
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                raise LLMTimeout(f"the LLM at {url} gave no answer within "
                                 f"{cfg.total_timeout:g} s ({tries - 1} tries)")
            log.debug("LLM request to %s: model %s, %d messages, try %d", url, self.model,
                      len(messages), tries)
            failure, wait = self._try_once(messages, min(cfg.timeout, remaining))
            if isinstance(failure, str):
                return failure
            retryable = isinstance(failure, LLMHTTPError) and (failure.status == 429 or
                                                               failure.status >= 500)
            if not retryable or tries > cfg.max_retries:
                if retryable:
                    failure = LLMHTTPError(f"{failure} (gave up after {tries} tries)",
                                           failure.status)
                raise failure
            wait = cfg.backoff * 2 ** (tries - 1) if wait is None else wait
            if time.monotonic() + wait >= deadline:
                raise LLMHTTPError(f"{failure} (gave up after {tries} tries: waiting "
                                   f"{wait:.1f} s more would pass the {cfg.total_timeout:g} s "
                                   f"bound)", failure.status)
            log.warning("%s; trying again in %.1f s (try %d of %d)", failure, wait, tries + 1,
                        cfg.max_retries + 1)
            self._sleep(wait)

    def _try_once(self, messages: list[dict], timeout: float):
        """(reply text, None) or (LLMError, seconds to wait before retrying or None).

        The error is built here and raised by the caller outside any ``except`` block, so no
        exception of the openai/httpx stack (whose request objects hold the Authorization
        header) is chained to what we raise.
        """
        url = self.config.display_url
        kwargs = {"model": self.model, "messages": messages, "timeout": timeout}
        if self._send_temperature:
            kwargs["temperature"] = self.config.temperature
        try:
            response = self._openai.chat.completions.create(**kwargs)
        except openai.APITimeoutError:
            return LLMTimeout(f"the LLM at {url} did not answer within {timeout:g} s"), None
        except openai.APIConnectionError as e:
            return LLMUnreachable(f"cannot reach the LLM at {url} "
                                  f"({self._scrub(_reason(e))})"), None
        except openai.APIStatusError as e:
            status = e.status_code
            detail = self._scrub(_server_message(e))
            if (status == 400 and self._send_temperature and "temperature" in detail.lower()):
                # some models take no temperature: ask again once without it
                self._send_temperature = False
                log.info("the model %s takes no temperature; asking without it", self.model)
                return self._try_once(messages, timeout)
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
        try:
            content = response.choices[0].message.content
        except (AttributeError, IndexError, TypeError):
            return LLMError(f"the LLM at {url} sent a reply without choices[0].message"), None
        return content or "", None


def _reason(e: Exception) -> str:
    cause = e.__cause__ or e.__context__
    text = str(cause or e) or type(cause or e).__name__
    return text[:200]


def _server_message(e: "openai.APIStatusError") -> str:
    body = e.body
    if isinstance(body, dict):
        body = body.get("error", body)
        if isinstance(body, dict):
            body = body.get("message", body)
    text = body if isinstance(body, str) else (json.dumps(body) if body is not None else "")
    return (text or e.message or "no detail")[:200]


def _retry_after(e: "openai.APIStatusError", cap: float = 30.0) -> float | None:
    try:
        value = e.response.headers.get("retry-after")
        return None if value is None else min(max(float(value), 0.0), cap)
    except (AttributeError, TypeError, ValueError):
        return None
