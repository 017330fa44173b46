"""skinbake.runtime: the process-wide memory settings, each checked in a fresh interpreter."""

from __future__ import annotations

import json
import os
import platform
import subprocess
import sys
from pathlib import Path

import pytest

from skinbake.errors import ParameterError
from skinbake.runtime import memory_mode, memory_summary, user_set_malloc

GLIBC = platform.system() == "Linux" and platform.libc_ver()[0] == "glibc"

# In a fresh process: tune (or not), then allocate, fill and free a 200 MB array twice and count the
# minor page faults of the second time (0 when the freed memory was kept and reused).
_PROBE = """
import json, resource, sys
import numpy as np
from skinbake.runtime import tune_memory
state = tune_memory()
faults = []
for _ in range(2):
    f0 = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    a = np.empty(50_000_000, np.float32); a.fill(1.0); del a
    faults.append(resource.getrusage(resource.RUSAGE_SELF).ru_minflt - f0)
from numpy._core import multiarray as mu
from skinbake.runtime import memory_state, release_free_memory
def rss():
    for line in open("/proc/self/status"):
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024  # MiB
before = rss()
released = release_free_memory()
print(json.dumps({"state": state, "faults": faults, "hugepage": bool(mu._get_madvise_hugepage()),
                  "again": tune_memory() == state and memory_state() == state, "released": released,
                  "rss_drop_mib": before - rss()}))
"""


def _probe(**env) -> dict:
    base = {k: v for k, v in os.environ.items()
            if k not in ("SKINBAKE_MEMORY", "NUMPY_MADVISE_HUGEPAGE", "GLIBC_TUNABLES")
            and not k.startswith("MALLOC_")}
    proc = subprocess.run([sys.executable, "-c", _PROBE], capture_output=True, text=True, env={**base, **env})
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout.strip().splitlines()[-1])


@pytest.mark.skipif(not GLIBC, reason="the allocator thresholds are glibc's (mallopt); this is not glibc")
def test_tuned_keeps_freed_arrays_and_turns_numpy_hugepages_off():
    r = _probe()
    assert r["state"]["mode"] == "tuned"
    assert r["state"]["retain_freed"] is True
    assert r["hugepage"] is False and r["state"]["numpy_hugepages"] is False
    assert r["faults"][0] >= 90  # the first 200 MB is new memory (>= 95 huge pages, or 49k small ones)
    assert r["faults"][1] < 50  # the second reuses the first's pages
    assert r["again"]  # idempotent: the second call returns the first call's record
    assert r["released"] and r["rss_drop_mib"] > 150  # malloc_trim gives the kept 200 MB back


def test_system_mode_changes_nothing():
    r = _probe(SKINBAKE_MEMORY="system")
    assert r["state"] == {"mode": "system", "retain_freed": False, "numpy_hugepages": True, "notes": []}
    assert r["hugepage"] is True  # NumPy's default
    assert r["faults"][1] >= 90  # a 200 MB array is mapped afresh (>= 95 huge pages) and freed each time
    assert r["rss_drop_mib"] < 50  # nothing was kept to give back


def test_user_settings_in_the_environment_are_kept():
    r = _probe(NUMPY_MADVISE_HUGEPAGE="1", MALLOC_MMAP_THRESHOLD_="131072")
    assert r["hugepage"] is True
    assert r["state"]["retain_freed"] is False
    assert r["faults"][1] >= 90
    assert any("NUMPY_MADVISE_HUGEPAGE" in n for n in r["state"]["notes"])
    assert any("glibc malloc" in n for n in r["state"]["notes"])


def test_memory_mode_and_user_malloc_detection():
    assert memory_mode({}) == "tuned"
    assert memory_mode({"SKINBAKE_MEMORY": " System "}) == "system"
    with pytest.raises(ParameterError, match="SKINBAKE_MEMORY='fast'.*tuned, system"):
        memory_mode({"SKINBAKE_MEMORY": "fast"})
    assert not user_set_malloc({"PATH": "/bin"})
    assert user_set_malloc({"MALLOC_TRIM_THRESHOLD_": "0"})
    assert user_set_malloc({"GLIBC_TUNABLES": "glibc.malloc.mmap_threshold=4096"})
    assert not user_set_malloc({"GLIBC_TUNABLES": "glibc.cpu.hwcaps=-AVX2"})


def test_memory_state_before_tuning_reports_untuned():
    code = "import json; from skinbake.runtime import memory_state; print(json.dumps(memory_state()))"
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    st = json.loads(proc.stdout)
    assert st["mode"] == "untuned" and st["retain_freed"] is False and st["numpy_hugepages"] is True


def test_memory_summary_line():
    line = memory_summary({"mode": "tuned", "retain_freed": True, "numpy_hugepages": False, "notes": []})
    assert line == "memory: tuned; freed arrays kept for reuse; NumPy huge pages off"
    line = memory_summary({"mode": "system", "retain_freed": False, "numpy_hugepages": True, "notes": ["x"]})
    assert line.endswith("NumPy huge pages on (x)")


def test_cli_rejects_a_bad_memory_mode_with_one_line():
    env = {**os.environ, "SKINBAKE_MEMORY": "bogus"}
    proc = subprocess.run([sys.executable, "-m", "skinbake", "bench", "nosuch"], capture_output=True, text=True,
                          env=env)
    assert proc.returncode == 1
    assert proc.stderr.strip().splitlines() == [
        "skinbake: error: environment variable SKINBAKE_MEMORY='bogus': expected one of tuned, system"]


def test_kernels_cached_reads_numbas_index_file_of_the_blur_kernel(tmp_path):
    """True with the index file numba writes for ``fir_fused._bands_parallel`` (at the line numba
    names it by, the imported function's co_firstlineno), False without it, None when the cache lives
    elsewhere."""
    import sys

    from skinbake import runtime
    from skinbake.diffusion import fir_fused

    fn = fir_fused._bands_parallel.py_func
    fake = tmp_path / "fir_fused.py"
    fake.write_text(Path(fir_fused.__file__).read_text())
    assert runtime.kernels_cached({}, source=fake) is False
    (tmp_path / "__pycache__").mkdir()
    tag = f"py{sys.version_info.major}{sys.version_info.minor}"
    (tmp_path / "__pycache__" / f"fir_fused._bands_parallel-{fn.__code__.co_firstlineno}.{tag}.nbi").write_text("")
    assert runtime.kernels_cached({}, source=fake) is True
    assert runtime.kernels_cached({}, source=tmp_path / "missing.py") is None
    assert runtime.kernels_cached({"NUMBA_CACHE_DIR": "/elsewhere"}, source=fake) is None


def test_kernels_cached_is_unknown_for_a_read_only_install(tmp_path, monkeypatch):
    """An install whose folder this user cannot write (numba then caches in the user's folder): None,
    not False (no "first bake compiles" message for a cache that may well be warm elsewhere). The
    tests run as root, for whom every folder is writable: the permission is what ``os.access``
    answers, so it answers "read-only" here for the fake install's folders only."""
    import os

    from skinbake import runtime
    from skinbake.diffusion import fir_fused

    fake = tmp_path / "fir_fused.py"
    fake.write_text(Path(fir_fused.__file__).read_text())
    real_access = os.access
    monkeypatch.setattr(os, "access", lambda p, mode, *a, **k: False if Path(p).is_relative_to(tmp_path)
                        and mode & os.W_OK else real_access(p, mode, *a, **k))
    assert runtime.kernels_cached({}, source=fake) is None  # no __pycache__, folder read-only
    (tmp_path / "__pycache__").mkdir()
    assert runtime.kernels_cached({}, source=fake) is None  # __pycache__ read-only
    monkeypatch.setattr(os, "access", real_access)
    assert runtime.kernels_cached({}, source=fake) is False  # writable, no index: a first bake compiles


def test_kernels_cached_does_not_import_numba():
    """The question is asked by every bake command line (a no-op rebake included): answering it must
    not import the kernels' module, nor numba (0.34 s)."""
    import subprocess
    import sys

    code = ("import sys; from skinbake.runtime import kernels_cached; kernels_cached(); "
            "print('skinbake.diffusion.fir_fused' in sys.modules, 'numba' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.split() == ["False", "False"]


# The same, in a thread other than the main one: glibc gives it an arena of 64 MiB heaps, where a
# 200 MB request was mapped afresh (and unmapped on free) whatever M_MMAP_THRESHOLD said.
_THREAD_PROBE = """
import json, resource, threading
import numpy as np
from skinbake.runtime import tune_memory
state = tune_memory()
faults = []
def work():
    for _ in range(2):
        f0 = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
        a = np.empty(50_000_000, np.float32); a.fill(1.0); del a
        faults.append(resource.getrusage(resource.RUSAGE_SELF).ru_minflt - f0)
t = threading.Thread(target=work); t.start(); t.join()
print(json.dumps({"state": state, "faults": faults}))
"""


@pytest.mark.skipif(not GLIBC, reason="the allocator's arenas are glibc's (mallopt); this is not glibc")
@pytest.mark.parametrize("mode", ["tuned", "system"])
def test_a_thread_reuses_freed_arrays_only_when_tuned(mode):
    base = {k: v for k, v in os.environ.items()
            if k not in ("SKINBAKE_MEMORY", "NUMPY_MADVISE_HUGEPAGE", "GLIBC_TUNABLES") and not k.startswith("MALLOC_")}
    proc = subprocess.run([sys.executable, "-c", _THREAD_PROBE], capture_output=True, text=True,
                          env={**base, "SKINBAKE_MEMORY": mode})
    assert proc.returncode == 0, proc.stderr
    r = json.loads(proc.stdout.strip().splitlines()[-1])
    assert r["faults"][0] >= 90  # new memory the first time
    if mode == "tuned":
        assert r["state"]["retain_freed"] is True and r["faults"][1] < 50  # one arena: the freed 200 MB reused
    else:
        assert r["faults"][1] >= 90  # the thread's own arena mapped it afresh


def test_a_worker_environment_carries_the_tuned_allocator_settings():
    from skinbake.runtime import MMAP_THRESHOLD, TRIM_THRESHOLD, worker_environment

    assert worker_environment({}) == {"MALLOC_MMAP_THRESHOLD_": str(MMAP_THRESHOLD),
                                      "MALLOC_TRIM_THRESHOLD_": str(TRIM_THRESHOLD), "MALLOC_ARENA_MAX": "1"}
    assert worker_environment({"SKINBAKE_MEMORY": "system"}) == {}
    assert worker_environment({"MALLOC_ARENA_MAX": "4"}) == {}  # the user's own allocator settings win
