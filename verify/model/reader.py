"""What every reader of an input file shares: errors naming the file, checked tables, exact numbers.

:class:`FileReader` holds one file's parsed data and names the file and the
field in every error; the reader of a case file's values
(:mod:`verify.case_values`) derives from it.
The TOML model reader (:mod:`verify.model.files`) and the reader of a URDF
overlay (:mod:`verify.model.urdf`) both derive from :class:`ModelFileReader`,
which adds a model file's tables and exact numbers; it lives in a module of
its own so that neither imports the other.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from fractions import Fraction
from pathlib import Path
from typing import Any

import sympy as sp

from verify.errors import InputError

__all__ = ["FileReader", "ModelFileReader"]


class FileReader:
    """The parsed data of one input file, read with errors naming the file and the field."""

    def __init__(self, data: Mapping[str, Any], path: Path) -> None:
        self.data = data
        self.path = path
        self.file = str(path)

    def fail(self, field: str, reason: str) -> InputError:
        """The InputError naming this file, ``field`` and ``reason``."""
        return InputError(self.file, field, reason)

    def check_keys(self, value: Mapping[str, Any], field: str, keys: set[str]) -> None:
        """Refuse the first key of the table ``value`` (at ``field``) that is not in ``keys``."""
        unknown = sorted(set(value) - keys)
        if unknown:
            raise self.fail(
                f"{field}.{unknown[0]}" if field else unknown[0],
                f"unknown key (allowed: {', '.join(sorted(keys))})",
            )


class ModelFileReader(FileReader):
    """The parsed data of one model file: its tables and its exact numbers."""

    def table(self, value: Any, field: str, keys: set[str] | None = None) -> Mapping[str, Any]:
        """``value`` as a table whose keys are among ``keys`` (any keys when None)."""
        if not isinstance(value, Mapping):
            raise self.fail(field, f"expected a table, got {type(value).__name__}")
        if keys is not None:
            self.check_keys(value, field, keys)
        return value

    def number(self, value: Any, field: str) -> sp.Rational:
        """A finite number as the exact rational of the decimal it is written as."""
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.fail(field, f"expected a number, got {type(value).__name__}")
        if isinstance(value, float) and not math.isfinite(value):
            raise self.fail(field, f"number {value!r} is not finite")
        exact = Fraction(repr(value)) if isinstance(value, float) else Fraction(value)
        return sp.Rational(exact.numerator, exact.denominator)
