"""Tests of :mod:`verify.cli.describe`: the listing of ``verify models``."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

_LIST = (
    "import sys\n"
    "from verify.cli import main\n"
    "main(['models'])\n"
    "loaded = sorted(m for m in ('verify.case', 'verify.model.files', 'verify.model.urdf', "
    "'sympy', 'casadi') if m in sys.modules)\n"
    "print('loaded:', loaded)\n"
)


def _models(env: dict[str, str]) -> tuple[str, str]:
    done = subprocess.run(
        [sys.executable, "-c", _LIST], env=env, capture_output=True, text=True, timeout=600
    )
    assert done.returncode == 0, done.stderr
    listing, _, loaded = done.stdout.rpartition("loaded: ")
    return listing, loaded.strip()


def test_a_kept_listing_loads_no_model_and_follows_the_files(tmp_path):
    """``verify models`` loaded every model and case (4.5 s, issue 28): the listing is kept in
    the user's cache under the files it read and the package's source, so the next one reads
    no model file and imports neither sympy nor casadi (the parser's defaults come from
    verify.defaults); a case file changed is listed anew."""
    cases = tmp_path / "cases"
    shutil.copytree(Path(__file__).parents[2] / "cases", cases)
    env = {k: v for k, v in os.environ.items() if k != "VERIFY_NO_CACHE"}
    env |= {"XDG_CACHE_HOME": str(tmp_path / "cache"), "VERIFY_CASES": str(cases)}
    cold, loaded = _models(env)
    assert "verify.case" in loaded and "tayebi-thm1" in cold
    warm, loaded = _models(env)
    assert warm == cold and loaded == "[]"
    path = cases / "tayebi-thm1.toml"
    text = path.read_text(encoding="utf-8")
    title = next(line for line in text.splitlines() if line.startswith("title = "))
    path.write_text(text.replace(title, 'title = "A retitled case"', 1), encoding="utf-8")
    changed, loaded = _models(env)
    assert "A retitled case" in changed and "verify.case" in loaded
