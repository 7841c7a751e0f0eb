"""REST API under load: a burst of POST /api/predict against a live server, latency and errors."""

from __future__ import annotations

import argparse
import asyncio
import json
import os
import shutil
import socket
import subprocess
import sys
import tempfile
import time

import numpy as np

__all__ = ["add_arguments", "burst", "run", "wrk_burst"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``glovelab bench api``."""
    parser.add_argument("--requests", type=int, default=2000, help="POST /api/predict requests")
    parser.add_argument("--concurrency", type=int, default=20, help="requests in flight")
    parser.add_argument("--workers", type=int, default=2, help="server worker processes")
    parser.add_argument("--points", type=int, default=150, help="frequencies per prediction")
    parser.add_argument("--port", type=int, default=0, help="server port (default: a free one)")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


async def _burst(url: str, n: int, concurrency: int, body: dict | None, method: str):
    import httpx

    latencies, server_ms, errors = [], [], []
    limits = httpx.Limits(max_connections=concurrency, max_keepalive_connections=concurrency)
    async with httpx.AsyncClient(limits=limits, timeout=30.0) as client:
        queue = iter(range(n))

        async def worker():
            for _ in queue:
                t = time.perf_counter()
                try:
                    if method == "POST":
                        r = await client.post(url, json=body)
                    else:
                        r = await client.get(url)
                except httpx.HTTPError as exc:
                    errors.append(repr(exc))
                    continue
                latencies.append(time.perf_counter() - t)
                if r.status_code != 200:
                    errors.append(f"HTTP {r.status_code}")
                timing = r.headers.get("server-timing", "")
                if "dur=" in timing:
                    server_ms.append(float(timing.split("dur=")[1]))

        t0 = time.perf_counter()
        await asyncio.gather(*(worker() for _ in range(concurrency)))
        wall = time.perf_counter() - t0
    return np.array(latencies) * 1e3, np.array(server_ms), errors, wall


def burst(url: str, n: int, concurrency: int, body: dict | None = None, method: str = "POST"):
    """Fire `n` requests with `concurrency` in flight; return latencies [ms], server [ms], errors,
    wall time [s]."""
    return asyncio.run(_burst(url, n, concurrency, body, method))


_WRK_SCRIPT = """
wrk.method = "POST"
wrk.body = [[%(body)s]]
wrk.headers["Content-Type"] = "application/json"
done = function(summary, latency, requests)
  local e = summary.errors
  io.write(string.format("WRK %%d %%d %%f %%f %%d\\n", summary.requests, summary.duration,
    latency:percentile(50), latency:percentile(99),
    e.connect + e.read + e.write + e.timeout + e.status))
end
"""


def wrk_burst(url: str, n: int, concurrency: int, body: dict) -> dict | None:
    """Fire POST requests for about ``n / 500`` s (at least 2 s) with wrk, if installed.

    wrk is a C load generator; its run is bounded by time, so the count it reports varies.

    Returns ``{"n", "p50_ms", "p99_ms", "rate", "errors"}``, or None when ``wrk`` is not on PATH.
    The Python client above spends more CPU per request than the server; on a 2-core machine
    it competes with the server for the cores, so its tail measures itself as much as GloveLab.
    """
    exe = shutil.which("wrk")
    if exe is None:
        return None
    seconds = max(2, round(n / 500))
    with tempfile.NamedTemporaryFile("w", suffix=".lua", delete=False) as fh:
        fh.write(_WRK_SCRIPT % {"body": json.dumps(body)})
        script = fh.name
    try:
        t0 = time.perf_counter()
        out = subprocess.run(
            [exe, "-t1", f"-c{concurrency}", f"-d{seconds}s", "-s", script, url],
            capture_output=True,
            text=True,
            timeout=120,
            check=True,
        ).stdout
        wall = time.perf_counter() - t0
    finally:
        os.unlink(script)
    line = next(x for x in out.splitlines() if x.startswith("WRK "))
    requests, _, p50_us, p99_us, errors = line.split()[1:]
    return {
        "n": int(requests),
        "p50_ms": float(p50_us) / 1e3,
        "p99_ms": float(p99_us) / 1e3,
        "rate": int(requests) / wall,
        "errors": int(errors),
    }


def _report(label: str, lat, server, errors, wall) -> None:
    print(
        f"{label:<32} n={lat.size:5d}  p50 {np.percentile(lat, 50):6.2f} ms  "
        f"p99 {np.percentile(lat, 99):6.2f} ms  {lat.size / wall:7.0f} req/s  "
        f"server median {np.median(server):5.2f} ms  errors {len(errors)}"
    )


def _wait_healthy(url: str, proc: subprocess.Popen, timeout_s: float = 60.0) -> None:
    import httpx

    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise OSError(f"the server exited with status {proc.returncode} before answering")
        try:
            if httpx.get(url, timeout=1.0).status_code == 200:
                return
        except httpx.HTTPError:
            pass
        time.sleep(0.2)
    raise OSError(f"the server did not answer {url} within {timeout_s:g} s")


def run(args: argparse.Namespace) -> int:
    """Start the server, time a baseline burst and the predict burst, print the figures."""
    from app.physics import paper_model, predict

    if not 0 <= args.port < 65536:
        raise ValueError(f"--port {args.port} is not a TCP port")
    for name in ("requests", "concurrency", "workers", "points"):
        if getattr(args, name) < 1:
            raise ValueError(f"--{name} must be at least 1")
    body = {"grid": {"f_min_hz": 2, "f_max_hz": 300, "n": args.points}}
    model, f = paper_model(), np.linspace(2, 300, args.points)
    core = []
    for _ in range(50):
        t = time.perf_counter()
        predict(model, f)
        core.append(time.perf_counter() - t)
    port = args.port or _free_port()
    base = f"http://127.0.0.1:{port}"
    with tempfile.TemporaryDirectory(prefix="glovelab-bench-") as data_dir:
        env = {**os.environ, "GLOVELAB_DATA_DIR": data_dir, "GLOVELAB_LOAD_DEMO": "false",
               "GLOVELAB_LOG_LEVEL": "warning"}  # fmt: skip
        env.pop("GLOVELAB_API_TOKEN", None)
        env.pop("GLOVELAB_DATABASE_URL", None)
        cmd = [sys.executable, "-m", "app.cli", "serve", "--port", str(port),
               "--workers", str(args.workers)]  # fmt: skip
        proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL)
        try:
            _wait_healthy(f"{base}/api/health", proc)
            burst(f"{base}/api/predict", 4 * args.concurrency, args.concurrency, body)  # warm-up
            print(
                f"server: 127.0.0.1:{port}, {args.workers} worker(s); client: 1 process, "
                f"concurrency {args.concurrency}; {os.cpu_count()} CPU(s), load average "
                f"{os.getloadavg()[0]:.1f}"
            )
            print(f"{'core predict() in-process':<32} median {np.median(core) * 1e3:.2f} ms "
                  f"({args.points} frequencies, baseline)")  # fmt: skip
            seq = burst(f"{base}/api/predict", max(args.requests // 10, 20), 1, body)
            _report("POST /api/predict, 1 at a time", *seq)
            n_base = max(args.requests // 4, 1)
            _report("GET /api/health (baseline)", *burst(f"{base}/api/health", n_base,
                    args.concurrency, method="GET"))  # fmt: skip
            lat, server, errors, wall = burst(
                f"{base}/api/predict", args.requests, args.concurrency, body
            )
            _report("POST /api/predict", lat, server, errors, wall)
            if errors:
                print(f"first errors: {errors[:3]}")
            server_alone = float(np.median(seq[1]))
            p99, n_errors, client = float(np.percentile(lat, 99)), len(errors), "httpx"
            lean = wrk_burst(f"{base}/api/predict", args.requests, args.concurrency, body)
            if lean is None:
                print("POST /api/predict (wrk)          skipped: wrk is not installed")
            else:
                label = "POST /api/predict (wrk)"
                print(f"{label:<32} n={lean['n']:5d}  p50 {lean['p50_ms']:6.2f} ms  "
                      f"p99 {lean['p99_ms']:6.2f} ms  {lean['rate']:7.0f} req/s  "
                      f"errors {lean['errors']}")  # fmt: skip
                p99, n_errors, client = lean["p99_ms"], n_errors + lean["errors"], "wrk"
            ok = not n_errors and p99 < 50.0 and server_alone <= 5.0
            print(f"targets (0 errors, p99 < 50 ms under the burst [{client}], server time <= 5 ms "
                  f"one at a time): {'met' if ok else 'NOT met'}")  # fmt: skip
        finally:
            proc.terminate()
            try:
                proc.wait(timeout=30)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
    return 0
