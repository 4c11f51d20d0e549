"""The parsed URDF tree kept in the user's cache: hits, misses, tampering, the cache off."""

from __future__ import annotations

import hashlib
import json

import pytest
import sympy as sp

from verify import cache
from verify.errors import InputError
from verify.model import urdf, urdf_tree
from verify.model.files import load_model, models_dir

URDF = "ur5.urdf"


@pytest.fixture
def store(tmp_path, monkeypatch):
    """The cache on in a fresh folder, the UR5 copied beside it, and a count of the parses."""
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    monkeypatch.delenv("VERIFY_NO_CACHE")
    path = tmp_path / URDF
    path.write_bytes((models_dir() / URDF).read_bytes())
    calls = []
    real = urdf._parse

    def counting(*args):
        calls.append(1)
        return real(*args)

    monkeypatch.setattr(urdf, "_parse", counting)
    return {"path": path, "calls": calls, "folder": tmp_path / "xdg" / "verify" / urdf_tree.FOLDER}


def chain_srepr(model) -> str:
    chain = model.dynamics.chain
    return sp.srepr((chain.joints, chain.gravity, chain.parameters)) + repr(model.notes)


@pytest.fixture(scope="module")
def parsed():
    """What the UR5 reads to, parsed with the cache off (the session's setting)."""
    return chain_srepr(load_model(URDF))


def entry_of(store):
    [entry] = store["folder"].glob("*.json")
    return entry


def forge(entry, change) -> None:
    """Change an entry's JSON and record the digest of the new bytes (a consistent forgery)."""
    stored = json.loads(entry.read_bytes())
    change(stored["value"])
    data = json.dumps(stored).encode()
    entry.write_bytes(data)
    cache.digest_path(entry).write_text(hashlib.sha256(data).hexdigest() + "\n")


def test_a_second_load_reads_the_tree_and_builds_the_same_chain(store, parsed):
    first = chain_srepr(load_model(store["path"]))
    second = chain_srepr(load_model(store["path"]))
    assert len(store["calls"]) == 1  # the second load did not parse
    assert first == second == parsed
    entry = entry_of(store)
    assert store["folder"].stat().st_mode & 0o777 == 0o700
    assert entry.stat().st_mode & 0o777 == 0o600
    assert cache.digest_path(entry).stat().st_mode & 0o777 == 0o600


def test_a_changed_file_gets_a_new_entry(store, parsed):
    load_model(store["path"])
    store["path"].write_text(store["path"].read_text().replace('value="3.7"', 'value="3.8"'))
    changed = chain_srepr(load_model(store["path"]))
    assert len(store["calls"]) == 2
    assert len(list(store["folder"].glob("*.json"))) == 2
    assert changed != parsed


@pytest.mark.parametrize(
    "change",
    [
        lambda value: value["links"][1]["inertial"].__setitem__("mass", "3.7"),
        lambda value: value["links"][1]["inertial"].__setitem__("inertia", [[1.0, 0.0]]),
        lambda value: value["joints"][0].__setitem__("axis", [0.0, 0.0, True]),
        lambda value: value["joints"][0].pop("limit"),
        lambda value: value.__setitem__("links", "links"),
        lambda value: value.__setitem__("name", ["ur5"]),
    ],
    ids=["text-for-number", "wrong-shape", "boolean", "missing-field", "not-a-list", "name"],
)
def test_a_malformed_entry_is_refused_parsed_again_and_rewritten(store, parsed, change):
    load_model(store["path"])
    forge(entry_of(store), change)
    assert chain_srepr(load_model(store["path"])) == parsed
    assert len(store["calls"]) == 2
    assert chain_srepr(load_model(store["path"])) == parsed
    assert len(store["calls"]) == 2  # rewritten: read again


def test_bytes_not_matching_their_digest_are_refused(store, parsed):
    load_model(store["path"])
    entry = entry_of(store)
    entry.write_bytes(entry.read_bytes().replace(b"3.7", b"9.7", 1))
    assert chain_srepr(load_model(store["path"])) == parsed
    assert len(store["calls"]) == 2


def test_nothing_is_stored_with_the_cache_off(store, monkeypatch):
    monkeypatch.setenv("VERIFY_NO_CACHE", "1")
    load_model(store["path"])
    load_model(store["path"])
    assert len(store["calls"]) == 2
    assert not store["folder"].exists()


def test_a_file_the_parser_refuses_is_not_stored(store):
    # well-formed XML (the screen passes it) that the parser refuses: a mass that is no number
    store["path"].write_text(store["path"].read_text().replace('value="3.7"', 'value="abc"'))
    for _ in range(2):
        with pytest.raises(InputError):
            load_model(store["path"])
    assert len(store["calls"]) == 2  # refused by the parser each time, not by the screen
    assert not list(store["folder"].glob("*.json"))
