"""The private cache folder and the digest-checked compiled libraries."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import casadi as ca
import pytest

from verify import cache
from verify.errors import InputError
from verify.simulate.compiled import compile_functions

needs_gcc = pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")


@pytest.fixture
def home(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    return tmp_path


def test_cache_folders_are_created_private(home):
    folder = cache.cache_dir("simulate")
    assert folder == home / "xdg" / "verify" / "simulate"
    for path in (folder, folder.parent):
        assert (os.stat(path).st_mode & 0o777) == 0o700


def test_relative_xdg_is_ignored(home, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", "relative/cache")
    monkeypatch.setenv("HOME", str(home / "user"))
    assert cache.cache_dir() == home / "user" / ".cache" / "verify"


def test_group_writable_cache_is_refused(home):
    folder = home / "xdg" / "verify"
    folder.mkdir(parents=True)
    folder.chmod(0o777)
    with pytest.raises(InputError, match="writable by group or others"):
        cache.cache_dir("simulate")


def test_symlinked_cache_is_refused(home):
    (home / "elsewhere").mkdir(mode=0o700)
    (home / "xdg").mkdir()
    (home / "xdg" / "verify").symlink_to(home / "elsewhere")
    with pytest.raises(InputError, match="symbolic link"):
        cache.cache_dir()


def test_cache_of_another_user_is_refused(home, monkeypatch):
    cache.cache_dir()
    monkeypatch.setattr(os, "getuid", lambda: os.stat(home).st_uid + 1)
    with pytest.raises(InputError, match="not owned by the current user"):
        cache.cache_dir()


def test_digest_detects_a_changed_entry(home):
    entry = cache.cache_dir("x") / "entry.bin"
    entry.write_bytes(b"one")
    assert cache.read_verified(entry) is None  # no digest recorded yet
    cache.record_digest(entry)
    assert cache.read_verified(entry) == b"one"
    entry.write_bytes(b"two")
    assert cache.read_verified(entry) is None


def _double():
    x = ca.SX.sym("x", 2)
    return ca.Function("double_it", [x], [2 * x])


@needs_gcc
def test_tampered_library_is_rebuilt_and_its_constructor_never_runs(home):
    functions, how = compile_functions([_double()], "tamper")
    assert functions is not None and "rebuilt" not in how
    (library,) = (cache.cache_dir("simulate")).glob("tamper-*.so")
    marker = home / "constructor-ran"
    hostile = home / "hostile.c"
    hostile.write_text(
        "#include <stdio.h>\n"
        "__attribute__((constructor)) static void run(void) {"
        f' FILE *f = fopen("{marker}", "w"); if (f) fclose(f); }}\n'
    )
    subprocess.run(
        ["gcc", "-shared", "-fPIC", "-o", str(home / "hostile.so"), str(hostile)], check=True
    )
    shutil.copyfile(home / "hostile.so", library)
    # A fresh process: this one has the genuine library loaded already.
    script = (
        "import numpy as np, casadi as ca\n"
        "from verify.simulate.compiled import compile_functions\n"
        "x = ca.SX.sym('x', 2)\n"
        "fs, how = compile_functions([ca.Function('double_it', [x], [2 * x])], 'tamper')\n"
        "print(how)\n"
        "print(fs[0](np.array([1.0, 2.0]))[0].ravel().tolist())\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, check=True, env=os.environ
    )
    assert not marker.exists()
    assert "rebuilt" in done.stdout and "[2.0, 4.0]" in done.stdout
    assert cache.read_verified(library) is not None
    # The planted library does run its constructor when loaded: the check above could fail.
    subprocess.run(
        [sys.executable, "-c", f"import ctypes; ctypes.CDLL({str(home / 'hostile.so')!r})"],
        check=True,
    )
    assert marker.exists()


def test_one_switch_turns_every_cache_of_results_off(monkeypatch):
    from verify.bounds import cached

    monkeypatch.delenv("VERIFY_NO_CACHE")
    assert cache.enabled() and cached.disk_enabled()
    cached.disable()  # what --no-cache calls
    try:
        assert not cache.enabled() and not cached.disk_enabled()
    finally:
        cache.disable(False)
    assert cache.enabled()
    monkeypatch.setenv("VERIFY_NO_CACHE", "1")
    assert not cache.enabled() and not cached.disk_enabled()


def test_a_stored_value_is_read_back_and_one_that_does_not_decode_equal_is_not_stored(
    home, monkeypatch
):
    monkeypatch.delenv("VERIFY_NO_CACHE")
    calls = []

    def derive():
        calls.append(1)
        return (1.5, "a")

    def keep(encode, decode):
        parts = {"decoded as": decode.__name__}
        return cache.stored_value("values", parts, derive, encode, decode)

    # a tuple: stored as a JSON list, decoded back to the tuple
    for _ in range(2):
        assert keep(list, tuple) == (1.5, "a")
    assert len(calls) == 1
    [entry] = (home / "xdg" / "verify" / "values").glob("*.json")
    assert entry.stat().st_mode & 0o777 == 0o600
    assert cache.read_verified(entry) is not None
    # decoded as a list, not equal to the tuple derived: never stored, derived each time
    for _ in range(2):
        assert keep(list, list) == (1.5, "a")
    assert len(calls) == 3
    assert len(list((home / "xdg" / "verify" / "values").glob("*.json"))) == 1


def test_package_digest_names_the_modules_it_is_given():
    """A folder stands for its modules at every depth, sorted; no member for the whole package;
    the digest changes with the members and with the versions."""
    package = Path(cache.__file__).resolve().parent
    members = [*sorted((package / "bounds").rglob("*.py")), package / "case.py"]
    assert cache.package_digest("bounds", "case.py") == cache.source_digest(members)
    whole = cache.source_digest(sorted(package.rglob("*.py")), "1.0")
    assert cache.package_digest(versions=("1.0",)) == whole
    assert cache.package_digest() != whole
    assert cache.package_digest("case.py", "bounds") != cache.package_digest("bounds", "case.py")
