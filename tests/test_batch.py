"""Batches: local processes and a real dask.distributed LocalCluster; one failure never stops the rest."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from skinbake import batch
from skinbake.errors import ParameterError
from tests.pipeline.fake_passes import make_character

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(autouse=True)
def _environment_restored():
    """A dask Nanny started in this process writes its pre-spawn environment (MALLOC_TRIM_THRESHOLD_)
    into os.environ, where the next test would read it as the user's allocator settings."""
    saved = dict(os.environ)
    yield
    os.environ.clear()
    os.environ.update(saved)


@pytest.fixture()
def characters(tmp_path):
    root = tmp_path / "chars"
    scene = "[[scene.lights]]\nrole = 'key'\n"
    make_character(root / "a", scene=scene)
    make_character(root / "b", scene=scene)
    bad = make_character(root / "broken", scene=scene)
    text = (bad / "skinbake.toml").read_text()
    (bad / "skinbake.toml").write_text(text.replace("mm_per_unit = 10.0", "mm_per_unit = 0"))
    return root


def test_find_characters(characters):
    assert [p.name for p in batch.find_characters(characters)] == ["a", "b", "broken"]


def test_local_batch_continues_past_a_failure(characters, tmp_path):
    results = batch.run_local(characters, tmp_path / "out", workers=2)
    by = {r["character"].split("/")[-1]: r for r in results}
    assert by["a"]["status"] == "ok" and by["b"]["status"] == "ok"
    assert by["broken"]["status"] == "failed" and "mesh.mm_per_unit" in by["broken"]["error"]
    assert by["broken"]["key"] == "mesh.mm_per_unit"  # machine-readable, for a CI step to point at
    assert by["broken"]["exit_status"] == 1 and "exit_status" not in by["a"]  # (as a --json failure says)
    assert by["broken"]["file"] == str(characters / "broken" / "skinbake.toml")
    assert (tmp_path / "out" / "a" / "manifest.json").is_file()
    assert {r["memory"] for r in results} == {"tuned"}  # the pool's workers ran runtime.tune_memory


def test_local_batch_rejects_a_bad_memory_mode_before_starting(characters, tmp_path, monkeypatch):
    monkeypatch.setenv("SKINBAKE_MEMORY", "huge")
    with pytest.raises(ParameterError, match="SKINBAKE_MEMORY='huge'"):
        batch.run_local(characters, tmp_path / "out", workers=2)
    assert not (tmp_path / "out").exists()


def test_dask_local_cluster_batch(characters, tmp_path):
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        r = subprocess.run([sys.executable, "-m", "skinbake", "batch", str(characters), "-o", str(tmp_path / "out"),
                            "--scheduler", cluster.scheduler_address, "--json"],
                           capture_output=True, text=True, timeout=600)
        from distributed import Client

        with Client(cluster.scheduler_address) as client:  # the batch set its workers up on their main thread
            seen = client.run(lambda dask_worker: ("skinbake-main-thread-setup" in dask_worker.plugins,
                                                   "pymeshlab" in sys.modules))
        assert seen and all(v == (True, True) for v in seen.values()), seen
    assert r.returncode == 1, r.stderr  # one character is broken
    summary = json.loads(r.stdout)
    assert summary["characters"] == 3 and summary["ok"] == 2 and summary["failed"] == 1
    assert "broken" in r.stderr  # streamed progress names the failing character
    ok = [x for x in summary["results"] if x["status"] == "ok"]
    assert all(x["outputs"] for x in ok)


@pytest.mark.parametrize("args, message, code", [
    (("-j", "0"), "-j/--jobs must be >= 1; got 0", 2),  # bad usage, as argparse's "-j abc"
    (("--summary", "{clash}/s.json"), "{clash} is a file, not a folder", 1),
])
def test_batch_cli_rejects_bad_jobs_and_summary_paths_before_baking(characters, tmp_path, args, message, code):
    clash = tmp_path / "afile"
    clash.write_text("x")
    args = [a.format(clash=clash) for a in args]
    r = subprocess.run([sys.executable, "-m", "skinbake", "batch", str(characters), "-o", str(tmp_path / "out"),
                        *args], capture_output=True, text=True, timeout=600)
    assert r.returncode == code and "Traceback" not in r.stderr, r.stderr
    assert message.format(clash=clash) in r.stderr
    assert not (tmp_path / "out").exists()  # nothing baked


def test_two_characters_with_one_output_folder_both_fail_naming_each_other(tmp_path):
    """``X`` (a character) holding ``X/X`` (another): both mapped to OUT/X, took turns replacing each
    other's outputs, and were reported "ok"."""
    root = tmp_path / "X"
    make_character(root)
    make_character(root / "X")
    make_character(root / "other")
    results = batch.run_local(root, tmp_path / "out", workers=1)
    by = {r["character"]: r for r in results}
    assert by[str(root / "other")]["status"] == "ok"
    for me, them in ((root, root / "X"), (root / "X", root)):
        r = by[str(me)]
        assert r["status"] == "failed"
        assert f"its output folder {tmp_path / 'out' / 'X'} is also that of {them}" in r["error"]
    assert not (tmp_path / "out" / "X").exists()


def test_a_dead_worker_fails_its_character_only(characters, tmp_path, monkeypatch):
    """A worker killed mid-batch (BrokenProcessPool) ended the batch with exit 3, no results and no
    summary; now its character is failed and the others keep their results."""
    from concurrent.futures import Future
    from concurrent.futures.process import BrokenProcessPool

    class Pool:  # runs tasks in-process; the one for "b" dies as a killed worker would
        def __init__(self, **kw):
            pass

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            return False

        def submit(self, fn, character, out_dir, force):
            fut: Future = Future()
            if character.endswith("/b"):
                fut.set_exception(BrokenProcessPool("A process in the process pool was terminated abruptly"))
            else:
                fut.set_result(fn(character, out_dir, force))
            return fut

    monkeypatch.setattr(batch, "ProcessPoolExecutor", Pool)
    results = batch.run_local(characters, tmp_path / "out", workers=2)
    by = {r["character"].split("/")[-1]: r for r in results}
    assert by["a"]["status"] == "ok" and by["broken"]["status"] == "failed"
    assert by["b"]["status"] == "failed"
    assert by["b"]["error"].startswith("worker process failed: BrokenProcessPool: A process in the process pool")
    assert batch.summarise(results)["failed"] == 2


@pytest.mark.parametrize("address", ["notaurl", "tcp://"])
def test_a_malformed_scheduler_address_names_the_option(characters, tmp_path, address):
    with pytest.raises(ParameterError, match=f"--scheduler '{address}': not a dask scheduler address"):
        batch.run_dask(characters, tmp_path / "out", address)


def test_bakes_in_threads_of_one_process_take_turns(characters, tmp_path):
    # a dask worker with several threads runs several tasks at once: two bakes in threads of one
    # process broke each other (pymeshlab's subdivision failed in both), so a process bakes one at a time
    import os
    import threading
    from concurrent.futures import ThreadPoolExecutor

    batch.main_thread_setup()  # (as a dask worker's plugin does: pymeshlab first imported here, not in a thread)
    before = os.fstat(2)
    inside, most = [0], [0]
    lock = threading.Lock()
    real = batch._bake_one

    def counted(*args, **kwargs):
        with lock:
            inside[0] += 1
            most[0] = max(most[0], inside[0])
        try:
            return real(*args, **kwargs)
        finally:
            with lock:
                inside[0] -= 1

    batch._bake_one, saved = counted, real
    try:
        with ThreadPoolExecutor(2) as pool:
            results = list(pool.map(lambda n: batch.bake_character(str(characters / n), str(tmp_path / n)), "ab"))
    finally:
        batch._bake_one = saved
    assert [r["status"] for r in results] == ["ok", "ok"] and most[0] == 1
    assert max(r["queued_seconds"] for r in results) > 0.0  # the second waited for the first
    after = os.fstat(2)
    assert (after.st_dev, after.st_ino) == (before.st_dev, before.st_ino)  # stderr is still stderr


def test_overlapping_library_stderr_blocks_restore_stderr():
    # each block swapping fd 2 on its own left it on /dev/null when two threads overlapped and the
    # first one in left first (the second restored the /dev/null it had saved)
    import os
    import threading

    from skinbake.io.images import _library_stderr

    before = os.fstat(2)
    a_in, b_in, a_out = threading.Event(), threading.Event(), threading.Event()

    def first():
        with _library_stderr():
            a_in.set()
            b_in.wait(5)
        a_out.set()

    def second():
        a_in.wait(5)
        with _library_stderr():
            b_in.set()
            a_out.wait(5)

    threads = [threading.Thread(target=first), threading.Thread(target=second)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(10)
    after = os.fstat(2)
    assert (after.st_dev, after.st_ino) == (before.st_dev, before.st_ino)


def test_a_subdivision_in_a_thread_after_the_main_thread_setup_exits_cleanly(tmp_path):
    # a process that first imported pymeshlab in a non-main thread aborted at exit (SIGABRT) after a
    # subdivision there; batch.main_thread_setup, run first on the main thread, prevents it
    script = tmp_path / "thread_subdivision.py"
    script.write_text(
        "import threading\n"
        "from pathlib import Path\n"
        "from skinbake.batch import main_thread_setup\n"
        "main_thread_setup()\n"
        "def work():\n"
        "    from skinbake.geometry.seams import drop_zero_area_faces, weld_skinmesh\n"
        "    from skinbake.geometry.subdivision import subdivide\n"
        "    from skinbake.io.meshes import load_mesh\n"
        f"    m = load_mesh(Path({str(REPO / 'sample_assets' / 'sample_head' / 'head.obj')!r}), 10.0)\n"
        "    w = drop_zero_area_faces(weld_skinmesh(m, 0.001))\n"
        "    print(len(subdivide(w.positions_mm, w.faces, iterations=2, corner_uv=w.corner_uv).faces))\n"
        "t = threading.Thread(target=work)\n"
        "t.start()\n"
        "t.join()\n")
    r = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0 and r.stdout.strip() == "327680", (r.returncode, r.stderr[-500:])


def test_memory_admission_counts_running_peaks_and_idle_workers():
    from skinbake.pipeline.memory import BASE_BYTES

    gib = 1 << 30
    adm = batch.MemoryAdmission(10 * gib, workers=3)
    assert adm.admits(40 * gib)  # nothing runs: a bake too big for the budget runs alone (its check says why)
    adm.start("a", 6 * gib)
    # 6 running + 3 new + one idle worker's base
    assert adm.admits(10 * gib - 6 * gib - BASE_BYTES) and not adm.admits(10 * gib - 6 * gib - BASE_BYTES + 1)
    adm.start("b", 2 * gib)
    assert adm.admits(2 * gib) and not adm.admits(2 * gib + 1)  # no idle worker left to count
    adm.start("c", 1)
    assert not adm.admits(0)  # every worker busy
    adm.finish("a")
    assert adm.admits(6 * gib)
    assert batch.MemoryAdmission(None, workers=2).admits(1 << 60)  # no budget: only the worker count


def test_a_batch_runs_its_bakes_one_at_a_time_when_two_do_not_fit(characters, tmp_path):
    """``-j 2`` started every bake at once: two large characters on one machine passed their own
    memory checks and then ran out of memory together. Now a bake starts only when its estimated
    peak fits beside the running ones'."""
    results = batch.run_local(characters, tmp_path / "out", workers=2, memory_budget=1)
    ok = sorted((r for r in results if r["status"] == "ok"), key=lambda r: r["started_at"])
    assert len(ok) == 2
    assert ok[0]["finished_at"] <= ok[1]["started_at"]  # never both at once
    assert sum(r["memory_wait_seconds"] > 0 for r in results) >= 1
    assert all(r["estimated_peak_gib"] > 0 for r in results)
    lines = list(batch.iter_summary_lines(batch.summarise(results)))
    assert lines[-2].startswith("memory: 2 bake(s) waited") and "estimated peaks" in lines[-2], lines
    assert lines[-1] == "2 ok, 1 failed, of 3 character(s)"
    # with room for all, none waits
    results = batch.run_local(characters, tmp_path / "out2", workers=2, memory_budget=1 << 50)
    assert [r["memory_wait_seconds"] for r in results] == [0.0, 0.0, 0.0]
    assert not any(ln.startswith("memory: ") for ln in batch.iter_summary_lines(batch.summarise(results)))


def test_character_peak_is_the_largest_planned_pass_at_the_output_resolution(tmp_path):
    from skinbake.passes import default_registry
    from skinbake.pipeline.config import load_config
    from skinbake.pipeline.memory import BASE_BYTES, character_peak_bytes
    from skinbake.pipeline.planner import make_plan

    sample = REPO / "sample_assets" / "sample_head"
    registry = default_registry()
    config = load_config(sample, registry)
    w, h = config.output.size
    declared = {"blurred_normals": 240, "diffuse_blur": 190, "detail_normals": 75, "thickness": 45,
                "curvature_map": 35, "stretch": 35}  # the table of skinbake.pipeline.memory
    planned = [pp.name for pp in make_plan(config, registry).passes]
    expected = BASE_BYTES + max(declared[n] for n in planned if n in declared) * w * h
    assert character_peak_bytes(sample) == expected
    broken = make_character(tmp_path / "broken")
    (broken / "skinbake.toml").write_text("not toml = = =")
    assert character_peak_bytes(broken) == BASE_BYTES  # the bake reports the config error itself


def test_a_bake_gives_its_freed_memory_back(characters, tmp_path, monkeypatch):
    import skinbake.runtime

    calls = []
    monkeypatch.setattr(skinbake.runtime, "release_free_memory", lambda: calls.append(1) or True)
    r = batch.bake_character(str(characters / "a"), str(tmp_path / "a"))
    assert r["status"] == "ok" and calls == [1] and r["started_at"] <= r["finished_at"]


def test_pymeshlab_first_needed_off_the_main_thread_is_a_clear_error_not_an_abort_at_exit(tmp_path):
    # the test above's script without batch.main_thread_setup exited 134 (SIGABRT at exit) in 3 runs of 3
    # (Dec 25 2026); that first import off the main thread is now refused, naming the remedy
    script = tmp_path / "thread_no_setup.py"
    script.write_text(
        "import threading\n"
        "import numpy as np\n"
        "import scipy.ndimage, numba\n"
        "from skinbake.errors import PipelineError\n"
        "def work():\n"
        "    from skinbake.geometry.subdivision import subdivide\n"
        "    pos = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], float)\n"
        "    faces = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])\n"
        "    try:\n"
        "        subdivide(pos, faces, iterations=1)\n"
        "    except PipelineError as exc:\n"
        "        print('refused:', exc)\n"
        "t = threading.Thread(target=work, name='baker')\n"
        "t.start()\n"
        "t.join()\n"
        "import sys\n"
        "print('pymeshlab' in sys.modules)\n")
    r = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, (r.returncode, r.stderr[-500:])
    lines = r.stdout.splitlines()
    assert lines[0].startswith("refused: pymeshlab is first needed in thread 'baker', not the main thread")
    assert "skinbake.batch.main_thread_setup()" in lines[0] and lines[1] == "False"


def test_a_local_dask_batch_has_no_per_worker_memory_limit_and_admits_by_memory(characters, tmp_path, monkeypatch):
    """LocalCluster's default gives each worker the machine's memory / workers: its nanny restarted the
    worker baking an 8192^2 head at 95 % of 11.8 GiB, again on each retry, until the task failed. Now
    the local cluster's workers have no dask limit and the batch admits bakes by memory, as -j N.
    Its workers start with the tuned allocator variables in their environment at exec (glibc reads
    them then): a 200 MB array freed and allocated again in a task takes no new page faults. (Passed
    as the Nanny's ``env``, they reached the worker's os.environ only after it started: it kept dask's
    MALLOC_TRIM_THRESHOLD_=65536 and took 852 and 868 faults here, 0 now; 146,496 once the batch's
    plugin had turned NumPy's huge pages off; a bake of the head at 4096^2 took 11.1 M faults and
    32.6 s of system time against 1.0 M and 5.0 s in a tuned process-pool worker, as -j N's.)"""
    import distributed

    from skinbake.runtime import worker_environment

    made = []

    def start_state():
        import resource

        import numpy as np

        with open("/proc/self/environ", "rb") as f:
            env = dict(x.split("=", 1) for x in f.read().decode().split("\0") if "=" in x)
        a = np.ones(25_000_000)
        del a
        f0 = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
        for _ in range(3):
            a = np.ones(25_000_000)
            del a
        return {k: v for k, v in env.items() if k.startswith("MALLOC_")}, \
            resource.getrusage(resource.RUSAGE_SELF).ru_minflt - f0

    class Recording(distributed.LocalCluster):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            with distributed.Client(self) as client:
                workers = list(client.scheduler_info()["workers"])
                made.append((kwargs, [client.submit(start_state, workers=[w], pure=False).result() for w in workers]))

    monkeypatch.setattr(distributed, "LocalCluster", Recording)
    for k in [k for k in os.environ if k.startswith("MALLOC_") or k == "GLIBC_TUNABLES"]:
        monkeypatch.delenv(k)  # (the user's own allocator settings would be kept as set)
    before = dict(os.environ)
    results = batch.run_dask(characters, tmp_path / "out", "local", memory_budget=1)
    assert dict(os.environ) == before  # (a Nanny sets its pre-spawn environment in its parent's too)
    assert made and made[0][0]["memory_limit"] == 0
    want = worker_environment(before)
    assert want and all(env == want and faults < 50 for env, faults in made[0][1]), made[0][1]
    ok = sorted((r for r in results if r["status"] == "ok"), key=lambda r: r["started_at"])
    assert len(ok) == 2 and ok[0]["finished_at"] <= ok[1]["started_at"]
    assert sum(r["memory_wait_seconds"] > 0 for r in results) >= 1
    assert {r["status"] for r in results if r["character"].endswith("broken")} == {"failed"}


def test_a_character_too_large_for_every_cluster_worker_fails_at_once_naming_the_limit(characters, tmp_path):
    from distributed import LocalCluster

    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None,
                      memory_limit="300MiB") as cluster:
        results = batch.run_dask(characters, tmp_path / "out", cluster.scheduler_address)
    assert [r["status"] for r in results] == ["failed"] * 3
    a = next(r for r in results if r["character"].endswith("/a"))
    assert "its bake needs about 0.6 GiB and the largest worker of tcp://" in a["error"]
    assert "dask memory_limit 0.3 GiB x terminate 0.95" in a["error"] and "--memory-limit" in a["error"]
    assert a["key"] == "output.resolution" and a["exit_status"] == 1 and a["estimated_peak_gib"] == 0.56
    assert not (tmp_path / "out").exists()  # nothing was submitted
