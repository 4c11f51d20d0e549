"""Tests of :mod:`verify.cli.gains` (``verify tune`` and ``verify region``)."""

from __future__ import annotations

import json

from verify.cli import main


def test_region_json_is_indented_like_every_other_command(capsys):
    """``region --json`` wrote one long line where the other commands indent by 2 (issue 28)."""
    assert main(["region", "tayebi-thm3", "--theorem", "ailc-3", "--size", "4", "--json"]) == 0
    out = capsys.readouterr().out
    assert out == json.dumps(json.loads(out), indent=2) + "\n"
