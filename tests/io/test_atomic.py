"""Atomic writes' housekeeping: stale temporary files, nested output folders."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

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


def test_an_unwritable_destination_is_an_output_error_naming_it(tmp_path):
    """``skinbake lut -o FOLDER`` or ``-o /proc/sys/x.exr`` ended in 'internal error: IsADirectoryError'
    or 'FileNotFoundError' (exit 3); every atomic write now names the path (OutputError, exit 1) and
    leaves nothing behind."""
    from skinbake.errors import OutputError
    from skinbake.io.atomic import write_text_atomic

    (tmp_path / "folder.txt").mkdir()
    with pytest.raises(OutputError, match="folder.txt: is a folder"):
        write_text_atomic(tmp_path / "folder.txt", "x")
    write_text_atomic(tmp_path / "new" / "a.txt", "x")  # (a missing folder is created)
    assert (tmp_path / "new" / "a.txt").read_text() == "x"
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        if os.access(ro, os.W_OK):  # root ignores the mode: /proc/sys refuses new files to anyone
            ro = Path("/proc/sys")
        with pytest.raises(OutputError, match="cannot write"):
            write_text_atomic(ro / "a.txt", "x")
    finally:
        (tmp_path / "ro").chmod(0o700)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["folder.txt", "new", "ro"]
    assert [p.name for p in (tmp_path / "new").iterdir()] == ["a.txt"]


def test_a_cancelling_signal_while_the_temporary_file_is_made_leaves_none_behind(tmp_path, monkeypatch):
    """SIGTERM landing between the temporary file's creation and the write's cleanup being armed
    left a staged file in the output folder (tests/test_cli.py's SIGTERM test, once in a full run):
    the signal is held until the name is kept, then raised where the cleanup removes the file."""
    import signal

    from skinbake import signals
    from skinbake.io import atomic

    made = []

    def make_then_signal(dest):
        p = temp_path_for(dest)
        made.append(p)
        os.kill(os.getpid(), signal.SIGTERM)  # the handler runs before this function returns
        return p

    monkeypatch.setattr(atomic, "temp_path_for", make_then_signal)
    previous = signals.install()
    try:
        with pytest.raises(signals.Terminated):
            atomic.write_bytes_atomic(tmp_path / "out.exr", b"data")
    finally:
        signals.restore(previous)
    assert made and not made[0].exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == []


def test_deferred_raises_only_the_signals_it_held():
    import signal

    from skinbake import signals

    previous = signals.install()
    try:
        with pytest.raises(signals.Terminated):
            os.kill(os.getpid(), signal.SIGTERM)
            for _ in range(1000):  # (delivered at the next bytecode boundary)
                pass
        with signals.deferred():  # a cancellation already unwinding is not raised again
            pass
        with pytest.raises(KeyboardInterrupt) as info:
            with signals.deferred():
                os.kill(os.getpid(), signal.SIGINT)
                for _ in range(1000):
                    pass
                reached = True  # the signal did not interrupt the region
        assert reached and not isinstance(info.value, signals.Terminated)
    finally:
        signals.restore(previous)
