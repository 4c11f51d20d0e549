"""CasADi Functions compiled to C with gcc, cached by hash, called through ctypes.

CasADi's code generator turns the per-trial integrator (an RK4 step
accumulated over the grid with ``Function.mapaccum``) into plain C; gcc
compiles it into a shared library kept in the user's private cache folder
(:func:`verify.cache.cache_dir`, ``simulate/``), named by the SHA-256 of the
generated source, the compiler flags, the compiler's version and the
processor ``-march=native`` stands for, so the same closed loop is compiled
once per user and kind of machine (a cache in a home folder shared by
machines of different processors never loads code built for another).

The code's rounding does not depend on the processor: no flag lets gcc fuse
a multiplication and an addition (``-ffp-contract=off``) or reorder
floating-point operations, so SSE2, AVX2 and AVX-512 machines compute the same
doubles in the same order, as CasADi's virtual machine does.  (The math
library's exp, sin, ... are glibc's, which picks its own variant per
processor at run time.)

Loading runs code (a library's constructors run at ``dlopen``), so nothing
is loaded that this module did not build: the digest of the library's
bytes is recorded when it is built (:func:`verify.cache.record_digest`),
and before loading the bytes are read once, compared with it, and the
library is loaded from an anonymous in-memory copy of exactly those bytes
(``memfd_create``), so a file swapped in after the check is never mapped.
A library that does not match (corrupt, partly written, replaced) is
rebuilt.

The fast path's library is called through :mod:`ctypes` with numpy buffers,
not through ``casadi.external``: CasADi's own call converts every numpy
input element by element, which for a 3000-step trial costs more than the
integration.  A dense CasADi matrix of shape (r, c) is stored column by
column, which is the memory layout of a C-contiguous numpy array of shape
(c, r): inputs and outputs are exchanged in that "one row per column"
layout.  Each call has its own work arrays, so the main run and the
half-step run may call one library from two threads (ctypes releases the
GIL for the call).

CVODES calls its right-hand side and Jacobian from inside CasADi, tens of
thousands of times per trial: :func:`compile_external` builds and checks a
library the same way and opens its checked in-memory copy with
``casadi.external``.  CasADi insists on a name ending in ``.so``, which
``/proc/self/fd/N`` is not, so it opens a symbolic link to that copy made
for the moment in a private scratch folder of the cache; ``dlopen`` finds
the copy already mapped (same file) and returns it.

When gcc is missing or fails, both return None and the caller evaluates
the same Functions in CasADi's virtual machine.
"""

from __future__ import annotations

import ctypes
import functools
import hashlib
import os
import re
import shutil
import subprocess
import tempfile
from collections.abc import Sequence
from pathlib import Path

import casadi as ca
import numpy as np

from verify import cache
from verify.atomic import PRIVATE, atomic_write

__all__ = [
    "PORTABLE_FLAGS",
    "CompiledFunction",
    "cache_dir",
    "compile_external",
    "compile_functions",
]

_FLAGS = ("-O3", "-march=native", "-ffp-contract=off", "-fPIC", "-shared", "-fvisibility=hidden")
"""Flags of the fast path: ``-march=native`` for speed (the UR5's trials: 6.1 s, 7.6 s at
``-O2`` for any x86-64) but no fused multiply-adds, which would round differently on
machines with FMA and without (the UR5's last Lyapunov-like value moved by 1e-4 relative
with them: its stiction chatter amplifies a last bit); they cost 3-5% here."""

PORTABLE_FLAGS = ("-O1", "-ffp-contract=off", "-fPIC", "-shared", "-fvisibility=hidden")
"""Flags for CVODES's right-hand side and Jacobian: the same doubles as :data:`_FLAGS` give
(neither fuses), for code whose speed matters less than its compilation: CVODES's step
control turns a last-bit difference into one of the size of its tolerance (tayebi-thm1's
position deviation read 5.0e-9 with FMA, 6.5e-9 without), and ``-O1`` runs it as fast as
``-O3`` here and compiles the UR5's in 9 s instead of 12."""
# Exported entry points keep default visibility; every helper of the generated
# file becomes hidden, so calls to them are direct (inlinable) instead of via the PLT.
_DEFINES = ("-DGCC_HASCLASSVISIBILITY",)

_c_double_p = ctypes.POINTER(ctypes.c_double)

LIBRARY_MODE = 0o700
"""Mode of a compiled library in the cache: the owner's only, like the cache folder."""


def cache_dir() -> Path:
    """Folder of the compiled libraries (``simulate/`` of :func:`verify.cache.cache_dir`)."""
    return cache.cache_dir("simulate")


_LOADED: dict[str, tuple[ctypes.CDLL, str]] = {}
"""Libraries loaded in this process, and the path they were loaded from, by the digest of
their bytes."""


def _load(data: bytes, library: Path) -> tuple[ctypes.CDLL, str]:
    """Load the library from the checked bytes ``data`` (not from the path, which may change).

    Returns the loaded library and the path it was opened by: a later ``dlopen`` of that
    path (``casadi.external``) gets the same mapping.
    """
    digest = hashlib.sha256(data).hexdigest()
    if digest in _LOADED:
        return _LOADED[digest]
    if not hasattr(os, "memfd_create"):
        path = str(library)
    else:
        # The descriptor stays open: dlopen identifies a library by its path first, and a
        # closed descriptor's number (hence its /proc path) would be reused by the next one.
        fd = os.memfd_create(library.name)
        view = memoryview(data)
        while view:
            view = view[os.write(fd, view) :]
        path = f"/proc/self/fd/{fd}"
    _LOADED[digest] = (ctypes.CDLL(path), path)
    return _LOADED[digest]


def _build(compiler: str, flags: Sequence[str], source: str, library: Path) -> str | None:
    """Compile ``source`` into ``library`` and record its digest; the error text on failure.

    gcc writes its output under a name of its own; it does so in a private
    scratch folder inside the cache folder, and the finished bytes are put
    in place by the one atomic writer (:func:`verify.atomic.atomic_write`)
    after their digest is recorded, so no reader sees a half-written
    library or one without its digest.
    """
    folder = library.parent
    c_file = folder / f"{library.stem}.c"
    atomic_write(c_file, source.encode(), mode=PRIVATE, field=cache.FIELD)
    with tempfile.TemporaryDirectory(prefix=f".{library.stem}.", dir=folder) as scratch:
        built = Path(scratch) / library.name
        done = subprocess.run(
            [compiler, *flags, "-o", str(built), str(c_file), "-lm"],
            capture_output=True,
            text=True,
            check=False,
        )
        if done.returncode != 0:
            return done.stderr.strip()[:500] or f"exit status {done.returncode}"
        data = built.read_bytes()
        cache.record_digest(library, built)
    atomic_write(library, data, mode=LIBRARY_MODE, field=cache.FIELD)
    return None


class CompiledFunction:
    """One function of a compiled library, called with numpy arrays.

    Parameters
    ----------
    library : ctypes.CDLL
    function : casadi.Function
        The function that was generated (for its name and dense shapes).
    """

    def __init__(self, library: ctypes.CDLL, function: ca.Function) -> None:
        name = function.name()
        self.name = name
        self._entry = getattr(library, name)
        self._entry.argtypes = [ctypes.c_void_p] * 4 + [ctypes.c_int]
        self._entry.restype = ctypes.c_int
        sizes = [ctypes.c_longlong() for _ in range(4)]
        work = getattr(library, f"{name}_work")
        work(*[ctypes.byref(s) for s in sizes])
        self._sizes = tuple(max(s.value, 1) for s in sizes)
        self.in_shapes = [
            (function.size2_in(i), function.size1_in(i)) for i in range(function.n_in())
        ]
        self.out_shapes = [
            (function.size2_out(i), function.size1_out(i)) for i in range(function.n_out())
        ]

    def __call__(self, *inputs: np.ndarray) -> list[np.ndarray]:
        """Evaluate; inputs and outputs in the (columns, rows) layout described above.

        The work arrays are this call's own (a few hundred kB at most, against
        milliseconds of computing), so calls from several threads do not share them.
        """
        n_arg, n_res, n_iw, n_w = self._sizes
        arguments = (_c_double_p * n_arg)()
        results = (_c_double_p * n_res)()
        keep = []
        for i, (value, shape) in enumerate(zip(inputs, self.in_shapes, strict=True)):
            array = np.ascontiguousarray(value, dtype=float)
            if array.size != shape[0] * shape[1]:
                raise ValueError(f"{self.name}: input {i} has {array.size} values, needs {shape}")
            keep.append(array)
            arguments[i] = array.ctypes.data_as(_c_double_p)
        outputs = [np.empty(shape) for shape in self.out_shapes]
        for i, array in enumerate(outputs):
            results[i] = array.ctypes.data_as(_c_double_p)
        work = np.zeros(n_w)
        status = self._entry(arguments, results, (ctypes.c_longlong * n_iw)(), work.ctypes.data, 0)
        if status != 0:
            raise RuntimeError(f"{self.name}: evaluation failed with status {status}")
        return outputs


@functools.cache
def _compiler_version(compiler: str) -> str:
    done = subprocess.run([compiler, "--version"], capture_output=True, text=True, check=False)
    return done.stdout.splitlines()[0] if done.stdout else ""


@functools.cache
def _native_target(compiler: str) -> str:
    """What ``-march=native`` means on this machine: the target options gcc resolves it to
    (every ISA extension on or off), or, from another compiler, the processor's flags."""
    done = subprocess.run(
        [compiler, "-march=native", "-Q", "--help=target"],
        capture_output=True,
        text=True,
        check=False,
    )
    if done.returncode == 0 and done.stdout:
        return done.stdout
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as info:
            return next((line for line in info if line.startswith("flags")), "")
    except OSError:
        return ""


def compile_functions(
    functions: Sequence[ca.Function], stem: str
) -> tuple[list[CompiledFunction], str] | tuple[None, str]:
    """Generate C for ``functions``, compile it (or reuse the cached library) and load it.

    Parameters
    ----------
    functions : sequence of casadi.Function
        Functions with distinct names; all inputs and outputs dense.
    stem : str
        Prefix of the generated file's name (for humans reading the cache).

    Returns
    -------
    (list of CompiledFunction, str) or (None, str)
        The loaded functions and a description of the compilation, or None
        and the reason when no C compiler could be used.
    """
    loaded, how = _library(functions, stem)
    if loaded is None:
        return None, how
    return [CompiledFunction(loaded[0], f) for f in functions], how


def compile_external(
    functions: Sequence[ca.Function], stem: str, flags: Sequence[str] = _FLAGS
) -> tuple[ca.Function | None, str]:
    """Compile ``functions`` as :func:`compile_functions` does; the first as a CasADi function.

    CasADi evaluates the returned ``casadi.external`` itself (inside an
    integrator, say).  A function ``jac_<name>`` compiled beside
    ``<name>`` (``Function.jacobian()``) is the Jacobian CasADi then uses.

    Returns
    -------
    (casadi.Function, str) or (None, str)
        The external function and a description of the compilation, or
        None and the reason when no C compiler could be used.
    """
    loaded, how = _library(functions, stem, flags)
    if loaded is None:
        return None, how
    name = functions[0].name()
    with tempfile.TemporaryDirectory(prefix=f".{name}.", dir=cache_dir()) as scratch:
        link = Path(scratch) / f"{name}.so"
        link.symlink_to(loaded[1])
        return ca.external(name, str(link)), how


def _library(
    functions: Sequence[ca.Function], stem: str, flags: Sequence[str] = _FLAGS
) -> tuple[tuple[ctypes.CDLL, str] | None, str]:
    """The loaded library of ``functions`` and its path, or None; with the description."""
    compiler = shutil.which("gcc") or shutil.which("cc")
    if compiler is None:
        return None, "no C compiler found"
    stem = re.sub(r"\W", "_", stem)
    if not stem[:1].isalpha():
        stem = f"f_{stem}"
    generator = ca.CodeGenerator(f"{stem}.c", {"with_header": False})
    for function in functions:
        generator.add(function)
    source = generator.dump()
    how = f"{Path(compiler).name} {' '.join(flags)}"
    flags = (*flags, *_DEFINES)
    parts = [source, " ".join(flags), _compiler_version(compiler)]
    if "-march=native" in flags:
        parts.append(_native_target(compiler))
    key = hashlib.sha256("\n".join(parts).encode()).hexdigest()[:24]
    library = cache_dir() / f"{stem}-{key}.so"
    how += f", cached {library}"
    data = cache.read_verified(library)
    if data is None:
        if library.exists() or os.path.lexists(library):
            how += " (rebuilt: the cached library did not match its recorded digest)"
        error = _build(compiler, flags, source, library)
        if error is not None:
            return None, f"C compilation failed: {error}"
        data = cache.read_verified(library)
        if data is None:
            return None, f"the library just built in {library.parent} does not match its digest"
    return _load(data, library), how
