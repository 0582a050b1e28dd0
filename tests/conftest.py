"""Suite-wide fixtures."""

from __future__ import annotations

import pytest


@pytest.fixture(autouse=True, scope="session")
def _sb3_logs_in_pytest_tmp(tmp_path_factory):
    """SB3's ``learn()`` without a log folder makes an (empty) ``/tmp/SB3-<timestamp>`` folder on every
    call; point it at pytest's tmp tree so a test run leaves nothing behind in ``/tmp``."""
    patch = pytest.MonkeyPatch()
    patch.setenv("SB3_LOGDIR", str(tmp_path_factory.mktemp("sb3_logs")))
    yield
    patch.undo()
