"""Cancellation of a command: SIGTERM and SIGINT, recorded as well as raised.

A CI job is cancelled with SIGTERM, a user stops a bake with Ctrl-C (SIGINT).
The handlers raise :class:`Terminated` or :class:`KeyboardInterrupt` in the
main thread, so the bake unwinds (its staged files are discarded) and the
process exits 143 or 130. An exception raised inside a library can be
swallowed, though: trimesh wraps its optional imports in ``except
BaseException`` (a signal landing there left a bake running to exit 0), and a
module left half-imported by it fails later with an unrelated error (a
``NameError`` reported as a failed pass, exit 1). So the handlers also record
the signal: the runner checks it between passes (:func:`check`) and the
command line turns any outcome after it into the cancellation it was
(:func:`received`).

A signal that arrives while a module is being imported is only recorded, not
raised there: an exception inside a native extension's initialisation can
abort the process (OpenImageIO's nanobind bindings called abort() from
``enum_create`` when SIGTERM landed in its import: exit -6, not 143). The
next :func:`check` raises it.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator

_received: list[int] = []


class Terminated(KeyboardInterrupt):
    """SIGTERM (a CI job cancelled, ``kill``), raised in the main thread: the bake unwinds as for
    Ctrl-C (its staged files are discarded) and the process exits 143."""


def _raise_for(signum: int) -> None:
    if signum == signal.SIGTERM:
        raise Terminated
    raise KeyboardInterrupt


def _importing(frame) -> bool:
    """Whether ``frame`` runs inside an import (importlib's frames are on the stack)."""
    while frame is not None:
        if frame.f_code.co_filename.startswith("<frozen importlib"):
            return True
        frame = frame.f_back
    return False


def _on_signal(signum, frame) -> None:
    _received.append(int(signum))
    if _importing(frame) or _deferring[0]:
        return  # recorded only: check() (or the end of deferred()) raises it (module docstring)
    _raise_for(signum)


#: Depth of :func:`deferred` regions (the handlers run in the main thread).
_deferring = [0]


@contextlib.contextmanager
def deferred() -> Iterator[None]:
    """A region a cancelling signal does not interrupt: one that arrives in it is raised when it ends
    (an atomic write's temporary file is created and its name kept in one step: a signal between
    the two left the file behind, :func:`skinbake.io.atomic.atomic_path`). Signals received before
    it (a cancellation already unwinding) are not raised again."""
    before = len(_received)
    _deferring[0] += 1
    try:
        yield
    finally:
        _deferring[0] -= 1
    if len(_received) > before and not _deferring[0]:
        _raise_for(_received[before])


def install() -> dict:
    """Handle SIGTERM and SIGINT (main thread only); returns the previous handlers for :func:`restore`."""
    _received.clear()
    if threading.current_thread() is not threading.main_thread():
        return {}
    previous = {}
    for sig in (signal.SIGTERM, signal.SIGINT):
        previous[sig] = signal.signal(sig, _on_signal)
    return previous


def restore(previous: dict) -> None:
    """Put back the handlers :func:`install` replaced and forget the signals received."""
    for sig, handler in previous.items():
        signal.signal(sig, handler)
    _received.clear()


def received() -> int | None:
    """The first cancelling signal received since :func:`install`, or None."""
    return _received[0] if _received else None


def check() -> None:
    """Raise the cancellation again if a signal was received (its exception may have been swallowed)."""
    if _received:
        _raise_for(_received[0])
