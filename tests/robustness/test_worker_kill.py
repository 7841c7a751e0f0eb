"""Two workers, one SIGKILLed while it runs diagnoses: its jobs fail within the lease, none hang."""

from __future__ import annotations

import os
import signal
import sqlite3
import time
from contextlib import closing

import httpx
import pytest

from tests.deploy.live_server import LiveServer, checkout_command, server_env

pytestmark = pytest.mark.slow

LEASE_S = 3.0
JOBS = 8


def _job(url: str, job_id: str) -> dict:
    """GET a job on a new connection, once more if it was reset.

    A kept-alive connection may belong to the killed worker (the kernel hands each connection
    to one worker), so the reset of a request in flight is the kill itself, not the server.
    """
    for attempt in range(2):
        try:
            return httpx.get(f"{url}/api/jobs/{job_id}", timeout=60.0).json()
        except httpx.TransportError:
            if attempt:
                raise
    raise AssertionError("unreachable")


def _owners(db) -> dict[str, tuple[str, str | None]]:
    with closing(sqlite3.connect(db, timeout=5)) as conn:
        rows = conn.execute("SELECT id, status, owner FROM jobs").fetchall()
    return {job_id: (status, owner) for job_id, status, owner in rows}


def test_a_killed_workers_jobs_end_within_the_lease(tmp_path):
    env = server_env(tmp_path, checkout=True, workers=2, job_workers=1, job_lease_s=LEASE_S,
                     max_pending_jobs=JOBS)  # fmt: skip
    db = tmp_path / "glovelab.db"
    with LiveServer(checkout_command(), env, tmp_path) as server:
        with httpx.Client(base_url=server.url, timeout=60.0) as client:
            demo = client.post("/api/datasets/demo").json()["datasets"]
            body = {"datasets": {q: d["id"] for q, d in demo.items()}}
            ids = []
            # new connections until both workers hold jobs: the kernel hands each accepted
            # connection to one of the workers sharing the socket, with no promise of turns
            # (a worker idle in accept can take several in a row), so a fixed count of posts
            # may all land on one; a worker holding its `JOBS` pending answers 429
            for _ in range(6 * JOBS):
                with httpx.Client(base_url=server.url, timeout=60.0) as fresh:
                    r = fresh.post("/api/diagnose", json=body)
                assert r.status_code in (202, 429), r.text
                if r.status_code == 202:
                    ids.append(r.json()["job_id"])
                owners = {o.split(":")[1] for _, o in _owners(db).values()}
                if len(ids) >= JOBS and len(owners) == 2:
                    break
                time.sleep(0.05)
            deadline = time.monotonic() + 120
            while time.monotonic() < deadline:
                running = [o for s, o in _owners(db).values() if s == "running"]
                if running:
                    break
                time.sleep(0.1)
            victim = int(running[0].split(":")[1])
            owners = {o.split(":")[1] for _, o in _owners(db).values()}
            assert len(owners) == 2, owners  # both workers hold jobs
            os.kill(victim, signal.SIGKILL)
            killed_at = time.monotonic()
            theirs = [j for j, (_, o) in _owners(db).items() if int(o.split(":")[1]) == victim]
            ended: dict[str, float] = {}
            deadline = time.monotonic() + 600
            while len(ended) < len(ids) and time.monotonic() < deadline:
                for job_id in ids:
                    if job_id not in ended:
                        job = _job(server.url, job_id)
                        if job["status"] in ("done", "failed"):
                            ended[job_id] = time.monotonic() - killed_at
                time.sleep(0.2)
            jobs = {j: _job(server.url, j) for j in ids}
    assert len(ended) == len(ids), {j: jobs[j]["status"] for j in ids}
    for job_id in theirs:
        job = jobs[job_id]
        assert job["status"] in ("failed", "done"), job
        if job["status"] == "failed":
            assert "lease expired" in job["error"], job["error"]
            assert ended[job_id] < LEASE_S * (1 + 1 / 3) + 3.0, ended[job_id]
    others = [j for j in ids if j not in theirs]
    assert others and all(jobs[j]["status"] == "done" for j in others), [
        (jobs[j]["status"], jobs[j]["error"]) for j in others
    ]
    print(f"killed worker {victim}: {len(theirs)} of its jobs failed within "
          f"{max(ended[j] for j in theirs):.1f} s (lease {LEASE_S} s); "
          f"the other worker finished {len(others)} jobs")  # fmt: skip
