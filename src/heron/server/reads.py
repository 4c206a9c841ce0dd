"""The console's plain state reads, answered before FastAPI sees them.

`GET /api/sessions/{id}` and `GET /api/sessions/{id}?newer_than=VERSION` of a live
session are the console's most frequent requests (a page or a client polls them), and
their answer is already made: the session's state JSON, kept from its last change.
Routing, parameter validation and response objects cost several times more event-loop
time than that answer; under load (50 sessions on two cores) they were most of the
reads' latency. `FastReads` is a pure ASGI middleware inside the `Guard` (Host, body
limit and token are checked first) that sends those bytes itself. Anything else (other
paths, other query parameters, an unknown, broken or archived session, a bad
`newer_than`) goes on to FastAPI unchanged, which answers it as it always has.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from heron.server.security import Receive, Scope, Send

if TYPE_CHECKING:
    from heron.server.live import LiveSession

PREFIX = "/api/sessions/"
#: Longest wait of a long poll (`newer_than`), seconds.
LONG_POLL = 10.0
_HEADERS = [(b"content-type", b"application/json")]


def newer_than(query: bytes) -> int | bool | None:
    """The `newer_than` of a read's query: None without one, False if the query is anything
    else (FastAPI then answers it, with its own checks)."""
    if not query:
        return None
    name, sep, value = query.partition(b"=")
    if name != b"newer_than" or not sep or b"&" in value:
        return False
    text = value.decode("latin-1")
    digits = text[1:] if text[:1] == "-" else text
    return int(text) if digits.isdigit() and len(digits) <= 18 else False


class FastReads:
    """ASGI middleware: a live session's state reads from its kept JSON bytes."""

    def __init__(self, app: Any, lookup: Callable[[str], LiveSession | None]) -> None:
        self.app, self.lookup = app, lookup

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        path = scope.get("path", "")
        if scope["type"] == "http" and scope.get("method") == "GET" and path.startswith(PREFIX):
            live = self.lookup(path[len(PREFIX) :])
            after = newer_than(scope.get("query_string", b""))
            if live is not None and after is not False:
                if after is not None:
                    await live.changed(after, timeout=LONG_POLL)
                body = live.state_json()
                headers = [*_HEADERS, (b"content-length", str(len(body)).encode())]
                await send({"type": "http.response.start", "status": 200, "headers": headers})
                await send({"type": "http.response.body", "body": body})
                return
        await self.app(scope, receive, send)
