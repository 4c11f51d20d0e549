"""Writing outputs: refused before the work, whole or not at all, one overwrite policy."""

from __future__ import annotations

import pytest

from verify.atomic import atomic_write, check_writable
from verify.errors import InputError


def test_an_existing_file_is_refused_without_replace(tmp_path):
    target = tmp_path / "out.svg"
    target.write_text("mine", encoding="utf-8")
    with pytest.raises(InputError, match=r"out\.svg: --out: exists; --force to overwrite it"):
        check_writable(target, field="--out", replace=False)
    with pytest.raises(InputError, match="exists; --force"):
        atomic_write(target, b"new", field="--out", replace=False)
    assert target.read_text(encoding="utf-8") == "mine"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.svg"]  # no temporary left
    atomic_write(target, b"new", field="--out")
    assert target.read_bytes() == b"new"


def test_a_dangling_link_counts_as_existing(tmp_path):
    """Replacing it would write through nothing the user can see: refused like a file."""
    target = tmp_path / "link.html"
    target.symlink_to(tmp_path / "nowhere")
    with pytest.raises(InputError, match="exists"):
        check_writable(target, replace=False)


def test_missing_folders_are_created_only_when_asked(tmp_path):
    target = tmp_path / "a" / "b" / "out.toml"
    with pytest.raises(InputError, match="does not exist"):
        check_writable(target)
    assert atomic_write(target, b"x", parents=True, replace=False).read_bytes() == b"x"
