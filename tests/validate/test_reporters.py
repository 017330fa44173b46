"""Text, glTF-Validator-style JSON and JUnit XML reports."""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from skinbake.errors import ParameterError
from skinbake.pipeline.pass_api import Registry
from skinbake.validate import validate_character
from skinbake.validate.reporters import render, to_json_dict

CORPUS = Path(__file__).resolve().parent / "corpus"


@pytest.fixture(scope="module")
def broken():
    return validate_character(CORPUS / "msh_flipped_uv", registry=Registry())


@pytest.fixture(scope="module")
def warned():
    return validate_character(CORPUS / "tex_constant", registry=Registry())


def test_text_lists_errors_and_summary(broken):
    text = render(broken, "text")
    assert "error   SB-MSH-005 mesh.obj: face" in text
    assert "SB-MSH-019" not in text  # info hidden unless verbose
    assert "SB-MSH-019" in render(broken, "text", verbose=True)
    assert text.rstrip().splitlines()[-1].startswith(f"{len(broken.errors)} error(s)")


def test_json_follows_gltf_validator_shape(broken):
    d = json.loads(render(broken, "json"))
    assert set(d) >= {"uri", "validatorVersion", "validatedAt", "issues", "info"}
    issues = d["issues"]
    assert issues["numErrors"] == len(broken.errors) >= 1
    assert issues["numWarnings"] == len(broken.warnings)
    assert issues["numHints"] == 0 and issues["truncated"] is False
    assert len(issues["messages"]) == len(broken.findings)
    m = next(m for m in issues["messages"] if m["code"] == "SB-MSH-005")
    assert m["severity"] == 0 and m["file"] == "mesh.obj" and "face" in m["location"]
    assert [m["severity"] for m in issues["messages"]] == sorted(m["severity"] for m in issues["messages"])


def test_json_pointer_for_config_keys():
    r = validate_character(CORPUS / "cfg_unknown_key", registry=Registry())
    m = next(m for m in to_json_dict(r)["issues"]["messages"] if m["code"] == "SB-CFG-003")
    assert m["pointer"] == "/scene_extra" and m["location"] == {"key": "scene_extra"}


def test_junit_one_case_per_check_with_failures(broken):
    root = ET.fromstring(render(broken, "junit"))
    suite = root.find("testsuite")
    cases = suite.findall("testcase")
    assert int(suite.get("tests")) == len(cases) >= len({c.name for c in broken.checks})
    failed = [c for c in cases if c.find("failure") is not None]
    assert int(suite.get("failures")) == len(failed) >= 1
    uv = next(c for c in failed if c.get("name").startswith("mesh.uv"))
    assert uv.find("failure").get("type") in {f.code for f in broken.errors}
    assert uv.get("classname") == "skinbake.validate.mesh"


def test_junit_warnings_fail_only_when_asked(warned):
    assert not warned.errors and warned.warnings
    plain = ET.fromstring(render(warned, "junit")).find("testsuite")
    strict = ET.fromstring(render(warned, "junit", warnings_as_errors=True)).find("testsuite")
    assert plain.get("failures") == "0"
    assert int(strict.get("failures")) >= 1
    out = [c.find("system-out").text for c in plain.findall("testcase") if c.find("system-out") is not None]
    assert any("SB-TEX-016" in t for t in out)


def test_unknown_format_lists_valid(broken):
    with pytest.raises(ParameterError, match="valid: json, junit, text"):
        render(broken, "yaml")
