"""The console's front door: Host allow-list, request body limit, token and session cookie.

One pure ASGI middleware (`Guard`) runs before FastAPI sees a request:

- on a loopback bind, only `Host: 127.0.0.1 | localhost | [::1]` is served (a page on
  another site cannot reach the console through DNS rebinding);
- a body over the limit is refused with 413 before it is parsed;
- with a token, every request must carry `Authorization: Bearer TOKEN` or the session
  cookie that `POST /login` sets (HttpOnly, SameSite=Strict); tokens are compared as
  bytes in constant time, so any byte sequence is a wrong token, never a crash. The
  token never appears in a URL.
"""

from __future__ import annotations

import hashlib
import hmac
import json
from collections.abc import Awaitable, Callable
from typing import Any

COOKIE = "heron_session"
LOOPBACK_HOSTS = frozenset({"127.0.0.1", "localhost", "::1"})
#: Paths served without a token: the login form and the page's static assets.
PUBLIC_PREFIXES = ("/login", "/static/")

Scope = dict[str, Any]
Receive = Callable[[], Awaitable[dict]]
Send = Callable[[dict], Awaitable[None]]


def cookie_value(token: str) -> str:
    """The session cookie for `token`: derived from it, so a restart keeps people logged in."""
    return hmac.new(token.encode("utf-8"), b"heron-console-session", hashlib.sha256).hexdigest()


def token_matches(given: bytes, token: str) -> bool:
    """Constant-time comparison of raw bytes (any header bytes, any token characters)."""
    return hmac.compare_digest(given, token.encode("utf-8"))


def host_name(host: bytes) -> str:
    """The name part of a Host header (`[::1]:8000` -> `::1`, `localhost:80` -> `localhost`)."""
    text = host.decode("latin-1").strip().lower()
    if text.startswith("["):
        return text[1 : text.find("]")] if "]" in text else text
    return text.rsplit(":", 1)[0] if text.count(":") == 1 else text


class Guard:
    """ASGI middleware enforcing the Host allow-list, the body limit and the token."""

    def __init__(self, app: Any, token: str | None, loopback_only: bool, max_body: int) -> None:
        self.app, self.token, self.loopback_only, self.max_body = app, token, loopback_only, max_body
        self.cookie = cookie_value(token).encode() if token else b""

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        headers: dict[bytes, bytes] = {}
        for name, value in scope.get("headers", []):
            headers.setdefault(name.lower(), value)
        if self.loopback_only and host_name(headers.get(b"host", b"")) not in LOOPBACK_HOSTS:
            return await _answer(send, 421, "this console only answers to Host 127.0.0.1, localhost or [::1]")
        length = headers.get(b"content-length", b"0").strip() or b"0"
        if not length.isdigit() or int(length) > self.max_body:
            return await _answer(send, 413, f"the request body is over {self.max_body} bytes")
        if self.token and not self._authorised(scope, headers):
            if scope.get("method") == "GET" and scope.get("path") == "/":
                return await _redirect(send, "/login")
            return await _answer(
                send,
                401,
                "wrong or missing token: send Authorization: Bearer <HERON_TOKEN> or log in at /login",
            )
        body = await _read_body(receive, self.max_body)
        if body is None:
            return await _answer(send, 413, f"the request body is over {self.max_body} bytes")
        await self.app(scope, replay(body, receive), send)

    def _authorised(self, scope: Scope, headers: dict[bytes, bytes]) -> bool:
        path = scope.get("path", "")
        if any(path == p.rstrip("/") or path.startswith(p) for p in PUBLIC_PREFIXES):
            return True
        auth = headers.get(b"authorization", b"")
        if auth[:7].lower() == b"bearer " and self.token is not None:
            return token_matches(auth[7:].strip(), self.token)
        return hmac.compare_digest(_cookie(headers.get(b"cookie", b""), COOKIE.encode()), self.cookie)


def _cookie(header: bytes, name: bytes) -> bytes:
    for part in header.split(b";"):
        key, _, value = part.strip().partition(b"=")
        if key == name:
            return value
    return b""


async def _read_body(receive: Receive, most: int) -> bytes | None:
    """The whole request body, or None when it grows over `most` (chunked bodies included)."""
    chunks: list[bytes] = []
    size = 0
    while True:
        message = await receive()
        if message["type"] != "http.request":
            break
        chunk = message.get("body", b"")
        size += len(chunk)
        if size > most:
            return None
        chunks.append(chunk)
        if not message.get("more_body", False):
            break
    return b"".join(chunks)


def replay(body: bytes, receive: Receive) -> Receive:
    """`receive`, with `body` (already read from it) handed out first, whole."""
    sent = False

    async def inner() -> dict:
        nonlocal sent
        if not sent:
            sent = True
            return {"type": "http.request", "body": body, "more_body": False}
        return await receive()

    return inner


async def _answer(send: Send, status: int, detail: str) -> None:
    data = json.dumps({"detail": detail}).encode()
    headers = [(b"content-type", b"application/json"), (b"content-length", str(len(data)).encode())]
    await send({"type": "http.response.start", "status": status, "headers": headers})
    await send({"type": "http.response.body", "body": data})


async def _redirect(send: Send, location: str) -> None:
    headers = [(b"location", location.encode()), (b"content-length", b"0")]
    await send({"type": "http.response.start", "status": 303, "headers": headers})
    await send({"type": "http.response.body", "body": b""})
