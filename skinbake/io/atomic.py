"""Atomic file writes: a temporary file in the destination folder, then a rename.

An interrupted or failed write never leaves a truncated output, and the
previous good file stays intact until the rename (``os.replace`` is atomic on
POSIX and Windows when source and destination are on the same file system,
which a temporary file in the same folder guarantees).
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path

TMP_PREFIX = ".skinbake-tmp-"


def make_folder(folder: Path, what: str = "folder") -> Path:
    """``mkdir -p folder``; a :class:`~skinbake.errors.OutputError` naming ``folder`` (``what``: "output
    folder", ...) and why it cannot be: a file in the way (which one), or the system's reason."""
    from skinbake.errors import OutputError

    folder = Path(folder)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except (FileExistsError, NotADirectoryError):  # a file where the folder (or one above it) should be
        clash = next((p for p in (folder, *folder.parents) if p.exists() and not p.is_dir()), None)
        why = f"{clash} is a file, not a folder" if clash is not None else "a file is in the way"
        raise OutputError(f"{folder}: cannot create {what}: {why}") from None
    except OSError as exc:
        raise OutputError(f"{folder}: cannot create {what}: {exc.strerror or exc}") from None
    return folder


#: The lock file a bake holds in its output folder (:func:`folder_lock`); never an output.
LOCK_NAME = ".skinbake-lock"


@contextlib.contextmanager
def folder_lock(folder: Path, echo: Callable[[str], None] | None = None) -> Iterator[None]:
    """Hold an exclusive lock on ``folder`` (``flock`` of its :data:`LOCK_NAME` file) for the ``with``
    body, waiting for another holder first (``echo`` says so). A second bake of the same folder would
    otherwise remove the first one's staged files as a killed process's leftovers
    (:func:`remove_stale_temps`) and interleave the manifests. The lock goes with the process (a
    killed bake leaves none behind). Where ``fcntl`` is missing (Windows) there is no lock."""
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not POSIX
        yield
        return
    from skinbake.errors import OutputError

    path = Path(folder) / LOCK_NAME
    try:
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666 & ~_umask())
    except OSError as exc:
        raise OutputError(f"{folder}: cannot lock the output folder: {exc.strerror or exc}") from None
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            if echo is not None:
                echo(f"skinbake: waiting: {folder} is being baked by another skinbake process")
            fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)  # (releases the lock)


def temp_path_for(dest: Path) -> Path:
    """A fresh, unused temporary path beside ``dest`` that keeps its suffix (its folder is created,
    :func:`make_folder`).

    Keeping the suffix matters: writers (OpenImageIO, trimesh) pick the file
    format from the extension.
    """
    dest = Path(dest)
    make_folder(dest.parent, f"the folder of {dest.name}")
    fd, name = tempfile.mkstemp(prefix=TMP_PREFIX, suffix="".join(dest.suffixes) or ".tmp", dir=dest.parent)
    # mkstemp creates 0600; an output file gets the usual permissions (0666 less the umask).
    os.fchmod(fd, 0o666 & ~_umask())
    os.close(fd)
    return Path(name)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def fsync_file(path: Path) -> None:
    with open(path, "rb+") as fh:
        os.fsync(fh.fileno())


@contextlib.contextmanager
def atomic_path(dest: Path) -> Iterator[Path]:
    """Yield a temporary path; on success rename it onto ``dest``, on error delete it.

    Its folder is created (:func:`temp_path_for`). A ``dest`` that is a folder or that cannot be
    written is an :class:`~skinbake.errors.OutputError` naming it (not an OSError: exit 1, not 3)."""
    from skinbake.errors import OutputError

    dest = Path(dest)
    if dest.is_dir():
        raise OutputError(f"{dest}: is a folder; expected the path of a file to write")
    from skinbake import signals

    tmp = None
    try:
        # (a cancelling signal between the file's creation and its name's assignment would leave
        # the file behind: it is raised once the name is kept, where the cleanup below sees it)
        with signals.deferred():
            try:
                tmp = temp_path_for(dest)
            except OSError as exc:
                raise OutputError(f"{dest}: cannot write in {dest.parent}: {exc.strerror or exc}") from None
        yield tmp
        try:
            fsync_file(tmp)
            os.replace(tmp, dest)
        except OSError as exc:
            raise OutputError(f"{dest}: cannot write: {exc.strerror or exc}") from None
    except BaseException:
        if tmp is not None:
            with contextlib.suppress(FileNotFoundError):
                tmp.unlink()
        raise


def write_atomic(dest: Path, writer: Callable[[Path], None]) -> None:
    """Call ``writer(tmp_path)`` then move the result onto ``dest`` atomically."""
    with atomic_path(dest) as tmp:
        writer(tmp)


def write_bytes_atomic(dest: Path, data: bytes) -> None:
    with atomic_path(dest) as tmp:
        tmp.write_bytes(data)


def write_text_atomic(dest: Path, text: str) -> None:
    write_bytes_atomic(dest, text.encode("utf-8"))


def file_hash(path: Path, *, chunk: int = 1 << 20) -> str:
    """Content hash (BLAKE2b, 128-bit hex) of a file."""
    h = hashlib.blake2b(digest_size=16)
    with open(path, "rb") as fh:
        while True:
            block = fh.read(chunk)
            if not block:
                break
            h.update(block)
    return h.hexdigest()


def remove_stale_temps(folder: Path) -> list[Path]:
    """Delete temporary files a killed process left behind in ``folder`` (recursively), except in
    subfolders that hold their own :data:`LOCK_NAME`: those are other output folders (a batch's
    nested characters, or a bake into a folder inside this one), whose staged files may belong to a
    bake running there now. Symlinked folders are not followed."""
    removed = []
    folder = Path(folder)
    if not folder.is_dir():
        return removed
    for here, dirs, files in os.walk(folder):
        base = Path(here)
        if base != folder and LOCK_NAME in files:
            dirs[:] = []
            continue
        for name in files:
            if name.startswith(TMP_PREFIX):
                with contextlib.suppress(OSError):
                    (base / name).unlink()
                    removed.append(base / name)
    return removed
