"""Compare gloves and subjects: subject medians with IQR, ISO 10819 across projects (issue 15)."""

import numpy as np
import pytest
from webtools import model_spectrum, post_file, upload_json

from app.io import read_spectrum
from app.physics import Spectrum
from app.screen.population import demo_subject_paths

F = np.geomspace(10.0, 500.0, 40)


def subject(scale: float, phase_deg: float, name: str, freq_hz=F) -> Spectrum:
    values = scale * (1 + freq_hz / 100) ** -1 * np.exp(1j * np.deg2rad(phase_deg))
    return Spectrum(freq_hz, values, "apparent_mass", name=name)


def test_group_of_five_subjects_has_the_closed_form_quartiles(client):
    ids = [
        upload_json(client, subject(a, -10.0 * a, ""), name=f"S{a}")["id"] for a in (3, 1, 5, 2, 4)
    ]
    r = client.post("/api/compare/group", json={"datasets": ids})
    assert r.status_code == 200, r.text
    g = r.json()
    assert g["members"] == ["S3", "S1", "S5", "S2", "S4"] and g["quantity"] == "apparent_mass"
    np.testing.assert_allclose(g["frequency_hz"], F)
    shape = (1 + F / 100) ** -1
    # moduli 1..5 x shape: median 3, quartiles 2 and 4 (numpy's linear rule on 5 values)
    np.testing.assert_allclose(g["median"]["magnitude"], 3 * shape, rtol=1e-9)
    np.testing.assert_allclose(g["q1"]["magnitude"], 2 * shape, rtol=1e-9)
    np.testing.assert_allclose(g["q3"]["magnitude"], 4 * shape, rtol=1e-9)
    # phases -10..-50 deg: median -30, q1 -40, q3 -20
    np.testing.assert_allclose(g["median"]["phase_deg"], -30.0, atol=1e-9)
    np.testing.assert_allclose(g["q1"]["phase_deg"], -40.0, atol=1e-9)
    np.testing.assert_allclose(g["q3"]["phase_deg"], -20.0, atol=1e-9)


def test_group_phase_near_180_is_not_split(client):
    # phases 175, 179, -179 (= 181), -177 (= 183), -175 (= 185): median 181 deg, not ~0
    ids = [
        upload_json(client, subject(1.0, p, ""), name=f"P{p}")["id"]
        for p in (175, 179, -179, -177, -175)
    ]
    g = client.post("/api/compare/group", json={"datasets": ids}).json()
    median = np.asarray(g["median"]["phase_deg"])
    np.testing.assert_allclose(np.mod(median, 360.0), 181.0, atol=1e-6)
    assert np.all(np.asarray(g["q1"]["phase_deg"]) <= median + 1e-9)
    assert np.all(median <= np.asarray(g["q3"]["phase_deg"]) + 1e-9)
    np.testing.assert_allclose(np.asarray(g["q3"]["phase_deg"]) - g["q1"]["phase_deg"], 4.0)


def test_demo_subjects_group_is_the_median_of_the_fourteen_files(client):
    g = client.post("/api/compare/group", json={}).json()
    spectra = [read_spectrum(p, "apparent_mass") for p in demo_subject_paths()]
    assert len(g["members"]) == len(spectra) == 14
    f = np.asarray(g["frequency_hz"])
    # the subjects share one grid: the median is the plain per-frequency median of the files
    assert all(np.array_equal(s.freq_hz, spectra[0].freq_hz) for s in spectra)
    inside = np.isin(spectra[0].freq_hz, f)
    mags = np.stack([np.abs(s.values)[inside] for s in spectra])
    np.testing.assert_allclose(g["median"]["magnitude"], np.median(mags, axis=0), rtol=1e-9)
    q1, q3 = np.asarray(g["q1"]["magnitude"]), np.asarray(g["q3"]["magnitude"])
    np.testing.assert_allclose(q1, np.percentile(mags, 25, axis=0), rtol=1e-9)
    np.testing.assert_allclose(q3, np.percentile(mags, 75, axis=0), rtol=1e-9)
    assert np.all(q1 < q3)  # 14 different hands


def test_group_warns_when_the_datasets_were_measured_differently(client):
    # as glovelab convert --median: the subject may differ, push force and direction may not
    rows = "".join(f"{f!r},{1.0 / (1 + f / 100)!r},{-0.2 / (1 + f / 100)!r}\n" for f in F.tolist())
    content = f"frequency_hz,real,imag\n{rows}".encode()

    def upload(name, header, **form):
        r = post_file(client, header.encode() + content, filename=f"{name}.csv", name=name, **form)
        assert r.status_code == 201, r.text
        return r.json()["id"]

    a = upload("a", "# push_force_n: 10\n# direction: z_h\n# subject: S1\n")
    b = upload("b", "# direction: z_h\n", push_force_n="10 N", subject="S2")
    c = upload("c", "# push_force_n: 50\n# direction: x_h\n")
    same = client.post("/api/compare/group", json={"datasets": [a, b]}).json()
    assert same["warnings"] == []
    g = client.post("/api/compare/group", json={"datasets": [a, b, c]}).json()
    assert g["warnings"] == [
        "push_force_n differs among the spectra (a: 10 N, b: 10 N, c: 50 N): the median mixes "
        "different test conditions",
        "direction differs among the spectra (a: z_h, b: z_h, c: x_h): the median mixes "
        "different test conditions",
    ]
    np.testing.assert_allclose(g["median"]["magnitude"], np.abs(1 - 0.2j) / (1 + F / 100))
    assert client.post("/api/compare/group", json={}).json()["warnings"] == []  # demo: unstated


def test_group_refusals(client):
    a = upload_json(client, subject(1.0, 0.0, "a"))["id"]
    k = upload_json(client, model_spectrum("dynamic_stiffness", F))["id"]
    r = client.post("/api/compare/group", json={"datasets": [a, k]})
    assert r.status_code == 422 and "different quantities" in r.json()["detail"]
    assert client.post("/api/compare/group", json={"datasets": [a]}).status_code == 422
    r = client.post("/api/compare/group", json={"datasets": [a, "missing"]})
    assert r.status_code == 404 and "datasets[1]" in r.json()["detail"]
    far = upload_json(client, subject(1.0, 0.0, "far", np.geomspace(1000.0, 2000.0, 10)))["id"]
    r = client.post("/api/compare/group", json={"datasets": [a, far]})
    assert r.status_code == 422 and "share no frequency range" in r.json()["detail"]


def project(client, name, parameters, datasets=None, extensions=()):
    body = {"name": name, "datasets": datasets or {}, "parameters": parameters,
            "extensions": list(extensions)}  # fmt: skip
    r = client.post("/api/projects", json=body)
    assert r.status_code == 201, r.text
    return r.json()["id"]


@pytest.mark.parametrize("rule", ["iso10819_2013", "wh_weighted"])
def test_iso_table_across_gloves_agrees_with_predict(client, rule):
    demo = {q: s["id"] for q, s in client.post("/api/datasets/demo").json()["datasets"].items()}
    stiff = project(client, "stiff", {"k4": 2.0e5, "c4": 50.0}, demo)
    soft = project(client, "soft", {"k4": 800.0})
    r = client.post("/api/compare/iso", json={"projects": [stiff, soft], "rule": rule})
    assert r.status_code == 200, r.text
    rows = r.json()["rows"]
    assert [row["name"] for row in rows] == ["stiff", "soft"] and r.json()["rule"] == rule
    for row, params, datasets in ((rows[0], {"k4": 2.0e5, "c4": 50.0}, demo),
                                  (rows[1], {"k4": 800.0}, {})):  # fmt: skip
        body = {"parameters": params, "datasets": datasets, "rule": rule}
        predicted = client.post("/api/predict", json=body).json()
        assert row["model"]["tr_m"] == pytest.approx(predicted["iso10819"]["tr_m"], rel=1e-12)
        assert row["model"]["tr_h"] == pytest.approx(predicted["iso10819"]["tr_h"], rel=1e-12)
        measured = predicted["iso10819_measured"]
        assert (row["measured"] is None) == (measured is None)
        if measured:
            assert row["measured"]["tr_m"] == pytest.approx(measured["tr_m"], rel=1e-12)
    # a near-rigid glove passes vibration through: TR near 1; a soft one isolates the high band
    assert rows[0]["model"]["tr_m"] == pytest.approx(1.0, abs=0.05)
    assert rows[1]["model"]["tr_h"] < 0.6 < rows[0]["model"]["tr_h"]
    assert rows[0]["measured"] is not None and rows[1]["measured"] is None


def test_iso_table_refusals(client):
    r = client.post("/api/compare/iso", json={"projects": ["nope"]})
    assert r.status_code == 404 and "projects[0]" in r.json()["detail"]
    assert client.post("/api/compare/iso", json={"projects": []}).status_code == 422
    bad = project(client, "bad", {"k4": 1e3}, extensions=["no_such_effect"])
    r = client.post("/api/compare/iso", json={"projects": [bad]})
    assert r.status_code == 422 and "no_such_effect" in r.json()["detail"]
