"""The compiled libraries: written by the one atomic writer, private, digest-checked, no debris."""

from __future__ import annotations

import os
import shutil

import casadi as ca
import numpy as np
import pytest

import verify.simulate.compiled as compiled
from verify import cache
from verify.errors import InputError

needs_gcc = pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")


@pytest.fixture
def folder(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    return cache.cache_dir("simulate")


def _triple():
    x = ca.SX.sym("x", 2)
    return ca.Function("triple_it", [x], [3 * x])


@needs_gcc
def test_a_built_library_is_private_verified_and_leaves_nothing_else(folder):
    functions, how = compiled.compile_functions([_triple()], "atomic")
    assert functions is not None, how
    np.testing.assert_array_equal(functions[0](np.array([1.0, -2.0]))[0].ravel(), [3.0, -6.0])
    (library,) = folder.glob("atomic-*.so")
    assert os.stat(library).st_mode & 0o777 == compiled.LIBRARY_MODE == 0o700
    assert cache.read_verified(library) is not None
    # the source, the library and its digest: no scratch folder or temporary file is left
    expected = {f"{library.stem}.c", library.name, cache.digest_path(library).name}
    assert {p.name for p in folder.iterdir()} == expected


@needs_gcc
def test_a_failed_write_leaves_no_library_and_no_scratch(folder, monkeypatch):
    def refuse(path, content, **options):
        if str(path).endswith(".so"):
            raise InputError(str(path), cache.FIELD, "cannot write: no space left on device")
        return real(path, content, **options)

    real = compiled.atomic_write
    monkeypatch.setattr(compiled, "atomic_write", refuse)
    with pytest.raises(InputError, match="no space left"):
        compiled.compile_functions([_triple()], "refused")
    assert not list(folder.glob("*.so")) and not [p for p in folder.iterdir() if p.is_dir()]


def _curved():
    x, p = ca.SX.sym("x", 2), ca.SX.sym("p")
    y = ca.vertcat(ca.sin(x[0]) * x[1] * p, x[0] ** 2 + ca.exp(-p * x[1]))
    return ca.Function("curved", [x, p], [y], ["x", "p"], ["y"])


@needs_gcc
def test_an_external_function_brings_its_compiled_jacobian_and_leaves_no_link(folder):
    f = _curved()
    external, how = compiled.compile_external(
        [f, f.jacobian()], "external", compiled.PORTABLE_FLAGS
    )
    assert external is not None, how
    assert "-ffp-contract=off" in how and "-march=native" not in how
    jacobian = external.jacobian()
    # CasADi found jac_curved in the library: no finite differences, no virtual machine
    assert jacobian.name() == "jac_curved" and jacobian.class_name() == "External"
    rng = np.random.default_rng(7)
    for _ in range(5):
        x, p = rng.normal(size=2), float(rng.normal())
        # the same operations in C as in CasADi's virtual machine: a few ulps apart at most
        np.testing.assert_allclose(external(x, p), f(x, p), rtol=4 * np.finfo(float).eps)
        for ours, theirs in zip(jacobian(x, p, 0), f.jacobian()(x, p, 0), strict=True):
            np.testing.assert_allclose(ours, theirs, rtol=4 * np.finfo(float).eps, atol=1e-300)
    (library,) = folder.glob("external-*.so")
    expected = {f"{library.stem}.c", library.name, cache.digest_path(library).name}
    assert {p.name for p in folder.iterdir()} == expected  # the scratch link is gone


@needs_gcc
def test_one_library_called_from_two_threads_gives_each_its_own_answer(folder):
    import threading

    x = ca.SX.sym("x", 3)
    step = ca.Function("step_it", [x], [ca.vertcat(x[1], -ca.sin(x[0]), x[0] * x[2])])
    functions, how = compiled.compile_functions([step.mapaccum("walk", 20_000)], "threads")
    assert functions is not None, how
    (walk,) = functions
    starts = [np.array([0.1 * k, 0.2, 1.0]) for k in range(8)]
    alone = [walk(s)[0] for s in starts]
    together: dict[int, np.ndarray] = {}

    def run(k):
        together[k] = walk(starts[k])[0]

    threads = [threading.Thread(target=run, args=(k,)) for k in range(len(starts))]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    for k, expected in enumerate(alone):
        np.testing.assert_array_equal(together[k], expected)


@needs_gcc
def test_a_library_built_for_another_processor_is_not_loaded(folder, monkeypatch):
    # a home folder shared by machines of different processors: code built with
    # -march=native on one may use instructions another has not (SIGILL), so each builds its own
    functions, _ = compiled.compile_functions([_triple()], "target")
    assert functions is not None
    (mine,) = folder.glob("target-*.so")
    monkeypatch.setattr(compiled, "_native_target", lambda compiler: "-march= other")
    functions, how = compiled.compile_functions([_triple()], "target")
    assert functions is not None
    built = set(folder.glob("target-*.so"))
    assert len(built) == 2 and mine in built and str(mine) not in how


def _product_plus():
    a, b, c = ca.SX.sym("a"), ca.SX.sym("b"), ca.SX.sym("c")
    return ca.Function("product_plus", [a, b, c], [a * b + c])


# (1 + 2^-30)(1 - 2^-30) - 1 is -2^-60 exactly, which a fused multiply-add keeps; rounded
# after the product it is 0, as every processor and CasADi's virtual machine compute it
_FUSED_APART = (1 + 2.0**-30, 1 - 2.0**-30, -1.0)


@needs_gcc
def test_compiled_code_rounds_a_product_before_adding_as_every_processor_does(folder):
    function = _product_plus()
    assert float(function(*_FUSED_APART)) == 0.0
    (compiled_function,), _ = compiled.compile_functions([function], "fused")
    value = compiled_function(*(np.array([v]) for v in _FUSED_APART))[0]
    assert float(value.ravel()[0]) == 0.0


def test_a_compiler_that_cannot_say_its_target_is_keyed_by_the_processors_flags(monkeypatch):
    import subprocess

    failed = subprocess.CompletedProcess([], 1, stdout="", stderr="unknown option -Q")
    monkeypatch.setattr(compiled.subprocess, "run", lambda *a, **k: failed)
    target = compiled._native_target.__wrapped__("clang")
    with open("/proc/cpuinfo", encoding="utf-8") as info:
        flags = next((line for line in info if line.startswith("flags")), "")
    assert target == flags
