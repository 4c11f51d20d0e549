"""Derived expressions kept in the user's cache: hits, misses, tampering, hostile texts."""

from __future__ import annotations

import hashlib
import json
import platform
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

from verify import cache
from verify.model import stored

Q, QD, M = (sp.Symbol(n, real=True) for n in ("q1", "qd1", "m"))
SYMBOLS = (Q, QD, M)
FOLDER = "derived"


def derived() -> dict[str, list[sp.Expr]]:
    """Expressions of the kinds a model's dynamics hold: exact rationals, pi, trig, powers."""
    return {
        "A": [M * sp.cos(Q) ** 2 + sp.Rational(3, 7), -M * sp.sin(Q) * QD / 2],
        "B": [sp.pi * M * sp.sqrt(2) * sp.cos(Q - sp.pi / 6)],
    }


@pytest.fixture
def store(tmp_path, monkeypatch):
    """The cache on in a fresh folder, and a counting derivation."""
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    monkeypatch.delenv("VERIFY_NO_CACHE")
    calls = []

    def derive():
        calls.append(1)
        return derived()

    def run(parts=None, **options):
        chosen = {"code": "test"} if parts is None else parts
        return stored.stored_expressions(FOLDER, chosen, SYMBOLS, derive, **options)

    return {"run": run, "calls": calls, "folder": tmp_path / "xdg" / "verify" / FOLDER}


def srepr_of(groups) -> dict[str, list[str]]:
    return {k: [sp.srepr(e) for e in v] for k, v in groups.items()}


def only_entry(folder: Path) -> Path:
    [entry] = sorted(folder.glob("*.json"))
    return entry


def forge(entry: Path, change) -> None:
    """Change an entry's JSON and record the digest of the new bytes (a consistent forgery)."""
    value = json.loads(entry.read_bytes())
    change(value["value"])
    data = json.dumps(value).encode()
    entry.write_bytes(data)
    cache.digest_path(entry).write_text(hashlib.sha256(data).hexdigest() + "\n")


def test_a_second_call_reads_the_entry_as_the_same_trees(store):
    first = store["run"]()
    assert store["calls"] == [1]
    second = store["run"]()
    assert store["calls"] == [1]  # read, not derived again
    assert srepr_of(first) == srepr_of(second) == srepr_of(derived())
    entry = only_entry(store["folder"])
    assert entry.name == cache.entry_name({"code": "test"}) + ".json"
    assert store["folder"].stat().st_mode & 0o777 == 0o700
    assert entry.stat().st_mode & 0o777 == 0o600
    assert cache.digest_path(entry).stat().st_mode & 0o777 == 0o600


def test_other_parts_name_another_entry(store):
    store["run"]({"code": "test", "file": "a"})
    store["run"]({"code": "test", "file": "b"})
    store["run"]({"code": "other", "file": "a"})
    assert len(store["calls"]) == 3
    assert len(list(store["folder"].glob("*.json"))) == 3


@pytest.mark.parametrize(
    "change",
    [
        # another expression, well formed: its tree is not the stored one
        lambda value: value["text"]["A"].__setitem__(0, "m"),
        # the text kept, the tree it is compared with changed
        lambda value: value["srepr"]["B"].__setitem__(0, "Integer(1)"),
        # code, not an expression: the whitelisting parser refuses it, nothing runs
        lambda value: value["text"]["A"].__setitem__(0, "__import__('os').system('touch hacked')"),
        # a huge expression: refused by the parser's limits before sympy builds it
        lambda value: value["text"]["A"].__setitem__(0, "9**9**9**9"),
        lambda value: value["text"]["A"].__setitem__(0, " + ".join(["q1"] * 10_000)),
        # a name that is not one of the symbols given
        lambda value: value["text"]["A"].__setitem__(0, "exit"),
        # not a string
        lambda value: value["text"]["A"].__setitem__(0, {"a": 1}),
        # a group missing, or one text fewer than trees
        lambda value: value["text"].pop("B"),
        lambda value: value["text"]["A"].pop(),
    ],
    ids=[
        "other-expression",
        "other-tree",
        "code",
        "huge-power",
        "huge-sum",
        "unknown-name",
        "not-text",
        "missing-group",
        "missing-entry",
    ],
)
def test_a_forged_entry_is_refused_and_derived_again(store, change, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    store["run"]()
    forge(only_entry(store["folder"]), change)
    assert srepr_of(store["run"]()) == srepr_of(derived())
    assert len(store["calls"]) == 2
    assert not (tmp_path / "hacked").exists()
    # rewritten with what was derived: the next call reads it
    assert srepr_of(store["run"]()) == srepr_of(derived())
    assert len(store["calls"]) == 2


def test_bytes_not_matching_their_digest_are_refused(store):
    store["run"]()
    entry = only_entry(store["folder"])
    entry.write_bytes(entry.read_bytes().replace(b"3/7", b"4/7", 1))
    assert srepr_of(store["run"]()) == srepr_of(derived())
    assert len(store["calls"]) == 2
    assert cache.read_verified(entry) is not None  # rewritten, with its digest


def test_an_entry_of_the_wrong_shape_is_derived_again(store):
    store["run"]()
    assert len(store["calls"]) == 1
    store["run"](valid=lambda groups: len(groups["A"]) == 3)
    assert len(store["calls"]) == 2


def test_nothing_is_stored_with_the_cache_off(store, monkeypatch):
    monkeypatch.setenv("VERIFY_NO_CACHE", "1")
    store["run"]()
    store["run"]()
    assert len(store["calls"]) == 2
    assert not store["folder"].exists()
    monkeypatch.delenv("VERIFY_NO_CACHE")
    cache.disable()
    try:
        store["run"]()
    finally:
        cache.disable(False)
    assert len(store["calls"]) == 3
    assert not store["folder"].exists()


def test_a_result_whose_text_does_not_read_back_is_not_stored(tmp_path, monkeypatch):
    """An expression the parser cannot read back (here a Float, whose text is rounded, and a
    function off the whitelist) is derived every time, never stored."""
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    monkeypatch.delenv("VERIFY_NO_CACHE")
    folder = tmp_path / "xdg" / "verify" / FOLDER
    for expr in (sp.Float(1) / 3 * Q, sp.atan(Q)):
        calls = []

        def derive(expr=expr, calls=calls):
            calls.append(1)
            return {"A": [expr]}

        for _ in range(2):
            found = stored.stored_expressions(FOLDER, {"e": sp.srepr(expr)}, SYMBOLS, derive)
            assert found == {"A": (expr,)}
        assert len(calls) == 2
    assert not list(folder.glob("*.json"))


def test_none_is_stored_as_none(store):
    calls = []

    def derive():
        calls.append(1)

    for _ in range(2):
        assert stored.stored_expressions(FOLDER, {"none": 1}, SYMBOLS, derive) is None
    assert calls == [1]


def test_the_code_fingerprint_covers_the_model_code_and_the_sources_given():
    package = Path(stored.__file__).resolve().parents[1]
    assert stored.code_fingerprint() != stored.code_fingerprint(package / "properties.py")
    assert stored.code_fingerprint() == cache.source_digest(
        sorted((package / "model").glob("*.py")),
        sp.__version__,
        np.__version__,
        platform.python_version(),
    )
