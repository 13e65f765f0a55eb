"""Where the LLM endpoint's settings come from, and the errors of the LLM path.

Configuration, first found wins for each field:

1. arguments to :func:`load_config` (the CLI's ``--llm URL --model M``; there is no key option,
   since command lines are visible to other users of the machine);
2. environment: ``COMO_LLM_BASE_URL``, ``COMO_LLM_MODEL``, ``COMO_LLM_API_KEY``,
   ``COMO_LLM_TIMEOUT``, ``COMO_LLM_DEADLINE``, ``COMO_LLM_DIALECT``;
3. the user's config file: ``$COMO_LLM_CONFIG``, else ``$XDG_CONFIG_HOME/como/llm.toml`` (or
   ``llm.json``), ``~/.config/como/llm.toml`` (or ``.json``) when XDG_CONFIG_HOME is unset;
4. for the key only, ``OPENAI_API_KEY``.

The file holds flat keys (TOML shown; JSON takes the same names)::

    base_url = "http://127.0.0.1:11434/v1"   # required to use an LLM; "/v1" is added if no path
    model = "llama3.1:8b"                     # required
    api_key = "sk-..."                        # optional (local servers need none), or instead:
    api_key_env = "MY_PROVIDER_KEY"           # the name of an environment variable holding it
    dialect = "json_schema"                   # how the server takes a JSON schema (see DIALECTS)
    timeout = 60                              # seconds for one whole HTTP request
    deadline = 300                            # seconds for a whole edit: every question, re-ask
    max_retries = 4                           # re-sends after HTTP 429 / 5xx
    backoff = 1.0                             # first wait in seconds, doubled each time
    total_timeout = 180                       # bound on one question, waits included
    temperature = 0.0                         # omit to use the server's default
    max_reply_bytes = 4194304                 # a longer reply (decoded or not) is refused

With no base URL anywhere, :func:`load_config` returns None and the editor stays offline (merely
having OPENAI_API_KEY set never turns the network on).
"""

from __future__ import annotations

import json
import logging
import os
import stat
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from pathlib import Path
from urllib.parse import urlsplit, urlunsplit

from .transport import DEFAULT_MAX_BYTES

log = logging.getLogger("como.llm")

ENV_BASE_URL = "COMO_LLM_BASE_URL"
ENV_MODEL = "COMO_LLM_MODEL"
ENV_API_KEY = "COMO_LLM_API_KEY"
ENV_CONFIG = "COMO_LLM_CONFIG"
ENV_OPENAI_KEY = "OPENAI_API_KEY"
# settings that also have an environment variable: name → (variable, type)
ENV_SETTINGS = {"timeout": ("COMO_LLM_TIMEOUT", float), "deadline": ("COMO_LLM_DEADLINE", float),
                "dialect": ("COMO_LLM_DIALECT", str)}
ENV_TIMEOUT = ENV_SETTINGS["timeout"][0]

# How a server is told "answer in this JSON schema" (the ``response_format`` it takes):
# json_schema         OpenAI, vLLM, Ollama, llama.cpp's own llama-server
# json_object+schema  llama-cpp-python's server (it answers HTTP 500 to json_schema)
# json_object         servers with a JSON mode but no schemas
# plain               no response_format at all; the prompt alone asks for the JSON
DIALECTS = ("json_schema", "json_object+schema", "json_object", "plain")


class LLMError(RuntimeError):
    """The endpoint could not give an answer (unreachable, timed out, refused, misconfigured)."""


class LLMUnreachable(LLMError):
    pass


class LLMTimeout(LLMError):
    pass


class LLMReplyError(LLMError):
    """The reply could not be read: too large, or a broken body."""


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
    timeout: float = 60.0         # seconds for one whole HTTP request (headers and body)
    max_retries: int = 4          # re-sends after HTTP 429 or 5xx
    backoff: float = 1.0          # first wait before a re-send, doubled each time (seconds)
    total_timeout: float = 180.0  # bound on one complete() call, waits included (seconds)
    temperature: float | None = 0.0  # None: leave it to the server
    dialect: str = "json_schema"  # one of DIALECTS
    deadline: float = 300.0       # bound on a whole edit, every question and re-ask (s; 0: none)
    max_reply_bytes: int = DEFAULT_MAX_BYTES  # on the wire and decoded

    def __post_init__(self):
        if self.dialect not in DIALECTS:
            raise LLMConfigError(f"LLM dialect {self.dialect!r} is not known; use one of "
                                 f"{', '.join(DIALECTS)}")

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


_FILE_KEYS = {"base_url", "model", "api_key", "api_key_env", "timeout", "max_retries",
              "backoff", "total_timeout", "temperature", "dialect", "deadline",
              "max_reply_bytes"}
_STRING_KEYS = ("base_url", "model", "api_key", "api_key_env", "dialect")
_NUMBER_KEYS = ("timeout", "backoff", "total_timeout", "temperature", "max_retries", "deadline",
                "max_reply_bytes")
_INTEGER_KEYS = ("max_retries", "max_reply_bytes")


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
    for key in _STRING_KEYS:
        if key in data and not isinstance(data[key], str):
            raise LLMConfigError(f"LLM config {path}: {key} must be a string")
    for key in _NUMBER_KEYS:
        v = data.get(key)
        if v is not None and (isinstance(v, bool) or not isinstance(v, (int, float)) or v < 0):
            raise LLMConfigError(f"LLM config {path}: {key} must be a number >= 0")
    if data.get("dialect", DIALECTS[0]) not in DIALECTS:
        raise LLMConfigError(f"LLM config {path}: dialect must be one of {', '.join(DIALECTS)}")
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
    settings = {f.name: data[f.name] for f in fields(LLMConfig)
                if f.name in data and f.name not in ("base_url", "model", "api_key")}
    for setting, (variable, kind) in ENV_SETTINGS.items():
        if env.get(variable):
            try:
                settings[setting] = kind(env[variable])
            except ValueError:
                raise LLMConfigError(f"{variable} must be a number of seconds") from None
    if settings.get("dialect", DIALECTS[0]) not in DIALECTS:
        where = ENV_SETTINGS["dialect"][0] if env.get(ENV_SETTINGS["dialect"][0]) else path
        raise LLMConfigError(f"{where}: dialect must be one of {', '.join(DIALECTS)}")
    for setting in _INTEGER_KEYS:
        if setting in settings:
            settings[setting] = int(settings[setting])
    return LLMConfig(normalize_base_url(url), name, key or None, **settings)
