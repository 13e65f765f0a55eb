"""What a hostile or broken LLM server sends cannot hurt: replies are bounded in bytes and
wall-clock, and the key never comes back in any form (issue 13: 1, 2, 12)."""

from __future__ import annotations

import base64
import json
import subprocess
import sys
import textwrap
import zlib
from pathlib import Path
from urllib.parse import quote

import pytest

from como_core.editing.llm import transport as llm_http
from como_core.editing.llm.client import ChatClient, LLMConfig, LLMHTTPError, LLMReplyError, LLMTimeout
from como_core.editing.llm.redact import redact

from llm_server import Raw, ScriptedLLM, Status
from support import WAIT_S

ROOT = Path(__file__).resolve().parents[1]
KEY = "sk-live-Q7b2Xr9KpL4mZt8WcV1nYe3D"
HI = [{"role": "user", "content": "hi"}]


def client(url: str, **kw) -> ChatClient:
    cfg = dict(api_key=KEY, timeout=5.0, backoff=0.01, max_retries=0, total_timeout=20.0)
    cfg.update(kw)
    return ChatClient(LLMConfig(url, "test-model", **cfg))


def reply_json(content: str) -> bytes:
    return json.dumps({"id": "x", "object": "chat.completion", "created": 0, "model": "m",
                       "choices": [{"index": 0, "finish_reason": "stop",
                                    "message": {"role": "assistant", "content": content}}]}).encode()


def drip(headers_too: bool, every: float = 0.05):
    """A reply sent one byte at a time, forever (until the client hangs up or shutdown)."""
    head = b"HTTP/1.1 200 OK\r\nContent-Type: application/json\r\nContent-Length: 100000\r\n"

    def write(wfile, stop):
        if not headers_too:
            wfile.write(head + b"\r\n")
            wfile.flush()
        data = (head[len(b"HTTP/1.1 200 OK\r\n"):] if headers_too else b"") + b" " * 100000
        if headers_too:
            wfile.write(b"HTTP/1.1 200 OK\r\n")
        for i in range(len(data)):
            if stop.wait(every):
                return
            wfile.write(data[i:i + 1])
            wfile.flush()
    return Raw(write)


def gzip_bomb(encoding: str = "gzip"):
    """A reply whose body inflates without end: zeros compressed ~1000:1, made as it is read."""
    def write(wfile, stop):
        wfile.write(f"HTTP/1.1 200 OK\r\nContent-Type: application/json\r\n"
                    f"Content-Encoding: {encoding}\r\nConnection: close\r\n\r\n".encode())
        z = zlib.compressobj(9, zlib.DEFLATED, 31 if encoding == "gzip" else 15)
        zeros = b"\0" * (1 << 20)
        for _ in range(20_000):                       # up to 20 GB inflated
            if stop.is_set():
                return
            wfile.write(z.compress(zeros))
        wfile.write(z.flush())
    return Raw(write)


# ----------------------------------------------------------------------------------------------
# wall-clock


@pytest.mark.parametrize("headers_too", [False, True], ids=["body", "headers"])
def test_a_dripping_server_is_cut_at_the_timeout(headers_too):
    with ScriptedLLM([drip(headers_too)]) as llm:
        with pytest.raises(LLMTimeout, match="did not answer within 0.5 s") as info:
            client(llm.base_url, timeout=0.5).complete(HI)
    assert llm.base_url.split("/v1")[0].split("//")[1] in str(info.value)


def test_the_transport_is_the_bounded_one():
    c = client("http://127.0.0.1:9/v1")
    transport = c._openai._client._transport
    assert isinstance(transport, llm_http.BoundedTransport)
    assert isinstance(transport._pool._network_backend, llm_http.DeadlineBackend)


# ----------------------------------------------------------------------------------------------
# bytes


def test_an_oversized_plain_reply_is_refused():
    big = reply_json("x" * 300_000)
    with ScriptedLLM([Raw(lambda w, s: w.write(
            b"HTTP/1.1 200 OK\r\nContent-Length: %d\r\n\r\n%s" % (len(big), big)))]) as llm:
        with pytest.raises(LLMReplyError, match="too large"):
            client(llm.base_url, max_reply_bytes=100_000).complete(HI)


def test_a_gzip_reply_that_fits_is_read():
    body = zlib.compress(reply_json('{"start": 0, "end": 5}'), 9, wbits=31)
    with ScriptedLLM([Raw(lambda w, s: w.write(
            b"HTTP/1.1 200 OK\r\nContent-Encoding: gzip\r\nContent-Length: %d\r\n\r\n%s"
            % (len(body), body)))]) as llm:
        assert client(llm.base_url).complete(HI) == '{"start": 0, "end": 5}'
    assert llm.requests[0]["headers"]["accept-encoding"] == "gzip, deflate"


BOMB_CHILD = textwrap.dedent("""
    import resource, sys
    limit = int(sys.argv[3]) << 20
    resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
    from como_core.editing.llm.client import ChatClient, LLMConfig, LLMReplyError
    c = ChatClient(LLMConfig(sys.argv[1], "m", timeout=60, max_retries=0,
                             max_reply_bytes=int(sys.argv[2])))
    try:
        c.complete([{"role": "user", "content": "hi"}])
    except LLMReplyError as e:
        print("REFUSED", e)
    # VmHWM: this process's own peak (ru_maxrss would count the parent's pages at the fork)
    hwm = next(l for l in open("/proc/self/status") if l.startswith("VmHWM"))
    print("MAXRSS_MB", int(hwm.split()[1]) // 1024)
""")


@pytest.mark.parametrize("encoding", ["gzip", "deflate"])
def test_a_gzip_bomb_is_refused_with_bounded_memory(encoding):
    """The attack runs in a child whose address space is capped at 1.5 GiB: inflating the
    reply unbounded would die there with a MemoryError; the cap refuses it at 4 MiB."""
    with ScriptedLLM([gzip_bomb(encoding)]) as llm:
        child = subprocess.run([sys.executable, "-c", BOMB_CHILD, llm.base_url,
                                str(4 << 20), "1536"],
                               capture_output=True, text=True, timeout=WAIT_S, cwd=ROOT,
                               env={"PYTHONPATH": str(ROOT), "OMP_NUM_THREADS": "1",
                                    "PATH": "/usr/bin:/bin"})
    assert child.returncode == 0, child.stderr[-2000:]
    assert "REFUSED" in child.stdout and "expands to more than 4096 KiB" in child.stdout
    rss = int(child.stdout.split("MAXRSS_MB")[1])
    assert rss < 400, child.stdout


def test_an_encoding_not_asked_for_is_refused():
    with ScriptedLLM([Raw(lambda w, s: w.write(
            b"HTTP/1.1 200 OK\r\nContent-Encoding: br\r\nContent-Length: 4\r\n\r\nabcd"))]) as llm:
        with pytest.raises(LLMReplyError, match="Content-Encoding 'br'"):
            client(llm.base_url).complete(HI)


# ----------------------------------------------------------------------------------------------
# the key in any form


def _split(text: str, sep: str, every: int = 7) -> str:
    return sep.join(text[i:i + every] for i in range(0, len(text), every))


ECHOES = {
    "whole": KEY,
    "split across lines": _split(KEY, "\n"),
    "split with CRLF and spaces": _split(KEY, "\r\n  ", 5),
    "escaped newlines": _split(KEY, "\\n"),
    "first half": KEY[:len(KEY) // 2],
    "middle": KEY[5:-5],
    "last part": KEY[-10:],
    "url-encoded": quote(KEY, safe="").replace("-", "%2D"),
    "base64": base64.b64encode(KEY.encode()).decode(),
    "bearer echo, base64": base64.b64encode(f"Authorization: Bearer {KEY}".encode()).decode(),
    "basic auth, base64": base64.b64encode(f"user:{KEY}".encode()).decode(),
    "bearer echo, urlsafe base64": base64.urlsafe_b64encode(f"Bearer  {KEY}".encode()).decode(),
}


def _leaks(text: str) -> list[str]:
    """Every trace of the key left in text: a 6-character run of any of its encodings."""
    found = []
    flat = text.replace("\n", "").replace("\r", "").replace(" ", "").replace("\\n", "")
    for form in {KEY, quote(KEY, safe=""), *[
            base64.b64encode(b"\0" * p + KEY.encode()).decode()[2:-4] for p in range(3)]}:
        found += [form[i:i + 6] for i in range(len(form) - 5) if form[i:i + 6] in flat]
    return found


@pytest.mark.parametrize("form", list(ECHOES))
def test_the_key_is_scrubbed_from_server_errors_in_any_form(form):
    echoed = f"bad request from client; you sent: {ECHOES[form]} (check it)"
    assert _leaks(echoed)                                  # the check can see the leak
    with ScriptedLLM([Status(403, message=echoed), Status(500, message=echoed)]) as llm:
        with pytest.raises(LLMHTTPError) as refused:
            client(llm.base_url).complete(HI)
        with pytest.raises(LLMHTTPError) as failed:
            client(llm.base_url).complete(HI)
    for err in (refused.value, failed.value):
        assert not _leaks(str(err)), str(err)
    assert "HTTP 500 (bad request from client; you sent: " in str(failed.value)
    assert "***" in str(failed.value) and "(check it)" in str(failed.value)


def test_the_key_is_scrubbed_from_replies():
    with ScriptedLLM([f"here is your key: {_split(KEY, chr(10))} and more"]) as llm:
        answer = client(llm.base_url).complete(HI)
    assert not _leaks(answer) and answer.startswith("here is your key: ***")


def test_redact_leaves_other_text_alone():
    text = "the request body is not JSON at line 1 column 2; model test-model, 429 Too Many"
    assert redact(text, KEY) == text
    assert redact(text, None) == text and redact("", KEY) == ""
    assert redact("short key abc! there", "abc!") == "short key *** there"
