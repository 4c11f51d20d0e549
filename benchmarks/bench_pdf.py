"""Benchmark of printing a report's PDF (``verify.report.write_pdf``) alone.

Run from the repository root::

    python benchmarks/bench_pdf.py [--repeat N] [--baseline DIR] [CASE ...]

For each case (default: sadegh-scara, the longest report, and
bouakrif-puma560) a subprocess builds the report with its simulation (the
user's cache makes that quick after a first ``verify report``), then prints
its PDF ``--repeat`` times into a temporary folder and reports the CPU and
wall-clock seconds of each print, the number of pages and the size of the
file.  The CPU seconds are the figure to compare on a shared machine; the
load average is printed beside them.

``--baseline DIR`` runs the same with an earlier version of the package
first on ``PYTHONPATH`` (a source tree, e.g. ``git archive REV | tar -x -C
DIR``), in the same run, and prints the ratio of this version's median CPU
seconds to the baseline's.  Each version prints the document its own
``build_report`` makes (its own stylesheet).
"""

from __future__ import annotations

import argparse
import os
import statistics
from pathlib import Path

from _tree import run_json

CASES = ("sadegh-scara", "bouakrif-puma560")

# run in the subprocess: build the report once, then time write_pdf alone
PROGRAM = """
import json, shutil, subprocess, sys, tempfile, time
from pathlib import Path
from verify.case import load_case
from verify.report import build_report, write_pdf
report = build_report(load_case(sys.argv[1]), simulate=True)
rows = []
with tempfile.TemporaryDirectory() as folder:
    for n in range(int(sys.argv[2])):
        path = Path(folder) / f"{n}.pdf"
        cpu, wall = time.process_time(), time.perf_counter()
        write_pdf(report, path)
        rows.append((time.process_time() - cpu, time.perf_counter() - wall))
    size = path.stat().st_size
    pages = "?"
    if shutil.which("pdfinfo"):
        info = subprocess.run(["pdfinfo", str(path)], capture_output=True, text=True).stdout
        pages = next((l.split()[-1] for l in info.splitlines() if l.startswith("Pages:")), "?")
print(json.dumps({"rows": rows, "pages": pages, "bytes": size}))
"""


def _measure(case: str, repeat: int, tree: Path | None) -> dict:
    return run_json(PROGRAM, case, str(repeat), tree=tree)


def _line(label: str, result: dict) -> str:
    cpu = [c for c, _ in result["rows"]]
    wall = [w for _, w in result["rows"]]
    return (
        f"  {label:9s} write_pdf CPU median {statistics.median(cpu):6.2f} s "
        f"(min {min(cpu):.2f}), wall median {statistics.median(wall):6.2f} s, "
        f"{result['pages']} pages, {result['bytes'] / 1e6:.2f} MB"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("cases", nargs="*", default=list(CASES))
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--baseline", type=Path, help="an earlier source tree to compare with")
    args = parser.parse_args()
    for case in args.cases:
        load = "/".join(f"{x:.1f}" for x in os.getloadavg())
        print(f"{case} (load average {load})")
        current = _measure(case, args.repeat, None)
        print(_line("this", current))
        if args.baseline is not None:
            baseline = _measure(case, args.repeat, args.baseline.resolve())
            print(_line("baseline", baseline))
            ratio = statistics.median(c for c, _ in current["rows"]) / statistics.median(
                c for c, _ in baseline["rows"]
            )
            print(f"  this / baseline CPU: {ratio:.2f}")


if __name__ == "__main__":
    main()
