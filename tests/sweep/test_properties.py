import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

import sv_planning as sv

_ROBOTS = {}


def _labeler(name):
    if name not in _ROBOTS:
        _ROBOTS[name] = sv.SweptVolumeLabeler(sv.load_robot(name), resolution=0.05, steps=25)
    return _ROBOTS[name]


def _configs(name):
    robot = _labeler(name).robot
    unit = arrays(np.float64, (robot.dof,), elements=st.floats(0, 1, allow_nan=False))
    return unit.map(lambda u: robot.lower + u * (robot.upper - robot.lower))


def _pair_strategy():
    return st.sampled_from(["lshape", "iiwa14", "panda"]).flatmap(
        lambda name: st.tuples(st.just(name), _configs(name), _configs(name))
    )


@settings(max_examples=30, deadline=None)
@given(_pair_strategy())
def test_symmetric(case):
    name, a, b = case
    lab = _labeler(name)
    assert lab.volume(a, b) == lab.volume(b, a)


@settings(max_examples=30, deadline=None)
@given(_pair_strategy())
def test_dominates_endpoints(case):
    name, a, b = case
    lab = _labeler(name)
    assert lab.volume(a, b) >= max(lab.volume(a, a), lab.volume(b, b))


@settings(max_examples=20, deadline=None)
@given(
    st.sampled_from(["lshape", "iiwa14", "panda"]).flatmap(
        lambda n: st.tuples(st.just(n), _configs(n))
    )
)
def test_standing_still_is_the_voxelized_robot(case):
    name, q = case
    lab = _labeler(name)
    single = sv.SweptVolumeLabeler(lab.robot, resolution=lab.resolution, steps=1)
    assert lab.volume(q, q) == single.volume(q, q) == len(lab.cells(q)) * lab.cell_volume


def test_batch_equals_one_by_one(any_robot, rng):
    lab = sv.SweptVolumeLabeler(any_robot, resolution=0.05, steps=20)
    q1, q2 = any_robot.sample_uniform(7, rng), any_robot.sample_uniform(7, rng)
    batch = lab.volumes(q1, q2)
    np.testing.assert_array_equal(batch, [lab.volume(a, b) for a, b in zip(q1, q2)])


def test_more_chunks_than_one(lshape, rng, monkeypatch):
    import sv_planning.sweep.labeler as mod

    lab = sv.SweptVolumeLabeler(lshape, resolution=0.05, steps=10)
    q1, q2 = lshape.sample_uniform(9, rng), lshape.sample_uniform(9, rng)
    whole = lab.volumes(q1, q2)
    monkeypatch.setattr(mod, "CHUNK", 4)
    np.testing.assert_array_equal(lab.volumes(q1, q2), whole)


def test_standing_still_at_structured_configurations(any_robot):
    # Bounds and zeros put faces exactly on grid planes, where a one-ulp drift along the
    # "motion" would flip whole layers of cubes; a motion to itself must not drift.
    lab = sv.SweptVolumeLabeler(any_robot, resolution=0.05, steps=25)
    one = sv.SweptVolumeLabeler(any_robot, resolution=0.05, steps=1)
    mid = np.clip(np.zeros(any_robot.dof), any_robot.lower, any_robot.upper)
    for q in (any_robot.lower, any_robot.upper, mid):
        assert lab.volume(q, q) == one.volume(q, q)
        np.testing.assert_array_equal(any_robot.interpolate(q, q, 25)[0], np.tile(q, (26, 1)))
