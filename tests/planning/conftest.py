import pytest
from ompl import util as ou


@pytest.fixture(autouse=True)
def _quiet_ompl():
    ou.setLogLevel(ou.LOG_NONE)
    yield
    ou.setLogLevel(ou.LOG_WARN)
