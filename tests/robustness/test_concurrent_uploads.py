"""500 concurrent uploads from several client processes: each stored or cleanly refused."""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import httpx
import numpy as np
import pytest

from tests.deploy.live_server import (
    POSTGRES_SKIP,
    LiveServer,
    checkout_command,
    postgres_schema,
    server_env,
)
from tests.robustness.upload_client import arrays

pytestmark = pytest.mark.slow

PROCESSES = 5
PER_PROCESS = 100
CONCURRENCY = 20  # per process: up to 100 uploads in flight at once
CLIENT = Path(__file__).with_name("upload_client.py")


@pytest.fixture(params=["sqlite", "postgresql"])
def database(request, tmp_path):
    """Settings of the database under test: the SQLite file (default) or a PostgreSQL schema."""
    if request.param == "sqlite":
        yield {}
        return
    if POSTGRES_SKIP:
        pytest.skip(POSTGRES_SKIP)
    with postgres_schema() as (url, _schema):
        yield {"database_url": url}


def test_concurrent_uploads_are_all_stored_or_cleanly_refused(database, tmp_path):
    env = server_env(tmp_path / "data", checkout=True, load_demo="false", **database)
    server = LiveServer(checkout_command(), env, tmp_path, extra=["--workers", "2"])
    with server:
        start_at = time.time() + 3.0  # every client connects, then all fire together
        clients = [
            subprocess.Popen(
                [
                    sys.executable,
                    str(CLIENT),
                    server.url,
                    f"p{p}",
                    str(PER_PROCESS),
                    str(CONCURRENCY),
                    repr(start_at),
                ],
                stdout=subprocess.PIPE,
                text=True,
            )  # fmt: skip
            for p in range(PROCESSES)
        ]
        outputs = [c.communicate(timeout=300)[0] for c in clients]
        elapsed = time.time() - start_at
        assert all(c.returncode == 0 for c in clients), "an upload client crashed"
        results = [r for out in outputs for r in json.loads(out)["results"]]
        with httpx.Client(base_url=server.url, timeout=60.0) as client:
            stored = {d["id"]: d["name"] for d in client.get("/api/datasets").json()["datasets"]}
            acknowledged = {key: name for name, status, key, _ in results if status == 201}
            for id_, name in acknowledged.items():
                full = client.get(f"/api/datasets/{id_}").json()
                freq_hz, real, imag = arrays(name)
                np.testing.assert_array_equal(full["frequency_hz"], freq_hz)
                np.testing.assert_array_equal(full["real"], real)
                np.testing.assert_array_equal(full["imag"], imag)

    server_errors = [r for r in results if r[1] >= 500]
    no_answer = [r for r in results if r[1] == 0]
    refused = [r for r in results if 400 <= r[1] < 500]
    ms = np.array([r[3] for r in results])
    print(
        f"\nconcurrent uploads ({'PostgreSQL' if database else 'SQLite'}): "
        f"processes={PROCESSES} requests={len(results)} "
        f"acknowledged={len(acknowledged)} refused(4xx)={len(refused)} "
        f"failures(5xx or no answer)={len(server_errors) + len(no_answer)} "
        f"stored={len(stored)} data lost={len(set(acknowledged) - set(stored))} "
        f"throughput={len(results) / elapsed:.0f}/s p50={np.median(ms):.0f} ms "
        f"p99={np.percentile(ms, 99):.0f} ms"
    )
    assert len(results) == PROCESSES * PER_PROCESS
    assert not server_errors, f"5xx answers: {server_errors[:5]}"
    assert not no_answer, f"requests without an answer: {no_answer[:5]}"
    assert all(r[2] for r in refused), f"refusal without a detail: {refused[:5]}"
    assert stored == acknowledged, "database holds other datasets than those acknowledged"
    assert "Traceback" not in server.log.read_text(errors="replace"), server.log_tail()
