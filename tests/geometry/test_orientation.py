"""Orientation of separate parts (:mod:`skinbake.geometry.orientation`): winding numbers, inward parts."""

from __future__ import annotations

import numpy as np
import pytest

def _sphere(radius, centre, inward=False, subdivisions=2):
    import trimesh

    s = trimesh.creation.icosphere(subdivisions=subdivisions, radius=radius)
    faces = np.asarray(s.faces, np.int64)
    return np.asarray(s.vertices, float) + np.asarray(centre, float), (faces[:, ::-1] if inward else faces)


def _join(*parts):
    pos, faces, off = [], [], 0
    for p, f in parts:
        pos.append(p)
        faces.append(f + off)
        off += len(p)
    return np.vstack(pos), np.vstack(faces)


def test_winding_number_is_one_inside_zero_outside_minus_one_inside_an_inward_surface():
    from skinbake.geometry.orientation import winding_number

    pos, faces = _sphere(10.0, (0, 0, 0))
    assert winding_number(pos, faces, [1.0, 2.0, -3.0]) == pytest.approx(1.0, abs=1e-9)
    assert winding_number(pos, faces, [30.0, 0.0, 0.0]) == pytest.approx(0.0, abs=1e-9)
    assert winding_number(pos, faces[:, ::-1], [0.0, 0.0, 0.0]) == pytest.approx(-1.0, abs=1e-9)


def test_a_separate_part_wound_inward_is_found_and_a_cavity_is_left_alone():
    """The whole-mesh signed volume missed a separate part wound inward (a 25 mm sphere beside a
    50 mm one: the total stayed positive, its curvature read -1/r and its thickness saturated) and,
    with the larger part inward, flipped the whole mesh and so the part that was right. A closed part
    inside another, wound inward, is the other's cavity: left as it is."""
    from skinbake.geometry.orientation import inward_parts

    big, small = _sphere(50.0, (0, 0, 0)), _sphere(25.0, (200, 0, 0), inward=True)
    pos, faces = _join(big, small)
    parts = inward_parts(pos, faces)
    assert len(parts) == 1 and np.array_equal(np.sort(parts[0]), np.arange(len(big[1]), len(faces)))
    pos, faces = _join(_sphere(50.0, (0, 0, 0), inward=True), _sphere(25.0, (200, 0, 0)))
    parts = inward_parts(pos, faces)
    assert len(parts) == 1 and np.array_equal(np.sort(parts[0]), np.arange(len(big[1])))
    pos, faces = _join(_sphere(50.0, (0, 0, 0)), _sphere(20.0, (5, 0, 0), inward=True))  # a hollow ball
    assert inward_parts(pos, faces) == []
    pos, faces = _join(_sphere(50.0, (0, 0, 0), inward=True), _sphere(20.0, (300, 0, 0), inward=True))
    assert sum(len(p) for p in inward_parts(pos, faces)) == len(faces)  # all inward: every part
