"""The LLM client's HTTP layer: a reply is bounded in bytes and in wall-clock time.

httpx's own limits do not bound either: its timeouts apply to each socket operation (a server
that drips one byte every 2 s never trips a 10 s read timeout), and it inflates a gzip/deflate
body chunk by chunk without a limit (a 5 MB reply can expand to gigabytes). So the openai client
gets an ``httpx2.Client`` over :class:`BoundedTransport`, which

- runs every socket operation (connect, TLS, write, read) through :class:`DeadlineBackend`: each
  one may wait only until the deadline set with :func:`deadline` for the calling thread, so the
  headers and the body together end by it whatever the server's pace;
- counts the body's bytes as they arrive, on the wire and after decoding, and inflates
  gzip/deflate itself in bounded pieces; past ``max_bytes`` the reply is refused with
  :class:`ReplyTooLarge` before the rest is read, so memory stays a few MB whatever the ratio.

A transport rather than the openai client's response hooks, because those run after httpx has
already read and decoded the whole body.
"""

from __future__ import annotations

import contextlib
import contextvars
import time
import zlib
from collections.abc import Iterator

import httpcore2
import httpx2

DEFAULT_MAX_BYTES = 4 * 1024 * 1024   # a chat reply is a few kB; a bigger one is refused
_PIECE = 64 * 1024                    # largest piece inflated at a time

_deadline: contextvars.ContextVar[float | None] = contextvars.ContextVar("como_llm_deadline",
                                                                        default=None)


class ReplyTooLarge(httpx2.DecodingError):
    """The reply's body passed the byte cap (raw or decoded); it was not read further."""


@contextlib.contextmanager
def deadline(at: float | None):
    """Requests sent inside this block end by ``at`` (time.monotonic() seconds) or time out."""
    token = _deadline.set(at)
    try:
        yield
    finally:
        _deadline.reset(token)


def _clamp(timeout: float | None, error: type[Exception]) -> float | None:
    at = _deadline.get()
    if at is None:
        return timeout
    left = at - time.monotonic()
    if left <= 0:
        raise error("the request's deadline has passed")
    return left if timeout is None else min(timeout, left)


class DeadlineStream(httpcore2.NetworkStream):
    """A socket stream whose every wait ends by the calling thread's deadline."""

    def __init__(self, stream: httpcore2.NetworkStream):
        self._stream = stream

    def read(self, max_bytes: int, timeout: float | None = None) -> bytes:
        return self._stream.read(max_bytes, _clamp(timeout, httpcore2.ReadTimeout))

    def write(self, buffer: bytes, timeout: float | None = None) -> None:
        self._stream.write(buffer, _clamp(timeout, httpcore2.WriteTimeout))

    def close(self) -> None:
        self._stream.close()

    def start_tls(self, ssl_context, server_hostname=None, timeout=None):
        return DeadlineStream(self._stream.start_tls(ssl_context, server_hostname,
                                                     _clamp(timeout, httpcore2.ConnectTimeout)))

    def get_extra_info(self, info: str):
        return self._stream.get_extra_info(info)


class DeadlineBackend(httpcore2.NetworkBackend):
    def __init__(self):
        self._backend = httpcore2.SyncBackend()

    def connect_tcp(self, host, port, timeout=None, local_address=None, socket_options=None):
        return DeadlineStream(self._backend.connect_tcp(
            host, port, _clamp(timeout, httpcore2.ConnectTimeout), local_address, socket_options))

    def connect_unix_socket(self, path, timeout=None, socket_options=None):
        return DeadlineStream(self._backend.connect_unix_socket(
            path, _clamp(timeout, httpcore2.ConnectTimeout), socket_options))

    def sleep(self, seconds: float) -> None:
        self._backend.sleep(seconds)


def _inflater(encoding: str):
    """A zlib decompressor for the Content-Encoding, or None for identity."""
    return {"identity": None, "": None,
            "gzip": lambda: zlib.decompressobj(16 + zlib.MAX_WBITS),
            "x-gzip": lambda: zlib.decompressobj(16 + zlib.MAX_WBITS),
            "deflate": lambda: _Deflate()}.get(encoding.strip().lower(), False)


class _Deflate:
    """HTTP "deflate" is zlib-wrapped by the standard and raw in some servers: try both."""

    def __init__(self):
        self._d, self._raw_tried = zlib.decompressobj(), False
        self.unconsumed_tail = b""

    def decompress(self, data: bytes, max_length: int) -> bytes:
        try:
            out = self._d.decompress(data, max_length)
        except zlib.error:
            if self._raw_tried:
                raise
            self._d, self._raw_tried = zlib.decompressobj(-zlib.MAX_WBITS), True
            out = self._d.decompress(data, max_length)
        self._raw_tried = True
        self.unconsumed_tail = self._d.unconsumed_tail
        return out


def _sync(stream: httpx2.SyncByteStream | httpx2.AsyncByteStream) -> httpx2.SyncByteStream:
    if not isinstance(stream, httpx2.SyncByteStream):
        raise TypeError("the bounded transport serves the synchronous client only")
    return stream


class CappedStream(httpx2.SyncByteStream):
    """The response body, decoded here in bounded pieces, refused past ``max_bytes``."""

    def __init__(self, raw: httpx2.SyncByteStream, encoding: str, max_bytes: int):
        self._raw, self._max = raw, max_bytes
        self._make = _inflater(encoding)

    def __iter__(self) -> Iterator[bytes]:
        wire = out = 0
        inflate = self._make() if self._make else None
        for chunk in self._raw:
            wire += len(chunk)
            if wire > self._max:
                raise ReplyTooLarge(f"the reply is larger than {self._max // 1024} KiB")
            if inflate is None:
                out += len(chunk)
                if out > self._max:
                    raise ReplyTooLarge(f"the reply is larger than {self._max // 1024} KiB")
                yield chunk
                continue
            data = chunk
            while data:
                try:
                    piece = inflate.decompress(data, _PIECE)
                except zlib.error:
                    raise httpx2.DecodingError("the reply's compressed body is corrupt") from None
                out += len(piece)
                if out > self._max:
                    raise ReplyTooLarge(f"the reply expands to more than {self._max // 1024} KiB "
                                        f"(from {wire // 1024} KiB on the wire)")
                if piece:
                    yield piece
                data = inflate.unconsumed_tail

    def close(self) -> None:
        self._raw.close()


class BoundedTransport(httpx2.HTTPTransport):
    """httpx's transport with the deadline backend and a byte cap on every reply."""

    ENCODINGS = "gzip, deflate"        # the ones we inflate ourselves, boundedly

    def __init__(self, max_bytes: int = DEFAULT_MAX_BYTES, max_connections: int = 4):
        super().__init__()
        self.max_bytes = max_bytes
        # HTTPTransport takes no network backend, so its pool (the one private name used here)
        # is replaced by an equal one built with ours; tests/test_llm_http.py checks it is used
        self._pool = httpcore2.ConnectionPool(ssl_context=httpx2.create_ssl_context(),
                                              max_connections=max_connections,
                                              network_backend=DeadlineBackend())

    def handle_request(self, request: httpx2.Request) -> httpx2.Response:
        request.headers["Accept-Encoding"] = self.ENCODINGS
        response = super().handle_request(request)
        encoding = response.headers.get("content-encoding", "identity")
        if _inflater(encoding) is False:
            response.close()
            raise httpx2.DecodingError(f"the reply uses Content-Encoding {encoding[:40]!r}, "
                                       f"which was not asked for")
        headers = [(k, v) for k, v in response.headers.multi_items()
                   if k.lower() not in ("content-encoding", "content-length")]
        return httpx2.Response(status_code=response.status_code, headers=headers,
                               stream=CappedStream(_sync(response.stream), encoding, self.max_bytes),
                               extensions=response.extensions)


class _Client(httpx2.Client):
    """Closes its connections when dropped: a client is made per edit (as the openai client's
    own default does)."""

    def __del__(self):
        try:
            self.close()
        except Exception:
            pass


def bounded_client(max_bytes: int = DEFAULT_MAX_BYTES) -> httpx2.Client:
    """The httpx client for the openai client: bounded replies, no redirects, no env proxies
    (a transport given to httpx replaces its proxy mounts)."""
    return _Client(transport=BoundedTransport(max_bytes), follow_redirects=False)
