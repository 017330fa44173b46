"""Each built-in pass's ``output_keys`` are exactly what its results depend on.

A pass's cache key holds only the ``[output]`` keys it lists (and the formats
of its images): a new resolution must not rebake the LUTs or the mesh, and a
key a pass does depend on must rebake it. Checked here by baking the sample
character, changing one ``[output]`` key at a time, and comparing:

- the passes whose key set leaves the key out, and whose needed passes are
  cached, are cached by the next bake, and a forced bake with the new value
  writes them byte for byte as before (the declaration is true: their results
  do not depend on it);
- every other pass rebakes.
"""

from __future__ import annotations

import filecmp
import json
import re
import shutil
from pathlib import Path

import pytest

from skinbake.passes import default_registry
from skinbake.pipeline.config import load_config
from skinbake.pipeline.pass_api import OUTPUT_KEYS
from skinbake.pipeline.runner import bake

REPO = Path(__file__).resolve().parents[2]

#: One other legal value per [output] key (the base config sets resolution 64, padding 4).
CHANGES = {
    "resolution": "resolution = 48",
    "data_format": 'data_format = "exr-float"',
    "color_format": 'color_format = "png16"',
    "padding_px": "padding_px = 2",
    "exr_compression": 'exr_compression = "zip-fast"',
}


def _with_output(toml: str, line: str) -> str:
    key = line.split(" = ")[0]
    body = re.sub(rf"(?m)^{key} = .*\n", "", toml)
    return body.replace("[output]\n", f"[output]\n{line}\n", 1)


def _pass_files(out: Path) -> dict[str, list[Path]]:
    man = json.loads((out / "manifest.json").read_text())
    files: dict[str, list[Path]] = {}
    for o in man["outputs"]:
        files.setdefault(o["pass"], []).append(Path(o["path"]))
    return files


#: Measured times in JSON outputs (the normal comparison's table), which differ from run to run.
TIMINGS = {"seconds", "ms_per_megapixel"}

#: Outputs that render measured times into their pixels (the comparison sheet's per-method numbers).
TIMED_IMAGES = {"normals/normal_comparison_sheet.png"}


def _untimed(obj):
    if isinstance(obj, dict):
        return {k: _untimed(v) for k, v in obj.items() if k not in TIMINGS}
    if isinstance(obj, list):
        return [_untimed(v) for v in obj]
    return obj


def _same(a: Path, b: Path) -> bool:
    if a.suffix == ".json":
        return _untimed(json.loads(a.read_text())) == _untimed(json.loads(b.read_text()))
    return filecmp.cmp(a, b, shallow=False)


def _statuses(result) -> dict[str, str]:
    return {r.name: r.status for r in result.passes}


@pytest.fixture(scope="module")
def base(tmp_path_factory):
    root = tmp_path_factory.mktemp("output_keys")
    char = root / "char"
    shutil.copytree(REPO / "sample_assets" / "sample_head", char)
    toml = char / "skinbake.toml"
    text = re.sub(r"(?m)^resolution = .*\n", "resolution = 64\npadding_px = 4\n", toml.read_text())
    text += "\n[lut]\nsize = [32, 16]\n\n[penumbra]\nsize = [32, 16]\n"
    toml.write_text(text)
    out = root / "base"
    res = bake(char, out, echo=lambda s: None)
    assert set(_statuses(res).values()) == {"baked"}
    return char, out, text


def test_every_output_key_is_covered():
    assert set(CHANGES) == set(OUTPUT_KEYS)


@pytest.mark.parametrize("key", sorted(CHANGES))
def test_a_changed_output_key_rebakes_exactly_the_passes_that_read_it(base, tmp_path, key):
    char, base_out, text = base
    registry = default_registry()
    config = load_config(char)
    planned = list(_statuses(bake(char, base_out, echo=lambda s: None)))  # (a no-op: cached)
    independent: set[str] = set()
    for n in planned:  # (in plan order: a pass's needs come first)
        ks = registry[n].output_key_set(config)
        if ks is not None and key not in ks and all(d in independent for d in registry[n].needs if d in planned):
            independent.add(n)
    work = tmp_path / "char"
    shutil.copytree(char, work)
    (work / "skinbake.toml").write_text(_with_output(text, CHANGES[key]))

    incremental = tmp_path / "incremental"
    shutil.copytree(base_out, incremental)
    status = _statuses(bake(work, incremental, echo=lambda s: None))
    assert {n for n, s in status.items() if s == "cached"} == independent, status

    forced = tmp_path / "forced"
    bake(work, forced, force=True, echo=lambda s: None)
    base_files, forced_files = _pass_files(base_out), _pass_files(forced)
    for name in independent:
        assert forced_files[name] == base_files[name]
        for rel in base_files[name]:
            if str(rel) in TIMED_IMAGES:
                continue
            assert _same(base_out / rel, forced / rel), f"{name}: {rel} depends on output.{key}"
    if key == "resolution":  # what the declarations are for
        assert {"profile", "lut_curvature", "lut_penumbra", "curvature", "mesh_fix"} <= independent
