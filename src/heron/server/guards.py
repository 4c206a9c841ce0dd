"""The console's error responses, its login, and the archiving of finished sessions.

Error responses never echo the input back: a NaN in a body is a 422 naming the field,
not a 500 from a JSON encoder that cannot write NaN, and a 10 MB field is not sent back.
"""

from __future__ import annotations

import json
import time
from importlib import resources
from typing import TYPE_CHECKING
from urllib.parse import parse_qs

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import HTMLResponse, JSONResponse, RedirectResponse, Response

from heron.limits import limit
from heron.server.security import COOKIE, cookie_value, token_matches

if TYPE_CHECKING:
    from heron.server.store import EventStore


def add_error_handlers(app: FastAPI) -> None:
    """422 for a malformed body: the field and the problem, never the value itself."""

    @app.exception_handler(RequestValidationError)
    async def invalid(_request: Request, exc: RequestValidationError) -> JSONResponse:
        detail = []
        for err in exc.errors()[:5]:
            msg = str(err.get("msg", "invalid"))
            if err.get("type") == "finite_number":
                msg = "must be a finite number (not NaN or Infinity)"
            loc = [p if isinstance(p, int) else str(p)[:60] for p in err.get("loc", ())]
            detail.append({"loc": loc, "msg": msg[:200], "type": str(err.get("type", ""))})
        return JSONResponse({"detail": detail}, status_code=422)


def add_login(app: FastAPI, token: str | None) -> None:
    """GET /login: a form; POST /login: the token in, an HttpOnly SameSite=Strict cookie out."""

    def form(message: str = "", status: int = 200) -> HTMLResponse:
        page = (resources.files("heron.server") / "login.html").read_text(encoding="utf-8")
        return HTMLResponse(page.replace("{message}", message), status_code=status)

    @app.get("/login", include_in_schema=False)
    async def login_form() -> Response:
        return form() if token else RedirectResponse("/", status_code=303)

    @app.post("/login", include_in_schema=False)
    async def login(request: Request) -> Response:
        if not token:
            return RedirectResponse("/", status_code=303)
        given = _given_token(await request.body(), request.headers.get("content-type", ""))
        if given is None or not token_matches(given, token):
            return form("That token is not right.", status=401)
        answer = RedirectResponse("/", status_code=303)
        answer.set_cookie(
            COOKIE,
            cookie_value(token),
            httponly=True,
            samesite="strict",
            secure=request.url.scheme == "https",
            path="/",
        )
        return answer


def _given_token(body: bytes, content_type: str) -> bytes | None:
    """The token of a login form (urlencoded) or a JSON body `{"token": ...}`, as bytes."""
    if content_type.startswith("application/json"):
        try:
            data = json.loads(body)
        except (ValueError, RecursionError):
            return None
        value = data.get("token") if isinstance(data, dict) else None
        return value.encode("utf-8") if isinstance(value, str) else None
    values = parse_qs(body.decode("utf-8", errors="replace")).get("token")
    return values[0].encode("utf-8") if values else None


def archive_seconds() -> float:
    """HERON_ARCHIVE_AFTER: seconds a finished session stays live before it is archived."""
    return float(limit("archive_after_s"))


def archive_due(store: EventStore, finished: list[str], after: float) -> list[str]:
    """Record when each of the `finished` sessions was first seen finished and archive those
    finished at least `after` seconds ago; their ids. Only the store is touched, so the
    console runs it in a thread: each first record is a commit that waits for the disk and
    for the writer thread's batch, which on the event loop stalled every request."""
    now = time.time()
    archived = []
    for sid in finished:
        if now - store.mark_finished(sid, now) >= after:
            store.archive(sid, now)
            archived.append(sid)
    return archived
