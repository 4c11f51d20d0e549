"""The constants cache: hits read every constant, tampering and changed inputs recompute."""

from __future__ import annotations

import json
import math
import os
import shutil

import pytest

from verify.bounds import branch, cached
from verify.bounds.result import Bound
from verify.bounds.value import Value
from verify.case import bundled_cases
from verify.cli import main
from verify.model.paths import models_dir

CASE = "tayebi-thm2"


@pytest.fixture
def store(tmp_path, monkeypatch):
    """The cache on (the suite turns it off) in a fresh folder; returns the entries' folder."""
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    monkeypatch.delenv("VERIFY_NO_CACHE")
    return tmp_path / "xdg" / "verify" / "constants"


@pytest.fixture
def solver_calls(monkeypatch):
    """Counts the branch-and-bound runs (every certified constant goes through it)."""
    calls = []
    original = branch.maximize

    def counting(*args, **kwargs):
        calls.append(1)
        return original(*args, **kwargs)

    monkeypatch.setattr("verify.bounds.problem.maximize", counting)
    return calls


def check_json(capsys, *options: str) -> dict:
    main(["check", CASE, "--json", *options])
    return json.loads(capsys.readouterr().out)


def numbers(report: object) -> object:
    """The report without the run's own facts (seconds, source), at every depth."""
    if isinstance(report, dict):
        return {k: numbers(v) for k, v in report.items() if k not in ("seconds", "source")}
    if isinstance(report, list):
        return [numbers(v) for v in report]
    return report


def test_second_check_reads_every_constant_from_the_cache(store, capsys, solver_calls):
    first = check_json(capsys)
    assert {b["source"] for b in first["constants"].values()} == {"computed"}
    assert solver_calls, "the first run computes"
    solver_calls.clear()
    second = check_json(capsys)
    assert {b["source"] for b in second["constants"].values()} == {"cache"}
    assert not solver_calls, "no branch and bound on a warm cache"
    assert numbers(first) == numbers(second)  # constants, verdicts, audit alike


def test_no_timings_json_is_byte_identical_cold_and_warm(store, capsys):
    outputs = []
    for _ in range(2):
        main(["check", CASE, "--json", "--no-timings"])
        outputs.append(capsys.readouterr().out)
    constants = json.loads(outputs[0])["constants"].values()
    assert all("source" not in b and "seconds" not in b for b in constants)
    assert outputs[0] == outputs[1]


def test_no_cache_option_and_variable_compute(store, capsys, solver_calls, monkeypatch):
    check_json(capsys)
    solver_calls.clear()
    report = check_json(capsys, "--no-cache")
    assert {b["source"] for b in report["constants"].values()} == {"computed"}
    assert solver_calls
    solver_calls.clear()
    monkeypatch.setenv("VERIFY_NO_CACHE", "1")
    report = check_json(capsys)
    assert {b["source"] for b in report["constants"].values()} == {"computed"}
    assert solver_calls


def test_tampered_entry_is_recomputed_and_overwritten(store, capsys):
    first = check_json(capsys)
    entries = sorted(store.glob("*.json"))
    assert entries
    for entry in entries:
        data = bytearray(entry.read_bytes())
        # a changed digit keeps valid JSON: only the digest can tell
        at = data.index(b'"upper": ') + len(b'"upper": ')
        data[at : at + 1] = b"7" if data[at : at + 1] != b"7" else b"8"
        entry.write_bytes(bytes(data))
    second = check_json(capsys)
    assert {b["source"] for b in second["constants"].values()} == {"computed"}
    assert numbers(first) == numbers(second)
    third = check_json(capsys)
    assert {b["source"] for b in third["constants"].values()} == {"cache"}


def test_entry_without_digest_is_not_used(store, capsys):
    check_json(capsys)
    for digest in store.glob("*.sha256"):
        digest.unlink()
    report = check_json(capsys)
    assert {b["source"] for b in report["constants"].values()} == {"computed"}


def test_changed_tolerance_misses(store, capsys):
    check_json(capsys)
    report = check_json(capsys, "--tol", "2e-3")
    assert {b["source"] for b in report["constants"].values()} == {"computed"}
    report = check_json(capsys, "--budget", "5000")
    assert {b["source"] for b in report["constants"].values()} == {"computed"}


def test_changed_engine_source_misses(store, capsys, monkeypatch):
    # the version string stays across commits: the code's own digest keeps a changed engine
    # from reading the entries of the one before it
    check_json(capsys)
    digest = cached._code_digest()
    monkeypatch.setattr(cached, "_code_digest", lambda: "0" * 64)
    report = check_json(capsys)
    assert {b["source"] for b in report["constants"].values()} == {"computed"}
    monkeypatch.setattr(cached, "_code_digest", lambda: digest)
    report = check_json(capsys)
    assert {b["source"] for b in report["constants"].values()} == {"cache"}


def test_changed_model_file_misses(store, capsys, tmp_path):
    case = bundled_cases()[CASE]
    copied = tmp_path / case.name
    text = case.read_text()
    assert 'model = "planar2"\n' in text
    # the copy names its own model file (a bare name would be the bundled model)
    copied.write_text(text.replace('model = "planar2"\n', 'model = "planar2.toml"\n'))
    model_file = tmp_path / "planar2.toml"
    shutil.copyfile(models_dir() / "planar2.toml", model_file)
    main(["check", str(copied), "--json"])
    assert {b["source"] for b in json.loads(capsys.readouterr().out)["constants"].values()} == {
        "computed"
    }
    main(["check", str(copied), "--json"])
    assert {b["source"] for b in json.loads(capsys.readouterr().out)["constants"].values()} == {
        "cache"
    }
    # a comment changes the bytes, not the dynamics: still another model file
    model_file.write_text(model_file.read_text() + "\n# edited\n")
    main(["check", str(copied), "--json"])
    report = json.loads(capsys.readouterr().out)
    assert {b["source"] for b in report["constants"].values()} == {"computed"}


def test_bounds_of_a_model_are_cached_per_constant(store, capsys, solver_calls):
    for expected in ("computed", "cache"):
        solver_calls.clear()
        assert main(["bounds", "planar2", "--only", "beta1,k_c", "--json"]) == 0
        data = json.loads(capsys.readouterr().out)["constants"]
        assert [b["source"] for b in data.values()] == [expected, expected]
    assert not solver_calls
    # another subset shares the entry of the constant already certified
    assert main(["bounds", "planar2", "--only", "beta1,beta2", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)["constants"]
    assert (data["beta1"]["source"], data["beta2"]["source"]) == ("cache", "computed")


def test_cache_folder_and_entries_are_private(store, capsys):
    check_json(capsys)
    for folder in (store, store.parent):
        assert os.stat(folder).st_mode & 0o777 == 0o700
    files = list(store.iterdir())
    assert files
    assert {os.stat(f).st_mode & 0o777 for f in files} == {0o600}


def test_memory_reuse_within_a_session_without_disk(monkeypatch, solver_calls):
    from verify.case import load_case
    from verify.check import case_constants

    monkeypatch.setenv("VERIFY_NO_CACHE", "1")
    case = load_case(CASE)
    with cached.session():
        first = case_constants(case)[0]
        runs = len(solver_calls)
        again = case_constants(case)[0]
    assert len(solver_calls) == runs
    assert all(again[n] is first[n] for n in first)
    assert {b.source for b in again.values()} == {"computed"}
    case_constants(case)
    assert len(solver_calls) == 2 * runs, "outside a session nothing is kept"


@pytest.mark.parametrize(
    "bound",
    [
        Bound(
            "a", Value(-0.0, 1 / 3, 0.1), {"q1": -1e-308, "u[1]": 2.0**-1074}, "m", 1.5, "budget", 7
        ),
        Bound(
            "b", Value(-math.inf, math.inf, math.nan), {}, "not certified", 0.0, "budget", 0, "w"
        ),
        Bound("c", Value(5e-324, 1.7976931348623157e308, 5e-324), stopped_by="resolution"),
        Bound("d", Value(1.0, 1.0, 1.0), stopped_by="formula", source="cache"),
    ],
)
def test_bound_json_round_trips_every_field(bound):
    back = Bound.from_json(json.loads(json.dumps(bound.to_json())))
    assert repr(back) == repr(bound)
    for a, b in ((back.lower, bound.lower), (back.estimate, bound.estimate)):
        assert math.copysign(1.0, a) == math.copysign(1.0, b)


@pytest.mark.parametrize(
    "data",
    [
        {"estimate": "1e5"},
        {"lower": True},
        {"witness": [1, 2]},
        {"stopped_by": "luck"},
        {"lower": 2.0, "upper": 1.0},
    ],
)
def test_bound_from_json_refuses_what_to_json_never_writes(data):
    good = Bound("a", Value(0.5, 1.5, 1.0), {"q1": 0.0}, "m", 0.1).to_json()
    with pytest.raises((KeyError, TypeError, ValueError)):
        Bound.from_json(good | data)


def test_envelope_text_is_exact():
    from fractions import Fraction

    from verify.bounds import Envelope

    a = Envelope({"q1": (0.1, 0.2)}, {"qd1": (-1.0, 1.0)}, {"m": (Fraction(1, 3), Fraction(1, 3))})
    b = Envelope(
        {"q1": (0.1, math.nextafter(0.2, 1))}, {"qd1": (-1.0, 1.0)}, {"m": (Fraction(1, 3),) * 2}
    )
    assert cached.envelope_text(a) != cached.envelope_text(b)
    assert cached.envelope_text(a)["parameters"]["m"] == ["1/3", "1/3"]


def test_urdf_fingerprint_is_the_same_on_every_load_and_follows_the_dynamics(tmp_path):
    from verify.model import load_model

    first = cached.model_fingerprint(load_model("puma560-6"))
    assert first is not None and first == cached.model_fingerprint(load_model("puma560-6"))
    assert first != cached.model_fingerprint(load_model("ur5"))
    # the same overlay on a URDF with one mass changed is another model
    models = models_dir()
    urdf = (models / "puma560.urdf").read_text()
    assert '<mass value="4.8"/>' in urdf
    (tmp_path / "puma560.urdf").write_text(
        urdf.replace('<mass value="4.8"/>', '<mass value="4.9"/>')
    )
    (tmp_path / "puma560-6.toml").write_text((models / "puma560-6.toml").read_text())
    changed = load_model(str(tmp_path / "puma560-6.toml"))
    assert cached.model_fingerprint(changed) not in (None, first)


def test_urdf_constants_are_cached_for_bounds_and_check(store, capsys, solver_calls):
    """A URDF arm's constants (and its case's) are read back, numbers unchanged."""
    runs = []
    for expected in ("computed", "cache"):
        solver_calls.clear()
        assert (
            main(["bounds", "puma560-6", "--only", "l_g,beta1", "--budget", "300", "--json"]) == 0
        )
        data = json.loads(capsys.readouterr().out)
        assert {b["source"] for b in data["constants"].values()} == {expected}
        assert bool(solver_calls) == (expected == "computed")
        runs.append(numbers(data))
    assert runs[0] == runs[1]
    reports = []
    for expected in ("computed", "cache"):
        main(["check", "tayebi-thm2-panda", "--json", "--budget", "1"])
        report = json.loads(capsys.readouterr().out)
        # (the check still bounds the desired trajectory's range over time, uncached, to test
        # that it stays in the case's joint box: a few boxes in one dimension)
        assert {b["source"] for b in report["constants"].values()} == {expected}
        reports.append(numbers(report))
    assert reports[0] == reports[1]
