"""The JSON Schemas of the commands' outputs: valid, strict, and met by every command.

Each command runs once with ``--json`` on bundled cases covering every theorem
family (small budgets, two trials, 4 x 4 maps: the shapes, not the numbers,
are under test); its output is read by a strict RFC 8259 parser and validated
against the packaged schema.  The negative samples break one thing in a real
output each, so that a schema accepting anything fails here.
"""

from __future__ import annotations

import contextlib
import copy
import functools
import io
import json
from collections.abc import Callable
from importlib import resources
from pathlib import Path
from typing import Any

import pytest
from jsonschema import Draft202012Validator

from verify.cli import main
from verify.errors import ArgumentError
from verify.model.paths import cases_dir
from verify.schemas import COMMANDS, schema


def strict_loads(text: str) -> Any:
    """json.loads refusing NaN, Infinity and -Infinity, as RFC 8259 parsers do."""

    def refuse(token: str):
        raise ValueError(f"non-standard JSON token {token}")

    return json.loads(text, parse_constant=refuse)


# (command, arguments after it, the exit codes the run may give)
RUNS = [
    ("check", ("tayebi-thm1", "--budget", "50"), {0}),
    ("check", ("tayebi-thm2", "--budget", "50", "--no-timings"), {0}),
    ("check", ("tayebi-thm3", "--budget", "50", "--gains", "{dir}/gains.toml"), {0}),
    ("check", ("tayebi-thm4", "--budget", "50"), {0}),
    ("check", ("bouakrif-puma560", "--budget", "50"), {1}),
    ("check", ("sadegh-scara", "--budget", "50"), {1}),
    ("bounds", ("planar2", "--budget", "50"), {0}),
    ("bounds", ("sadegh-scara", "--budget", "50", "--no-timings"), {0}),
    (
        "region",
        ("tayebi-thm3", "--theorem", "ailc-3", "--size", "4", "--tuned", "{dir}/gains.toml"),
        {0},
    ),
    ("region", ("bouakrif-puma560", "--theorem", "doilc", "--size", "4"), {0}),
    ("tune", ("tayebi-thm3", "--theorem", "ailc-3", "--out", "{dir}/tuned.toml"), {0}),
    ("simulate", ("tayebi-thm1", "--iterations", "2"), {0}),
    ("simulate", ("sadegh-scara", "--iterations", "2"), {1}),
    ("properties", ("planar2", "--samples", "100"), {0}),
    ("properties", ("puma560-3", "--samples", "50"), {1}),
    ("dynamics", ("planar2", "--q", "0.1,-0.2", "--qd", "1,2"), {0}),
    ("theorems", (), {0}),
    ("models", (), {0}),
    ("show", ("planar2", "--latex"), {0}),
    ("show", ("ur5.urdf",), {0}),
    ("simulate", ("{dir}/stated.toml", "--iterations", "2", "--gains", "{dir}/weak.toml"), {1}),
]


@pytest.fixture(scope="module")
def output(tmp_path_factory) -> Callable[..., Any]:
    """Function running ``verify --quiet COMMAND ... --json`` once per argument list and
    giving its output as strictly parsed JSON (kept for the negative samples).

    stdout is redirected here rather than read with capsys, which a module-scoped
    fixture cannot use.  ``{dir}`` in an argument is a temporary folder holding
    ``gains.toml``, tayebi-thm3's own gains as a gain file, ``weak.toml``, gains so weak
    that its first trial leaves the velocity envelope of ``stated.toml``, tayebi-thm3
    stating the margin the reader would otherwise assume (a stated envelope binds the
    trials; the default one only where a constant reads velocities).
    """
    folder: Path = tmp_path_factory.mktemp("schemas")
    case = (cases_dir() / "tayebi-thm3.toml").read_text(encoding="utf-8")
    (folder / "stated.toml").write_text(f"{case}\n[envelope]\nvelocity_margin = 1.0\n", "utf-8")
    (folder / "gains.toml").write_text("K_P = 10\nK_D = 10\ngamma = 10\n", encoding="utf-8")
    (folder / "weak.toml").write_text("K_P = 0.1\nK_D = 0.1\ngamma = 0.1\n", encoding="utf-8")

    @functools.cache
    def run(command: str, args: tuple[str, ...], codes: frozenset[int]) -> Any:
        argv = [a.replace("{dir}", str(folder)) for a in args]
        text = io.StringIO()
        with contextlib.redirect_stdout(text):
            code = main(["--quiet", command, *argv, "--json"])
        assert code in codes, (command, args, code)
        return strict_loads(text.getvalue())

    return lambda command, args, codes: run(command, args, frozenset(codes))


def validator(command: str) -> Draft202012Validator:
    return Draft202012Validator(schema(command))


@pytest.mark.parametrize(
    ("command", "args", "codes"), RUNS, ids=[" ".join((c, *a)) for c, a, _ in RUNS]
)
def test_output_meets_its_schema(output, command, args, codes):
    errors = list(validator(command).iter_errors(output(command, args, codes)))
    assert not errors, [f"{list(e.absolute_path)}: {e.message}" for e in errors[:5]]


def test_every_command_is_run():
    assert {command for command, _, _ in RUNS} == set(COMMANDS)


def test_non_finite_numbers_are_exercised(output):
    """sadegh-scara's undefined quantities (no split) and the winding joints' boxes are
    spelled, so the schemas' spelled-number branch is met by real output."""
    check = json.dumps(output(*RUNS[5]))
    assert '"nan"' in check
    assert output(*RUNS[12])["envelope"]["joints"][0] == ["-inf", "inf"]


def test_the_optional_shapes_are_exercised(output):
    """The branches a plain run leaves out are met by real output too: a gain file, a
    tuned mark, a failed identity's largest entries, a URDF model without formulae, a
    trial leaving the envelope."""
    assert set(output(*RUNS[2])["gains_file"]) == {"path", "sha256"}
    assert "tuned" in output(*RUNS[8])["marks"]
    assert output(*RUNS[10])["written"] is not None
    assert "largest" in output(*RUNS[14])["properties"]["skew_symmetric"]
    assert output(*RUNS[19])["dynamics"] is None
    assert output(*RUNS[20])["envelope"]["exit"]["quantity"] == "velocity"


def test_the_package_holds_one_valid_draft_2020_12_schema_per_command():
    files = {f.name: f for f in resources.files("verify.schemas").iterdir()}
    names = {name.removesuffix(".json") for name in files if name.endswith(".json")}
    assert names == {"common", *COMMANDS}
    for name in names:
        data = json.loads(files[f"{name}.json"].read_text("utf-8"))
        Draft202012Validator.check_schema(data)
        assert data["$schema"] == "https://json-schema.org/draft/2020-12/schema"


@pytest.mark.parametrize("command", COMMANDS)
def test_accessor_gives_a_self_contained_valid_schema(command):
    data = schema(command)
    Draft202012Validator.check_schema(data)
    assert data["$id"] == f"urn:verify:schemas:{command}"
    assert data["$defs"]["common"]["$id"] == "urn:verify:schemas:common"


def test_accessor_refuses_an_unknown_command():
    with pytest.raises(ArgumentError, match="report"):
        schema("report")


def _set(path: tuple, value: Any) -> Callable[[Any], None]:
    def edit(data: Any) -> None:
        for key in path[:-1]:
            data = data[key]
        data[path[-1]] = value

    return edit


def _drop(path: tuple) -> Callable[[Any], None]:
    def edit(data: Any) -> None:
        for key in path[:-1]:
            data = data[key]
        del data[path[-1]]

    return edit


# (which run, what breaks); each edit leaves the rest of a real output intact
BROKEN = [
    (0, _set(("theorems", 0, "verdict"), "maybe")),
    (0, _set(("theorems", 0, "conditions", 0, "verdict"), "FAILS")),
    (0, _set(("theorems", 0, "assumptions", 0, "verdict"), "does not hold")),
    (0, _set(("theorems", 0, "conditions", 0, "lhs"), "Infinity")),
    (0, _set(("theorems", 0, "conditions", 0, "intervals", "lhs", "lower"), None)),
    (0, _drop(("budget",))),
    (0, _drop(("theorems", 0, "conditions", 0, "margin"))),
    (0, _set(("surprise",), 1)),
    (0, _set(("constants", "beta1", "stopped_by"), "time")),
    (2, _set(("gains_file", "sha256"), "abc")),
    (2, _drop(("gains_file", "path"))),
    (5, _set(("theorems", 0, "verdicts_by_reading", "printed"), "unknown")),
    (5, _set(("audit", "x"), {"reported": 1.0, "kind": "upper", "verdict": "holds", "detail": ""})),
    (6, _drop(("constants", "beta1", "source"))),
    (8, _set(("verdict", 0, 0), "maybe")),
    (8, _set(("conditions", "K_P_pd", "axes"), ["z"])),
    (8, _set(("marks", "case", "verdict"), "nan")),
    (8, _set(("marks", "tuned", "off_map"), "none")),
    (10, _set(("recheck", "conditions", 0, "verdict"), "maybe")),
    (10, _set(("failing_assumptions",), [{"id": "P1", "verdict": "holds", "detail": ""}])),
    (11, _set(("lyapunov",), "decreasing")),
    (11, _set(("iterations", 0, "lyapunov"), "Infinity")),
    (11, _drop(("envelope", "exit"))),
    (20, _set(("envelope", "exit", "bound"), "above")),
    (13, _set(("properties", "inertia_symmetric", "verdict"), "maybe")),
    (13, _drop(("properties", "skew_symmetric"))),
    (14, _set(("properties", "skew_symmetric", "largest", 0, "magnitude"), "6.6")),
    (15, _set(("M", 0, 0), "0.5")),
    (16, _set((0, "conditions", 0, "relation"), "<")),
    (17, _drop(("cases",))),
    (18, _set(("dynamics", "M", 0, 0), 1.0)),
]


@pytest.mark.parametrize(("run", "edit"), BROKEN)
def test_a_broken_output_is_rejected(output, run, edit):
    command, args, codes = RUNS[run]
    data = copy.deepcopy(output(command, args, codes))
    edit(data)
    assert not validator(command).is_valid(data)
