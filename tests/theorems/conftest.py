"""Cases built from the bundled ones with fields changed, and their re-evaluation."""

from __future__ import annotations

import functools
from decimal import Decimal
from unittest import mock

import pytest

import verify.case
from verify.case import case_from_data, resolve_case
from verify.check import case_constants, evaluate_case, validate_case
from verify.model.files import read_toml
from verify.theorems import PRINTED

# the variants differ in gains and case fields only: their model is loaded once
_load_model = functools.cache(verify.case.load_model)


def variant(name: str, **tables):
    """The bundled case ``name`` with the given tables' keys replaced (decimals kept exact)."""
    path = resolve_case(name)
    data = read_toml(path, parse_float=Decimal)
    for table, fields in tables.items():
        data.setdefault(table, {}).update(fields)
    with mock.patch.object(verify.case, "load_model", _load_model):
        return case_from_data(data, path)


class Rechecker:
    """Verdicts of variants of one case on the constants certified once for it."""

    def __init__(self, name: str) -> None:
        self.name = name
        base = variant(name)
        self.constants, _, _ = case_constants(base)

    def __call__(self, theorem: str, reading: str = PRINTED, **tables):
        case = variant(self.name, **tables)
        catalogue = validate_case(case, [theorem], reading=reading)
        (result,) = evaluate_case(case, self.constants, catalogue)
        return result


@pytest.fixture(scope="session")
def recheck_sadegh():
    return Rechecker("sadegh-scara")


@pytest.fixture(scope="session")
def recheck_bouakrif():
    return Rechecker("bouakrif-puma560")


@pytest.fixture(scope="session")
def recheck_tayebi():
    return Rechecker("tayebi-thm2")
