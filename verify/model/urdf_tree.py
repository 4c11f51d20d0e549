"""What the URDF parser read from a file, kept in the user's cache between processes.

Reading a URDF file costs about 0.6 s at the start of every command, nearly
all of it importing the parser (``yourdfpy`` imports ``trimesh``, which
imports ``scipy.spatial``), although :mod:`verify.model.urdf` reads only a
few numbers and names from the parsed tree.  Those are kept here as a plain
tree (:class:`Robot`), so that a file read before is not parsed again:

* An entry is named by the SHA-256 of the file's screened bytes, the code of
  :mod:`verify.model` (:func:`verify.model.stored.code_fingerprint`) and the
  parser's version, lives in the private cache folder (0700, files 0600),
  and its digest is recorded first and compared before it is read
  (:func:`verify.cache.read_verified`).
* An entry is JSON of names and double-precision numbers only (a double's
  text reads back to the same double), checked field by field against the
  layout of :class:`Robot`; nothing is evaluated or unpickled.  A tree is
  stored only when its JSON reads back to an equal tree, so the numbers the
  chain is built from are the parser's, bit for bit.  A missing, tampered or
  malformed entry makes the file be parsed again and the entry rewritten;
  with the cache off (``--no-cache``, ``VERIFY_NO_CACHE=1``) nothing is read
  or written.  A file the parser refuses is never stored.
"""

from __future__ import annotations

import hashlib
from collections.abc import Callable
from dataclasses import asdict, dataclass
from importlib import metadata
from typing import Any

from verify.cache import stored_value
from verify.model.stored import code_fingerprint

__all__ = ["FOLDER", "Inertial", "Joint", "Limit", "Link", "Mimic", "Robot", "stored_robot"]

FOLDER = "urdf"
"""Subfolder of the user's cache (:func:`verify.cache.cache_dir`) keeping parsed URDF trees."""

Matrix = tuple[tuple[float, ...], ...]


@dataclass(frozen=True)
class Inertial:
    """A link's ``<inertial>``: mass, inertia tensor (3 x 3) and origin (4 x 4), as parsed."""

    mass: float | None
    inertia: Matrix | None
    origin: Matrix | None


@dataclass(frozen=True)
class Link:
    """A link: its name and its inertial (None when it has none)."""

    name: str
    inertial: Inertial | None


@dataclass(frozen=True)
class Limit:
    """A joint's ``<limit>`` ends (None when absent)."""

    lower: float | None
    upper: float | None


@dataclass(frozen=True)
class Mimic:
    """A joint's ``<mimic>``: the joint it follows, ``q = multiplier q_joint + offset``."""

    joint: str
    multiplier: float | None
    offset: float | None


@dataclass(frozen=True)
class Joint:
    """A joint as parsed: name, type, parent and child links, origin (4 x 4), axis, limit, mimic."""

    name: str
    type: str
    parent: str
    child: str
    origin: Matrix | None
    axis: tuple[float, ...] | None
    limit: Limit | None
    mimic: Mimic | None


@dataclass(frozen=True)
class Robot:
    """The parts of a parsed URDF tree that :mod:`verify.model.urdf` reads."""

    name: str
    links: tuple[Link, ...]
    joints: tuple[Joint, ...]


def _numbers(value: Any, shape: tuple[int, ...]) -> Any:
    """``value`` (an array, nested lists or None) as nested tuples of floats of ``shape``."""
    if value is None:
        return None
    if not shape:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise TypeError(f"expected a number, got {type(value).__name__}")
        return float(value)
    items = list(value)
    if len(items) != shape[0]:
        raise ValueError(f"expected {shape[0]} entries, got {len(items)}")
    return tuple(_numbers(item, shape[1:]) for item in items)


def _text(value: Any) -> str:
    if not isinstance(value, str):
        raise TypeError(f"expected a string, got {type(value).__name__}")
    return value


def plain_tree(robot: Any) -> Robot:
    """The :class:`Robot` of a parsed tree (the parser's objects, or an entry's JSON objects).

    Raises
    ------
    TypeError, ValueError, KeyError, AttributeError
        When ``robot`` does not have the layout of :class:`Robot`.
    """

    def get(obj: Any, key: str) -> Any:
        return obj[key] if isinstance(obj, dict) else getattr(obj, key)

    links = []
    for link in get(robot, "links"):
        inertial = get(link, "inertial")
        if inertial is not None:
            inertial = Inertial(
                _numbers(get(inertial, "mass"), ()),
                _numbers(get(inertial, "inertia"), (3, 3)),
                _numbers(get(inertial, "origin"), (4, 4)),
            )
        links.append(Link(_text(get(link, "name")), inertial))
    joints = []
    for joint in get(robot, "joints"):
        limit = get(joint, "limit")
        if limit is not None:
            limit = Limit(_numbers(get(limit, "lower"), ()), _numbers(get(limit, "upper"), ()))
        mimic = get(joint, "mimic")
        if mimic is not None:
            mimic = Mimic(
                _text(get(mimic, "joint")),
                _numbers(get(mimic, "multiplier"), ()),
                _numbers(get(mimic, "offset"), ()),
            )
        joints.append(
            Joint(
                _text(get(joint, "name")),
                _text(get(joint, "type")),
                _text(get(joint, "parent")),
                _text(get(joint, "child")),
                _numbers(get(joint, "origin"), (4, 4)),
                _numbers(get(joint, "axis"), (3,)),
                limit,
                mimic,
            )
        )
    return Robot(_text(get(robot, "name")), tuple(links), tuple(joints))


def stored_robot(raw: bytes, parse: Callable[[], Any]) -> Robot:
    """The plain tree of the URDF file whose screened bytes are ``raw``.

    Read from the user's cache when an entry holds it, else ``parse()`` (the
    parser's robot, or an InputError it raises) and stored
    (:func:`verify.cache.stored_value`).
    """
    parts = {
        "file": hashlib.sha256(raw).hexdigest(),
        "code": code_fingerprint(),
        "parser": metadata.version("yourdfpy"),
    }
    return stored_value(FOLDER, parts, lambda: plain_tree(parse()), asdict, plain_tree)
