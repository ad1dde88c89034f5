"""Fixtures of the multi-process tests."""

import pytest

from harness import new_domain_id, Processes


@pytest.fixture
def procs(tmp_path):
    group = Processes(tmp_path, new_domain_id())
    yield group
    group.stop_all()
