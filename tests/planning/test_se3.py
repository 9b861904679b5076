"""SE3Distance against OMPL's own ob.SE3StateSpace, and the rotation it reads."""

import numpy as np
import pytest
from ompl import base as ob
from scipy.spatial.transform import Rotation

from sv_planning import SVPlanningError, load_robot
from sv_planning.planning import SE3Distance, make_metric
from sv_planning.planning.se3 import quaternions


@pytest.fixture(scope="module")
def lshape():
    return load_robot("lshape")


def _ompl_distance(a: np.ndarray, b: np.ndarray) -> float:
    """OMPL's SE3StateSpace distance of two of our configurations."""
    space = ob.SE3StateSpace()
    bounds = ob.RealVectorBounds(3)
    bounds.setLow(-100)
    bounds.setHigh(100)
    space.setBounds(bounds)
    states = []
    for q in (a, b):
        s = space.allocState()
        s.setXYZ(*q[:3])
        x, y, z, w = Rotation.from_euler("ZYX", q[3:]).as_quat()  # R = Rz Ry Rx
        r = s.rotation()
        r.x, r.y, r.z, r.w = x, y, z, w
        states.append(s)
    return space.distance(states[0], states[1])


def test_quaternions_are_rz_ry_rx(lshape):
    rng = np.random.default_rng(0)
    Q = lshape.sample_uniform(50, rng)
    expected = Rotation.from_euler("ZYX", Q[:, 3:]).as_quat()
    got = quaternions(Q)
    # the same rotation: q or -q
    assert np.allclose(np.abs(np.einsum("ij,ij->i", got, expected)), 1.0)
    assert np.allclose(np.linalg.norm(got, axis=1), 1.0)


def test_matches_ompl_se3_state_space(lshape):
    rng = np.random.default_rng(1)
    A, B = lshape.sample_uniform(40, rng), lshape.sample_uniform(40, rng)
    B[:5] = A[:5]  # equal poses: distance 0
    B[5:10, 3:] = A[5:10, 3:]  # pure translations
    B[10:15, :3] = A[10:15, :3]  # pure rotations
    metric = SE3Distance(lshape)
    got = metric.pairwise(A, B)
    want = np.array([_ompl_distance(a, b) for a, b in zip(A, B)])
    assert np.allclose(got, want, rtol=1e-9, atol=1e-9)
    assert np.all(got[:5] == 0.0)
    assert np.allclose(got[5:10], np.linalg.norm(A[5:10, :3] - B[5:10, :3], axis=1))
    # one against many is the same as row by row
    assert np.allclose(metric.distances(A[0], B), [_ompl_distance(A[0], b) for b in B])


def test_a_half_turn_is_half_pi_and_a_full_turn_zero(lshape):
    metric = SE3Distance(lshape)
    q = np.zeros(6)
    half = np.array([0, 0, 0, np.pi, 0, 0])
    assert metric.distance(q, half) == pytest.approx(np.pi / 2)  # half the rotation's angle
    assert metric.distance(np.array([0, 0, 0, -np.pi, 0, 0]), half) == pytest.approx(0, abs=1e-7)


def test_refuses_an_arm():
    with pytest.raises(SVPlanningError, match="free-flying body"):
        SE3Distance(load_robot("iiwa14"))
    with pytest.raises(SVPlanningError, match="free-flying body"):
        make_metric("se3", load_robot("iiwa14"))


def test_make_metric_names_it(lshape):
    metric = make_metric("se3", lshape)
    assert isinstance(metric, SE3Distance) and metric.name == "se3"
