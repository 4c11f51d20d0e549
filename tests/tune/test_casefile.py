"""Where a tuned case may be written: where its model resolves to the same file."""

from __future__ import annotations

import re

import pytest

from verify.errors import InputError
from verify.model.paths import models_dir
from verify.tune import check_destination


def test_a_model_beside_the_case_pins_the_tuned_case_to_its_folder(tmp_path, monkeypatch):
    folder, elsewhere = tmp_path / "cases", tmp_path / "elsewhere"
    folder.mkdir()
    elsewhere.mkdir()
    (folder / "arm.urdf").write_text("")
    source = folder / "arm-case.toml"
    monkeypatch.chdir(elsewhere)
    check_destination("arm.urdf", source, folder / "tuned.toml")
    # a file of the same name in the target's folder (the cwd) is another robot
    (elsewhere / "arm.urdf").write_text("")
    for target in (elsewhere / "tuned.toml", tmp_path / "tuned.toml"):
        with pytest.raises(InputError, match=re.escape("relative path 'arm.urdf'")):
            check_destination("arm.urdf", source, target)


def test_a_bundled_model_may_be_written_anywhere(tmp_path):
    source = models_dir().parent / "cases" / "bouakrif-ur3.toml"
    check_destination("ur3.urdf", source, tmp_path / "tuned.toml")
    check_destination("planar2", source, tmp_path / "tuned.toml")
