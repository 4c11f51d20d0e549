"""A small TOML writer and the splice that replaces one table of a case file.

The tuned case keeps every byte of the original outside ``[gains]``, so
comments, notes and layout survive; only the body of the ``[gains]`` table
is regenerated.  The writer covers the value kinds a case file holds:
strings, booleans, integers, floats, lists (of any of these, nested) and
inline tables.  Floats are written with ``repr``, which round-trips exactly.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping
from typing import Any

import numpy as np

from verify.errors import ArgumentError

__all__ = ["format_value", "gains_text", "replace_table"]

_ESCAPES = {'"': '\\"', "\\": "\\\\", "\n": "\\n", "\t": "\\t", "\r": "\\r"}
_BARE = set("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789_-")


def _key(name: str) -> str:
    return name if name and set(name) <= _BARE else _string(name)


def _string(text: str) -> str:
    out = []
    for ch in text:
        if ch in _ESCAPES:
            out.append(_ESCAPES[ch])
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\u{ord(ch):04x}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def format_value(value: Any) -> str:
    """TOML text of one value (numpy arrays become lists, 0-d arrays numbers)."""
    if isinstance(value, np.ndarray):
        value = value.tolist()
    elif isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ArgumentError("value", f"TOML case files hold finite numbers only, got {value!r}")
        # an integral float is written as an integer, the way case files write gains
        return str(int(value)) if value.is_integer() and abs(value) < 2**53 else repr(value)
    if isinstance(value, str):
        return _string(value)
    if isinstance(value, list | tuple):
        return "[" + ", ".join(format_value(v) for v in value) + "]"
    if isinstance(value, Mapping):
        return "{" + ", ".join(f"{_key(k)} = {format_value(v)}" for k, v in value.items()) + "}"
    raise ArgumentError("value", f"no TOML form for {type(value).__name__}")


def _plain(value: Any) -> Any:
    """A value as tomllib would read it back (numpy to Python, tuples to lists)."""
    if isinstance(value, np.ndarray | np.generic):
        return _plain(value.tolist())
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if isinstance(value, Mapping):
        return {k: _plain(v) for k, v in value.items()}
    return value


def _table_span(text: str, name: str) -> tuple[int, int] | None:
    """Character range of a top-level table's body: after its header line, to the next header.

    Scans line by line keeping track of brackets and strings, so the rows
    of a multi-line matrix (lines starting with ``[``) are not taken for
    table headers.
    """
    lines = text.splitlines(keepends=True)
    depth, offset, start = 0, 0, None
    for line in lines:
        stripped = line.strip()
        if depth == 0 and stripped.startswith("["):
            header = stripped.split("#", 1)[0].strip()
            if start is not None:
                return start, offset
            if header == f"[{name}]":
                start = offset + len(line)
                offset += len(line)
                continue
        depth = _depth_after(line, depth)
        offset += len(line)
    return (start, len(text)) if start is not None else None


def _depth_after(line: str, depth: int) -> int:
    """Bracket depth after a line, ignoring brackets inside strings and comments."""
    quote = None
    i = 0
    while i < len(line):
        ch = line[i]
        if quote:
            if ch == "\\" and quote == '"':
                i += 1
            elif ch == quote:
                quote = None
        elif ch in "\"'":
            quote = ch
        elif ch == "#":
            break
        elif ch in "[{":
            depth += 1
        elif ch in "]}":
            depth -= 1
        i += 1
    return depth


def gains_text(values: Mapping[str, Any], comment: str = "") -> str:
    """A gain file: the gains at the top level, as a case's ``[gains]`` table writes them.

    Checked to read back to ``values`` (a mismatch is a bug of this writer: RuntimeError).
    """
    text = "".join(f"# {line}\n" for line in comment.splitlines() if line)
    text += "".join(f"{_key(k)} = {format_value(v)}\n" for k, v in values.items())
    if tomllib.loads(text) != {k: _plain(v) for k, v in values.items()}:
        raise RuntimeError("the gain file does not round-trip through tomllib")
    return text


def replace_table(text: str, name: str, values: Mapping[str, Any], comment: str = "") -> str:
    """The TOML ``text`` with table ``name`` replaced by ``values``, the rest verbatim.

    The result is checked to parse to the original data with only that table
    changed; a mismatch is a bug of this writer and raises ``RuntimeError``.
    """
    body = "".join(f"# {line}\n" for line in comment.splitlines() if line)
    body += "".join(f"{_key(k)} = {format_value(v)}\n" for k, v in values.items())
    span = _table_span(text, name)
    if span is None:
        sep = "" if text.endswith("\n") or not text else "\n"
        new = f"{text}{sep}\n[{name}]\n{body}"
    else:
        start, end = span
        new = text[:start] + body + "\n" + text[end:].lstrip("\n")
    expected = tomllib.loads(text)
    expected[name] = {k: _plain(v) for k, v in values.items()}
    if tomllib.loads(new) != expected:
        raise RuntimeError(f"the rewritten [{name}] table does not round-trip through tomllib")
    return new
