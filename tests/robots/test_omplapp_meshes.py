"""OMPL.app's own meshes and paths under read_mesh's conventions (skipped without them).

Set ``SV_PLANNING_OMPLAPP`` to OMPL.app's ``resources/3D`` folder to run these. Each
``.path`` state (``x y z qx qy qz qw``, one a line) becomes the mesh body's configuration
``(x, y, z, yaw, pitch, roll)`` with ``R = Rz(yaw) Ry(pitch) Rx(roll)``; the body (the
``.cfg``'s robot, loaded by ``load_robot(FILE.cfg)``: OMPL.app's frame, centred where
OMPL.app centres it) is placed by its Pinocchio model and checked against the ``.cfg``'s
world mesh with Coal directly.
"""

import configparser
import os
import warnings
from pathlib import Path

import coal
import numpy as np
import pinocchio as pin
import pytest
from scipy.spatial.transform import Rotation

from sv_planning import load_robot
from sv_planning.robots import read_mesh
from sv_planning.robots.mesh import mesh_bvh

ROOT = os.environ.get("SV_PLANNING_OMPLAPP")
pytestmark = pytest.mark.skipif(
    not ROOT, reason="SV_PLANNING_OMPLAPP names no OMPL.app resources/3D folder"
)
FOLDER = Path(ROOT) if ROOT else Path()


def _cfg(path):
    parser = configparser.ConfigParser(strict=False, allow_no_value=True, interpolation=None)
    parser.read(path)
    return parser["problem"]


def _problems():
    if not ROOT:
        return []
    return sorted(
        p.stem
        for p in FOLDER.glob("*.path")
        if (FOLDER / f"{p.stem}.cfg").is_file()
        and (FOLDER / _cfg(FOLDER / f"{p.stem}.cfg")["world"]).is_file()
    )


def _robot_meshes():
    if not ROOT:
        return []
    names = {_cfg(p)["robot"] for p in FOLDER.glob("*.cfg")}
    return sorted(n for n in names if (FOLDER / n).is_file())


@pytest.mark.parametrize("name", _robot_meshes())
def test_every_omplapp_robot_mesh_loads(name):
    for up in ("z", "y"):
        mesh = read_mesh(FOLDER / name, up)
        assert len(mesh.triangles) > 0 and np.isfinite(mesh.vertices).all()
        assert mesh.largest_side > 0


def _colliding_states(name, up):
    """How many of the ``.path``'s states collide with the world, and how many there are."""
    cfg = FOLDER / f"{name}.cfg"
    robot = load_robot(cfg, mesh_up=up)
    world = read_mesh(FOLDER / _cfg(cfg)["world"], up)
    world_bvh = mesh_bvh(world.vertices, world.triangles)
    states = np.loadtxt(FOLDER / f"{name}.path", ndmin=2)
    with warnings.catch_warnings():  # at pitch ±π/2 any split of yaw and roll is the rotation
        warnings.simplefilter("ignore", UserWarning)
        yaw_pitch_roll = Rotation.from_quat(states[:, 3:7]).as_euler("ZYX")
    q = np.hstack([states[:, :3], yaw_pitch_roll])
    model, geometry = robot.model, robot.collision_model
    data, gdata = model.createData(), pin.GeometryData(geometry)
    body = geometry.geometryObjects[0].geometry
    colliding = 0
    for config in q:
        pin.forwardKinematics(model, data, robot.to_pinocchio(config))
        pin.updateGeometryPlacements(model, data, geometry, gdata)
        placement = gdata.oMg[0]
        pose = coal.Transform3s(placement.rotation, placement.translation)
        colliding += coal.collide(
            body,
            pose,
            world_bvh,
            coal.Transform3s(),
            coal.CollisionRequest(),
            coal.CollisionResult(),
        )
    return colliding, len(q), robot, q


@pytest.mark.parametrize("name", _problems())
def test_every_path_state_is_collision_free_in_omplapps_frame(name):
    colliding, count, robot, q = _colliding_states(name, "y")
    assert colliding == 0, f"{colliding} of {count} states collide"
    # the states lie in the .cfg's volume: the bounds are in the same frame
    robot.check_configurations(q)


def test_the_files_z_up_frame_is_not_omplapps():
    # the same meshes and states in the file's Z-up frame: states collide or leave the
    # world (measured: 329 of the ten paths' 1247 states collide, 49 of cubicles' 211;
    # Easy's states all lie outside its world's bounding box; in OMPL.app's frame none
    # collides and all lie inside)
    colliding, count, _, _ = _colliding_states("cubicles", "z")
    assert colliding > 0.1 * count
    states = np.loadtxt(FOLDER / "Easy.path", ndmin=2)[:, :3]
    for up, share in (("y", 1.0), ("z", 0.0)):
        world = read_mesh(FOLDER / "Easy_env.dae", up)
        inside = np.all((states >= world.lower) & (states <= world.upper), axis=1)
        assert inside.mean() == share, up
