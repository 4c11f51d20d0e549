"""Executors: serial, and a two-worker Dask LocalCluster giving byte-identical results.

The cluster is started once for the module (about 3 s on the 2-core machine)
and its worker processes must be gone when it is closed; the only child a
closed cluster may leave is multiprocessing's resource tracker, which
Python starts once per process and keeps until the process exits.
"""

from __future__ import annotations

import functools
import json
import re
import subprocess
import sys
import time

import numpy as np
import psutil
import pytest

from verify import cli
from verify.bounds import Envelope, compute_constants
from verify.bounds.executor import DaskExecutor, SerialExecutor, open_executor
from verify.errors import InputError

NAMES = ("beta1", "beta2", "l_m", "g_m", "l_g", "k_c")


def _noisy(seed: int, size: int) -> bytes:
    """A pure function whose floats depend on every bit of the computation."""
    x = np.random.default_rng(seed).standard_normal(size)
    return (np.sin(x) @ np.exp(-np.outer(x, x)) / 3.0).tobytes()


def _fails(x: int) -> int:
    if x in (2, 4):
        # item 4 fails first in time; item 2 is the first failure in item order
        if x == 2:
            time.sleep(0.3)
        raise ValueError(f"item {x} fails")
    return x


def _children() -> set[int]:
    return {
        p.pid
        for p in psutil.Process().children(recursive=True)
        if "multiprocessing.resource_tracker" not in " ".join(p.cmdline())
    }


@pytest.fixture(scope="module")
def cluster():
    before = _children()
    with open_executor(workers=2) as executor:
        yield executor
    assert _children() <= before, "worker processes left behind"


def test_serial_map_in_item_order():
    assert SerialExecutor().map(functools.partial(pow, 2), [3, 0, 1]) == [8, 1, 2]


def test_no_options_give_serial_without_importing_dask():
    code = (
        "import sys\n"
        "from verify.bounds.executor import open_executor, SerialExecutor\n"
        "with open_executor(None, None) as e:\n"
        "    assert isinstance(e, SerialExecutor)\n"
        "import verify.cli, verify.bounds\n"
        "print(sorted(m for m in sys.modules if m.split('.')[0] in ('dask', 'distributed')))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


@pytest.mark.parametrize(
    ("workers", "scheduler", "field"),
    [(0, None, "--workers"), (2, "tcp://127.0.0.1:8786", "--workers"), (10**9, None, "--workers")],
)
def test_bad_requests_are_input_errors(workers, scheduler, field):
    with pytest.raises(InputError) as info, open_executor(workers, scheduler):
        pass
    assert info.value.field == field


def test_missing_dask_is_one_line_exit_2(monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed -> ImportError
    with pytest.raises(InputError, match=r"verify\[dask\]"), open_executor(workers=2):
        pass
    code = cli.main(["bounds", "planar2", "--workers", "2", "--only", "l_g"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert err == [
        "verify: error: <command line>: --workers: needs Dask, an optional extra: "
        "pip install 'verify[dask]'"
    ]


def test_workers_and_scheduler_exclude_each_other(capsys):
    with pytest.raises(SystemExit) as info:
        cli.main(["bounds", "planar2", "--workers", "2", "--scheduler", "tcp://127.0.0.1:1"])
    assert info.value.code == 2
    assert "not allowed with argument" in capsys.readouterr().err


def test_help_states_the_exit_codes(capsys):
    with pytest.raises(SystemExit):
        cli.main(["bounds", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "--workers N" in text and "--scheduler ADDRESS" in text
    assert "2 bad input" in text and "without Dask installed" in text


def test_cluster_map_is_byte_identical_to_serial(cluster):
    assert isinstance(cluster, DaskExecutor) and cluster.workers == 2
    items = list(range(24))
    fn = functools.partial(_noisy, size=64)
    assert cluster.map(fn, items) == SerialExecutor().map(fn, items)
    assert cluster.map(fn, []) == []


def test_cluster_reraises_the_first_failure_in_item_order(cluster):
    with pytest.raises(ValueError, match="item 2 fails"):
        cluster.map(_fails, range(5))
    with pytest.raises(ValueError, match="item 2 fails"):
        SerialExecutor().map(_fails, range(5))


def test_constants_on_two_workers_are_those_of_serial(cluster, bundled):
    model = bundled("planar2")
    envelope = Envelope.from_model(model)
    serial = compute_constants(model, envelope, NAMES, tol=1e-3)
    seen = []
    spread = compute_constants(
        model, envelope, NAMES, tol=1e-3, executor=cluster, progress=lambda *a: seen.append(a[0])
    )
    # progress names each constant, in order (once per constant, or at every step)
    assert list(spread) == list(NAMES) and list(dict.fromkeys(seen)) == list(NAMES)

    def text(bounds):
        return json.dumps({k: b.to_json(timings=False) for k, b in bounds.items()})

    assert text(spread) == text(serial)


def test_existing_scheduler_by_address(cluster):
    address = cluster.client.scheduler.address
    with open_executor(scheduler=address) as remote:
        assert isinstance(remote, DaskExecutor)
        assert remote.map(functools.partial(_noisy, size=8), [1, 2]) == [
            _noisy(1, 8),
            _noisy(2, 8),
        ]
    # closing a client of an existing cluster leaves the cluster running
    assert cluster.map(_fails, [0, 1]) == [0, 1]


def test_scheduler_with_other_versions_refused(cluster, monkeypatch):
    import verify

    real = verify.__version__
    # the workers import their own verify; only this process's version is changed
    monkeypatch.setattr(verify, "__version__", "0.0.0-other")
    with (
        pytest.raises(InputError, match=re.escape(f"verify {real} (here 0.0.0-other)")),
        open_executor(scheduler=cluster.client.scheduler.address),
    ):
        pass


def test_cli_workers_json_equals_serial(cluster, capsys):
    address = cluster.client.scheduler.address
    args = ["bounds", "planar2", "--only", "l_g,g_m", "--json", "--no-timings"]
    assert cli.main(args) == 0
    serial = capsys.readouterr().out
    assert cli.main([*args, "--scheduler", address]) == 0
    assert capsys.readouterr().out == serial


def test_urdf_constants_as_tasks_and_as_batches_are_those_of_serial(cluster):
    """Several constants of a URDF arm run as one task each, one alone in shared batches."""
    from verify.model import load_model

    model = load_model("puma560-6")
    names = ["g_m", "l_g", "beta1", "beta2", "g_m_paper"]  # g_m_paper's witness names an entry
    serial = compute_constants(model, None, names, budget=600)
    seen = []
    tasks = compute_constants(
        model, None, names, budget=600, executor=cluster, progress=lambda *a: seen.append(a)
    )
    batches = compute_constants(model, None, ["g_m"], budget=600, executor=cluster)
    pivots = compute_constants(model, None, ["beta2"], budget=600, executor=cluster)

    def text(bounds):
        return json.dumps({k: b.to_json(timings=False) for k, b in bounds.items()})

    assert list(tasks) == names and text(tasks) == text(serial)
    assert [a[0] for a in seen] == names and all(a[1] == 1.0 for a in seen)
    assert text(batches) == text({"g_m": serial["g_m"]})
    assert text(pivots) == text({"beta2": serial["beta2"]})  # the pivots' boxes, shared


def test_constant_cut_to_one_period_on_two_workers_is_that_of_serial(cluster, bundled):
    """The UR5's l_m, searched over one period of five joints, as batches on two workers."""
    model = bundled("ur5")
    serial = compute_constants(model, None, ["l_m"], budget=300)
    shared = compute_constants(model, None, ["l_m"], budget=300, executor=cluster)
    assert serial["l_m"].boxes > 0
    assert json.dumps(shared["l_m"].to_json(timings=False)) == json.dumps(
        serial["l_m"].to_json(timings=False)
    )
