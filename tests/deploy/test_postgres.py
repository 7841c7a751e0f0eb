"""PostgreSQL for a lab server: .ci/postgres.sh, and a real server storing datasets in it."""

from __future__ import annotations

import os
import shutil
import subprocess

import httpx
import numpy as np
import pytest
import sqlalchemy as sa

from tests.deploy.live_server import (
    POSTGRES_SKIP,
    REPO,
    LiveServer,
    checkout_command,
    postgres_schema,
    server_env,
)
from tests.robustness.upload_client import arrays, payload

URL = os.environ.get("GLOVELAB_TEST_POSTGRES_URL")
needs_postgres = pytest.mark.skipif(POSTGRES_SKIP is not None, reason=str(POSTGRES_SKIP))


def _source_script(env: dict) -> subprocess.CompletedProcess:
    script = (
        "set -euo pipefail; source .ci/postgres.sh; "
        'echo "after:${GLOVELAB_TEST_POSTGRES_URL-unset}"'
    )
    return subprocess.run(
        [shutil.which("bash") or "/bin/bash", "-c", script],
        cwd=REPO,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )


def test_postgres_script_without_server_tools_says_why_and_does_not_abort_the_caller():
    result = _source_script({"PATH": "/nonexistent", "HOME": "/nonexistent"})
    assert result.returncode == 0, result.stderr
    assert result.stdout == "after:unset\n"
    (line,) = result.stderr.splitlines()
    assert line.startswith("postgres.sh: pg_createcluster not found")
    assert line.endswith("PostgreSQL storage tests will be skipped")


def test_postgres_script_keeps_a_url_the_caller_set():
    env = {"PATH": "/nonexistent", "GLOVELAB_TEST_POSTGRES_URL": "postgresql+psycopg://x@h/db"}
    result = _source_script(env)
    assert (result.returncode, result.stderr) == (0, "")
    assert result.stdout == "after:postgresql+psycopg://x@h/db\n"


@pytest.fixture
def schema_url():
    """A fresh schema in the test database (dropped afterwards): (URL, schema name)."""
    with postgres_schema() as selected:
        yield selected


@needs_postgres
@pytest.mark.slow
def test_server_on_postgresql_keeps_uploads_across_a_restart(schema_url, tmp_path):
    url, schema = schema_url
    env = server_env(tmp_path / "data", checkout=True, database_url=url, load_demo="false")
    names = [f"pg-{i}" for i in range(12)]
    with LiveServer(checkout_command(), env, tmp_path, extra=["--workers", "2"]) as server:
        with httpx.Client(base_url=server.url, timeout=30) as client:
            assert client.get("/api/health").json()["database"] == "ok"
            ids = {}
            for name in names:
                response = client.post("/api/datasets", **payload(name))
                assert response.status_code == 201, response.text
                ids[response.json()["id"]] = name
    assert not (tmp_path / "data" / "glovelab.db").exists(), "server used SQLite, not PostgreSQL"
    engine = sa.create_engine(URL)
    with engine.connect() as conn:
        stored = conn.execute(sa.text(f'SELECT count(*) FROM "{schema}".datasets')).scalar()
    engine.dispose()
    assert stored == len(names)
    with LiveServer(checkout_command(), env, tmp_path) as server:
        with httpx.Client(base_url=server.url, timeout=30) as client:
            listed = {d["id"]: d["name"] for d in client.get("/api/datasets").json()["datasets"]}
            assert listed == ids
            for id_, name in ids.items():
                full = client.get(f"/api/datasets/{id_}").json()
                freq_hz, real, imag = arrays(name)
                np.testing.assert_array_equal(full["frequency_hz"], freq_hz)
                np.testing.assert_array_equal(full["real"], real)
                np.testing.assert_array_equal(full["imag"], imag)
