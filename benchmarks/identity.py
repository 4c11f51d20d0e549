"""Byte-identity of the machine-readable outputs of two source trees of verify.

A behaviour-preserving change (a redesign, a module split, a rename) must leave
every JSON output of every bundled case as it was.  This script records, for a
source tree, the JSON of

* ``verify check CASE --json --no-timings``,
* ``verify bounds CASE --json --no-timings``,
* ``verify region CASE --theorem ID --json`` for every theorem of the case,
* ``verify tune CASE --theorem ID --objective OBJ --json`` for every theorem of
  the case and every objective,

with the fields that report this run's seconds removed (``seconds`` and
``*_seconds`` keys: facts about the run, not about the result), together with
each command's exit code, one file per command, and compares two such records
entry by entry.

Usage::

    python benchmarks/identity.py record OUT [--tree DIR] [--cache DIR] [--jobs N] [--cases A,B]
    python benchmarks/identity.py compare OLD NEW
    python benchmarks/identity.py --baseline DIR            # record both trees now, then compare

A tree is a folder holding ``verify/`` and the bundled models and cases
(``git worktree add DIR REV`` or ``git archive REV | tar -x -C DIR``); each
command runs in a fresh process with that tree first on ``PYTHONPATH``, from
an empty working folder (``tune`` writes its tuned case there), with a
constants cache of its own for the whole record (``XDG_CACHE_HOME``), so the
first command of a case certifies its constants and the later ones read them,
exactly as a user's second command would.  Every record therefore computes
every constant afresh: about 15 minutes on 2 cores.  ``--cache DIR`` keeps
that cache in DIR instead, so a second record of a tree whose constants code
is unchanged (the cache's keys hash ``verify.bounds``, ``verify.model``,
``verify.disturbance`` and ``verify.case``) reads them: the outputs of a
bound leave out where it came from, so a record from a warm cache must equal
a cold one, and comparing the two checks that.

The exit code is 0 when the two records are identical, 1 otherwise (each
differing entry is named, with the first differing line).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

HERE = Path(__file__).resolve().parent.parent
OBJECTIVES = ("nearest", "gains", "trace", "torque", "margin")
PROGRAM = "import sys; from verify.cli import main; sys.exit(main())"


def _environment(tree: Path, cache: Path) -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(tree), env.get("PYTHONPATH")]))
    env["XDG_CACHE_HOME"] = str(cache)
    env.pop("VERIFY_MODELS", None)
    env.pop("VERIFY_NO_CACHE", None)
    return env


def _run(tree: Path, cache: Path, *args: str) -> tuple[int, str, str]:
    with tempfile.TemporaryDirectory() as folder:
        done = subprocess.run(
            [sys.executable, "-c", PROGRAM, "--quiet", *args],
            env=_environment(tree, cache),
            cwd=folder,
            capture_output=True,
            text=True,
            check=False,
        )
    return done.returncode, done.stdout, done.stderr


def _without_seconds(value: object) -> object:
    """The JSON value with every ``seconds`` / ``*_seconds`` field removed."""
    if isinstance(value, dict):
        return {
            key: _without_seconds(item)
            for key, item in value.items()
            if key != "seconds" and not key.endswith("_seconds")
        }
    if isinstance(value, list):
        return [_without_seconds(item) for item in value]
    return value


def _listing(tree: Path, cache: Path) -> list[tuple[str, list[str]]]:
    """The bundled cases of ``tree`` and their theorems, read by that tree's own code."""
    program = (
        "import json; from verify.case import bundled_cases, load_case; "
        "print(json.dumps([[name, list(load_case(name).theorems)] for name in bundled_cases()]))"
    )
    env = _environment(tree, cache)
    with tempfile.TemporaryDirectory() as folder:
        done = subprocess.run(
            [sys.executable, "-c", program],
            env=env,
            cwd=folder,
            capture_output=True,
            text=True,
            check=True,
        )
    return [(name, theorems) for name, theorems in json.loads(done.stdout)]


def _commands(
    tree: Path, cache: Path, cases: list[str] | None = None
) -> list[tuple[str, list[str]]]:
    commands = []
    for case, theorems in _listing(tree, cache):
        if cases is not None and case not in cases:
            continue
        commands.append((f"{case}.check", ["check", case, "--json", "--no-timings"]))
        commands.append((f"{case}.bounds", ["bounds", case, "--json", "--no-timings"]))
        for theorem in theorems:
            commands.append(
                (f"{case}.{theorem}.region", ["region", case, "--theorem", theorem, "--json"])
            )
            for objective in OBJECTIVES:
                commands.append(
                    (
                        f"{case}.{theorem}.tune-{objective}",
                        ["tune", case, "--theorem", theorem, "--objective", objective, "--json"],
                    )
                )
    return commands


def record(
    out: Path,
    tree: Path,
    cache: Path | None = None,
    jobs: int = 1,
    cases: list[str] | None = None,
) -> None:
    """Write one normalised JSON file per command of ``tree`` into ``out``.

    With ``jobs`` > 1 that many cases run at once, each case's commands in their
    order (its first command certifies the constants the later ones read); the
    files written are the same, since no output depends on another case.
    """
    out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as cache_folder:
        cache = Path(cache_folder) if cache is None else cache.resolve()
        commands = _commands(tree, cache, cases)
        by_case: dict[str, list[tuple[int, str, list[str]]]] = {}
        for number, (name, args) in enumerate(commands, 1):
            by_case.setdefault(args[1], []).append((number, name, args))

        def run_case(entries: list[tuple[int, str, list[str]]]) -> None:
            for number, name, args in entries:
                code, stdout, stderr = _run(tree, cache, *args)
                try:
                    output: object = _without_seconds(json.loads(stdout))
                except json.JSONDecodeError:
                    # A command that refuses (exit 2) prints its one line on stderr: that
                    # line is its output, and must be the same too.
                    output = {"stdout": stdout, "stderr": stderr.strip().splitlines()[-1:]}
                text = json.dumps({"args": args, "exit": code, "output": output}, indent=1)
                (out / f"{name}.json").write_text(text + "\n")
                digest = hashlib.sha256(text.encode()).hexdigest()[:12]
                print(f"[{number}/{len(commands)}] {name}: exit {code}, {digest}", flush=True)

        with ThreadPoolExecutor(max_workers=max(1, jobs)) as pool:
            for done in [pool.submit(run_case, entries) for entries in by_case.values()]:
                done.result()


def compare(old: Path, new: Path) -> int:
    """Name every entry that differs between two records; 0 when none does."""
    names = sorted(
        {path.name for path in old.glob("*.json")} | {p.name for p in new.glob("*.json")}
    )
    differing = 0
    for name in names:
        a, b = old / name, new / name
        if not a.exists() or not b.exists():
            print(f"{name}: only in {old if a.exists() else new}")
            differing += 1
            continue
        if a.read_bytes() == b.read_bytes():
            continue
        differing += 1
        for number, (x, y) in enumerate(
            zip(a.read_text().splitlines(), b.read_text().splitlines(), strict=False), 1
        ):
            if x != y:
                print(f"{name}: line {number}: {x.strip()[:120]!r} -> {y.strip()[:120]!r}")
                break
        else:
            print(f"{name}: lengths differ")
    print(f"{len(names) - differing} identical, {differing} differing, of {len(names)} outputs")
    return 0 if differing == 0 and names else 1


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--baseline", type=Path, help="a source tree to record and compare with")
    sub = parser.add_subparsers(dest="command")
    rec = sub.add_parser("record", help="record the outputs of a tree")
    rec.add_argument("out", type=Path)
    rec.add_argument("--tree", type=Path, default=HERE)
    rec.add_argument("--cache", type=Path, help="a cache folder kept between records")
    rec.add_argument("--jobs", type=int, default=1, help="cases recorded at once (default 1)")
    rec.add_argument("--cases", help="NAME,... (default every bundled case)")
    cmp_ = sub.add_parser("compare", help="compare two records")
    cmp_.add_argument("old", type=Path)
    cmp_.add_argument("new", type=Path)
    args = parser.parse_args()
    if args.command == "record":
        cases = args.cases.split(",") if args.cases else None
        record(args.out, args.tree.resolve(), args.cache, args.jobs, cases)
        return 0
    if args.command == "compare":
        return compare(args.old, args.new)
    if args.baseline is None:
        parser.error("give record, compare or --baseline DIR")
    with tempfile.TemporaryDirectory() as folder:
        old, new = Path(folder) / "baseline", Path(folder) / "this"
        record(old, args.baseline.resolve())
        record(new, HERE)
        return compare(old, new)


if __name__ == "__main__":
    sys.exit(main())
