"""Magnitude-only spectra over REST: uploaded, previewed, stored, predicted against and grouped
without a phase (an ISO 10819 transmissibility table, a modulus read off a curve)."""

import numpy as np
import pytest
from webtools import model_spectrum, post_file, upload_json

F = np.geomspace(10.0, 1500.0, 60)


def _table(quantity: str, params=None) -> bytes:
    """A magnitude-only CSV of the paper model's `quantity` (no phase column)."""
    s = model_spectrum(quantity, F, params)
    rows = "\n".join(f"{float(f)!r},{float(m)!r}" for f, m in zip(F, s.magnitude, strict=True))
    return f"Frequency (Hz),Magnitude\n{rows}\n".encode()


def test_a_magnitude_only_table_is_previewed_stored_and_served_without_a_phase(client):
    table = _table("transmissibility")
    preview = post_file(client, table, "transmissibility", "iso.csv", "/api/datasets/preview")
    assert preview.status_code == 200, preview.text
    rows = preview.json()["first_rows"]
    assert rows["real"] is rows["imag"] is rows["phase_deg"] is None
    assert rows["magnitude"][0] == pytest.approx(model_spectrum("transmissibility", F).magnitude[0])
    r = post_file(client, table, "transmissibility", "iso.csv")
    assert r.status_code == 201, r.text
    detail = client.get(f"/api/datasets/{r.json()['id']}").json()
    assert detail["phase_known"] is False
    assert detail["real"] is detail["imag"] is detail["phase_deg"] is None
    np.testing.assert_allclose(detail["magnitude"], model_spectrum("transmissibility", F).magnitude)
    # JSON with a magnitude alone is the same data
    again = client.post(
        "/api/datasets",
        json={"quantity": "transmissibility", "frequency_hz": F.tolist(),
              "magnitude": detail["magnitude"]},
    )  # fmt: skip
    assert again.status_code == 201, again.text
    assert again.json()["data_sha256"] == r.json()["data_sha256"]


def test_prediction_against_moduli_and_no_impedance_form_without_a_phase(client):
    truth = {"k1": 3000.0, "c4": 6.0}
    am = post_file(client, _table("apparent_mass", truth), "apparent_mass", "am.csv").json()
    ks = upload_json(client, model_spectrum("dynamic_stiffness", F, truth))
    tr = post_file(client, _table("transmissibility", truth), "transmissibility", "tr.csv").json()
    ids = {"apparent_mass": am["id"], "dynamic_stiffness": ks["id"], "transmissibility": tr["id"]}
    out = client.post("/api/predict", json={"parameters": truth, "datasets": ids})
    assert out.status_code == 200, out.text
    out = out.json()
    # the model's moduli equal the data's: zero error, though the phases were never given
    for q, err in out["errors"].items():
        assert err["model_rms_relative"] < 1e-12, q
    assert out["impedance_transmissibility"] is None
    assert any("apparent mass came without a phase" in w for w in out["warnings"])
    assert out["residuals"]["transmissibility"]["phase"] is None
    assert out["residuals"]["dynamic_stiffness"]["phase"] is not None
    # measured ISO 10819 rating from the moduli, as from the complex values
    assert out["iso10819_measured"]["tr_m"] == pytest.approx(out["iso10819"]["tr_m"], rel=1e-3)
    off = client.post("/api/predict", json={"datasets": ids}).json()["errors"]
    assert off["transmissibility"]["model_rms_relative"] > 0.01


def test_a_group_with_a_magnitude_only_member_has_no_phase(client):
    ids = [
        post_file(client, _table("apparent_mass", {"k1": k1}), "apparent_mass", f"s{i}.csv").json()[
            "id"
        ]
        for i, k1 in enumerate((2500.0, 3000.0))
    ] + [upload_json(client, model_spectrum("apparent_mass", F, {"k1": 3500.0}))["id"]]
    g = client.post("/api/compare/group", json={"datasets": ids})
    assert g.status_code == 200, g.text
    g = g.json()
    assert g["median"]["phase_deg"] is None and g["q1"]["phase_deg"] is None
    moduli = [model_spectrum("apparent_mass", F, {"k1": k}).magnitude for k in (2500, 3e3, 3500)]
    np.testing.assert_allclose(g["median"]["magnitude"], np.median(moduli, axis=0), rtol=1e-9)
