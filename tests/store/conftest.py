"""The ``database_url`` fixture: every storage test runs on SQLite and on PostgreSQL.

PostgreSQL comes from ``GLOVELAB_TEST_POSTGRES_URL`` (e.g.
``postgresql+psycopg://glovelab:secret@127.0.0.1:5432/glovelab_test``; `.ci/run` starts a
server and sets it). Its tables are dropped before and after each test.
"""

import os

import pytest
import sqlalchemy as sa

_TABLES = ("datasets", "jobs", "projects", "schema_version")


def _postgres_url() -> str:
    url = os.environ.get("GLOVELAB_TEST_POSTGRES_URL")
    if not url:
        pytest.skip("PostgreSQL tests need GLOVELAB_TEST_POSTGRES_URL (unset)")
    engine = sa.create_engine(url)
    try:
        with engine.connect() as conn:
            conn.execute(sa.text("SELECT 1"))
    except sa.exc.SQLAlchemyError as exc:
        pytest.skip(f"PostgreSQL at GLOVELAB_TEST_POSTGRES_URL is unreachable: {exc.__class__}")
    finally:
        engine.dispose()
    return url


def _drop_all(url: str) -> None:
    engine = sa.create_engine(url)
    with engine.begin() as conn:
        for table in _TABLES:
            conn.execute(sa.text(f"DROP TABLE IF EXISTS {table} CASCADE"))
    engine.dispose()


@pytest.fixture(params=["sqlite", "postgresql"])
def database_url(request, tmp_path):
    if request.param == "sqlite":
        yield f"sqlite:///{tmp_path / 'store.db'}"
        return
    url = _postgres_url()
    _drop_all(url)
    yield url
    _drop_all(url)
