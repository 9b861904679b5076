"""The boundary of a cube set: faces counted by brute force, triangles facing outwards."""

import itertools

import numpy as np
import pytest

from sv_planning import SVPlanningError
from sv_planning.viz import DIRECTIONS, CellsError, boundary_faces, cube_surface


def brute_force_faces(cells):
    """(cell, direction) of each face whose neighbour is empty, by a set lookup per face."""
    occupied = {tuple(map(int, c)) for c in cells}
    return {
        (c, d)
        for c in occupied
        for d, step in enumerate(DIRECTIONS.tolist())
        if (c[0] + step[0], c[1] + step[1], c[2] + step[2]) not in occupied
    }


def blob(rng, n=400, span=9):
    return rng.integers(-span, span, size=(n, 3)) + np.array([100, -40, 7])


def test_one_cube_has_six_faces_and_twelve_triangles():
    cube, direction = boundary_faces([[2, 3, 4]])
    assert sorted(direction.tolist()) == [0, 1, 2, 3, 4, 5]
    vertices, triangles = cube_surface([[2, 3, 4]], 0.5)
    assert triangles.shape == (12, 3)
    assert len(vertices) == 24  # 4 corners per face: faces of one direction only share corners
    assert vertices.min(axis=0).tolist() == [1.0, 1.5, 2.0]
    assert vertices.max(axis=0).tolist() == [1.5, 2.0, 2.5]


def test_two_touching_cubes_hide_the_face_between_them():
    assert len(boundary_faces([[0, 0, 0], [0, 0, 1]])[0]) == 10
    assert len(boundary_faces([[0, 0, 0], [0, 1, 1]])[0]) == 12  # an edge is not a face
    # repeats count once
    assert len(boundary_faces([[0, 0, 0], [0, 0, 1], [0, 0, 1]])[0]) == 10


def test_a_solid_box_shows_only_its_outside():
    cells = np.array(list(itertools.product(range(4), range(3), range(5))))
    faces = len(boundary_faces(cells)[0])
    assert faces == 2 * (4 * 3 + 3 * 5 + 4 * 5)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_faces_match_a_brute_force_count(seed):
    cells = blob(np.random.default_rng(seed))
    cube, direction = boundary_faces(cells)
    unique = np.unique(cells, axis=0)
    found = {(tuple(map(int, unique[c])), int(d)) for c, d in zip(cube, direction)}
    assert found == brute_force_faces(cells)
    assert len(found) == len(cube)  # no face twice
    _, triangles = cube_surface(cells, 0.025)
    assert len(triangles) == 2 * len(found)


def test_triangles_face_out_of_the_volume_and_cover_the_faces():
    res = 0.1
    cells = blob(np.random.default_rng(7), n=300, span=6)
    occupied = {tuple(map(int, c)) for c in cells}
    vertices, triangles = cube_surface(cells, res)
    a, b, c = (vertices[triangles[:, k]] for k in range(3))
    cross = np.cross(b - a, c - a)
    area = 0.5 * np.linalg.norm(cross, axis=1)
    assert area.sum() == pytest.approx(len(brute_force_faces(cells)) * res**2)
    normal = cross / (2 * area[:, None])
    centre = (a + b + c) / 3
    outside = np.floor((centre + 0.25 * res * normal) / res).astype(int)
    inside = np.floor((centre - 0.25 * res * normal) / res).astype(int)
    assert not any(tuple(p) in occupied for p in outside.tolist())
    assert all(tuple(p) in occupied for p in inside.tolist())


def test_empty_cells_give_an_empty_mesh():
    vertices, triangles = cube_surface(np.zeros((0, 3), dtype=np.int64), 0.025)
    assert vertices.shape == (0, 3) and triangles.shape == (0, 3)


@pytest.mark.parametrize(
    "cells",
    [np.zeros((4, 2)), [[0.5, 0, 0]], [[np.nan, 0, 0]], np.array([["a", "b", "c"]]), [1, 2, 3]],
)
def test_bad_cells_are_refused(cells):
    with pytest.raises(CellsError, match="cells"):
        boundary_faces(cells)
    assert issubclass(CellsError, SVPlanningError)


def test_whole_floats_are_cells():
    assert len(boundary_faces(np.array([[1.0, 2.0, 3.0]]))[0]) == 6


@pytest.mark.parametrize("resolution", [0, -0.1, float("nan"), "a"])
def test_bad_resolution_is_refused(resolution):
    with pytest.raises(CellsError, match="resolution"):
        cube_surface([[0, 0, 0]], resolution)


def test_cells_too_far_apart_are_refused():
    with pytest.raises(CellsError, match="too far apart"):
        boundary_faces([[0, 0, 0], [10**7, 10**7, 10**7]])
