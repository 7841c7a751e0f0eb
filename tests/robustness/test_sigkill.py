"""A server SIGKILLed in the middle of uploads restarts with every acknowledged dataset intact."""

from __future__ import annotations

import random
import sqlite3
import threading
import time
from contextlib import closing

import httpx
import numpy as np
import pytest

from tests.deploy.live_server import LiveServer, checkout_command, server_env
from tests.robustness.upload_client import arrays, payload

pytestmark = pytest.mark.slow

CYCLES = 3  # kills
THREADS = 4  # uploads in flight at once


def _uploader(url: str, tag: str, stop: threading.Event, log: list) -> None:
    """Upload until `stop`; append ``(name, status, id)`` per attempt (status 0: no answer)."""
    with httpx.Client(base_url=url, timeout=30.0) as client:
        for i in range(10**6):
            if stop.is_set():
                return
            name = f"{tag}-{i}"
            try:
                response = client.post("/api/datasets", **payload(name))
            except httpx.TransportError:
                log.append((name, 0, None))
                if stop.wait(0.05):
                    return
                continue
            ok = response.status_code == 201
            log.append((name, response.status_code, response.json()["id"] if ok else None))


def test_acknowledged_uploads_survive_sigkill_and_nothing_is_half_written(tmp_path):
    data_dir = tmp_path / "data"
    env = server_env(data_dir, checkout=True, load_demo="false")
    rng = random.Random(20261213)
    log: list[tuple[str, int, str | None]] = []
    for cycle in range(CYCLES):
        server = LiveServer(checkout_command(), env, tmp_path).start()
        stop = threading.Event()
        threads = [
            threading.Thread(target=_uploader, args=(server.url, f"k{cycle}t{t}", stop, log))
            for t in range(THREADS)
        ]
        for thread in threads:
            thread.start()
        target = len([e for e in log if e[1] == 201]) + rng.randint(15, 60)
        deadline = time.monotonic() + 120
        while len([e for e in log if e[1] == 201]) < target and time.monotonic() < deadline:
            time.sleep(0.005)
        server.kill()  # SIGKILL with uploads in flight
        stop.set()
        for thread in threads:
            thread.join(timeout=60)
        assert not any(t.is_alive() for t in threads)

    acknowledged = {id_: name for name, status, id_ in log if status == 201}
    refused = [(name, status) for name, status, _ in log if status not in (0, 201)]
    in_flight = [name for name, status, _ in log if status == 0]
    attempted = {name for name, _, _ in log}
    with (
        LiveServer(checkout_command(), env, tmp_path) as server,
        httpx.Client(base_url=server.url, timeout=30.0) as client,
    ):
        stored = {d["id"]: d for d in client.get("/api/datasets").json()["datasets"]}
        lost = sorted(set(acknowledged) - set(stored))
        for id_, summary in stored.items():
            assert summary["name"] in attempted, f"stored dataset {summary['name']} never sent"
            if id_ in acknowledged:
                assert summary["name"] == acknowledged[id_]
            full = client.get(f"/api/datasets/{id_}").json()
            freq_hz, real, imag = arrays(summary["name"])
            assert full["n_points"] == len(freq_hz), f"{summary['name']} is half-written"
            np.testing.assert_array_equal(full["frequency_hz"], freq_hz)
            np.testing.assert_array_equal(full["real"], real)
            np.testing.assert_array_equal(full["imag"], imag)
    with closing(sqlite3.connect(data_dir / "glovelab.db")) as conn:
        assert conn.execute("PRAGMA integrity_check").fetchall() == [("ok",)]
    print(
        f"\nSIGKILL robustness: kills={CYCLES} requests={len(log)} "
        f"acknowledged={len(acknowledged)} in-flight/no-answer={len(in_flight)} "
        f"refused={len(refused)} stored={len(stored)} "
        f"stored-unacknowledged={len(set(stored) - set(acknowledged))} "
        f"data lost={len(lost)} half-written=0"
    )
    assert not lost, f"acknowledged datasets lost after SIGKILL: {lost}"
    assert not refused, f"valid uploads refused: {refused[:5]}"
    assert len(acknowledged) >= CYCLES * 15
