"""The database: tables, versioned migrations and transactional reads and writes."""

from __future__ import annotations

import hashlib
import io
import threading
import uuid
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from dataclasses import fields
from datetime import UTC, datetime, timedelta
from pathlib import Path
from types import SimpleNamespace
from typing import TypeVar

import numpy as np
import sqlalchemy as sa
from sqlalchemy.engine import Connection, Engine

from app.measure.conditions import MeasurementConditions
from app.physics import Spectrum

from .records import DatasetRecord, JobRecord, ProjectRecord

__all__ = ["SCHEMA_VERSION", "DatasetInUse", "Store", "data_sha256", "sqlite_url"]

_META = sa.MetaData()

_SCHEMA = sa.Table(
    "schema_version",
    _META,
    sa.Column("version", sa.Integer, primary_key=True),
    sa.Column("applied", sa.DateTime(timezone=True), nullable=False),
)


def _record_table(name: str, *columns: sa.Column) -> sa.Table:
    """Return the table of one kind of record: its id (32 hex digits) the primary key."""
    return sa.Table(name, _META, sa.Column("id", sa.String(32), primary_key=True), *columns)


_DATASETS = _record_table(
    "datasets",
    sa.Column("name", sa.String(300), nullable=False),
    sa.Column("quantity", sa.String(40), nullable=False, index=True),
    sa.Column("unit", sa.String(20), nullable=False),
    sa.Column("subject", sa.String(300)),
    sa.Column("kind", sa.String(20), nullable=False),
    sa.Column("n_points", sa.Integer, nullable=False),
    sa.Column("f_min_hz", sa.Float, nullable=False),
    sa.Column("f_max_hz", sa.Float, nullable=False),
    sa.Column("created", sa.DateTime(timezone=True), nullable=False),
    sa.Column("warnings", sa.JSON, nullable=False),
    sa.Column("demo_key", sa.String(60), unique=True),
    sa.Column("filename", sa.String(300)),
    sa.Column("original", sa.LargeBinary, nullable=False),
    sa.Column("arrays", sa.LargeBinary, nullable=False),
    # added by migration 2: conditions, notes, source quantity and unit, time convention
    sa.Column("meta", sa.JSON),
    # added by migration 4: the hash of the parsed data (`data_sha256`), to mark duplicates
    sa.Column("data_sha256", sa.String(64), index=True),
)
#: Columns of the datasets table added after version 1, by the migration that adds them.
_ADDED_COLUMNS = {"meta": 2, "data_sha256": 4}
_JOBS = _record_table(
    "jobs",
    sa.Column("kind", sa.String(40), nullable=False),
    sa.Column("status", sa.String(20), nullable=False, index=True),
    sa.Column("progress", sa.Float, nullable=False),
    sa.Column("stage", sa.String(300), nullable=False),
    sa.Column("error", sa.Text),
    sa.Column("request", sa.JSON, nullable=False),
    sa.Column("result", sa.JSON),
    sa.Column("created", sa.DateTime(timezone=True), nullable=False),
    sa.Column("updated", sa.DateTime(timezone=True), nullable=False),
    # added by migration 3: the worker running the job, and until when its heartbeat holds it
    sa.Column("owner", sa.String(100)),
    sa.Column("lease_until", sa.DateTime(timezone=True)),
)
#: Columns of the jobs table added after version 1, by the migration that adds them.
_ADDED_JOB_COLUMNS = {"owner": 3, "lease_until": 3}
_PROJECTS = _record_table(
    "projects",
    sa.Column("name", sa.String(300), nullable=False),
    sa.Column("content", sa.JSON, nullable=False),
    sa.Column("created", sa.DateTime(timezone=True), nullable=False),
    sa.Column("updated", sa.DateTime(timezone=True), nullable=False),
)


def _version_1(table: sa.Table, added: dict) -> sa.Table:
    return sa.Table(table.name, sa.MetaData(), *(c._copy() for c in table.c if c.name not in added))


def _v1(conn: Connection) -> None:
    for table in (
        _version_1(_DATASETS, _ADDED_COLUMNS),
        _version_1(_JOBS, _ADDED_JOB_COLUMNS),
        _PROJECTS,
    ):
        table.create(conn)


def _v2(conn: Connection) -> None:
    """Datasets keep their metadata: test conditions, conversions, time convention."""
    conn.execute(sa.text("ALTER TABLE datasets ADD COLUMN meta JSON"))


def _v3(conn: Connection) -> None:
    """Jobs get an owner (the worker running them) and a lease its heartbeat renews."""
    when = sa.DateTime(timezone=True).compile(dialect=conn.dialect)
    conn.execute(sa.text("ALTER TABLE jobs ADD COLUMN owner VARCHAR(100)"))
    conn.execute(sa.text(f"ALTER TABLE jobs ADD COLUMN lease_until {when}"))


def _v4(conn: Connection) -> None:
    """Datasets get the hash of their parsed data (duplicates are marked); filled for old rows."""
    conn.execute(sa.text("ALTER TABLE datasets ADD COLUMN data_sha256 VARCHAR(64)"))
    conn.execute(sa.text("CREATE INDEX ix_datasets_data_sha256 ON datasets (data_sha256)"))
    rows = conn.execute(sa.text("SELECT id, quantity, unit, name, arrays FROM datasets")).all()
    for row in rows:
        stored = SimpleNamespace(quantity=row.quantity, unit=row.unit, name=row.name, meta=None)
        digest = data_sha256(_unpack(row.arrays, stored))
        conn.execute(
            sa.text("UPDATE datasets SET data_sha256 = :h WHERE id = :id"),
            {"h": digest, "id": row.id},
        )


#: Ordered migrations; version N brings a database from N - 1 to N. Append, never edit.
_MIGRATIONS: tuple[tuple[int, Callable[[Connection], None]], ...] = (
    (1, _v1),
    (2, _v2),
    (3, _v3),
    (4, _v4),
)
SCHEMA_VERSION = _MIGRATIONS[-1][0]
_UNFINISHED = ("queued", "running")


class DatasetInUse(Exception):
    """A dataset cannot be deleted: projects refer to it.

    Attributes
    ----------
    dataset_id : str
        The dataset.
    projects : list of (str, str)
        The (id, name) of every project using it.
    """

    def __init__(self, dataset_id: str, projects: list[tuple[str, str]]):
        self.dataset_id, self.projects = dataset_id, projects
        names = ", ".join(f"{name!r} ({pid})" for pid, name in projects)
        super().__init__(f"dataset {dataset_id!r} is used by project(s) {names}")


def sqlite_url(path: str | Path) -> str:
    """Return the SQLAlchemy URL of an SQLite file."""
    return f"sqlite:///{Path(path)}"


def _now() -> datetime:
    return datetime.now(UTC)


def _utc(value: datetime) -> datetime:
    return value if value.tzinfo else value.replace(tzinfo=UTC)


def _new_id() -> str:
    return uuid.uuid4().hex


def data_sha256(spectrum: Spectrum) -> str:
    """Return the SHA-256 (hex) of a spectrum's data: quantity, unit and every array.

    The frequencies, complex values and (when present) std and coherence are hashed as
    little-endian float64 / complex128 bytes, in SI units under e^(+i omega t): two uploads get
    the same hash exactly when GloveLab stores the same numbers, whatever the file's format,
    name, comments or line endings. The same file read with another convention or source
    quantity is other data; so are magnitudes without a phase and the same numbers as complex
    values of zero phase.
    """
    digest = hashlib.sha256(f"{spectrum.quantity}\0{spectrum.unit}\0".encode())
    arrays = (
        ("freq_hz", spectrum.freq_hz, "<f8"),
        ("values", spectrum.values, "<c16"),
        ("std", spectrum.std, "<f8"),
        ("coherence", spectrum.coherence, "<f8"),
    )
    for name, values, dtype in arrays:
        if values is not None:
            digest.update(f"{name}:{np.size(values)}\0".encode())
            digest.update(np.ascontiguousarray(values, dtype=dtype).tobytes())
    if not spectrum.phase_known:  # (hashes of complex data are unchanged by the flag)
        digest.update(b"magnitude only\0")
    return digest.hexdigest()


def _pack(spectrum: Spectrum) -> bytes:
    arrays = {"freq_hz": spectrum.freq_hz, "values": spectrum.values}
    for name in ("std", "coherence"):
        if getattr(spectrum, name) is not None:
            arrays[name] = getattr(spectrum, name)
    if not spectrum.phase_known:
        arrays["phase_known"] = np.array(False)
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    return buf.getvalue()


def _stored_meta(spectrum: Spectrum) -> dict:
    """Return the JSON-ready metadata of a read spectrum (what `app.io.read_spectrum` found)."""
    meta = spectrum.meta
    conditions = meta.get("conditions")
    out = {
        "conditions": {} if conditions is None else conditions.to_dict(),
        "notes": list(meta.get("notes", ())),
    }
    for key in ("source_quantity", "source_unit", "convention"):
        if meta.get(key) is not None:
            out[key] = meta[key]
    return out


def _unpack(blob: bytes, row) -> Spectrum:
    meta = dict(row.meta or {})
    meta["conditions"] = MeasurementConditions(**meta.get("conditions", {}))
    with np.load(io.BytesIO(blob), allow_pickle=False) as z:
        return Spectrum(
            z["freq_hz"],
            z["values"],
            row.quantity,
            row.unit,
            z["std"] if "std" in z.files else None,
            z["coherence"] if "coherence" in z.files else None,
            row.name,
            meta=meta,
            phase_known=bool(z["phase_known"]) if "phase_known" in z.files else True,
        )


_R = TypeVar("_R", DatasetRecord, JobRecord, ProjectRecord)


def _record(cls: type[_R], row, **converted) -> _R:
    """Return the record `cls` of a row: its fields from the same-named columns or `converted`.

    The times are read as UTC (SQLite stores them without a zone).
    """
    columns = row._mapping
    values = {f.name: columns[f.name] for f in fields(cls) if f.name in columns}
    for name in ("created", "updated"):
        if name in values:
            values[name] = _utc(values[name])
    return cls(**{**values, **converted})


def _dataset(row, with_arrays: bool) -> DatasetRecord:
    return _record(
        DatasetRecord,
        row,
        warnings=tuple(row.warnings),
        spectrum=_unpack(row.arrays, row) if with_arrays else None,
        meta=dict(row.meta or {}),
    )


def _sqlite_pragmas(busy_timeout_s: float) -> Callable:
    def on_connect(dbapi_conn, _record) -> None:
        cur = dbapi_conn.cursor()
        cur.execute("PRAGMA journal_mode=WAL")
        cur.execute("PRAGMA foreign_keys=ON")
        cur.execute(f"PRAGMA busy_timeout={int(busy_timeout_s * 1000)}")
        cur.execute("PRAGMA synchronous=NORMAL")
        cur.close()

    return on_connect


_DATASET_SUMMARY = [c for c in _DATASETS.c if c.name not in ("original", "arrays")]


class Store:
    """Transactional access to the GloveLab database.

    Every write runs in one transaction: it is stored whole or not at all.

    Parameters
    ----------
    url : str
        SQLAlchemy URL: ``sqlite:///path/glovelab.db`` (WAL mode, foreign keys on) or
        ``postgresql+psycopg://user:pass@host/db``.
    busy_timeout_s : float
        How long an SQLite statement waits for another process's lock before it raises
        ``OperationalError: database is locked`` [s] (short: the server answers 503, not late).
    """

    def __init__(self, url: str, busy_timeout_s: float = 2.0):
        self.url = url
        self._busy_ms = int(busy_timeout_s * 1000)
        backend = sa.make_url(url).get_backend_name()
        if backend == "sqlite":
            database = sa.make_url(url).database
            if database and database != ":memory:":
                Path(database).parent.mkdir(parents=True, exist_ok=True)
            self.engine: Engine = sa.create_engine(url, connect_args={"timeout": busy_timeout_s})
            sa.event.listen(self.engine, "connect", _sqlite_pragmas(busy_timeout_s))
            self._write_lock: threading.Lock | None = threading.Lock()
        else:
            self.engine = sa.create_engine(url, pool_pre_ping=True)
            self._write_lock = None

    @contextmanager
    def _begin(self) -> Iterator[Connection]:
        """One write transaction.

        On SQLite, the writes of this process queue on a lock first, so that only one of its
        threads at a time waits in SQLite's busy handler. That handler polls and is not fair: a
        burst of uploads in one worker let some writes starve past the busy timeout while others
        came and went. The queue is bounded by the busy timeout too, so a database locked by
        another process still answers (503) within about twice the timeout.
        """
        lock = self._write_lock
        if lock is not None and not lock.acquire(timeout=self._busy_ms / 1000):
            raise sa.exc.OperationalError(
                "BEGIN", None, Exception("database is locked (writes of this process queued)")
            )
        try:
            with self.engine.begin() as conn:
                yield conn
        finally:
            if lock is not None:
                lock.release()

    def close(self) -> None:
        """Release every pooled connection."""
        self.engine.dispose()

    # -- schema ------------------------------------------------------------------------------
    def version(self) -> int:
        """Return the schema version of the database (0 when empty)."""
        with self.engine.connect() as conn:
            if not sa.inspect(conn).has_table(_SCHEMA.name):
                return 0
            return conn.execute(sa.select(sa.func.max(_SCHEMA.c.version))).scalar() or 0

    def migrate(self) -> list[int]:
        """Apply the pending migrations in order, each in its own transaction.

        Returns the versions applied. A database newer than this code is refused.
        """
        with self._begin() as conn:
            _SCHEMA.create(conn, checkfirst=True)
        current = self.version()
        if current > SCHEMA_VERSION:
            raise RuntimeError(
                f"database schema version {current} is newer than this GloveLab "
                f"(knows up to {SCHEMA_VERSION}); upgrade GloveLab"
            )
        applied = []
        for version, step in _MIGRATIONS:
            if version <= current:
                continue
            with self._begin() as conn:
                step(conn)
                conn.execute(_SCHEMA.insert().values(version=version, applied=_now()))
            applied.append(version)
        return applied

    def ping(self) -> bool:
        """Return True when the database answers."""
        try:
            with self.engine.connect() as conn:
                conn.execute(sa.text("SELECT 1"))
        except sa.exc.SQLAlchemyError:
            return False
        return True

    def writable(self) -> bool:
        """Return True when a write could start now (no other process holds the write lock)."""
        if self.engine.dialect.name != "sqlite":
            return self.ping()
        try:
            with self.engine.connect() as conn:
                conn.exec_driver_sql("PRAGMA busy_timeout=200")
                try:
                    conn.exec_driver_sql("BEGIN IMMEDIATE")
                    conn.exec_driver_sql("ROLLBACK")
                finally:
                    conn.exec_driver_sql(f"PRAGMA busy_timeout={self._busy_ms}")
        except sa.exc.OperationalError:
            return False
        return True

    # -- datasets ----------------------------------------------------------------------------
    def add_dataset(
        self,
        spectrum: Spectrum,
        *,
        original: bytes,
        name: str,
        subject: str | None = None,
        kind: str = "spectrum",
        filename: str | None = None,
        warnings: Iterable[str] = (),
        demo_key: str | None = None,
        meta: dict | None = None,
    ) -> DatasetRecord:
        """Store a dataset (its original bytes and parsed arrays); return its record.

        The spectrum's reading metadata (test conditions, conversion notes, source quantity
        and unit, time convention) is stored with it, updated by `meta` (JSON-ready). With a
        `demo_key` already stored, the existing dataset is returned instead.
        """
        row = {
            "id": _new_id(),
            "name": name,
            "quantity": spectrum.quantity,
            "unit": spectrum.unit,
            "subject": subject,
            "kind": kind,
            "n_points": int(spectrum.freq_hz.size),
            "f_min_hz": float(spectrum.freq_hz[0]),
            "f_max_hz": float(spectrum.freq_hz[-1]),
            "created": _now(),
            "warnings": list(warnings),
            "demo_key": demo_key,
            "filename": filename,
            "original": original,
            "arrays": _pack(spectrum),
            "meta": {**_stored_meta(spectrum), **(meta or {})},
            "data_sha256": data_sha256(spectrum),
        }
        try:
            with self._begin() as conn:
                conn.execute(_DATASETS.insert().values(**row))
        except sa.exc.IntegrityError:
            if demo_key is None:
                raise
            existing = self.find_demo(demo_key)
            if existing is None:
                raise
            return existing
        return self.get_dataset(row["id"])

    def get_dataset(self, dataset_id: str, arrays: bool = True) -> DatasetRecord | None:
        """Return one dataset (with its spectrum unless `arrays` is False), or None."""
        cols = list(_DATASETS.c) if arrays else _DATASET_SUMMARY
        with self.engine.connect() as conn:
            row = conn.execute(sa.select(*cols).where(_DATASETS.c.id == dataset_id)).first()
        return None if row is None else _dataset(row, arrays)

    def has_dataset(self, dataset_id: str) -> bool:
        """Return True when the dataset exists."""
        with self.engine.connect() as conn:
            query = sa.select(_DATASETS.c.id).where(_DATASETS.c.id == dataset_id)
            return conn.execute(query).first() is not None

    def original(self, dataset_id: str) -> tuple[str | None, bytes] | None:
        """Return ``(filename, bytes)`` of the file as uploaded, or None."""
        with self.engine.connect() as conn:
            query = sa.select(_DATASETS.c.filename, _DATASETS.c.original)
            row = conn.execute(query.where(_DATASETS.c.id == dataset_id)).first()
        return None if row is None else (row.filename, row.original)

    def find_demo(self, demo_key: str) -> DatasetRecord | None:
        """Return the demo dataset stored under `demo_key`, or None."""
        with self.engine.connect() as conn:
            query = sa.select(*_DATASET_SUMMARY).where(_DATASETS.c.demo_key == demo_key)
            row = conn.execute(query).first()
        return None if row is None else _dataset(row, False)

    def same_data(self, digest: str) -> list[DatasetRecord]:
        """Return the summaries of the datasets whose data hash is `digest`, oldest first."""
        query = sa.select(*_DATASET_SUMMARY).where(_DATASETS.c.data_sha256 == digest)
        with self.engine.connect() as conn:
            rows = conn.execute(query.order_by(_DATASETS.c.created, _DATASETS.c.id))
            return [_dataset(row, False) for row in rows]

    def list_datasets(self, quantity: str | None = None) -> list[DatasetRecord]:
        """Return every dataset's summary, oldest first, optionally of one quantity."""
        query = sa.select(*_DATASET_SUMMARY).order_by(_DATASETS.c.created, _DATASETS.c.id)
        if quantity is not None:
            query = query.where(_DATASETS.c.quantity == quantity)
        with self.engine.connect() as conn:
            return [_dataset(row, False) for row in conn.execute(query)]

    def delete_dataset(self, dataset_id: str) -> bool:
        """Delete a dataset; return False when it did not exist.

        Raises
        ------
        DatasetInUse
            When a project refers to it (nothing is deleted).
        """
        with self._begin() as conn:
            query = sa.select(_PROJECTS.c.id, _PROJECTS.c.name, _PROJECTS.c.content)
            users = [
                (row.id, row.name)
                for row in conn.execute(query.order_by(_PROJECTS.c.name, _PROJECTS.c.id))
                if dataset_id in (row.content.get("datasets") or {}).values()
            ]
            if users:
                raise DatasetInUse(dataset_id, users)
            result = conn.execute(_DATASETS.delete().where(_DATASETS.c.id == dataset_id))
        return result.rowcount > 0

    # -- jobs --------------------------------------------------------------------------------
    def create_job(
        self, kind: str, request: dict, owner: str | None = None, lease_s: float | None = None
    ) -> JobRecord:
        """Store a new queued job; return it.

        Parameters
        ----------
        kind : str
            The job's kind.
        request : dict
            What it was asked (JSON).
        owner : str, optional
            The worker that runs it; with `lease_s`, the job is held for `lease_s` [s] and
            `sweep_expired` fails it unless `renew_leases` extends the lease in time.
        lease_s : float, optional
            Length of the lease [s].
        """
        now = _now()
        row = {
            "id": _new_id(),
            "kind": kind,
            "status": "queued",
            "progress": 0.0,
            "stage": "queued",
            "error": None,
            "request": request,
            "result": None,
            "created": now,
            "updated": now,
            "owner": owner,
            "lease_until": None if lease_s is None else now + timedelta(seconds=lease_s),
        }
        with self._begin() as conn:
            conn.execute(_JOBS.insert().values(**row))
        return self.get_job(row["id"])

    def update_job(self, job_id: str, **fields) -> None:
        """Update a job's ``status``, ``progress``, ``stage``, ``error`` or ``result``."""
        unknown = set(fields) - {"status", "progress", "stage", "error", "result"}
        if unknown:
            raise ValueError(f"cannot update job field(s) {sorted(unknown)}")
        with self._begin() as conn:
            query = _JOBS.update().where(_JOBS.c.id == job_id)
            conn.execute(query.values(updated=_now(), **fields))

    def get_job(self, job_id: str) -> JobRecord | None:
        """Return one job, or None."""
        with self.engine.connect() as conn:
            row = conn.execute(sa.select(_JOBS).where(_JOBS.c.id == job_id)).first()
        return None if row is None else _record(JobRecord, row)

    def renew_leases(self, owner: str, job_ids: Iterable[str], lease_s: float) -> int:
        """Extend the leases of `owner`'s unfinished jobs in `job_ids` to now + `lease_s` [s]."""
        ids = list(job_ids)
        if not ids:
            return 0
        query = _JOBS.update().where(
            _JOBS.c.id.in_(ids), _JOBS.c.owner == owner, _JOBS.c.status.in_(_UNFINISHED)
        )
        with self._begin() as conn:
            until = _now() + timedelta(seconds=lease_s)
            return conn.execute(query.values(lease_until=until)).rowcount

    def sweep_expired(self) -> list[tuple[str, str]]:
        """Fail the unfinished jobs whose lease expired (their worker died); return (id, owner)."""
        now = _now()
        expired = sa.and_(_JOBS.c.status.in_(_UNFINISHED), _JOBS.c.lease_until < now)
        with self._begin() as conn:
            rows = conn.execute(sa.select(_JOBS.c.id, _JOBS.c.owner).where(expired)).all()
            for job_id, owner in rows:
                reason = (
                    f"the worker running the job ({owner}) stopped: its lease expired without "
                    "a heartbeat; run the job again"
                )
                query = _JOBS.update().where(_JOBS.c.id == job_id, expired)
                conn.execute(query.values(status="failed", error=reason, updated=now))
        return [(job_id, owner) for job_id, owner in rows]

    def fail_unfinished(self, reason: str, job_ids: Iterable[str] | None = None) -> int:
        """Mark queued or running jobs failed with `reason` (all, or those in `job_ids`)."""
        query = _JOBS.update().where(_JOBS.c.status.in_(_UNFINISHED))
        if job_ids is not None:
            query = query.where(_JOBS.c.id.in_(list(job_ids)))
        with self._begin() as conn:
            result = conn.execute(query.values(status="failed", error=reason, updated=_now()))
        return result.rowcount

    # -- projects ----------------------------------------------------------------------------
    def create_project(self, name: str, content: dict) -> ProjectRecord:
        """Store a new project; return it."""
        now = _now()
        row = {"id": _new_id(), "name": name, "content": content, "created": now, "updated": now}
        with self._begin() as conn:
            conn.execute(_PROJECTS.insert().values(**row))
        return self.get_project(row["id"])

    def get_project(self, project_id: str) -> ProjectRecord | None:
        """Return one project, or None."""
        with self.engine.connect() as conn:
            query = sa.select(_PROJECTS).where(_PROJECTS.c.id == project_id)
            row = conn.execute(query).first()
        return None if row is None else _record(ProjectRecord, row)

    def list_projects(self) -> list[ProjectRecord]:
        """Return every project, most recently updated first."""
        query = sa.select(_PROJECTS).order_by(_PROJECTS.c.updated.desc(), _PROJECTS.c.id)
        with self.engine.connect() as conn:
            return [_record(ProjectRecord, row) for row in conn.execute(query)]

    def project_page(self, limit: int, offset: int) -> tuple[list[dict], int]:
        """Return one page of project summaries (no content), most recently updated first.

        Returns
        -------
        summaries : list of dict
            ``id``, ``name``, ``created``, ``updated`` of at most `limit` projects from `offset`.
        total : int
            The number of stored projects.
        """
        columns = [_PROJECTS.c.id, _PROJECTS.c.name, _PROJECTS.c.created, _PROJECTS.c.updated]
        query = sa.select(*columns).order_by(_PROJECTS.c.updated.desc(), _PROJECTS.c.id)
        with self.engine.connect() as conn:
            rows = conn.execute(query.limit(limit).offset(offset)).all()
            total = conn.execute(sa.select(sa.func.count()).select_from(_PROJECTS)).scalar_one()
        summaries = [
            {"id": r.id, "name": r.name, "created": _utc(r.created), "updated": _utc(r.updated)}
            for r in rows
        ]
        return summaries, total

    def update_project(self, project_id: str, name: str, content: dict) -> ProjectRecord | None:
        """Replace a project's name and content; return it, or None when it does not exist."""
        with self._begin() as conn:
            query = _PROJECTS.update().where(_PROJECTS.c.id == project_id)
            result = conn.execute(query.values(name=name, content=content, updated=_now()))
        return self.get_project(project_id) if result.rowcount else None

    def delete_project(self, project_id: str) -> bool:
        """Delete a project; return False when it did not exist."""
        with self._begin() as conn:
            result = conn.execute(_PROJECTS.delete().where(_PROJECTS.c.id == project_id))
        return result.rowcount > 0
