"""Scrub a secret (the API key) out of text a server sent, in any form it may come back in.

A server's error text or reply can echo the key whole, broken across lines, in part,
URL-encoded, or base64-encoded inside a header it echoes (``Authorization: Bearer sk-...``,
or basic auth). :func:`redact` masks every run of at least ``MIN_RUN`` characters that is
part of one of those encodings of the key, ignoring line breaks and spaces (or their escapes)
inside the run.
"""

from __future__ import annotations

import base64
import re
from functools import lru_cache

MASK = "***"
MIN_RUN = 6        # shorter runs of key characters give away too little to mask every match
# read piece by piece: a gap a server may put inside an echoed key (whitespace, escaped line
# breaks), dropped; a percent-escape (any character may be URL-encoded), read as its character;
# else one character
_PIECE = re.compile(r"(?P<gap>\s+|\\[nrt]|%0[aAdD]|%20)|%(?P<hex>[0-9A-Fa-f]{2})|.", re.DOTALL)


def _base64_cores(raw: bytes) -> list[str]:
    """The base64 characters that depend on ``raw`` alone, at each of the 3 byte alignments it
    can have inside a longer encoded string (so "Bearer <key>" encoded is covered too)."""
    out = []
    for pad in range(3):
        encoded = base64.b64encode(b"\0" * pad + raw + b"\0\0").decode()
        first = -(-8 * pad // 6)                     # first character made of key bits only
        last = (8 * (pad + len(raw))) // 6           # one past the last such character
        core = encoded[first:last]
        out += [core, core.replace("+", "-").replace("/", "_")]   # standard and URL-safe
    return out


@lru_cache(maxsize=8)
def _forms(secret: str) -> tuple[str, ...]:
    forms = {secret, *_base64_cores(secret.encode())}
    return tuple(f for f in forms if f)


def _squeeze(text: str) -> tuple[str, list[tuple[int, int]]]:
    """``text`` read without gaps and escapes, and for each character read its span in text."""
    kept, spans = [], []
    for m in _PIECE.finditer(text):
        if m.group("gap"):
            continue
        kept.append(chr(int(m.group("hex"), 16)) if m.group("hex") else m.group())
        spans.append(m.span())
    return "".join(kept), spans


def _runs(text: str, form: str, min_run: int):
    """[start, end) spans of ``text`` that are substrings of ``form`` at least min_run long."""
    n = min(min_run, len(form))
    seeds = {form[k:k + n] for k in range(len(form) - n + 1)}
    i = 0
    while i <= len(text) - n:
        if text[i:i + n] not in seeds:
            i += 1
            continue
        j = i + n
        while j < len(text) and text[i:j + 1] in form:
            j += 1
        yield i, j
        i = j


def redact(text: str, secret: str | None, min_run: int = MIN_RUN) -> str:
    """``text`` with every trace of ``secret`` replaced by ``***``."""
    if not secret or not text:
        return text
    squeezed, spans = _squeeze(text)
    masked = [False] * len(text)
    for form in _forms(secret):
        for a, b in _runs(squeezed, form, min_run):
            for k in range(spans[a][0], spans[b - 1][1]):   # the gaps inside the run go too
                masked[k] = True
    if not any(masked):
        return text
    out, k = [], 0
    while k < len(text):
        if masked[k]:
            while k < len(text) and masked[k]:
                k += 1
            out.append(MASK)
        else:
            out.append(text[k])
            k += 1
    return "".join(out)
