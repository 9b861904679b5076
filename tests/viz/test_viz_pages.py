"""Pages: written, well-formed, offline, and carrying the objects they promise."""

import numpy as np
import pinocchio as pin
import pytest
from scipy.spatial.transform import Rotation
from viz_helpers import ParsedPage, read_page

import sv_planning.viz as viz
from sv_planning import ConfigurationError, SVPlanningError, SweptVolumeLabeler
from sv_planning.planning import Box, Cylinder, Pose, Scene, Sphere
from sv_planning.robots import example_robot_data_share
from sv_planning.robots.registry import PANDA_FINGERS
from sv_planning.viz import (
    Page,
    VizError,
    boundary_faces,
    path_cells,
    path_page,
    save_html,
    sweep_page,
    visual_model,
)

Q1 = np.array([-0.3, 0.0, 0.1, 0.0, 0.0, 0.0])
Q2 = np.array([0.3, 0.2, 0.2, 1.2, 0.4, 0.0])


def written(page, tmp_path, name="page.html"):
    path = save_html(page, tmp_path / name)
    assert path.is_file() and not (tmp_path / (name + ".part")).exists()
    return read_page(path)


def test_public_names_are_listed_and_documented():
    import inspect

    for name in viz.__all__:
        value = getattr(viz, name)
        if inspect.isclass(value) or inspect.isfunction(value):
            assert inspect.getdoc(value), name
    assert issubclass(VizError, SVPlanningError)


def test_sweep_page_draws_both_ends_the_poses_between_and_the_surface(lshape, tmp_path):
    labeler = SweptVolumeLabeler(lshape, resolution=0.05, steps=40)
    cells = labeler.cells(Q1, Q2)
    page = written(sweep_page(lshape, Q1, Q2, resolution=0.05, steps=40, between=2), tmp_path)
    objects = page.objects()
    names = lshape.geometry_names()  # the L-shape has no visual meshes: its two boxes
    for node in ("start", "end", "between_1", "between_2"):
        assert {p for p in objects if p.startswith(f"/meshcat/{node}/")} == {
            f"/meshcat/{node}/visuals/{n}" for n in names
        }
    assert not any("between_3" in p for p in objects)
    vertices, triangles = page.mesh("/meshcat/swept_volume")
    assert len(triangles) == 2 * len(boundary_faces(cells)[0])
    # the surface encloses exactly the occupied cubes' box
    np.testing.assert_allclose(vertices.min(axis=0), cells.min(axis=0) * 0.05, atol=1e-6)
    np.testing.assert_allclose(vertices.max(axis=0), (cells.max(axis=0) + 1) * 0.05, atol=1e-6)
    # the title says the volume and the count
    assert str(len(cells)) in page.title and f"{len(cells) * 0.05**3:.4g} m³" in page.title
    assert page.scene["title"] == page.title


def test_sweep_page_places_the_robot_at_the_start_and_the_end(lshape, tmp_path):
    page = written(sweep_page(lshape, Q1, Q2, resolution=0.05, steps=10, between=1), tmp_path)
    transforms = page.transforms()
    for node, q in (("start", Q1), ("end", Q2), ("between_1", (Q1 + Q2) / 2)):
        place = lshape.geometry_placements(q[None])[0]  # (G, 3, 4)
        for g, name in enumerate(lshape.geometry_names()):
            m = transforms[f"/meshcat/{node}/visuals/{name}"]
            np.testing.assert_allclose(m[:3, :3], place[g, :, :3], atol=1e-9)
            np.testing.assert_allclose(m[:3, 3], place[g, :, 3], atol=1e-9)


def test_cells_given_are_the_cells_drawn(lshape, tmp_path):
    cells = np.array([[0, 0, 0], [0, 0, 1], [5, 5, 5]])
    page = written(sweep_page(lshape, Q1, Q2, cells, resolution=0.1, between=0), tmp_path)
    _, triangles = page.mesh("/meshcat/swept_volume")
    assert len(triangles) == 2 * (10 + 6)
    assert "3 cubes of 10 cm" in page.title


def test_page_is_offline_and_self_contained(lshape, tmp_path):
    page = written(sweep_page(lshape, Q1, Q2, resolution=0.1, steps=5), tmp_path)
    assert page.external == []  # nothing fetched: no script src, stylesheet, image
    viewer = [t for a, t in page.scripts if "MeshCat" in t and len(t) > 100_000]
    assert viewer, "meshcat's viewer script is inlined"
    text = (tmp_path / "page.html").read_text(encoding="utf-8")
    assert "fetch(" not in text.split("sv-planning-scene")[-1]  # commands replay in place


def test_a_title_that_looks_like_markup_stays_text(lshape, tmp_path):
    page = sweep_page(lshape, Q1, Q2, resolution=0.1, steps=5, title="a </script><b>bold")
    parsed = written(page, tmp_path)
    assert parsed.title == "a </script><b>bold"
    assert parsed.scene["title"] == "a </script><b>bold"


def test_panda_is_drawn_with_its_visual_meshes(panda, tmp_path):
    geometry, kind = visual_model(panda)
    assert kind == "visual"
    assert all(g.meshPath.endswith(".dae") for g in geometry.geometryObjects)
    q1, q2 = panda.sample_uniform(2, 3)
    page = written(sweep_page(panda, q1, q2, resolution=0.1, steps=10, between=0), tmp_path)
    start = {p for p in page.objects() if p.startswith("/meshcat/start/")}
    assert start == {f"/meshcat/start/visuals/{g.name}" for g in geometry.geometryObjects}
    vertices, triangles = page.mesh("/meshcat/start/visuals/panda_link4_0")
    assert 100 < len(triangles) < 20_000  # merged, not the file's 14 620
    assert (tmp_path / "page.html").stat().st_size < 10e6


def test_panda_visuals_follow_the_arm_and_the_locked_fingers(panda):
    """The visuals hung on the reduced model sit where the full model puts them."""
    share = example_robot_data_share()
    full = pin.buildModelFromUrdf(panda.source)
    full_visual = pin.buildGeomFromUrdf(full, panda.source, pin.VISUAL, package_dirs=[str(share)])
    reduced_visual, _ = visual_model(panda)
    q = panda.sample_uniform(1, 11)[0]
    q_full = pin.neutral(full)
    for j in range(1, full.njoints):
        name = full.names[j]
        q_full[full.joints[j].idx_q] = (
            PANDA_FINGERS[name] if name in PANDA_FINGERS else q[panda.joint_names.index(name)]
        )
    placements = {}
    for model, geometry, config in (
        (full, full_visual, q_full),
        (panda.model, reduced_visual, panda.to_pinocchio(q)),
    ):
        data, gdata = model.createData(), geometry.createData()
        pin.forwardKinematics(model, data, config)
        pin.updateGeometryPlacements(model, data, geometry, gdata)
        placements[id(geometry)] = {
            g.name: gdata.oMg[k].homogeneous for k, g in enumerate(geometry.geometryObjects)
        }
    a, b = placements[id(full_visual)], placements[id(reduced_visual)]
    assert set(a) == set(b)
    for name in a:
        np.testing.assert_allclose(b[name], a[name], atol=1e-9, err_msg=name)


def test_iiwa14_is_drawn_from_its_urdf_visuals(iiwa14):
    geometry, kind = visual_model(iiwa14)
    assert kind == "visual" and geometry.ngeoms > 0


def shelf():
    return Scene(
        (
            Box("board", Pose((0.6, 0.0, 0.4)), size=(0.3, 0.6, 0.02)),
            Sphere("ball", Pose((0.5, 0.4, 0.8)), radius=0.05),
            Cylinder("post/1", Pose((0.5, -0.4, 0.4)), radius=0.02, height=0.8),
        ),
        name="test shelf",
    )


def test_path_page_has_the_obstacles_two_animated_robots_and_their_volumes(lshape, tmp_path):
    a = np.stack([Q1, (Q1 + Q2) / 2 + 0.05, Q2])
    b = np.stack([Q1, Q2 + np.array([0, 0, 0.1, 0, 0, 0])])
    labeler = SweptVolumeLabeler(lshape, resolution=0.1, steps=20)
    page_obj = path_page(
        lshape, shelf(), {"SV′": a, "Euclidean": b}, resolution=0.1, steps=20, duration=2, fps=10
    )
    page = written(page_obj, tmp_path)
    objects = page.objects()
    obstacles = sorted(p for p in objects if p.startswith("/meshcat/scene/"))
    assert obstacles == sorted(
        f"/meshcat/scene/visuals/{n}" for n in ("board", "ball", "post_1")
    )  # one per obstacle; a "/" in a name would make a folder
    for name, q in (("SV′", a), ("Euclidean", b)):
        robot = {p for p in objects if p.startswith(f"/meshcat/{name}/robot/")}
        assert robot == {f"/meshcat/{name}/robot/visuals/{g}" for g in lshape.geometry_names()}
        _, triangles = page.mesh(f"/meshcat/{name}/swept_volume")
        assert len(triangles) == 2 * len(boundary_faces(path_cells(labeler, q))[0])
    anim = page.animation()
    assert anim["options"]["play"] is True
    clips = {c["path"]: c["clip"] for c in anim["animations"]}
    assert set(clips) == {
        f"/meshcat/{n}/robot/visuals/{g}" for n in ("SV′", "Euclidean") for g in ("bar0", "bar1")
    }
    # each robot runs its path in `duration` seconds, from its start to its goal
    for path, clip in clips.items():
        tracks = {t["name"]: t for t in clip["tracks"]}
        assert set(tracks) == {".position", ".quaternion"}
        times = np.frombuffer(tracks[".position"]["times"].data, dtype="<f4")
        assert times[0] == 0 and times[-1] == pytest.approx(2.0) and (np.diff(times) > 0).all()
        assert len(times) >= 2 * 10  # fps keyframes a second
        position = np.frombuffer(tracks[".position"]["values"].data, dtype="<f4").reshape(-1, 3)
        quaternion = np.frombuffer(tracks[".quaternion"]["values"].data, dtype="<f4")
        quaternion = quaternion.reshape(-1, 4)
        assert len(position) == len(quaternion) == len(times)
        q = a if "SV′" in path else b
        g = lshape.geometry_names().index(path.rsplit("/", 1)[1])
        for k, config in ((0, q[0]), (-1, q[-1])):
            place = lshape.geometry_placements(config[None])[0, g]
            np.testing.assert_allclose(position[k], place[:, 3], atol=1e-6)
            rotation = Rotation.from_quat(quaternion[k]).as_matrix()  # x, y, z, w as three.js
            np.testing.assert_allclose(rotation, place[:, :3], atol=1e-5)
    assert "SV′" in page.title and "Euclidean" in page.title and "test shelf" in page.title


def test_path_page_can_leave_out_the_volumes(lshape, tmp_path):
    page = written(
        path_page(lshape, Scene(()), {"one": np.stack([Q1, Q2])}, swept_volumes=False), tmp_path
    )
    assert not any("swept_volume" in p for p in page.objects())
    assert any(p.startswith("/meshcat/one/robot/") for p in page.objects())


def test_path_page_takes_cells_given(lshape, tmp_path):
    cells = {"one": np.array([[0, 0, 0]])}
    page = written(path_page(lshape, Scene(()), {"one": np.stack([Q1, Q2])}, cells=cells), tmp_path)
    assert len(page.mesh("/meshcat/one/swept_volume")[1]) == 12


@pytest.mark.parametrize(
    "paths, error, match",
    [
        ({}, VizError, "non-empty"),
        ({"a": np.zeros((0, 6))}, VizError, "no waypoints"),
        ({"a": np.zeros((2, 5))}, ConfigurationError, "shape"),
        ({"a": np.full((2, 6), 9.0)}, ConfigurationError, "outside the bounds"),
        ({"": np.zeros((2, 6))}, VizError, "non-empty, distinct"),
        ({"scene": np.zeros((2, 6))}, VizError, "not 'scene'"),
        ({"a/b": np.zeros((2, 6)), "a_b": np.zeros((2, 6))}, VizError, "distinct"),
    ],
)
def test_path_page_refuses_bad_paths(lshape, paths, error, match):
    with pytest.raises(error, match=match):
        path_page(lshape, Scene(()), paths, swept_volumes=False)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"duration": 0}, "duration"),
        ({"fps": 0}, "fps"),
        ({"cells": {"b": [[0, 0, 0]]}}, "not among the paths"),
    ],
)
def test_path_page_refuses_bad_options(lshape, kwargs, match):
    with pytest.raises(VizError, match=match):
        path_page(lshape, Scene(()), {"a": np.stack([Q1, Q2])}, **kwargs)


def test_path_page_refuses_what_is_not_a_scene_or_robot(lshape):
    with pytest.raises(VizError, match="Scene"):
        path_page(lshape, [], {"a": np.stack([Q1, Q2])})
    with pytest.raises(VizError, match="Robot"):
        path_page("lshape", Scene(()), {"a": np.stack([Q1, Q2])})


def test_sweep_page_refuses_bad_input(lshape):
    with pytest.raises(ConfigurationError):
        sweep_page(lshape, Q1[:5], Q2)
    with pytest.raises(VizError, match="between"):
        sweep_page(lshape, Q1, Q2, between=-1)
    with pytest.raises(VizError, match="one configuration"):
        sweep_page(lshape, np.stack([Q1, Q1]), Q2)
    with pytest.raises(SVPlanningError, match="resolution"):
        sweep_page(lshape, Q1, Q2, cells=[[0, 0, 0]], resolution=0)
    with pytest.raises(VizError, match="Robot"):
        sweep_page("lshape", Q1, Q2)


def test_save_html_refuses_what_is_not_a_page(tmp_path):
    with pytest.raises(VizError, match="Page"):
        save_html("<html>", tmp_path / "x.html")
    with pytest.raises(VizError, match="cannot write"):
        save_html(Page("t"), tmp_path / "missing" / "x.html")


def test_without_meshcat_the_error_says_how_to_install(monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "meshcat", None)
    with pytest.raises(VizError, match=r"pip install 'sv-planning\[viz\]'"):
        viz.require_meshcat()
    with pytest.raises(VizError, match="meshcat"):
        Page("t")


def test_page_keeps_the_latest_command_per_path():
    import meshcat.geometry as mg

    page = Page("t")
    page.viewer["a"].set_object(mg.Box([1, 1, 1]))
    page.viewer["a"].set_object(mg.Sphere(1))
    page.viewer["b/c"].set_object(mg.Box([1, 1, 1]))
    page.viewer["b"].delete()
    parsed = ParsedPage(page.html())
    objects = parsed.objects()
    assert set(objects) == {"/meshcat/a"}
    assert objects["/meshcat/a"]["geometries"][0]["type"] == "SphereGeometry"


URDF = """<?xml version="1.0"?>
<robot name="stick">
  <link name="base"/>
  <link name="arm">
    {visual}
    <collision><geometry><box size="0.1 0.1 0.5"/></geometry></collision>
  </link>
  <joint name="j" type="revolute">
    <parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
</robot>
"""


def test_a_urdf_without_visuals_is_drawn_with_its_collision_geometry(tmp_path):
    from sv_planning import load_robot

    (tmp_path / "stick.urdf").write_text(URDF.format(visual=""))
    robot = load_robot(tmp_path / "stick.urdf")
    geometry, kind = visual_model(robot)
    assert kind == "collision" and geometry is robot.collision_model
    page = written(sweep_page(robot, [0.0], [1.0], resolution=0.05, between=0), tmp_path)
    assert any(p.startswith("/meshcat/start/visuals/") for p in page.objects())


def test_a_urdf_whose_visual_mesh_is_missing_warns_and_draws_collisions(tmp_path):
    from sv_planning import load_robot

    visual = '<visual><geometry><mesh filename="missing.stl"/></geometry></visual>'
    (tmp_path / "stick.urdf").write_text(URDF.format(visual=visual))
    robot = load_robot(tmp_path / "stick.urdf")
    with pytest.warns(UserWarning, match="collision geometry"):
        _, kind = visual_model(robot)
    assert kind == "collision"


def test_a_geometry_meshcat_cannot_draw_is_an_error(lshape):
    import coal

    from sv_planning.robots import Robot

    geometry = lshape.collision_model.copy()
    triangle = coal.TriangleP(np.zeros(3), np.array([0.1, 0, 0]), np.array([0, 0.1, 0]))
    geometry.addGeometryObject(pin.GeometryObject("odd", 6, 0, pin.SE3.Identity(), triangle))
    robot = Robot("odd", lshape.model, geometry, lshape.joint_names, lshape.lower, lshape.upper)
    with pytest.raises(VizError, match="cannot draw"):
        viz.RobotDrawing(Page("t"), robot, "start")
