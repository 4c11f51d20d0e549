"""Run a measuring script in a fresh Python process on a given source tree of verify.

The benchmarks compare this tree with an earlier one (``git archive REV verify
models | tar -x -C DIR``) in the same run: the script is run with that tree
first on ``PYTHONPATH``, from an empty folder of its own (``python -c`` puts
the working directory first on ``sys.path``, which would be this tree), and
its last line of standard output is its JSON result.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

TIMED_CONSTANTS = """
found = {}
for constant in names:
    start, cpu = time.perf_counter(), time.process_time()
    bound = compute_constants(
        model, Envelope.from_model(model), [constant], budget=budget or GRAPH_BUDGET
    )[constant]
    found[constant] = [
        bound.lower, bound.upper, bound.boxes, time.perf_counter() - start,
        time.process_time() - cpu, bound.stopped_by,
    ]
print(json.dumps(found))
"""
"""The end of a child program that has read ``model``, ``names`` and ``budget``: each
constant alone, timed (wall and CPU), its bracket, boxes and stop printed as JSON."""


def run_json(program: str, *args: str, tree: str | Path | None = None) -> dict:
    """``python -c program args...`` on ``tree`` (None: the installed verify); its JSON line.

    Raises SystemExit naming the tree and the error when the script fails.
    """
    env = dict(os.environ)
    if tree is not None:
        env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(tree), env.get("PYTHONPATH")]))
    with tempfile.TemporaryDirectory() as folder:
        done = subprocess.run(
            [sys.executable, "-c", program, *args],
            env=env,
            cwd=folder,
            capture_output=True,
            text=True,
            check=False,
        )
    if done.returncode != 0:
        raise SystemExit(f"{' '.join(args)} ({tree or 'this tree'}) failed: {done.stderr.strip()}")
    return json.loads(done.stdout.strip().splitlines()[-1])
