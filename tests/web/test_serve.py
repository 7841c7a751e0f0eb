"""``glovelab serve`` as a real process: JSON request logs, graceful shutdown, restart."""

import http.client
import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import httpx
import pytest

from app.store import Store

pytestmark = pytest.mark.slow
ROOT = Path(__file__).resolve().parents[2]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def start(tmp_path, **env):
    port = free_port()
    environ = {k: v for k, v in os.environ.items() if not k.startswith("GLOVELAB_")}
    environ.update(GLOVELAB_DATA_DIR=str(tmp_path), PYTHONPATH=str(ROOT), **env)
    proc = subprocess.Popen(
        [sys.executable, "-m", "app.cli", "serve", "--port", str(port)],
        cwd=tmp_path,
        env=environ,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    base = f"http://127.0.0.1:{port}"
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        assert proc.poll() is None, proc.stderr.read()
        try:
            if httpx.get(f"{base}/api/health", timeout=1).status_code == 200:
                return proc, base
        except httpx.HTTPError:
            time.sleep(0.2)
    proc.kill()
    raise AssertionError("server did not start")


def stop(proc) -> tuple[str, str]:
    proc.send_signal(signal.SIGTERM)
    try:
        out, err = proc.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, err = proc.communicate()
    return out, err


def test_logs_shutdown_and_restart(tmp_path):
    proc, base = start(tmp_path, GLOVELAB_SHUTDOWN_GRACE_S="0")
    try:
        demo = httpx.get(f"{base}/api/datasets").json()["datasets"]  # seeded on first start
        assert sorted(d["quantity"] for d in demo) == [
            "apparent_mass", "dynamic_stiffness", "transmissibility"]  # fmt: skip
        ids = {d["quantity"]: d["id"] for d in demo}
        job_id = httpx.post(f"{base}/api/diagnose", json={"datasets": ids}).json()["job_id"]
        deadline = time.monotonic() + 60
        while httpx.get(f"{base}/api/jobs/{job_id}").json()["status"] == "queued":
            assert time.monotonic() < deadline
            time.sleep(0.05)
    finally:
        out, err = stop(proc)
    assert proc.returncode in (0, -signal.SIGTERM), err  # uvicorn re-raises SIGTERM when done
    assert "Application shutdown complete" in err
    lines = [json.loads(x) for x in out.splitlines() if x.startswith("{")]
    assert {"method": "GET", "path": "/api/datasets", "status": 200} in [
        {k: x[k] for k in ("method", "path", "status")} for x in lines
    ]
    assert all(isinstance(x["duration_ms"], float) for x in lines)
    store = Store(f"sqlite:///{tmp_path / 'glovelab.db'}")
    job = store.get_job(job_id)
    store.close()
    # shut down while running: it either finished inside the grace period or is marked failed
    assert job.status in ("done", "failed")
    if job.status == "failed":
        assert "shut down" in job.error
    proc, base = start(tmp_path)
    try:
        again = httpx.get(f"{base}/api/datasets").json()["datasets"]
        assert [d["id"] for d in again] == [d["id"] for d in demo]  # kept, not seeded twice
        assert httpx.get(f"{base}/api/jobs/{job_id}").json()["status"] in ("done", "failed")
    finally:
        stop(proc)


def glovelab(*args, **env) -> subprocess.CompletedProcess:
    environ = {k: v for k, v in os.environ.items() if not k.startswith("GLOVELAB_")}
    environ.update(PYTHONPATH=str(ROOT), **env)
    cmd = [sys.executable, "-m", "app.cli", *args]
    return subprocess.run(cmd, env=environ, capture_output=True, text=True, timeout=120)


def test_serve_refuses_bad_options(tmp_path):
    done = glovelab("serve", "--workers", "0", GLOVELAB_DATA_DIR=str(tmp_path))
    assert done.returncode == 2 and "--workers 0 must be at least 1" in done.stderr
    assert glovelab("serve", "--port", "70000", GLOVELAB_DATA_DIR=str(tmp_path)).returncode == 2


def test_serve_names_an_unreachable_database():
    url = "postgresql+psycopg://lab:hunter2@127.0.0.1:1/glovelab"
    done = glovelab("serve", GLOVELAB_DATABASE_URL=url)
    assert done.returncode == 2
    assert "glovelab serve: error: database postgresql+psycopg://lab:***@127.0.0.1:1" in done.stderr
    assert "hunter2" not in done.stderr and "Traceback" not in done.stderr


def test_bench_api_runs_a_small_burst():
    done = glovelab("bench", "api", "--requests", "60", "--concurrency", "4", "--workers", "1")
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    burst = [x for x in lines if x.startswith("POST /api/predict ") and "(wrk)" not in x]
    assert len(burst) == 1 and "n=   60" in burst[0] and burst[0].endswith("errors 0")
    lean = [x for x in lines if x.startswith("POST /api/predict (wrk)")]
    assert len(lean) == 1  # measured with wrk, or says it is not installed
    assert lean[0].endswith("errors 0") or "wrk is not installed" in lean[0]


def _idle_then_request(base: str, idle_s: float) -> int | None:
    """Send two requests on one connection, `idle_s` apart; the second's status, or None."""
    conn = http.client.HTTPConnection(base.removeprefix("http://"), timeout=10)
    try:
        conn.request("GET", "/api/health")
        assert conn.getresponse().read() and conn.sock is not None  # kept open
        time.sleep(idle_s)
        try:
            conn.request("GET", "/api/health")
            return conn.getresponse().status
        except (http.client.RemoteDisconnected, ConnectionError):
            return None
    finally:
        conn.close()


def test_idle_connections_outlive_a_clients_own_idle_limit(tmp_path):
    # A server that closes an idle connection when the client's pool does (httpx: 5 s) races
    # the client's next request on it: that request is reset (a CI burst of polling jobs saw
    # it). The default keeps connections open well past that; the setting still closes them.
    proc, base = start(tmp_path, GLOVELAB_LOAD_DEMO="false")
    try:
        assert _idle_then_request(base, 6.0) == 200
    finally:
        stop(proc)
    proc, base = start(tmp_path, GLOVELAB_LOAD_DEMO="false", GLOVELAB_KEEP_ALIVE_S="1")
    try:
        assert _idle_then_request(base, 0.2) == 200
        assert _idle_then_request(base, 2.5) is None
    finally:
        stop(proc)
