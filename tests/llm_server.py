"""A real chat-completions server on loopback with a scripted queue of replies, for tests.

    with ScriptedLLM([Reply('{"start": 0, "end": 5}'), Status(429), "..."]) as llm:
        client = ChatClient(LLMConfig(llm.base_url, "test-model", api_key="sk-test"))

Each POST /v1/chat/completions takes the next item of the script:
- a str or ``Reply(content)``: HTTP 200 with that text as choices[0].message.content
  (``Reply(None)`` sends a null content);
- ``Status(code, retry_after=None)``: that HTTP status with an OpenAI-style error body;
- ``Slow(seconds, content)``: waits, then answers (the client has usually given up by then);
- ``Raw(write)``: ``write(wfile, stop)`` sends the whole HTTP reply itself, bytes as it
  likes (a drip, a gzip bomb); ``stop`` is an Event set at shutdown, to wait on between writes;
- a callable: called with the request's JSON body, returns one of the above.
An empty script answers HTTP 400 "script exhausted" (not retried), so an unexpected extra
request fails the test clearly. Every request is recorded in ``requests`` (path, headers, body).
Binds 127.0.0.1 on a free port; threads are daemons and slow replies end at shutdown.
"""

from __future__ import annotations

import json
import socket
import threading
import time
from dataclasses import dataclass
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer


@dataclass
class Reply:
    content: str | None


@dataclass
class Status:
    code: int
    retry_after: float | None = None
    message: str = "scripted failure"


@dataclass
class Slow:
    seconds: float
    content: str


@dataclass
class Raw:
    write: object            # (wfile, stop: threading.Event) -> None


class ScriptedLLM:
    def __init__(self, script=(), model: str = "scripted-model"):
        self.script = list(script)
        self.model = model
        self.requests: list[dict] = []
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._server = ThreadingHTTPServer(("127.0.0.1", 0), self._handler())
        self._server.daemon_threads = True
        self._thread = threading.Thread(target=self._server.serve_forever, args=(0.02,),
                                        daemon=True)

    @property
    def port(self) -> int:
        return self._server.server_address[1]

    @property
    def base_url(self) -> str:
        return f"http://127.0.0.1:{self.port}/v1"

    def push(self, *items) -> None:
        with self._lock:
            self.script.extend(items)

    def bodies(self) -> list[dict]:
        return [r["body"] for r in self.requests]

    def __enter__(self) -> "ScriptedLLM":
        self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self._stop.set()
        self._server.shutdown()
        self._server.server_close()
        self._thread.join(timeout=5)

    def _next(self, record: dict):
        with self._lock:
            self.requests.append(record)
            item = self.script.pop(0) if self.script else Status(400, message="script exhausted")
        return item(record["body"]) if callable(item) else item

    def _handler(self):
        server = self

        class Handler(BaseHTTPRequestHandler):
            protocol_version = "HTTP/1.1"

            def setup(self):
                super().setup()
                # headers and body go out in separate writes: without this, Nagle's algorithm
                # and delayed ACKs add ~40 ms to every reply
                self.connection.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)

            def log_message(self, *args):        # keep test output quiet
                pass

            def _send(self, code: int, payload: dict, headers: dict | None = None):
                data = json.dumps(payload).encode()
                self.send_response(code)
                self.send_header("Content-Type", "application/json")
                self.send_header("Content-Length", str(len(data)))
                for k, v in (headers or {}).items():
                    self.send_header(k, v)
                self.end_headers()
                try:
                    self.wfile.write(data)
                except (BrokenPipeError, ConnectionResetError):
                    pass                          # the client gave up (timeout tests)

            def do_POST(self):
                length = int(self.headers.get("Content-Length") or 0)
                raw = self.rfile.read(length)
                try:
                    body = json.loads(raw)
                except ValueError:
                    self._send(400, {"error": {"message": "request body is not JSON"}})
                    return
                received = {k.lower(): v for k, v in self.headers.items()}
                record = {"path": self.path, "headers": received, "body": body}
                if self.path.rstrip("/") != "/v1/chat/completions":
                    server.requests.append(record)
                    self._send(404, {"error": {"message": f"no route {self.path}"}})
                    return
                item = server._next(record)
                if isinstance(item, Raw):
                    self.close_connection = True
                    try:
                        item.write(self.wfile, server._stop)
                    except (BrokenPipeError, ConnectionResetError):
                        pass                      # the client hung up: what the tests want
                    return
                if isinstance(item, Slow):
                    if server._stop.wait(item.seconds):
                        return
                    item = Reply(item.content)
                if isinstance(item, str):
                    item = Reply(item)
                if isinstance(item, Status):
                    headers = ({"Retry-After": f"{item.retry_after:g}"}
                               if item.retry_after is not None else {})
                    self._send(item.code, {"error": {"message": item.message,
                                                     "type": "scripted", "code": item.code}},
                               headers)
                    return
                self._send(200, {
                    "id": f"chatcmpl-{len(server.requests)}", "object": "chat.completion",
                    "created": int(time.time()), "model": body.get("model", server.model),
                    "choices": [{"index": 0, "finish_reason": "stop",
                                 "message": {"role": "assistant", "content": item.content}}],
                    "usage": {"prompt_tokens": 1, "completion_tokens": 1, "total_tokens": 2},
                })

        return Handler
