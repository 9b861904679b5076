import functools

import numpy as np
import pytest

import sv_planning as sv


@functools.cache
def _robot(name):
    return sv.load_robot(name)


@pytest.fixture(params=["lshape", "iiwa14", "panda"])
def any_robot(request):
    return _robot(request.param)


@pytest.fixture
def lshape():
    return _robot("lshape")


@pytest.fixture
def panda():
    return _robot("panda")


@pytest.fixture
def iiwa14():
    return _robot("iiwa14")


@pytest.fixture
def rng():
    return np.random.default_rng(12345)
