"""REST: screening and design-map jobs, results stored with the project, clear refusals."""

from __future__ import annotations

import time
import warnings

import numpy as np
import pytest
from screen_helpers import FREQ_HZ, SUBJECTS

from app.config import Settings, get_settings
from app.physics import paper_model
from app.screen import calibrate_materials, calibrate_population, screen
from app.synthetic import synthetic_spectrum
from app.web.main import create_app
from app.web.schemas import DesignMapJSON, ScreeningJSON

with warnings.catch_warnings():  # starlette prefers httpx2, which is not a dependency
    warnings.simplefilter("ignore")
    from fastapi.testclient import TestClient


@pytest.fixture
def client(tmp_path):
    settings = Settings(
        data_dir=tmp_path,
        database_url=f"sqlite:///{tmp_path / 'test.db'}",
        api_token=None,
        protect_reads=False,
        load_demo=False,
    )
    app = create_app()
    app.dependency_overrides[get_settings] = lambda: settings
    with TestClient(app, base_url="http://localhost") as c:  # an allowed Host
        yield c


def _upload(client, spectrum, name, subject=None):
    body = {
        "quantity": spectrum.quantity,
        "frequency_hz": spectrum.freq_hz.tolist(),
        "real": spectrum.values.real.tolist(),
        "imag": spectrum.values.imag.tolist(),
        "name": name,
    }
    if subject is not None:
        body["subject"] = subject
    r = client.post("/api/datasets", json=body)
    assert r.status_code == 201, r.text
    return r.json()["id"]


def _poll(client, job_id, timeout_s=300.0):
    end = time.monotonic() + timeout_s
    stages = set()
    while time.monotonic() < end:
        job = client.get(f"/api/jobs/{job_id}").json()
        stages.add(job["stage"])
        if job["status"] in ("done", "failed"):
            return job, stages
        time.sleep(0.05)
    raise AssertionError("job did not finish")


def _spectra():
    model = paper_model()
    hands = [
        synthetic_spectrum(model, "apparent_mass", FREQ_HZ, p, 0.01, 0.5, seed=i)
        for i, p in enumerate(SUBJECTS[:2])
    ]
    gloves = [
        synthetic_spectrum(model, "dynamic_stiffness", FREQ_HZ, g, 0.01, 0.5, seed=9 + i)
        for i, g in enumerate(({"k4": 1379.0, "c4": 4.12}, {"k4": 9e4, "c4": 30.0}))
    ]
    return hands, gloves


def test_screening_job_matches_the_core_and_is_stored_with_the_project(client):
    hands, gloves = _spectra()
    # the second dataset states its subject: the name it has in the screening
    am = [_upload(client, s, "S1.csv") for s in hands[:1]] + [
        _upload(client, hands[1], "S2.csv", subject="Anna")
    ]
    ks = [_upload(client, s, n) for s, n in zip(gloves, ("soft.csv", "hard.csv"), strict=True)]
    project = client.post("/api/projects", json={"name": "screening"}).json()["id"]
    body = {"dynamic_stiffness": ks, "apparent_mass": am, "draws": 20, "panels": 5}
    r = client.post("/api/screen", json={**body, "project_id": project})
    assert r.status_code == 202, r.text
    job, stages = _poll(client, r.json()["job_id"])
    assert job["status"] == "done", job["error"]
    assert len(stages) > 2  # progress was reported
    out = job["result"]
    ScreeningJSON.model_validate(out)  # the documented schema
    assert out["subjects"] == ["S1", "Anna"] and out["rule"] == "iso10819_2013"
    assert [m["name"] for m in out["materials"]] == ["soft", "hard"]
    # the same numbers as the core on the same spectra
    named = [s.__class__(s.freq_hz, s.values, s.quantity, name=f"S{i + 1}.csv")
             for i, s in enumerate(hands)]  # fmt: skip
    mats = [g.__class__(g.freq_hz, g.values, g.quantity, name=n)
            for g, n in zip(gloves, ("soft.csv", "hard.csv"), strict=True)]  # fmt: skip
    core = screen(calibrate_population(named), calibrate_materials(mats), draws=20,
                  panels_per_world=5).to_dict()  # fmt: skip
    for web, ref in zip(out["materials"], core["materials"], strict=True):
        np.testing.assert_allclose(web["tr_m"]["per_subject"], ref["tr_m"]["per_subject"])
        assert web["pass_probability"] == ref["pass_probability"]
    stored = client.get(f"/api/projects/{project}").json()["results"]["screening"]
    assert stored["materials"][0]["tr_h"]["panel"] == out["materials"][0]["tr_h"]["panel"]

    r = client.post(
        "/api/design-map",
        json={"k4": [300, 3e5], "c4": [0.05, 300], "n": 12, "apparent_mass": am,
              "dynamic_stiffness": ks[:1], "draws": 2, "project_id": project},
    )  # fmt: skip
    assert r.status_code == 202, r.text
    job, _ = _poll(client, r.json()["job_id"])
    assert job["status"] == "done", job["error"]
    m = job["result"]
    DesignMapJSON.model_validate(m)
    assert np.shape(m["tr_m"]) == (12, 12) and len(m["c4"]) == 12
    assert m["materials"][0]["name"] == "soft"
    assert "design_map" in client.get(f"/api/projects/{project}").json()["results"]


@pytest.mark.parametrize(
    ("path", "body", "status", "needle"),
    [
        ("/api/screen", {"dynamic_stiffness": ["nope"]}, 404, "dynamic_stiffness[0]"),
        ("/api/screen", {"dynamic_stiffness": []}, 422, "dynamic_stiffness"),
        ("/api/screen", {"dynamic_stiffness": ["x"], "panel_size": 0}, 422, "panel_size"),
        ("/api/design-map", {"k4": [1, 10]}, 422, "exactly one of c4"),
        ("/api/design-map", {"k4": [10, 1], "c4": [1, 2]}, 422, "LO < HI"),
        ("/api/design-map", {"k4": [1, 10], "eta": [-1, 2]}, 422, "eta"),
        ("/api/design-map", {"k4": [1, 10], "c4": [1, 2], "apparent_mass": ["no"]}, 404,
         "apparent_mass[0]"),
    ],
)  # fmt: skip
def test_refusals_name_the_field(client, path, body, status, needle):
    r = client.post(path, json=body)
    assert r.status_code == status, r.text
    assert needle in r.text


def test_a_dataset_of_the_wrong_quantity_is_refused(client):
    hands, _ = _spectra()
    am = _upload(client, hands[0], "S1.csv")
    r = client.post("/api/screen", json={"dynamic_stiffness": [am]})
    assert r.status_code == 422 and "expected dynamic_stiffness" in r.text
    r = client.post("/api/screen", json={"dynamic_stiffness": [am], "project_id": "missing"})
    assert r.status_code == 422  # the dataset is checked first
