"""Token enforcement: writes need the bearer token when one is set; reads when protected."""

import pytest
from webtools import make_settings, open_client

TOKEN = "s3cret-token"
AUTH = {"Authorization": f"Bearer {TOKEN}"}


@pytest.fixture
def guarded(tmp_path):
    with open_client(make_settings(tmp_path, api_token=TOKEN)) as client:
        yield client


def test_writes_need_the_token(guarded):
    body = {"name": "p"}
    r = guarded.post("/api/projects", json=body)
    assert r.status_code == 401 and "missing API token" in r.json()["detail"]
    assert r.headers["www-authenticate"] == "Bearer"
    r = guarded.post("/api/projects", json=body, headers={"Authorization": "Bearer wrong"})
    assert r.status_code == 401 and "wrong" in r.json()["detail"]
    assert guarded.post("/api/predict", json={}).status_code == 401
    created = guarded.post("/api/projects", json=body, headers=AUTH)
    assert created.status_code == 201
    path = f"/api/projects/{created.json()['id']}"
    assert guarded.put(path, json=body).status_code == 401
    assert guarded.delete(path).status_code == 401
    assert guarded.delete(path, headers=AUTH).status_code == 204
    assert guarded.post("/api/predict", json={}, headers=AUTH).status_code == 200


def test_reads_stay_open(guarded):
    assert guarded.get("/api/projects").status_code == 200
    assert guarded.get("/api/models").status_code == 200
    assert guarded.get("/api/health").status_code == 200


def test_protected_reads(tmp_path):
    with open_client(make_settings(tmp_path, api_token=TOKEN, protect_reads=True)) as client:
        assert client.get("/api/projects").status_code == 401
        assert client.get("/api/projects", headers=AUTH).status_code == 200
        assert client.get("/api/health").status_code == 200  # for the container health check


def test_no_token_no_check(client):
    assert client.post("/api/projects", json={"name": "p"}).status_code == 201
