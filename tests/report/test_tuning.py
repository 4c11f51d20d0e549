"""The report's tuning section (``--tune``)."""

from __future__ import annotations

from verify.report import build_report


def test_tuning_section_shows_tuned_beside_given_gains():
    report = build_report("tayebi-thm3", simulate=False, tune="ailc-3", command="test")
    html = report.html
    assert 'id="tuning" data-verified="yes"' in html
    assert "Tuned gains for ailc-3" in html
    tuning = report.data["tuning"]
    assert tuning["verified"] and tuning["theorem"] == "ailc-3"
    # the smallest K_D is alpha plus the margin; the case's K_D is 10
    k_d = tuning["gains"]["K_D"]
    assert 1.29 < float(k_d if not isinstance(k_d, list) else k_d[0][0]) < 1.3


def test_no_tuning_section_unless_asked():
    report = build_report("tayebi-thm3", simulate=False, command="test")
    assert 'id="tuning"' not in report.html and report.data["tuning"] is None
