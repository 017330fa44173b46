"""Subdivision: Loop's published stencils, face counts, topology, wedge UVs, carried values."""

from __future__ import annotations

from collections import defaultdict

import numpy as np
import pytest

from skinbake.bench.mesh import uv_sphere
from skinbake.errors import InputError, ParameterError
from skinbake.geometry.crack_check import boundary_edges, boundary_loops
from skinbake.geometry.seams import weld_seams, weld_skinmesh
from skinbake.geometry.subdivision import SCHEMES, edge_parents, subdivide, unique_edges
from skinbake.io.meshes import load_mesh


@pytest.fixture(scope="module")
def sphere():
    pos, faces, uv = uv_sphere(6, 10, 10.0)
    return weld_seams(pos, faces, uv=uv)


def euler(faces: np.ndarray) -> int:
    return len(np.unique(faces)) - len(unique_edges(faces)) + len(faces)


@pytest.mark.parametrize("scheme", sorted(SCHEMES))
@pytest.mark.parametrize("iterations", [1, 2])
def test_face_and_vertex_counts(sphere, scheme, iterations):
    s = subdivide(sphere.positions_mm, sphere.faces, scheme=scheme, iterations=iterations,
                  corner_uv=sphere.corner_uv)
    assert len(s.faces) == len(sphere.faces) * 4 ** iterations
    assert s.corner_uv.shape == (len(s.faces), 3, 2)
    # Closed genus-0 surface stays closed with Euler characteristic 2.
    assert len(boundary_edges(s.faces)) == 0
    assert euler(s.faces) == 2 == euler(sphere.faces)
    assert np.isfinite(s.positions_mm).all()


def _opposites(faces):
    opp = defaultdict(list)
    for t in faces:
        for k in range(3):
            a, b, c = t[k], t[(k + 1) % 3], t[(k + 2) % 3]
            opp[(min(a, b), max(a, b))].append(c)
    return opp


def test_loop_matches_loops_stencils(sphere):
    # Loop 1987: odd vertex 3/8 (a + b) + 1/8 (c + d); even vertex (1 - n beta) v + beta sum,
    # beta = (5/8 - (3/8 + cos(2 pi / n) / 4)^2) / n. Computed here by brute force.
    x, f = sphere.positions_mm, sphere.faces
    p = len(x)
    s = subdivide(x, f, scheme="loop", iterations=1)
    opp = _opposites(f)
    parents = edge_parents(s.faces, p, len(s.positions_mm))
    for i, (a, b) in enumerate(parents):
        c, d = opp[(a, b)]
        expect = 3 / 8 * (x[a] + x[b]) + 1 / 8 * (x[c] + x[d])
        np.testing.assert_allclose(s.positions_mm[p + i], expect, atol=1e-12)
    nb = defaultdict(set)
    for a, b in unique_edges(f):
        nb[a].add(b)
        nb[b].add(a)
    for v in range(p):
        n = len(nb[v])
        beta = (5 / 8 - (3 / 8 + np.cos(2 * np.pi / n) / 4) ** 2) / n
        expect = (1 - n * beta) * x[v] + beta * x[sorted(nb[v])].sum(axis=0)
        np.testing.assert_allclose(s.positions_mm[v], expect, atol=1e-12)


def test_butterfly_matches_the_8_point_stencil(sphere):
    # Dyn, Levin, Gregory 1990, w = 1/16: (a + b)/2 + (c + d)/8 - (wings)/16, by brute force.
    x, f = sphere.positions_mm, sphere.faces
    p = len(x)
    s = subdivide(x, f, scheme="butterfly", iterations=1)
    opp = _opposites(f)

    def wing(u, v, not_this):
        return next(w for w in opp[(min(u, v), max(u, v))] if w != not_this)

    for i, (a, b) in enumerate(edge_parents(s.faces, p, len(s.positions_mm))):
        c, d = opp[(a, b)]
        wings = [wing(a, c, b), wing(b, c, a), wing(a, d, b), wing(b, d, a)]
        expect = (x[a] + x[b]) / 2 + (x[c] + x[d]) / 8 - x[wings].sum(axis=0) / 16
        np.testing.assert_allclose(s.positions_mm[p + i], expect, atol=1e-12)


@pytest.mark.parametrize("scheme", ["midpoint", "butterfly"])
def test_interpolating_schemes_keep_input_vertices(sphere, scheme):
    s = subdivide(sphere.positions_mm, sphere.faces, scheme=scheme, iterations=2)
    np.testing.assert_array_equal(s.positions_mm[:len(sphere.positions_mm)], sphere.positions_mm)


def test_midpoint_carries_values_and_uvs_linearly(sphere):
    # With the positions themselves as carried values, midpoint must reproduce its own output.
    s = subdivide(sphere.positions_mm, sphere.faces, scheme="midpoint", iterations=2,
                  corner_uv=sphere.corner_uv, vertex_values=sphere.positions_mm)
    np.testing.assert_allclose(s.vertex_values, s.positions_mm, atol=1e-12)
    # Wedge UVs: midpoint splits keep UV affine in position inside each input face, so every
    # output triangle's UV area is 1/16 of its parent's; summed, the UV area is unchanged
    # (to float32 precision: VCG stores texture coordinates as float32).
    def uv_area(c):
        d1, d2 = c[:, 1] - c[:, 0], c[:, 2] - c[:, 0]
        return 0.5 * np.abs(d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]).sum()
    assert uv_area(s.corner_uv) == pytest.approx(uv_area(sphere.corner_uv), rel=1e-6)


def test_seam_wedges_follow_the_refinement(sphere):
    # Brute force on the input: seam edges (their two faces give an endpoint different UVs)
    # and seam positions. After N iterations each seam edge is 2**N edges, so the positions
    # with more than one UV are V_s + E_s (2**N - 1).
    f, uv = sphere.faces, sphere.corner_uv
    corner_uv = {}
    for fi, t in enumerate(f):
        for k in range(3):
            corner_uv.setdefault(int(t[k]), set()).add(tuple(uv[fi, k]))
    seam_pos = {v for v, s in corner_uv.items() if len(s) > 1}
    edge_uv = defaultdict(set)
    for fi, t in enumerate(f):
        for k in range(3):
            a, b = int(t[k]), int(t[(k + 1) % 3])
            ua, ub = tuple(uv[fi, k]), tuple(uv[fi, (k + 1) % 3])
            key = (a, b) if a < b else (b, a)
            edge_uv[key].add((ua, ub) if a < b else (ub, ua))
    seam_edges = sum(1 for s in edge_uv.values() if len(s) > 1)
    for n in (1, 2):
        s = subdivide(sphere.positions_mm, f, scheme="loop", iterations=n, corner_uv=uv)
        key = np.concatenate([s.faces.reshape(-1, 1).astype(float), s.corner_uv.reshape(-1, 2)], axis=1)
        per_pos = np.bincount(np.unique(key, axis=0)[:, 0].astype(int))
        assert int(np.count_nonzero(per_pos > 1)) == len(seam_pos) + seam_edges * (2 ** n - 1)


def test_head_two_loop_iterations(lee_perry_smith):
    m = load_mesh(lee_perry_smith / "LeePerrySmith.glb", 50.35)
    w = weld_skinmesh(m)
    s = subdivide(w.positions_mm, w.faces, scheme="loop", iterations=2, corner_uv=w.corner_uv,
                  vertex_values=np.ones(len(w.positions_mm)))
    assert len(s.faces) == 17684 * 16
    assert len(boundary_edges(s.faces)) == 0 and euler(s.faces) == euler(w.faces)
    np.testing.assert_array_equal(s.vertex_values, 1.0)  # a constant stays constant
    # Loop moves vertices by a fraction of an edge: stays within 1 mm of the scan (edges ~2-5 mm)
    assert np.abs(s.positions_mm[:len(w.positions_mm)] - w.positions_mm).max() < 10.0


def test_bunny_keeps_its_holes(bunny_obj):
    w = weld_skinmesh(load_mesh(bunny_obj, 1.0))
    s = subdivide(w.positions_mm, w.faces, scheme="loop", iterations=1, corner_uv=w.corner_uv)
    assert boundary_loops(s.faces) == boundary_loops(w.faces) > 0
    assert len(boundary_edges(s.faces)) == 2 * len(boundary_edges(w.faces))
    assert len(s.faces) == 4 * len(w.faces)


def test_zero_iterations_is_identity(sphere):
    s = subdivide(sphere.positions_mm, sphere.faces, scheme="loop", iterations=0, corner_uv=sphere.corner_uv)
    np.testing.assert_array_equal(s.faces, sphere.faces)
    np.testing.assert_array_equal(s.positions_mm, sphere.positions_mm)


def test_bad_scheme_and_iterations(sphere):
    with pytest.raises(ParameterError, match="butterfly, loop, ls3_loop, midpoint"):
        subdivide(sphere.positions_mm, sphere.faces, scheme="catmull")
    for bad in (-1, 7, 1.5, True):
        with pytest.raises(ParameterError, match="iterations"):
            subdivide(sphere.positions_mm, sphere.faces, iterations=bad)
    with pytest.raises(ParameterError, match="corner_uv"):
        subdivide(sphere.positions_mm, sphere.faces, corner_uv=np.zeros((3, 3, 2)))


def test_isolated_position_is_kept_and_non_manifold_is_refused():
    pos = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0], [5, 5, 5]], float)
    faces = np.array([[0, 1, 2], [1, 3, 2]])
    for scheme in SCHEMES:
        s = subdivide(pos, faces, scheme=scheme, iterations=2, vertex_values=np.arange(5.0),
                      corner_uv=pos[faces][..., :2])
        np.testing.assert_array_equal(s.positions_mm[4], pos[4])
        assert s.vertex_values[4, 0] == 4.0 and len(s.faces) == 32
    fin = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1]], float)
    three_on_one_edge = np.array([[0, 1, 2], [1, 0, 3], [0, 1, 4]])
    with pytest.raises(InputError, match="manifold"):
        subdivide(fin, three_on_one_edge, scheme="loop", iterations=1)


def test_ls3_stays_on_the_sphere_where_loop_shrinks():
    # Boyé et al. 2010: LS3 fits a sphere to each stencil, so points on a sphere stay close to it;
    # Loop's averaging shrinks it (measured: r = 9.76-9.81 for Loop, 9.991-10.003 for LS3).
    import trimesh

    ico = trimesh.creation.icosphere(subdivisions=2, radius=10.0)
    x, f = np.asarray(ico.vertices), np.asarray(ico.faces, dtype=np.int64)
    r_loop = np.linalg.norm(subdivide(x, f, scheme="loop", iterations=2).positions_mm, axis=1)
    r_ls3 = np.linalg.norm(subdivide(x, f, scheme="ls3_loop", iterations=2).positions_mm, axis=1)
    assert r_loop.max() < 9.9
    assert np.abs(r_ls3 - 10.0).max() < 0.02
