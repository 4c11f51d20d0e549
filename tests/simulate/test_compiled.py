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
