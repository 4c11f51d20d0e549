"""Fixtures of the report tests: checked cases built once, external tools, a headless browser.

The checks of a case take seconds, so each case is checked once per test
session and the reports are built from those results.  The browser and
the PDF tools are Debian's packages (``.ci/run`` installs them); a machine
without them skips those tests with the reason, except under CI, where a
missing tool fails the test instead of hiding it.
"""

from __future__ import annotations

import fcntl
import functools
import json
import os
import select
import shutil
import subprocess
import time
from pathlib import Path

import pytest

from verify.case import load_case
from verify.check import check_case
from verify.properties import check_properties
from verify.report import build_report

CASES = ("bouakrif-puma560", "tayebi-thm2")


class UserCache:
    """The user's cache switched on, in a temporary folder (:attr:`root`), and a counter of
    the calls of functions that compute what it keeps (:meth:`count`)."""

    def __init__(self, root: Path, monkeypatch) -> None:
        self.root = root
        self._monkeypatch = monkeypatch

    def count(self, owner, name: str) -> list:
        """Record the first argument of every call of ``owner.name`` (patched for the test)."""
        calls = []
        original = getattr(owner, name)

        def counting(first, *rest, **options):
            calls.append(first)
            return original(first, *rest, **options)

        self._monkeypatch.setattr(owner, name, counting)
        return calls


@pytest.fixture
def user_cache(tmp_path, monkeypatch) -> UserCache:
    """The constants, drawing and property caches on, in ``tmp_path/xdg/verify``."""
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    monkeypatch.delenv("VERIFY_NO_CACHE")
    return UserCache(tmp_path / "xdg" / "verify", monkeypatch)


def _missing(message: str) -> None:
    if os.environ.get("CI") == "true":
        pytest.fail(f"{message}, and CI must run this test")
    pytest.skip(message)


def _require(tool: str) -> str:
    """The path of an executable; skip without it (fail under CI)."""
    path = shutil.which(tool)
    if path is None:
        _missing(f"{tool} is not installed (Debian: see .ci/run)")
    return path


@pytest.fixture
def pdf_tools() -> tuple[str, str]:
    """``(pdftotext, pdftoppm)``, once WeasyPrint is known to load its system libraries."""
    try:
        import weasyprint  # noqa: F401
    except OSError as exc:
        _missing(f"WeasyPrint cannot load its system libraries (Debian: see .ci/run): {exc}")
    return _require("pdftotext"), _require("pdftoppm")


@functools.cache
def _checked(name: str):
    case = load_case(name)
    return case, check_case(case), check_properties(case.model)


def _report_of(name: str, **options):
    case, check, properties = _checked(name)
    options.setdefault("simulate", False)
    return build_report(case, check=check, properties=properties, **options)


@pytest.fixture(scope="session")
def checked():
    """Function: bundled case name -> ``(case, check, properties)``, each computed once."""
    return _checked


@pytest.fixture(scope="session")
def report_of():
    """Function building a report on the cached checks (``simulate=False`` unless given)."""
    return _report_of


@pytest.fixture(params=CASES)
def case_name(request) -> str:
    """Each case of :data:`CASES` in turn."""
    return request.param


@pytest.fixture(scope="session")
def reports():
    """The reports of :data:`CASES`, without simulation, by case name."""
    return {name: _report_of(name, command=f"verify report {name}") for name in CASES}


class DevTools:
    """Chromium driven over the DevTools protocol on a pipe (no port, no extra package).

    With ``--remote-debugging-pipe`` Chromium reads commands from file
    descriptor 3 and writes replies and events to 4, each a JSON message
    ended by a NUL byte.
    """

    def __init__(self, executable: str, profile: Path) -> None:
        to_chromium, self._commands = os.pipe()
        self._replies, from_chromium = os.pipe()

        def descriptors() -> None:
            # via descriptors above 9, in case the pipe's own numbers are 3 or 4
            high = [fcntl.fcntl(fd, fcntl.F_DUPFD, 10) for fd in (to_chromium, from_chromium)]
            for target, fd in zip((3, 4), high, strict=True):
                os.dup2(fd, target)  # dup2 clears close-on-exec: Chromium inherits 3 and 4

        self.process = subprocess.Popen(
            [
                executable,
                "--headless",
                "--no-sandbox",
                "--disable-gpu",
                "--disable-quic",
                "--no-first-run",
                "--disable-background-networking",
                "--disable-component-update",
                "--disable-sync",
                f"--user-data-dir={profile}",
                "--remote-debugging-pipe",
                "about:blank",
            ],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            # the other descriptors are close-on-exec, as Python opens them
            close_fds=False,
            preexec_fn=descriptors,
        )
        os.close(to_chromium)
        os.close(from_chromium)
        self._buffer = b""
        self._next = 0
        self.events: list[dict] = []

    def _receive(self, deadline: float) -> dict:
        while b"\0" not in self._buffer:
            left = deadline - time.monotonic()
            if left <= 0 or not select.select([self._replies], [], [], left)[0]:
                raise TimeoutError("Chromium did not answer in time")
            chunk = os.read(self._replies, 1 << 16)
            if not chunk:
                raise RuntimeError("Chromium closed the DevTools pipe")
            self._buffer += chunk
        message, self._buffer = self._buffer.split(b"\0", 1)
        return json.loads(message)

    def send(self, method: str, params: dict | None = None, session: str | None = None):
        """Send a command and return its result; events met meanwhile are kept in ``events``."""
        self._next += 1
        message = {"id": self._next, "method": method, "params": params or {}}
        if session is not None:
            message["sessionId"] = session
        os.write(self._commands, json.dumps(message).encode() + b"\0")
        deadline = time.monotonic() + 30
        while True:
            reply = self._receive(deadline)
            if reply.get("id") == self._next:
                if "error" in reply:
                    raise RuntimeError(f"{method}: {reply['error']}")
                return reply.get("result", {})
            self.events.append(reply)

    def wait_for(self, method: str, since: int = 0, timeout: float = 30) -> dict:
        """The first event of that name from ``events[since]`` on (received or still to come)."""
        deadline = time.monotonic() + timeout
        while True:
            for event in self.events[since:]:
                if event.get("method") == method:
                    return event
            self.events.append(self._receive(deadline))

    def close(self) -> None:
        """Close the browser and the pipes."""
        try:
            self.send("Browser.close")
        except (RuntimeError, TimeoutError, OSError):
            self.process.kill()
        try:
            self.process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait()
        os.close(self._commands)
        os.close(self._replies)


@pytest.fixture
def browser(tmp_path):
    """A function opening a file in headless Chromium: returns (page data, network log)."""
    executable = _require("chromium")
    tools = DevTools(executable, tmp_path / "profile")

    def open_page(path: Path, script: str) -> tuple[object, list[dict]]:
        target = tools.send("Target.createTarget", {"url": "about:blank"})["targetId"]
        session = tools.send("Target.attachToTarget", {"targetId": target, "flatten": True})[
            "sessionId"
        ]
        for domain in ("Network", "Page", "Runtime", "Log"):
            tools.send(f"{domain}.enable", session=session)
        start = len(tools.events)
        tools.send("Page.navigate", {"url": path.resolve().as_uri()}, session=session)
        tools.wait_for("Page.loadEventFired", since=start)
        result = tools.send(
            "Runtime.evaluate",
            {"expression": script, "returnByValue": True},
            session=session,
        )
        value = json.loads(result["result"]["value"])
        return value, [e for e in tools.events[start:] if e.get("sessionId") == session]

    yield open_page
    tools.close()
