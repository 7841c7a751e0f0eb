"""The page as a workbench: what a parameter drives stays in view, fine slider control, the fit
table, the diagnosis card (issue 15)."""

from __future__ import annotations

import math

import pytest
from e2e_helpers import import_file, open_app

pytestmark = pytest.mark.e2e

QUANTITIES = ("apparent_mass", "dynamic_stiffness", "transmissibility")


def load_demo(page) -> None:
    page.click("#load-demo")
    for q in QUANTITIES:
        page.wait_for_function(
            "([d, u]) => (document.getElementById(d).data || []).some((t) => t.uid === u)",
            arg=[f"plot-{q}", "measured-mag"],
        )


def intersects_viewport(page, selector: str) -> bool:
    box = page.locator(selector).bounding_box()
    view = page.viewport_size
    return (
        box is not None
        and box["y"] < view["height"]
        and box["y"] + box["height"] > 0
        and box["x"] < view["width"]
        and box["x"] + box["width"] > 0
    )


@pytest.mark.parametrize(("width", "height"), [(1440, 900), (1024, 768)])
def test_tr_plot_stays_in_view_while_k4_moves(page_at, server, width, height):
    pytest.importorskip("app.demo", reason="needs the demo datasets")
    page = page_at(width, height)
    open_app(page, server)
    load_demo(page)
    slider = page.locator("input[type=range][name=k4]")
    # from the top of the page and after scrolling down to the last plot
    for scroll in (0, 10_000):
        page.evaluate("y => window.scrollTo(0, y)", scroll)
        page.locator("#load-demo").focus()
        slider.focus()
        assert page.evaluate("document.activeElement.name") == "k4"
        assert intersects_viewport(page, "#plot-transmissibility"), scroll
        assert intersects_viewport(page, "input[type=range][name=k4]"), scroll
        before = page.locator("#value-k4").input_value()
        for _ in range(5):
            page.keyboard.press("ArrowRight")
        assert page.locator("#value-k4").input_value() != before
        assert intersects_viewport(page, "#plot-transmissibility"), "while it moves"
        assert intersects_viewport(page, "input[type=range][name=k4]")
    # a wide slider track: at least 250 px (was 128 px)
    assert slider.bounding_box()["width"] >= 250


def test_phone_shows_data_and_actions_before_plots(page_at, server):
    page = page_at(390, 844)
    open_app(page, server)
    assert page.evaluate("document.documentElement.scrollWidth") <= 390
    top = {
        sel: page.locator(sel).bounding_box()["y"]
        for sel in ("#data-panel", "#calibrate-hand", "#diagnose", "#plot-transmissibility",
                    "#param-panel")
    }  # fmt: skip
    assert top["#data-panel"] < top["#plot-transmissibility"]
    assert top["#calibrate-hand"] < top["#plot-transmissibility"]
    assert top["#diagnose"] < top["#plot-transmissibility"]
    assert top["#param-panel"] > top["#plot-transmissibility"]  # the parameters with the plots
    # the progress bar is hidden until a diagnosis runs
    assert page.locator("#diagnosis-progress-row").is_hidden()


def test_fine_slider_steps_and_out_of_range_typing(page, server):
    open_app(page, server)
    slider = page.locator("input[type=range][name=k4]")
    step = float(slider.get_attribute("step"))
    k4 = float(page.locator("#value-k4").input_value())
    slider.focus()
    page.keyboard.press("Shift+ArrowRight")
    fine = float(page.locator("#value-k4").input_value())
    # Shift: one tenth of a step, in log10 units for the logarithmic k4
    assert math.log10(fine) - math.log10(k4) == pytest.approx(step / 10, abs=1e-5)  # 6 digits shown
    page.keyboard.press("ArrowRight")
    coarse = float(page.locator("#value-k4").input_value())
    # without Shift: a whole step (from the slider's position, the step grid nearest the value)
    assert math.log10(coarse) - math.log10(fine) == pytest.approx(step, abs=step / 2 + 1e-5)
    # a typed value outside the range is refused with a message, not clamped
    spec_max = float(page.locator("#value-k4").get_attribute("max"))
    page.fill("#value-k4", str(spec_max * 10))
    page.locator("#value-k4").press("Enter")
    note = page.locator("#note-k4")
    note.wait_for(state="visible")
    assert "above the range" in note.inner_text()
    assert float(slider.input_value()) == pytest.approx(math.log10(coarse), abs=step)
    # a value in range clears it
    page.fill("#value-k4", "2000")
    page.locator("#value-k4").press("Enter")
    assert note.is_hidden()
    assert float(slider.input_value()) == pytest.approx(math.log10(2000), abs=step / 2)


#: JS: draw the transmissibility figure of plots.js with crowded mismatch bands into a fresh div
#: `width` px wide; return the label boxes, the plot area's top and the x-axis range.
CROWDED_BANDS = """async (width) => {
  const { figure, PLOT_CONFIG } = await import("/static/js/plots.js");
  const f = Array.from({ length: 200 }, (_, i) => 10 * 150 ** (i / 199));  // 10-1500 Hz
  const c = { real: f.map(() => 1), imag: f.map(() => 0), magnitude: f.map((x) => 1 + 100 / x),
              phase_deg: f.map(() => 0) };
  const bands = [];
  for (const [lo, hi] of [[12, 15], [14, 18], [16, 20], [30, 40], [32, 38], [35, 45], [300, 900],
                          [800, 5000], [1000, 1200], [1100, 1500]]) {
    for (const kind of ["magnitude_under", "phase"]) {
      bands.push({ quantity: "transmissibility", f_low_hz: lo, f_high_hz: hi, kind, size: 0.2,
                   significance: 5 });
    }
  }
  bands.push({ quantity: "transmissibility", f_low_hz: 50, f_high_hz: 60, kind: "magnitude_over",
               size: 0.2, significance: 5 });
  const div = document.createElement("div");
  div.style.width = `${width}px`;
  document.body.prepend(div);
  const fig = figure("transmissibility", { frequency_hz: f, model: { transmissibility: c } },
                     { mismatches: bands }, width - 76);
  await Plotly.newPlot(div, fig.data, fig.layout, { ...PLOT_CONFIG, responsive: false });
  const boxes = [...div.querySelectorAll("g.annotation")].map((g) => {
    const r = g.getBoundingClientRect();
    return [r.left, r.top, r.right, r.bottom];
  });
  const top = div.getBoundingClientRect().top + div._fullLayout._size.t;
  const out = { boxes, top, range: div._fullLayout.xaxis.range, n: fig.layout.annotations.length,
                left: div.getBoundingClientRect().left, right: div.getBoundingClientRect().right };
  Plotly.purge(div);
  div.remove();
  return out;
}"""


@pytest.mark.parametrize("width", [340, 900])
def test_band_labels_never_overlap_each_other_or_the_curves(page, server, width):
    open_app(page, server)
    out = page.evaluate(CROWDED_BANDS, width)
    boxes = out["boxes"]
    assert len(boxes) == out["n"] == 11  # one label per band, every band labelled
    for i, a in enumerate(boxes):
        assert a[2] - a[0] > 10 and a[3] - a[1] > 5, a
        # above the plot area (where the curves are), inside the figure
        assert a[3] <= out["top"] + 0.5, (a, out["top"])
        assert a[0] >= out["left"] - 0.5 and a[2] <= out["right"] + 0.5, a
        for b in boxes[i + 1 :]:
            across = min(a[2], b[2]) - max(a[0], b[0])
            down = min(a[3], b[3]) - max(a[1], b[1])
            assert not (across > 0 and down > 0), (a, b)
    # a band reaching 5 kHz does not stretch the axis beyond the data (10-1500 Hz)
    assert out["range"] == pytest.approx([1.0, math.log10(1500)], abs=1e-6)


def test_fit_table_after_calibration(page, server, spectrum_files):
    import httpx

    open_app(page, server)
    for q in QUANTITIES:
        import_file(page, q, spectrum_files[q])
        page.wait_for_function("q => document.getElementById(`dataset-${q}`).value !== ''", arg=q)
    page.click("#calibrate-hand")
    section = page.locator("#calibration-hand")
    section.wait_for(timeout=180_000)
    am_id = page.locator("#dataset-apparent_mass").input_value()
    reference = httpx.post(
        f"{server}/api/calibrate/hand", json={"dataset_id": am_id, "parameters": {}}, timeout=180
    ).json()
    free = {n: p for n, p in reference["parameters"].items() if p["free"]}
    rows = section.locator("table.fitted tbody tr")
    assert rows.count() == len(free)
    for i in range(rows.count()):
        row = rows.nth(i)
        name = row.get_attribute("data-name")
        p = free[name]
        cells = row.locator("td").all_inner_texts()
        assert float(cells[1]) == pytest.approx(p["value"], rel=1e-3), name
        if p["stderr"] is not None:
            assert float(cells[2]) == pytest.approx(p["stderr"], rel=0.06), name
        if p["ci95"] and None not in p["ci95"]:
            lo, hi = (float(x) for x in cells[3].split("\n")[0].split("–"))
            assert (lo, hi) == pytest.approx(p["ci95"], rel=6e-3), name
            assert p["interval_method"] in cells[3]
        assert ("at a bound" in cells[0]) == p["at_bound"]
        assert ("not identifiable" in cells[0]) == (p["identifiable"] is False)
    fit = reference["fit"]
    stats = {
        k: section.locator(f"dd[data-stat={k}]").inner_text() for k in ("chi2", "aic", "bic", "n")
    }
    assert float(stats["aic"]) == pytest.approx(fit["aic"], rel=1e-3)
    assert float(stats["bic"]) == pytest.approx(fit["bic"], rel=1e-3)
    assert int(stats["n"]) == fit["n_points"]
    if fit["chi2_reduced"] is not None:
        assert float(stats["chi2"]) == pytest.approx(fit["chi2_reduced"], rel=1e-2)
    # the correlation heat-map: the API's matrix, unit diagonal, symmetric
    # (by name: the page lists the free parameters in its own order)
    order = reference["correlation"]["order"]
    matrix = reference["correlation"]["matrix"]
    r_ref = {(a, b): matrix[i][j] for i, a in enumerate(order) for j, b in enumerate(order)}
    names = section.locator("table.correlation thead th.sym").all_inner_texts()
    assert sorted(names) == sorted(order)
    rows = section.locator("table.correlation tbody tr")
    shown = [
        [
            float(r)
            for r in rows.nth(i).locator("td").evaluate_all("ts => ts.map((t) => t.dataset.r)")
        ]
        for i in range(len(names))
    ]
    for i, a in enumerate(names):
        assert shown[i][i] == pytest.approx(1.0, abs=1e-9)
        for j, b in enumerate(names):
            assert shown[i][j] == pytest.approx(shown[j][i], abs=1e-12)  # symmetric
            if r_ref[a, b] is not None:
                assert shown[i][j] == pytest.approx(r_ref[a, b], abs=2e-3), (a, b)
    # the sliders show their offset from the calibrated value once moved
    page.fill("#value-k1", str(float(page.locator("#value-k1").input_value()) * 1.1))
    page.locator("#value-k1").press("Enter")
    assert page.locator(".param[data-name=k1] .offset").inner_text().startswith("+10 %")


def test_residual_panels_show_the_servers_normalised_residuals(page, server):
    import httpx
    import numpy as np
    from scipy.ndimage import median_filter

    from app.diagnose.noise import FLOOR_MAGNITUDE, FLOOR_PHASE

    pytest.importorskip("app.demo", reason="needs the demo datasets")
    open_app(page, server)
    load_demo(page)
    for q in QUANTITIES:
        page.wait_for_function(
            "d => (document.getElementById(d).data || []).some((t) => t.uid === 'residual-mag')",
            arg=f"plot-{q}",
        )
        trace = page.evaluate(
            """d => document.getElementById(d).data
                 .filter((x) => x.uid.startsWith("residual"))
                 .map((x) => [x.uid, Array.from(x.x), Array.from(x.y)])""",
            f"plot-{q}",
        )
        shown = {uid: (np.array(x), np.array(y)) for uid, x, y in trace}
        data = httpx.get(f"{server}/api/datasets/{page.locator(f'#dataset-{q}').input_value()}")
        data = data.json()
        assert data["std"], "the demo data carry a std column"
        f = np.array(data["frequency_hz"])
        measured = np.array(data["real"]) + 1j * np.array(data["imag"])
        model = httpx.post(f"{server}/api/predict", json={"frequency_hz": f.tolist()}).json()
        model = np.array(model["model"][q]["real"]) + 1j * np.array(model["model"][q]["imag"])
        # independent reference: ln(model / measured) per relative noise std / (|m| sqrt 2),
        # a value below 0.6 of the running median of its 41 neighbours raised to it (a std
        # from few repeats scatters; docs/diagnosis.md), the column not below the scatter
        rel = np.array(data["std"]) / np.abs(measured) / np.sqrt(2)
        local = median_filter(rel, size=41, mode="nearest")
        rel = np.where(rel < 0.6 * local, local, rel)
        ratio = np.log(model / measured)
        np.testing.assert_allclose(shown["residual-mag"][0], f)
        np.testing.assert_allclose(
            shown["residual-mag"][1], ratio.real / np.maximum(rel, FLOOR_MAGNITUDE), rtol=1e-6
        )
        np.testing.assert_allclose(
            shown["residual-phase"][1], ratio.imag / np.maximum(rel, FLOOR_PHASE), rtol=1e-6
        )
        # the +-2 sigma band of the residual panel
        band = page.evaluate(
            "d => document.getElementById(d).layout.shapes.filter((s) => s.yref === 'y3')"
            ".map((s) => [s.y0, s.y1])",
            f"plot-{q}",
        )
        assert [-2, 2] in band


def test_calibration_options_reach_the_fit(page, server):
    import httpx

    pytest.importorskip("app.demo", reason="needs the demo datasets")
    open_app(page, server)
    load_demo(page)
    am_id = page.locator("#dataset-apparent_mass").input_value()
    tr_id = page.locator("#dataset-transmissibility").input_value()
    # the ticked defaults are the API's default free parameters
    default = httpx.post(
        f"{server}/api/calibrate/hand", json={"dataset_id": am_id, "starts": 1}, timeout=120
    ).json()
    ticked = page.locator("input[name=free-hand]:checked").evaluate_all(
        "xs => xs.map((x) => x.value)"
    )
    assert sorted(ticked) == sorted(n for n, p in default["parameters"].items() if p["free"])
    # a bad bound is refused in the page, naming the item
    page.click("#calibration-options summary")
    page.fill("#cal-bounds", "k1=2000:1000")
    page.click("#calibrate-hand")
    assert "k1=2000:1000" in page.locator("#cal-options-error").inner_text()
    # band, free parameters, bounds, starts and a joint fit with the transmissibility
    page.fill("#cal-band-lo", "10")
    page.fill("#cal-band-hi", "300")
    page.uncheck("#free-hand-k2")
    page.uncheck("#free-hand-c2")
    page.fill("#cal-bounds", "k1=1000:2000")
    page.fill("#cal-starts", "2")
    page.check("#cal-joint")
    page.fill("#cal-weight", "0.5")
    page.click("#calibrate-hand")
    section = page.locator("#calibration-hand")
    section.wait_for(timeout=180_000)
    assert page.locator("#cal-options-error").is_hidden()
    names = section.locator("table.fitted tbody tr").evaluate_all(
        "rows => rows.map((r) => r.dataset.name)"
    )
    assert "k2" not in names and "c2" not in names and "k1" in names
    body = {
        "dataset_id": am_id,
        "parameters": {},
        "band_hz": [10, 300],
        "objective": "default",
        "free": [n for n in ticked if n not in ("k2", "c2")],
        "starts": 2,
        "bounds": {"k1": [1000, 2000]},
        "transmissibility_id": tr_id,
        "weight_transmissibility": 0.5,
    }
    reference = httpx.post(f"{server}/api/calibrate/hand", json=body, timeout=180).json()
    assert reference["fit"]["band_hz"]["apparent_mass"] == [10, 300]
    assert "transmissibility" in reference["fit"]["rms_relative_error_by_quantity"]
    k1 = reference["parameters"]["k1"]["value"]
    assert 1000 <= k1 <= 2000
    assert float(page.locator("#value-k1").input_value()) == pytest.approx(k1, rel=1e-4)


def set_value(page, name: str, value: float) -> None:
    page.fill(f"#value-{name}", str(value))
    page.locator(f"#value-{name}").press("Enter")


def test_undo_redo_and_unsaved_marker(page, server):
    open_app(page, server)
    assert page.locator("#unsaved").is_hidden()
    assert page.locator("#undo").is_disabled()
    k1 = float(page.locator("#value-k1").input_value())
    k4 = float(page.locator("#value-k4").input_value())
    set_value(page, "k1", 4321)
    page.wait_for_timeout(600)  # one history step per pause
    set_value(page, "k4", 2500)
    page.wait_for_timeout(600)
    assert page.locator("#unsaved").is_visible()
    assert page.title().startswith("• ")
    # a run of slider key presses is one step
    page.locator("input[type=range][name=c4]").focus()
    c4 = float(page.locator("#value-c4").input_value())
    for _ in range(5):
        page.keyboard.press("ArrowRight")
    page.wait_for_timeout(600)
    page.click("#undo")
    assert float(page.locator("#value-c4").input_value()) == pytest.approx(c4)
    assert float(page.locator("#value-k4").input_value()) == pytest.approx(2500)
    page.click("#undo")
    assert float(page.locator("#value-k4").input_value()) == pytest.approx(k4)
    assert float(page.locator("#value-k1").input_value()) == pytest.approx(4321)
    page.click("#undo")
    assert float(page.locator("#value-k1").input_value()) == pytest.approx(k1)
    assert page.locator("#undo").is_disabled()
    page.click("#redo")
    assert float(page.locator("#value-k1").input_value()) == pytest.approx(4321)
    # the reset to defaults is undoable as well
    page.click("#reset-defaults")
    assert float(page.locator("#value-k1").input_value()) == pytest.approx(k1)
    page.click("#undo")
    assert float(page.locator("#value-k1").input_value()) == pytest.approx(4321)
    # leaving with unsaved changes asks first
    dialogs = []
    page.on("dialog", lambda d: (dialogs.append(d.type), d.accept()))
    page.close(run_before_unload=True)
    page.wait_for_event("close")
    assert dialogs == ["beforeunload"]


def test_saving_clears_the_unsaved_marker(page, server):
    open_app(page, server)
    set_value(page, "k1", 3333)
    assert page.locator("#unsaved").is_visible()
    page.fill("#project-name", "marker test")
    page.click("#project-save")
    page.locator("#unsaved").wait_for(state="hidden")
    assert not page.title().startswith("•")


def test_demo_diagnosis_card_adopt_and_undo(page, server):
    import httpx

    pytest.importorskip("app.demo", reason="needs the demo datasets")
    open_app(page, server)
    load_demo(page)
    page.click("#diagnose")
    assert page.locator("#diagnosis-stage").is_visible()
    page.wait_for_function(
        """() => document.getElementById("diagnosis-headline")
                 || document.getElementById("diagnosis-stage").textContent === "failed" """,
        timeout=400_000,
    )
    job_id = page.locator("#diagnosis-card").get_attribute("data-job-id")
    result = httpx.get(f"{server}/api/jobs/{job_id}").json()["result"]
    card = page.locator("#diagnosis-finding")
    assert card.locator(".finding").get_attribute("data-verdict") == result["verdict"]
    if not result["left_out"]:
        pytest.skip(f"the demo diagnosis names no physics ({result['verdict']})")
    # every named effect with its probability and its fitted parameters with their intervals
    for effect in result["left_out"]:
        item = card.locator(f"li[data-effect={effect['effect']}]")
        text = item.inner_text()
        assert effect["title"] in text and f"{100 * effect['probability']:.3g} %" in text
        for name, ci in (effect["evidence"].get("parameter_ci95") or {}).items():
            if ci and None not in ci and name in effect["parameters"]:
                assert f"{name} = " in text and "95 %:" in text
    # the attribution names where the named physics lies (its stage), never a contradiction
    places = {e["evidence"].get("applies_to") for e in result["left_out"]} - {None}
    if places:
        attribution = card.locator("#diagnosis-attribution").inner_text()
        words = {"hand": "the hand", "glove": "the glove", "coupling": "the coupling"}
        assert all(words[p] in attribution for p in places), attribution
    # adopt, shown as adopted, then undone
    top = result["left_out"][0]
    page.click("#adopt-improved")
    assert page.locator(f"#ext-{top['effect']}").is_checked()
    assert page.locator("#adopt-improved").inner_text().startswith("Adopted")
    assert page.locator("#adopt-note").is_visible()
    page.click("#undo-adopt")
    assert not page.locator(f"#ext-{top['effect']}").is_checked()
    assert page.locator("#adopt-improved").is_enabled()
    assert page.locator("#adopt-note").is_hidden()


#: JS: `describeDiagnosis` of a result naming nothing, with one feature seen in three bands (its
#: magnitude and phase), another in one band and one weighed set; returns the unexplained list
#: items' texts and the headings.
UNEXPLAINED = """async () => {
  const { describeDiagnosis } = await import("/static/js/diagnosis.js");
  const resonance = "a resonance near 466 Hz (Q about 2.7) in the transmissibility";
  const gain = "a gain offset in the transmissibility at 20-48 Hz: the measurement is 1 % above";
  const u = (lo, hi, kind, significance, description) => ({
    quantity: "transmissibility", f_low_hz: lo, f_high_hz: hi, kind, size: 0.1, significance,
    shape: "resonance", description });
  const result = { verdict: "unexplained", left_out: [], mismatches: [],
    alternatives: [{ effects: ["sensor_delay"], delta_bic: -9.8, probability: 0.95 }],
    limitations: [], unexplained: [u(456, 800, "phase", 41.4, resonance),
      u(20, 48, "phase", 5.5, gain), u(360, 716, "magnitude_under", 28.1, resonance),
      u(288, 452, "phase", 19.5, resonance)] };
  const root = describeDiagnosis(result, () => null);
  const texts = (selector) => [...root.querySelectorAll(selector)].map((n) => n.textContent);
  return { items: texts("#diagnosis-unexplained li"), headings: texts("h3") };
}"""


def test_unexplained_features_are_listed_once_with_their_bands(page, server):
    open_app(page, server)
    shown = page.evaluate(UNEXPLAINED)
    items = shown["items"]
    assert len(items) == 2, items
    assert items[0].startswith("A resonance near 466 Hz (Q about 2.7) in the transmissibility")
    assert "bands 456–800 Hz, 360–716 Hz, 288–452 Hz; up to 41 σ" in items[0]
    assert items[1].startswith("A gain offset in the transmissibility at 20-48 Hz")
    assert items[1].endswith("(20–48 Hz; 5.5 σ).")
    # nothing named: the weighed sets are not offered as alternatives to an explanation
    assert "Weighed, but none passed the acceptance rules" in shown["headings"]
    assert "Alternatives that come close" not in shown["headings"]


def test_iso_rule_is_named_and_switchable(page, server):
    import httpx

    open_app(page, server)
    assert "ISO 10819:2013" in page.locator("#iso-rule").inner_text()
    assert page.locator("#iso-model th").inner_text() == "Default model"
    freq_hz = page.evaluate(
        """() => Array.from(document.getElementById("plot-transmissibility").data
                 .find((t) => t.uid === "model-mag").x)"""
    )
    page.select_option("#iso-rule-select", "wh_weighted")
    page.wait_for_function("document.getElementById('iso-rule').textContent.includes('Wh')")
    body = {"frequency_hz": freq_hz, "rule": "wh_weighted"}
    reference = httpx.post(f"{server}/api/predict", json=body).json()["iso10819"]
    assert reference["rule"] == "wh_weighted"
    shown = float(page.locator("#iso-model-trm").inner_text())
    assert shown == pytest.approx(reference["tr_m"], rel=5e-3)
    set_value(page, "k4", 2500)
    page.wait_for_function("document.querySelector('#iso-model th').textContent === 'Model'")


def test_html_report_is_self_contained_and_csv_carries_residuals(page, server):
    import re
    from pathlib import Path

    pytest.importorskip("app.demo", reason="needs the demo datasets")
    open_app(page, server)
    load_demo(page)
    page.fill("#project-name", "glove B")
    with page.expect_download() as info:
        page.click("#download-report")
    html = Path(info.value.path()).read_text()
    assert info.value.suggested_filename == "glovelab-report.html"
    # self-contained: figures as data URLs, no link or source off the file
    images = re.findall(r'<img alt="([^"]+)" src="([^"]{0,40})', html)
    assert len(images) == 3 and all(src.startswith("data:image/png;base64,") for _, src in images)
    assert any(alt.startswith("Transmissibility to the palm · glove B") for alt, _ in images)
    assert not re.search(r"""(src|href)=["']?(https?:)?//""", html)
    for q in QUANTITIES:
        name = page.locator(f"#dataset-{q} option:checked").inner_text().split(" · ")[0]
        assert name in html
    assert page.locator("#iso-model-trm").inner_text() in html
    assert "<td>k4</td>" in html
    # the results CSV: ISO numbers and the residuals at the measured frequencies
    with page.expect_download() as info:
        page.click("#download-csv")
    text = Path(info.value.path()).read_text()
    assert "# iso10819 model: rule=iso10819_2013 TR_M=" in text
    rows = [line.split(",") for line in text.splitlines() if line.startswith("residual_sigma,")]
    assert {r[1] for r in rows} == set(QUANTITIES)
    assert all(len(r) == 7 and float(r[2]) > 0 for r in rows)


def test_compare_with_a_saved_project_overlays_its_model(page, server):
    import httpx

    open_app(page, server)
    set_value(page, "k4", 5000)
    page.fill("#project-name", "stiff glove")
    page.click("#project-save")
    page.wait_for_url(lambda url: "project=" in url)
    project_id = page.url.split("project=")[1]
    set_value(page, "k4", 800)
    page.wait_for_selector(f"#compare-with option[value='project:{project_id}']", state="attached")
    page.select_option("#compare-with", f"project:{project_id}")
    page.wait_for_function(
        "(document.getElementById('plot-transmissibility').data || [])"
        ".some((t) => t.uid === 'comparison-mag')"
    )
    trace = page.evaluate(
        """() => { const t = document.getElementById("plot-transmissibility").data
                     .find((x) => x.uid === "comparison-mag");
                   return [Array.from(t.x), Array.from(t.y), t.name]; }"""
    )
    freq, shown, name = trace
    assert "stiff glove" in name
    reference = httpx.post(
        f"{server}/api/predict", json={"parameters": {"k4": 5000}, "frequency_hz": freq}
    ).json()["model"]["transmissibility"]["magnitude"]
    assert shown == pytest.approx(reference, rel=1e-9)
    page.select_option("#compare-with", "")
    page.wait_for_function(
        "!(document.getElementById('plot-transmissibility').data || [])"
        ".some((t) => t.uid === 'comparison-mag')"
    )
