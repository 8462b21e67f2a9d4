"""Small I/O helpers shared by every stage: atomic writes and strict JSON reads."""

from __future__ import annotations

import functools
import glob
import hashlib
import json
import os
import tempfile
from importlib import resources
from pathlib import Path
from typing import Any

__all__ = ["atomic_write_text", "atomic_write_npz", "read_npz", "remove_stale_temporaries", "validate_schema", "SCHEMAS", "atomic_write_json", "read_json", "loads_json", "read_user_file", "check_header", "MAX_INT_DIGITS"]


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
    return atomic_write_bytes(path, text.encode("utf-8"))


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically, as :func:`atomic_write_text` does text."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    remove_stale_temporaries(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.{os.getpid()}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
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


def atomic_write_npz(path: str | os.PathLike, **arrays) -> Path:
    """Write numpy arrays to ``path`` as a compressed ``.npz``, atomically (:func:`atomic_write_bytes`)."""
    import io

    import numpy as np
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)
    return atomic_write_bytes(path, buf.getvalue())


def read_npz(path: str | os.PathLike) -> dict:
    """The arrays of an ``.npz`` file, read without pickles (nothing in it is executed).

    Raises ``OSError`` for a file that cannot be read and ``ValueError`` (a
    :class:`~polhom_logic.exceptions.ParameterError` naming the file, for one that is no zip
    archive) for one that is not an ``.npz`` or holds pickled objects.
    """
    import zipfile

    import numpy as np

    from .exceptions import ParameterError
    with open(path, "rb"):                      # an unreadable file: the OSError that says why
        pass
    if not zipfile.is_zipfile(path):            # np.load would try it as a pickle (and say so)
        raise ParameterError(f"{path}: not an .npz file (no zip archive)")
    try:
        with np.load(path, allow_pickle=False) as data:
            return {k: data[k] for k in data.files}
    except zipfile.BadZipFile as exc:
        raise ParameterError(f"{path}: not an .npz file ({exc})") from None


def remove_stale_temporaries(path: str | os.PathLike) -> list[Path]:
    """Delete the temporary files that killed writers of ``path`` left (``.NAME.PID.*.tmp`` whose PID is gone).

    A writer that is still running keeps its file; so does any file not of that form.
    Returns the files deleted.
    """
    path = Path(path)
    gone = []
    for p in path.parent.glob(f".{glob.escape(path.name)}.*.tmp"):
        parts = p.name[len(path.name) + 2:].split(".")
        if len(parts) < 3 or not parts[0].isdigit():
            continue
        try:
            os.kill(int(parts[0]), 0)          # signal 0: is that process alive?
            continue
        except ProcessLookupError:
            pass
        except (PermissionError, OverflowError):  # alive but another user's, or not a real pid
            continue
        try:
            p.unlink()
            gone.append(p)
        except FileNotFoundError:
            pass
    return gone


def file_sha256(path: str | os.PathLike) -> str:
    """The SHA-256 of a file's bytes, in hex (``OSError`` where it cannot be read)."""
    with open(path, "rb") as fh:
        return hashlib.sha256(fh.read()).hexdigest()


def atomic_write_json(path: str | os.PathLike, data: Any) -> Path:
    """Write ``data`` as indented, key-sorted JSON, atomically (byte-identical for equal data)."""
    return atomic_write_text(path, json.dumps(data, indent=1, sort_keys=True, allow_nan=False) + "\n")


#: Largest number of digits of an integer in a file (int64 holds 18 safely).
MAX_INT_DIGITS = 18


class _Refused:
    """A value the reader refuses, kept in place while parsing so the fault can be located by its JSON path."""

    __slots__ = ("message",)

    def __init__(self, message: str):
        self.message = message


def _int(text: str):
    if len(text.lstrip("-")) > MAX_INT_DIGITS:
        return _Refused(f"an integer of {len(text.lstrip('-'))} digits (at most {MAX_INT_DIGITS})")
    return int(text)


def _float(text: str):
    v = float(text)
    if v in (float("inf"), float("-inf")):
        return _Refused(f"the number {text[:40]} is out of range (finite numbers only)")
    return v


def _constant(text: str):
    return _Refused(f"{text} is not a number JSON allows (finite numbers only)")


def _first_refused(doc, path: str = "$"):
    """``(JSON path, message)`` of the first refused value in a parsed document, depth first, or ``None``."""
    stack = [(doc, path)]
    while stack:
        v, p = stack.pop()
        if isinstance(v, _Refused):
            return p, v.message
        if isinstance(v, dict):
            stack.extend(reversed([(x, f"{p}.{k}" if str(k).isidentifier() else f"{p}[{json.dumps(k)}]")
                                   for k, x in v.items()]))
        elif isinstance(v, list):
            stack.extend(reversed([(x, f"{p}[{i}]") for i, x in enumerate(v)]))
    return None


def loads_json(data: bytes | str, error: type[Exception], source: str) -> Any:
    """Parse JSON strictly: UTF-8, finite numbers, integers of at most 18 digits, bounded nesting.

    Every fault raises ``error`` with ``source`` (and the line and column where JSON's
    parser knows them): invalid UTF-8, syntax, ``NaN``/``Infinity``, numbers out of
    range, nesting too deep for the parser.

    >>> loads_json('{"a": [1, 2.5]}', ValueError, "x.json")
    {'a': [1, 2.5]}
    >>> loads_json('{"a": NaN}', ValueError, "x.json")
    Traceback (most recent call last):
    ...
    ValueError: x.json: $.a: NaN is not a number JSON allows (finite numbers only)
    """
    if isinstance(data, bytes):
        try:
            data = data.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise error(f"{source}: not UTF-8 text (byte {exc.start}: {exc.reason})") from None
    refused = []

    def hook(fn):
        def parse(text):
            v = fn(text)
            if isinstance(v, _Refused):
                refused.append(v)
            return v
        return parse
    try:
        doc = json.loads(data, parse_int=hook(_int), parse_float=hook(_float), parse_constant=hook(_constant))
    except json.JSONDecodeError as exc:
        raise error(f"{source}:{exc.lineno}:{exc.colno}: not valid JSON ({exc.msg})") from None
    except RecursionError:
        raise error(f"{source}: JSON nested too deeply to read") from None
    if not refused:
        return doc
    found = _first_refused(doc)
    if found is not None:
        raise error(f"{source}: {found[0]}: {found[1]}")
    return doc


def read_json(path: str | os.PathLike, error: type[Exception]) -> Any:
    """Read a JSON file with :func:`loads_json`, raising ``error`` with the file name on any I/O or syntax fault."""
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise error(f"{path}: cannot read file ({exc.strerror or exc})") from None
    return loads_json(data, error, str(path))


def read_user_file(name_or_path, suffix: str, error: type[Exception], what: str) -> tuple[str, str] | None:
    """``(text, source)`` when ``name_or_path`` names a file (by suffix, a "/", or an existing file), else ``None``.

    Used by the loaders that accept either a built-in name or a user's file; an
    unreadable file raises ``error`` naming it.
    """
    p = Path(name_or_path)
    if not (p.suffix == suffix or "/" in str(name_or_path) or p.is_file()):
        return None
    try:
        return p.read_bytes().decode("utf-8"), str(p)
    except OSError as exc:
        raise error(f"{p}: cannot read {what} ({exc.strerror or exc})") from None
    except UnicodeDecodeError as exc:
        raise error(f"{p}: cannot read {what}: not UTF-8 text (byte {exc.start}: {exc.reason})") from None


@functools.lru_cache(maxsize=None)
def _schema_docs() -> dict:
    files = resources.files("polhom_logic.schemas")
    return {n: json.loads((files / f"{n}.schema.json").read_text(encoding="utf-8")) for n in SCHEMAS}


@functools.lru_cache(maxsize=None)
def _validator(kind: str):
    import jsonschema
    import referencing

    docs = _schema_docs()
    registry = referencing.Registry().with_resources(
        [(d["$id"], referencing.Resource.from_contents(d)) for d in docs.values()])
    return jsonschema.Draft202012Validator(docs[kind], registry=registry)


@functools.lru_cache(maxsize=None)
def _fast_validator(kind: str):
    """The compiled validator of ``kind`` (jsonschema-rs), or ``None`` where it is not installed."""
    try:
        import jsonschema_rs
    except ImportError:            # pragma: no cover - a platform without its wheel: jsonschema alone
        return None
    docs = _schema_docs()
    try:
        registry = jsonschema_rs.Registry([(d["$id"], d) for d in docs.values()])
        return jsonschema_rs.Draft202012Validator(docs[kind], registry=registry)
    except Exception:              # pragma: no cover - an API it lacks: jsonschema alone
        return None


#: The file formats with a JSON Schema in ``polhom_logic/schemas/``.
SCHEMAS = ("policy", "skill", "rules", "store")


def validate_schema(doc, kind: str, error: type[Exception], source, root: str = "$") -> None:
    """Check ``doc`` against the shipped JSON Schema of ``kind``; raise ``error`` naming the JSON path.

    >>> validate_schema({"schema": "polhom_logic.store", "version": 1, "skills": [], "concepts": {}},
    ...                 "store", ValueError, "index.json")
    Traceback (most recent call last):
    ...
    ValueError: index.json: $.skills: [] is not of type 'object'
    """
    from jsonschema.exceptions import best_match

    fast = _fast_validator(kind)      # a valid document passes here, ~300x faster than jsonschema's own check
    try:
        if fast is not None and fast.is_valid(doc):
            return
    except (ValueError, TypeError, OverflowError):     # a value it cannot read (e.g. a huge int): the full check decides
        pass
    # an invalid one (or one the fast check cannot read) is checked again by jsonschema, whose message names the fault
    err = best_match(_validator(kind).iter_errors(doc))
    if err is not None:
        msg = " ".join(err.message.split())
        raise error(f"{source}: {root}{err.json_path[1:]}: {msg if len(msg) <= 200 else msg[:200] + '...'}")


def check_header(data, *, schema: str, version, error: type[Exception], source, root: str = "$") -> dict:
    """Check that a loaded JSON document is an object with the expected ``schema`` and ``version``.

    Raises ``error`` naming ``source`` and the JSON path (``$``, ``$.schema``, ``$.version``).
    """
    if not isinstance(data, dict):
        raise error(f"{source}: {root}: expected an object, got {type(data).__name__}")
    if data.get("schema") != schema:
        raise error(f"{source}: {root}.schema: expected {schema!r}, got {data.get('schema')!r:.80}")
    versions = (version,) if isinstance(version, int) else tuple(version)
    if isinstance(data.get("version"), bool) or data.get("version") not in versions:
        want = versions[0] if len(versions) == 1 else f"one of {', '.join(map(str, versions))}"
        raise error(f"{source}: {root}.version: expected {want}, got {data.get('version')!r:.80}")
    return data
