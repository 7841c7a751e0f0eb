"""``glovelab serve``: start the web application and REST API.

Start GloveLab. Configuration comes from GLOVELAB_* environment variables (GLOVELAB_DATABASE_URL,
GLOVELAB_API_TOKEN, ...); the options below override them.
"""

from __future__ import annotations

import argparse
import os
import socket

from ._common import add_command

__all__ = ["ALLOWED_HOSTS_ENV", "logging_config", "register", "run"]

ALLOWED_HOSTS_ENV = "GLOVELAB_ALLOWED_HOSTS"


def logging_config(level: str) -> dict:
    """Return the logging configuration: JSON request lines, plain service messages."""
    level = level.upper()
    return {
        "version": 1,
        "disable_existing_loggers": False,
        "formatters": {
            "line": {"format": "%(message)s"},
            "plain": {"format": "%(asctime)s %(levelname)s %(name)s: %(message)s"},
        },
        "handlers": {
            "access": {
                "class": "logging.StreamHandler",
                "formatter": "line",
                "stream": "ext://sys.stdout",
            },
            "default": {
                "class": "logging.StreamHandler",
                "formatter": "plain",
                "stream": "ext://sys.stderr",
            },
        },  # fmt: skip
        "loggers": {
            "glovelab.access": {"handlers": ["access"], "level": level, "propagate": False},
            "glovelab": {"handlers": ["default"], "level": level, "propagate": False},
            "uvicorn": {"handlers": ["default"], "level": level, "propagate": False},
            "uvicorn.access": {"handlers": [], "level": "WARNING", "propagate": False},
        },
    }


def _bound_names(host: str) -> list[str]:
    """Return the Host names clients of `host` use: itself, or this machine's for a wildcard."""
    if host not in ("0.0.0.0", "::", ""):
        return [f"[{host}]" if ":" in host else host]
    names = [socket.gethostname(), socket.getfqdn()]
    try:
        names += socket.gethostbyname_ex(socket.gethostname())[2]
    except OSError:
        pass  # no resolvable name: the configured hosts only
    return [n.lower() for n in names if n]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``serve`` sub-command."""
    parser = add_command(sub, __doc__, run)
    parser.add_argument(
        "--host",
        default="127.0.0.1",
        help="address to bind (default 127.0.0.1); added to GLOVELAB_ALLOWED_HOSTS (0.0.0.0: "
        "this machine's names and addresses)",
    )
    parser.add_argument("--port", type=int, default=8000, help="port to bind (default 8000)")
    parser.add_argument(
        "--workers", type=int, default=None, help="worker processes (default GLOVELAB_WORKERS, 1)"
    )
    parser.add_argument("--log-level", default=None, help="default GLOVELAB_LOG_LEVEL, info")


def run(args: argparse.Namespace) -> int:
    """Migrate and recover the database once, then start uvicorn's workers."""
    import logging.config

    import uvicorn
    from pydantic import ValidationError
    from sqlalchemy import make_url
    from sqlalchemy.exc import SQLAlchemyError

    from app.config import PREPARED_ENV, get_settings
    from app.services import prepare
    from app.store import Store

    try:
        settings = get_settings()
    except ValidationError as exc:
        reasons = "; ".join(e["msg"].removeprefix("Value error, ") for e in exc.errors())
        raise ValueError(f"refusing to start: {reasons}") from None
    workers = settings.workers if args.workers is None else args.workers
    if workers < 1:
        raise ValueError(f"--workers {workers} must be at least 1")
    if not 0 < args.port < 65536:
        raise ValueError(f"--port {args.port} is not a TCP port")
    log_config = logging_config(args.log_level or settings.log_level)
    logging.config.dictConfig(log_config)
    url = settings.resolved_database_url()
    store = Store(url)
    try:
        prepare(store, settings.load_demo)
    except (RuntimeError, SQLAlchemyError) as exc:
        shown = make_url(url).render_as_string(hide_password=True)
        raise OSError(f"database {shown}: {exc.__class__.__name__}: {exc}") from None
    finally:
        store.close()
    os.environ[PREPARED_ENV] = "1"
    os.environ[ALLOWED_HOSTS_ENV] = ",".join(
        dict.fromkeys([*settings.host_patterns(), *_bound_names(args.host)])
    )
    get_settings.cache_clear()  # one worker runs in this process: it reads the list above
    uvicorn.run(
        "app.web.main:create_app",
        factory=True,
        host=args.host,
        port=args.port,
        workers=workers,
        log_config=log_config,
        access_log=False,
        timeout_keep_alive=settings.keep_alive_s,
        timeout_graceful_shutdown=int(settings.shutdown_grace_s) + 10,
    )
    return 0
