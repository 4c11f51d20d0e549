"""The one atomic file writer of verify (reports, tuned cases, figures, cache entries).

A file is written to a temporary file in the target's own folder and moved
over the target with :func:`os.replace` only once it is complete and
flushed, so a run that fails (an exception while rendering, a full disk,
Ctrl-C) leaves the previous file, or nothing, but never a truncated one.
The temporary file lives beside the target because a rename is atomic only
within one file system.

Every failure the user can cause (a folder that does not exist or cannot
be written, a target that is a directory, ``/proc``) is turned into one
:class:`~verify.errors.InputError` naming the path and the reason, checked
*before* any byte is produced where that can be known in advance
(:func:`check_writable`), so that a long computation is not wasted.
"""

from __future__ import annotations

import errno
import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import IO

from verify.errors import InputError

__all__ = [
    "OUTPUT_FOLDER",
    "OVERWRITE",
    "PRIVATE",
    "SHARED",
    "atomic_write",
    "check_folder",
    "check_writable",
]

OVERWRITE = "--force to overwrite it"
"""What the refusal of an existing output file says to do."""

OUTPUT_FOLDER = Path("reports")
"""Where the commands write what no option names (reports, tuned cases, region maps),
relative to the current directory: the toolkit's own folder, regenerated at will."""

SHARED = 0o644
"""Mode of every output the user asked for (reports, figures, tuned cases)."""

PRIVATE = 0o600
"""Mode of the files of the private cache (:mod:`verify.cache`)."""


def _reason(exc: OSError) -> str:
    if exc.errno == errno.EISDIR:
        return "is a directory"
    if exc.errno == errno.ENOENT:
        # mkstemp in an existing folder that takes no new files (/proc) fails this way too
        return "the folder takes no new files"
    return exc.strerror or str(exc) or type(exc).__name__


def check_folder(
    folder: str | os.PathLike[str], *, field: str = "output", parents: bool = False
) -> Path:
    """Refuse, before any work, a folder that files cannot be written into.

    Parameters
    ----------
    folder : path
    field : str
        The option or field that named it, for the error message.
    parents : bool
        Whether missing folders will be created (else a missing folder is refused).

    Returns
    -------
    pathlib.Path
        The folder.

    Raises
    ------
    InputError
        If the folder (or, with ``parents``, its nearest existing ancestor)
        is missing, not a folder, or not writable.
    """
    target = Path(folder)
    existing = target
    while parents and not existing.exists() and existing != existing.parent:
        existing = existing.parent
    if not existing.exists():
        raise InputError(str(target), field, f"folder {str(existing)!r} does not exist")
    if not existing.is_dir():
        raise InputError(str(target), field, f"{str(existing)!r} is not a folder")
    if not os.access(existing, os.W_OK | os.X_OK):
        raise InputError(str(target), field, f"folder {str(existing)!r} is not writable")
    # Permission bits do not tell everything (root, /proc, a read-only mount): try it.
    try:
        fd, probe = tempfile.mkstemp(prefix=".verify-probe.", dir=existing)
    except OSError as exc:
        reason = f"cannot write in {str(existing)!r}: {_reason(exc)}"
        raise InputError(str(target), field, reason) from None
    os.close(fd)
    os.unlink(probe)
    return target


def check_writable(
    path: str | os.PathLike[str],
    *,
    field: str = "output",
    parents: bool = False,
    replace: bool = True,
) -> Path:
    """Refuse, before any work, a target :func:`atomic_write` could not write.

    Parameters
    ----------
    path : path
        The file to be written.
    field : str
        The option or field that named it, for the error message.
    parents : bool
        Whether missing folders will be created (else a missing folder is refused).
    replace : bool
        Whether an existing file may be replaced (else it is refused).

    Returns
    -------
    pathlib.Path
        The target.

    Raises
    ------
    InputError
        If the target is a directory, exists without ``replace``, or its
        folder fails :func:`check_folder`.
    """
    target = Path(path)
    if target.is_dir():
        raise InputError(str(target), field, "is a directory, not a file")
    if not replace and os.path.lexists(target):
        raise InputError(str(target), field, f"exists; {OVERWRITE}")
    try:
        check_folder(target.parent, field=field, parents=parents)
    except InputError as exc:
        raise InputError(str(target), field, exc.reason) from None
    return target


def atomic_write(
    path: str | os.PathLike[str],
    content: bytes | Callable[[IO[bytes]], None],
    *,
    mode: int = SHARED,
    field: str = "output",
    parents: bool = False,
    replace: bool = True,
) -> Path:
    """Write a file so that it appears whole or not at all.

    The content goes to a temporary file beside the target, flushed to disk,
    then is moved over the target in one rename (module docstring).

    Parameters
    ----------
    path, field, parents, replace
        As for :func:`check_writable`, which refuses the target before a byte is
        written.  Without ``replace`` the finished file is linked into place,
        which fails if the name exists, so that no check-then-write race can
        overwrite one.
    content : bytes or callable
        The bytes, or ``write(stream)`` called with a binary stream open on
        a temporary file in the target's folder.
    mode : int
        Permission bits of the finished file (:data:`SHARED` or :data:`PRIVATE`).

    Returns
    -------
    pathlib.Path
        The target, now holding the content.

    Raises
    ------
    InputError
        If the target cannot be written (see :func:`check_writable`; without
        ``replace``, it exists, even if it appeared while writing), or
        writing fails with an operating-system error; nothing is left behind.
    """
    target = check_writable(path, field=field, parents=parents, replace=replace)
    try:
        if parents:
            target.parent.mkdir(parents=True, exist_ok=True)
        fd, temporary = tempfile.mkstemp(
            prefix=f".{target.name}.", suffix=".tmp", dir=target.parent
        )
    except OSError as exc:
        raise InputError(str(target), field, f"cannot write: {_reason(exc)}") from None
    try:
        with os.fdopen(fd, "wb") as stream:
            if isinstance(content, bytes | bytearray):
                stream.write(content)
            else:
                content(stream)
            stream.flush()
            os.fsync(stream.fileno())
        os.chmod(temporary, mode)
        if replace:
            os.replace(temporary, target)
        else:
            os.link(temporary, target)
            os.unlink(temporary)
    except FileExistsError:
        Path(temporary).unlink(missing_ok=True)
        raise InputError(str(target), field, f"exists; {OVERWRITE}") from None
    except OSError as exc:
        Path(temporary).unlink(missing_ok=True)
        raise InputError(str(target), field, f"cannot write: {_reason(exc)}") from None
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise
    return target
