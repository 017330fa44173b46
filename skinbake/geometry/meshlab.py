"""pymeshlab, imported safely: never for the first time in a thread other than the main one.

A process that first imports pymeshlab (2025.7.post1) in a thread other than its main one, after
numba or scipy, aborts at exit ("malloc_consolidate(): unaligned fastbin chunk detected", SIGABRT)
once a subdivision has run there: 3 runs of 3 in a plain thread, and a dask worker (whose tasks run
in threads) printed the same at exit (Dec 25 2026). The outputs were written, but the process exits
134. (A tetrahedron subdivided in a thread did not abort, 3 runs of 3: the repro needs the scanned
mesh and skinbake's import chain. The guard does not try to tell the cases apart.) So such a first
import is refused here with the remedy, before anything is baked:
:func:`skinbake.batch.main_thread_setup` on the main thread first (``skinbake batch --scheduler``
does so on every dask worker).
"""

from __future__ import annotations

import sys
import threading

from skinbake.errors import PipelineError


def pymeshlab_module():
    """The pymeshlab module; a :class:`PipelineError` if this is its first import and the caller is not
    on the main thread (module docstring)."""
    if "pymeshlab" not in sys.modules and threading.current_thread() is not threading.main_thread():
        raise PipelineError(
            f"pymeshlab is first needed in thread {threading.current_thread().name!r}, not the main thread: a "
            "process that first imports it there aborts at exit; call skinbake.batch.main_thread_setup() on the "
            "main thread before baking in other threads")
    import pymeshlab

    return pymeshlab
