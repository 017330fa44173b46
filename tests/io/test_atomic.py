"""Atomic writes' housekeeping: stale temporary files, nested output folders."""

from __future__ import annotations

import os

from skinbake.io.atomic import LOCK_NAME, folder_lock, remove_stale_temps, temp_path_for


def test_stale_temps_are_removed_but_not_those_of_a_nested_output_folder(tmp_path):
    """A bake into OUT must not delete the staged files of a bake running in OUT/inner (a batch's
    nested character, or a second terminal): it did, and the inner bake died at its rename."""
    out = tmp_path / "out"
    stale = temp_path_for(out / "diffusion" / "diffuse_blur_1.exr")
    stale.write_bytes(b"left by a killed bake")
    (out / "inner").mkdir()
    with folder_lock(out / "inner"):
        staged = temp_path_for(out / "inner" / "diffusion" / "diffuse_blur_1.exr")
        staged.write_bytes(b"being written")
        assert (out / "inner" / LOCK_NAME).exists()
        removed = remove_stale_temps(out)
    assert removed == [stale] and not stale.exists() and staged.exists()


def test_stale_temps_through_a_symlinked_folder_are_left(tmp_path):
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    theirs = temp_path_for(elsewhere / "x.exr")
    theirs.write_bytes(b"not ours")
    out = tmp_path / "out"
    out.mkdir()  # (a symlinked folder is not followed: its temps may be another folder's)
    os.symlink(elsewhere, out / "link")
    assert remove_stale_temps(out) == [] and theirs.exists()
