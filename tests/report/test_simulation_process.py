"""The report's simulations beside its main line: the same result, progress and errors in a child
process as done here, and a child ended when it is not waited for."""

from __future__ import annotations

import io
import os
import threading
import time

import pytest

from verify.errors import InputError, RemoteTraceback
from verify.progress import Progress
from verify.report.simulation_process import start_simulation

pytestmark = pytest.mark.skipif(not hasattr(os, "fork"), reason="needs the fork start method")


def _work(progress: Progress) -> tuple[int, list[float]]:
    progress.stage("first")
    progress.update(0.5, "half")
    progress.stage("second")
    return os.getpid(), [0.1 * k for k in range(5)]


@pytest.mark.parametrize("parallel", [True, False])
def test_the_result_and_the_stages_are_the_same_in_a_child_and_here(parallel):
    started = start_simulation(_work, parallel)
    assert started.parallel is parallel
    stream = io.StringIO()
    with Progress(stream, terminal=False) as progress:
        pid, values = started.result(progress)
    assert (pid != os.getpid()) is parallel
    assert values == [0.1 * k for k in range(5)]
    assert stream.getvalue() == "verify: first\nverify: second\n"


def _refuse(progress: Progress) -> None:
    raise InputError("case.toml", "simulation.dt", "must be positive")


def _unpicklable(progress: Progress) -> None:
    class Local(Exception):
        lock = threading.Lock()

        def __reduce__(self):
            return (Local, (self.lock,))

    raise Local("no way across")


@pytest.mark.parametrize("parallel", [True, False])
def test_an_error_of_the_work_is_raised_by_the_caller(parallel):
    with pytest.raises(InputError) as raised:
        start_simulation(_refuse, parallel).result(Progress(quiet=True))
    assert (raised.value.file, raised.value.field) == ("case.toml", "simulation.dt")
    # from a child, with the child's traceback as its cause (shown by --debug)
    cause = raised.value.__cause__
    assert isinstance(cause, RemoteTraceback) is parallel
    assert not parallel or "in _refuse\n" in str(cause)


def test_an_error_that_cannot_cross_is_named_in_a_runtime_error():
    with pytest.raises(RuntimeError, match="Local: no way across"):
        start_simulation(_unpicklable, True).result(Progress(quiet=True))


def _die(progress: Progress) -> None:
    os._exit(7)


def test_a_child_that_dies_without_a_result_is_an_error_not_a_hang():
    with pytest.raises(RuntimeError, match=r"ended \(7\)"):
        start_simulation(_die, True).result(Progress(quiet=True))


def _linger(marker: str):
    def work(progress: Progress) -> None:
        try:
            with open(marker, "w") as stream:
                stream.write("started")
            time.sleep(60)
        finally:
            os.replace(marker, marker + ".ended")  # runs: SIGTERM becomes SystemExit

    return work


def test_close_ends_a_child_that_is_not_waited_for(tmp_path):
    marker = str(tmp_path / "marker")
    started = start_simulation(_linger(marker), True)
    for _ in range(400):  # the child has started its work (up to 20 s on a loaded machine)
        if os.path.exists(marker):
            break
        time.sleep(0.05)
    begun = time.monotonic()
    started.close()
    assert time.monotonic() - begun < 30
    assert os.path.exists(marker + ".ended") and not started.parallel


def test_a_report_is_the_same_when_simulated_beside_it_or_after_it(checked):
    from verify.report import build_report

    case, check, properties = checked("tayebi-thm2")
    reports = [
        build_report(case, check=check, properties=properties, parallel=parallel)
        for parallel in (True, False)
    ]

    def simulations(report):
        data = [dict(r) for r in report.data["simulation"]]
        for r in data:
            r.pop("seconds")
        return data

    assert simulations(reports[0]) == simulations(reports[1])
    section = [r.html[r.html.index('<section id="simulation"') :] for r in reports]
    figures = [s[: s.index("</section>")].split("<svg")[1:] for s in section]
    assert figures[0] == figures[1] and len(figures[0]) == 5


def test_a_child_ends_when_its_parent_is_killed(tmp_path):
    """SIGKILL leaves the parent no time to end its child: the kernel's death signal does."""
    import signal
    import subprocess
    import sys

    program = (
        "import os, sys, time\n"
        "from verify.report.simulation_process import start_simulation\n"
        "def work(progress):\n"
        "    time.sleep(600)\n"
        "started = start_simulation(work, True)\n"
        "print(started._process.pid, flush=True)\n"
        "time.sleep(600)\n"
    )
    parent = subprocess.Popen([sys.executable, "-c", program], stdout=subprocess.PIPE, text=True)
    child = int(parent.stdout.readline())
    parent.send_signal(signal.SIGKILL)
    parent.wait()
    for _ in range(400):  # up to 20 s on a loaded machine
        if not os.path.exists(f"/proc/{child}") or _zombie(child):
            break
        time.sleep(0.05)
    assert not os.path.exists(f"/proc/{child}") or _zombie(child)


def _zombie(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as stat:
            return stat.read().split(") ")[1].startswith("Z")
    except FileNotFoundError:
        return True


def test_no_child_is_forked_from_a_pool_worker():
    """verify report --all's workers (not daemonic in a ProcessPoolExecutor) keep to one core."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    from verify.report import simulation_process as module

    with ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("fork")) as pool:
        assert pool.submit(module._may_fork).result() is False
