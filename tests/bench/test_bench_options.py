"""``skinbake bench NAME``: options that make no sense are one-line errors naming the option, before any
run (``--quick`` included: an explicit value wins over its defaults, so a bad one is still an error);
failures are the project's errors, never a bare ``SystemExit`` or an internal error."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from skinbake.cli import main
from skinbake.errors import PipelineError


@pytest.mark.parametrize("argv, message", [
    # was "internal error: KeyError: 'draft'"
    (["lut", "--quick", "--no-plot", "--repeat", "0"], "--repeat: expected an integer >= 1, got 0"),
    (["lut", "--quick", "--no-plot", "--repeat", "-2"], "--repeat: expected an integer >= 1, got -2"),
    (["lut", "--quick", "--no-plot", "--size", "0", "8"], "--size: expected an integer 1..16384 texels, got 0"),
    (["lut", "--quick", "--no-plot", "--reference-rows", "-1"], "--reference-rows: expected an integer >= 0, got -1"),
    (["lut", "--quick", "--no-plot", "--profile", "dipole:"],
     "--profile: empty preset in profile 'dipole:'; valid: dipole, dipole:skin1, dipole:skin2"),
    (["blur", "--quick", "--sizes", "64", "0"], "--sizes: expected an integer 16..16384 texels, got 0"),
    (["blur", "--quick", "--samples", "0"], "--samples: expected an integer >= 1, got 0"),
    (["blur", "--quick", "--repeat", "0"], "--repeat: expected an integer >= 1, got 0"),
    (["blur", "--quick", "--texels-per-mm", "-10"], "--texels-per-mm: expected a finite number > 0, got -10.0"),
    (["blur", "--quick", "--texels-per-mm", "nan"], "--texels-per-mm: expected a finite number > 0, got nan"),
    (["blur", "--quick", "--fir-max-size", "0"], "--fir-max-size: expected an integer >= 1 texels, got 0"),
    (["blur", "--quick", "--slow-baselines-max-size", "-1"],
     "--slow-baselines-max-size: expected an integer >= 1 texels, got -1"),
    (["curvature", "--quick", "--vertices", "0"], "--vertices: expected an integer >= 1, got 0"),
    (["curvature", "--quick", "--repeat", "0"], "--repeat: expected an integer >= 1, got 0"),
    (["curvature", "--quick", "--smoothing-mm", "-1"],
     "--smoothing-mm: expected a finite number in [0, 100] mm, got -1.0"),
    (["memory", "--quick", "--size", "0"], "--size: expected an integer 16..16384 texels, got 0"),
    (["memory", "--quick", "--rounds", "0"], "--rounds: expected an integer >= 1, got 0"),
    (["pass_memory", "--quick", "--size", "0"], "--size: expected an integer 16..16384 texels, got 0"),
    (["mesh", "--quick", "--iterations", "-1"], "--iterations: expected an integer 0..4, got -1"),
    (["mesh", "--quick", "--scale-mm", "inf"], "--scale-mm: expected a finite number (mm), got inf"),
    (["mesh", "--quick", "--scheme", "bad"], "unknown --scheme 'bad'; valid: butterfly, loop, ls3_loop, midpoint"),
    (["normals", "--quick", "--size", "0"], "--size: expected an integer 8..8192 texels, got 0"),
    (["normals", "--quick", "--numpy-size", "-4"], "--numpy-size: expected an integer 8..8192 texels, got -4"),
    (["normals", "--quick", "--repeats", "0"], "--repeats: expected an integer >= 1, got 0"),
    (["thickness", "--quick", "--reference-rays", "0"], "--reference-rays: expected an integer 1..65536, got 0"),
    (["thickness", "--quick", "--texel-size", "8"], "--texel-size: expected an integer 16..4096 texels, got 8"),
    (["thickness", "--quick", "--texel-reference-rays", "0"],
     "--texel-reference-rays: expected an integer 1..65536, got 0"),
    (["thickness", "--quick", "--max-distance-mm", "0"],
     "--max-distance-mm: expected a finite number in (0, 10000] mm, got 0.0"),
])
def test_bad_numeric_options_are_one_line_errors_before_any_run(capsys, argv, message):
    assert main(["bench", *argv]) == 2  # an option out of range is bad usage
    captured = capsys.readouterr()
    assert captured.err.strip() == f"skinbake: error: {message}"
    assert captured.out == ""  # nothing ran


def test_an_explicit_option_wins_over_quick(capsys):
    assert main(["bench", "normals", "--quick", "--size", "64"]) == 0
    assert "64x64 pair" in capsys.readouterr().out


@pytest.mark.parametrize("kind, message", [
    ("empty", "{p}/skinbake.toml: config file not found"),           # was exit 2 and no message
    ("missing", "{p}: no such character folder"),                     # was internal error: FileNotFoundError
    ("file", "{p}: is a file, not a character folder (one holding skinbake.toml)"),  # NotADirectoryError
])
def test_bench_pipeline_needs_a_character_folder(tmp_path, capsys, kind, message):
    path = tmp_path / kind
    if kind == "empty":
        path.mkdir()
    elif kind == "file":
        path.write_text("x")
    assert main(["bench", "pipeline", str(path)]) == 1
    assert capsys.readouterr().err.strip() == f"skinbake: error: {message.format(p=path)}"


def test_bench_pipeline_a_failed_bake_is_a_pipeline_error(tmp_path):
    from skinbake.bench.pipeline import _cli

    with pytest.raises(PipelineError, match=r"^bench pipeline: `skinbake bake` failed \(exit status 1\): "
                                            rf"{tmp_path / 'nowhere'}: config file not found"):
        _cli("bake", str(tmp_path / "nowhere"), "-o", str(tmp_path / "out"))


def test_bench_memory_child_failures_are_pipeline_errors(tmp_path, monkeypatch):
    import skinbake.diffusion.blur
    from skinbake.bench import memory

    case = tmp_path / "uniform.npz"
    np.savez(case, stretch=np.full((16, 16, 2), 0.1, np.float32), mask=np.ones((16, 16), bool))
    monkeypatch.setattr(skinbake.diffusion.blur, "blur_stack",
                        lambda img, *args, **kwargs: [np.full(img.shape, np.nan, np.float32)])
    with pytest.raises(PipelineError, match="the blur stack of uniform.npz gave non-finite values"):
        memory._child(str(case))  # was SystemExit("non-finite output")
    with pytest.raises(PipelineError, match=r"^bench memory: the benchmark child \(system, none.npz\) failed "
                                            r"\(exit status 1\): FileNotFoundError"):
        memory._spawn(tmp_path / "none.npz", "system")  # was RuntimeError: an internal error


def test_a_system_exit_with_a_message_is_printed(capsys, monkeypatch):
    """``SystemExit("text")`` reaching the CLI prints ``skinbake: error: text`` (it exited 2 silently)."""
    import skinbake.bench.pipeline

    def run(args):
        raise SystemExit("bench pipeline: something went wrong")

    monkeypatch.setattr(skinbake.bench.pipeline, "run", run)
    assert main(["bench", "pipeline", str(Path("."))]) == 2
    assert capsys.readouterr().err.strip() == "skinbake: error: bench pipeline: something went wrong"
