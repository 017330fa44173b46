"""``skinbake validate``: exit statuses, formats, report files."""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

import skinbake.passes
from skinbake.cli import main
from skinbake.pipeline.pass_api import Registry

CORPUS = Path(__file__).resolve().parent / "corpus"


@pytest.fixture(autouse=True)
def empty_registry(monkeypatch):
    """The command with no passes registered: results depend on the validator only."""
    monkeypatch.setattr(skinbake.passes, "default_registry", lambda: Registry())


def test_clean_exits_0(capsys):
    assert main(["validate", str(CORPUS / "clean")]) == 0
    assert "0 error(s), 0 warning(s)" in capsys.readouterr().out


def test_errors_exit_1(capsys):
    assert main(["validate", str(CORPUS / "msh_nonmanifold_edge")]) == 1
    assert "SB-MSH-011" in capsys.readouterr().out


def test_warnings_exit_0_unless_warnings_as_errors():
    assert main(["validate", str(CORPUS / "tex_constant")]) == 0
    assert main(["validate", str(CORPUS / "tex_constant"), "--warnings-as-errors"]) == 1


def test_missing_folder_exits_2(capsys, tmp_path):
    assert main(["validate", str(tmp_path / "nope")]) == 2
    err = capsys.readouterr().err
    assert "could not run" in err and "Traceback" not in err


def test_crashing_check_exits_2(monkeypatch, capsys):
    import skinbake.validate.mesh_checks as mc

    def boom(v):
        raise RuntimeError("simulated bug")

    monkeypatch.setattr(mc, "check_topology", boom)
    assert main(["validate", str(CORPUS / "clean"), "--format", "json"]) == 2
    d = json.loads(capsys.readouterr().out)
    assert d["info"]["complete"] is False
    assert any(m["code"] == "SB-VAL-001" and "simulated bug" in m["message"] for m in d["issues"]["messages"])


def test_json_to_stdout(capsys):
    assert main(["validate", str(CORPUS / "tex_nan"), "--format", "json"]) == 1
    d = json.loads(capsys.readouterr().out)
    assert d["issues"]["numErrors"] >= 1


def test_junit_report_file(tmp_path, capsys):
    report = tmp_path / "reports" / "validate.xml"
    assert main(["validate", str(CORPUS / "tex_nan"), "--format", "junit", "-o", str(report)]) == 1
    captured = capsys.readouterr()
    assert captured.out == ""  # the report went to the file; a text summary to stderr
    assert "SB-TEX-006" in captured.err
    suite = ET.parse(report).getroot().find("testsuite")
    assert int(suite.get("failures")) >= 1


def test_unwritable_report_exits_2(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    assert main(["validate", str(CORPUS / "clean"), "-o", str(blocker / "sub" / "r.txt")]) == 2


def test_output_folder_option(tmp_path, capsys):
    assert main(["validate", str(CORPUS / "clean"), "--output", str(tmp_path / "none")]) == 1
    assert "SB-OUT-001" in capsys.readouterr().out


def test_bad_format_is_usage_error():
    assert main(["validate", str(CORPUS / "clean"), "--format", "yaml"]) == 2


def test_list_codes(capsys):
    assert main(["validate", "--list-codes"]) == 0
    out = capsys.readouterr().out
    assert "SB-CFG-001  error" in out and "SB-MSH-019  info" in out


def test_list_codes_as_json(capsys):
    """``--list-codes --format json`` is a JSON list of the code table (it printed the text table)."""
    from skinbake.validate.codes import CODES

    assert main(["validate", "--list-codes", "--format", "json"]) == 0
    table = json.loads(capsys.readouterr().out)
    assert [row["code"] for row in table] == list(CODES)
    assert table[0] == {"code": "SB-CFG-001", "severity": 0, "severityName": "error",
                        "title": CODES["SB-CFG-001"].title}
    assert {row["severityName"] for row in table} == {"error", "warning", "info"}
    assert all(row["severity"] == int(CODES[row["code"]].severity) for row in table)
    assert main(["validate", "--list-codes", "--format", "junit"]) == 2  # not silently text
    assert capsys.readouterr().err.strip() == ("skinbake: error: --list-codes: --format junit is not supported; "
                                               "use text or json")


def test_character_required_without_list_codes():
    assert main(["validate"]) == 2


def test_ignore_drops_codes(capsys):
    folder = str(CORPUS / "msh_nonmanifold_edge")
    assert main(["validate", folder, "--format", "json"]) == 1
    codes = {m["code"] for m in json.loads(capsys.readouterr().out)["issues"]["messages"] if m["severity"] == 0}
    assert main(["validate", folder, "--ignore", ",".join(sorted(codes))]) == 0


def test_ignore_unknown_code_is_an_error(capsys):
    assert main(["validate", str(CORPUS / "clean"), "--ignore", "SB-XYZ-001"]) == 2
    assert "valid:" in capsys.readouterr().err


def test_missing_folder_still_writes_the_junit_report(tmp_path):
    report = tmp_path / "r.xml"
    assert main(["validate", str(tmp_path / "nope"), "--format", "junit", "-o", str(report)]) == 2
    suite = ET.parse(report).getroot().find("testsuite")
    assert suite.get("errors") == "1" and suite.find("testcase/failure").get("type") == "SB-VAL-001"


def test_list_codes_writes_the_report_file(tmp_path, capsys):
    """``--list-codes -o FILE`` writes the table to FILE (it printed to stdout and ignored -o)."""
    out = tmp_path / "ci" / "codes.json"
    assert main(["validate", "--list-codes", "--format", "json", "-o", str(out)]) == 0
    assert capsys.readouterr().out == ""
    assert json.loads(out.read_text())[0]["code"] == "SB-CFG-001"
    blocker = tmp_path / "file"
    blocker.write_text("x")
    assert main(["validate", "--list-codes", "-o", str(blocker / "codes.txt")]) == 2
    assert "cannot write report" in capsys.readouterr().err
