"""``skinbake bench pass_memory``: each texture pass's peak memory in a fresh process, against the figure it declares.

The bake's memory check (:mod:`skinbake.pipeline.memory`) estimates a pass's
peak as ``BASE_BYTES + bytes_per_texel * W * H`` from the figure the pass
declares for the config (:meth:`skinbake.pipeline.pass_api.BakePass.memory_per_texel`).
Those figures are measurements, and code changes move them: this benchmark
measures them again the way the module's table was made. For each planned pass
that declares a figure, a fresh Python process runs ``skinbake bake CHAR -o
TMP --only PASS --force --no-report -q`` (the pass and the passes it needs)
and reports its own peak resident set size (``getrusage``); the table prints
that peak, the check's estimate from the declared figure and their ratio
(**target <= 1**: the estimate covers the pass; above 1, the check can let the
pass start on a machine where it is then killed part-way), and the peak's
bytes per output texel above ``BASE_BYTES`` beside the declared figure (at
small sizes the base's own size, below ``BASE_BYTES``, makes it negative).

Character: the scanned Lee Perry-Smith head when ``../shared`` has it (a
generated folder beside the bench's temporary output: its mesh and 1024^2
maps, a key light with shadows, a back light, environment light and
``diffusion = "both"``: every pass but detail normals), else the bundled
sample; ``--character DIR`` takes any character folder. ``--size`` sets
``output.resolution`` (default 4096); ``--blur-quality`` sets ``[diffuse_blur]
quality`` and ``[normals] blur_quality`` (their peaks differ by level);
``--quick``: the sample at 256^2 (a smoke run).
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from skinbake.bench.blur import HEAD, MAX_SIZE, MIN_SIZE

SAMPLE = Path(__file__).resolve().parents[2] / "sample_assets" / "sample_head"

#: The scanned head's files the generated character reads (``HEAD``'s folder).
HEAD_FILES = ("LeePerrySmith.glb", "Map-COL.jpg", "Infinite-Level_02_Tangent_SmoothUV.jpg")

HEAD_TOML = """name = "lee_perry_smith"
[mesh]
path = "LeePerrySmith.glb"
mm_per_unit = 50.35
flip_v = true
[textures.albedo]
path = "Map-COL.jpg"
encoding = "srgb"
[textures.normal]
path = "Infinite-Level_02_Tangent_SmoothUV.jpg"
green = "opengl"
[output]
resolution = {size}
[scene]
environment = true
diffusion = "both"
[[scene.lights]]
role = "key"
direction = [0.5, 0.4, 0.75]
shadows = true
[[scene.lights]]
role = "back"
direction = [-0.2, 0.3, -0.93]
"""

BLUR_LEVELS = ("draft", "default", "high", "reference", "sheared")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--size", type=int, default=None,
                        help=f"output.resolution, {MIN_SIZE}..{MAX_SIZE} (default 4096; 256 with --quick)")
    parser.add_argument("--character", type=Path, default=None,
                        help="character folder (default: the scanned head if present, else the bundled sample)")
    parser.add_argument("--passes", nargs="+", default=None, help="only these passes (default: every planned "
                        "pass that declares a figure)")
    parser.add_argument("--blur-quality", choices=BLUR_LEVELS, default=None,
                        help="[diffuse_blur] quality and [normals] blur_quality (default: the config's)")
    parser.add_argument("--quick", action="store_true", help="the bundled sample at 256^2 (options given explicitly "
                        "win)")


def _character(args: argparse.Namespace, size: int, folder: Path) -> tuple[Path, str]:
    """A copy of the character folder with ``output.resolution = size`` (and the blur levels), and its name."""
    from skinbake.errors import UsageError

    char = folder / "character"
    if args.character is not None:
        src = Path(args.character)
        if not (src / "skinbake.toml").is_file():
            raise UsageError(f"--character {src}: no skinbake.toml there")
        shutil.copytree(src, char)
        name = src.name
    elif HEAD.is_file() and not args.quick:
        char.mkdir()
        for f in HEAD_FILES:
            shutil.copy2(HEAD.parent / f, char / f)
        (char / "skinbake.toml").write_text(HEAD_TOML.format(size=size))
        name = "Lee Perry-Smith head (every effect but detail normals)"
    else:
        shutil.copytree(SAMPLE, char)
        name = "bundled sample"
    toml = char / "skinbake.toml"
    out = _set_key(toml.read_text(encoding="utf-8"), "output", "resolution", str(size))
    if args.blur_quality is not None:
        out = _set_key(out, "diffuse_blur", "quality", f'"{args.blur_quality}"')
        out = _set_key(out, "normals", "blur_quality", f'"{args.blur_quality}"')
    toml.write_text(out, encoding="utf-8")
    return char, name


def _set_key(text: str, section: str, key: str, value: str) -> str:
    """TOML ``text`` with ``key = value`` in table ``[section]`` (replaced there, added to the table, or a
    new table at the end)."""
    lines = text.splitlines()
    start = next((i for i, ln in enumerate(lines) if ln.strip() == f"[{section}]"), None)
    if start is None:
        return text.rstrip("\n") + f"\n\n[{section}]\n{key} = {value}\n"
    end = next((i for i in range(start + 1, len(lines)) if lines[i].lstrip().startswith("[")), len(lines))
    for i in range(start + 1, end):
        if lines[i].split("=", 1)[0].strip() == key and "=" in lines[i]:
            lines[i] = f"{key} = {value}"
            return "\n".join(lines) + "\n"
    lines.insert(start + 1, f"{key} = {value}")
    return "\n".join(lines) + "\n"


def _child(argv: list[str]) -> dict:
    """Run in the fresh process: the command line's bake, then this process's peak RSS (KiB on Linux)."""
    import resource

    from skinbake.cli import main

    rc = main(argv)
    return {"rc": rc, "maxrss_kib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss}


def _measure(char: Path, out: Path, name: str) -> int:
    """Peak RSS (bytes) of ``skinbake bake char --only name --force`` in a fresh process."""
    from skinbake.errors import PipelineError

    argv = ["bake", str(char), "-o", str(out), "--only", name, "--force", "--no-report", "-q"]
    code = f"import json; from skinbake.bench.pass_memory import _child; print(json.dumps(_child({argv!r})))"
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    lines = proc.stdout.strip().splitlines()
    res = json.loads(lines[-1]) if proc.returncode == 0 and lines else None
    if res is None or res["rc"] != 0:
        tail = (proc.stderr or proc.stdout).strip().splitlines()[-1:] or ["(no output)"]
        raise PipelineError(f"bench pass_memory: the bake of pass {name!r} failed: {tail[0]}")
    return int(res["maxrss_kib"]) * 1024


def run(args: argparse.Namespace) -> int:
    from skinbake.errors import UsageError, check_number
    from skinbake.passes import default_registry
    from skinbake.pipeline import memory
    from skinbake.pipeline.config import load_config
    from skinbake.pipeline.planner import make_plan

    if args.size is not None:
        check_number("--size", args.size, minimum=MIN_SIZE, maximum=MAX_SIZE, integer=True, unit="texels")
    size = args.size if args.size is not None else (256 if args.quick else 4096)
    registry = default_registry()
    with tempfile.TemporaryDirectory(prefix="skinbake-bench-pass-memory-") as tmp:
        char, label = _character(args, size, Path(tmp))
        config = load_config(char, registry)
        planned = [pp.name for pp in make_plan(config, registry).passes]
        figures = {n: registry[n].memory_per_texel(config) for n in planned}
        names = [n for n in planned if figures[n] > 0] if args.passes is None else list(args.passes)
        unknown = [n for n in names if n not in figures]
        if unknown:
            raise UsageError(f"--passes: {', '.join(unknown)} not in this character's plan "
                             f"(planned: {', '.join(planned)})")
        w, h = config.output.size
        print(f"each pass's peak RSS in a fresh process (skinbake bake --only PASS --force: the pass and the passes "
              f"it needs), {label}, output {w}x{h}; per texel above BASE_BYTES = {memory.BASE_BYTES / 1e9:.1f} GB")
        head = (f"{'pass':18s} {'peak GiB':>9s} {'estimate GiB':>13s} {'peak/estimate':>14s} "
                f"{'B/texel':>8s} {'declared':>9s}")
        print(head)
        print("-" * len(head))
        worst = 0.0
        for i, name in enumerate(names):
            peak = _measure(char, Path(tmp) / f"out{i}", name)
            decl = figures[name]
            est = memory.estimate_bytes(decl, w, h)
            worst = max(worst, peak / est)
            per = (peak - memory.BASE_BYTES) / (w * h)
            print(f"{name:18s} {peak / memory.GIB:9.2f} {est / memory.GIB:13.2f} {peak / est:14.2f} "
                  f"{per:8.0f} {decl:9.0f}")
    print(f"largest peak / estimate {worst:.2f} (target <= 1: {'met' if worst <= 1.0 else 'NOT met'}; "
          "B/texel: the peak above BASE_BYTES per output texel, the figure a pass declares)")
    return 0
