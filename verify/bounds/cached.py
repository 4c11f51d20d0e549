"""Certified constants kept between commands (disk) and within one command (memory).

A constant's branch and bound is the slow part of every command (check,
tune, report, region, simulate all need the same few constants of a case),
and its result depends only on its inputs: so it is computed once and kept.

Plan
----
* One *step* (a model constant, ``sup_qd``, the components of ``w_r``, ...)
  is named by a key: the SHA-256 of a canonical JSON text of everything
  its numbers depend on (:func:`key`): the model's content
  (:func:`model_fingerprint`: its file's bytes and the M, C, G and
  declarations actually used, so a model altered in memory after loading
  never meets the entry of its file), the envelope (every end exactly, floats
  in hexadecimal, rationals as fractions), the step's name, ``tol``, the
  budget, the case file's SHA-256 for case steps, the versions of verify,
  sympy, numpy, scipy and of the entry format (:data:`SCHEMA`), and the
  SHA-256 of the source of the code that computes the numbers
  (:func:`_code_digest`: ``verify.bounds``, ``verify.model``,
  ``verify.disturbance``, ``verify.case``), since the version string does not
  change between commits: a tightened or corrected engine never reads the
  entries of the one before it.
* On disk an entry is ``<key>.json`` in ``cache_dir("constants")``
  (:mod:`verify.cache`: a 0700 folder of the user, files 0600 written
  atomically, each with its digest recorded beside it).  An entry is used
  only if its bytes match their digest, it parses, and it names the same key
  and schema; anything else is recomputed and overwritten.
* In memory, inside a :func:`session` (the CLI opens one per command), a
  step already computed or read is reused, so check, tune and report within
  one ``verify report`` bound each constant once.  Outside a session nothing
  is kept in memory (library callers and tests see no hidden state).
* ``VERIFY_NO_CACHE=1`` or :func:`disable` (``--no-cache``) turns the disk
  off; in-session reuse stays, since it is the same computation.
* Models with a CasADi dynamics graph (URDF) are keyed by their file's bytes,
  the exact chain description the graph is built from (``sympy.srepr`` of
  :class:`verify.model.chain.ChainModel`: bodies, joint frames, axes, armature,
  gravity), the exact data inputs, and CasADi's serialisation of the ``M, C, G``
  graph itself (the same bytes on every load, tested), with CasADi's version in
  :func:`key`: so a graph altered in memory, or built by another CasADi, never
  meets the entry of its file.  Hashing costs 20 ms for the six-joint PUMA, its
  constants minutes.

A bound read from disk carries ``source="cache"``, like its ``seconds`` a
fact about this run, not about the constant (left out of
``Bound.to_json(timings=False)``).
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import hashlib
import json
import weakref
from collections.abc import Callable, Iterator, Mapping, Sequence
from fractions import Fraction
from typing import TYPE_CHECKING, Any

import sympy as sp

from verify.bounds.result import Bound

if TYPE_CHECKING:
    from verify.bounds.envelope import Envelope
    from verify.model.symbolic import RobotModel

__all__ = [
    "SCHEMA",
    "cached_many",
    "cached_steps",
    "disable",
    "disk_enabled",
    "envelope_text",
    "key",
    "model_fingerprint",
    "session",
]

SCHEMA = 1
"""Version of the entry format and of ``Bound``'s JSON; bump it when either changes."""

FOLDER = "constants"

Payload = tuple[dict[str, Bound], list[str]]
"""What one step yields: its bounds by name and the statements it makes."""

_memory: dict[str, Payload] | None = None
_fingerprints: weakref.WeakKeyDictionary[Any, str | None] = weakref.WeakKeyDictionary()


def disable(off: bool = True) -> None:
    """Turn the disk cache off (``--no-cache``) or back on for this process."""
    from verify import cache

    cache.disable(off)  # the one switch of every cache of results (verify.cache.enabled)


def disk_enabled() -> bool:
    """Whether entries are read from and written to the user's cache folder."""
    from verify import cache

    return cache.enabled()


@contextlib.contextmanager
def session() -> Iterator[None]:
    """Reuse, until the block ends, every step computed or read inside it."""
    global _memory
    outer = _memory
    _memory = {} if outer is None else outer
    try:
        yield
    finally:
        _memory = outer


@functools.cache
def _code_digest() -> str:
    # hashed once per process (about 1 ms)
    from verify.cache import package_digest

    return package_digest("bounds", "model", "disturbance.py", "case.py")


def _versions() -> dict[str, str]:
    import numpy
    import scipy

    from verify import __version__

    return {
        "verify": __version__,
        "sympy": sp.__version__,
        "numpy": numpy.__version__,
        "scipy": scipy.__version__,
        "schema": str(SCHEMA),
        "code": _code_digest(),
    }


def _exact(value: object) -> str:
    # float.hex and fractions are exact: two envelopes share a key only if every end is equal
    if isinstance(value, float):
        return value.hex()
    if isinstance(value, int):
        return str(value)
    if isinstance(value, sp.Rational | Fraction):
        return f"{Fraction(int(value.numerator), int(value.denominator))}"
    raise TypeError(f"no exact text for {type(value).__name__}")


def envelope_text(envelope: Envelope) -> dict[str, object]:
    """Every end of the envelope's boxes, exactly, in a canonical order, and its source.

    The source (a file name) is part of it because messages in a bound's
    ``reason`` may name it.
    """

    def boxes(mapping: Mapping[str, tuple[object, object]]) -> dict[str, list[str]]:
        return {name: [_exact(lo), _exact(hi)] for name, (lo, hi) in sorted(mapping.items())}

    return {
        "joints": boxes(envelope.joints),
        "velocity": boxes(envelope.velocity),
        "parameters": boxes(envelope.parameters),
        "source": envelope.source,
    }


def model_fingerprint(model: RobotModel) -> str | None:
    """SHA-256 of the model's file bytes and of the M, C, G and declarations in use.

    For a model with a CasADi dynamics graph (URDF) the M, C, G in use are its
    chain description and graph (see the module docstring).  Computed once per
    model object.
    """
    if model in _fingerprints:
        return _fingerprints[model]
    digest = hashlib.sha256()
    if model.path is not None and model.path.is_file():
        digest.update(hashlib.sha256(model.path.read_bytes()).digest())
    common = (model.form, model.c_origin, repr(model.joints), repr(model.parameters))
    if model.dynamics is None:
        content = (sp.srepr(model.M), sp.srepr(model.C), sp.srepr(model.G))
    else:
        content = _graph_content(model.dynamics)
    for part in (*common, repr(model.q), repr(model.qd), *content):
        digest.update(part.encode())
        digest.update(b"\0")
    value = digest.hexdigest()
    _fingerprints[model] = value
    return value


def _graph_content(dynamics: Any) -> tuple[str, ...]:
    """The texts a CasADi dynamics graph is determined by (see the module docstring)."""
    import casadi as ca

    graph = ca.Function(
        "mcg",
        [dynamics.q, dynamics.qd, dynamics.p, dynamics.data],
        [dynamics.M, dynamics.C, dynamics.G],
    )
    return (
        "casadi " + ca.__version__,
        sp.srepr(dynamics.chain),
        sp.srepr(tuple(dynamics.data_values)),
        hashlib.sha256(graph.serialize().encode()).hexdigest(),
    )


def key(parts: Mapping[str, Any]) -> str:
    """The SHA-256 naming a step: ``parts`` and the versions, as canonical JSON."""
    text = json.dumps({"parts": parts, "versions": _versions()}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()


def _read(name: str) -> Payload | None:
    from verify.cache import cache_dir, read_verified

    data = read_verified(cache_dir(FOLDER) / f"{name}.json")
    if data is None:
        return None
    try:
        entry = json.loads(data)
        if entry["schema"] != SCHEMA or entry["key"] != name:
            return None
        bounds = {n: Bound.from_json(b) for n, b in entry["bounds"].items()}
        notes = [str(s) for s in entry["notes"]]
    except (ValueError, KeyError, TypeError):
        return None
    return {n: dataclasses.replace(b, source="cache") for n, b in bounds.items()}, notes


def _write(name: str, payload: Payload) -> None:
    from verify.cache import cache_dir, write_entry

    bounds, notes = payload
    entry = {
        "schema": SCHEMA,
        "key": name,
        "bounds": {n: b.to_json(timings=True) for n, b in bounds.items()},
        "notes": list(notes),
    }
    # key order kept: a witness lists its coordinates in the order they were found
    write_entry(cache_dir(FOLDER) / f"{name}.json", json.dumps(entry).encode())


def cached_steps(parts: Mapping[str, Any] | None, compute: Callable[[], Payload]) -> Payload:
    """The payload of one step: from memory, from disk, or ``compute()`` (then kept).

    Parameters
    ----------
    parts : mapping or None
        What the step's numbers depend on (see :func:`key`); None when the
        step cannot be keyed (then it is always computed).
    compute : callable
        Returns the step's bounds by name and its statements.
    """
    return cached_many([parts], lambda missing: [compute() for _ in missing])[0]


def cached_many(
    parts: Sequence[Mapping[str, Any] | None],
    compute: Callable[[list[int]], list[Payload]],
) -> list[Payload]:
    """The payloads of several steps, those not kept computed together by ``compute``.

    ``compute(missing)`` gets the positions of the steps found neither in memory
    nor on disk (in order) and returns their payloads in that order, so that
    independent steps can be computed at once (on several workers).
    """
    names = [None if p is None else key(p) for p in parts]
    found: list[Payload | None] = []
    for name in names:
        payload = None
        if name is not None and _memory is not None:
            payload = _memory.get(name)
        if name is not None and payload is None and disk_enabled():
            payload = _read(name)
        found.append(payload)
    missing = [i for i, payload in enumerate(found) if payload is None]
    for i, payload in zip(missing, compute(missing) if missing else [], strict=True):
        found[i] = payload
        if names[i] is not None and disk_enabled():
            _write(names[i], payload)
    for name, payload in zip(names, found, strict=True):
        if name is not None and _memory is not None:
            _memory[name] = payload
    return found
