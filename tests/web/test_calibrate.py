"""Calibration routes: recover known parameters from synthetic measurements."""

import numpy as np
import pytest
from webtools import model_spectrum, post_file, upload_json

from app.physics import paper_model
from app.synthetic import synthetic_spectrum


def test_glove_calibration_recovers_kelvin_voigt(client):
    f = np.linspace(5, 300, 60)
    dataset = upload_json(client, model_spectrum("dynamic_stiffness", f, {"k4": 2000, "c4": 6}))
    r = client.post("/api/calibrate/glove", json={"dataset_id": dataset["id"]})
    assert r.status_code == 200, r.text
    out = r.json()
    assert out["values"]["k4"] == pytest.approx(2000, rel=1e-6)
    assert out["values"]["c4"] == pytest.approx(6, rel=1e-6)
    assert out["parameters"]["k4"]["free"] is True and out["parameters"]["k1"]["free"] is False
    fitted = np.asarray(out["fitted"]["real"]) + 1j * np.asarray(out["fitted"]["imag"])
    np.testing.assert_allclose(fitted, 2000 + 1j * 2 * np.pi * f * 6, rtol=1e-6)
    assert out["fit"]["rms_relative_error"] < 1e-6 and "starts" in out


def test_hand_calibration_recovers_stiffness(client):
    f = np.linspace(5, 200, 80)
    truth = {"k1": 3200.0, "c1": 22.0}
    measured = synthetic_spectrum(paper_model(), "apparent_mass", f, truth, 0.01, 0.5, seed=3)
    dataset = upload_json(client, measured)
    body = {"dataset_id": dataset["id"], "free": ["k1", "c1"], "starts": 2, "band_hz": [5, 200]}
    r = client.post("/api/calibrate/hand", json=body)
    assert r.status_code == 200, r.text
    values = r.json()["values"]
    assert values["k1"] == pytest.approx(3200, rel=0.05)
    assert values["c1"] == pytest.approx(22, rel=0.05)
    assert values["kr3"] == 8.14  # fixed at its default


@pytest.mark.parametrize(
    ("path", "body", "status", "needle"),
    [
        ("/api/calibrate/hand", {"dataset_id": "missing"}, 404, "dataset_id"),
        ("/api/calibrate/hand", {"dataset_id": "GLOVE", "free": ["k1"]}, 422, "holds dynamic"),
        ("/api/calibrate/glove", {"dataset_id": "GLOVE", "free": ["k99"]}, 422, "k99"),
        ("/api/calibrate/glove", {"dataset_id": "GLOVE", "objective": "x"}, 422, "objective"),
        ("/api/calibrate/glove", {"dataset_id": "GLOVE", "starts": 0}, 422, "starts"),
    ],
)
def test_refusals(client, path, body, status, needle):
    glove = upload_json(client, model_spectrum("dynamic_stiffness", np.linspace(5, 300, 20)))
    if body["dataset_id"] == "GLOVE":
        body = {**body, "dataset_id": glove["id"]}
    r = client.post(path, json=body)
    assert r.status_code == status, r.text
    assert needle in str(r.json()["detail"])


def _upload_with_conditions(client, spectrum, **conditions) -> str:
    """Upload `spectrum` as a CSV file with its test conditions as form fields; return the id."""
    rows = "".join(
        f"{f!r},{v.real!r},{v.imag!r}\n"
        for f, v in zip(spectrum.freq_hz.tolist(), spectrum.values.tolist(), strict=True)
    )
    content = f"frequency_hz,real,imag\n{rows}".encode()
    r = post_file(client, content, quantity=spectrum.quantity, **conditions)
    assert r.status_code == 201, r.text
    return r.json()["id"]


def test_joint_fit_warns_when_hand_and_transmissibility_set_ups_differ(client):
    # as glovelab calibrate hand --transmissibility: handle data for the hand, a palm-adapter
    # transmissibility; the same set-up on both sides gives no such warning
    f = np.linspace(20, 200, 40)
    handle = {"contact": "handle", "push_force_n": "50", "grip_force_n": "30"}
    am = _upload_with_conditions(client, model_spectrum("apparent_mass", f), **handle)
    palm = {"contact": "palm adapter", "push_force_n": "10 N"}
    tr = _upload_with_conditions(client, model_spectrum("transmissibility", f), **palm)
    same = _upload_with_conditions(client, model_spectrum("transmissibility", f), **handle)
    body = {"dataset_id": am, "free": ["k1", "c1"], "starts": 2}
    warned = client.post("/api/calibrate/hand", json={**body, "transmissibility_id": tr}).json()
    setups = [w for w in warned["warnings"] if "the set-ups differ" in w]
    assert setups == [
        "the hand was calibrated on data with contact handle, the transmissibility set-up has "
        "palm_adapter: the set-ups differ, so the predicted transmissibility may not apply",
        "the hand was calibrated on data with push_force_n 50 N, the transmissibility set-up "
        "has 10 N: the set-ups differ, so the predicted transmissibility may not apply",
    ]
    quiet = client.post("/api/calibrate/hand", json={**body, "transmissibility_id": same}).json()
    assert not any("set-ups" in w for w in quiet["warnings"])
    alone = client.post("/api/calibrate/hand", json=body).json()  # no transmissibility predicted
    assert not any("set-ups" in w for w in alone["warnings"])
