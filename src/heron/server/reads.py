"""The console's plain state reads and a person's events, answered before FastAPI sees them.

`GET /api/sessions/{id}` and `GET /api/sessions/{id}?newer_than=VERSION` of a live
session are the console's most frequent requests (a page or a client polls them), and
their answer is already made: the session's state JSON, kept from its last change.
Routing, parameter validation and response objects cost several times more event-loop
time than that answer; under load (50 sessions on two cores) they were most of the
reads' latency. `FastReads` is a pure ASGI middleware inside the `Guard` (Host, body
limit and token are checked first) that sends those bytes itself. It also hands
`POST /api/sessions/{id}/events` of a live session (a JSON body, no query) to `event`,
the same validation and `LiveSession.apply` as the route's (FastAPI's routing of them
was a tenth of the loop's time under the load); `event` answers None for a body it
does not accept, and the request goes on to FastAPI, which answers it with its own
checks and messages. Anything else (other paths, other query parameters, an unknown,
broken or archived session, a bad `newer_than`) goes on to FastAPI unchanged, which
answers it as it always has.
"""

from __future__ import annotations

from collections.abc import Awaitable, Callable
from typing import TYPE_CHECKING, Any

from heron.server.security import Receive, Scope, Send, replay

if TYPE_CHECKING:
    from heron.server.live import LiveSession

PREFIX = "/api/sessions/"
#: Longest wait of a long poll (`newer_than`), seconds.
LONG_POLL = 10.0
_HEADERS = [(b"content-type", b"application/json")]
EVENTS = "/events"
#: A person's event for a live session: (status, JSON answer), or None to let FastAPI answer.
EventHandler = Callable[["LiveSession", bytes], Awaitable[tuple[int, bytes] | None]]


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
    """ASGI middleware: a live session's state reads from its kept JSON bytes, its events
    through `event`."""

    def __init__(
        self, app: Any, lookup: Callable[[str], LiveSession | None], event: EventHandler | None = None
    ) -> None:
        self.app, self.lookup, self.event = app, lookup, event

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        path = scope.get("path", "")
        if scope["type"] == "http" and path.startswith(PREFIX):
            method = scope.get("method")
            if method == "GET":
                live = self.lookup(path[len(PREFIX) :])
                after = newer_than(scope.get("query_string", b""))
                if live is not None and after is not False:
                    if after is not None:
                        await live.changed(after, timeout=LONG_POLL)
                    return await _send(send, 200, live.state_json())
            elif method == "POST" and path.endswith(EVENTS) and self.event is not None:
                live = self.lookup(path[len(PREFIX) : -len(EVENTS)])
                if live is not None and not scope.get("query_string") and _json(scope):
                    body = await _body(receive)
                    answer = await self.event(live, body)
                    if answer is not None:
                        return await _send(send, *answer)
                    receive = replay(body, receive)
        await self.app(scope, receive, send)


async def _body(receive: Receive) -> bytes:
    """The whole request body (the Guard in front has bounded its size)."""
    chunks = []
    while True:
        message = await receive()
        if message["type"] != "http.request":
            break
        chunks.append(message.get("body", b""))
        if not message.get("more_body", False):
            break
    return b"".join(chunks)


def _json(scope: Scope) -> bool:
    """Whether the request says its body is JSON (as the console's page and clients do)."""
    return any(k.lower() == b"content-type" and v == b"application/json" for k, v in scope.get("headers", []))


async def _send(send: Send, status: int, body: bytes) -> None:
    headers = [*_HEADERS, (b"content-length", str(len(body)).encode())]
    await send({"type": "http.response.start", "status": status, "headers": headers})
    await send({"type": "http.response.body", "body": body})
