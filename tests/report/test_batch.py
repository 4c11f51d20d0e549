"""The reports of several cases on a pool of processes: the same as one by one, errors in order."""

from __future__ import annotations

import io
import multiprocessing
import os
import re
import subprocess
import sys
import threading

import pytest

from verify.errors import InputError, RemoteTraceback
from verify.progress import Progress
from verify.report import batch, build_report

# two models; the two Tayebi cases share planar2, so they are one group
NAMES = ["bouakrif-puma560", "tayebi-thm2", "tayebi-thm3"]


@pytest.fixture
def patched(checked, monkeypatch):
    """Each case built on its check computed once for the session (in this process, before any
    pool forks, so the workers start with them); returns the models whose properties were
    asked for in this process."""
    for name in NAMES:
        checked(name)
    monkeypatch.setattr(batch, "load_case", lambda name: checked(name)[0])
    models = []

    def properties_of(model):
        models.append(model.name)
        return next(p for c, _, p in map(checked, NAMES) if c.model.name == model.name), False

    monkeypatch.setattr(batch, "cached_properties", properties_of)

    def build(case, **options):
        return build_report(case, check=checked(case.name)[1], **options)

    monkeypatch.setattr(batch, "build_report", build)
    return models


def run(folder, processes):
    stream = io.StringIO()
    with Progress(stream) as progress:
        written = batch.write_bundled_reports(
            folder,
            simulate=False,
            command="regenerate",
            pdf=False,
            progress=progress,
            cases=NAMES,
            processes=processes,
        )
    return written, stream.getvalue().splitlines()


def without_clock(html: str) -> str:
    """A report's text without what it says about when it ran and how long things took."""
    html = re.sub(r"\d{4}-\d\d-\d\d \d\d:\d\d:\d\d UTC", "DATE", html)
    return re.sub(r"\d+\.\d+ s\b", "SECONDS s", html)


def test_a_pool_writes_the_reports_one_process_writes(patched, tmp_path):
    serial, serial_lines = run(tmp_path / "serial", 1)
    # the two Tayebi cases share planar2: its properties are checked once, for both
    assert patched == ["planar2", "puma560-3"]
    pooled, pooled_lines = run(tmp_path / "pooled", 2)
    assert [p.name for p in serial] == [p.name for p in pooled] == [f"{n}.html" for n in NAMES]
    for one, other in zip(serial, pooled, strict=True):
        text = one.read_text(encoding="utf-8")
        assert "regenerate" in text
        assert without_clock(text) == without_clock(other.read_text(encoding="utf-8"))
        assert other.stat().st_mode & 0o777 == 0o644
    # the same stage lines, those of different cases interleaved (the finished lines' counts
    # and estimates are of the order the cases finished in)
    assert sorted(map(without_pace, serial_lines)) == sorted(map(without_pace, pooled_lines))
    assert serial_lines.count("verify: [2/3] tayebi-thm2: property checks of planar2") == 1
    assert not any(p.name.startswith(".") for p in (tmp_path / "pooled").iterdir())


def without_pace(line: str) -> str:
    return re.sub(r"; \d+ to go, about \d+ (s|min) at this pace$", "", line)


@pytest.mark.parametrize("processes", [1, 2])
def test_every_line_names_its_case_and_place_and_each_finish_says_what_is_left(
    patched, tmp_path, processes
):
    _, lines = run(tmp_path / "reports", processes)
    places = {name: f"[{k}/3] {name}: " for k, name in enumerate(NAMES, 1)}
    for line in lines:
        assert line.startswith("verify: [") and any(p in line for p in places.values()), line
    finished = [line for line in lines if ": written" in line]
    assert len(finished) == 3 and {line.split("]")[0] for line in finished} == {
        "verify: [1/3",
        "verify: [2/3",
        "verify: [3/3",
    }
    counts = sorted(
        re.search(r"; (\d) to go, about \d+ (s|min) at this pace$", line)[1]
        for line in finished[:2]
    )
    assert counts == ["1", "2"] and finished[2].endswith(": written")


@pytest.mark.parametrize("processes", [1, 2])
@pytest.mark.parametrize("failing", ["tayebi-thm2", "bouakrif-puma560"])
def test_the_first_failed_case_is_raised_after_every_other_is_written(
    patched, tmp_path, monkeypatch, processes, failing
):
    built = batch.build_report

    def build(case, **options):
        if case.name == failing:
            raise InputError(str(case.path), "gains.k", "refused for the test")
        return built(case, **options)

    monkeypatch.setattr(batch, "build_report", build)
    folder = tmp_path / "reports"
    with pytest.raises(InputError) as raised:
        run(folder, processes)
    error = raised.value
    assert (error.field, error.reason) == ("gains.k", "refused for the test")
    assert error.file.endswith(f"{failing}.toml")
    if processes > 1:
        # raised with the worker's traceback as its cause, which --debug shows
        assert isinstance(error.__cause__, RemoteTraceback)
        assert "in build\n" in str(error.__cause__)
    # every other case is written, whatever its model or its place; nothing staged is left
    others = sorted(f"{name}.html" for name in NAMES if name != failing)
    assert sorted(p.name for p in folder.iterdir()) == others


def test_the_engines_stages_are_named_by_their_case_too():
    stream = io.StringIO()
    with Progress(stream) as progress:
        shown = batch._CaseProgress(progress, "tayebi-thm2", 2, 3)
        shown("beta1", 0.5, 1e-3, 10)  # the bounds engine's callback
        shown.stage("tayebi-thm2: check")  # the report's own stage, which names its case
    assert stream.getvalue().splitlines() == [
        "verify: [2/3] tayebi-thm2: bound beta1",
        "verify: [2/3] tayebi-thm2: check",
    ]


def test_a_folder_the_run_made_goes_when_nothing_was_written(patched, tmp_path, monkeypatch):
    def build(case, **options):
        raise InputError(str(case.path), "gains.k", "refused for the test")

    monkeypatch.setattr(batch, "build_report", build)
    with pytest.raises(InputError):
        run(tmp_path / "reports", 1)
    assert not (tmp_path / "reports").exists()


def test_each_workers_stage_is_a_line_even_under_the_same_name():
    queue = multiprocessing.get_context().SimpleQueue()
    stream = io.StringIO()
    progress = Progress(stream)
    shower = batch._WorkerProgress(queue, progress)
    for message in [
        ("stage", 1, "tayebi-thm2: check"),
        ("stage", 1, "bound beta1"),
        ("stage", 2, "bound beta1"),  # another case's constant of the same name
        ("update", 1, 0.5, "gap 1e-3"),
        ("stage", 2, "bound beta2"),
    ]:
        queue.put(message)
    shower.start()
    shower.finish(drain=True)
    progress.close()
    assert stream.getvalue().splitlines() == [
        "verify: tayebi-thm2: check",
        "verify: bound beta1",
        "verify: bound beta1",
        "verify: bound beta2",
    ]


class _Unpicklable(Exception):
    """Cannot be pickled whatever the process imported: it holds a lock (a class that merely
    cannot be rebuilt from its args is pickled by the tblib support Dask installs)."""

    def __init__(self, first, second):
        super().__init__(f"{first} and {second}")
        self.lock = threading.Lock()


def test_an_error_that_cannot_cross_to_the_parent_is_named(patched, tmp_path, monkeypatch):
    def build(case, **options):
        raise _Unpicklable("one", "two")

    monkeypatch.setattr(batch, "build_report", build)
    with pytest.raises(RuntimeError, match=r"^_Unpicklable: one and two$"):
        run(tmp_path / "reports", 2)


def test_each_worker_plans_within_its_share_of_the_memory_limit(patched, tmp_path, monkeypatch):
    """Side by side, k workers may plan no more than one run: each gets a k-th of --max-memory."""
    from verify import resources

    monkeypatch.setattr(resources, "_limit", 10 << 30)

    def build(case, **options):
        raise InputError(case.name, "memory", str(resources.memory_limit()))

    monkeypatch.setattr(batch, "build_report", build)
    with pytest.raises(InputError) as raised:
        run(tmp_path / "reports", 2)
    assert raised.value.reason == str(5 << 30)
    assert resources.memory_limit() == 10 << 30  # this process's own limit is left as it was


def test_a_staging_folder_left_by_a_killed_run_is_removed_by_the_next(patched, tmp_path):
    folder = tmp_path / "reports"
    folder.mkdir()
    gone = subprocess.Popen([sys.executable, "-c", "pass"])
    gone.wait()  # a process id that no longer exists (not reused this soon)
    prefix = batch._staging_prefix()
    stale = folder / f"{prefix}{gone.pid}-abc"
    alive = folder / f"{prefix}{os.getpid()}-def"  # a run under way: left alone
    other = folder / ".verify-all-elsewhere-1-ghi"  # another machine's: left alone
    for path in (stale, alive, other):
        path.mkdir()
        (path / "tayebi-thm2.html").write_text("half")
    run(folder, 1)
    assert not stale.exists() and alive.exists() and other.exists()


def test_the_command_line_hands_the_process_count_to_the_pool(monkeypatch, capsys):
    import verify.report
    from verify.cli import main

    asked = []
    monkeypatch.setattr(
        verify.report, "write_bundled_reports", lambda **options: asked.append(options) or []
    )
    assert main(["report", "--all", "--processes", "3", "--quiet"]) == 0
    assert asked[0]["processes"] == 3
    assert main(["report", "--all", "--quiet"]) == 0
    assert asked[1]["processes"] is None
    assert main(["report", "tayebi-thm1", "--processes", "2"]) == 2
    assert capsys.readouterr().err == "verify: error: <command line>: --processes: is for --all\n"
    with pytest.raises(SystemExit) as exited:
        main(["report", "--all", "--processes", "0"])
    assert exited.value.code == 2
