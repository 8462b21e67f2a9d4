"""Small I/O helpers shared by every stage: atomic writes and strict JSON reads."""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Any

__all__ = ["atomic_write_text", "atomic_write_json", "read_json", "read_user_file", "check_header"]


def atomic_write_text(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` to ``path`` atomically (temporary file in the same folder, then rename).

    A reader never sees a half-written file, and an existing file is kept intact
    if writing fails.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "a.txt"
    >>> _ = atomic_write_text(p, "hello")
    >>> p.read_text()
    'hello'
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="\n") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    return path


def atomic_write_json(path: str | os.PathLike, data: Any) -> Path:
    """Write ``data`` as indented, key-sorted JSON, atomically (byte-identical for equal data)."""
    return atomic_write_text(path, json.dumps(data, indent=1, sort_keys=True, allow_nan=False) + "\n")


def read_json(path: str | os.PathLike, error: type[Exception]) -> Any:
    """Read a JSON file, raising ``error`` with the file name on any I/O or syntax fault."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise error(f"{path}: cannot read file ({exc.strerror or exc})") from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise error(f"{path}:{exc.lineno}:{exc.colno}: not valid JSON ({exc.msg})") from None


def read_user_file(name_or_path, suffix: str, error: type[Exception], what: str) -> tuple[str, str] | None:
    """``(text, source)`` when ``name_or_path`` names a file (by suffix, a '/', or existence), else ``None``.

    Used by the loaders that accept either a built-in name or a user's file; an
    unreadable file raises ``error`` naming it.
    """
    p = Path(name_or_path)
    if not (p.suffix == suffix or "/" in str(name_or_path) or p.exists()):
        return None
    try:
        return p.read_text(encoding="utf-8"), str(p)
    except OSError as exc:
        raise error(f"{p}: cannot read {what} ({exc.strerror or exc})") from None


def check_header(data, *, schema: str, version: int, error: type[Exception], source) -> dict:
    """Check that a loaded JSON document is an object with the expected ``schema`` and ``version``.

    Raises ``error`` naming ``source`` and the JSON path (``$``, ``$.schema``, ``$.version``).
    """
    if not isinstance(data, dict):
        raise error(f"{source}: $: expected an object, got {type(data).__name__}")
    if data.get("schema") != schema:
        raise error(f"{source}: $.schema: expected {schema!r}, got {data.get('schema')!r}")
    if data.get("version") != version:
        raise error(f"{source}: $.version: expected {version}, got {data.get('version')!r}")
    return data
