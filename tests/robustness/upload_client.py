"""Upload deterministic spectra to a GloveLab server; a script run as several client processes.

``python upload_client.py URL TAG COUNT CONCURRENCY START_AT`` sends COUNT uploads (alternately
multipart CSV and JSON arrays) named ``<TAG>-<i>``, at most CONCURRENCY at once, starting at the
Unix time START_AT, and prints one JSON object: ``{"results": [[name, status, id, ms], ...]}``
(status 0 = no HTTP answer). `payload` regenerates the arrays of any name for verification.
"""

from __future__ import annotations

import asyncio
import json
import sys
import time
import zlib

import httpx
import numpy as np

__all__ = ["arrays", "payload", "upload"]


def arrays(name: str, n: int | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return the frequency [Hz], real and imaginary arrays uploaded under `name`."""
    rng = np.random.default_rng(zlib.crc32(name.encode()))
    n = n or int(rng.integers(20, 400))
    freq_hz = np.cumsum(rng.uniform(0.25, 5.0, n)) + 1.0
    return freq_hz, rng.normal(0.0, 2.0, n), rng.normal(0.0, 2.0, n)


def payload(name: str, n: int | None = None) -> dict:
    """Return the httpx keyword arguments of the upload `name` (multipart or JSON by its CRC)."""
    freq_hz, real, imag = arrays(name, n)
    if zlib.crc32(name.encode()) % 2:
        columns = (freq_hz.tolist(), real.tolist(), imag.tolist())
        rows = "\n".join(f"{f!r},{r!r},{i!r}" for f, r, i in zip(*columns, strict=True))
        csv = f"frequency_hz,real,imag\n{rows}\n".encode()
        return {
            "files": {"file": (f"{name}.csv", csv, "text/csv")},
            "data": {"quantity": "apparent_mass", "name": name},
        }
    body = {"quantity": "apparent_mass", "name": name, "frequency_hz": freq_hz.tolist()}
    return {"json": body | {"real": real.tolist(), "imag": imag.tolist()}}


async def upload(client: httpx.AsyncClient, name: str, gate: asyncio.Semaphore) -> list:
    """POST one dataset; return ``[name, status, id or detail, milliseconds]``."""
    async with gate:
        start = time.perf_counter()
        try:
            response = await client.post("/api/datasets", **payload(name))
        except httpx.TransportError as exc:
            return [name, 0, type(exc).__name__, (time.perf_counter() - start) * 1e3]
        ms = (time.perf_counter() - start) * 1e3
        body = response.json() if response.headers.get("content-type") == "application/json" else {}
        key = body.get("id") if response.status_code == 201 else str(body.get("detail", ""))[:200]
        return [name, response.status_code, key, ms]


async def _main(url: str, tag: str, count: int, concurrency: int, start_at: float) -> list:
    gate = asyncio.Semaphore(concurrency)
    limits = httpx.Limits(max_connections=concurrency)
    async with httpx.AsyncClient(base_url=url, timeout=120.0, limits=limits) as client:
        await asyncio.sleep(max(0.0, start_at - time.time()))
        return await asyncio.gather(*(upload(client, f"{tag}-{i}", gate) for i in range(count)))


if __name__ == "__main__":
    url, tag, count, concurrency, start_at = sys.argv[1:6]
    results = asyncio.run(_main(url, tag, int(count), int(concurrency), float(start_at)))
    print(json.dumps({"results": results}))
