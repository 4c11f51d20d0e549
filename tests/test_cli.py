"""The command line: exit codes, JSON shape, one-line errors."""

from __future__ import annotations

import errno
import hashlib
import json
import sys
import tomllib
from pathlib import Path

import pytest

from verify.cli import main
from verify.properties import PROPERTY_IDS


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_models_lists_bundled(capsys):
    code, out, _ = run(capsys, "models")
    assert code == 0
    for name in ("puma560-3", "planar2", "planar2-links", "scara2"):
        assert name in out


def test_show_latex(capsys):
    code, out, _ = run(capsys, "show", "planar2", "--latex")
    assert code == 0 and "\\cos" in out and "M_11" in out


def test_properties_json_shape(capsys):
    code, out, _ = run(capsys, "properties", "planar2", "--json", "--samples", "100")
    assert code == 0
    data = json.loads(out)
    assert data["model"] == "planar2"
    assert set(data["properties"]) == set(PROPERTY_IDS)
    for entry in data["properties"].values():
        assert entry["holds"] in (True, False, None)
        assert isinstance(entry["detail"], str)


def test_properties_table(capsys):
    code, out, _ = run(capsys, "properties", "scara2", "--samples", "50")
    assert code == 0 and "skew_symmetric" in out and "holds" in out


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["properties", "no-such-model"], "unknown model"),
        (["show", "missing/file.toml"], "no such file"),
    ],
)
def test_input_errors_are_one_line_exit_2(capsys, argv, needle):
    code, out, err = run(capsys, *argv)
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and needle in err and "Traceback" not in err


def test_hostile_model_file(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    path = tmp_path / "evil.toml"
    path.write_text(
        '[[joints]]\nname = "q1"\n[closed_form]\n'
        'M = [["__import__(\'os\').system(\'touch pwned\')"]]\nC = "christoffel"\nG = ["0"]\n'
    )
    code, _, err = run(capsys, "properties", str(path))
    assert code == 2 and "closed_form.M[1,1]" in err and str(path) in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["evil.toml"]


def test_debug_shows_traceback(capsys):
    with pytest.raises(Exception, match="unknown model"):
        main(["--debug", "properties", "no-such-model"])


def test_simulate_json(capsys):
    assert main(["simulate", "tayebi-thm3", "--iterations", "2", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert set(data) >= {
        "case",
        "scheme",
        "iterations",
        "lyapunov",
        "resolution",
        "lyapunov_reason",
        "max_increase",
        "envelope",
        "integrator",
        "seconds",
    }
    assert [i["k"] for i in data["iterations"]] == [1, 2]


def test_simulate_names_the_sign_law_that_ran(capsys):
    assert main(["simulate", "tayebi-thm3", "--iterations", "1"]) in (0, 1)
    out = capsys.readouterr().out
    assert "sign law: sgn (Theorem 3, elementwise); confirms convergence of the tracking " in out
    assert main(
        ["simulate", "tayebi-thm3", "--iterations", "1", "--sign", "remark7-elementwise"]
    ) in (0, 1)
    out = capsys.readouterr().out
    assert "sign law: Remark 7 saturation, eps = 0.05, elementwise" in out
    assert "confirms convergence to a neighbourhood of zero" in out


def test_simulate_unknown_sign_law_is_one_line_exit_2(capsys):
    assert main(["simulate", "tayebi-thm3", "--sign", "saturation"]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1
    assert err.startswith("verify: error: <command line>: --sign: expected one of sgn, ")


def test_simulate_unknown_scheme_is_input_error(capsys):
    assert main(["simulate", "tayebi-thm3", "--scheme", "dccl"]) == 2
    assert "--scheme" in capsys.readouterr().err


def test_report_html_only(capsys, tmp_path):
    target = tmp_path / "out" / "r.html"
    target.parent.mkdir()
    assert main(["report", "tayebi-thm2", "--no-simulate", "--html", str(target)]) == 0
    assert target.read_text().startswith("<!DOCTYPE html>")
    assert sorted(p.name for p in target.parent.iterdir()) == ["r.html"]
    assert "ailc-2: holds" in capsys.readouterr().out


def test_report_needs_a_case(capsys):
    assert main(["report"]) == 2


def test_tune_writes_a_verified_case(capsys, tmp_path):
    out = tmp_path / "tuned.toml"
    assert main(["tune", "tayebi-thm3", "--theorem", "ailc-3", "--out", str(out)]) == 0
    assert "verified" in capsys.readouterr().out
    assert main(["check", str(out)]) == 0


def test_tune_infeasible_caps_exit_1_and_write_nothing(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    argv = ["tune", "tayebi-thm3", "--theorem", "ailc-3", "--cap", "K_D=0.5"]
    assert main(argv) == 1
    assert "KD_alpha_psd" in capsys.readouterr().out
    assert list(tmp_path.iterdir()) == []


def test_tune_bad_cap_is_input_error(capsys):
    assert main(["tune", "tayebi-thm3", "--theorem", "ailc-3", "--cap", "K_D"]) == 2
    assert "--cap" in capsys.readouterr().err


class _FullDisk:
    """A standard output whose every write fails as on a full disk."""

    def write(self, text):
        raise OSError(errno.ENOSPC, "No space left on device")

    def flush(self):
        raise OSError(errno.ENOSPC, "No space left on device")


# Each subcommand with where it writes: an output option aimed at /proc (where no file can be
# created), else standard output on a full disk.
UNWRITABLE = {
    "models": ["models"],
    "show": ["show", "planar2"],
    "theorems": ["theorems"],
    "properties": ["properties", "planar2", "--samples", "10"],
    "bounds": ["bounds", "planar2", "--only", "beta1"],
    "check": ["check", "tayebi-thm1"],
    "simulate": ["simulate", "tayebi-thm1", "--iterations", "1", "--plots", "/proc/verify"],
    "tune": ["tune", "tayebi-thm3", "--theorem", "ailc-3", "--out", "/proc/t.toml"],
    "report": ["report", "tayebi-thm1", "--no-simulate", "--html", "/proc/r.html"],
    "region": ["region", "tayebi-thm2", "--theorem", "ailc-2", "--out", "/proc/r.svg"],
    "dynamics": ["dynamics", "planar2", "--q", "0,0"],
}


def test_every_subcommand_walked_with_an_unwritable_output(capsys, monkeypatch, tmp_path):
    from verify.cli.parser import build_parser

    monkeypatch.chdir(tmp_path)
    subcommands = next(a for a in build_parser()._actions if a.dest == "command").choices
    assert set(UNWRITABLE) == set(subcommands)
    for name, argv in UNWRITABLE.items():
        with monkeypatch.context() as patch:
            if not any(a.startswith("/proc") for a in argv):
                patch.setattr(sys, "stdout", _FullDisk())
            code = main(argv)
        *stages, err = capsys.readouterr().err.splitlines()
        assert code == 2, name
        assert err.startswith("verify: error: "), (name, err)
        assert "No space left" in err or "/proc" in err, (name, err)
        if any(a.startswith("/proc") for a in argv):
            # an output path is bad input, refused before any work: the one line on stderr
            assert stages == [], (name, stages)
        else:
            # standard output fails only when the result is printed, after the work: the
            # progress lines of the stages that ran precede it (stderr is no terminal)
            assert not any(line.startswith("verify: error") for line in stages), (name, stages)
    assert list(tmp_path.iterdir()) == []


def test_a_number_list_may_start_with_a_minus_sign(capsys):
    # argparse takes "-0.5,1.2" for an unknown option; the list is attached to its option
    code, spaced, _ = run(
        capsys, "dynamics", "planar2", "--q", "-0.5,1.2", "--qd", "-1,2", "--json"
    )
    assert code == 0
    code, attached, _ = run(capsys, "dynamics", "planar2", "--q=-0.5,1.2", "--qd=-1,2", "--json")
    assert code == 0 and spaced == attached
    assert json.loads(spaced)["q"] == [-0.5, 1.2]


def test_attach_number_lists_leaves_everything_else_as_written():
    from verify.cli.entry import attach_number_lists

    argv = ["region", "c", "--range", "-1,2,-3,4", "--margin", "-1", "--q", "0,1", "--json"]
    assert attach_number_lists(argv) == [
        "region",
        "c",
        "--range=-1,2,-3,4",
        "--margin",
        "-1",
        "--q",
        "0,1",
        "--json",
    ]
    assert attach_number_lists(["--q"]) == ["--q"]


def test_one_overwrite_policy_for_every_output(tmp_path, capsys, monkeypatch):
    """A file an option names is never replaced without --force; missing folders are
    created; what no option names goes to reports/ and is regenerated there."""
    monkeypatch.chdir(tmp_path)
    region = ["region", "tayebi-thm3", "--theorem", "ailc-3", "--size", "4"]
    for _ in range(2):
        assert main(region) == 0
    capsys.readouterr()
    assert (tmp_path / "reports" / "tayebi-thm3-ailc-3-region.svg").is_file()
    named = tmp_path / "new" / "folder" / "map.svg"
    assert main([*region, "--out", str(named)]) == 0 and named.is_file()
    before = named.read_bytes()
    capsys.readouterr()
    for command in (
        [*region, "--out", str(named)],
        ["report", "tayebi-thm3", "--html", str(named.with_suffix(".html"))],
    ):
        named.with_suffix(".html").write_text("mine", encoding="utf-8")
        assert main(command) == 2
        err = capsys.readouterr().err
        assert "exists; --force to overwrite it" in err and len(err.strip().splitlines()) == 1
    assert named.read_bytes() == before
    assert named.with_suffix(".html").read_text(encoding="utf-8") == "mine"
    assert main([*region, "--out", str(named), "--force"]) == 0
    assert main(["report", "--all", "--force"]) == 2


def test_dynamics_prints_no_negative_zero_nor_rounding_noise(capsys):
    code, out, _ = run(capsys, "dynamics", "planar2", "--q", "0,0", "--qd", "0,1")
    assert code == 0
    c_rows = out.split("C =\n")[1].split("G =")[0].split()
    assert c_rows == ["0"] * 4  # C(0, (0, 1)) computes -0.0 entries
    numbers = out.split("\n(")[0]  # without the closing note
    assert "-0 " not in numbers and "e-" not in numbers
    code, out, _ = run(capsys, "dynamics", "planar2", "--q", "0,0", "--qd", "0,1", "--json")
    assert json.loads(out)["C"][0][0] == 0.0


def test_models_and_show_have_json(capsys):
    from verify.case import bundled_cases
    from verify.model import bundled_models

    code, out, _ = run(capsys, "models", "--json")
    data = json.loads(out)
    assert code == 0 and [m["name"] for m in data["models"]] == list(bundled_models())
    assert [c["name"] for c in data["cases"]] == list(bundled_cases())
    puma = next(c for c in data["cases"] if c["name"] == "bouakrif-puma560")
    assert puma["model"] == "puma560-3" and puma["theorems"] == ["doilc"]
    code, out, _ = run(capsys, "show", "planar2", "--json")
    shown = json.loads(out)
    assert code == 0 and [j["name"] for j in shown["joints"]] == ["q1", "q2"]
    assert len(shown["dynamics"]["M"]) == 2 and "cos(q2)" in shown["dynamics"]["M"][0][0]
    code, out, _ = run(capsys, "show", "planar2", "--json", "--latex")
    assert "\\cos" in json.loads(out)["dynamics"]["M"][0][0]


def test_a_gain_file_is_checked_tuned_into_and_marked(tmp_path, capsys, monkeypatch):
    """check --gains names the file and its SHA-256; tune --gains-out writes one that check
    and region --tuned read (issue 28)."""
    monkeypatch.chdir(tmp_path)
    tune = ["tune", "tayebi-thm3", "--theorem", "ailc-3", "--out", "t.toml"]
    code, out, _ = run(capsys, *tune, "--gains-out", "g.toml")
    assert code == 0 and "wrote g.toml (the tuned gains alone" in out
    assert (
        tomllib.loads((tmp_path / "g.toml").read_text(encoding="utf-8"))
        == tomllib.loads((tmp_path / "t.toml").read_text(encoding="utf-8"))["gains"]
    )
    digest = hashlib.sha256((tmp_path / "g.toml").read_bytes()).hexdigest()
    code, out, _ = run(capsys, "check", "tayebi-thm3", "--gains", "g.toml")
    assert code == 0 and f"gains: from g.toml (SHA-256 {digest})" in out
    code, out, _ = run(capsys, "check", "tayebi-thm3", "--gains", "g.toml", "--json")
    assert json.loads(out)["gains_file"] == {"path": "g.toml", "sha256": digest}
    code, out, _ = run(capsys, "check", "tayebi-thm3", "--json")
    assert json.loads(out)["gains_file"] is None
    code, out, _ = run(
        capsys, "region", "tayebi-thm3", "--theorem", "ailc-3", "--size", "4", "--tuned", "g.toml"
    )
    assert code == 0 and "tuned gains at (10, 10): holds" in out
    code, _, err = run(capsys, *tune, "--gains-out", "g.toml")  # a named file, never replaced
    assert code == 2 and "exists; --force" in err


def _scara_23000(tmp_path):
    text = (Path(__file__).parents[1] / "cases" / "sadegh-scara.toml").read_text(encoding="utf-8")
    text = text.replace("F_v = 40\n", "F_v = 23000\n").replace("sigma_n = 10\n", "sigma_n = 15\n")
    path = tmp_path / "scara-23000.toml"
    path.write_text(text, encoding="utf-8")
    return path


def test_check_reading_derived_is_named_and_json_has_both(capsys, tmp_path, shared_cache):
    case = str(_scara_23000(tmp_path))
    # three checks of one case, its constants certified by the first (the output's form and
    # verdicts are under test, and a cache hit is the cold run's result byte for byte)
    with shared_cache():
        code = main(["check", case, "--quiet", "--reading", "derived"])
        out = capsys.readouterr().out
        assert code == 1  # dccl fails (the law's nominal parameters): w_d != 0
        record = "reading of record: derived (--reading derived) (holds); the printed reading: "
        assert record in out
        assert "dcal: holds (derived reading; printed reading: undecided)" in out
        code = main(["check", case, "--quiet", "--json", "--no-timings"])
        data = {t["id"]: t for t in json.loads(capsys.readouterr().out)["theorems"]}
        assert code == 1
        for theorem in ("dcal", "rcl", "hrcl"):
            t = data[theorem]
            assert t["verdict"] == "undecided" and t["reading_of_record"] == "printed"
            assert t["verdicts_by_reading"] == {"printed": "undecided", "derived": "holds"}
        code = main(["check", case, "--quiet"])
        out = capsys.readouterr().out
        assert "dcal: undecided (printed reading; derived reading: holds)" in out
        assert "printed: undecided, derived: holds (readings differ)" in out
