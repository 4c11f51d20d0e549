"""Where the data files are: the bundled folders, names resolved to paths, files read safely.

Every reader of a data file (a TOML model, a URDF robot or its overlay, a
case) starts here, and this module reads no file's meaning, so none of them
imports another to find a file.

Folders: the bundled robot models are in ``models/`` beside the package and
the bundled case files in ``cases/`` (the project is installed in editable
mode); ``$VERIFY_MODELS`` and ``$VERIFY_CASES`` name other folders.  A
case names its robot by a bundled model name, so the two are looked up
separately.

Paths: what the user spelled as a path (a ``.toml`` or ``.urdf`` suffix or a
folder separator) is a path; a bare name is a bundled one first.  A
directory, a symbolic-link loop or a missing file is reported as such, with
the absolute path looked for.  A file named *inside* a data file (a case's
model, an overlay's URDF) is looked for beside that data file, then as a
bundled model, never in the working directory (:func:`resolve_beside`): the
same case means the same robot wherever it is run from.
"""

from __future__ import annotations

import errno
import hashlib
import os
import stat
import tomllib
from collections.abc import Callable
from pathlib import Path
from typing import Any

from verify.errors import InputError

__all__ = [
    "bundled_models",
    "cases_dir",
    "existing_file",
    "file_sha256",
    "models_dir",
    "read_toml",
    "resolve_beside",
    "resolve_path",
    "spelled_as_path",
]

_PROJECT = Path(__file__).resolve().parents[2]


def _folder(variable: str, default: str) -> Path:
    """The folder ``$variable`` names when set, else the folder ``default`` beside the package.

    Raises
    ------
    InputError
        If ``$variable`` is set but names no folder.
    """
    env = os.environ.get(variable)
    if env:
        folder = Path(env)
        if not folder.is_dir():
            raise InputError(env, f"${variable}", "no such folder")
        return folder
    return _PROJECT / default


def models_dir() -> Path:
    """Folder of the bundled models: ``$VERIFY_MODELS`` when set, else ``models/``."""
    return _folder("VERIFY_MODELS", "models")


def cases_dir() -> Path:
    """Folder of the bundled case files: ``$VERIFY_CASES`` when set, else ``cases/``."""
    return _folder("VERIFY_CASES", "cases")


def bundled_models() -> dict[str, Path]:
    """Bundled model files by name (case files, which have a ``[case]`` table, excluded)."""
    found = {}
    for path in sorted(models_dir().glob("*.toml")):
        try:
            data = tomllib.loads(path.read_text(encoding="utf-8"))
        except (OSError, tomllib.TOMLDecodeError, UnicodeDecodeError):
            continue
        if "case" not in data:
            found[path.stem] = path
    for path in sorted(models_dir().glob("*.urdf")):
        found.setdefault(path.stem, path)
    return dict(sorted(found.items()))  # by name: puma560 before puma560-3, TOML or URDF alike


def spelled_as_path(text: str) -> bool:
    """Whether the user wrote ``text`` as a path (a ``.toml`` or ``.urdf`` suffix, a separator)."""
    return text.endswith((".toml", ".urdf")) or os.sep in text or (os.altsep or os.sep) in text


def existing_file(text: str, kind: str) -> Path:
    """The file ``text`` names, or an InputError saying what is there instead.

    A directory, a symbolic-link loop and an unreadable path are reported as
    such, not as a missing file.
    """
    candidate = Path(text)
    try:
        info = candidate.stat()
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            raise InputError(text, kind, "symbolic link loop") from None
        if exc.errno in (errno.ENOENT, errno.ENOTDIR):
            raise InputError(
                text, kind, f"no such file (looked for {candidate.absolute()})"
            ) from None
        raise InputError(text, kind, f"cannot open: {exc.strerror}") from None
    if stat.S_ISDIR(info.st_mode):
        raise InputError(text, kind, f"is a directory, not a {kind} file")
    if not stat.S_ISREG(info.st_mode):
        raise InputError(text, kind, "is not a regular file")
    return candidate


def resolve_path(name_or_path: str | os.PathLike[str], kind: str = "model") -> Path:
    """Path of a bundled model name or of an existing file.

    What the user spelled as a path (see :func:`spelled_as_path`) is a path;
    a bare name is a bundled model when there is one of that name (even if a
    file of that name is in the working directory: the CLI says which was
    used), else a bundled case (whose reader then says that it is a case
    file, not a model file), else a file of that name.
    """
    text = os.fspath(name_or_path)
    if text.endswith(".urdf") and os.sep not in text and not os.path.lexists(text):
        text = os.fspath(models_dir() / text)  # a bundled URDF named by its file name
    if spelled_as_path(text) or isinstance(name_or_path, os.PathLike):
        return existing_file(text, kind)
    bundled = bundled_models()
    found = _bundled_file(text, bundled)
    if found is not None:
        return found
    if os.path.lexists(text):
        return existing_file(text, kind)
    names = ", ".join(bundled) or "none"
    raise InputError(text, kind, f"unknown {kind} (bundled models: {names})")


def resolve_beside(text: str, folder: Path, field: str = "model") -> Path:
    """The file a data file in ``folder`` names by ``text``, never looked for in the cwd.

    A path (see :func:`spelled_as_path`) is relative to ``folder`` (an
    absolute one stays as it is); when there is no such file, a name without
    a folder is a bundled model's file name (``ur5.urdf``).  A bare name is a
    bundled model (or a bundled case, whose reader then says that it is not a
    model file).

    Raises
    ------
    InputError
        If neither exists (naming ``field``), with the absolute path looked for.
    """
    if spelled_as_path(text):
        local = folder / text
        if os.path.lexists(local):
            return existing_file(os.fspath(local), field)
        separators = {os.sep, os.altsep or os.sep}
        bundled = models_dir() / text
        if not separators & set(text) and bundled.is_file():
            return bundled
        raise InputError(
            text,
            field,
            f"no model file {text!r} (relative to the file that names it: looked for "
            f"{local.resolve()}, and for a bundled file of that name)",
        )
    models = bundled_models()
    found = _bundled_file(text, models)
    if found is not None:
        return found
    names = ", ".join(models) or "none"
    raise InputError(
        text, field, f"unknown model {text!r} (bundled models: {names}; write a path for a file)"
    )


def _bundled_file(text: str, models: dict[str, Path]) -> Path | None:
    """The bundled model of :func:`bundled_models` (``models``) named ``text``, else the
    bundled case of that name (whose reader then says that it is not a model file), else None."""
    if text in models:
        return models[text]
    case = cases_dir() / f"{text}.toml"
    return case if case.is_file() else None


def file_sha256(path: Path) -> str:
    """SHA-256 of a file's bytes, for provenance."""
    return hashlib.sha256(path.read_bytes()).hexdigest()


def read_toml(path: Path, *, parse_float: Callable[[str], Any] = float) -> dict[str, Any]:
    """Parse a TOML file, turning every failure into an InputError.

    ``parse_float`` is tomllib's hook: :class:`decimal.Decimal` keeps a
    decimal exactly as written (case files, whose gains are exact rationals).
    """
    if path.suffix.lower() == ".xacro":
        urdf = path.stem if path.stem.endswith(".urdf") else f"{path.stem}.urdf"
        raise InputError(
            str(path),
            "file",
            f"a xacro file is a macro source, not a model: expand it first (xacro {path.name} "
            f"> {urdf}) and name the URDF file",
        )
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise InputError(str(path), "file", f"cannot read: {exc.strerror}") from None
    if raw.startswith(b"\xef\xbb\xbf"):
        raise InputError(
            str(path),
            "file",
            "starts with a UTF-8 byte-order mark, which TOML does not allow: "
            "save it as UTF-8 without one",
        )
    try:
        return tomllib.loads(raw.decode("utf-8"), parse_float=parse_float)
    except UnicodeDecodeError:
        raise InputError(str(path), "file", "not UTF-8 text") from None
    except tomllib.TOMLDecodeError as exc:
        raise InputError(str(path), "file", f"malformed TOML: {exc}") from None
