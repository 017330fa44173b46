"""``skinbake bench mesh``: weld + subdivide + displace, timed per stage, against the naive path.

The skinbake path: weld seams and stray duplicates, subdivide the welded
mesh (pymeshlab, uniform), displace along one normal per position with the
map reconciled per position, build the export layout, verify.

The naive path a user would take: hand the mesh *as stored* to pymeshlab,
subdivide it the same way, then move every vertex along its pymeshlab vertex
normal by the map sampled at its own UV. Its crack gap is the largest
distance between output vertices that coincided before displacement.

Target (issue 5): weld + subdivide + displace of the real head at 2 Loop
iterations under 5 s. ``--quick`` runs a small generated UV sphere instead
(a test smoke-runs it in well under a second of work).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

HEAD_DIR = Path(__file__).resolve().parents[2].parent / "shared" / "assets" / "lee_perry_smith"
HEAD_MESH = "LeePerrySmith.glb"
HEAD_DISPLACEMENT = "Infinite-Level_02_Disp_NoSmoothUV-4096.jpg"
HEAD_MM_PER_UNIT = 50.35
TARGET_S = 5.0


def uv_sphere(n_lat: int = 12, n_lon: int = 24, radius_mm: float = 10.0):
    """A latitude-longitude sphere split along a UV seam, as a mesh file would store it.

    Ring vertices at polar angle ``pi i / n_lat`` (i = 1..n_lat-1) and azimuth
    ``2 pi j / n_lon`` (j = 0..n_lon: the column j = n_lon repeats j = 0 with
    u = 1, the seam); each pole is stored once per longitude segment (u at the
    segment centre), so the poles are split too. UV: u = j / n_lon,
    v = 1 - i / n_lat. Returns (positions_mm (V, 3), faces (F, 3), uv (V, 2)),
    with ``(n_lat - 1) + 2`` seam-split positions and no degenerate triangle.
    """
    pos, uv = [], []
    for i in range(1, n_lat):
        th = np.pi * i / n_lat
        for j in range(n_lon + 1):
            ph = 2.0 * np.pi * (j % n_lon) / n_lon  # j = n_lon: the very same float azimuth as j = 0
            pos.append((np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)))
            uv.append((j / n_lon, 1.0 - i / n_lat))

    def ring(i: int, j: int) -> int:
        return (i - 1) * (n_lon + 1) + j

    faces = []
    for i in range(1, n_lat - 1):
        for j in range(n_lon):
            a, b, c, d = ring(i, j), ring(i, j + 1), ring(i + 1, j), ring(i + 1, j + 1)
            faces += [(a, c, b), (b, c, d)]
    north = len(pos)
    for j in range(n_lon):
        pos.append((0.0, 0.0, 1.0))
        uv.append(((j + 0.5) / n_lon, 1.0))
    south = len(pos)
    for j in range(n_lon):
        pos.append((0.0, 0.0, -1.0))
        uv.append(((j + 0.5) / n_lon, 0.0))
    for j in range(n_lon):
        faces.append((north + j, ring(1, j), ring(1, j + 1)))
        faces.append((south + j, ring(n_lat - 1, j + 1), ring(n_lat - 1, j)))
    return (np.asarray(pos, dtype=np.float64) * radius_mm, np.asarray(faces, dtype=np.int64),
            np.asarray(uv, dtype=np.float64))


def seam_ramp_map(size: int = 64) -> np.ndarray:
    """(size, size) height map h = u: 0 on the u = 0 side of the seam, 1 on the u = 1 side.

    It disagrees across a u = 0 / u = 1 seam by the full range, the worst case
    for per-wedge displacement.
    """
    u = (np.arange(size) + 0.5) / size
    return np.tile(u.astype(np.float32), (size, 1))


def naive_subdivide_displace(positions_mm, faces, uv, height_map, *, scheme: str, iterations: int,
                             scale_mm: float, midlevel: float) -> dict:
    """The path without welding: pymeshlab on the mesh as stored, per-vertex displacement.

    Returns a dict: seconds, positions_mm (displaced), undisplaced_mm, faces,
    crack_gap_mm (largest distance between output vertices that were one
    position: the copies of a source position, which pymeshlab keeps at their
    indices, and vertices that coincided after subdividing, within 1e-6 mm),
    subdivision_gap_mm (the same for the copies of a source position before
    displacement: subdividing a split mesh can tear it by itself), and
    boundary_edges (after an exact re-weld).
    """
    import pymeshlab

    from skinbake.geometry.crack_check import boundary_edges, exact_weld_faces, group_gap_mm
    from skinbake.geometry.displacement import height_to_offset_mm
    from skinbake.geometry.seams import group_coincident
    from skinbake.geometry.subdivision import SCHEMES
    from skinbake.texture.sampling import sample_bilinear

    sch = SCHEMES[scheme]
    img = np.asarray(height_map)
    img = img[..., 0] if img.ndim == 3 else img
    t0 = time.perf_counter()
    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(vertex_matrix=positions_mm, face_matrix=faces.astype(np.int32),
                               w_tex_coords_matrix=uv[faces].reshape(-1, 2)))
    if iterations:
        getattr(ms, sch.filter_name)(iterations=iterations, threshold=pymeshlab.PercentageValue(0),
                                     **dict(sch.extra_params))
    ms.compute_normal_per_vertex()
    m = ms.current_mesh()
    pos = np.asarray(m.vertex_matrix(), dtype=np.float64)
    f = np.asarray(m.face_matrix(), dtype=np.int64)
    nrm = np.asarray(m.vertex_normal_matrix(), dtype=np.float64)
    nrm /= np.maximum(np.linalg.norm(nrm, axis=1, keepdims=True), 1e-30)
    vuv = np.zeros((len(pos), 2))
    vuv[f.reshape(-1)] = np.asarray(m.wedge_tex_coord_matrix()).reshape(-1, 2)  # one UV per vertex: unwelded
    offset = height_to_offset_mm(sample_bilinear(img, vuv), scale_mm=scale_mm, midlevel=midlevel)
    out = pos + nrm * offset[:, None]
    seconds = time.perf_counter() - t0
    n_src = len(positions_mm)
    source_groups = group_coincident(positions_mm, 1e-6)
    crack = max(group_gap_mm(out, group_coincident(pos, 1e-6)), group_gap_mm(out[:n_src], source_groups))
    return {
        "seconds": seconds, "positions_mm": out, "undisplaced_mm": pos, "faces": f,
        "crack_gap_mm": crack, "subdivision_gap_mm": group_gap_mm(pos[:n_src], source_groups),
        "boundary_edges": int(len(boundary_edges(exact_weld_faces(out, f)))),
    }


def skinbake_path(positions_mm, faces, uv, height_map, *, scheme: str, iterations: int, scale_mm: float,
                  midlevel: float, curvature_per_vertex=None) -> dict:
    """The skinbake path, timed per stage. Returns a dict of stage seconds and results."""
    from skinbake.geometry.crack_check import verify_crack_free
    from skinbake.geometry.displacement import displace
    from skinbake.geometry.mesh_export import build_export_mesh
    from skinbake.geometry.seams import weld_seams
    from skinbake.geometry.subdivision import SCHEMES, subdivide

    times: dict[str, float] = {}
    t = time.perf_counter()
    welded = weld_seams(positions_mm, faces, uv=uv)
    times["weld"] = time.perf_counter() - t
    curv = np.zeros(len(welded.positions_mm)) if curvature_per_vertex is None else curvature_per_vertex
    t = time.perf_counter()
    sub = subdivide(welded.positions_mm, welded.faces, scheme=scheme, iterations=iterations,
                    corner_uv=welded.corner_uv, vertex_values=curv)
    times["subdivide"] = time.perf_counter() - t
    t = time.perf_counter()
    disp = displace(sub.positions_mm, sub.faces, sub.corner_uv, height_map, scale_mm=scale_mm, midlevel=midlevel)
    times["displace"] = time.perf_counter() - t
    t = time.perf_counter()
    export = build_export_mesh(disp.positions_mm, sub.faces, sub.corner_uv, curvature_per_mm=sub.vertex_values[:, 0])
    times["export layout"] = time.perf_counter() - t
    t = time.perf_counter()
    report = verify_crack_free(input_faces=welded.faces,
                               output_vertex_positions=export.positions_mm[export.wedge_position],
                               output_vertex_groups=export.wedge_position, output_faces=export.corner_wedge,
                               iterations=iterations, face_factor=SCHEMES[scheme].face_factor)
    times["verify"] = time.perf_counter() - t
    return {"times": times, "welded": welded, "sub": sub, "displaced": disp, "export": export, "report": report}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--quick", action="store_true", help="small generated UV sphere instead of the real head")
    parser.add_argument("--scheme", default="loop", help="subdivision scheme (default loop)")
    parser.add_argument("--iterations", type=int, default=2,
                        help="subdivision iterations, 0..4 as [mesh_fix] iterations (default 2)")
    parser.add_argument("--scale-mm", type=float, default=None,
                        help="displacement scale in mm for the head's map, finite (default 2.0; "
                             "with --quick, 0.5 for the sphere's ramp)")
    parser.add_argument("--head", type=Path, default=HEAD_DIR, help="folder of the Lee Perry-Smith head")
    parser.add_argument("--no-levels", action="store_true", help="skip the table of mesh_fix quality levels")


def _median_edge_mm(positions_mm: np.ndarray, faces: np.ndarray) -> float:
    from skinbake.geometry.subdivision import unique_edges

    e = unique_edges(faces)
    return float(np.median(np.linalg.norm(positions_mm[e[:, 0]] - positions_mm[e[:, 1]], axis=1)))


def _levels_table(positions, faces, uv, height, *, scheme: str, scale_mm: float, midlevel: float,
                  extent_mm: float) -> None:
    """Each mesh_fix quality level: time, faces, and the geometric resolution it reaches
    (median edge length against the displacement map's texel footprint)."""
    from skinbake.passes.mesh_fix import QUALITY_ITERATIONS

    texel_mm = extent_mm / height.shape[1]
    print()
    print(f"quality levels ({scheme}); displacement texel ~ {texel_mm:.3f} mm (extent / map width)")
    print(f"{'level':<10}{'iter':>5}{'faces':>10}{'median edge mm':>16}{'edge / texel':>14}{'seconds':>9}{'gap mm':>8}")
    for level, n in QUALITY_ITERATIONS.items():
        r = skinbake_path(positions, faces, uv, height, scheme=scheme, iterations=n, scale_mm=scale_mm,
                          midlevel=midlevel)
        t = r["times"]
        sec = t["weld"] + t["subdivide"] + t["displace"]
        edge = _median_edge_mm(r["sub"].positions_mm, r["sub"].faces)
        print(f"{level:<10}{n:>5}{r['report'].faces_out:>10}{edge:>16.3f}{edge / texel_mm:>14.1f}{sec:>9.3f}"
              f"{r['report'].seam_gap_mm:>8.3g}")


def run(args: argparse.Namespace) -> int:
    from skinbake.errors import InputError, check_choice, check_number
    from skinbake.geometry.subdivision import SCHEMES

    check_choice("--scheme", args.scheme, SCHEMES)
    check_number("--iterations", args.iterations, minimum=0, maximum=4, integer=True)
    if args.scale_mm is not None:
        check_number("--scale-mm", args.scale_mm, unit="mm")
    if args.quick:
        positions, faces, uv = uv_sphere(16, 32, 10.0)
        height = seam_ramp_map(64)
        scale_mm = args.scale_mm if args.scale_mm is not None else 0.5  # an explicit --scale-mm wins
        what, midlevel = "UV sphere r = 10 mm, ramp map across the seam", 0.0
        load_s = 0.0
    else:
        from skinbake.io.images import read_image
        from skinbake.io.meshes import load_mesh

        mesh_path = Path(args.head) / HEAD_MESH
        if not mesh_path.is_file():
            raise InputError(f"{mesh_path}: real head absent (use --quick for the generated sphere)")
        t = time.perf_counter()
        mesh = load_mesh(mesh_path, HEAD_MM_PER_UNIT, flip_v=True)  # the scan's maps use the other V origin
        height = read_image(Path(args.head) / HEAD_DISPLACEMENT, encoding="linear", what="displacement")[..., 0]
        load_s = time.perf_counter() - t
        positions, faces, uv = mesh.positions_mm, mesh.faces, mesh.uv
        scale_mm = args.scale_mm if args.scale_mm is not None else 2.0
        what, midlevel = f"Lee Perry-Smith head ({HEAD_MM_PER_UNIT} mm/unit), 4096 px map", 0.5

    ours = skinbake_path(positions, faces, uv, height, scheme=args.scheme, iterations=args.iterations,
                         scale_mm=scale_mm, midlevel=midlevel)
    naive = naive_subdivide_displace(positions, faces, uv, height, scheme=args.scheme, iterations=args.iterations,
                                     scale_mm=scale_mm, midlevel=midlevel)
    w, rep, times = ours["welded"], ours["report"], ours["times"]
    core = times["weld"] + times["subdivide"] + times["displace"]
    print(f"skinbake bench mesh: {what}; {args.scheme} x{args.iterations}; "
          f"scale {scale_mm:g} mm, midlevel {midlevel:g}")
    print(f"input: {len(positions)} vertices, {len(faces)} faces -> welded {len(w.positions_mm)} positions "
          f"({w.seam_splits} seam splits, {w.crease_splits} crease splits, {w.stray_duplicates} stray duplicates)")
    print(f"output: {len(ours['sub'].positions_mm)} positions, {len(ours['export'].wedge_position)} vertices, "
          f"{rep.faces_out} faces (expected {rep.faces_expected})")
    if load_s:
        print(f"(load mesh + 4096 px map: {load_s:.3f} s, not counted)")
    print()
    print(f"{'stage':<24}{'seconds':>10}")
    for k, v in times.items():
        print(f"{k:<24}{v:>10.3f}")
    verdict = "PASS" if core < TARGET_S else "FAIL"
    print(f"{'weld+subdivide+displace':<24}{core:>10.3f}   target < {TARGET_S:g} s: {verdict}")
    print()
    print(f"{'path':<34}{'seconds':>9}{'crack gap mm':>15}{'open edges':>12}")
    print(f"{'skinbake (weld, reconcile)':<34}{core:>9.3f}{rep.seam_gap_mm:>15.6g}"
          f"{rep.boundary_edges_out - rep.boundary_edges_expected:>12d}")
    naive_open = naive["boundary_edges"] - rep.boundary_edges_expected
    print(f"{'naive (pymeshlab as stored)':<34}{naive['seconds']:>9.3f}{naive['crack_gap_mm']:>15.6g}{naive_open:>12d}")
    print(f"naive: gap opened by subdividing the split mesh alone: {naive['subdivision_gap_mm']:.6g} mm")
    ratio = core / naive["seconds"] if naive["seconds"] > 0 else float("inf")
    print(f"time ratio skinbake / naive: {ratio:.2f}x; naive crack gap = "
          f"{naive['crack_gap_mm'] / max(abs(scale_mm), 1e-30) * 100:.1f} % of the scale")
    print(f"seam disagreement of the map (largest offset difference between wedges of one position): "
          f"{ours['displaced'].seam_spread_mm:.4g} mm")
    print("verification:", "ok" if rep.ok else "; ".join(rep.problems))
    if not args.no_levels:
        extent = float(np.ptp(positions, axis=0).max())
        _levels_table(positions, faces, uv, height, scheme=args.scheme, scale_mm=scale_mm, midlevel=midlevel,
                      extent_mm=extent)
    print("(timings on a shared 2-core machine are noisy and pessimistic)")
    return 0 if rep.ok else 1
