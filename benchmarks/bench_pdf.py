"""Benchmark of printing a report's PDF (``verify.report.write_pdf``) alone.

Run from the repository root::

    python benchmarks/bench_pdf.py [--repeat N] [--pictures N] [--baseline DIR] [CASE ...]

For each case (default: sadegh-scara, the longest report, and
bouakrif-puma560) a subprocess builds the report with its simulation (the
user's cache makes that quick after a first ``verify report``), then prints
its PDF ``--repeat`` times into a temporary folder and reports the CPU and
wall-clock seconds of each print, the number of pages and the size of the
file.  The CPU seconds are the figure to compare on a shared machine; the
load average is printed beside them.

``--pictures N`` then prints, for this version, the N pictures of each
report that cost most to print: each printed alone on a page, the CPU
seconds of that print less those of an empty page, with what WeasyPrint
draws in it (path segments, text nodes and their letters, clip paths,
elements).  WeasyPrint's SVG drawing costs about one unit per path segment
and per letter of text, which these counts show.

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


# run in the subprocess: each picture of the printed document alone, timed and counted
PICTURES = """
import json, re, sys, time, xml.etree.ElementTree as ET
import weasyprint
from verify.case import load_case
from verify.report import build_report
from verify.report.write import _picture_fetcher, printable_document
report = build_report(load_case(sys.argv[1]), simulate=True)
html, pictures = printable_document(report.html)
def cpu(body, fetcher):
    page = weasyprint.HTML(string=f"<body style='margin: 0'>{body}</body>", url_fetcher=fetcher)
    page.write_pdf()  # once to warm the caches, then timed
    start = time.process_time()
    for _ in range(3):
        page.write_pdf()
    return (time.process_time() - start) / 3
fetcher = _picture_fetcher(pictures)
empty = cpu("", fetcher)
rows = []
for kind, label, url in re.findall(r'<img class="([a-z]+)" [^>]*alt="([^"]*)" src="([^"]*)"', html):
    if any(r["url"] == url for r in rows):
        continue
    root = ET.fromstring(pictures[url])
    tag = lambda e: e.tag.rsplit("}", 1)[-1]
    texts = [e for e in root.iter() if tag(e) in ("text", "tspan")]
    data = " ".join(e.get("d", "") for e in root.iter() if tag(e) == "path")
    rows.append({
        "url": url, "kind": kind, "label": label[:60],
        "cpu": cpu(f'<img style="width: 100%" src="{url}">', fetcher) - empty,
        "segments": len(re.findall(r"[MLQCSTHVAZmlqcsthvaz]", data)),
        "texts": len(texts), "letters": sum(len(e.text or "") for e in texts),
        "clips": sum(1 for e in root.iter() if tag(e) == "clipPath"),
        "elements": sum(1 for _ in root.iter()),
        "uses": html.count(f'src="{url}"'),
    })
print(json.dumps({"empty": empty, "rows": rows}))
"""


def _measure(case: str, repeat: int, tree: Path | None) -> dict:
    return run_json(PROGRAM, case, str(repeat), tree=tree)


def _pictures(case: str, count: int) -> None:
    """Print the ``count`` pictures of ``case`` that cost most to print (this version)."""
    result = run_json(PICTURES, case)
    rows = sorted(result["rows"], key=lambda r: -r["cpu"])
    total = sum(r["cpu"] * r["uses"] for r in rows)
    print(
        f"  pictures: {len(rows)} distinct, {sum(r['uses'] for r in rows)} printed, "
        f"{total:.2f} s CPU alone (each print less an empty page's {result['empty']:.3f} s)"
    )
    for r in rows[:count]:
        print(
            f"    {r['cpu']:6.3f} s x{r['uses']} {r['kind']:6s} {r['segments']:6d} segments "
            f"{r['texts']:4d} texts {r['letters']:5d} letters {r['clips']:3d} clips "
            f"{r['elements']:5d} elements  {r['label']}"
        )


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
    parser.add_argument(
        "--pictures", type=int, default=0, metavar="N", help="the N costliest pictures"
    )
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
        if args.pictures:
            _pictures(case, args.pictures)


if __name__ == "__main__":
    main()
