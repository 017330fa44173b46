"""Process-wide memory settings for a batch bake (the CLI and its worker processes).

A bake allocates and frees arrays of hundreds of MB (at 4096^2 one RGB float32
map is 200 MB; the blur stack peaks at 2.1-2.6 GiB). With the system defaults
every such array is new memory:

- glibc serves a request above ``M_MMAP_THRESHOLD`` (at most 32 MB with its
  dynamic threshold) with a fresh ``mmap`` and gives it back with ``munmap`` on
  free (glibc manual, "Memory Allocation Tunables"; mallopt(3)), so the next
  array of the same size faults in and zeroes every page again;
- NumPy marks arrays of 4 MB and more ``MADV_HUGEPAGE`` (numpy PR #11957;
  ``NUMPY_MADVISE_HUGEPAGE``), so under ``transparent_hugepage=madvise`` (the
  common distribution default) each 2 MB of them is a huge page, zeroed at its
  first touch. Numpy issue #31590 describes how this can stall.

Measured with ``skinbake bench memory`` (Dec 17 2026, the 2-core development VM:
Debian 12, glibc 2.36, THP ``madvise``): a fresh process per run, the six-map
blur stack at 4096^2, three processes per row; wall seconds (system seconds):

===============================  ===========================  ===========================
case                             system defaults              :func:`tune_memory`
===============================  ===========================  ===========================
uniform, full square: 1st stack  2.36 - 3.74 (3.06 - 5.60)    0.85 - 1.62 (0.66 - 1.80)
  2nd stack of the process       0.66 - 0.82 (0.16 - 0.37)    0.58 - 0.61 (0.00 - 0.01)
head charts, uniform: 1st        3.95 - 4.05 (4.96 - 5.19)    1.94 - 2.61 (0.80 - 2.26)
  2nd                            1.46 - 2.76 (0.31 - 1.67)    1.26 - 1.55 (0.00)
head's own stretch map: 1st      6.21 - 6.57 (4.82 - 5.80)    4.92 - 5.93 (2.43 - 3.33)
  2nd                            4.51 - 5.00 (2.22 - 2.53)    3.09 - 3.45 (0.00 - 0.01)
===============================  ===========================  ===========================

Best of three, tuned / system: first stack 0.36, 0.49 and 0.79; second stack
0.87, 0.87 and 0.68. Peak memory is the same (2.08, 2.16 and 2.55 GiB). Each
setting alone, timed apart on the head's stretch map (first stack, three
processes each, four for both): keeping freed memory 5.41 - 6.10 s, small
pages 5.02 - 5.80 s, both 4.41 - 5.82 s, neither 7.45 - 8.01 s.

The price of small pages is paid in a warm process: one process alternating
the head charts' uniform and own-stretch stacks four times (no page faults
after the first pair either way) took 1.19 - 1.34 s and 3.65 - 4.00 s per
stack with small pages, 1.10 - 1.34 s and 3.30 - 3.54 s with huge pages
(both keeping freed memory): about 8 - 10 % on the stacks after the first. A
long-lived worker that bakes many characters can set
``NUMPY_MADVISE_HUGEPAGE=1``; a command-line bake (one stack per process)
gains far more from small pages.

The kernel time was page zeroing (``clear_page_erms``: 36 % of all samples
under ``perf``); ``/proc/vmstat`` showed no compaction stall. The likely reason
on a VM (not verified on the host): a huge page is taken from guest memory the
host has not backed yet, so its first touch traps to the host, while small
pages are mostly recycled ones. The second
stack of a process takes no page faults at all once freed memory is kept.

:func:`tune_memory` therefore, unless ``SKINBAKE_MEMORY=system``:

- keeps freed memory in the process (``mallopt(M_MMAP_THRESHOLD, 1 GiB)`` and
  ``mallopt(M_TRIM_THRESHOLD, 2 GiB - 1)``; glibc only, and not when the user
  set ``MALLOC_MMAP_THRESHOLD_``, ``MALLOC_TRIM_THRESHOLD_``, ``MALLOC_ARENA_MAX``
  or glibc's malloc tunables). The process's memory stays at its peak until it
  exits, or until :func:`release_free_memory` (a batch worker after each bake);
- serves every thread from the main arena (``mallopt(M_ARENA_MAX, 1)``): a
  thread other than the main one gets an arena of its own, made of 64 MiB heaps,
  and a request larger than that is mapped afresh and unmapped on free whatever
  ``M_MMAP_THRESHOLD`` says, so a bake in a thread (a dask task) paid fresh page
  faults for every large array again: the scanned head at 4096^2 through
  ``batch.bake_character``, three rounds of fresh processes alternating, took
  52.2-65.0 s in a thread with an arena per thread, 38.1-45.7 s in a thread with
  one arena and 42.0-47.3 s on the main thread (Dec 25 2026);
- turns NumPy's huge-page advice off (not when the user set
  ``NUMPY_MADVISE_HUGEPAGE``).

Results do not change (the same arithmetic on the same values). Library users
keep their process's settings unless they call :func:`tune_memory`; a
dask.distributed worker belongs to its cluster and is not tuned (set the
variables above in the workers' environment instead), except the workers of
the LocalCluster ``skinbake batch --scheduler local`` starts
(:func:`worker_environment` in dask's ``distributed.nanny.pre-spawn-environ``, the environment the
worker process starts with, for the allocator; :func:`tune_memory` on each worker's main thread then
finds it configured by the environment and turns NumPy's huge-page advice off). glibc reads these
variables when the process starts: set in a Nanny's ``env``, they reached the worker's ``os.environ``
after that, so its allocator kept dask's ``MALLOC_TRIM_THRESHOLD_=65536`` and :func:`tune_memory` left
it as the environment seemed to say (the head at 4096^2 in such a worker took 11.1 M page faults and
32.6 s of system time, against 1.0 M and 5.0 s in a spawned process-pool worker tuned by
:func:`tune_memory`, as ``skinbake batch -j N`` starts; Dec 25 2026).
"""

from __future__ import annotations

import ctypes
import ctypes.util
import functools
import os
import platform
from collections.abc import Mapping
from pathlib import Path

from skinbake.errors import ParameterError

#: Environment variable: ``tuned`` (default) or ``system`` (leave the allocator alone).
ENV = "SKINBAKE_MEMORY"
MODES = ("tuned", "system")

#: glibc's mallopt parameters (malloc.h).
_M_TRIM_THRESHOLD = -1
_M_MMAP_THRESHOLD = -3
_M_ARENA_MAX = -8

#: Requests below this come from the heap and are reused after free (arrays of 1 GiB and more are still mapped).
MMAP_THRESHOLD = 1 << 30
#: Free memory at the top of the heap is given back above this (an int: mallopt takes one).
TRIM_THRESHOLD = (1 << 31) - 1

_USER_MALLOC_VARS = ("MALLOC_MMAP_THRESHOLD_", "MALLOC_TRIM_THRESHOLD_", "MALLOC_TOP_PAD_", "MALLOC_MMAP_MAX_",
                     "MALLOC_ARENA_MAX")

_state: dict | None = None


def memory_mode(environ: Mapping[str, str]) -> str:
    """The mode that ``environ`` asks for (``SKINBAKE_MEMORY``, default ``tuned``)."""
    mode = environ.get(ENV, "tuned").strip().lower() or "tuned"
    if mode not in MODES:
        raise ParameterError(f"environment variable {ENV}={environ.get(ENV)!r}: expected one of {', '.join(MODES)}")
    return mode


def user_set_malloc(environ: Mapping[str, str]) -> bool:
    """Whether the user configured glibc's allocator through the environment (then it is left alone)."""
    if any(v in environ for v in _USER_MALLOC_VARS):
        return True
    return "glibc.malloc." in environ.get("GLIBC_TUNABLES", "")


def worker_environment(environ: Mapping[str, str]) -> dict[str, str]:
    """The environment a worker process that skinbake starts needs for :func:`tune_memory`'s allocator
    settings when its launcher sets glibc's own (dask's nanny sets ``MALLOC_TRIM_THRESHOLD_=65536``,
    which :func:`tune_memory` then leaves as set): the two thresholds and the one arena, for the
    environment the process starts with (glibc reads them then, not later); empty with
    ``SKINBAKE_MEMORY=system`` or where ``environ`` configures the allocator itself."""
    if memory_mode(environ) != "tuned" or user_set_malloc(environ):
        return {}
    return {"MALLOC_MMAP_THRESHOLD_": str(MMAP_THRESHOLD), "MALLOC_TRIM_THRESHOLD_": str(TRIM_THRESHOLD),
            "MALLOC_ARENA_MAX": "1"}


@functools.cache
def _glibc():
    """glibc through ctypes, or None (another C library, or not Linux); loaded once."""
    if platform.system() != "Linux" or platform.libc_ver()[0] != "glibc":
        return None
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        libc.mallopt.argtypes = [ctypes.c_int, ctypes.c_int]
        libc.mallopt.restype = ctypes.c_int
        libc.malloc_trim.argtypes = [ctypes.c_size_t]
        return libc
    except (OSError, AttributeError):
        return None


def _numpy_hugepage():
    """(get, set) of NumPy's huge-page advice, or None where this NumPy has no such switch."""
    try:
        from numpy._core import multiarray as mu
    except ImportError:  # NumPy < 2
        try:
            from numpy.core import multiarray as mu
        except ImportError:
            return None
    get = getattr(mu, "_get_madvise_hugepage", None)
    put = getattr(mu, "_set_madvise_hugepage", None)
    return (get, put) if get is not None and put is not None else None


def tune_memory(environ: Mapping[str, str] | None = None) -> dict:
    """Apply the settings of the module docstring once per process; returns what was done.

    Keys: ``mode`` (``tuned`` / ``system``), ``retain_freed`` (bool: mallopt applied),
    ``numpy_hugepages`` (bool or None: NumPy's advice after the call), ``notes`` (why
    something was left alone). A second call returns the first call's record.
    Raises :class:`ParameterError` for an unknown ``SKINBAKE_MEMORY``.
    """
    global _state
    if _state is not None:
        return dict(_state)
    env = os.environ if environ is None else environ
    mode = memory_mode(env)
    notes: list[str] = []
    retained = False
    hp = _numpy_hugepage()
    if mode == "tuned":
        if user_set_malloc(env):
            notes.append("glibc malloc configured by the environment: left as set")
        else:
            libc = _glibc()
            if libc is None:
                notes.append("not glibc: allocator left as it is")
            else:
                ok_mmap = libc.mallopt(_M_MMAP_THRESHOLD, MMAP_THRESHOLD) == 1
                ok_trim = libc.mallopt(_M_TRIM_THRESHOLD, TRIM_THRESHOLD) == 1
                ok_arena = libc.mallopt(_M_ARENA_MAX, 1) == 1
                retained = ok_mmap and ok_trim and ok_arena
                if not retained:
                    notes.append("mallopt refused the thresholds")
        if "NUMPY_MADVISE_HUGEPAGE" in env:
            notes.append("NUMPY_MADVISE_HUGEPAGE set by the environment: left as set")
        elif hp is None:
            notes.append("this NumPy has no huge-page switch")
        else:
            hp[1](False)
    _state = _record(mode, retained, notes)
    return dict(_state)


def _record(mode: str, retained: bool, notes: list[str]) -> dict:
    """The record :func:`tune_memory` returns, with NumPy's huge-page advice as it is now."""
    hp = _numpy_hugepage()
    return {"mode": mode, "retain_freed": retained, "numpy_hugepages": None if hp is None else bool(hp[0]()),
            "notes": notes}


def memory_state() -> dict:
    """What :func:`tune_memory` did in this process, without tuning (mode ``untuned`` if it never ran)."""
    return dict(_state) if _state is not None else _record("untuned", False, [])


def release_free_memory() -> bool:
    """Give the free memory the allocator keeps back to the system (glibc ``malloc_trim(0)``: the top of
    the heap and every whole free page inside it). For a measurement of one step's own peak memory in a
    process that keeps freed memory (:func:`tune_memory`); True where it ran."""
    libc = _glibc()
    if libc is None:
        return False
    libc.malloc_trim(0)
    return True


def memory_summary(state: Mapping) -> str:
    """One line for a report header: what :func:`tune_memory` did."""
    hp = state.get("numpy_hugepages")
    parts = [f"memory: {state['mode']}",
             "freed arrays kept for reuse" if state.get("retain_freed") else "system allocator thresholds",
             "NumPy huge pages " + ("on" if hp else "off" if hp is not None else "n/a")]
    return "; ".join(parts) + "".join(f" ({n})" for n in state.get("notes", []))


def kernels_cached(environ: Mapping[str, str] | None = None, source: Path | None = None) -> bool | None:
    """Whether numba's on-disk cache holds the blur's main kernel for this interpreter (its index file
    ``fir_fused._bands_parallel-<line>.py<ver>.nbi`` beside the sources, numba's naming); None when
    the cache is elsewhere (``NUMBA_CACHE_DIR``, or a read-only install, where numba falls back to
    the user's cache folder) or the question cannot be answered. A first bake after an
    install compiles every kernel once (139 s for the sample in a fresh clone on 2 cores, 116 s of it
    the blur's): the command line says so.

    The kernel's line is read from the source (``source``, default the installed ``fir_fused.py``)
    with :mod:`ast`, not by importing the module: that import (numba with it) took 0.34 s of every
    command line, a no-op rebake included (Dec 25 2026)."""
    import ast
    import sys

    env = os.environ if environ is None else environ
    if env.get("NUMBA_CACHE_DIR") or env.get("NUMBA_DISABLE_JIT"):
        return None
    try:
        if source is None:
            import skinbake.diffusion

            source = Path(skinbake.diffusion.__file__).parent / "fir_fused.py"
        tree = ast.parse(Path(source).read_text(encoding="utf-8"))
        node = next(n for n in tree.body if isinstance(n, ast.FunctionDef) and n.name == "_bands_parallel")
    except Exception:  # noqa: BLE001 - a question for a message, never a failure
        return None
    # a decorated function's code starts at its first decorator (co_firstlineno, which numba names it by)
    line = min([d.lineno for d in node.decorator_list] + [node.lineno])
    tag = f"py{sys.version_info.major}{sys.version_info.minor}"
    here = Path(source).parent
    index = here / "__pycache__" / f"fir_fused._bands_parallel-{line}.{tag}.nbi"
    if index.is_file():
        return True
    cache = here / "__pycache__"
    if not os.access(cache if cache.is_dir() else here, os.W_OK):  # numba then caches in the user's folder
        return None
    return False
