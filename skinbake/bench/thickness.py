"""``skinbake bench thickness``: quality levels of the thickness bake, against a reference and raw Embree.

On the real head (``../shared/assets/lee_perry_smith``, 50.35 mm per unit;
a generated sphere when the asset is absent or with ``--quick``), thickness is
computed at every welded vertex for each quality level (rays per sample:
draft 16, default 64, high 256, reference 1024) and compared with a
high-ray-count reference (``--reference-rays``, default 4096, a different
seed so the reference is not the same samples). Columns: mean and 95th
percentile absolute error (mm), time, and rays per second.

Embree's raw throughput is measured in the same run on the same scene: the
same number of rays as the default level, incoherent (origins uniform in the
bounding box, uniform directions), handed to ``embreex`` in one call with
nothing else timed. The ratio ours / raw is the cost of generating rays and
reducing hits in numpy. The estimated time of a full texel bake at 1024 x 1024
uses the measured rays per second and the head's chart coverage.

On the head (not with ``--quick``), a last table runs the pass's texel bake
(:func:`skinbake.passes.thickness.texel_thickness`) at ``--texel-size`` with
``texel_step`` 1, 2, 4, 8 and 16 and the auto step with its refinement of
stretched charts (``N+ref``) at the default rays, against every texel at
``--texel-reference-rays``: spacing on the surface at the median texel, texels
given rays, mean / p95 / p99 absolute error (mm), the p95 / p99 over the texels
the refinement takes ("far") and over those short of some of their step's grid
corners ("edge": chart edges, completed from finer grids), time and speed-up
over step 1.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

HEAD_DIR = Path(__file__).resolve().parents[2].parent / "shared" / "assets" / "lee_perry_smith"
HEAD_MM_PER_UNIT = 50.35


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--quick", action="store_true",
                        help="small generated sphere, few rays (an explicit --reference-rays wins)")
    parser.add_argument("--head", type=Path, default=HEAD_DIR, help="folder of the Lee Perry-Smith head")
    parser.add_argument("--reference-rays", type=int, default=None,
                        help="rays of the reference, 1..65536 as [thickness] rays (default 4096; --quick 256)")
    parser.add_argument("--max-distance-mm", type=float, default=50.0,
                        help="saturation depth, in (0, 10000] mm as [thickness] max_distance_mm (default 50)")
    parser.add_argument("--texel-size", type=int, default=1024,
                        help="texture size of the texel_step table (the head only), 16..4096 (default 1024)")
    parser.add_argument("--texel-reference-rays", type=int, default=256,
                        help="rays per texel of that table's reference, every texel, 1..65536 (default 256)")


def _mesh(args) -> tuple[str, np.ndarray, np.ndarray, float | None]:
    """(description, positions_mm, faces, chart coverage at 1024 px or None)."""
    from skinbake.geometry.curvature.surfaces import latlong_sphere

    glb = args.head / "LeePerrySmith.glb"
    if not args.quick and glb.is_file():
        from skinbake.io.meshes import load_mesh
        from skinbake.texture.raster import rasterize_uv

        mesh = load_mesh(glb, HEAD_MM_PER_UNIT)
        coverage = float(rasterize_uv(mesh.corner_uv, 1024, 1024).mask.mean())
        welded = mesh.weld(1e-3)
        return f"real head ({glb.name}, {HEAD_MM_PER_UNIT} mm/unit)", welded.positions_mm, welded.faces, coverage
    n = (12, 24) if args.quick else (60, 120)
    pos, faces = latlong_sphere(20.0, *n)
    return f"sphere r = 20 mm ({'--quick' if args.quick else 'head asset absent'})", pos, faces, None


def run(args: argparse.Namespace) -> int:
    from skinbake.geometry.curvature import vertex_normals
    from skinbake.errors import check_number
    from skinbake.geometry.thickness import QUALITY_RAYS, RayScene, local_thickness_mm

    if args.reference_rays is not None:
        check_number("--reference-rays", args.reference_rays, minimum=1, maximum=65536, integer=True)
    check_number("--max-distance-mm", args.max_distance_mm, above=0.0, maximum=10000.0, unit="mm")
    check_number("--texel-size", args.texel_size, minimum=16, maximum=4096, integer=True, unit="texels")
    check_number("--texel-reference-rays", args.texel_reference_rays, minimum=1, maximum=65536, integer=True)
    what, pos, faces, coverage = _mesh(args)
    normals = vertex_normals(pos, faces)
    scene = RayScene(pos, faces)
    d_mm = args.max_distance_mm
    levels = {k: (min(v, 64) if args.quick else v) for k, v in QUALITY_RAYS.items()}
    ref_rays = args.reference_rays if args.reference_rays is not None else (256 if args.quick else 4096)

    def bake(rays: int, seed: int) -> tuple[float, np.ndarray]:
        t0 = time.perf_counter()
        t = local_thickness_mm(pos, faces, pos, normals, rays=rays, max_distance_mm=d_mm, seed=seed, scene=scene)
        return time.perf_counter() - t0, t

    bake(4, 0)  # warm-up (first Embree call builds its acceleration structure)
    ref_s, ref = bake(ref_rays, 12345)
    print(f"skinbake bench thickness: {what}; {len(pos):,} samples (welded vertices), {len(faces):,} triangles; "
          f"max distance {d_mm:g} mm")
    print(f"reference: {ref_rays} rays per sample, {ref_s:.2f} s; median thickness {np.median(ref):.2f} mm")
    print()
    print(f"{'level':<11}{'rays':>6}{'mean |err| mm':>15}{'p95 |err| mm':>14}{'seconds':>9}{'Mrays/s':>9}")
    rates: dict[str, float] = {}
    for level, rays in levels.items():
        sec, t = bake(rays, 0)
        err = np.abs(t - ref)
        rates[level] = len(pos) * rays / sec
        print(f"{level:<11}{rays:>6}{err.mean():>15.3f}{np.percentile(err, 95):>14.3f}{sec:>9.3f}"
              f"{rates[level] / 1e6:>9.2f}")
    # Embree alone, in one call, nothing else timed: (a) the very rays of the
    # default level, (b) as many incoherent rays (uniform origins in the box, uniform directions)
    from skinbake.geometry.thickness import OFFSET_FRACTION, cosine_hemisphere, inward_rays

    rays = levels["default"]
    offset = OFFSET_FRACTION * scene.diagonal_mm
    o, d, tmax, _ = inward_rays(pos, normals, cosine_hemisphere(rays), np.random.default_rng(0), offset, d_mm)
    o = o.astype(np.float64) + scene.centre_mm  # back to mm: the loop below centres every batch alike
    rng = np.random.default_rng(7)
    ro = rng.uniform(pos.min(axis=0), pos.max(axis=0), size=o.shape)
    rd = rng.normal(size=o.shape)
    rd /= np.linalg.norm(rd, axis=1, keepdims=True)
    print()
    for label, (orig, dirs, far) in {"same rays as default": (o, d, tmax),
                                     "incoherent random rays": (ro, rd, np.full(len(ro), d_mm))}.items():
        o32 = np.ascontiguousarray(orig - scene.centre_mm, dtype=np.float32)
        d32 = np.ascontiguousarray(dirs, dtype=np.float32)
        f32 = np.ascontiguousarray(far, dtype=np.float32)
        t0 = time.perf_counter()
        scene.run_centred(o32, d32, f32)
        raw_s = time.perf_counter() - t0
        raw_rate = len(o32) / raw_s
        print(f"Embree raw, {label} ({len(o32):,}, one embreex call): {raw_s:.3f} s, {raw_rate / 1e6:.2f} Mrays/s; "
              f"ours at default / raw: {rates['default'] / raw_rate:.2f}")
    if coverage is not None:
        texels = coverage * 1024 * 1024
        for level in ("draft", "default"):
            est = texels * levels[level] / rates[level]
            print(f"estimated bake with rays from every texel at 1024 x 1024 ({coverage:.0%} covered), {level}: "
                  f"{est:.1f} s (texel_step 1; the table below: the steps the pass takes by default)")
    _texel_steps(args, d_mm, levels["default"])
    print("(timings on a shared 2-core machine are noisy and pessimistic)")
    return 0


def _texel_steps(args, d_mm: float, rays: int) -> None:
    """The texel bake at ``texel_step`` 1, 2, 4, 8, 16 (the pass's own code,
    :func:`skinbake.passes.thickness.texel_thickness`) against every texel at more rays."""
    from skinbake.geometry.curvature import vertex_normals
    from skinbake.geometry.thickness import RayScene
    from skinbake.io.meshes import load_mesh
    from skinbake.passes.thickness import REFINE_SLACK, texel_spacing_mm, texel_thickness
    from skinbake.texture.raster import rasterize_uv
    from skinbake.texture.subgrid import auto_step, face_spacing_max, refinement_steps

    glb = args.head / "LeePerrySmith.glb"
    if args.quick or not glb.is_file():
        print()
        print("texel_step table: needs the head's UVs (skipped with --quick or without the asset)")
        return
    n = args.texel_size
    mesh = load_mesh(glb, HEAD_MM_PER_UNIT)
    welded = mesh.weld(1e-3)
    scene = RayScene(welded.positions_mm, welded.faces)
    normals = vertex_normals(welded.positions_mm, welded.faces)
    raster = rasterize_uv(mesh.corner_uv, n, n)
    mask = raster.mask
    spacing = texel_spacing_mm(mesh, raster)

    def run(step: int, n_rays: int, seed: int, refine_mm: float | None = None):
        t0 = time.perf_counter()
        made = texel_thickness(welded, scene, normals, raster, step, rays=n_rays, max_distance_mm=d_mm, seed=seed,
                               mesh=mesh, refine_mm=refine_mm)
        return time.perf_counter() - t0, made

    ref_s, ref = run(1, args.texel_reference_rays, 12345)
    ref = ref.values
    auto = auto_step(spacing, 1.0)
    widest = face_spacing_max(mesh.positions_mm[mesh.faces], mesh.corner_uv, n, n)[np.maximum(raster.face, 0)]
    far = (refinement_steps(widest, mask, auto, REFINE_SLACK) < auto)[mask]  # what the auto step refines (1 mm)
    print()
    print(f"texel_step at {n} x {n} ({int(mask.sum()):,} covered texels, median {spacing:.3f} mm per texel), "
          f"{rays} rays; reference every texel at {args.texel_reference_rays} rays ({ref_s:.1f} s); "
          f"'far': the {int(far.sum()):,} texels ({100 * far.mean():.1f} %) whose step-{auto} samples lie over "
          f"{REFINE_SLACK:g} mm apart (widest axis), which auto refines")
    print(f"{'step':>9}{'spacing mm':>12}{'texels w/ rays':>16}{'mean |err| mm':>15}{'p95':>8}{'p99':>8}"
          f"{'far p95':>9}{'far p99':>9}{'edge %':>8}{'edge p95':>9}{'edge p99':>9}{'seconds':>9}{'speed-up':>10}")
    base = None
    rows = [(str(step), step, None) for step in (1, 2, 4, 8, 16)] + [(f"{auto}+ref", auto, REFINE_SLACK)]
    for label, step, refine in rows:
        sec, made = run(step, rays, 0, refine)
        base = sec if base is None else base
        err = np.abs(made.values[mask] - ref[mask])
        fe = err[far] if far.any() else np.zeros(1)
        edge = made.edge[mask]
        ee = err[edge] if edge.any() else np.zeros(1)
        print(f"{label:>9}{step * spacing:>12.2f}{made.samples:>16,}{err.mean():>15.3f}"
              f"{np.percentile(err, 95):>8.3f}{np.percentile(err, 99):>8.3f}{np.percentile(fe, 95):>9.3f}"
              f"{np.percentile(fe, 99):>9.3f}{100 * edge.mean():>8.2f}{np.percentile(ee, 95):>9.3f}"
              f"{np.percentile(ee, 99):>9.3f}{sec:>9.2f}{base / sec:>9.1f}x")
