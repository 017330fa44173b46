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
