"""Checks of the mesh and its UV layout.

Topology is judged on the position-welded mesh (:meth:`SkinMesh.weld`), so
vertices split at UV seams do not look like open boundaries; UV checks on the
mesh as stored. Vertex and face numbers in findings are 0-based indices into
the mesh as loaded (an OBJ's ``v`` lines in order; OBJ itself counts from 1).

UV charts are the connected components of faces sharing an edge whose two
corners have the same position *and* the same UV on both faces.

"Natural openings" of a head mesh (neck, eyes, mouth, nostrils) are boundary
loops of at least :data:`HOLE_PERIMETER_MM` and :data:`HOLE_MAX_EDGES` + 1
edges; shorter loops (a missing face or two, a scan gap) are holes. More
than :data:`MAX_NATURAL_OPENINGS` long loops is also
reported.
"""

from __future__ import annotations

import numpy as np

from skinbake.errors import SkinbakeError
from skinbake.geometry.orientation import WELD_TOL_MM as ORIENTATION_WELD_MM
from skinbake.geometry.orientation import directed_edges as _edges
from skinbake.geometry.unique_rows import unique_rows
from skinbake.geometry.uv_charts import uv_charts
from skinbake.geometry.orientation import inward_parts, orientation
from skinbake.texture.raster import off_tile
from skinbake.validate.config_checks import CONFIG_NAME
from skinbake.validate.context import Validation
from skinbake.validate.findings import at_edge, at_face, at_key, at_pixel, at_vertex

#: Weld tolerance for topology (mm): the bake's orientation check's.
WELD_TOL_MM = ORIENTATION_WELD_MM
#: UV triangles with |area| below this (in UV units squared) have no area.
UV_ZERO_AREA = 1e-14
#: Faces with 3D area below this (mm^2) are degenerate.
ZERO_AREA_MM2 = 1e-10
#: Boundary loops shorter than this are holes, not natural openings (mm).
HOLE_PERIMETER_MM = 20.0
#: Boundary loops of at most this many edges are holes (a missing face or two).
HOLE_MAX_EDGES = 5
#: Neck, two eyes, mouth, two nostrils, two ear canals.
MAX_NATURAL_OPENINGS = 8
#: Resolution cap of the overlap raster (texels a side).
MAX_OVERLAP_RASTER = 2048
#: SB-MSH-021: the angle between U and V on the surface below which a face counts as sheared, and the
#: share of the UV area beyond which the layout gets the warning (on a white-noise signal the blur's
#: kernel then differs from the surface Gaussian by 39 % of the blurred signal's spread at 60
#: degrees, 20 % at 75: tests/diffusion/test_brute_force.py).
SHEAR_ANGLE_DEG = 60.0
SHEAR_UV_SHARE = 0.10


def check_load(v: Validation) -> None:
    from skinbake.io.meshes import load_mesh

    cfg = v.config
    path = cfg.path(cfg.mesh.path)
    try:
        v.mesh = load_mesh(path, cfg.mesh.mm_per_unit, unwrap=False, flip_v=cfg.mesh.flip_v)
    except SkinbakeError as exc:
        v.add("SB-MSH-001", str(exc).split(": ", 1)[-1], file=path)
        return
    for note in v.mesh.extras.get("load_warnings", []):  # (the bake warns the same)
        v.add("SB-MSH-020", note.split(": ", 1)[-1], file=path)
    if v.mesh.uv is None:
        if cfg.mesh.unwrap_if_missing:
            v.add("SB-MSH-002", "no texture coordinates: skinbake will unwrap it with xatlas "
                  "(textures painted for another layout will not fit)", file=path)
        else:
            v.add("SB-MSH-003", "no texture coordinates and mesh.unwrap_if_missing = false",
                  file=CONFIG_NAME, location=at_key("mesh.unwrap_if_missing"))


def check_scale(v: Validation) -> None:
    from skinbake.geometry.scale import scale_problem

    problem = scale_problem(v.mesh.positions_mm, v.config.mesh.mm_per_unit)
    if problem:
        v.add("SB-MSH-015", problem, file=CONFIG_NAME, location=at_key("mesh.mm_per_unit"))


def _obj_unreferenced(path) -> np.ndarray | None:
    """0-based indices of an OBJ's ``v`` lines that no ``f`` line uses (the loader drops them silently)."""
    try:
        text = open(path, encoding="utf-8", errors="replace").read()
    except OSError:
        return None
    n_v = 0
    used: set[int] = set()
    for line in text.splitlines():
        if line.startswith("v "):
            n_v += 1
        elif line.startswith("f "):
            for corner in line.split()[1:]:
                try:
                    i = int(corner.split("/")[0])
                except ValueError:
                    return None
                used.add(i - 1 if i > 0 else n_v + i)
    return np.array(sorted(set(range(n_v)) - used), dtype=np.int64)


def check_topology(v: Validation) -> None:
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    mesh = v.mesh
    path = mesh.source
    faces = mesh.faces
    welded = mesh.weld(WELD_TOL_MM)
    wf = welded.faces
    pos = welded.positions_mm
    # a source vertex for each welded position, to report indices the user can find
    source_of = np.full(len(pos), len(welded.vertex_to_position), np.int64)
    np.minimum.at(source_of, welded.vertex_to_position, np.arange(len(welded.vertex_to_position)))

    unused = _obj_unreferenced(path) if str(path).lower().endswith(".obj") else None
    if unused is None:
        used = np.zeros(len(mesh.positions_mm), bool)
        used[faces.reshape(-1)] = True
        unused = np.flatnonzero(~used)
    if len(unused):
        v.add("SB-MSH-017", f"{len(unused)} vertices are not used by any face",
              file=path, location=at_vertex(int(unused[0])), count=len(unused))

    p = pos[wf]
    area2 = np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1)
    repeated = (wf[:, 0] == wf[:, 1]) | (wf[:, 1] == wf[:, 2]) | (wf[:, 2] == wf[:, 0])
    degenerate = repeated | (0.5 * area2 < ZERO_AREA_MM2)
    if degenerate.any():
        first = int(np.argmax(degenerate))
        v.add("SB-MSH-010", f"{int(degenerate.sum())} face(s) have a repeated vertex or zero area",
              file=path, location=at_face(first), count=int(degenerate.sum()))
    good = wf[~degenerate]

    keyed = np.sort(good, axis=1)
    _, dup_inv, dup_counts = unique_rows(keyed, return_inverse=True, return_counts=True)
    dups = dup_counts[dup_inv.reshape(-1)] > 1
    if dups.any():
        first = int(np.flatnonzero(~degenerate)[np.argmax(dups)])
        n = int(dup_counts[dup_counts > 1].sum() - (dup_counts > 1).sum())
        v.add("SB-MSH-016", f"{n} face(s) repeat another face's vertices", file=path,
              location=at_face(first), count=n)

    directed = _edges(good)
    undirected = np.sort(directed, axis=1)
    uniq, inv, counts = unique_rows(undirected, return_inverse=True, return_counts=True)
    inv = inv.reshape(-1)
    nonmanifold = counts > 2
    if nonmanifold.any():
        a, b = uniq[np.argmax(nonmanifold)]
        v.add("SB-MSH-011", f"{int(nonmanifold.sum())} edge(s) are shared by more than two faces "
              f"(first by {int(counts[np.argmax(nonmanifold)])})",
              file=path, location=at_edge(source_of[a], source_of[b]), count=int(nonmanifold.sum()))
    # winding: an interior edge must be traversed once in each direction (geometry.orientation)
    orient = orientation(pos, good)
    inconsistent = orient.inconsistent
    if inconsistent:
        a, b = orient.first_inconsistent
        v.add("SB-MSH-014", f"{inconsistent} edge(s) are traversed in the same direction by two faces: "
              "neighbouring faces are wound oppositely", file=path,
              location=at_edge(source_of[a], source_of[b]), count=inconsistent)

    boundary = uniq[counts == 1]
    if len(boundary):
        n = len(pos)
        g = coo_matrix((np.ones(len(boundary)), (boundary[:, 0], boundary[:, 1])), shape=(n, n))
        _, label = connected_components(g, directed=False)
        loop_of_edge = label[boundary[:, 0]]
        lengths = np.linalg.norm(pos[boundary[:, 0]] - pos[boundary[:, 1]], axis=1)
        loops = np.unique(loop_of_edge)
        perimeter = {int(lp): float(lengths[loop_of_edge == lp].sum()) for lp in loops}
        n_edges = {int(lp): int((loop_of_edge == lp).sum()) for lp in loops}
        holes = [lp for lp in perimeter if perimeter[lp] < HOLE_PERIMETER_MM or n_edges[lp] <= HOLE_MAX_EDGES]
        openings = [lp for lp in perimeter if lp not in holes]
        if holes:
            lp = holes[0]
            first = source_of[boundary[np.argmax(loop_of_edge == lp), 0]]
            v.add("SB-MSH-012", f"{len(holes)} hole(s): open boundaries under {HOLE_PERIMETER_MM:g} mm or of at most "
                  f"{HOLE_MAX_EDGES} edges (first: {n_edges[lp]} edges, {perimeter[lp]:.3g} mm); "
                  "close them or they bake as thin, open surface",
                  file=path, location=at_vertex(first), count=len(holes))
        if len(openings) > MAX_NATURAL_OPENINGS:
            v.add("SB-MSH-013", f"{len(openings)} open boundaries longer than {HOLE_PERIMETER_MM:g} mm; "
                  f"a head has at most {MAX_NATURAL_OPENINGS} natural openings", file=path,
                  count=len(openings))
    parts = inward_parts(pos, good)  # closed, consistently wound parts wound inward (geometry.orientation)
    if parts:
        n_in = sum(len(p) for p in parts)
        if n_in == len(good):
            v.add("SB-MSH-018", f"signed volume {orient.volume_mm3:.4g} mm^3 < 0: faces are wound inward, normals "
                  "point in (the bake flips them)", file=path)
        else:
            v.add("SB-MSH-018", f"{len(parts)} closed part(s) of the mesh ({n_in} of {len(good)} faces) are wound "
                  "inward (negative signed volume), their normals point in (the bake flips them)", file=path,
                  location=at_face(int(np.flatnonzero(~degenerate)[parts[0][0]])), count=len(parts))
    v.report.info["mesh"] = {
        "vertices": int(len(mesh.positions_mm)),
        "faces": int(len(faces)),
        "positions": int(len(pos)),
        "extent_mm": [round(float(e), 3) for e in np.ptp(mesh.positions_mm, axis=0)],
        "boundary_edges": int(len(boundary)),
        "has_uv": mesh.uv is not None,
    }


def _check_shear(v: Validation, corner_positions: np.ndarray, corner_uv: np.ndarray, uv_area: np.ndarray,
                 path) -> None:
    """SB-MSH-021: U and V meet below :data:`SHEAR_ANGLE_DEG` on the surface over more than
    :data:`SHEAR_UV_SHARE` of the UV area (texels), where the texture-space blurs, which correct each
    axis' stretch but not shear, misshape the diffusion (:mod:`skinbake.diffusion.brute_force`)."""
    from skinbake.diffusion.stretch import face_jacobians, uv_axis_angles

    angle = uv_axis_angles(face_jacobians(corner_positions, corner_uv))
    ok = np.isfinite(angle) & (uv_area > 0)
    total = float(uv_area[ok].sum())
    if total <= 0:
        return
    low = ok & (angle < SHEAR_ANGLE_DEG)
    share = float(uv_area[low].sum()) / total
    order = np.argsort(angle[ok])
    cum = np.cumsum(uv_area[ok][order]) / total
    median = float(angle[ok][order][min(int(np.searchsorted(cum, 0.5)), len(order) - 1)])
    v.report.info.setdefault("mesh", {})["uv_angle_median_deg"] = round(median, 2)
    if share > SHEAR_UV_SHARE:
        worst = int(np.flatnonzero(ok)[order[0]])
        v.add("SB-MSH-021", f"U and V meet at less than {SHEAR_ANGLE_DEG:g} degrees on the surface over "
              f"{100 * share:.0f} % of the UV area (median {median:.0f} degrees; first: face {worst} at "
              f"{angle[worst]:.0f}): the texture-space blurs correct stretch along U and V, not shear, so the "
              "diffusion is misshapen there (an angle-preserving unwrap keeps it round; [diffuse_blur] quality = "
              "\"sheared\" and [normals] blur_quality = \"sheared\" blur along the sheared axes, at full resolution)",
              file=path, location=at_face(worst), count=int(low.sum()))


def check_uvs(v: Validation) -> None:
    mesh, cfg = v.mesh, v.config
    path = mesh.source
    uv = mesh.uv
    outside = off_tile(uv)
    if outside.any():
        first = int(np.argmax(outside))
        v.add("SB-MSH-004", f"{int(outside.sum())} vertices have UVs outside the 0..1 tile "
              f"(first: ({uv[first, 0]:.4g}, {uv[first, 1]:.4g})); skinbake bakes one tile",
              file=path, location=at_vertex(first), count=int(outside.sum()))
    welded = mesh.weld(WELD_TOL_MM)
    t = mesh.corner_uv
    area = 0.5 * ((t[:, 1, 0] - t[:, 0, 0]) * (t[:, 2, 1] - t[:, 0, 1])
                  - (t[:, 2, 0] - t[:, 0, 0]) * (t[:, 1, 1] - t[:, 0, 1]))
    p = welded.positions_mm[welded.faces]
    area3d = 0.5 * np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1)
    zero = (np.abs(area) < UV_ZERO_AREA) & (area3d >= ZERO_AREA_MM2)
    if zero.any():
        v.add("SB-MSH-007", f"{int(zero.sum())} face(s) have zero UV area: they get no texels",
              file=path, location=at_face(int(np.argmax(zero))), count=int(zero.sum()))
    _check_shear(v, p, t, np.abs(area), path)
    label = uv_charts(mesh, welded.vertex_to_position)
    n_charts = int(label.max()) + 1
    chart_area = np.bincount(label, weights=area, minlength=n_charts)
    chart_sign = np.where(chart_area < 0, -1.0, 1.0)
    flipped = (np.sign(area) * chart_sign[label] < 0) & ~zero & (np.abs(area) >= UV_ZERO_AREA)
    if flipped.any():
        v.add("SB-MSH-005", f"{int(flipped.sum())} face(s) are flipped in UV space against their chart",
              file=path, location=at_face(int(np.argmax(flipped))), count=int(flipped.sum()))
    # Mirrored charts: wound against the layout's dominant orientation (by UV area).
    # Counter-clockwise is the OBJ/glTF norm, but a layout that is clockwise throughout
    # is consistent (tangent handedness is then -1 everywhere) and only noted.
    dominant = 1.0 if chart_area.sum() >= 0 else -1.0
    mirrored = np.flatnonzero(chart_area * dominant < 0)
    if len(mirrored):
        first = int(np.argmax(label == mirrored[0]))
        v.add("SB-MSH-006", f"{len(mirrored)} of {n_charts} UV chart(s) are mirrored against the rest of the layout",
              file=path, location=at_face(first), count=len(mirrored))
    v.report.info.setdefault("mesh", {})["uv_winding"] = "counter-clockwise" if dominant > 0 else "clockwise"
    # overlaps, on a texel grid like the bake's
    from skinbake.validate.uv_overlap import uv_coverage

    w, h = cfg.output.size
    scale = min(1.0, MAX_OVERLAP_RASTER / max(w, h))
    w, h = max(int(w * scale), 1), max(int(h * scale), 1)
    count, first, second = uv_coverage(t, w, h)
    over = count >= 2
    if over.any():
        ys, xs = np.nonzero(over)
        fa, fb = first[ys, xs], second[ys, xs]
        between = label[fa] != label[fb]
        for code, sel, what in (("SB-MSH-008", between, "charts overlap"),
                                ("SB-MSH-009", ~between, "a chart folds over itself")):
            if sel.any():
                i = int(np.argmax(sel))
                v.add(code, f"{what} on {int(sel.sum())} texel(s) at {w}x{h} "
                      f"(first: faces {int(fa[i])} and {int(fb[i])}); a bake can store only one of them",
                      file=path, location=at_pixel(xs[i], ys[i]), count=int(sel.sum()))
    v.report.info.setdefault("mesh", {})["uv_charts"] = n_charts


def check_mesh(v: Validation) -> None:
    path = v.config.path(v.config.mesh.path)
    v.run("mesh.load", path, check_load)
    if v.mesh is None:
        return
    v.run("mesh.scale", path, check_scale)
    v.run("mesh.topology", path, check_topology)
    if v.mesh.uv is not None:
        v.run("mesh.uv", path, check_uvs)
    info = v.report.info.get("mesh", {})
    if info:
        v.add("SB-MSH-019", f"{info.get('vertices')} vertices, {info.get('faces')} faces, "
              f"{info.get('uv_charts', 0)} UV chart(s), extent {info.get('extent_mm')} mm", file=path)
