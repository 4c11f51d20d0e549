"""Issue 10, section 6: the same inputs give byte-identical JSON, on a quiet or a busy machine.

Budgets count boxes, never seconds, and the timings are the only fields
``--no-timings`` leaves out, so ``verify check CASE --json --no-timings`` must
not change by a byte between runs, nor with two busy-loop processes beside it.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from verify.bounds import DEFAULT_BUDGET, compute_constants

CASE = "tayebi-thm2"  # a fast bundled case (about 2 s)
CHECK = [sys.executable, "-c", "from verify.cli import main; raise SystemExit(main())"]
BUSY = [sys.executable, "-c", "while True: pass"]


def _check_json(*extra: str) -> bytes:
    run = subprocess.run(
        [*CHECK, "check", CASE, "--json", "--no-timings", *extra],
        capture_output=True,
        timeout=300,
        check=False,
    )
    assert run.returncode in (0, 1), run.stderr.decode()
    return run.stdout


def test_check_json_is_byte_identical_quiet_and_under_load() -> None:
    first = _check_json()
    second = _check_json()
    assert first == second
    busy = [subprocess.Popen(BUSY) for _ in range(2)]
    try:
        loaded = _check_json()
    finally:
        for process in busy:
            process.kill()
            process.wait(timeout=30)
    assert loaded == first
    data = json.loads(first)
    assert "seconds" not in data and data["budget"] == DEFAULT_BUDGET
    assert all("seconds" not in b for b in data["constants"].values())
    assert data["constants"]["beta1"]["boxes"] > 0
    # the timings (and, with them, whether a constant was read from the cache) are the only
    # difference
    timed = json.loads(_check_json_with_timings())
    untimed = data
    assert "seconds" in timed
    timed.pop("seconds")
    for bound in timed["constants"].values():
        bound.pop("seconds")
        assert bound.pop("source") in ("computed", "cache")
    assert timed == untimed


def _check_json_with_timings() -> bytes:
    run = subprocess.run(
        [*CHECK, "check", CASE, "--json"], capture_output=True, timeout=300, check=False
    )
    return run.stdout


def test_budget_stop_is_flagged_and_reproducible(planar) -> None:
    """A constant stopped by its budget above tol says "budget", and stops at the same box."""
    runs = [compute_constants(planar(), names=["beta1"], tol=1e-12, budget=600) for _ in range(2)]
    first, second = (r["beta1"] for r in runs)
    assert first.stopped_by == "budget" and first.gap > 1e-12
    assert first.to_json(timings=False) == second.to_json(timings=False)
    assert first.boxes >= 600


@pytest.mark.parametrize("flag", ["0", "-3", "1.5", "many"])
def test_budget_option_rejects_non_counts(flag: str) -> None:
    run = subprocess.run(
        [*CHECK, "bounds", "planar2", "--budget", flag],
        capture_output=True,
        timeout=120,
        check=False,
    )
    assert run.returncode == 2 and b"--budget" in run.stderr


def test_bounds_json_without_timings_and_table_flags(planar) -> None:
    run = subprocess.run(
        [*CHECK, "bounds", "planar2", "--only", "beta1,l_g", "--budget", "300", "--tol", "1e-9"],
        capture_output=True,
        timeout=120,
        check=True,
    )
    assert b"budget (gap > tol)" in run.stdout
    run = subprocess.run(
        [*CHECK, "bounds", "planar2", "--only", "beta1", "--json", "--no-timings"],
        capture_output=True,
        timeout=120,
        check=True,
    )
    data = json.loads(run.stdout)
    assert "seconds" not in data["constants"]["beta1"]
    assert data["constants"]["beta1"]["stopped_by"] == "tolerance"


def test_case_constants_are_honestly_labelled() -> None:
    """l_c (Cauchy-Schwarz) and dw_d (dt sup |wdot_r|) are one-shot formulas, not refined to tol.

    Both used to say "tolerance" with gaps of 0.33 and 0.21; their lower ends were float
    samples, now the best sample evaluated in interval arithmetic.
    """
    from verify.case import load_case
    from verify.check import case_constants

    case = load_case("sadegh-scara")
    constants = case_constants(case, {"l_c", "dw_d"}, tol=1e-3)[0]
    for name in ("l_c", "dw_d"):
        bound = constants[name]
        assert bound.gap > 1e-3 and bound.stopped_by == "formula", name
        assert 0.0 < bound.lower <= bound.estimate <= bound.upper, name
    for name in ("sup_qd", "sup_qdd"):
        assert constants[name].stopped_by == "tolerance" and constants[name].gap <= 1e-3


def test_urdf_default_budget_is_the_graph_engines_and_its_stop_is_flagged() -> None:
    """A URDF arm's constants stop by the per-engine default budget, flagged as such."""
    from verify.bounds import GRAPH_BUDGET, default_budget
    from verify.cli.text import constants_table as _constants_table
    from verify.model import load_model

    puma = load_model("puma560-6")
    assert default_budget(puma) == GRAPH_BUDGET < DEFAULT_BUDGET
    constants = compute_constants(puma, names=["k_c"])
    k_c = constants["k_c"]
    # k_c of the six-joint PUMA does not reach 1e-3 in GRAPH_BUDGET boxes (gap 0.17,
    # benchmarks/README.md; beta2, used here before, now reaches the tolerance): the
    # stop must say budget, never tolerance
    assert k_c.stopped_by == "budget" and k_c.gap > 1e-3
    assert GRAPH_BUDGET <= k_c.boxes < 3 * GRAPH_BUDGET
    row = next(line for line in _constants_table(constants).splitlines() if "k_c" in line)
    assert "budget (gap > tol)" in row and "tolerance" not in row


def test_the_one_constant_functions_are_compute_constants_of_that_name() -> None:
    """``verify.bounds.l_g(model)`` is the same engine and default budget as
    ``compute_constants``: on a URDF arm the graph engine, not the sympy one."""
    from verify.bounds import l_g
    from verify.model import load_model

    puma = load_model("puma560-6")
    alone = l_g(puma)
    among = compute_constants(puma, names=["l_g"])["l_g"]
    for field in ("lower", "upper", "estimate", "boxes", "stopped_by", "method"):
        assert getattr(alone, field) == getattr(among, field), field
    assert "graph tapes" in alone.method


_KERNEL_SCRIPT = """
import json
import os
from verify.bounds import compute_constants
from verify.model import load_model
out = {}
for model, names, budget in (
    ("puma560-3", ["beta1", "beta2", "l_m"], 2000), ("puma560-6", ["l_g"], 300)
):
    for name, b in compute_constants(load_model(model), names=names, budget=budget).items():
        witness = {k: float(v).hex() for k, v in b.witness.items()}
        out[model + " " + name] = [b.lower.hex(), b.upper.hex(), b.estimate.hex(), witness]
print(json.dumps(out, sort_keys=True))
"""


def test_the_bounds_and_witnesses_are_the_same_on_every_openblas_kernel() -> None:
    """Bit for bit under OpenBLAS's default, Haswell and Prescott kernels.

    With LAPACK's eigenvalues and SciPy's L-BFGS-B the three gave three different
    witnesses and ends (in the last digits); no step of the bounds calls BLAS now
    (verify.bounds.branch, Determinism).  On a processor where a kernel is the default
    two of the runs coincide trivially, the third still differs from them."""
    outputs = set()
    for kernel in ("", "Haswell", "Prescott"):
        run = subprocess.run(
            [sys.executable, "-c", _KERNEL_SCRIPT],
            env={**os.environ, "OPENBLAS_CORETYPE": kernel, "VERIFY_NO_CACHE": "1"},
            capture_output=True,
            text=True,
            timeout=300,
            check=True,
        )
        outputs.add(run.stdout)
    assert len(outputs) == 1, outputs
