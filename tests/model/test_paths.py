"""Finding data files: the bundled folders, their variables, and names resolved to paths."""

from __future__ import annotations

import re

import pytest

from verify.case import bundled_cases
from verify.errors import InputError
from verify.model.paths import (
    bundled_models,
    cases_dir,
    models_dir,
    resolve_beside,
    resolve_path,
)


def test_models_and_cases_have_folders_of_their_own():
    assert cases_dir() != models_dir()
    assert set(bundled_models()).isdisjoint(bundled_cases())
    assert all(path.parent == cases_dir() for path in bundled_cases().values())
    assert all(path.parent == models_dir() for path in bundled_models().values())


def test_each_variable_moves_its_own_folder(tmp_path, monkeypatch):
    (tmp_path / "planar2.toml").write_bytes((models_dir() / "planar2.toml").read_bytes())
    monkeypatch.setenv("VERIFY_MODELS", str(tmp_path))
    assert list(bundled_models()) == ["planar2"]
    assert bundled_cases(), "the bundled cases stay where they are"
    monkeypatch.setenv("VERIFY_CASES", str(tmp_path))
    assert bundled_cases() == {}


@pytest.mark.parametrize("variable", ["VERIFY_MODELS", "VERIFY_CASES"])
def test_a_variable_naming_no_folder_is_refused(monkeypatch, variable):
    monkeypatch.setenv(variable, "/nonexistent")
    with pytest.raises(InputError, match=rf"^/nonexistent: \${variable}: no such folder$"):
        (models_dir if variable == "VERIFY_MODELS" else cases_dir)()


def test_a_bundled_case_named_as_a_model_resolves_to_its_case_file():
    # the model reader then says it is a case file, not a model file
    assert resolve_path("tayebi-thm1") == cases_dir() / "tayebi-thm1.toml"
    assert resolve_path("planar2") == models_dir() / "planar2.toml"
    assert resolve_path("ur5.urdf") == models_dir() / "ur5.urdf"


def test_models_and_cases_are_listed_by_name(tmp_path, monkeypatch):
    """A name before its longer variants, whatever the file's suffix ('.' sorts after '-')."""
    case = (cases_dir() / "bouakrif-puma560.toml").read_text(encoding="utf-8")
    model = (models_dir() / "planar2.toml").read_text(encoding="utf-8")
    for stem in ("arm", "arm-6"):
        (tmp_path / f"{stem}.toml").write_text(case, encoding="utf-8")
    (tmp_path / "arm-2.toml").write_text(model, encoding="utf-8")
    (tmp_path / "arm.urdf").write_bytes((models_dir() / "ur5.urdf").read_bytes())
    monkeypatch.setenv("VERIFY_MODELS", str(tmp_path))
    monkeypatch.setenv("VERIFY_CASES", str(tmp_path))
    assert list(bundled_cases()) == ["arm", "arm-6"]
    assert list(bundled_models()) == ["arm", "arm-2"]


def test_a_named_file_resolves_beside_its_namer_then_bundled_never_in_the_cwd(
    tmp_path, monkeypatch
):
    folder, elsewhere = tmp_path / "cases", tmp_path / "elsewhere"
    folder.mkdir()
    elsewhere.mkdir()
    (folder / "arm.urdf").write_text("beside")
    (elsewhere / "arm.urdf").write_text("in the working directory")
    (elsewhere / "ur5.urdf").write_text("in the working directory")
    monkeypatch.chdir(elsewhere)
    assert resolve_beside("arm.urdf", folder) == folder / "arm.urdf"
    # not beside the case: the bundled file of that name, not the working directory's
    assert resolve_beside("ur5.urdf", folder) == models_dir() / "ur5.urdf"
    assert resolve_beside("planar2", folder) == models_dir() / "planar2.toml"
    with pytest.raises(InputError, match=re.escape(f"looked for {folder / 'sub' / 'arm.urdf'}")):
        resolve_beside("sub/arm.urdf", folder)
    (tmp_path / "other.urdf").write_text("")
    with pytest.raises(InputError, match="bundled file of that name"):
        resolve_beside("other.urdf", folder)
