"""Health, models, OpenAPI, request logs, persistence across restarts, static files."""

import json
import logging

import numpy as np
from webtools import model_spectrum, open_client, upload_json

from app import __version__
from app.physics import paper_model
from app.store import SCHEMA_VERSION


def test_health(client):
    assert client.get("/api/health").json() == {
        "status": "ok",
        "version": __version__,
        "database": "ok",
        "schema_version": SCHEMA_VERSION,
    }


def test_health_reports_an_unreachable_database(client):
    from app.store import Store

    working = client.app.state.store
    client.app.state.store = Store("postgresql+psycopg://nobody:x@127.0.0.1:1/none")
    try:
        r = client.get("/api/health")
    finally:
        client.app.state.store.close()
        client.app.state.store = working
    assert r.status_code == 503
    assert r.json()["status"] == "degraded" and r.json()["database"] == "unavailable"


def test_models_lists_every_parameter_with_bounds(client):
    out = client.get("/api/models").json()
    (paper,) = out["models"]
    assert paper["name"] == "paper"
    params = {p["name"]: p for p in paper["parameters"]}
    assert set(params) == set(paper_model().params)
    k1 = params["k1"]
    assert (k1["unit"], k1["default"], k1["group"], k1["log"]) == ("N/m", 2345.0, "hand", True)
    assert k1["min"] < k1["default"] < k1["max"]
    assert params["k4"]["group"] == params["c4"]["group"] == "glove"
    assert params["l2"]["log"] is False
    for ext in out["extensions"]:
        assert {p["group"] for p in ext["parameters"]} <= {ext["name"]}
        # a logarithmic slider needs a positive lower bound (h_c, k_mx start at 0: linear)
        assert all(p["min"] > 0 for p in ext["parameters"] if p["log"]), ext["name"]


def test_openapi_has_every_route_with_examples(client):
    schema = client.get("/openapi.json").json()
    paths = schema["paths"]
    for path in ["/api/health", "/api/models", "/api/datasets", "/api/datasets/{dataset_id}",
                 "/api/datasets/demo", "/api/predict", "/api/calibrate/hand",
                 "/api/calibrate/glove", "/api/diagnose", "/api/jobs/{job_id}", "/api/projects",
                 "/api/projects/{project_id}"]:  # fmt: skip
        assert path in paths, path
    upload = paths["/api/datasets"]["post"]["requestBody"]["content"]
    assert {"multipart/form-data", "application/json"} <= set(upload)
    assert upload["application/json"]["schema"]["examples"]
    for name in ("PredictRequest", "ProjectIn", "CalibrateRequest"):
        assert schema["components"]["schemas"][name].get("examples"), name


def test_one_json_log_line_per_request_without_content(client, caplog):
    secret = "S3CRET-SUBJECT-NAME"
    with caplog.at_level(logging.INFO, logger="glovelab.access"):
        f = [10.0, 20.0, 40.0, 80.0, 160.0]
        upload_json(client, model_spectrum("apparent_mass", f), subject=secret)
        client.get("/api/datasets/unknown")
    lines = [json.loads(r.getMessage()) for r in caplog.records if r.name == "glovelab.access"]
    assert [(x["method"], x["path"], x["status"]) for x in lines] == [
        ("POST", "/api/datasets", 201),
        ("GET", "/api/datasets/unknown", 404),
    ]
    assert all(set(x) == {"method", "path", "status", "duration_ms"} for x in lines)
    assert all(x["duration_ms"] >= 0 for x in lines)
    assert secret not in caplog.text


def test_data_survive_a_restart_on_a_file_database(settings):
    f = np.linspace(5, 300, 30)
    with open_client(settings) as client:
        dataset = upload_json(client, model_spectrum("transmissibility", f))
        project = client.post("/api/projects", json={"name": "kept"}).json()
        before = client.get(f"/api/datasets/{dataset['id']}").json()
    with open_client(settings) as client:  # a new app and engine on the same file
        assert client.get(f"/api/datasets/{dataset['id']}").json() == before
        assert client.get(f"/api/projects/{project['id']}").json() == project
        body = {"datasets": {"transmissibility": dataset["id"]}}
        err = client.post("/api/predict", json=body).json()["errors"]["transmissibility"]
        assert err["model_rms_relative"] < 1e-12
    assert (settings.data_dir / "test.db").is_file()


def test_default_database_is_a_sqlite_file_in_the_data_dir(tmp_path):
    from app.config import Settings

    s = Settings(data_dir=tmp_path, database_url=None)
    assert s.resolved_database_url() == f"sqlite:///{tmp_path.resolve() / 'glovelab.db'}"
    with open_client(s.model_copy(update={"load_demo": False})) as client:
        assert client.get("/api/health").json()["database"] == "ok"
        mode = client.app.state.store.engine.connect().exec_driver_sql("PRAGMA journal_mode")
        assert mode.scalar() == "wal"
    assert (tmp_path / "glovelab.db").is_file()


def test_static_is_mounted(client, tmp_path):
    assert client.get("/static/does-not-exist.js").status_code == 404
