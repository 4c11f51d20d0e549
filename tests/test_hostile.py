"""Hostile input of issue 12: each gets exit 2 (or its stated verdict), one line, bounded memory.

Inputs that once grew without bound run in a subprocess whose peak resident
memory (``resource.getrusage``) is asserted below :data:`PEAK`: well above
what the interpreter with sympy, numpy and CasADi loaded needs (about
300 MB), far below what the unguarded inputs reached (2.4 to 12 GB).  The
others run in-process through :func:`verify.cli.main`.
"""

from __future__ import annotations

import json
import os
import select
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from verify.cli import main
from verify.model.paths import cases_dir, models_dir

PEAK = 1 << 30
"""Peak resident memory (bytes) allowed to a subprocess fed a runaway input."""

ROOT = Path(__file__).resolve().parents[1]

_RUNNER = textwrap.dedent(
    """
    import resource, sys
    from verify.cli import main
    code = main(sys.argv[2:])
    with open(sys.argv[1], "w") as out:
        out.write(str(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024))
    sys.exit(code)
    """
)


def run_measured(tmp_path, *argv, env=None):
    """Run ``verify argv`` in a subprocess; (exit code, stdout, stderr, peak RSS in bytes)."""
    rss = tmp_path / "rss.txt"
    done = subprocess.run(
        [sys.executable, "-c", _RUNNER, str(rss), *argv],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env={**os.environ, **(env or {})},
        timeout=600,
        check=False,
    )
    peak = int(rss.read_text()) if rss.exists() else 0
    rss.unlink(missing_ok=True)
    return done.returncode, done.stdout, done.stderr, peak


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def one_line(err: str, *needles: str) -> None:
    assert err.count("\n") == 1, err
    assert "Traceback" not in err
    for needle in needles:
        assert needle in err, err


def case_variant(tmp_path: Path, name: str, old: str, new: str, base: str = "tayebi-thm1") -> Path:
    text = (cases_dir() / f"{base}.toml").read_text(encoding="utf-8")
    assert old in text
    path = tmp_path / f"{name}.toml"
    path.write_text(text.replace(old, new, 1), encoding="utf-8")
    return path


MODEL = """
[model]
name = "hostile"
[[joints]]
name = "q1"
[[joints]]
name = "{joint2}"
[parameters]
m1 = {{ value = 1.0 }}
[closed_form]
M = [["m1 + 1", "0"], ["0", "1"]]
C = [["0", "0"], ["0", "0"]]
G = ["{g1}", "0"]
"""


def model_file(tmp_path: Path, g1: str = "0", joint2: str = "q2") -> Path:
    path = tmp_path / "model.toml"
    path.write_text(MODEL.format(g1=g1, joint2=joint2), encoding="utf-8")
    return path


# -- runaway resources ---------------------------------------------------------------------


@pytest.mark.parametrize(
    ("argv", "needles"),
    [
        (
            ["simulate", "tayebi-thm1", "--iterations", "1000000000"],
            ["--iterations", "1000000000 trials", "--max-memory"],
        ),
        (["--max-memory", "100M", "bounds", "j20.toml"], ["j20.toml: joints", "20 joints"]),
    ],
    ids=["iterations-1e9-cli", "bounds-20-joints"],
)
def test_runaway_command_line_is_refused_in_bounded_memory(tmp_path, argv, needles):
    lines = ["[model]", 'name = "j20"']
    for i in range(20):
        lines += ["[[joints]]", f'name = "q{i + 1}"']
    rows = ", ".join(
        "[" + ", ".join('"1"' if i == j else '"0"' for j in range(20)) + "]" for i in range(20)
    )
    g = ", ".join(f'"sin(q{i + 1})"' for i in range(20))
    lines += ["[closed_form]", f"M = [{rows}]", 'C = "christoffel"', f"G = [{g}]"]
    (tmp_path / "j20.toml").write_text("\n".join(lines) + "\n")
    code, out, err, peak = run_measured(tmp_path, *argv)
    assert code == 2 and out == ""
    one_line(err, *needles)
    assert peak < PEAK


@pytest.mark.parametrize(
    ("old", "new", "needles"),
    [
        ("iterations = 20", "iterations = 1000000000", ["simulation.iterations", "trials"]),
        ("dt = 0.001", "dt = 1e-12", ["simulation.dt", "1e+12 points", "--max-memory"]),
        ("T = 1\n", "T = 1e300\n", ["trajectory.T", "exceeds the limit 1e+100"]),
        ("T = 1\n", "T = 1e60\n", ["trajectory.T", "grid of 1e+63 points"]),
    ],
    ids=["iterations-1e9-case", "dt-1e-12", "T-1e300", "T-1e60"],
)
def test_runaway_case_is_refused_in_bounded_memory(tmp_path, old, new, needles):
    path = case_variant(tmp_path, "runaway", old, new)
    code, out, err, peak = run_measured(tmp_path, "simulate", str(path))
    assert code == 2 and out == ""
    one_line(err, str(path), *needles)
    assert peak < PEAK
    assert sorted(p.name for p in tmp_path.iterdir()) == ["runaway.toml"]


@pytest.mark.parametrize(
    ("g1", "command", "needle"),
    [
        ("((((((2**64)**64)**64)**64)**64)**64)", "show", "more than 4096 bits"),
        ("((((sin(q1)+cos(q2)+1)**64)**64)**64)", "properties", "total degree 4096 exceeds 256"),
        ("exp(exp(exp(exp(q1))))", "properties", "is not a finite real number at"),
    ],
    ids=["power-of-powers", "degree", "exp-tower"],
)
def test_expressions_too_large_are_refused_in_bounded_memory(tmp_path, g1, command, needle):
    path = model_file(tmp_path, g1=g1)
    code, out, err, peak = run_measured(tmp_path, command, str(path))
    assert code == 2 and out == ""
    one_line(err, f"{path}: closed_form.G[1]", needle)
    assert peak < PEAK


def test_many_trials_run_in_memory_that_does_not_grow(tmp_path):
    """Trials are streamed: 10x the trials cost no more than a few MB of summaries."""
    peaks = []
    for trials in ("20", "200"):
        code, out, err, peak = run_measured(
            tmp_path, "simulate", "tayebi-thm1", "--iterations", trials, "--json"
        )
        # a verdict (0 or 1: the sequence may rise past trial 20), never bad input
        assert code in (0, 1) and "Traceback" not in err
        assert len(json.loads(out)["iterations"]) == int(trials)
        peaks.append(peak)
    # Keeping every trial's recorded signals alone grows by about 0.1 MB per trial here
    # (19 MB over these 180 trials, measured); the summaries take about 100 bytes a trial.
    assert peaks[1] - peaks[0] < 10 << 20


@pytest.mark.parametrize(
    ("old", "new", "field", "base"),
    [
        ("velocity_margin = 1.0", "velocity_margin = 1e300", "envelope.velocity_margin", "b"),
        ("sigma = 25", "sigma = 1e308", "gains.sigma", "b"),
        ("K_P = 10", "K_P = 1e308", "gains.K_P", "t"),
    ],
    ids=["velocity-margin", "sigma", "K_P"],
)
def test_overflowing_case_numbers_are_refused(capsys, tmp_path, old, new, field, base):
    name = {"b": "bouakrif-puma560", "t": "tayebi-thm1"}[base]
    path = case_variant(tmp_path, "big", old, new, base=name)
    code, out, err = run(capsys, "check", str(path))
    assert code == 2 and out == ""
    one_line(err, f"{path}: {field}", "exceeds the limit 1e+100")


def test_iterations_zero_is_refused(capsys, tmp_path):
    path = case_variant(tmp_path, "zero", "iterations = 20", "iterations = 0")
    code, _, err = run(capsys, "simulate", str(path))
    assert code == 2
    one_line(err, "simulation.iterations", "positive integer")


def test_max_memory_is_a_size(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["--max-memory", "lots", "models"])
    assert stop.value.code == 2
    assert "is not a size" in capsys.readouterr().err


# -- malformed models ----------------------------------------------------------------------


@pytest.mark.parametrize(
    ("g1", "joint2", "field", "needle"),
    [
        ("0", "\uff511", "joints[2].name", "not in NFKC normal form"),
        ("\uff511*2", "q2", "closed_form.G[1]", "NFKC"),
        ("sqrt(-1)*q1", "q2", "closed_form.G[1]", "complex number"),
        ("1/(sin(q1)**2+cos(q1)**2-1)", "q2", "closed_form.G[1]", "divides by zero"),
        ("sqrt(q1)", "q2", "closed_form.G[1]", "is not a finite real number at"),
    ],
    ids=["confusable-joint", "confusable-use", "complex", "hidden-division", "undefined"],
)
def test_malformed_models_are_refused_at_load(capsys, tmp_path, g1, joint2, field, needle):
    path = model_file(tmp_path, g1=g1, joint2=joint2)
    code, out, err = run(capsys, "show", str(path))
    assert code == 2 and out == ""
    one_line(err, f"{path}: {field}", needle)


LINKS = """
[model]
name = "links"
form = "links"
gravity = [0, -9.81, 0]
[[joints]]
name = "q1"
[[links]]
a = 1
mass = {mass}
com = [0, 0, 0]
inertia = {inertia}
"""


@pytest.mark.parametrize(
    ("mass", "inertia", "field", "needle"),
    [
        ("-1", "0.1", "links[1].mass", "is negative"),
        ("1", "-0.1", "links[1].inertia", "Izz is negative"),
        ("1", "[0.1, 0.1, 0.3]", "links[1].inertia", "triangle inequalities"),
        ("1", "[1, 1, 1, 2, 0, 0]", "links[1].inertia", "positive semidefinite"),
    ],
    ids=["mass", "izz", "triangle", "not-psd"],
)
def test_impossible_links_are_refused(capsys, tmp_path, mass, inertia, field, needle):
    path = tmp_path / "links.toml"
    path.write_text(LINKS.format(mass=mass, inertia=inertia))
    code, _, err = run(capsys, "show", str(path))
    assert code == 2
    one_line(err, f"{path}: {field}", needle)


def test_a_planar_lamina_on_the_triangle_equality_loads(capsys, tmp_path):
    path = tmp_path / "links.toml"
    path.write_text(LINKS.format(mass="1", inertia="[0.1, 0.2, 0.3]"))
    assert run(capsys, "show", str(path))[0] == 0


def test_model_path_is_resolved_from_the_case_and_named(capsys, tmp_path, monkeypatch):
    folder = tmp_path / "cases"
    folder.mkdir()
    path = case_variant(folder, "rel", 'model = "planar2"', 'model = "../../../etc/passwd"')
    monkeypatch.chdir(tmp_path)
    code, _, err = run(capsys, "check", str(path))
    assert code == 2
    # /etc/passwd is read as TOML; its content is never echoed
    assert "root:" not in err and err.count("\n") == 1
    path = case_variant(folder, "rel", 'model = "planar2"', 'model = "sub/none.toml"')
    code, _, err = run(capsys, "check", str(path))
    one_line(err, "case.model", f"looked for {folder / 'sub' / 'none.toml'}")


def test_parse_errors_quote_at_most_80_characters(capsys, tmp_path):
    path = model_file(tmp_path, g1="(" * 5000 + "q1" + ")" * 5000)
    code, _, err = run(capsys, "show", str(path))
    assert code == 2
    one_line(err, "closed_form.G[1]", "first 80 of 10002 characters")
    assert len(err) < 400


# -- exit codes and messages ---------------------------------------------------------------


def test_properties_exit_1_when_a_property_fails(capsys):
    code, out, _ = run(capsys, "properties", "puma560-3", "--samples", "50")
    assert code == 1 and "FAILS" in out


def test_directory_and_symlink_loop_as_case(capsys, tmp_path):
    (tmp_path / "folder").mkdir()
    (tmp_path / "a.toml").symlink_to(tmp_path / "b.toml")
    (tmp_path / "b.toml").symlink_to(tmp_path / "a.toml")
    code, _, err = run(capsys, "check", str(tmp_path / "folder"))
    assert code == 2
    one_line(err, "is a directory, not a case file")
    code, _, err = run(capsys, "check", str(tmp_path / "a.toml"))
    assert code == 2
    one_line(err, "symbolic link loop")


def test_unknown_model_lists_models_only(capsys):
    code, _, err = run(capsys, "show", "no-such-model")
    assert code == 2
    one_line(err, "unknown model", "puma560-3")
    assert "tayebi-thm1" not in err


def test_show_of_a_bundled_case_says_so(capsys):
    code, _, err = run(capsys, "show", "tayebi-thm1")
    assert code == 2
    one_line(err, "this is a case file, not a model file")


def test_a_file_named_like_a_bundled_case_is_named(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "planar2").mkdir()
    code, _, err = run(capsys, "show", "planar2")
    assert code == 0 and "using the bundled" in err and "./planar2" in err
    code, _, err = run(capsys, "show", "./planar2")
    assert code == 2
    one_line(err, "./planar2: model: is a directory")


@pytest.mark.parametrize("variable", ["VERIFY_MODELS", "VERIFY_CASES"])
def test_verify_models_naming_no_folder(capsys, monkeypatch, variable):
    monkeypatch.setenv(variable, "/nonexistent")
    code, out, err = run(capsys, "models")
    assert code == 2 and out == ""
    one_line(err, f"/nonexistent: ${variable}: no such folder")


def test_ctrl_c_exits_130_without_traceback(capsys, monkeypatch):
    import verify.cli.describe as describe

    def interrupted(args):
        raise KeyboardInterrupt

    monkeypatch.setattr(describe, "_cmd_models", interrupted)
    code, _, err = run(capsys, "models")
    assert code == 130
    assert err == "verify: interrupted\n"


# -- output paths --------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["report", "tayebi-thm1", "--no-simulate", "--html", "/proc/r.html"], "--html"),
        (["report", "tayebi-thm1", "--no-simulate", "--pdf", "afile/r.pdf"], "is not a folder"),
        (["report", "tayebi-thm1", "--no-simulate", "--html", "folder"], "is a directory"),
        (["simulate", "tayebi-thm1", "--iterations", "1", "--plots", "afile"], "--plots"),
        (["simulate", "tayebi-thm1", "--iterations", "1", "--plots", "/proc/p"], "--plots"),
        (["tune", "tayebi-thm3", "--theorem", "ailc-3", "--out", "folder"], "is a directory"),
        # a missing folder is created (one policy for every output); a file in its way is not
        (["tune", "tayebi-thm3", "--theorem", "ailc-3", "--out", "afile/b/t.toml"], "not a folder"),
        (["tune", "tayebi-thm3", "--theorem", "ailc-3", "--out", "/proc/t.toml"], "--out"),
    ],
)
def test_every_output_path_refused_in_one_line_and_nothing_written(
    capsys, tmp_path, monkeypatch, argv, needle
):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "folder").mkdir()
    (tmp_path / "afile").write_text("")
    code, _, err = run(capsys, *argv)
    assert code == 2
    one_line(err, needle)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile", "folder"]
    assert list((tmp_path / "folder").iterdir()) == []


def test_tune_of_a_relative_model_path_written_elsewhere(capsys, tmp_path, monkeypatch):
    folder = tmp_path / "cases"
    folder.mkdir()
    (folder / "planar2.toml").write_text((models_dir() / "planar2.toml").read_text())
    path = case_variant(folder, "rel", 'model = "planar2"', 'model = "planar2.toml"', "tayebi-thm3")
    monkeypatch.chdir(tmp_path)
    code, _, err = run(capsys, "tune", str(path), "--theorem", "ailc-3")
    assert code == 2
    # refused before any constant is computed: no progress line precedes the error
    one_line(err, "--out", "relative path 'planar2.toml'")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cases"]


def test_sampled_states_are_estimated_before_allocation(capsys):
    code, out, err = run(capsys, "properties", "planar2", "--samples", "1000000000")
    assert code == 2 and out == ""
    one_line(err, "--samples", "1000000000 sampled states", "--max-memory")


def test_a_long_reason_is_cut_to_one_readable_line(capsys, tmp_path):
    path = tmp_path / "keys.toml"
    path.write_text(f'[model]\n"{"k" * 5000}" = 1\n[[joints]]\nname = "q1"\n')
    code, _, err = run(capsys, "show", str(path))
    assert code == 2
    one_line(err, "unknown key")
    assert len(err) < 700


def _started(folder, *argv: str) -> tuple[subprocess.Popen, str]:
    """A command line under way in ``folder``, and its first progress line: a test interrupts
    it once it says so, however loaded the machine is."""
    process = subprocess.Popen(
        [sys.executable, "-m", "verify.cli", *argv],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=folder,
    )
    ready, _, _ = select.select([process.stderr], [], [], 600)
    return process, process.stderr.readline() if ready else ""


def test_a_real_interrupt_exits_130_with_one_line(tmp_path):
    # the run itself takes hours
    process, first = _started(tmp_path, "simulate", "tayebi-thm1", "--iterations", "100000")
    process.send_signal(signal.SIGINT)
    _, rest = process.communicate(timeout=120)
    assert process.returncode == 130
    # stderr is no terminal: the stage under way (the trials) is one progress line before it
    assert first + rest == "verify: simulate ailc-1\nverify: interrupted\n"


def _endless_report_case(folder: Path) -> str:
    """tayebi-thm1 with trials enough for hours: its report's simulation is still under way."""
    text = (cases_dir() / "tayebi-thm1.toml").read_text()
    path = folder / "endless.toml"
    path.write_text(text.replace("iterations = 20", "iterations = 100000"))
    return str(path)


@pytest.mark.parametrize("what", ["--all", "one case"])
def test_an_interrupt_of_a_report_ends_its_workers_and_leaves_nothing(tmp_path, what):
    # --all: interrupted once the pool's first worker says it is under way; one case: once the
    # check has begun, the simulation running in a second process beside it
    argv = ["--all"] if what == "--all" else [_endless_report_case(tmp_path)]
    process, first = _started(tmp_path, "report", *argv)
    workers = [
        int(line.split()[0])
        for line in Path(f"/proc/{process.pid}/task/{process.pid}/children").read_text().split()
    ]
    process.send_signal(signal.SIGINT)
    out, rest = process.communicate(timeout=120)
    assert process.returncode == 130
    assert first.startswith("verify: ")
    assert rest.endswith("verify: interrupted\n")
    assert "Traceback" not in rest and out == ""
    assert workers or len(os.sched_getaffinity(0)) == 1
    assert not any(Path(f"/proc/{pid}").exists() for pid in workers)
    assert not (tmp_path / "reports").exists()  # nothing written, the folder it made gone


# -- issue 25: inputs that crashed or ran without end ----------------------------------------


def test_dcal_on_a_urdf_model_is_refused_in_one_line(capsys, tmp_path):
    urdf = ROOT / "tests" / "data" / "urdf" / "double_pendulum.urdf"
    (tmp_path / "dp.toml").write_text(
        f'[model]\nform = "urdf"\nfile = "{urdf}"\n'
        "[joints.joint1]\nlower = -3.2\nupper = 3.2\n[joints.joint2]\nlower = -3.2\nupper = 3.2\n"
    )
    path = case_variant(tmp_path, "dcal", 'model = "scara2"', 'model = "dp.toml"', "sadegh-scara")
    text = path.read_text().replace('["dccl", "dcal", "rcl", "hrcl"]', '["dcal"]')
    assert 'theorems = ["dcal"]' in text
    path.write_text(text)
    code, out, err = run(capsys, "check", str(path))
    assert code == 2 and out == ""
    one_line(err, "dp.toml: model:", "regressor", "DCAL")


def test_christoffel_of_a_non_differentiable_inertia_is_refused(capsys, tmp_path):
    text = (models_dir() / "planar2.toml").read_text(encoding="utf-8")
    start, end = text.index("C = ["), text.index("\n]\n", text.index("C = [")) + 3
    text = text[:start] + 'C = "christoffel"\n' + text[end:]
    path = tmp_path / "kinked.toml"
    path.write_text(text.replace('"m2*lc2**2 + I2"]', '"m2*lc2**2 + I2 + sign(q2)/100"]'))
    code, _, err = run(capsys, "show", str(path))
    assert code == 2
    one_line(err, "closed_form.M[2,2]", "sign(q2)", "write C explicitly")


def test_a_gain_of_620_digits_is_refused_at_once(capsys, tmp_path):
    path = case_variant(tmp_path, "digits", "K_P = 10", "K_P = 10." + "3" * 618, "tayebi-thm2")
    code, _, err = run(capsys, "check", str(path))
    assert code == 2
    one_line(err, "gains.K_P", "620 digits (at most 40)")


def test_tune_with_a_margin_of_1e_300_ends(capsys, tmp_path):
    # the scale search bisected to a tenth of the margin, finer than any two floats: it
    # never ended (faulthandler: solve._bisect under _scale_factor)
    out = tmp_path / "tuned.toml"
    argv = ["tune", "tayebi-thm3", "--theorem", "ailc-3", "--objective", "gains"]
    code, _, err = run(capsys, *argv, "--margin", "1e-300", "--out", str(out))
    assert code == 0, err
    assert out.is_file()


@pytest.mark.parametrize(
    ("old", "new", "needles"),
    [
        ("K_P = 10\n", "K_P = 10\nK_I = 3\n", ["gains.K_I", "no theorem of the case takes"]),
        ("K_P = 10\n", "K_p = 10\n", ["gains.K_p", "did you mean K_P?"]),
        ('["ailc-1"]', '["ailc-1", "ailc-1"]', ["case.theorems", "'ailc-1' is listed twice"]),
    ],
    ids=["unknown-gain", "misspelt-gain", "repeated-theorem"],
)
@pytest.mark.parametrize("command", ["check", "simulate", "tune"])
def test_a_case_that_says_what_no_theorem_reads_is_refused(
    tmp_path, capsys, old, new, needles, command
):
    """An unknown gain was ignored and a repeated theorem checked twice (issue 28)."""
    path = case_variant(tmp_path, "strict", old, new)
    argv = [command, str(path)] + (["--theorem", "ailc-1"] if command == "tune" else [])
    assert main(argv) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    one_line(captured.err, str(path), *needles)


def test_a_file_that_is_not_toml_says_what_it_is(tmp_path, capsys):
    bom = tmp_path / "bom.toml"
    bom.write_bytes(b"\xef\xbb\xbf" + (cases_dir() / "tayebi-thm1.toml").read_bytes())
    xacro = tmp_path / "arm.urdf.xacro"
    xacro.write_text('<robot xmlns:xacro="http://www.ros.org/wiki/xacro"/>\n', encoding="utf-8")
    for argv, needles in (
        (["check", str(bom)], ["byte-order mark", "save it as UTF-8 without one"]),
        (["show", str(xacro)], ["xacro file", "xacro arm.urdf.xacro > arm.urdf"]),
        (["check", "-"], ["<command line>", "not read from standard input"]),
    ):
        assert main(argv) == 2
        one_line(capsys.readouterr().err, *needles)
