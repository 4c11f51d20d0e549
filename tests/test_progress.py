"""Progress on stderr: a bar on a terminal, one line per stage elsewhere, nothing with --quiet."""

from __future__ import annotations

import io

from verify.cli import main
from verify.progress import Progress


def test_off_a_terminal_each_stage_is_one_line():
    stream = io.StringIO()
    progress = Progress(stream, terminal=False)
    for fraction in (0.0, 0.5, 1.0):
        progress("beta1", fraction, 1e-2)
    progress("beta2", 0.3, 1e-3, 120)  # the engine's optional box count
    progress.stage("simulate doilc")
    progress.trials(1, 40)
    progress.trials(40, 40)
    progress.close()
    assert stream.getvalue() == "verify: bound beta1\nverify: bound beta2\nverify: simulate doilc\n"


def test_on_a_terminal_the_bar_shows_trials_and_is_erased():
    stream = io.StringIO()
    progress = Progress(stream, terminal=True)
    progress.stage("simulate doilc")
    progress.trials(40, 40)
    text = stream.getvalue()
    assert "trial 40/40" in text and "100.0%" in text and "gap" not in text
    progress("beta1", 1.0, 2.5e-4, 31)
    assert "bound beta1 [" in stream.getvalue() and "gap 2.50e-04, 31 boxes" in stream.getvalue()
    progress.close()
    assert stream.getvalue().endswith("\r")


def test_quiet_writes_nothing():
    stream = io.StringIO()
    progress = Progress(stream, quiet=True, terminal=True)
    progress.stage("check")
    progress("beta1", 0.5, 1.0)
    progress.trials(1, 2)
    progress.close()
    assert stream.getvalue() == ""


def test_check_prints_one_line_per_stage_on_a_pipe(capsys):
    assert main(["check", "tayebi-thm2"]) == 0
    lines = capsys.readouterr().err.splitlines()
    assert lines and all(line.startswith("verify: bound ") for line in lines)
    assert len(lines) == len(set(lines))


def test_quiet_check_and_simulate_print_nothing_on_stderr(capsys):
    assert main(["--quiet", "check", "tayebi-thm2"]) == 0
    assert capsys.readouterr().err == ""
    code = main(["simulate", "tayebi-thm2", "--iterations", "2", "--quiet"])
    assert code in (0, 1) and capsys.readouterr().err == ""


def test_report_names_its_stages_once_each(capsys, tmp_path):
    target = tmp_path / "page.html"
    assert main(["report", "tayebi-thm2", "--no-simulate", "--html", str(target)]) == 0
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == len(set(lines))
    stages = [line for line in lines if not line.startswith("verify: bound ")]
    assert stages == [
        "verify: tayebi-thm2: check",
        "verify: tayebi-thm2: property checks of planar2",
        "verify: tayebi-thm2: draw the equations and figures",
        f"verify: tayebi-thm2: write {target}",
    ]


def test_a_stage_that_fails_before_it_is_under_way_writes_nothing():
    stream = io.StringIO()
    try:
        with Progress(stream, terminal=False) as progress:
            progress("beta1", 1.0, 0.0)
            progress.stage("simulate doilc")
            raise ValueError("refused before the first trial")
    except ValueError:
        pass
    assert stream.getvalue() == "verify: bound beta1\n"
