"""Run a real ``glovelab serve`` subprocess on a loopback port for the deployment tests."""

from __future__ import annotations

import os
import random
import signal
import socket
import subprocess
import sys
import time
import uuid
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import httpx

__all__ = [
    "PORTS",
    "POSTGRES_SKIP",
    "REPO",
    "LiveServer",
    "checkout_command",
    "free_port",
    "postgres_schema",
    "server_env",
]

REPO = Path(__file__).resolve().parents[2]
#: Loopback ports these tests may bind (the deployment area's range).
PORTS = range(18300, 18400)
#: Why the PostgreSQL tests skip, or None when ``GLOVELAB_TEST_POSTGRES_URL`` is set.
POSTGRES_SKIP = (
    None
    if os.environ.get("GLOVELAB_TEST_POSTGRES_URL")
    else "GLOVELAB_TEST_POSTGRES_URL is not set: source .ci/postgres.sh (as root) to start a "
    "loopback PostgreSQL cluster"
)


@contextmanager
def postgres_schema() -> Iterator[tuple[str, str]]:
    """Create a fresh schema in the test database; yield (URL selecting it, schema name).

    The schema and everything in it is dropped on exit.
    """
    import sqlalchemy as sa

    base = os.environ["GLOVELAB_TEST_POSTGRES_URL"]
    schema = f"deploy_{uuid.uuid4().hex[:12]}"
    engine = sa.create_engine(base)
    with engine.begin() as conn:
        conn.execute(sa.text(f'CREATE SCHEMA "{schema}"'))
    url = sa.make_url(base).update_query_dict({"options": f"-csearch_path={schema}"})
    try:
        yield url.render_as_string(hide_password=False), schema
    finally:
        with engine.begin() as conn:
            conn.execute(sa.text(f'DROP SCHEMA "{schema}" CASCADE'))
        engine.dispose()


def free_port() -> int:
    """Return a port of `PORTS` that is free on 127.0.0.1 right now."""
    candidates = list(PORTS)
    random.shuffle(candidates)
    for port in candidates:
        with socket.socket() as sock:
            try:
                sock.bind(("127.0.0.1", port))
            except OSError:
                continue
            return port
    raise RuntimeError(f"no free port in {PORTS.start}-{PORTS.stop - 1} on 127.0.0.1")


def server_env(data_dir: Path, checkout: bool = False, **settings) -> dict[str, str]:
    """Return an environment for a server: this one less ``GLOVELAB_*`` and ``PYTHONPATH``.

    ``GLOVELAB_DATA_DIR`` is `data_dir`; ``settings`` become ``GLOVELAB_<NAME>`` variables;
    `checkout` puts this repository on ``PYTHONPATH`` (for `checkout_command`).
    """
    env = {
        k: v for k, v in os.environ.items() if not k.startswith("GLOVELAB_") and k != "PYTHONPATH"
    }
    if checkout:
        env["PYTHONPATH"] = str(REPO)
    env["GLOVELAB_DATA_DIR"] = str(data_dir)
    env.update({f"GLOVELAB_{k.upper()}": str(v) for k, v in settings.items()})
    return env


class LiveServer:
    """A ``glovelab serve`` process in its own process group, logging to a file.

    Parameters
    ----------
    command : list of str
        The command up to and including ``serve`` (e.g. ``[venv/bin/glovelab, "serve"]``);
        ``--host 127.0.0.1 --port <free port>`` and `extra` are appended, unless `bind` is false:
        then the command is run as given, with ``{port}`` replaced by the chosen port.
    env : dict
        Environment of the server (see `server_env`).
    cwd : Path
        Working directory; the log file ``server-<port>.log`` is written there.
    extra : list of str, optional
        More ``serve`` options, e.g. ``["--workers", "2"]``.
    bind : bool
        Append the ``--host``/``--port`` options (default).
    """

    def __init__(self, command, env, cwd: Path, extra=(), bind: bool = True):
        self.command, self.env, self.cwd, self.extra = list(command), env, Path(cwd), list(extra)
        self.bind = bind
        self.port = free_port()
        self.url = f"http://127.0.0.1:{self.port}"
        self.log = self.cwd / f"server-{self.port}.log"
        self.proc: subprocess.Popen | None = None

    def start(self, timeout_s: float = 90.0) -> LiveServer:
        """Start the server and wait until ``/api/health`` answers 200."""
        argv = [a.replace("{port}", str(self.port)) for a in self.command]
        if self.bind:
            argv += ["--host", "127.0.0.1", "--port", str(self.port), *self.extra]
        with self.log.open("ab") as log:
            self.proc = subprocess.Popen(
                argv,
                cwd=self.cwd,
                env=self.env,
                stdin=subprocess.DEVNULL,
                stdout=log,
                stderr=subprocess.STDOUT,
                start_new_session=True,
            )
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if self.proc.poll() is not None:
                raise RuntimeError(f"server exited with {self.proc.returncode}:\n{self.log_tail()}")
            try:
                if httpx.get(f"{self.url}/api/health", timeout=2.0).status_code == 200:
                    return self
            except httpx.TransportError:
                pass
            time.sleep(0.1)
        self.stop()
        raise RuntimeError(f"server not healthy after {timeout_s} s:\n{self.log_tail()}")

    def kill(self) -> None:
        """SIGKILL the server's whole process group (no shutdown handlers run)."""
        if self.proc is not None and self.proc.poll() is None:
            os.killpg(self.proc.pid, signal.SIGKILL)
            self.proc.wait(timeout=30)

    def stop(self, grace_s: float = 20.0) -> int | None:
        """SIGTERM the process group, SIGKILL it after `grace_s`; return the exit code."""
        if self.proc is None:
            return None
        if self.proc.poll() is None:
            os.killpg(self.proc.pid, signal.SIGTERM)
            try:
                self.proc.wait(timeout=grace_s)
            except subprocess.TimeoutExpired:
                self.kill()
        try:  # reap workers left in the group, if any
            os.killpg(self.proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        return self.proc.returncode

    def log_tail(self, n: int = 40) -> str:
        """Return the last `n` lines of the server log."""
        if not self.log.exists():
            return "(no log)"
        return "\n".join(self.log.read_text(errors="replace").splitlines()[-n:])

    def __enter__(self) -> LiveServer:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()


def checkout_command() -> list[str]:
    """Return ``glovelab serve`` of this checkout (needs ``server_env(..., checkout=True)``)."""
    return [sys.executable, "-m", "app.cli", "serve"]
