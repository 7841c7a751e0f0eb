"""Storage on SQLite and PostgreSQL: migrations, round trips, atomic writes, concurrency."""

from concurrent.futures import ThreadPoolExecutor
from datetime import UTC, datetime, timedelta

import numpy as np
import pytest
import sqlalchemy as sa

from app.physics import Spectrum
from app.store import SCHEMA_VERSION, Store, data_sha256


@pytest.fixture
def store(database_url):
    s = Store(database_url)
    s.migrate()
    yield s
    s.close()


def spectrum(n=50, quantity="apparent_mass", seed=0, extras=True):
    rng = np.random.default_rng(seed)
    f = np.sort(rng.uniform(1, 1000, n))
    values = rng.normal(size=n) + 1j * rng.normal(size=n)
    std = rng.uniform(0, 1, n) if extras else None
    coherence = rng.uniform(0, 1, n) if extras else None
    return Spectrum(f, values, quantity, std=std, coherence=coherence, name="synthetic")


def test_migrations_apply_once_and_refuse_a_newer_database(database_url):
    s = Store(database_url)
    assert s.version() == 0
    assert s.migrate() == list(range(1, SCHEMA_VERSION + 1))
    assert s.version() == SCHEMA_VERSION and s.migrate() == []
    with s.engine.begin() as conn:
        conn.execute(sa.text("INSERT INTO schema_version (version, applied) VALUES (:v, :t)"),
                     {"v": SCHEMA_VERSION + 1, "t": "2030-01-01 00:00:00"})  # fmt: skip
    with pytest.raises(RuntimeError, match="newer than this GloveLab"):
        s.migrate()
    s.close()


def test_dataset_round_trip_is_exact(store):
    s = spectrum()
    rec = store.add_dataset(s, original=b"raw,bytes\n", name="a.csv", subject="S1",
                            filename="a.csv", warnings=["sorted"])  # fmt: skip
    got = store.get_dataset(rec.id)
    np.testing.assert_array_equal(got.spectrum.freq_hz, s.freq_hz)
    np.testing.assert_array_equal(got.spectrum.values, s.values)
    np.testing.assert_array_equal(got.spectrum.std, s.std)
    np.testing.assert_array_equal(got.spectrum.coherence, s.coherence)
    assert (got.name, got.subject, got.kind, got.unit, got.warnings) == (
        "a.csv", "S1", "spectrum", "kg", ("sorted",))  # fmt: skip
    assert (got.n_points, got.f_min_hz, got.f_max_hz) == (50, s.freq_hz[0], s.freq_hz[-1])
    assert got.created.tzinfo is not None
    assert store.original(rec.id) == ("a.csv", b"raw,bytes\n")
    bare = store.add_dataset(spectrum(extras=False), original=b"", name="b")
    assert store.get_dataset(bare.id).spectrum.std is None


def test_listing_filter_and_delete(store):
    a = store.add_dataset(spectrum(), original=b"a", name="a")
    t = store.add_dataset(spectrum(quantity="transmissibility"), original=b"t", name="t")
    assert [d.id for d in store.list_datasets()] == [a.id, t.id]
    assert [d.id for d in store.list_datasets("transmissibility")] == [t.id]
    assert all(d.spectrum is None for d in store.list_datasets())
    assert store.delete_dataset(a.id) and not store.delete_dataset(a.id)
    assert store.get_dataset(a.id) is None and not store.has_dataset(a.id)
    assert store.has_dataset(t.id) and store.original(a.id) is None


def test_demo_datasets_are_stored_once(store):
    first = store.add_dataset(spectrum(), original=b"x", name="demo", demo_key="demo:am")
    again = store.add_dataset(spectrum(), original=b"x", name="demo", demo_key="demo:am")
    assert again.id == first.id and len(store.list_datasets()) == 1
    assert store.find_demo("demo:am").id == first.id and store.find_demo("demo:tr") is None


def test_a_failed_write_leaves_nothing(store):
    def fail(conn, clauseelement, multiparams, params, execution_options, result):
        raise RuntimeError("disk full")

    sa.event.listen(store.engine, "after_execute", fail)
    try:
        with pytest.raises(RuntimeError, match="disk full"):
            store.add_dataset(spectrum(), original=b"x", name="lost")
        with pytest.raises(RuntimeError, match="disk full"):
            store.create_project("lost", {})
    finally:
        sa.event.remove(store.engine, "after_execute", fail)
    assert store.list_datasets() == [] and store.list_projects() == []


def test_jobs(store):
    job = store.create_job("diagnose", {"datasets": {"apparent_mass": "x"}})
    assert (job.status, job.progress, job.result, job.error) == ("queued", 0.0, None, None)
    store.update_job(job.id, status="running", progress=0.4, stage="locating")
    other = store.create_job("diagnose", {})
    done = store.create_job("diagnose", {})
    store.update_job(done.id, status="done", progress=1.0, result={"left_out": [], "x": 1.5})
    assert store.get_job(done.id).result == {"left_out": [], "x": 1.5}
    assert store.fail_unfinished("stopped", [other.id]) == 1
    assert store.fail_unfinished("restarted") == 1
    assert store.get_job(job.id).error == "restarted" and store.get_job(job.id).progress == 0.4
    assert store.get_job(other.id).error == "stopped"
    assert store.get_job(done.id).status == "done"
    assert store.get_job(job.id).updated >= job.created
    with pytest.raises(ValueError, match="kind"):
        store.update_job(job.id, kind="x")
    assert store.get_job("missing") is None


def test_job_and_project_records_read_every_field_with_utc_times(store):
    job = store.get_job(store.create_job("screen", {"seed": 3}).id)
    assert (job.kind, job.status, job.request) == ("screen", "queued", {"seed": 3})
    project = store.get_project(store.create_project("P", {"datasets": {}}).id)
    assert (project.name, project.content) == ("P", {"datasets": {}})
    for record in (job, project):
        assert record.created.utcoffset() == record.updated.utcoffset() == timedelta(0)
        assert record.created <= record.updated <= datetime.now(UTC)


def test_projects(store):
    a = store.create_project("A", {"datasets": {}, "parameters": {"k1": 2000.0}})
    b = store.create_project("B", {"datasets": {}})
    assert [p.id for p in store.list_projects()] == [b.id, a.id]
    updated = store.update_project(a.id, "A2", {"parameters": {"k1": 2100.0}})
    assert updated.name == "A2" and updated.content == {"parameters": {"k1": 2100.0}}
    assert [p.id for p in store.list_projects()] == [a.id, b.id]
    assert store.update_project("missing", "x", {}) is None
    assert store.delete_project(b.id) and not store.delete_project(b.id)
    assert store.get_project(b.id) is None


def test_concurrent_writers_all_land(store):
    def add(i):
        return store.add_dataset(spectrum(20, seed=i), original=bytes([i]), name=f"d{i}").id

    with ThreadPoolExecutor(8) as pool:
        ids = list(pool.map(add, range(40)))
    assert len(set(ids)) == 40
    assert {d.id for d in store.list_datasets()} == set(ids)


def test_ping(store):
    assert store.ping()
    broken = Store("postgresql+psycopg://nobody:x@127.0.0.1:1/none")
    assert not broken.ping()
    broken.close()


def test_a_version_1_database_is_migrated_and_its_datasets_stay_readable(database_url):
    from app.store.db import _MIGRATIONS

    old = Store(database_url)
    with old.engine.begin() as conn:  # the database as GloveLab with schema version 1 left it
        conn.execute(sa.text("CREATE TABLE schema_version (version INTEGER PRIMARY KEY, "
                             "applied TIMESTAMP NOT NULL)"))  # fmt: skip
        _MIGRATIONS[0][1](conn)
        conn.execute(sa.text("INSERT INTO schema_version VALUES (1, '2026-01-01 00:00:00')"))
        columns = {c["name"] for c in sa.inspect(conn).get_columns("datasets")}
    assert "meta" not in columns
    s = spectrum()
    from app.store.db import _DATASETS, _pack

    row = {"id": "a" * 32, "name": "old.csv", "quantity": s.quantity, "unit": s.unit,
           "subject": None, "kind": "spectrum", "n_points": 50, "f_min_hz": 1.0,
           "f_max_hz": 2.0, "created": datetime(2026, 1, 1, tzinfo=UTC), "warnings": [],
           "demo_key": None, "filename": "old.csv", "original": b"x",
           "arrays": _pack(s)}  # fmt: skip
    with old.engine.begin() as conn:  # only the version-1 columns are named
        conn.execute(_DATASETS.insert().values(**row))
    assert old.migrate() == [2, 3, 4] and old.version() == SCHEMA_VERSION == 4
    got = old.get_dataset("a" * 32)
    np.testing.assert_array_equal(got.spectrum.values, s.values)
    assert got.meta == {} and got.spectrum.meta["conditions"].to_dict() == {}
    # migration 4 filled the data hash of the old row: a new copy of its data finds it
    assert got.data_sha256 == data_sha256(s)
    copy = old.add_dataset(s, original=b"y", name="copy.csv")
    assert [r.id for r in old.same_data(copy.data_sha256)] == ["a" * 32, copy.id]
    assert [d.meta for d in old.list_datasets()][0] == {}
    old.close()


def test_conditions_and_notes_are_stored_with_the_dataset(store):
    from app.io import read_spectrum

    f = np.arange(10.0, 60.0, 10.0)
    text = "# push_force_n: 50\n# direction: x_h\n# convention: exp(-iwt)\n"
    text += "frequency_hz,real (N*s/m),imag (N*s/m)\n" + "".join(f"{x},1,2\n" for x in f)
    s = read_spectrum(text.encode(), "apparent_mass", name="z.csv")
    rec = store.add_dataset(s, original=text.encode(), name="z.csv", meta={"sanity": []})
    got = store.get_dataset(rec.id)
    assert got.meta["conditions"] == {"push_force_n": 50.0, "direction": "x_h"}
    assert got.meta["source_quantity"] == "impedance" and got.meta["source_unit"] == "N*s/m"
    assert got.meta["convention"] == "minus" and len(got.meta["notes"]) == 2
    assert got.meta["sanity"] == []
    assert got.spectrum.meta["conditions"] == s.meta["conditions"]
    np.testing.assert_array_equal(got.spectrum.values, s.values)
    assert store.original(rec.id)[1] == text.encode()  # the impedance as uploaded


def test_a_magnitude_only_spectrum_keeps_its_flag(store):
    f = np.array([10.0, 20.0, 40.0, 80.0, 160.0])
    s = Spectrum(f, [1.0, 1.1, 1.3, 0.9, 0.6], "transmissibility", name="iso", phase_known=False)
    record = store.add_dataset(s, original=b"f,mag\n", name="iso")
    back = store.get_dataset(record.id).spectrum
    assert not back.phase_known
    np.testing.assert_array_equal(back.magnitude, s.magnitude)
    assert store.get_dataset(
        store.add_dataset(spectrum(), original=b"x", name="c").id
    ).spectrum.phase_known
