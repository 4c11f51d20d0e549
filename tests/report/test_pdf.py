"""The PDF printed from the same document: its text, and a page that is not blank."""

from __future__ import annotations

import subprocess

from matplotlib import image

from verify.report import write_pdf


def test_pdf_has_every_condition_and_ink(reports, case_name, pdf_tools, tmp_path):
    pdftotext, pdftoppm = pdf_tools
    report = reports[case_name]
    path = write_pdf(report, tmp_path / f"{case_name}.pdf")
    assert path.read_bytes().startswith(b"%PDF-")
    text = subprocess.run(
        [pdftotext, "-layout", str(path), "-"], capture_output=True, text=True, check=True
    ).stdout
    lines = text.splitlines()
    for t in report.check.theorems:
        for c in t.conditions:
            assert any(c.id in line and c.verdict in line for line in lines), c.id
    assert report.data["summary"]["headline"] in " ".join(text.split())

    subprocess.run(
        [pdftoppm, "-png", "-r", "40", "-f", "1", "-l", "1", str(path), str(tmp_path / "page")],
        check=True,
    )
    (png,) = tmp_path.glob("page*.png")
    pixels = image.imread(png)[..., :3]
    ink = (pixels < 0.9).any(axis=-1).mean()
    assert ink > 0.02, f"page 1 is nearly blank ({ink:.1%} of its pixels are not white)"
