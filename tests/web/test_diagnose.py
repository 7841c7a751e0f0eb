"""Diagnosis jobs over HTTP: 202 and a job id, progress, the result and its consistency."""

import time

import numpy as np
import pytest
from webtools import make_settings, model_spectrum, open_client, post_file, upload_json

from app.web.schemas import DiagnosisJobResult


def poll(client, job_id, timeout_s=300.0):
    deadline = time.monotonic() + timeout_s
    seen = []
    while time.monotonic() < deadline:
        job = client.get(f"/api/jobs/{job_id}").json()
        seen.append((job["status"], job["progress"]))
        if job["status"] in ("done", "failed"):
            return job, seen
        time.sleep(0.2)
    raise AssertionError(f"job {job_id} not finished after {timeout_s} s: {seen[-1]}")


def c(d):
    return np.asarray(d["real"]) + 1j * np.asarray(d["imag"])


@pytest.mark.slow
def test_diagnosis_of_the_demo_data(client):
    demo = client.post("/api/datasets/demo").json()["datasets"]
    ids = {q: d["id"] for q, d in demo.items()}
    r = client.post("/api/diagnose", json={"datasets": ids})
    assert r.status_code == 202
    job, seen = poll(client, r.json()["job_id"])
    assert job["status"] == "done", job["error"]
    assert job["kind"] == "diagnose" and job["progress"] == 1.0 and job["error"] is None
    progress = [p for _, p in seen]
    assert progress == sorted(progress)
    result = job["result"]
    assert set(result) >= {"verdict", "measurements", "mismatches", "attribution", "left_out",
                           "unexplained", "alternatives", "improvement", "curves",
                           "improved_model"}  # fmt: skip
    assert result["left_out"], "the demo data hide an arm and a Zener glove"
    effects = result["improved_model"]["extensions"]
    assert sorted(effects) == sorted(e["effect"] for e in result["left_out"])
    tr = result["improvement"]["transmissibility"]
    assert tr["after"] < tr["before"]
    # the improved curves are the improved model: predict it independently through the API
    curves = result["curves"]["transmissibility"]
    body = {
        "parameters": result["improved_model"]["parameters"],
        "extensions": effects,
        "frequency_hz": curves["improved"]["frequency_hz"],
    }
    pred = client.post("/api/predict", json=body)
    assert pred.status_code == 200, pred.text
    np.testing.assert_allclose(
        c(pred.json()["model"]["transmissibility"]), c(curves["improved"]), rtol=1e-9
    )
    measured = client.get(f"/api/datasets/{ids['transmissibility']}").json()
    np.testing.assert_allclose(c(curves["measured"]), c(measured), rtol=1e-12)
    # every curve is a spectrum JSON object on the measured frequencies
    for name in ("measured", "base", "improved"):
        assert curves[name]["quantity"] == "transmissibility" and curves[name]["unit"] == "1"
        assert curves[name]["frequency_hz"] == measured["frequency_hz"], name
    # the result validates against the typed schema /docs publishes (diagnosis JSON v2)
    DiagnosisJobResult.model_validate(result)


@pytest.mark.parametrize(
    ("datasets", "parameters", "status", "needle"),
    [
        ({"apparent_mass": "AM", "dynamic_stiffness": "no"}, {}, 404, "datasets.dynamic_stiff"),
        ({"apparent_mass": "K", "dynamic_stiffness": "K"}, {}, 422, "holds dynamic_stiffness"),
        ({"apparent_mass": "AM", "dynamic_stiffness": "K"}, {"k1": -1}, 422, "k1"),
        ({}, {}, 422, "at least one dataset"),
    ],
)  # fmt: skip
def test_diagnosis_refusals(client, datasets, parameters, status, needle):
    f = np.linspace(5, 300, 30)
    ids = {
        "AM": upload_json(client, model_spectrum("apparent_mass", f))["id"],
        "K": upload_json(client, model_spectrum("dynamic_stiffness", f))["id"],
    }
    body = {"datasets": {q: ids.get(v, v) for q, v in datasets.items()}, "parameters": parameters}
    r = client.post("/api/diagnose", json=body)
    assert r.status_code == status
    assert needle in str(r.json()["detail"])


@pytest.mark.parametrize(
    ("freq_hz", "needle"),
    [
        (np.geomspace(10, 400, 10), "6 frequencies in the calibration band 20-200 Hz"),
        (np.geomspace(10, 400, 6), "6 frequencies are too few to estimate the noise"),
    ],
)  # fmt: skip
def test_data_too_sparse_to_diagnose_answer_422_before_the_job(client, freq_hz, needle):
    am = upload_json(client, model_spectrum("apparent_mass", freq_hz))["id"]
    r = client.post("/api/diagnose", json={"datasets": {"apparent_mass": am}})
    assert r.status_code == 422, r.text
    assert needle in str(r.json()["detail"])


def test_too_many_jobs_answer_429(tmp_path):
    settings = make_settings(tmp_path, max_pending_jobs=1, shutdown_grace_s=0)
    f = np.linspace(5, 300, 60)
    with open_client(settings) as client:
        ids = {q: upload_json(client, model_spectrum(q, f))["id"]
               for q in ("apparent_mass", "dynamic_stiffness")}  # fmt: skip
        first = client.post("/api/diagnose", json={"datasets": ids})
        second = client.post("/api/diagnose", json={"datasets": ids})
        assert first.status_code == 202
        assert second.status_code == 429 and second.headers["retry-after"] == "10"
        assert "GLOVELAB_MAX_PENDING_JOBS" in second.json()["detail"]
        job_id = first.json()["job_id"]
    with open_client(settings) as client:  # shut down with no grace: finished or failed, never lost
        job = client.get(f"/api/jobs/{job_id}").json()
        assert job["status"] in ("done", "failed")


def test_start_current_outside_the_bounds_answers_422_before_the_job(client):
    f = np.linspace(5, 300, 30)
    am = upload_json(client, model_spectrum("apparent_mass", f))["id"]
    body = {"datasets": {"apparent_mass": am}, "parameters": {"k1": 1e9}, "start": "current"}
    r = client.post("/api/diagnose", json=body)
    assert r.status_code == 422
    assert "parameter k1" in str(r.json()["detail"]) and "bounds" in str(r.json()["detail"])


def _csv(spectrum) -> bytes:
    rows = "".join(
        f"{f!r},{v.real!r},{v.imag!r}\n"
        for f, v in zip(spectrum.freq_hz.tolist(), spectrum.values.tolist(), strict=True)
    )
    return f"frequency_hz,real,imag\n{rows}".encode()


def test_diagnosis_warns_when_hand_and_transmissibility_set_ups_differ(client):
    # the calibrated hand predicts the transmissibility: whole-hand handle data for the hand
    # and a palm-adapter transmissibility are different set-ups, said in the result
    f = np.linspace(5, 300, 60)
    form = {"contact": "handle", "push_force_n": "50"}
    r = post_file(client, _csv(model_spectrum("apparent_mass", f)), **form)
    am = r.json()["id"]
    r = post_file(client, _csv(model_spectrum("transmissibility", f)), "transmissibility",
                  "tr.csv", contact="palm_adapter", push_force_n="10")  # fmt: skip
    tr = r.json()["id"]
    r = client.post(
        "/api/diagnose", json={"datasets": {"apparent_mass": am, "transmissibility": tr}}
    )
    job, _ = poll(client, r.json()["job_id"])
    assert job["status"] == "done", job["error"]
    setups = [w for w in job["result"]["warnings"] if "the set-ups differ" in w]
    assert len(setups) == 2
    assert "contact handle, the transmissibility set-up has palm_adapter" in setups[0]
    assert "push_force_n 50 N, the transmissibility set-up has 10 N" in setups[1]
    r = client.post("/api/diagnose", json={"datasets": {"apparent_mass": am}})
    job, _ = poll(client, r.json()["job_id"])  # no transmissibility: nothing predicted to differ
    assert not any("set-ups" in w for w in job["result"]["warnings"])
