"""The CI example workflow: run the same commands its steps run (install step excepted:
the test environment already has skinbake installed from this checkout)."""

from __future__ import annotations

import shutil
import subprocess
import xml.etree.ElementTree as ET

import yaml

from tests.conftest import REPO

WORKFLOW = REPO / "pipelines" / "ci" / "skinbake-assets.yml"


def test_workflow_commands_run_and_produce_junit(tmp_path):
    wf = yaml.safe_load(WORKFLOW.read_text())
    steps = wf["jobs"]["bake-and-validate"]["steps"]
    commands = [s["run"] for s in steps if "run" in s and s.get("id") != "install"]
    assert any("skinbake validate" in c and "--format junit" in c for c in commands)
    work = tmp_path / "repo"
    work.mkdir()
    shutil.copytree(REPO / "sample_assets", work / "sample_assets")
    for cmd in commands:
        r = subprocess.run(["bash", "-euo", "pipefail", "-c", cmd], cwd=work, capture_output=True, text=True,
                           timeout=900)
        assert r.returncode == 0, f"{cmd}\n{r.stdout}\n{r.stderr}"
    reports = sorted((work / "reports").glob("*.xml"))
    assert [p.stem for p in reports] == ["sample_head", "sample_head_b"]
    for rep in reports:
        root = ET.parse(rep).getroot()
        assert root.tag in ("testsuites", "testsuite")
        assert int(root.get("failures", "0")) == 0 and int(root.get("errors", "0")) == 0


def test_workflow_keeps_numbas_kernel_cache_between_runs():
    """A fresh CI machine compiles every kernel (2-3 minutes): the job points NUMBA_CACHE_DIR into the
    workspace and a cache step, before the first command that runs skinbake, keeps that folder,
    keyed on skinbake's sources (numba itself rejects entries whose source or CPU differ)."""
    wf = yaml.safe_load(WORKFLOW.read_text())
    job = wf["jobs"]["bake-and-validate"]
    cache_dir = job["env"]["NUMBA_CACHE_DIR"]
    assert cache_dir == "${{ github.workspace }}/.numba-cache"
    steps = job["steps"]
    at = next(i for i, s in enumerate(steps) if str(s.get("uses", "")).startswith("actions/cache@"))
    first_run = next(i for i, s in enumerate(steps) if "skinbake " in s.get("run", ""))
    assert at < first_run
    with_ = steps[at]["with"]
    assert with_["path"] == ".numba-cache" and cache_dir.endswith("/" + with_["path"])
    assert "hashFiles(" in with_["key"] and "skinbake/**/*.py" in with_["key"]
