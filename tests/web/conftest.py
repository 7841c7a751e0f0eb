"""Fixtures of the web tests: an app on a temporary database, never the real data directory."""

import pytest
from webtools import make_settings, open_client


@pytest.fixture
def settings(tmp_path):
    return make_settings(tmp_path)


@pytest.fixture
def client(settings):
    with open_client(settings) as c:
        yield c
