"""Reading input files and writing output files, with errors that say what is wrong and where.

Every file HERON reads goes through `read_data_file` (size, encoding, depth and syntax
checked, each failure an `InputFileError` naming the file); every file it writes goes
through `write_atomic` or `atomic_target` (a temporary file in the same folder renamed
over the target), so a crash never leaves a half-written file.
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import stat
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from heron.errors import InputFileError, OutputPathError
from heron.limits import env_name, limit


def read_text_file(path: str | Path, what: str = "file") -> str:
    """The UTF-8 text of a regular file; missing, directory, device, too big, or not UTF-8 is an error."""
    p = Path(path)
    try:
        info = p.stat()
    except FileNotFoundError:
        raise InputFileError(f"{what} not found: {p}; check the path") from None
    except OSError as exc:
        raise InputFileError(f"cannot read {p}: {exc.strerror or exc}") from None
    if stat.S_ISDIR(info.st_mode):
        raise InputFileError(f"{p} is a directory, not a {what}; give the path of a file in it")
    if not stat.S_ISREG(info.st_mode):
        raise InputFileError(f"{p} is not a regular file (a device, pipe or socket); give a {what} path")
    most = limit("max_file_bytes")
    if info.st_size > most:
        raise InputFileError(
            f"{p} is {info.st_size} bytes, over the limit of {most}; "
            f"raise {env_name('max_file_bytes')} if it is right"
        )
    try:
        data = p.read_bytes()
    except OSError as exc:
        raise InputFileError(f"cannot read {p}: {exc.strerror or exc}") from None
    return decode_utf8(data, str(p))


def decode_utf8(data: bytes, label: str) -> str:
    """Decode UTF-8; a bad byte is reported by its line, column and offset."""
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        column = exc.start - (data.rfind(b"\n", 0, exc.start) + 1) + 1
        raise InputFileError(
            f"{label} is not UTF-8 text: byte 0x{data[exc.start]:02x} at line {line}, column {column} "
            f"(offset {exc.start}); save the file as UTF-8"
        ) from None


def parse_json_text(text: str, label: str) -> Any:
    """Parse JSON, with the line and column of a syntax error and a bound on nesting."""
    try:
        value = json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputFileError(
            f"{label}: malformed JSON at line {exc.lineno}, column {exc.colno}: {exc.msg}"
        ) from None
    except RecursionError:
        raise InputFileError(
            f"{label}: JSON nested deeper than {limit('max_json_depth')} levels; flatten it"
        ) from None
    check_depth(value, label)
    return value


def check_depth(value: Any, label: str) -> None:
    """Refuse data nested deeper than the limit (deep data crashes recursive code later)."""
    most = limit("max_json_depth")
    stack: list[tuple[Any, int]] = [(value, 1)]
    while stack:
        item, depth = stack.pop()
        if isinstance(item, dict | list):
            if depth > most:
                raise InputFileError(f"{label}: data nested deeper than {most} levels; flatten it")
            children = item.values() if isinstance(item, dict) else item
            stack.extend((child, depth + 1) for child in children)


def read_data_file(path: str | Path) -> Any:
    """Parse a JSON or YAML file (by extension; JSON otherwise)."""
    p = Path(path)
    text = read_text_file(p)
    if not text.strip():
        raise InputFileError(f"{p} is empty; it must hold a JSON object")
    if p.suffix.lower() not in (".yaml", ".yml"):
        return parse_json_text(text, str(p))
    import yaml  # only for YAML files: 15 ms of every start-up otherwise

    try:
        value = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or "syntax error"
        raise InputFileError(f"{p}: malformed YAML{where}: {problem}") from None
    except RecursionError:
        raise InputFileError(f"{p}: YAML nested too deeply; flatten it") from None
    check_depth(value, str(p))
    return value


_CONTROL = re.compile(r"[\x00-\x1f\x7f-\x9f]")


def printable(text: object) -> str:
    """`text` with control characters (terminal escapes, newlines) shown as `\\xNN` escapes."""
    return _CONTROL.sub(lambda m: f"\\x{ord(m.group()):02x}", str(text))


def check_output_path(path: str | Path, what: str, suffixes: tuple[str, ...] | None = None) -> Path:
    """Check, before any work is done, that `path` can be written: folder exists and is writable."""
    p = Path(path)
    if suffixes is not None and p.suffix.lower() not in suffixes:
        raise OutputPathError(
            f"{what} {p}: unknown file type {p.suffix or '(none)'!r}; use one of {', '.join(suffixes)}"
        )
    if p.is_dir():
        raise OutputPathError(f"{what} {p} is a directory; give a file name")
    if p.exists() and not p.is_file():
        raise OutputPathError(f"{what} {p} is not a regular file; give a file path")
    probe_folder(p.parent, what)
    return p


def probe_folder(folder: Path, what: str) -> None:
    """Create (and remove) a temporary file in `folder`: the only sure test that it can be written."""
    if not folder.exists():
        raise OutputPathError(f"{what}: folder {folder} does not exist; create it first")
    if not folder.is_dir():
        raise OutputPathError(f"{what}: {folder} is not a folder")
    try:
        import tempfile  # only when writing (2 ms of every start-up)

        fd, name = tempfile.mkstemp(dir=folder, prefix=".heron-probe-")
    except OSError as exc:
        raise OutputPathError(f"{what}: cannot write in {folder}: {exc.strerror or exc}") from None
    os.close(fd)
    os.unlink(name)


@contextlib.contextmanager
def atomic_target(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path next to `path`; on success it is renamed over `path`, else removed.

    The file gets the mode a plain `open(path, "w")` would give (0666 less the umask, or the
    mode of the file it replaces), not `tempfile.mkstemp`'s private 0600: results are
    meant to be read by colleagues.
    """
    p = Path(path)
    import secrets

    tmp = p.parent / f".{p.name}.{secrets.token_hex(6)}.tmp"
    try:
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
    except OSError as exc:
        raise OutputPathError(f"cannot write {p}: {exc.strerror or exc}") from None
    os.close(fd)
    try:
        with contextlib.suppress(FileNotFoundError):
            os.chmod(tmp, p.stat().st_mode & 0o7777)
        yield tmp
        with open(tmp, "rb") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, p)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_atomic(path: str | Path, data: str | bytes) -> Path:
    """Write the whole of `data` to `path` or nothing (temp file + fsync + rename)."""
    p = Path(path)
    with atomic_target(p) as tmp:
        if isinstance(data, str):
            tmp.write_text(data, encoding="utf-8")
        else:
            tmp.write_bytes(data)
    return p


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
        elif err.get("type") == "finite_number":
            msg = "must be a finite number (not NaN or Infinity)"
        elif err.get("type") == "value_error":
            msg = msg.removeprefix("Value error, ")  # our own validators' words, as they are
        parts.append(f"{loc}: {msg}" if loc else msg)
    more = len(errors()) - 3
    tail = f" (+{more} more)" if more > 0 else ""
    return f"{what}: " + "; ".join(parts) + tail
