"""Standard JSON (RFC 8259) of the plain data the result objects give.

Python's ``json`` writes ``NaN``, ``Infinity`` and ``-Infinity`` for floats
that are not finite, tokens that JavaScript's ``JSON.parse``, Go, Rust's
serde_json and every strict parser reject.  Every command's JSON goes
through :func:`dumps`, which spells such a number as the string ``"nan"``,
``"inf"`` or ``"-inf"`` (as the bounds' and the simulation's own JSON
already did) and lets ``json`` refuse anything it missed rather than write
it.  A module of its own, depending on nothing of verify's, so that every
stage may use it.
"""

from __future__ import annotations

import array
import json
import math
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

__all__ = ["dumps", "number", "plain"]


def number(x: float) -> float | str:
    """``x`` as a float, or spelled ``"nan"``, ``"inf"``, ``"-inf"`` when it is not finite."""
    x = float(x)
    if math.isfinite(x):
        return x
    return "nan" if math.isnan(x) else ("inf" if x > 0 else "-inf")


def plain(value: Any) -> Any:
    """``value`` with every non-finite float spelled and NumPy scalars and arrays made plain."""
    if isinstance(value, Mapping):
        return {k if isinstance(k, str) else str(k): plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple | np.ndarray | array.array):
        return [plain(v) for v in value]
    if isinstance(value, bool | np.bool_):
        return bool(value)
    if isinstance(value, int | np.integer):
        return int(value)
    if isinstance(value, float | np.floating):
        return number(value)
    return value


def dumps(
    value: Any, *, indent: int | None = None, default: Callable[[Any], Any] | None = None
) -> str:
    """The standard JSON text of ``value`` (see the module docstring).

    ``default`` converts objects ``json`` does not know, as in :func:`json.dumps`;
    what it returns is made plain too.
    """
    convert = None if default is None else (lambda obj: plain(default(obj)))
    return json.dumps(plain(value), indent=indent, allow_nan=False, default=convert)
