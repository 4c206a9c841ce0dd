"""A local OpenAI-compatible server on 127.0.0.1 that replays scripted answers.

Each scripted item is one reply: {"content": text}, {"status": 500}, {"sleep": s}
(then the next item, or nothing if it is the last), or {"reject_schema": true} (HTTP
400 when the request asks for JSON-schema output). Requests are recorded.
"""

from __future__ import annotations

import contextlib
import json
import threading
import time
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

DATA = Path(__file__).resolve().parent / "data" / "llm"


def recorded(name: str) -> str:
    return (DATA / name).read_text()


class FakeLLM:
    def __init__(self, script: list[dict]) -> None:
        self.script = list(script)
        self.requests: list[dict] = []
        self._lock = threading.Lock()
        fake = self

        class Handler(BaseHTTPRequestHandler):
            def log_message(self, *args) -> None:  # keep test output clean
                pass

            def do_POST(self) -> None:
                length = int(self.headers.get("Content-Length", 0))
                body = json.loads(self.rfile.read(length) or b"{}")
                with fake._lock:
                    fake.requests.append(body)
                    item = (
                        fake.script.pop(0) if fake.script else {"status": 500, "content": "script exhausted"}
                    )
                if item.get("sleep"):
                    time.sleep(item["sleep"])
                if item.get("reject_schema") and "response_format" in body:
                    with fake._lock:
                        fake.script.insert(0, {k: v for k, v in item.items() if k != "reject_schema"})
                    return self._reply(400, {"error": {"message": "response_format is not supported"}})
                if "status" in item:
                    return self._reply(item["status"], {"error": {"message": item.get("content", "fail")}})
                self._reply(
                    200,
                    {
                        "id": "fake",
                        "object": "chat.completion",
                        "created": 0,
                        "model": body.get("model", ""),
                        "choices": [
                            {
                                "index": 0,
                                "finish_reason": "stop",
                                "message": {"role": "assistant", "content": item["content"]},
                            }
                        ],
                        "usage": {"prompt_tokens": 1, "completion_tokens": 1, "total_tokens": 2},
                    },
                )

            def _reply(self, status: int, payload: dict) -> None:
                data = json.dumps(payload).encode()
                self.send_response(status)
                self.send_header("Content-Type", "application/json")
                self.send_header("Content-Length", str(len(data)))
                self.end_headers()
                with contextlib.suppress(BrokenPipeError, ConnectionResetError):
                    self.wfile.write(data)

        self.server = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.server.daemon_threads = True
        self.thread = threading.Thread(target=self.server.serve_forever, daemon=True)

    @property
    def url(self) -> str:
        return f"http://127.0.0.1:{self.server.server_address[1]}/v1"

    def __enter__(self) -> FakeLLM:
        self.thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self.server.shutdown()
        self.server.server_close()
