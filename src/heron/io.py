"""Reading JSON/YAML input files with errors that say what is wrong and where."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import yaml

from heron.errors import InputFileError


def read_data_file(path: str | Path) -> Any:
    """Parse a JSON or YAML file (by extension; JSON otherwise)."""
    p = Path(path)
    if not p.is_file():
        raise InputFileError(f"file not found: {p}; check the path")
    text = p.read_text(encoding="utf-8")
    if p.suffix.lower() in (".yaml", ".yml"):
        try:
            return yaml.safe_load(text)
        except yaml.YAMLError as exc:
            mark = getattr(exc, "problem_mark", None)
            where = f" at line {mark.line + 1}" if mark else ""
            raise InputFileError(f"{p}: malformed YAML{where}: {exc}") from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputFileError(
            f"{p}: malformed JSON at line {exc.lineno}, column {exc.colno}: {exc.msg}"
        ) from None


def format_validation_error(exc: Exception, what: str) -> str:
    """One line from a pydantic ValidationError: the first problems, with their paths."""
    errors = getattr(exc, "errors", None)
    if errors is None:
        return f"{what}: {exc}"
    parts = []
    for err in errors()[:3]:
        loc = ".".join(str(p) for p in err.get("loc", ()))
        msg = err.get("msg", "")
        if err.get("type") == "extra_forbidden":
            msg = "unknown key (remove it; see the file format in the README)"
        parts.append(f"{loc}: {msg}" if loc else msg)
    more = len(errors()) - 3
    tail = f" (+{more} more)" if more > 0 else ""
    return f"{what}: " + "; ".join(parts) + tail
