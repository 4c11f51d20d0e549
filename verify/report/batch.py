"""The reports of every bundled case (``verify report --all``), on a pool of worker processes.

The cases are independent, so they are built side by side, one worker process
per core.  What the reports say must not depend on how many workers there
are, nor what reaches the disk, so the plan is:

1. The cases are grouped by model file (model name and file bytes).  A group
   is built in one process, its cases in name order, exactly as the serial
   loop builds them: the property checks are run once per model and the
   constants computed for one case are reused by the next inside the
   command's session (:func:`verify.bounds.cached.session`); constants of
   different models never share an entry, so nothing crosses groups.
2. The groups go to a pool of :func:`workers` processes, the URDF models and
   the largest groups first (:func:`_groups`).  The pool forks this process
   after the report stage is imported, so the workers share its imports
   (sympy, CasADi, matplotlib, Jinja2, and the simulator and WeasyPrint when
   they are needed, imported before);
   the regressors and checked properties they need are in the user's cache
   (:func:`verify.properties.stored_regressor`).  With one worker (or one
   group) the groups are built here, in this process, by the same function.
3. Each worker writes a case's reports with :func:`write_html` and
   :func:`write_pdf` (atomically) into a private staging folder inside the
   destination folder and, once both are there, moves them into place
   (``os.replace``, atomic on one file system), HTML then PDF: a run of
   minutes shows each case's files as it finishes, and never one of a
   case's two files without the other.  A case that fails does not stop the
   others (of its model or not); when the run is over, the error of the first
   failed case in name order is raised, after every other case was written.
   What reaches the disk is so the same for any number of workers.  The
   staging folder is removed in every case (also on an interrupt), and one
   that a killed run left (SIGKILL) is removed by the next run on the same
   machine.
4. The memory a run may plan to allocate (``--max-memory``,
   :mod:`verify.resources`) is shared: each of ``k`` workers gets a ``k``-th
   of the limit, so that side by side they plan no more than one run may.
5. A worker's stages and bars go to this process through a queue and are
   shown by the command's :class:`~verify.progress.Progress`, so their lines
   are those of the serial loop, interleaved.  Every stage line names its
   case and its place, ``[k/N] case: stage`` (the bounds engine's own stages,
   "bound beta1", name no case), and each finished case says how many are
   left and, at the pace so far, about how long they will take
   (:class:`_Tally`: an estimate from the clock, shown, never computed on).

Exceptions cross the process boundary by pickling
(:meth:`verify.errors.VerifyError.__reduce__`).  Workers ignore SIGINT: an
interrupt is this process's to handle, and the pool is terminated on the
way out.
"""

from __future__ import annotations

import contextlib
import glob
import multiprocessing
import os
import re
import shutil
import signal
import socket
import tempfile
import threading
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

from verify.case import bundled_cases, load_case
from verify.errors import InputError, portable
from verify.model.files import file_sha256, read_toml
from verify.model.paths import resolve_beside
from verify.progress import REDRAW, Progress, Relay
from verify.report.build import build_report
from verify.report.cached import cached_properties
from verify.report.write import DEFAULT_FOLDER, write_html, write_pdf
from verify.resources import memory_limit, set_memory_limit, workers

__all__ = ["workers", "write_bundled_reports"]


_QUEUE: Any = None
"""The progress queue of a worker process (set by :func:`_start_worker`)."""


def _start_worker(queue: Any, memory: int) -> None:
    global _QUEUE
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _QUEUE = queue
    set_memory_limit(memory)


class _CaseProgress(Progress):
    """The progress of one case: every stage shown as ``[k/N] case: stage``."""

    def __init__(self, inner: Progress, case: str, place: int, total: int) -> None:
        super().__init__(quiet=True)
        self.inner = inner
        self.case = case
        self.label = f"[{place}/{total}] {case}: "

    def stage(self, name: str) -> None:
        # the report's own stages name their case already; the engine's ("bound beta1") do not
        own = name.removeprefix(f"{self.case}: ")
        self.inner.stage(self.label + own)

    def update(self, fraction: float, detail: str = "") -> None:
        self.inner.update(fraction, detail)


class _Tally:
    """Counts the finished cases and says, at the pace so far, about how long the rest take."""

    def __init__(self, total: int, progress: Progress) -> None:
        self.total = total
        self.progress = progress
        self.finished = 0
        self.started = time.monotonic()

    def __call__(self, case: str, place: int, failed: bool) -> None:
        self.finished += 1
        left = self.total - self.finished
        what = "failed (raised at the end)" if failed else "written"
        text = f"[{place}/{self.total}] {case}: {what}"
        if left:
            elapsed = time.monotonic() - self.started
            text += (
                f"; {left} to go, about {_duration(elapsed * left / self.finished)} at this pace"
            )
        self.progress.current = None  # a line of its own, whichever worker's stage was shown
        self.progress.stage(text)


def _duration(seconds: float) -> str:
    return f"{seconds:.0f} s" if seconds < 90 else f"{seconds / 60:.0f} min"


def _group_reports(
    names: Sequence[str],
    staging: str,
    folder: str,
    places: dict[str, int],
    simulate: bool | None,
    command: str | None,
    pdf: bool,
    progress: Progress | None = None,
    tally: Callable[[str, int, bool], None] | None = None,
) -> list[tuple[str, list[str] | BaseException]]:
    """Build the reports of one group's cases (one model) and write each into ``folder``.

    Each case's files are written in ``staging`` and moved into ``folder``
    as soon as both are there.  Returns ``(case, files)`` per case built, or
    ``(case, error)`` for a case that failed; the group goes on with its
    other cases.  ``places`` gives each case's place in name order (1-based)
    for the progress lines; ``tally`` is told of each finished case (in a
    worker, the parent's is, through the queue).
    """
    if progress is None:
        progress = Relay(_QUEUE) if _QUEUE is not None else Progress(quiet=True)
    if tally is None:

        def tally(case: str, place: int, failed: bool) -> None:
            _QUEUE.put(("finished", os.getpid(), case, place, failed))

    total = len(places)
    done: list[tuple[str, list[str] | BaseException]] = []
    checked: dict[tuple[str, str | None], Any] = {}
    for name in names:
        shown = _CaseProgress(progress, name, places[name], total)
        try:
            case = load_case(name)
            model = case.model
            # the model file's bytes and name: a case cannot change what its model's properties are
            key = (model.name, file_sha256(Path(model.path)) if model.path is not None else None)
            if key not in checked:
                shown.stage(f"property checks of {model.name}")
                checked[key] = cached_properties(model)
            properties, properties_cached = checked[key]
            report = build_report(
                case,
                simulate=simulate,
                command=command,
                properties=properties,
                properties_cached=properties_cached,
                progress=shown,
                printing=pdf,
            )
            staged = [write_html(report, Path(staging) / f"{name}.html")]
            if pdf:
                shown.stage("print the PDF")
                staged.append(write_pdf(report, Path(staging) / f"{name}.pdf"))
            files = []
            for path in staged:
                target = Path(folder) / path.name
                os.replace(path, target)
                files.append(str(target))
        except Exception as exc:  # handed to the parent, which raises it in name order
            done.append((name, exc if _QUEUE is None else portable(exc)))
            tally(name, places[name], True)
            continue
        done.append((name, files))
        tally(name, places[name], False)
    return done


def _model_file(path: Path) -> str:
    """The model file a case file names (resolved as the case reader resolves it)."""
    try:
        return str(resolve_beside(read_toml(path)["case"]["model"], path.parent).resolve())
    except (InputError, KeyError, TypeError, AttributeError):
        return str(path)  # a group of its own: building it reports what is wrong


def _graph_model(model_file: str) -> bool:
    """Whether a model file is a URDF or an overlay of one (its dynamics a CasADi graph)."""
    path = Path(model_file)
    if path.suffix.lower() == ".urdf":
        return True
    try:
        model = read_toml(path).get("model")
    except InputError:
        return False
    return isinstance(model, dict) and model.get("form") == "urdf"


def _groups(names: Sequence[str]) -> list[list[str]]:
    """The cases grouped by the model file they name (read from the case files, no model is
    built), in the order they are handed out: the URDF models first (their first report
    compiles their closed loops and certifies constants on a CasADi graph, minutes, and the
    longest piece of work started last would leave the other workers idle), then the largest
    groups, then by first case name."""
    cases = bundled_cases()
    groups: dict[str, list[str]] = {}
    for name in names:
        groups.setdefault(_model_file(cases[name]), []).append(name)
    order = sorted(groups, key=lambda f: (not _graph_model(f), -len(groups[f]), groups[f][0]))
    return [groups[f] for f in order]


class _WorkerProgress(threading.Thread):
    """Shows the workers' progress messages in this process until told to stop.

    This process never writes to the queue (a worker ended by an interrupt may hold its
    write lock); it polls it, and on :meth:`finish` reads what is left before it stops.
    """

    def __init__(self, queue: Any, progress: Progress, tally: _Tally | None = None) -> None:
        super().__init__(daemon=True)
        self.queue = queue
        self.progress = progress
        self.tally = tally
        self.done = threading.Event()
        self.drain = True

    def run(self) -> None:
        owner = None  # the worker whose stage is the one shown
        while not (self.done.is_set() and not self.drain):
            if not self.queue.empty():
                kind, worker, *what = self.queue.get()
                if kind == "stage":
                    if worker != owner:
                        # one line per stage of each worker, as one by one, even when two
                        # workers' stages have the same name ("bound beta1")
                        self.progress.current = None
                        owner = worker
                    self.progress.stage(*what)
                elif kind == "finished":
                    if self.tally is not None:
                        self.tally(*what)
                    owner = None
                elif worker == owner:
                    self.progress.update(*what)  # another worker's bar waits for its next stage
            elif self.done.is_set():
                return
            else:
                self.done.wait(REDRAW / 2)

    def finish(self, drain: bool) -> None:
        """Stop, after showing the messages left when ``drain`` (the workers all returned)."""
        self.drain = drain
        self.done.set()
        self.join()


def _pooled(
    groups: list[list[str]],
    count: int,
    where: tuple,
    options: tuple,
    progress: Progress,
    tally: _Tally,
) -> list[tuple[str, list[str] | BaseException]]:
    methods = multiprocessing.get_all_start_methods()
    # fork: the workers start with this process's imports; elsewhere the default method
    context = multiprocessing.get_context("fork" if "fork" in methods else None)
    simulate, _, pdf = options
    if context.get_start_method() == "fork":
        # imported once here rather than once per worker (a second each on a quiet machine)
        if simulate is not False:
            import verify.simulate  # noqa: F401
        if pdf:
            import weasyprint  # noqa: F401
    queue = context.SimpleQueue()
    before = set(multiprocessing.active_children())
    pool = ProcessPoolExecutor(
        count,
        mp_context=context,
        initializer=_start_worker,
        # the workers plan their allocations side by side: each gets its share of the limit
        initargs=(queue, memory_limit() // count),
    )
    shower = _WorkerProgress(queue, progress, tally)
    results: list[tuple[str, list[str] | BaseException]] = []
    try:
        jobs = [pool.submit(_group_reports, g, *where, *options) for g in groups]
        # with fork every worker is started at the first submission, before the thread that
        # shows their progress (a process is forked with its threads' locks as they are)
        shower.start()
        for job in jobs:
            results.extend(job.result())
    except BaseException:
        # an interrupt or a worker that died: the others are ended now, not waited for
        pool.shutdown(wait=False, cancel_futures=True)
        ended = set(multiprocessing.active_children()) - before
        for process in ended:
            process.terminate()
        for process in ended:
            process.join(5)  # reaped here, not left to the exit of this process
        if shower.is_alive():
            shower.finish(drain=False)
        raise
    pool.shutdown()
    shower.finish(drain=True)
    return results


def _staging_prefix() -> str:
    # the host too: on a shared file system another machine's process ids are not ours
    host = re.sub(r"[^A-Za-z0-9.-]", "_", socket.gethostname())
    return f".verify-all-{host}-"


def _sweep(folder: Path) -> None:
    """Remove the staging folders this machine's ``--all`` runs left in ``folder`` when they
    were killed (SIGKILL, a power cut): those whose process no longer exists."""
    prefix = _staging_prefix()
    for stale in folder.glob(f"{glob.escape(prefix)}*"):
        pid = stale.name[len(prefix) :].split("-", 1)[0]
        if not pid.isdigit() or not stale.is_dir():
            continue
        try:
            os.kill(int(pid), 0)
        except ProcessLookupError:
            shutil.rmtree(stale, ignore_errors=True)
        except OSError:
            pass  # alive, someone else's


def write_bundled_reports(
    folder: str | os.PathLike[str] = DEFAULT_FOLDER,
    *,
    simulate: bool | None = None,
    command: str | None = None,
    pdf: bool = True,
    progress: Progress | None = None,
    cases: Sequence[str] | None = None,
    processes: int | None = None,
) -> list[Path]:
    """Regenerate the reports of every bundled case, on a pool of worker processes.

    The cases of one model (the four Tayebi cases share ``planar2``) share
    its property checks, which depend on the model alone: they are run once
    per model file.  See the module docstring for how the work is shared
    out; the reports are the same for any number of processes.

    Parameters
    ----------
    folder : path
        Default ``reports/`` of the current directory.
    simulate : bool, optional
        As for :func:`build_report` (default: the cases with a ``[simulation]`` table).
    command : str, optional
        The command line recorded in each report.
    pdf : bool
        Write the PDF beside the HTML (default True).
    progress : verify.progress.Progress, optional
        Where each case's stages are shown.
    cases : sequence of str, optional
        Bundled case names (default: all of :func:`verify.case.bundled_cases`).
    processes : int, optional
        Worker processes (default :func:`workers`, the cores this process may
        use; never more than there are groups of cases).  1 builds every case
        in this process.

    Returns
    -------
    list of pathlib.Path
        The files written, HTML then PDF for each case in name order.

    Raises
    ------
    InputError
        The error of the first case, in name order, that failed, once every
        other case is written; also when the folder cannot be written.
    """
    progress = Progress(quiet=True) if progress is None else progress
    folder = Path(folder)
    names = sorted(bundled_cases() if cases is None else cases)
    groups = _groups(names)
    count = min(len(groups), workers() if processes is None else max(1, int(processes)))
    made = not folder.exists()
    try:
        folder.mkdir(parents=True, exist_ok=True)
        _sweep(folder)
        staging = tempfile.mkdtemp(prefix=f"{_staging_prefix()}{os.getpid()}-", dir=folder)
    except OSError as exc:
        raise InputError(str(folder), "--all", f"cannot write: {exc.strerror or exc}") from None
    options = (simulate, command, pdf)
    where = (staging, str(folder), {name: k + 1 for k, name in enumerate(names)})
    tally = _Tally(len(names), progress)
    try:
        if count <= 1:
            results = [
                r for g in groups for r in _group_reports(g, *where, *options, progress, tally)
            ]
        else:
            results = _pooled(groups, count, where, options, progress, tally)
        by_case = dict(results)
        written = [
            Path(f) for name in names if isinstance(by_case[name], list) for f in by_case[name]
        ]
        failed = [by_case[name] for name in names if isinstance(by_case[name], BaseException)]
        if failed:
            raise failed[0]
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        if made:
            with contextlib.suppress(OSError):
                folder.rmdir()  # nothing written (else not empty): the folder this call made goes
        raise
    shutil.rmtree(staging, ignore_errors=True)
    return written
