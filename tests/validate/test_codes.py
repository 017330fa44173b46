"""The code table is the single source of finding codes."""

from __future__ import annotations

import re
from pathlib import Path

from skinbake.validate import CODES

PACKAGE = Path(__file__).resolve().parents[2] / "skinbake" / "validate"
CODE_RE = re.compile(r'"(SB-[A-Z]+-\d{3})"')


def _used_codes() -> set[str]:
    used = set()
    for f in PACKAGE.glob("*.py"):
        if f.name != "codes.py":
            used |= set(CODE_RE.findall(f.read_text()))
    return used


def test_every_emitted_code_is_in_the_table():
    assert _used_codes() <= set(CODES), _used_codes() - set(CODES)


def test_every_table_code_is_emitted_somewhere():
    assert set(CODES) <= _used_codes(), set(CODES) - _used_codes()


def test_codes_are_well_formed_and_unique():
    assert all(re.fullmatch(r"SB-(CFG|TEX|MSH|OUT|LUT|BLR|SEAM|VAL)-\d{3}", c) for c in CODES)
    titles = [c.title for c in CODES.values()]
    assert len(titles) == len(set(titles))
