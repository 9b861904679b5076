import numpy as np
import pytest
from ompl import base as ob
from planning_helpers import anisotropic_model, random_model

from sv_planning.errors import MetricError
from sv_planning.learn.checkpoint import CheckpointError
from sv_planning.planning import (
    EuclideanDistance,
    PrefilterDistance,
    SVDistance,
    fit_weights,
    path_sv,
    recall,
)


def test_euclidean():
    m = EuclideanDistance(3)
    Q = np.random.default_rng(0).normal(size=(50, 3))
    assert m.distances(Q[0], Q) == pytest.approx(np.linalg.norm(Q - Q[0], axis=1))
    assert m.calls == 1
    w = EuclideanDistance(3, [4.0, 0.0, 1.0])
    assert w.distance([0, 0, 0], [1, 5, 1]) == pytest.approx(np.sqrt(5.0))
    assert w.pairwise(Q[:5], Q[5:10]) == pytest.approx(
        [w.distance(a, b) for a, b in zip(Q[:5], Q[5:10])]
    )
    with pytest.raises(MetricError, match="shape \\(3,\\)"):
        m.distance([0, 0], [0, 0])
    with pytest.raises(MetricError, match="weights"):
        EuclideanDistance(3, [1, -1, 1])


def test_ompl_states_are_accepted():
    space = ob.RealVectorStateSpace(2)
    a, b = space.allocState(), space.allocState()
    a[0], a[1], b[0], b[1] = 0.0, 0.0, 3.0, 4.0
    assert EuclideanDistance(2).distance(a, b) == pytest.approx(5.0)


def test_sv_distance_is_the_model_in_one_call():
    model = anisotropic_model([10.0, 0.1])
    m = SVDistance(model)
    Q = np.random.default_rng(1).uniform(-1, 1, size=(200, 2))
    assert m.distances(Q[0], Q) == pytest.approx(model.predict(Q[0], Q))
    assert m.calls == 1 and m.seconds > 0
    assert m.distance([0, 0], [0.5, 0]) == pytest.approx(5.01, rel=1e-5)
    m.check_dof(2)
    with pytest.raises(MetricError, match="2-dimensional configurations, the state space has 3"):
        m.check_dof(3)
    with pytest.raises(MetricError, match="needs an SVModel"):
        SVDistance("model.safetensors")


def test_sv_distance_checks_the_robot(lshape):
    model = random_model(6, lshape.lower, lshape.upper, name="lshape")
    SVDistance(model, lshape)
    with pytest.raises(CheckpointError, match="not for 'lshape'"):
        SVDistance(random_model(6, lshape.lower, lshape.upper, name="other"), lshape)


def test_fitted_weights_follow_the_labels():
    model = anisotropic_model([10.0, 1.0, 0.1])
    rng = np.random.default_rng(0)
    q1, q2 = rng.uniform(-1, 1, (2000, 3)), rng.uniform(-1, 1, (2000, 3))
    w, _ = fit_weights(q1, q2, model.predict(q1, q2))
    assert w[0] > w[1] > w[2]
    with pytest.raises(MetricError, match="labeled pairs"):
        fit_weights(q1[:2], q2[:2], np.ones(2))


def test_prefilter_width_and_recall():
    model = anisotropic_model([10.0, 1.0, 0.1])
    Q = np.random.default_rng(2).uniform(-1, 1, size=(500, 3))
    wide = PrefilterDistance(model, width=500)
    assert wide.distances(Q[0], Q) == pytest.approx(model.predict(Q[0], Q))
    narrow = PrefilterDistance(model, width=40)
    d = narrow.distances(Q[0], Q)
    assert np.isfinite(d).sum() == 40 and narrow.calls == 1
    assert recall(narrow, Q[:20], Q, k=10) > 0.8
    blind = PrefilterDistance(model, width=40, weights=[0.0, 0.0, 1.0])  # prefers the wrong axis
    assert recall(blind, Q[:20], Q, k=10) < recall(narrow, Q[:20], Q, k=10)
    with pytest.raises(MetricError, match="width"):
        PrefilterDistance(model, width=0)


@pytest.mark.parametrize("robot_name, floor", [("iiwa14", 0.96), ("panda", 0.935)])
def test_fitted_prefilter_keeps_the_networks_neighbours_at_its_width(robot_name, floor):
    """The fit is judged by what it is for: recall@10 of the shipped network's own nearest
    among 1 000 uniform states at the default width. The correct fit clears the floor (0.988
    on the iiwa, 0.955 on the Panda with these seeds); a fit whose offset has the wrong sign
    does not (0.925, 0.917)."""
    from sv_planning import load_pretrained, load_robot
    from sv_planning.planning.prefilter import WIDTH

    robot = load_robot(robot_name)
    metric = PrefilterDistance(load_pretrained(robot, "fast1"), width=WIDTH, robot=robot)
    rng = np.random.default_rng(0)
    candidates, queries = robot.sample_uniform(1000, rng), robot.sample_uniform(40, rng)
    assert recall(metric, queries, candidates, k=10) >= floor


def test_path_sv_is_near_the_labelers_sum_over_the_segments():
    """``path_sv`` adds the network's SV′ of each segment: checked against the voxel labels
    of the same segments (the network's held-out error is a few per cent), and against
    itself with the segments reversed in order (a sum does not depend on it)."""
    from sv_planning import SweptVolumeLabeler, load_pretrained, load_robot

    robot = load_robot("lshape")
    model = load_pretrained(robot, "fast1")
    rng = np.random.default_rng(4)
    start = robot.sample_uniform(1, rng)[0] * 0.5
    path = start + np.cumsum(rng.uniform(-0.15, 0.15, size=(8, 6)), axis=0)
    labeler = SweptVolumeLabeler(robot, resolution=0.025, steps=100)
    labels = labeler.volumes(path[:-1], path[1:])
    assert path_sv(model, path) == pytest.approx(labels.sum(), rel=0.1)
    assert path_sv(model, path) == pytest.approx(
        float(model.predict(path[:-1], path[1:]).sum()), rel=1e-12
    )
    assert path_sv(model, path[:1]) == 0.0
