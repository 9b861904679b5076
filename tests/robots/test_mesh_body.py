"""Mesh bodies: read_mesh's frames and centre, mesh_body, its spec and hash, the CLI, Δ."""

import json
import struct

import numpy as np
import pinocchio as pin
import pytest

from sv_planning import RobotDescriptionError, SVPlanningError, SweptVolumeLabeler, load_robot
from sv_planning.cli import main
from sv_planning.robots import (
    RobotChangedError,
    RobotSpec,
    collada_up_axis,
    mesh_body,
    read_mesh,
    read_omplapp_robot,
    robot_spec,
)
from sv_planning.sweep import default_resolution

#: A 2 × 1 × 3 box with a corner at the origin: 8 corners, 12 outward triangles.
BOX_SIDES = np.array([2.0, 1.0, 3.0])
CORNERS = np.array([[x, y, z] for z in (0, 3) for y in (0, 1) for x in (0, 2)], dtype=float)
FACES = np.array(
    [
        [0, 2, 3], [0, 3, 1], [4, 5, 7], [4, 7, 6],  # z = 0, z = 3
        [0, 1, 5], [0, 5, 4], [2, 6, 7], [2, 7, 3],  # y = 0, y = 1
        [0, 4, 6], [0, 6, 2], [1, 3, 7], [1, 7, 5],  # x = 0, x = 2
    ]
)  # fmt: skip


def write_obj(path, vertices=CORNERS, faces=FACES):
    lines = [f"v {float(x)!r} {float(y)!r} {float(z)!r}" for x, y, z in vertices]
    lines += ["f " + " ".join(str(i + 1) for i in face) for face in faces]
    path.write_text("\n".join(lines) + "\n")
    return path


def write_stl(path, vertices=CORNERS, faces=FACES):
    """A binary STL: 80-byte header, a count, then (normal, 3 corners, attribute) a face."""
    out = bytearray(b"sv-planning test".ljust(80, b" ")) + struct.pack("<I", len(faces))
    for face in faces:
        a, b, c = vertices[face]
        n = np.cross(b - a, c - a)
        n = n / np.linalg.norm(n)
        out += struct.pack("<12fH", *n, *a, *b, *c, 0)
    path.write_bytes(bytes(out))
    return path


def _geometry(gid, vertices, faces, normals=None):
    pos = " ".join(f"{float(v)!r}" for v in np.ravel(vertices))
    if normals is None:
        inputs = f'<input semantic="VERTEX" source="#{gid}-v" offset="0"/>'
        p = " ".join(str(i) for i in np.ravel(faces))
        extra = ""
    else:  # one normal a face: corners (position, normal) with offsets 0 and 1
        inputs = (
            f'<input semantic="VERTEX" source="#{gid}-v" offset="0"/>'
            f'<input semantic="NORMAL" source="#{gid}-n" offset="1"/>'
        )
        p = " ".join(f"{i} {k}" for k, face in enumerate(faces) for i in face)
        extra = (
            f'<source id="{gid}-n"><float_array id="{gid}-na" count="{np.size(normals)}">'
            + " ".join(f"{float(v)!r}" for v in np.ravel(normals))
            + f'</float_array><technique_common><accessor source="#{gid}-na" '
            f'count="{len(normals)}" stride="3"/></technique_common></source>'
        )
    return (
        f'<geometry id="{gid}"><mesh><source id="{gid}-p"><float_array id="{gid}-a" '
        f'count="{np.size(vertices)}">{pos}</float_array><technique_common><accessor '
        f'source="#{gid}-a" count="{len(vertices)}" stride="3"/></technique_common></source>'
        f'{extra}<vertices id="{gid}-v"><input semantic="POSITION" source="#{gid}-p"/>'
        f'</vertices><triangles count="{len(faces)}">{inputs}<p>{p}</p></triangles></mesh>'
        "</geometry>"
    )


def write_dae(path, up="Z_UP", geometries=None, scene=None, library_nodes=""):
    """A COLLADA 1.4 file; by default the box as one geometry in one node."""
    geometries = geometries or _geometry("box", CORNERS, FACES)
    scene = scene or '<node name="SketchUp"><instance_geometry url="#box"/></node>'
    path.write_text(
        '<?xml version="1.0" encoding="utf-8"?>\n'
        '<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">'
        f'<asset><unit meter="0.0254" name="inch"/><up_axis>{up}</up_axis></asset>'
        f"<library_geometries>{geometries}</library_geometries>"
        f"{library_nodes}"
        f'<library_visual_scenes><visual_scene id="s">{scene}</visual_scene>'
        '</library_visual_scenes><scene><instance_visual_scene url="#s"/></scene></COLLADA>'
    )
    return path


def triangles_as_points(mesh):
    """The triangles as sets of corner coordinates: independent of vertex numbering."""
    return sorted(
        tuple(sorted(tuple(np.round(mesh.vertices[i], 9)) for i in t)) for t in mesh.triangles
    )


@pytest.fixture
def box_obj(tmp_path):
    return write_obj(tmp_path / "box.obj")


# ---- read_mesh ---------------------------------------------------------------------------


def test_obj_stl_and_collada_read_the_same_box(tmp_path):
    meshes = [
        read_mesh(write_obj(tmp_path / "box.obj")),
        read_mesh(write_stl(tmp_path / "box.stl")),
        read_mesh(write_dae(tmp_path / "box.dae")),
    ]
    for mesh in meshes:
        vertices, triangles = mesh  # unpacks as a pair
        assert vertices.dtype == np.float64 and vertices.shape == (8, 3)
        assert np.issubdtype(triangles.dtype, np.integer) and triangles.shape == (12, 3)
        np.testing.assert_allclose(mesh.lower, [0, 0, 0], atol=1e-6)
        np.testing.assert_allclose(mesh.upper, BOX_SIDES, atol=1e-6)
        np.testing.assert_allclose(mesh.centre, BOX_SIDES / 2, atol=1e-6)
        assert mesh.largest_side == pytest.approx(3.0)
    first = triangles_as_points(meshes[0])
    assert triangles_as_points(meshes[2]) == first
    assert len(triangles_as_points(meshes[1])) == 12


def test_collada_up_axis_is_turned_to_z_up_or_to_omplapps_y_up(tmp_path):
    p = np.array([1.0, 2.0, 3.0])
    tri = np.array([[0, 1, 2]])
    geometry = _geometry("t", [p, p + [1, 0, 0], p + [0, 1, 0]], tri)
    cases = {  # the file's (1, 2, 3) in the Z-up frame, and in OMPL.app's (Assimp's) Y-up
        "Z_UP": ([1, 2, 3], [1, 3, -2]),
        "Y_UP": ([1, -3, 2], [1, 2, 3]),
        "X_UP": ([-2, -3, 1], [-2, 1, 3]),
    }
    for up, (z_up, y_up) in cases.items():
        node = '<node><instance_geometry url="#t"/></node>'
        path = write_dae(tmp_path / f"{up}.dae", up, geometry, node)
        assert collada_up_axis(path) == up
        first = read_mesh(path).vertices
        assert any(np.allclose(v, z_up) for v in first), (up, first)
        assert any(np.allclose(v, y_up) for v in read_mesh(path, up="y").vertices), up


def test_an_ascii_stl_reads(tmp_path):
    path = tmp_path / "t.stl"
    path.write_text(
        "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 2 0 0\nvertex 0 1 0\n"
        "endloop\nendfacet\nendsolid t\n"
    )
    mesh = read_mesh(path)
    assert len(mesh.triangles) == 1
    np.testing.assert_allclose(mesh.upper, [2, 1, 0])


def test_obj_and_stl_keep_their_numbers_in_both_frames(tmp_path, box_obj):
    stl = write_stl(tmp_path / "box.stl")
    for path in (box_obj, stl):
        np.testing.assert_allclose(read_mesh(path, up="y").vertices, read_mesh(path).vertices)


def test_nodes_matrices_instances_and_several_meshes_a_node(tmp_path):
    # two geometries in one node (Coal 3.0.3's loader numbers the second one's triangles
    # from the node's first vertex), a node matrix, and a library node instanced twice
    tri = [[0, 1, 2]]
    geometries = _geometry("a", [[0, 0, 0], [1, 0, 0], [0, 1, 0]], tri) + _geometry(
        "b", [[10, 0, 0], [11, 0, 0], [10, 0, 1]], tri
    )
    library = (
        '<library_nodes><node id="lib"><translate>0 0 5</translate>'
        '<instance_geometry url="#a"/></node></library_nodes>'
    )
    scene = (
        '<node name="SketchUp"><instance_geometry url="#a"/><instance_geometry url="#b"/>'
        '<node><matrix>1 0 0 100 0 1 0 0 0 0 1 0 0 0 0 1</matrix><instance_node url="#lib"/>'
        '</node><node><rotate>0 0 1 90</rotate><instance_node url="#lib"/></node></node>'
    )
    mesh = read_mesh(write_dae(tmp_path / "nodes.dae", "Z_UP", geometries, scene, library))
    expected = sorted(
        tuple(sorted(tuple(float(c) for c in v) for v in t))
        for t in (
            [(0, 0, 0), (1, 0, 0), (0, 1, 0)],
            [(10, 0, 0), (11, 0, 0), (10, 0, 1)],
            [(100, 0, 5), (101, 0, 5), (100, 1, 5)],
            [(0, 0, 5), (0, 1, 5), (-1, 0, 5)],  # rotated 90° about z
        )
    )
    assert [tuple(tuple(c + 0.0 for c in v) for v in t) for t in triangles_as_points(mesh)] == [
        tuple(tuple(pytest.approx(c, abs=1e-9) for c in v) for v in t) for t in expected
    ]


def test_centre_counts_a_corner_once_per_normal(tmp_path):
    # two triangles sharing the edge (0,0,0)-(1,0,0), one normal each: the shared
    # positions are two corners each (OMPL.app places this mean, not the positions' mean)
    vertices = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=float)
    faces = np.array([[0, 1, 2], [1, 0, 3]])
    normals = np.array([[0, 0, 1], [0, -1, 0]], dtype=float)
    path = write_dae(tmp_path / "fold.dae", "Z_UP", _geometry("f", vertices, faces, normals),
                     '<node><instance_geometry url="#f"/></node>')  # fmt: skip
    mesh = read_mesh(path)
    corners = vertices[[0, 1, 2, 1, 0, 3]]
    np.testing.assert_allclose(mesh.centre, corners.mean(axis=0))
    np.testing.assert_allclose(mesh.vertices.mean(axis=0), vertices.mean(axis=0))


def test_lines_are_vertices_of_the_centre_not_triangles(tmp_path):
    # Assimp keeps <lines> as meshes of their own: OMPL.app's centre counts their vertices
    tri = _geometry("t", [[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]])
    lines = (
        '<geometry id="l"><mesh><source id="l-p"><float_array id="l-a" count="9">'
        '0 0 0 4 4 4 8 8 8</float_array><technique_common><accessor source="#l-a" '
        'count="3" stride="3"/></technique_common></source><vertices id="l-v"><input '
        'semantic="POSITION" source="#l-p"/></vertices><lines count="2"><input '
        'semantic="VERTEX" source="#l-v" offset="0"/><p>0 1 1 2</p></lines></mesh></geometry>'
    )
    scene = '<node><instance_geometry url="#t"/><instance_geometry url="#l"/></node>'
    mesh = read_mesh(write_dae(tmp_path / "lines.dae", "Z_UP", tri + lines, scene))
    assert len(mesh.triangles) == 1 and len(mesh.vertices) == 3
    corners = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 0], [4, 4, 4], [8, 8, 8.0]])
    np.testing.assert_allclose(mesh.centre, corners.mean(axis=0))


@pytest.mark.parametrize(
    "name, text, match",
    [
        ("missing.obj", None, "not found"),
        ("box.ply", "ply\n", "expected a Collada, OBJ or STL"),
        ("bad.dae", "<COLLADA><asset>", "cannot read mesh"),
        ("empty.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n", "has no triangles"),
        ("nan.obj", "v 0 0 nan\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "not finite"),
        ("index.obj", "v 0 0 0\nv 1 0 0\nf 1 2 7\n", "names no vertex"),
        ("text.obj", "v 0 zero 0\n", "cannot read mesh"),
        ("point.obj", "v 1 1 1\nv 1 1 1\nv 1 1 1\nf 1 2 3\n", "single point"),
        ("noscene.dae", '<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema"/>',
         "no <visual_scene>"),
        ("up.dae", None, "up_axis"),
        ("junk.stl", "not a mesh\n", "cannot read mesh"),
        ("empty.stl", "", "cannot read mesh"),
    ],
)  # fmt: skip
def test_bad_meshes_are_refused_naming_the_file(tmp_path, name, text, match):
    path = tmp_path / name
    if name == "up.dae":
        write_dae(path, "W_UP")
    elif text is not None:
        path.write_text(text)
    with pytest.raises(RobotDescriptionError, match=match) as info:
        read_mesh(path)
    assert isinstance(info.value, SVPlanningError)
    assert name in str(info.value)


def test_read_mesh_refuses_an_unknown_frame(box_obj):
    with pytest.raises(RobotDescriptionError, match="up must be one of"):
        read_mesh(box_obj, up="x")


# ---- the body ----------------------------------------------------------------------------


def test_mesh_body_is_a_free_flyer_centred_on_its_mesh(box_obj):
    lower, upper = (-1.0, -2.0, -3.0), (4.0, 5.0, 6.0)
    robot = mesh_body(box_obj, lower, upper)
    assert robot.name == "box" and robot.dof == 6
    assert robot.joint_names == ("x", "y", "z", "yaw", "pitch", "roll")
    np.testing.assert_allclose(robot.lower, [*lower, -np.pi, -np.pi, -np.pi])
    np.testing.assert_allclose(robot.upper, [*upper, np.pi, np.pi, np.pi])
    (geometry,) = robot.collision_model.geometryObjects
    assert type(geometry.geometry).__name__ == "BVHModelOBBRSS"
    np.testing.assert_allclose(np.asarray(geometry.geometry.vertices()).mean(axis=0), 0, atol=1e-12)
    # q = (x, y, z, yaw, pitch, roll) places body point b at p + Rz(yaw) Ry(pitch) Rx(roll) b
    q = np.array([0.5, 1.0, 1.5, 0.3, -0.4, 0.5])
    data = robot.model.createData()
    gdata = pin.GeometryData(robot.collision_model)
    pin.forwardKinematics(robot.model, data, robot.to_pinocchio(q))
    pin.updateGeometryPlacements(robot.model, data, robot.collision_model, gdata)
    rz = pin.utils.rotate("z", q[3])
    ry = pin.utils.rotate("y", q[4])
    rx = pin.utils.rotate("x", q[5])
    np.testing.assert_allclose(gdata.oMg[0].rotation, rz @ ry @ rx, atol=1e-12)
    np.testing.assert_allclose(gdata.oMg[0].translation, q[:3], atol=1e-12)


def test_load_robot_takes_a_mesh_and_its_spec_round_trips(box_obj):
    bounds = ((-5, -5, -5), (5, 5, 5))
    robot = load_robot(box_obj, position_bounds=bounds)
    spec = robot.spec
    assert spec.is_mesh and not spec.is_builtin and spec.mesh == str(box_obj)
    assert spec.position_bounds == ((-5.0, -5.0, -5.0), (5.0, 5.0, 5.0))
    assert spec.mesh_up == "z" and len(spec.sha256) == 64
    data = json.loads(json.dumps(spec.to_dict()))
    assert RobotSpec.from_dict(data) == spec
    assert robot_spec(data) == spec
    assert load_robot(spec).spec == spec
    assert load_robot(data).spec.sha256 == spec.sha256
    assert "box.obj" in str(spec) and "[-5, 5]" in str(spec)


def test_the_hash_covers_the_mesh_bytes_the_bounds_and_the_frame(tmp_path, box_obj):
    bounds = ((-5, -5, -5), (5, 5, 5))
    base = load_robot(box_obj, position_bounds=bounds).spec.sha256
    other_box = ((-5, -5, -5), (5, 5, 6))
    assert load_robot(box_obj, position_bounds=other_box).spec.sha256 != base
    assert load_robot(box_obj, position_bounds=bounds, mesh_up="y").spec.sha256 != base
    (tmp_path / "elsewhere").mkdir()
    moved = write_obj(tmp_path / "elsewhere" / "body.obj")
    assert load_robot(moved, position_bounds=bounds).spec.sha256 == base  # bytes, not paths
    longer = write_obj(tmp_path / "long.obj", CORNERS * [1, 1, 2])
    assert load_robot(longer, position_bounds=bounds).spec.sha256 != base
    spec = load_robot(box_obj, position_bounds=bounds).spec
    write_obj(box_obj, CORNERS * [1, 2, 1])  # the file changes under the recorded spec
    with pytest.raises(RobotChangedError, match="mesh and position bounds"):
        load_robot(spec)
    assert load_robot(spec.without_hash()).spec.sha256 != base


def test_a_mesh_without_bounds_and_bounds_without_a_mesh_are_refused(box_obj):
    with pytest.raises(RobotDescriptionError, match="--bounds XMIN YMIN ZMIN XMAX YMAX ZMAX"):
        load_robot(box_obj)
    with pytest.raises(RobotDescriptionError, match="apply to a mesh body"):
        load_robot("lshape", position_bounds=((0, 0, 0), (1, 1, 1)))
    with pytest.raises(RobotDescriptionError, match="apply to a mesh body"):
        RobotSpec(name="lshape", position_bounds=((0, 0, 0), (1, 1, 1)))
    with pytest.raises(RobotDescriptionError, match="needs position_bounds"):
        RobotSpec(mesh=str(box_obj))
    with pytest.raises(RobotDescriptionError, match="URDF paths"):
        load_robot(box_obj, position_bounds=((0, 0, 0), (1, 1, 1)), srdf="x.srdf")


@pytest.mark.parametrize(
    "bounds, match",
    [
        (((0, 0, 0), (1, 1)), "each three numbers"),
        (((0, 0, 0), (1, 1, 0)), "z from 0.0 to 0.0"),
        (((0, 0, np.nan), (1, 1, 1)), "finite"),
        ((0, 1), "each three numbers"),
        ((("a", 0, 0), (1, 1, 1)), "each three numbers"),
    ],
)
def test_bad_bounds_are_refused(box_obj, bounds, match):
    with pytest.raises(RobotDescriptionError, match=match):
        load_robot(box_obj, position_bounds=bounds)


def test_an_omplapp_cfg_names_its_robot_and_volume(tmp_path):
    (tmp_path / "meshes").mkdir()
    write_dae(tmp_path / "meshes" / "robot.dae")
    cfg = tmp_path / "problem.cfg"
    cfg.write_text(
        "[problem]\nname = test\nrobot = meshes/robot.dae\nworld = meshes/world.dae\n"
        "volume.min.x = -10\nvolume.min.y = -20\nvolume.min.z = -30\n"
        "volume.max.x = 10\nvolume.max.y = 20\nvolume.max.z = 30\n"
        "\n[benchmark]\ntime_limit = 1\n[planner]\nrrt =\nprm\nrrt = 100%\n"  # as OMPL.app's own
    )
    problem = read_omplapp_robot(cfg)
    assert problem.mesh == str(tmp_path / "meshes" / "robot.dae")
    assert (problem.lower, problem.upper) == ((-10.0, -20.0, -30.0), (10.0, 20.0, 30.0))
    robot = load_robot(cfg)
    assert robot.spec.mesh == problem.mesh and robot.spec.mesh_up == "y"
    np.testing.assert_allclose(robot.lower[:3], problem.lower)
    # OMPL.app's frame: the Z_UP box (2 × 1 × 3 in x, y, z) turned to Y-up is 2 × 3 × 1
    vertices = np.asarray(robot.collision_model.geometryObjects[0].geometry.vertices())
    np.testing.assert_allclose(np.ptp(vertices, axis=0), [2.0, 3.0, 1.0])
    cfg.write_text("[problem]\nrobot = meshes/robot.dae\nvolume.min.x = 0\n")
    with pytest.raises(RobotDescriptionError, match="no volume.min.y"):
        load_robot(cfg)
    cfg.write_text("[problem]\nname = x\n")
    with pytest.raises(RobotDescriptionError, match="has no robot"):
        read_omplapp_robot(cfg)


# ---- the labeler's Δ and the CLI ---------------------------------------------------------


def test_default_resolution_follows_the_body(box_obj):
    assert default_resolution(load_robot("lshape")) == 0.025
    robot = load_robot(box_obj, position_bounds=((-5, -5, -5), (5, 5, 5)))
    assert default_resolution(robot) == pytest.approx(3.0 / 24)
    assert default_resolution(robot.spec) == pytest.approx(3.0 / 24)  # from the spec alone
    assert SweptVolumeLabeler(robot).resolution == pytest.approx(3.0 / 24)
    assert SweptVolumeLabeler(load_robot("lshape")).resolution == 0.025


def test_a_box_mesh_at_rest_sweeps_its_volume_within_the_voxel_error(box_obj):
    robot = load_robot(box_obj, position_bounds=((-5, -5, -5), (5, 5, 5)))
    labeler = SweptVolumeLabeler(robot)  # Δ = 3 / 24 mesh units
    delta = labeler.resolution
    q = np.array([0.01, 0.02, 0.03, 0, 0, 0])
    volume = float(labeler.volumes(q, q)[0])  # in mesh units³
    # the cubes the box meets: at least the box, at most one more cube a side an axis
    assert np.prod(BOX_SIDES) <= volume <= np.prod(BOX_SIDES + 2 * delta) + 1e-9
    moved = float(labeler.volumes(q, q + [1, 0, 0, 0, 0, 0])[0])
    assert moved >= np.prod(BOX_SIDES + [1, 0, 0])


def test_cli_sweep_takes_a_mesh_with_bounds_and_prints_mesh_units(box_obj, capsys):
    args = ["sweep", "--robot", str(box_obj), "--q1", *"0 0 0 0 0 0".split(),
            "--q2", *"1 0 0 0 0 0".split()]  # fmt: skip
    assert main(args + ["--bounds", "-5", "-5", "-5", "5", "5", "5", "--json"]) == 0
    out = capsys.readouterr().out
    assert "mesh units³" in out and "m³" not in out.replace("mesh units³", "")
    result = json.loads(out.strip().splitlines()[-1])
    assert result["resolution"] == pytest.approx(3.0 / 24) and result["units"] == "mesh units"
    labeler = SweptVolumeLabeler(load_robot(box_obj, position_bounds=((-5,) * 3, (5,) * 3)))
    assert result["cells"] == len(labeler.cells(np.zeros(6), np.array([1.0, 0, 0, 0, 0, 0])))
    assert main(args) == 2
    assert "--bounds XMIN YMIN ZMIN XMAX YMAX ZMAX" in capsys.readouterr().err


def test_the_lshape_is_unchanged():
    robot = load_robot("lshape")
    assert robot.spec == RobotSpec(name="lshape", sha256=robot.spec.sha256)
    assert robot.spec.sha256 == "116a8bec82df44c5270c1c4b667e0f0863141c27815b28cce81e475fb7952c10"
    np.testing.assert_array_equal(robot.lower, [-1.5] * 3 + [-np.pi] * 3)
    np.testing.assert_array_equal(robot.upper, [1.5] * 3 + [np.pi] * 3)


# ---- datasets and checkpoints ------------------------------------------------------------


def test_a_dataset_of_a_mesh_body_records_it_and_refuses_another(tmp_path, box_obj, capsys):
    from sv_planning.learn import DatasetError, DatasetSpec, build_dataset
    from sv_planning.learn.dataset import load_dataset

    out = tmp_path / "d"
    args = ["label", "--robot", str(box_obj), "--bounds", *"-5 -5 -5 5 5 5".split(),
            "--pairs", "8", "--steps", "4", "--shard-size", "4", "--workers", "1",
            "--out", str(out), "--quiet"]  # fmt: skip
    assert main(args) == 0
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["spec"]["resolution"] == pytest.approx(3.0 / 24)  # the body's default Δ
    dataset = load_dataset(out)
    robot = load_robot(box_obj, position_bounds=((-5,) * 3, (5,) * 3))
    assert dataset.robot_spec == robot.spec and len(dataset) == 8
    write_obj(box_obj, CORNERS * [1, 1, 2])  # another body under the same name and bounds
    spec = DatasetSpec(robot=robot.spec.without_hash(), pairs=8, resolution=3.0 / 24, steps=4,
                       shard_size=4)  # fmt: skip
    with pytest.raises(DatasetError, match="changed since"):
        build_dataset(spec, out, workers=1, progress=False)


def test_a_checkpoint_of_one_mesh_body_refuses_another(tmp_path, box_obj):
    from sv_planning.learn import CheckpointError
    from sv_planning.learn.checkpoint import check_robot

    bounds = ((-5,) * 3, (5,) * 3)
    made = load_robot(box_obj, position_bounds=bounds)
    meta = {"robot": {"name": made.name, "dof": made.dof, "lower": made.lower.tolist(),
                      "upper": made.upper.tolist(), "spec": made.spec.to_dict(),
                      "sha256": made.spec.sha256}}  # fmt: skip
    check_robot(meta, made, "ckpt")
    (tmp_path / "other").mkdir()
    other = load_robot(
        write_obj(tmp_path / "other" / "box.obj", CORNERS * 2), position_bounds=bounds
    )
    with pytest.raises(CheckpointError, match="changed since training"):
        check_robot(meta, other, "ckpt")
    wider = load_robot(box_obj, position_bounds=((-6,) * 3, (5,) * 3))
    with pytest.raises(CheckpointError, match="other bounds"):
        check_robot(meta, wider, "ckpt")
