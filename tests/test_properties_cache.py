"""The regressor kept in the user's cache: hits, misses on a changed model or code, tampering."""

from __future__ import annotations

import hashlib
import json
import shutil
from pathlib import Path

import pytest
import sympy as sp

from verify import properties
from verify.model import load_model

MODELS = Path(__file__).resolve().parents[1] / "models"
MODEL = "planar2.toml"


@pytest.fixture(scope="module")
def found():
    """The regressor of the bundled planar arm, found by sympy once for the module."""
    return properties._regressor(load_model(str(MODELS / MODEL)))


@pytest.fixture
def store(tmp_path, monkeypatch, found):
    """The cache on in a fresh folder, the model copied beside it, and a count of the
    regressors found (each is the module's, found once: sympy takes seconds)."""
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    monkeypatch.delenv("VERIFY_NO_CACHE")
    model = tmp_path / MODEL
    shutil.copy(MODELS / MODEL, model)
    calls = []

    def counting(m):
        calls.append(m.name)
        return found

    monkeypatch.setattr(properties, "_regressor", counting)
    return {"model": model, "calls": calls, "folder": tmp_path / "xdg" / "verify" / "regressors"}


def fresh(path: Path):
    """A new model object (the per-object memo would answer otherwise)."""
    return load_model(str(path))


def entries(folder: Path) -> list[Path]:
    return sorted(folder.glob("*.json"))


def rewrite(entry: Path, change) -> None:
    """Change an entry's JSON and record the digest of the new bytes (a consistent forgery)."""
    stored = json.loads(entry.read_bytes())
    change(stored["value"])
    data = json.dumps(stored).encode()
    entry.write_bytes(data)
    entry.with_name(entry.name + ".sha256").write_text(hashlib.sha256(data).hexdigest() + "\n")


def test_a_stored_regressor_is_read_back_as_the_same_trees(store, found):
    first = properties.regressor(fresh(store["model"]))
    assert store["calls"] == ["planar2"]
    [entry] = entries(store["folder"])
    assert entry.stat().st_mode & 0o777 == 0o600
    second = properties.regressor(fresh(store["model"]))
    assert store["calls"] == ["planar2"]  # read, not found again
    assert first == found and second == found
    assert [sp.srepr(e) for e in second.Y] == [sp.srepr(e) for e in found.Y]
    assert [sp.srepr(t) for t in second.theta] == [sp.srepr(t) for t in found.theta]
    assert all(s.is_real for s in (*second.v, *second.a))


def test_a_changed_model_file_or_code_is_a_miss(store, monkeypatch):
    properties.regressor(fresh(store["model"]))
    with open(store["model"], "a", encoding="utf-8") as stream:
        stream.write("\n# one more comment: other bytes, another entry\n")
    properties.regressor(fresh(store["model"]))
    assert len(store["calls"]) == 2
    monkeypatch.setattr(properties, "fingerprint", lambda: "other code")
    properties.regressor(fresh(store["model"]))
    assert len(store["calls"]) == 3
    assert len(entries(store["folder"])) == 3


@pytest.mark.parametrize(
    "change",
    [
        # another expression, well formed: its tree is not the stored one
        lambda value: value["text"]["Y"].__setitem__(0, "0"),
        # the text kept, the tree it is compared with changed
        lambda value: value["srepr"]["theta"].__setitem__(0, "Integer(1)"),
        # code, not an expression: the whitelisting parser refuses it
        lambda value: value["text"]["Y"].__setitem__(0, "__import__('os').system('touch hacked')"),
        # the wrong shape for the model: one entry of Y fewer (its text and its tree)
        lambda value: (value["text"]["Y"].pop(), value["srepr"]["Y"].pop()),
        lambda value: value["text"].pop("theta"),
    ],
    ids=["other-expression", "other-tree", "code", "shape", "missing"],
)
def test_a_forged_entry_is_refused_and_found_again(store, found, change, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    properties.regressor(fresh(store["model"]))
    [entry] = entries(store["folder"])
    rewrite(entry, change)
    assert properties.regressor(fresh(store["model"])) == found
    assert len(store["calls"]) == 2
    assert not (tmp_path / "hacked").exists()
    # rewritten with what was found: the next process reads it
    assert properties.regressor(fresh(store["model"])) == found
    assert len(store["calls"]) == 2


def test_bytes_not_matching_their_digest_are_refused(store, found):
    properties.regressor(fresh(store["model"]))
    [entry] = entries(store["folder"])
    entry.write_bytes(entry.read_bytes().replace(b'"0"', b'"1"', 1) + b" ")
    assert properties.regressor(fresh(store["model"])) == found
    assert len(store["calls"]) == 2


def test_nothing_is_stored_with_the_cache_off(store, monkeypatch):
    monkeypatch.setenv("VERIFY_NO_CACHE", "1")
    properties.regressor(fresh(store["model"]))
    properties.regressor(fresh(store["model"]))
    assert len(store["calls"]) == 2
    assert not store["folder"].exists()


def test_a_model_without_a_regressor_is_stored_as_none(store, monkeypatch):
    monkeypatch.setattr(properties, "_regressor", lambda m: store["calls"].append(m) and None)
    assert properties.regressor(fresh(store["model"])) is None
    assert properties.regressor(fresh(store["model"])) is None
    assert len(store["calls"]) == 1
