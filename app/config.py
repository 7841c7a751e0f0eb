"""GloveLab configuration: one pydantic-settings class read from ``GLOVELAB_*`` variables."""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

from pydantic import Field, model_validator
from pydantic_settings import BaseSettings, SettingsConfigDict

from app.store import sqlite_url

__all__ = ["PREPARED_ENV", "Settings", "get_settings"]

#: Set by ``glovelab serve`` once it has prepared the database for its worker processes.
PREPARED_ENV = "GLOVELAB_PREPARED"


class Settings(BaseSettings):
    """GloveLab server settings; each field is read from ``GLOVELAB_<NAME>``."""

    model_config = SettingsConfigDict(env_prefix="GLOVELAB_", extra="ignore")

    data_dir: Path = Field(Path("./var"), description="folder of the SQLite database")
    database_url: str | None = Field(
        None,
        description="SQLAlchemy URL (default: SQLite file glovelab.db in data_dir); "
        "PostgreSQL: postgresql+psycopg://user:password@host:5432/glovelab",
    )
    api_token: str | None = Field(
        None, description="when set, every write needs 'Authorization: Bearer <token>'"
    )
    protect_reads: bool = Field(False, description="require the token for reads too")
    allowed_hosts: str = Field(
        "localhost,127.0.0.1,[::1]",
        description="comma-separated Host names the server answers ('*.lab.example' matches "
        "subdomains, '*' any); glovelab serve adds the address it binds",
    )
    max_upload_bytes: int = Field(20 * 1024 * 1024, gt=0, description="upload size limit [B]")
    max_points: int = Field(100_000, gt=1, description="longest array accepted")
    workers: int = Field(1, ge=1, description="uvicorn worker processes (glovelab serve)")
    job_workers: int = Field(2, ge=1, description="jobs run at once per worker")
    max_pending_jobs: int = Field(
        16, ge=1, description="jobs running or queued per worker; more answer 429"
    )
    max_sync_calibrations: int = Field(
        2,
        ge=1,
        description="synchronous calibrations at once per worker; more answer 503 with "
        "Retry-After (long fits: POST /api/calibrate/{hand,glove}/jobs)",
    )
    job_lease_s: float = Field(
        30.0,
        ge=1,
        description="a job's lease [s]: a worker's heartbeat renews it every third of it; the "
        "jobs of a worker that died fail when it expires",
    )
    shutdown_grace_s: float = Field(
        30.0, ge=0, description="on shutdown, wait this long for running jobs [s]"
    )
    keep_alive_s: int = Field(
        75,
        ge=1,
        description="an idle HTTP connection stays open this long [s]; longer than a client's "
        "own idle limit (httpx 5 s, a proxy's 60 s), so a reused connection is never closed "
        "under a request",
    )
    log_level: str = Field("info", description="logging level (debug, info, warning, error)")
    load_demo: bool = Field(True, description="seed the bundled demo datasets on first start")

    @model_validator(mode="after")
    def _fail_closed(self) -> Settings:
        """Refuse a token configuration that would silently leave the server open."""
        if self.api_token is not None and not self.api_token.strip():
            raise ValueError(
                "GLOVELAB_API_TOKEN is set but empty: set a secret token, or unset the variable "
                "to run without one"
            )
        if self.protect_reads and not self.api_token:
            raise ValueError(
                "GLOVELAB_PROTECT_READS is on but GLOVELAB_API_TOKEN is not set: reads cannot be "
                "protected without a token"
            )
        return self

    def host_patterns(self) -> list[str]:
        """Return `allowed_hosts` as a list of lower-case patterns."""
        return [h.strip().lower() for h in self.allowed_hosts.split(",") if h.strip()]

    def resolved_database_url(self) -> str:
        """Return `database_url`, or the SQLite file in `data_dir`."""
        return self.database_url or sqlite_url(self.data_dir.resolve() / "glovelab.db")


@lru_cache
def get_settings() -> Settings:
    """Return the settings read from the environment (cached; tests override it)."""
    return Settings()
