"""The user's private cache directory and digest-checked entries in it.

Anything verify keeps between runs (compiled simulation libraries, certified
constants, derived expressions: :mod:`verify.model.stored`) lives under
``$XDG_CACHE_HOME/verify`` (falling back to ``~/.cache/verify``), never in the
shared temporary folder, where another user could plant a file under a
predictable name.

* Every folder is created with mode 0700, and an existing one is refused
  unless it is a real directory (not a symbolic link) owned by the user
  and not writable by group or others: only the user can then place a
  file there.
* Every entry is named by the caller after a hash of what it was made
  from, and written atomically (:func:`verify.atomic.atomic_write`).
* :func:`record_digest` stores the SHA-256 of an entry's bytes beside it
  when the entry is made; :func:`read_verified` compares it before the entry
  is used.  The private folder keeps other users out; the digest catches
  corruption, partial writes and a file copied over the entry.
* :func:`stored_value` keeps a derived result as JSON data, used only when
  it decodes (every field checked) and stored only when its JSON decodes to
  an equal value.
* One switch turns every cache of results off: :func:`disable` (``--no-cache``)
  or ``VERIFY_NO_CACHE=1`` (:func:`enabled`).  Compiled simulation libraries
  are not results and are kept regardless.
"""

from __future__ import annotations

import hashlib
import json
import os
import stat
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import TypeVar

from verify.atomic import PRIVATE, atomic_write
from verify.errors import InputError

__all__ = [
    "cache_dir",
    "digest_path",
    "disable",
    "enabled",
    "entry_name",
    "package_digest",
    "read_verified",
    "record_digest",
    "source_digest",
    "stored_value",
    "write_entry",
]

T = TypeVar("T")

FIELD = "cache directory"

_disabled = False


def disable(off: bool = True) -> None:
    """Turn the caches of results off (``--no-cache``) or back on for this process."""
    global _disabled
    _disabled = off


def enabled() -> bool:
    """Whether results are read from and written to the user's cache folder."""
    return not _disabled and os.environ.get("VERIFY_NO_CACHE", "") in ("", "0")


def _root() -> Path:
    xdg = os.environ.get("XDG_CACHE_HOME")
    # The XDG specification says a relative value is invalid and is to be ignored.
    base = Path(xdg) if xdg and os.path.isabs(xdg) else Path.home() / ".cache"
    return base / "verify"


def _private(folder: Path) -> None:
    try:
        folder.mkdir(mode=0o700, parents=True, exist_ok=True)
        info = os.lstat(folder)
    except OSError as exc:
        raise InputError(str(folder), FIELD, f"cannot create: {exc.strerror}") from None
    if not stat.S_ISDIR(info.st_mode):
        raise InputError(str(folder), FIELD, "is not a directory (a symbolic link is refused)")
    if info.st_uid != os.getuid():
        raise InputError(str(folder), FIELD, "is not owned by the current user; refusing to use it")
    if info.st_mode & 0o022:
        raise InputError(
            str(folder),
            FIELD,
            f"is writable by group or others (mode {stat.S_IMODE(info.st_mode):o}); "
            "refusing to use it (chmod 700 it)",
        )


def cache_dir(name: str | None = None) -> Path:
    """The private cache folder of verify, or its subfolder ``name``, created 0700.

    Parameters
    ----------
    name : str, optional
        A subfolder (one path component), e.g. ``"simulate"``.

    Returns
    -------
    pathlib.Path

    Raises
    ------
    InputError
        If a folder exists but is not a directory owned by the user, or is
        writable by group or others, or cannot be created.
    """
    root = _root()
    # The folder above verify's is the user's (~/.cache); only verify's own folders are checked.
    _private(root)
    if name is None:
        return root
    if not name or os.sep in name or name in (".", ".."):
        raise ValueError(f"cache subfolder must be one path component, got {name!r}")
    folder = root / name
    _private(folder)
    return folder


def digest_path(entry: Path) -> Path:
    """Where the recorded digest of ``entry`` is kept (beside it, ``.sha256`` appended)."""
    return entry.with_name(entry.name + ".sha256")


def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as stream:
        for block in iter(lambda: stream.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def record_digest(entry: Path, built: Path | None = None) -> str:
    """Record the SHA-256 of the entry's bytes beside ``entry`` (atomically); returns it.

    ``built`` is the file holding those bytes when it is still under a
    temporary name (it is renamed to ``entry`` after the digest is
    recorded, so that no reader sees the entry without its digest).
    """
    value = _sha256(built or entry)
    atomic_write(digest_path(entry), value.encode() + b"\n", mode=PRIVATE, field=FIELD)
    return value


def read_verified(entry: Path) -> bytes | None:
    """The bytes of ``entry`` when it is a regular file of the user matching its recorded digest.

    Returns None for a missing entry, one without a recorded digest, or one
    whose bytes differ from it.  The bytes are read once and hashed, so a
    caller that uses the returned bytes (not the path) uses exactly what
    was checked.
    """
    try:
        info = os.lstat(entry)
        if not stat.S_ISREG(info.st_mode) or info.st_uid != os.getuid():
            return None
        recorded = digest_path(entry).read_text(encoding="ascii").strip()
        data = entry.read_bytes()
    except (OSError, UnicodeDecodeError):
        return None
    return data if hashlib.sha256(data).hexdigest() == recorded else None


def source_digest(sources: Sequence[Path], *versions: str) -> str:
    """SHA-256 naming what cached results depend on: source files of the package and versions.

    The version string of verify does not change between commits, so an entry
    computed by code that has since changed is told apart by the code itself.
    Each file is named by its path relative to the package (two installs of the
    same source share entries), in the order given.
    """
    package = Path(__file__).resolve().parent
    digest = hashlib.sha256()
    for path in sources:
        digest.update(Path(path).resolve().relative_to(package).as_posix().encode() + b"\0")
        digest.update(hashlib.sha256(Path(path).read_bytes()).digest())
    for version in versions:
        digest.update(version.encode() + b"\0")
    return digest.hexdigest()


def package_digest(*members: str, versions: Sequence[str] = ()) -> str:
    """:func:`source_digest` of modules of verify itself, named relative to the package.

    Each member is a module file (``"case.py"``) or a folder (``"bounds"``: its
    ``.py`` files at every depth, sorted); no member names the whole package.
    The one way the caches that depend on verify's own code name it (the
    constants cache, the listing of ``verify models``).
    """
    package = Path(__file__).resolve().parent
    sources: list[Path] = []
    for member in members or (".",):
        path = package / member
        sources.extend(sorted(path.rglob("*.py")) if path.is_dir() else [path])
    return source_digest(sources, *versions)


def write_entry(entry: Path, text: bytes) -> None:
    """Write ``text`` as ``entry`` (0600, atomically), its digest recorded first.

    A reader finding the new bytes with the old digest rejects them
    (:func:`read_verified`), so no reader uses bytes that were not checked.
    """
    digest = hashlib.sha256(text).hexdigest().encode() + b"\n"
    atomic_write(digest_path(entry), digest, mode=PRIVATE, field=FIELD)
    atomic_write(entry, text, mode=PRIVATE, field=FIELD)


def entry_name(parts: Mapping[str, object]) -> str:
    """SHA-256 naming an entry: of ``parts`` (strings, numbers, lists of them) as sorted JSON."""
    return hashlib.sha256(json.dumps(parts, sort_keys=True).encode()).hexdigest()


_REFUSED = (ValueError, KeyError, TypeError, AttributeError, RecursionError, InputError)
"""What a decoder raises for bytes that are not a valid entry (JSON's errors are ValueErrors,
JSON nested too deeply a RecursionError)."""


def stored_value(
    folder: str,
    parts: Mapping[str, object],
    derive: Callable[[], T],
    encode: Callable[[T], object],
    decode: Callable[[object], T],
) -> T:
    """``derive()``, read from the user's cache when an entry holds it, else derived and stored.

    The one way a derived result is kept (the model's closed forms, the
    regressor, the parsed URDF tree: :mod:`verify.model.stored`; the report's
    drawings and property checks: :func:`verify.report.cached.cached_value`): named by
    :func:`entry_name` of ``parts``, written by :func:`write_entry`, its digest
    compared before it is read (:func:`read_verified`).  ``encode`` turns a
    value into JSON data; ``decode`` turns JSON data back into the value,
    checking every field, and raises ValueError, KeyError, TypeError,
    AttributeError or InputError for data that is not a valid value.  A
    value is stored only when its entry decodes to an equal value.

    Raises
    ------
    InputError
        If the cache folder is not private to the user or cannot be made.
    """
    if not enabled():
        return derive()
    name = entry_name(parts)
    entry = cache_dir(folder) / f"{name}.json"
    data = read_verified(entry)
    if data is not None:
        try:
            return _unwrap(data, name, decode)
        except _REFUSED:
            pass  # tampered, from other code, or malformed: derived again and rewritten
    value = derive()
    text = json.dumps({"key": name, "value": encode(value)}).encode()
    try:
        readable = _unwrap(text, name, decode) == value
    except _REFUSED:
        readable = False
    if readable:
        write_entry(entry, text)
    return value


def _unwrap(data: bytes, name: str, decode: Callable[[object], T]) -> T:
    stored = json.loads(data)
    if stored["key"] != name:
        raise ValueError("an entry of another name")
    return decode(stored["value"])
