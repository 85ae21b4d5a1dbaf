# SPDX-License-Identifier: GPL-3.0-or-later
"""Atomic writes follow the user's umask and keep an existing file's mode; summaries never overwrite the dance."""

import os
import stat

import pytest

from pcdance_addon.files import atomic_write, summary_path, write_text_atomic


@pytest.mark.parametrize(("umask", "want"), [(0o022, 0o644), (0o002, 0o664), (0o077, 0o600)])
def test_a_new_file_gets_the_mode_the_umask_gives(tmp_path, umask, want):
    old = os.umask(umask)
    try:
        path = write_text_atomic(tmp_path / "out.txt", "hello\n")
    finally:
        os.umask(old)
    assert stat.S_IMODE(path.stat().st_mode) == want and path.read_text() == "hello\n"


def test_an_existing_file_keeps_its_mode_and_a_failed_write_changes_nothing(tmp_path):
    path = tmp_path / "shared.bvh"
    path.write_text("old")
    path.chmod(0o640)
    write_text_atomic(path, "new")
    assert stat.S_IMODE(path.stat().st_mode) == 0o640 and path.read_text() == "new"
    with pytest.raises(RuntimeError), atomic_write(path, "w") as handle:
        handle.write("half")
        raise RuntimeError("disk full")
    assert path.read_text() == "new" and not list(tmp_path.glob("*.partial"))


def test_the_summary_goes_beside_the_dance_never_onto_it(tmp_path):
    assert summary_path(tmp_path / "dance.bvh") == tmp_path / "dance.txt"
    assert summary_path(tmp_path / "dance.txt") == tmp_path / "dance.path.txt"


def test_a_place_that_cannot_be_written_is_named(tmp_path):
    from pcdance_addon.errors import OutputFileError

    with pytest.raises(OutputFileError, match="is a folder"):
        write_text_atomic(tmp_path, "x")
    plain = tmp_path / "a file"
    plain.write_text("")
    with pytest.raises(OutputFileError, match="cannot be written there"):
        write_text_atomic(plain / "out.txt", "x")  # its folder would have to be a file
    assert plain.read_text() == ""
