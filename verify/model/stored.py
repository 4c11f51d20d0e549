"""Results the model stage took long to derive, kept in the user's cache between processes.

The start of every command pays for work whose result depends only on its
inputs and on the code: the closed forms of a link-parameter model
(:func:`verify.model.files.stored_link_dynamics`, a trigsimp of every
entry), a model's regressor (:func:`verify.properties.stored_regressor`)
and the tree the URDF parser reads (:mod:`verify.model.urdf_tree`, whose
import costs more than the parse).  All of them are kept by
:func:`verify.cache.stored_value`, the expressions through
:func:`stored_expressions`:

* An entry is named by the SHA-256 of what the result was made from
  (:func:`verify.cache.entry_name`) together with :func:`code_fingerprint`, the code of
  the model readers (and of the caller's own module) and the versions of
  sympy, numpy and Python.  It lives in a subfolder of the private cache
  folder (:func:`verify.cache.cache_dir`, 0700), written atomically with
  mode 0600, its SHA-256 recorded first (a reader finding new bytes with
  the old digest rejects them) and compared before it is read
  (:func:`verify.cache.read_verified`).
* What is stored is JSON data, decoded and checked field by field.  For
  named groups of expressions it is the text of each (``str``), read back
  by the whitelisting parser of model files
  (:func:`verify.model.expr.parse_expression`, over the symbols the caller
  names), and beside it its ``sympy.srepr``, only compared, never
  evaluated.  An entry is data, never code: nothing is unpickled,
  evaluated or sympified.
* An entry is used only when every parsed expression is the very tree that
  was stored (any other value: when its entry decodes to an equal value),
  so what follows computes the same numbers, bit for bit, as with a result
  derived in this process.  A missing, tampered or mismatching entry is
  derived again and rewritten; a result whose entry does not read back to
  it is not stored; with the cache off (``--no-cache``,
  ``VERIFY_NO_CACHE=1``) nothing is read or written.
"""

from __future__ import annotations

import functools
import platform
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import sympy as sp

from verify import cache
from verify.model.expr import parse_expression

__all__ = ["Groups", "code_fingerprint", "stored_expressions"]

Groups = dict[str, tuple[sp.Expr, ...]]
"""Named sequences of expressions: what one entry holds (e.g. ``M``, ``C``, ``G``)."""


@functools.cache
def code_fingerprint(*sources: Path) -> str:
    """SHA-256 of the code a stored result depends on: every module of :mod:`verify.model`,
    the given further ``sources`` and the versions of sympy, numpy and Python."""
    model_sources = sorted(Path(__file__).resolve().parent.glob("*.py"))
    return cache.source_digest(
        [*model_sources, *sources], sp.__version__, np.__version__, platform.python_version()
    )


def stored_expressions(
    folder: str,
    parts: Mapping[str, object],
    symbols: Iterable[sp.Symbol],
    derive: Callable[[], Mapping[str, Sequence[sp.Expr]] | None],
    *,
    valid: Callable[[Groups], bool] = lambda groups: True,
) -> Groups | None:
    """The groups ``derive()`` returns, read from the user's cache when an entry holds them.

    Parameters
    ----------
    folder : str
        Subfolder of the cache (:func:`verify.cache.cache_dir`).
    parts : mapping
        Everything the result depends on, the code's fingerprint included
        (:func:`code_fingerprint`); the entry is named by :func:`verify.cache.entry_name`.
    symbols : iterable of sympy.Symbol
        The only names a stored text may use, each standing for its symbol.
    derive : callable
        Derives the groups (or None, stored as such) when no entry holds them.
    valid : callable, optional
        Whether groups read from an entry have the shape the caller expects;
        an entry whose groups do not is derived again.

    Returns
    -------
    dict of str to tuple of sympy.Expr, or None
        What ``derive`` returns (as tuples), from the entry or derived now.

    Raises
    ------
    InputError
        If the cache folder is not private to the user or cannot be made.
    """
    names = {s.name: s for s in symbols}
    file = f"entry of the {folder} cache"  # named in the parser's errors, which are caught

    def decode(value: object) -> Groups | None:
        if value is None:
            return None
        groups = _parsed(value, names, file)
        if not valid(groups):
            raise ValueError("groups of another shape")
        return groups

    return cache.stored_value(folder, parts, lambda: _groups(derive()), _encode, decode)


def _groups(value: Mapping[str, Sequence[sp.Expr]] | None) -> Groups | None:
    return None if value is None else {k: tuple(v) for k, v in value.items()}


def _encode(groups: Groups | None) -> object:
    if groups is None:
        return None
    texts = {k: [str(e) for e in v] for k, v in groups.items()}
    trees = {k: [sp.srepr(e) for e in v] for k, v in groups.items()}
    return {"text": texts, "srepr": trees}


def _parsed(value: Any, names: Mapping[str, sp.Symbol], file: str) -> Groups:
    """The groups of an entry's value, each text parsed and compared with its stored tree."""
    texts, trees = value["text"], value["srepr"]
    if set(texts) != set(trees):
        raise ValueError("texts and trees of other groups")
    groups: Groups = {}
    for part, part_texts in texts.items():
        if len(part_texts) != len(trees[part]):
            raise ValueError(f"{part}: texts and trees of other lengths")
        exprs = []
        for k, (text, tree) in enumerate(zip(part_texts, trees[part], strict=True)):
            if not isinstance(text, str):
                raise TypeError(f"{part}[{k}]: not a text")
            expr = parse_expression(text, names, file=file, field=f"{part}[{k}]")
            if sp.srepr(expr) != tree:
                raise ValueError(f"{part}[{k}]: not the stored tree")
            exprs.append(expr)
        groups[part] = tuple(exprs)
    return groups
