"""Will a pass fit in memory? A check before it runs, instead of the kernel's OOM killer part-way.

A texture pass's peak memory grows with the output's texel count. Each pass that matters declares
its peak per output texel for a config (:meth:`skinbake.pipeline.pass_api.BakePass.memory_per_texel`:
:attr:`~skinbake.pipeline.pass_api.BakePass.memory_bytes_per_texel`, or
:attr:`~skinbake.pipeline.pass_api.BakePass.memory_for` where a quality level's peak differs),
measured as the maximum resident set size of ``skinbake bake --only PASS --force`` (the peak over
the pass and the passes it needs) on the scanned Lee Perry-Smith head at 4096^2 (detail_normals: the
sample character). ``skinbake bench pass_memory`` measures them again and prints each peak against
the estimate below (target <= 1). Its run of Dec 25 2026 (2-core machine):

=======================  ==============  ===============  ======================
pass (level)             peak at 4096^2  per texel above  declared (margin for
                         (GiB)           the 0.6 GB base  growth and layouts)
=======================  ==============  ===============  ======================
blurred_normals          3.79            207 B            240 B
  blur_quality reference 4.22            234 B            270 B
  blur_quality sheared   3.11            163 B            240 B
diffuse_blur             3.06            160 B            190 B
  quality reference      4.04            223 B            255 B
  quality sheared        2.81            144 B            190 B
detail_normals           1.57             65 B             75 B
thickness                1.33             49 B             57 B
curvature_map            1.01             29 B             35 B
stretch                  1.04             30 B             35 B
=======================  ==============  ===============  ======================

The default-level figures were first measured on Dec 25 2026 with ``/usr/bin/time -v`` (the same
values within 2 %, thickness's then 37 B); the whole bake at 8192^2 then peaked at 14.5 GiB, 222 B
per texel above the base (blurred_normals), within the declared 240. Measured again later that day
(by hand, then with the benchmark), four peaks were past their figures, which the check would have
let start where they could not finish: thickness 49 B against 45 (declared 57 now), the stretch pass
56 B against 35 (its per-texel UV angles in whole-image float64 temporaries, 600 MiB at 4096^2; now
float32 in bands of rows: 30 B), diffuse_blur at ``quality = "reference"`` 223 B against 190 (the
figure is now per level) and at ``"sheared"`` 302 B (its planes were float64; now 144 B).

The estimate is ``BASE_BYTES + bytes_per_texel * W * H``; a pass whose estimate, less what the
process already holds, exceeds the memory available (``MemAvailable``, and a cgroup v2 or v1 limit
where there is one) fails before it starts with a :class:`~skinbake.errors.PipelineError`
naming ``output.resolution``. ``SKINBAKE_MEMORY_CHECK=off`` skips the check (swap, or a machine that
frees memory on demand). Not Linux: no check (the figures are not known there).
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path

from skinbake.errors import PipelineError

#: What a bake process holds before a texture pass's arrays: interpreter, libraries, mesh, inputs.
BASE_BYTES: int = 600_000_000

#: Environment variable: ``off`` skips the check.
ENV = "SKINBAKE_MEMORY_CHECK"

GIB = float(1 << 30)


def estimate_bytes(bytes_per_texel: float, width: int, height: int) -> int:
    """The process's estimated peak while a pass of ``bytes_per_texel`` bakes a ``width x height`` output."""
    return int(BASE_BYTES + bytes_per_texel * width * height)


def plan_peak(passes, config) -> tuple[int, str] | None:
    """The largest estimated peak (bytes, pass name) among ``passes`` (planned passes, each with its
    ``bake_pass``) at ``config``'s output size, each pass's figure for ``config``
    (:meth:`~skinbake.pipeline.pass_api.BakePass.memory_per_texel`); None when none declares one."""
    width, height = config.output.size
    figures = [(pp.bake_pass.memory_per_texel(config), pp.name) for pp in passes]
    peaks = [(estimate_bytes(b, width, height), name) for b, name in figures if b > 0]
    return max(peaks) if peaks else None


def character_peak_bytes(folder: Path) -> int:
    """The estimated peak of a whole bake of the character in ``folder`` (bytes): its plan's largest
    pass (:func:`plan_peak`), :data:`BASE_BYTES` when no pass declares a figure or the config or plan
    is unusable (the bake itself then fails with the error, in a moment). Reads only the config."""
    from skinbake.errors import SkinbakeError
    from skinbake.passes import default_registry
    from skinbake.pipeline.config import load_config
    from skinbake.pipeline.planner import make_plan

    registry = default_registry()
    try:
        config = load_config(Path(folder), registry)
        peak = plan_peak(make_plan(config, registry).passes, config)
    except SkinbakeError:
        return BASE_BYTES
    return BASE_BYTES if peak is None else peak[0]


def check_disabled(environ: Mapping[str, str] | None = None) -> bool:
    """True where ``SKINBAKE_MEMORY_CHECK`` turns the check off."""
    env = os.environ if environ is None else environ
    return env.get(ENV, "").strip().lower() in ("off", "0", "no", "false")


def _meminfo_available(text: str) -> int | None:
    for line in text.splitlines():
        if line.startswith("MemAvailable:"):
            return int(line.split()[1]) * 1024
    return None


#: A cgroup v1 memory limit at or above this is "no limit" (the kernel writes 2^63 rounded to a page).
_V1_UNLIMITED = 1 << 62


def _cgroup_room(root: Path, proc_cgroup: Path = Path("/proc/self/cgroup")) -> int | None:
    """The room under this process's cgroup memory limit (bytes), None without a limit: v2
    ``memory.max - memory.current``, else v1 ``memory.limit_in_bytes - memory.usage_in_bytes``."""
    try:
        lines = proc_cgroup.read_text().splitlines()
    except OSError:
        return None
    for ln in lines:
        parts = ln.split(":", 2)
        if len(parts) != 3:
            continue
        hid, controllers, rel = parts
        rel = rel.strip().lstrip("/")
        try:
            if hid == "0" and controllers == "":
                limit = (root / rel / "memory.max").read_text().strip()
                if limit != "max":
                    return max(0, int(limit) - int((root / rel / "memory.current").read_text().strip()))
            elif "memory" in controllers.split(","):
                limit_n = int((root / "memory" / rel / "memory.limit_in_bytes").read_text().strip())
                if limit_n < _V1_UNLIMITED:
                    return max(0, limit_n - int((root / "memory" / rel / "memory.usage_in_bytes").read_text().strip()))
        except (OSError, ValueError):
            continue
    return None


def available_bytes(meminfo: Path = Path("/proc/meminfo"), cgroup_root: Path = Path("/sys/fs/cgroup"),
                    proc_cgroup: Path = Path("/proc/self/cgroup")) -> int | None:
    """Memory a new allocation can take now (bytes): the least of ``MemAvailable`` and the cgroup's
    room (v2 or v1); None where neither is known."""
    try:
        avail = _meminfo_available(meminfo.read_text())
    except OSError:
        avail = None
    room = _cgroup_room(cgroup_root, proc_cgroup)
    known = [v for v in (avail, room) if v is not None]
    return min(known) if known else None


def resident_bytes() -> int:
    """This process's resident set size now (bytes; 0 where unknown)."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) * 1024
    except OSError:
        pass
    return 0


def check_fits(pass_name: str, bytes_per_texel: float, width: int, height: int, *,
               environ: Mapping[str, str] | None = None, available: int | None = None,
               resident: int | None = None) -> None:
    """Raise :class:`PipelineError` when the pass's estimated peak will not fit (module docstring)."""
    if bytes_per_texel <= 0 or check_disabled(environ):
        return
    avail = available_bytes() if available is None else available
    if avail is None:
        return
    need = estimate_bytes(bytes_per_texel, width, height)
    held = resident_bytes() if resident is None else resident
    if need - held > avail:
        raise PipelineError(
            f"pass {pass_name!r} at output.resolution {width}x{height} needs about {need / GIB:.1f} GiB of memory "
            f"({bytes_per_texel:g} bytes per texel, measured, + {BASE_BYTES / GIB:.1f} GiB); this process holds "
            f"{held / GIB:.1f} GiB and {avail / GIB:.1f} GiB more are available: lower output.resolution, bake "
            f"on a machine with more memory, or set {ENV}=off to try anyway", key="output.resolution")
