"""The command line: one-line errors, exit codes, no tracebacks, --json summaries."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tests.pipeline.fake_passes import make_character


def run_cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "skinbake", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, timeout=600)


def test_bad_config_is_one_line_and_exit_1(tmp_path):
    root = make_character(tmp_path / "c")
    (root / "skinbake.toml").write_text('[mesh]\npath = "mesh.obj"\nmm_per_unit = -3\n')
    r = run_cli("bake", root, "-o", tmp_path / "out")
    assert r.returncode == 1
    assert "Traceback" not in r.stderr
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "mesh.mm_per_unit" in lines[0] and "skinbake.toml" in lines[0]
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())


def test_missing_folder_is_a_clear_error(tmp_path):
    r = run_cli("plan", tmp_path / "nowhere")
    assert r.returncode == 1 and "config file not found" in r.stderr and "Traceback" not in r.stderr


def test_a_mesh_given_instead_of_its_folder_is_one_line_naming_the_folder(tmp_path):
    root = make_character(tmp_path / "c")
    r = run_cli("bake", root / "mesh.obj", "-o", tmp_path / "out")
    assert r.returncode == 1 and "Traceback" not in r.stderr
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and f"this is a mesh file: pass its folder {root}" in lines[0], r.stderr
    assert not (tmp_path / "out").exists()


def test_usage_error_exit_2():
    r = run_cli("bake")
    assert r.returncode == 2 and "Traceback" not in r.stderr


@pytest.mark.parametrize("args", [["bake", "{root}", "-o", ""], ["plan", " "], ["lut", "curvature", "-o", ""],
                                  ["validate", "{root}", "--output", ""]])
def test_an_empty_path_argument_is_a_usage_error(tmp_path, args):
    """``Path("")`` is the current folder: ``bake -o ""`` baked every output into it and exited 0."""
    root = make_character(tmp_path / "c")
    r = run_cli(*[a.format(root=root) for a in args], cwd=tmp_path)
    assert r.returncode == 2 and "an empty path" in r.stderr and "Traceback" not in r.stderr, r.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c"]


def test_unknown_benchmark_lists_valid_ones():
    r = run_cli("bench", "nonsense")
    assert r.returncode == 2 and "valid:" in r.stderr


def test_corrupt_texture_is_a_clear_error_naming_the_file(tmp_path):
    root = make_character(tmp_path / "c", scene="effects = ['texture_space_diffusion']\n")
    (root / "albedo.png").write_bytes(b"\x89PNG\r\n\x1a\n" + b"\x00" * 20)
    r = run_cli("bake", root, "-o", tmp_path / "out")
    assert r.returncode == 1, r.stderr
    assert "albedo.png" in r.stderr and "Traceback" not in r.stderr


def test_plan_json(tmp_path):
    root = make_character(tmp_path / "c", scene="[[scene.lights]]\nrole = 'back'\n")
    r = run_cli("plan", root, "--json")
    assert r.returncode == 0, r.stderr
    data = json.loads(r.stdout)
    assert data["character"] == "tiny"
    assert "translucency" in data["effects"]


def test_progress_only_on_a_terminal(tmp_path):
    """Piped stderr (CI, make) gets no progress bars or escape codes; a pty gets rich's live display."""
    import os
    import pty

    root = make_character(tmp_path / "c", scene="[[scene.lights]]\nrole = 'key'\n")
    r = run_cli("bake", root, "-o", tmp_path / "out")
    assert r.returncode == 0, r.stderr
    assert "\x1b[" not in r.stderr
    # under a pseudo-terminal the progress display is drawn (escape sequences appear)
    pid, fd = pty.fork()
    if pid == 0:  # child: becomes the bake, with the pty as its terminal
        os.execv(sys.executable, [sys.executable, "-m", "skinbake", "bake", str(root), "-o", str(tmp_path / "out2")])
    chunks = []
    while True:
        try:
            data = os.read(fd, 4096)
        except OSError:
            break
        if not data:
            break
        chunks.append(data)
    _, status = os.waitpid(pid, 0)
    assert os.waitstatus_to_exitcode(status) == 0
    assert b"\x1b[" in b"".join(chunks)


def test_depfile_that_cannot_be_written_fails_before_the_bake(tmp_path):
    root = make_character(tmp_path / "c")
    (tmp_path / "afile").write_text("x")
    r = run_cli("bake", root, "-o", tmp_path / "out", "--depfile", tmp_path / "afile" / "deps" / "c.d")
    assert r.returncode == 1 and "Traceback" not in r.stderr and "internal error" not in r.stderr
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert lines == [f"skinbake: error: {tmp_path / 'afile' / 'deps'}: cannot create the folder of the depfile c.d: "
                     f"{tmp_path / 'afile'} is a file, not a folder"], r.stderr
    assert not (tmp_path / "out").exists()  # nothing baked
    (tmp_path / "adir").mkdir()
    r = run_cli("bake", root, "-o", tmp_path / "out", "--depfile", tmp_path / "adir")
    assert r.returncode == 1 and "cannot write the depfile: it is a folder" in r.stderr
    assert not (tmp_path / "out").exists()


def test_depfile_folder_is_created_like_the_output_folder(tmp_path):
    root = make_character(tmp_path / "c")
    dep = tmp_path / "deps" / "nested" / "c.d"
    r = run_cli("bake", root, "-o", tmp_path / "out", "--depfile", dep, "-q")
    assert r.returncode == 0, r.stderr
    assert dep.read_text().startswith(f"{tmp_path / 'out' / 'manifest.json'}:")


def test_output_under_a_file_is_one_line_naming_the_file(tmp_path):
    """Every command that writes: an output path under a file fails in one line (exit 1, or 2 for
    validate's report), naming the file in the way; no traceback, no 'internal error'."""
    root = make_character(tmp_path / "c")
    assert run_cli("bake", root, "-o", tmp_path / "out", "-q").returncode == 0
    clash = tmp_path / "afile"
    clash.write_text("x")
    cases = [
        (("bake", root, "-o", clash / "out"), 1),
        (("preview", tmp_path / "out", "-o", clash / "p.png"), 1),
        (("compare-normals", "--size", "16", "-o", clash / "cmp"), 1),
        (("validate", root, "--format", "junit", "-o", clash / "r.xml"), 2),
        (("bench", "lut", "--quick", "--plot", clash / "p.png"), 1),  # before the runs, not after
    ]
    for args, code in cases:
        r = run_cli(*args)
        lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
        assert r.returncode == code, (args, r.stderr)
        assert "Traceback" not in r.stderr and "internal error" not in r.stderr, (args, r.stderr)
        assert f"{clash} is a file, not a folder" in lines[-1], (args, r.stderr)
    assert clash.read_text() == "x"


def test_json_failure_is_json_on_stdout(tmp_path):
    """``--json`` (bake, plan, batch): a failure prints {"status": "failed", ...} on stdout beside the
    one-line error on stderr (stdout used to be empty, which breaks a CI step that parses it); success
    says "status": "ok"."""
    root = make_character(tmp_path / "c")
    (root / "skinbake.toml").write_text('[mesh]\npath = "mesh.obj"\nmm_per_unit = -3\n')
    for args in (("bake", root, "-o", tmp_path / "out", "--json"), ("plan", root, "--json"),
                 ("batch", tmp_path / "nowhere", "--json")):
        r = run_cli(*args)
        data = json.loads(r.stdout)
        assert r.returncode == 1 and data["status"] == "failed" and data["exit_status"] == 1, (args, r.stdout)
        assert data["command"] == args[0] and data["error"] in r.stderr
        if args[0] != "batch":  # a config error names its file and key for the CI step
            assert data["file"] == str(root / "skinbake.toml") and data["key"] == "mesh.mm_per_unit", data
    good = make_character(tmp_path / "g")
    r = run_cli("bake", good, "-o", tmp_path / "out_g", "--json")
    assert r.returncode == 0 and json.loads(r.stdout)["status"] == "ok"
    r = run_cli("bake", root, "-o", tmp_path / "out")  # without --json: stdout stays empty
    assert r.returncode == 1 and r.stdout == ""


def test_sigterm_discards_the_staged_files_and_exits_143(tmp_path):
    """A cancelled CI job (SIGTERM) unwinds like Ctrl-C: the pass in progress discards its staged
    files (they used to stay, for the next bake to remove), and the exit status is 128 + 15."""
    import shutil
    import signal
    import time

    from tests.conftest import REPO

    # the smallest texture first; a larger one where the machine was fast (or this process slow)
    # enough for the whole bake to finish before the signal: each try is a fresh bake
    for resolution in (256, 512, 1024):
        char = tmp_path / f"char{resolution}"
        shutil.copytree(REPO / "sample_assets" / "sample_head", char)
        toml = char / "skinbake.toml"
        toml.write_text(toml.read_text().replace("resolution = 512", f"resolution = {resolution}"))
        out = tmp_path / f"out{resolution}"
        proc = subprocess.Popen([sys.executable, "-m", "skinbake", "bake", str(char), "-o", str(out), "-q"],
                                stderr=subprocess.PIPE, text=True)
        deadline = time.monotonic() + 120
        while not list(out.glob("*.exr")) and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.02)  # until the first pass has committed: the bake is under way
        if proc.poll() is None:
            break
        proc.communicate(timeout=120)
    assert proc.poll() is None, "the bake finished before it could be terminated, even at 1024^2"
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 143, err
    assert "skinbake: terminated" in err and "Traceback" not in err
    assert not [p for p in out.rglob("*") if p.name.startswith(".skinbake-tmp-")]


def test_a_command_that_finishes_after_a_swallowed_sigterm_exits_143(monkeypatch, capsys):
    """A command that returns normally although SIGTERM arrived (a library swallowed its exception)
    is reported as terminated, exit 143: a cancelled CI job never reads as a success."""
    import os
    import signal
    import time

    from skinbake import cli
    from skinbake.commands import plan
    from tests.conftest import REPO

    def swallowing_run(args):
        try:
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(0.5)
        except BaseException:  # noqa: BLE001
            pass
        return 0

    monkeypatch.setattr(plan, "run", swallowing_run)
    before = signal.getsignal(signal.SIGTERM), signal.getsignal(signal.SIGINT)
    assert cli.main(["plan", str(REPO / "sample_assets" / "sample_head")]) == 143
    assert "skinbake: terminated" in capsys.readouterr().err
    assert (signal.getsignal(signal.SIGTERM), signal.getsignal(signal.SIGINT)) == before


def _with_specular(root: Path) -> Path:
    from skinbake.io.images import write_image

    write_image(root / "spec.png", np.full((8, 8, 1), 0.5, np.float32), fmt="png8")
    toml = root / "skinbake.toml"
    toml.write_text(toml.read_text().replace("[output]", '[textures.specular]\npath = "spec.png"\n[output]'))
    return root / "spec.png"


def test_a_file_only_the_report_reads_is_in_the_manifest_and_the_depfile(tmp_path):
    """The specular mask is read by the report's preview (and validate), by no pass: it was missing
    from the depfile (make never re-ran validate for it) and a change to it left report.html stale.
    It is now hashed in the manifest's other_inputs (a change rewrites the manifest, so the report is
    rebuilt; no pass rebakes) and listed in the depfile."""
    import json

    from skinbake.io.images import write_image

    root = make_character(tmp_path / "c", scene="effects = ['preintegrated_skin']\n")
    spec = _with_specular(root)
    out, dep = tmp_path / "out", tmp_path / "c.d"
    r = run_cli("bake", root, "-o", out, "--depfile", dep, "-q")
    assert r.returncode == 0, r.stderr
    assert f"  {spec} \\" in dep.read_text() or f"  {spec}\n" in dep.read_text()
    man = json.loads((out / "manifest.json").read_text())
    assert "specular" in man["other_inputs"] and "mesh" not in man["other_inputs"]
    report = (out / "report.html").read_text()
    write_image(spec, np.full((8, 8, 1), 0.9, np.float32), fmt="png8")
    r = run_cli("bake", root, "-o", out, "--depfile", dep, "--json")
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["baked"] == []
    again = json.loads((out / "manifest.json").read_text())
    assert again["other_inputs"]["specular"]["hash"] != man["other_inputs"]["specular"]["hash"]
    assert (out / "report.html").read_text() != report  # rebuilt from the new manifest


def test_a_touched_input_brings_the_default_depfile_target_up_to_date_for_make(tmp_path):
    """An input touched but not changed: the bake rewrites nothing, so OUT/manifest.json stayed older
    than the input and make (or ninja) ran the bake again at every build. The default target's
    modification time is brought up to the newest input's; its content is unchanged."""
    import shutil
    import subprocess

    if shutil.which("make") is None:
        pytest.fail("GNU make is required (installed by .ci/run)")
    root = make_character(tmp_path / "c", scene="effects = ['preintegrated_skin']\n")
    out, dep = tmp_path / "out", tmp_path / "c.d"
    assert run_cli("bake", root, "-o", out, "--depfile", dep, "-q", "--no-report").returncode == 0
    manifest = out / "manifest.json"
    before = manifest.read_bytes()
    future = manifest.stat().st_mtime + 100
    os.utime(root / "mesh.obj", (future, future))
    (tmp_path / "Makefile").write_text(f"{manifest}:\n\tfalse\ninclude {dep}\n")
    assert subprocess.run(["make", "-q", str(manifest)], cwd=tmp_path).returncode == 1  # out of date
    assert run_cli("bake", root, "-o", out, "--depfile", dep, "-q", "--no-report").returncode == 0
    assert manifest.read_bytes() == before
    assert manifest.stat().st_mtime >= future
    assert subprocess.run(["make", "-q", str(manifest)], cwd=tmp_path).returncode == 0  # up to date


def test_a_usage_error_with_json_is_a_json_failure_on_stdout():
    """README: with --json a failure prints {"status": "failed", ...} on stdout; a usage error
    (argparse, exit 2) printed nothing there."""
    r = run_cli("bake", "x", "--json", "--only")
    assert r.returncode == 2
    out = json.loads(r.stdout)
    assert out == {"status": "failed", "command": "bake", "exit_status": 2,
                   "error": "skinbake bake: argument --only: expected at least one argument"}
    assert "expected at least one argument" in r.stderr


def test_a_signal_during_an_import_is_deferred_to_the_next_check(tmp_path, monkeypatch):
    """SIGTERM that lands in a module's import is recorded, not raised there (an exception inside a
    native extension's initialisation aborted the process: OpenImageIO's nanobind enum_create, exit
    -6 instead of 143 in a CI run); the import completes and the next check raises Terminated."""
    import importlib
    import signal

    from skinbake import signals

    (tmp_path / "slow_native_like.py").write_text(
        "import os, signal, time\n"
        "os.kill(os.getpid(), signal.SIGTERM)\n"
        "time.sleep(0.3)\n"
        "FINISHED = True\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    previous = signals.install()
    try:
        mod = importlib.import_module("slow_native_like")
        assert mod.FINISHED and signals.received() == signal.SIGTERM
        with pytest.raises(signals.Terminated):
            signals.check()
    finally:
        signals.restore(previous)


def test_an_unknown_pass_in_only_is_bad_usage_and_validate_takes_the_config_file(tmp_path):
    root = make_character(tmp_path / "c")
    r = run_cli("bake", root, "-o", tmp_path / "out", "--only", "bogus")
    assert r.returncode == 2 and "--only: unknown pass 'bogus'; valid:" in r.stderr, r.stderr
    assert not (tmp_path / "out").exists()
    folder = run_cli("validate", root, "--format", "json")
    toml = run_cli("validate", root / "skinbake.toml", "--format", "json")  # as bake and plan take it
    assert toml.returncode == folder.returncode
    assert json.loads(toml.stdout)["issues"] == json.loads(folder.stdout)["issues"]
    other = tmp_path / "notes.txt"
    other.write_text("x")
    r = run_cli("validate", other)
    assert r.returncode == 2 and "is a file, not a character folder" in r.stderr


def test_a_scene_that_calls_for_nothing_says_so(tmp_path):
    root = make_character(tmp_path / "c", scene="")
    r = run_cli("bake", root, "-o", tmp_path / "out")
    assert r.returncode == 0 and "the scene calls for no effect: nothing to bake" in r.stderr, r.stderr
