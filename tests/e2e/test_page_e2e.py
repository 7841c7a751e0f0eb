"""The page end to end: the real app, headless Debian chromium, data files through the inputs."""

from __future__ import annotations

import math
import os
import re
import statistics
from pathlib import Path

import httpx
import numpy as np
import pytest
from e2e_helpers import import_file, open_app, require, screenshot

pytestmark = pytest.mark.e2e

QUANTITIES = ("apparent_mass", "dynamic_stiffness", "transmissibility")
SLIDERS = ("k1", "k2", "kr3", "k4", "c1", "c2", "cr3", "c4", "m1", "m2", "m_ts")

#: JS: the y values of one trace (by uid) of a Plotly div.
TRACE_Y = """([div, uid]) => {
  const gd = document.getElementById(div);
  const trace = (gd.data || []).find((t) => t.uid === uid);
  return trace ? Array.from(trace.y) : null;
}"""

#: JS: a promise of the time [ms] of a plot's next ``plotly_afterplot``.
_AFTERPLOT = """const afterplot = (gd) => new Promise((resolve) => {
    const done = () => {
      gd.removeListener("plotly_afterplot", done);
      resolve(performance.now());
    };
    gd.on("plotly_afterplot", done);
  });"""

#: JS: move a slider to each position in turn; time from the input event to the TR redraw.
LATENCY = """async ([name, positions]) => {
  AFTERPLOT
  const gd = document.getElementById("plot-transmissibility");
  const slider = document.querySelector(`input[type=range][name="${name}"]`);
  const times = [];
  for (const position of positions) {
    const drawn = afterplot(gd);
    const t0 = performance.now();
    slider.value = String(position);
    slider.dispatchEvent(new Event("input", { bubbles: true }));
    times.push((await drawn) - t0);
    await new Promise((resolve) => setTimeout(resolve, 350));  // let the other redraws settle
  }
  return times;
}""".replace("AFTERPLOT", _AFTERPLOT)


#: The same redraw without the request: every trace of the plot given back to `Plotly.react`
#: with its values changed by a part in 1e9, so that Plotly redraws them as after a slider move.
REDRAW = """async ([id, n]) => {
  AFTERPLOT
  const gd = document.getElementById(id);
  const times = [];
  for (let i = 1; i <= n; i++) {
    const drawn = afterplot(gd);
    const scale = (v) => v * (1 + 1e-9 * i);
    const data = gd.data.map((t) => ({ ...t, y: t.y && Array.from(t.y, scale) }));
    const t0 = performance.now();
    Plotly.react(gd, data, gd.layout);
    times.push((await drawn) - t0);
    await new Promise((resolve) => setTimeout(resolve, 100));
  }
  return times;
}""".replace("AFTERPLOT", _AFTERPLOT)


def upload_files(page, files) -> None:
    """Set every quantity's file input and wait until its measured curve is plotted."""
    for q in QUANTITIES:
        import_file(page, q, files[q])
        page.wait_for_function("q => document.getElementById(`dataset-${q}`).value !== ''", arg=q)
    for q in QUANTITIES:
        page.wait_for_function(
            "([d, u]) => (document.getElementById(d).data || []).some((t) => t.uid === u)",
            arg=[f"plot-{q}", "measured-mag"],
        )


def shown_number(page, selector: str) -> float:
    text = page.locator(selector).inner_text()
    match = re.search(r"[-+]?\d+(\.\d+)?(e[-+]?\d+)?", text)
    assert match, f"{selector} shows no number: {text!r}"
    return float(match.group())


def fit_error(page, element_id: str, below: float | None = None) -> float:
    """The fit error [1] an element shows, once computed (and, with `below`, once below it)."""
    page.wait_for_function(
        """([id, below]) => {
          const value = document.getElementById(id).dataset.value;
          return value !== undefined && (below === null || Number(value) < below * (1 - 1e-9));
        }""",
        arg=[element_id, below],
    )
    return float(page.locator(f"#{element_id}").get_attribute("data-value"))


def reference_error(page, server: str, dataset_id: str) -> float:
    """RMS relative complex error of the sliders' model, computed here with numpy."""
    values = page.evaluate(
        """() => Object.fromEntries([...document.querySelectorAll("input[type=range]")]
             .filter((r) => !r.closest("fieldset").hidden)
             .map((r) => [r.name, Number(document.getElementById(`value-${r.name}`).value)]))"""
    )
    data = httpx.get(f"{server}/api/datasets/{dataset_id}").json()
    body = {"parameters": values, "frequency_hz": data["frequency_hz"]}
    model = httpx.post(f"{server}/api/predict", json=body).json()["model"][data["quantity"]]
    measured = np.array(data["real"]) + 1j * np.array(data["imag"])
    predicted = np.array(model["real"]) + 1j * np.array(model["imag"])
    return float(np.sqrt(np.mean(np.abs(predicted / measured - 1) ** 2)))


def model_tr(page) -> list[float]:
    return page.evaluate(TRACE_Y, ["plot-transmissibility", "model-mag"])


def wait_tr_change(page, before: list[float]) -> list[float]:
    page.wait_for_function(
        """([div, before]) => {
          const t = (document.getElementById(div).data || []).find((x) => x.uid === "model-mag");
          return t && Array.from(t.y).some((y, i) => Math.abs(y - before[i]) > 1e-9);
        }""",
        arg=["plot-transmissibility", before],
    )
    return model_tr(page)


def test_sliders_are_built_from_the_models_endpoint(page, server):
    open_app(page, server)
    models = httpx.get(f"{server}/api/models").json()
    specs = {p["name"]: p for p in models["models"][0]["parameters"]}
    for name in SLIDERS:
        slider = page.locator(f"input[type=range][name={name}]")
        assert slider.count() == 1, name
        spec = specs[name]
        position = float(slider.input_value())
        lo, hi = float(slider.get_attribute("min")), float(slider.get_attribute("max"))
        if spec["log"]:
            assert lo == pytest.approx(math.log10(spec["min"]))
            assert hi == pytest.approx(math.log10(spec["max"]))
            assert 10**position == pytest.approx(spec["default"], rel=0.02)
        else:
            assert (lo, hi) == pytest.approx((spec["min"], spec["max"]))
        # labelled, with a numeric field showing the default and the unit
        assert page.locator(f"label[for=slider-{name}]").count() == 1
        assert float(page.locator(f"#value-{name}").input_value()) == pytest.approx(spec["default"])
        unit = page.locator(f".param[data-name={name}] .unit").inner_text()
        assert unit == (spec["unit"] or "–")
    screenshot(page, "01-loaded")


def test_keyboard_moves_a_log_slider_and_the_tr_curve(page, server):
    open_app(page, server)
    before = model_tr(page)
    assert before and all(math.isfinite(y) for y in before)
    slider = page.locator("input[type=range][name=k4]")
    position_before = float(slider.input_value())
    slider.focus()
    for _ in range(20):
        page.keyboard.press("ArrowRight")
    after = wait_tr_change(page, before)
    position = float(slider.input_value())
    step = float(slider.get_attribute("step"))
    # a log slider: the position is log10(k4 [N/m]); 20 key presses move it 20 steps
    assert position - position_before == pytest.approx(20 * step, rel=1e-6)
    assert float(page.locator("#value-k4").input_value()) == pytest.approx(10**position, rel=1e-5)
    # a stiffer glove moves and changes the TR resonance peak
    assert max(after) != pytest.approx(max(before), rel=1e-6)
    # the number field drives the slider too (the slider snaps to its step)
    page.fill("#value-k4", "1379")
    page.locator("#value-k4").press("Enter")
    assert float(slider.input_value()) == pytest.approx(math.log10(1379), abs=step / 2)


def test_upload_then_sliders_move_tr_within_100_ms(page, server, spectrum_files):
    require(server, "POST", "/api/datasets")
    open_app(page, server)
    upload_files(page, spectrum_files)
    measured = page.evaluate(TRACE_Y, ["plot-transmissibility", "measured-mag"])
    assert measured and len(measured) > 10
    assert page.evaluate(TRACE_Y, ["plot-transmissibility", "impedance-mag"]), "impedance model"
    screenshot(page, "02-uploaded")

    before = model_tr(page)
    page.locator("input[type=range][name=c4]").fill("1.2")  # c4 = 10**1.2 N*s/m
    after = wait_tr_change(page, before)
    assert float(page.locator("#value-c4").input_value()) == pytest.approx(10**1.2, rel=1e-5)
    assert max(after) < max(before), "more glove damping lowers the TR resonance peak"

    lo, hi = math.log10(1379) - 0.3, math.log10(1379) + 0.3
    positions = [lo + (hi - lo) * i / 8 for i in range(9)]
    # the first move warms up the JIT and Plotly's caches; the median is over the next nine
    warm_up, *times = page.evaluate(LATENCY, ["k4", [hi + 0.1, *positions]])
    # The target is 100 ms for what a slider move adds to the plot's own redraw (the request,
    # the model, the answer), on an otherwise idle machine: the redraw is Chromium's and
    # Plotly's, and it is measured in the same run, the same traces redrawn without a request.
    # Page, server and browser share the cores with whatever else runs, so the budget scales
    # with the run queue per core (the 1-minute load average), never below the target itself.
    redraw = statistics.median(page.evaluate(REDRAW, ["plot-transmissibility", 9]))
    budget = 100.0 * max(1.0, os.getloadavg()[0] / (os.cpu_count() or 1))
    median = statistics.median(times)
    added = median - redraw
    print(
        f"slider-to-TR-redraw latency [ms]: warm-up {warm_up:.1f}, {[round(t, 1) for t in times]}"
        f"; median {median:.1f}, of which the redraw {redraw:.1f}; added "
        f"{added:.1f}, budget {budget:.0f}"
    )
    assert added < budget, (times, redraw)


def test_parse_error_is_shown_inline_with_line_and_column(page, server, tmp_path):
    require(server, "POST", "/api/datasets")
    bad = tmp_path / "broken_am.csv"
    bad.write_text("frequency_hz,real,imag\n10,0.1,0.01\n20,oops,0.02\n")
    open_app(page, server)
    page.watch.expect_error("422")
    page.set_input_files("input[name=file-apparent_mass]", str(bad))
    error = page.locator("#error-apparent_mass")
    error.wait_for(state="visible")
    text = error.inner_text()
    assert "broken_am.csv" in text
    assert re.search(r"line\s+3", text), text
    assert re.search(r"column\s+\S+", text), text
    screenshot(page, "03-parse-error")


def test_demo_data_hand_calibration_lowers_the_fit_error(page, server, spectrum_files):
    require(server, "POST", "/api/calibrate/hand")
    open_app(page, server)
    upload_files(page, spectrum_files)
    before = fit_error(page, "hand-fit-error")
    shown_before = shown_number(page, "#hand-fit-error")
    k1_default = float(page.locator("#value-k1").input_value())
    page.click("#calibrate-hand")
    page.locator("#calibration-hand").wait_for(timeout=120_000)
    after = fit_error(page, "hand-fit-error", below=before)
    assert after < 0.9 * before
    assert shown_number(page, "#hand-fit-error") < shown_before
    # the shown error is sqrt(mean(|model/measured - 1|^2)) at the measured frequencies
    am_id = page.locator("#dataset-apparent_mass").input_value()
    assert after == pytest.approx(reference_error(page, server, am_id), rel=1e-3)
    assert float(page.locator("#value-k1").input_value()) != pytest.approx(k1_default)
    assert page.locator("#calibration-hand table.fitted tbody tr").count() >= 1
    k1_fitted = float(page.locator("#value-k1").input_value())
    # the glove too, from the dynamic stiffness
    glove_before = fit_error(page, "glove-fit-error")
    shown_glove_before = shown_number(page, "#glove-fit-error")
    page.click("#calibrate-glove")
    page.locator("#calibration-glove").wait_for(timeout=120_000)
    assert fit_error(page, "glove-fit-error", below=glove_before) < 0.9 * glove_before
    assert shown_number(page, "#glove-fit-error") < shown_glove_before
    screenshot(page, "04-calibrated")
    # reset to defaults, then back to the last calibration
    page.click("#reset-defaults")
    assert float(page.locator("#value-k1").input_value()) == pytest.approx(k1_default)
    page.click("#reset-calibration")
    assert float(page.locator("#value-k1").input_value()) == pytest.approx(k1_fitted)


def test_load_demo_data_button(page, server):
    pytest.importorskip("app.demo", reason="needs the demo datasets of the data branch")
    open_app(page, server)
    page.click("#load-demo")
    for q in QUANTITIES:
        page.wait_for_function(
            "([d, u]) => (document.getElementById(d).data || []).some((t) => t.uid === u)",
            arg=[f"plot-{q}", "measured-mag"],
        )
        assert page.locator(f"#dataset-{q}").input_value()
        assert "points" in page.locator(f"#summary-{q}").inner_text()
    assert page.locator("#iso-measured-verdict").inner_text().startswith(("pass", "fail"))
    screenshot(page, "07-demo")


def test_diagnosis_shows_a_finding(page, server, spectrum_files):
    require(
        server,
        "POST",
        "/api/diagnose",
        {"datasets": {"apparent_mass": "x", "dynamic_stiffness": "y"}},
    )
    open_app(page, server)
    upload_files(page, spectrum_files)
    page.click("#diagnose")
    page.wait_for_function(
        """() => document.getElementById("diagnosis-headline")
                 || document.getElementById("diagnosis-stage").textContent === "failed" """,
        timeout=240_000,
    )
    assert page.locator("#diagnosis-headline").count(), page.locator("#status").inner_text()
    assert page.locator("#diagnosis-headline").inner_text().strip()
    assert page.locator("#diagnosis-progress").evaluate("p => p.value") == 1
    job_id = page.locator("#diagnosis-card").get_attribute("data-job-id")
    result = httpx.get(f"{server}/api/jobs/{job_id}").json()["result"]
    # every mismatch band is shaded on its quantity's plot
    for m in result["mismatches"]:
        shapes = page.evaluate(
            "d => document.getElementById(d).layout.shapes.map((s) => [s.x0, s.x1])",
            f"plot-{m['quantity']}",
        )
        assert [m["f_low_hz"], m["f_high_hz"]] in shapes, m
    card = page.locator("#diagnosis-finding").inner_text()
    verdict = page.locator("#diagnosis-finding .finding").get_attribute("data-verdict")
    assert verdict == result["verdict"]
    for effect in result["left_out"]:
        item = page.locator(f"#diagnosis-effects li[data-effect={effect['effect']}]")
        assert effect["title"] in item.inner_text()
        assert f"{100 * effect['probability']:.3g} %" in item.inner_text()
    for u in result["unexplained"]:
        assert u["description"][1:] in card
    for text in result["limitations"]:
        assert text in card
    # the band labels of the real diagnosis: no two overlap, all above the curves
    for q in {m["quantity"] for m in result["mismatches"]}:
        boxes = page.evaluate(
            """d => [...document.querySelectorAll(`#${d} g.annotation`)].map((g) => {
                 const r = g.getBoundingClientRect();
                 return [r.left, r.top, r.right, r.bottom];
               })""",
            f"plot-{q}",
        )
        for i, a in enumerate(boxes):
            for b in boxes[i + 1 :]:
                assert not (min(a[2], b[2]) > max(a[0], b[0]) and min(a[3], b[3]) > max(a[1], b[1]))
    if result["left_out"]:
        top = result["left_out"][0]
        # before/after curves, then adopt the improved model: its extension is switched on
        after = page.evaluate(TRACE_Y, ["plot-transmissibility", "after-mag"])
        assert after and len(after) > 10
        before_tr = model_tr(page)
        page.click("#adopt-improved")
        assert page.locator(f"#ext-{top['effect']}").is_checked()
        for name, value in top["parameters"].items():
            shown = float(page.locator(f"#value-{name}").input_value())
            assert shown == pytest.approx(value, rel=1e-5), name
        after_adopt = wait_tr_change(page, before_tr)
        # the adoption is shown and can be undone: the extension off, the values back
        assert page.locator("#adopt-improved").inner_text().startswith("Adopted")
        assert page.locator("#adopt-improved").is_disabled()
        page.click("#undo-adopt")
        assert not page.locator(f"#ext-{top['effect']}").is_checked()
        assert page.locator("#adopt-improved").is_enabled()
        wait_tr_change(page, after_adopt)
    elif result["verdict"] == "no_mismatch":
        assert "nothing is missing" in page.locator("#diagnosis-headline").inner_text()
    else:
        assert "Not explained" in page.locator("#diagnosis-headline").inner_text()
    screenshot(page, "05-diagnosed")


def test_iso_card_matches_the_api(page, server, spectrum_files):
    open_app(page, server)
    upload_files(page, spectrum_files)
    page.wait_for_function("document.getElementById('iso-model-trm').textContent !== '–'")
    freq_hz = page.evaluate(
        """() => Array.from(document.getElementById("plot-transmissibility").data
                 .find((t) => t.uid === "model-mag").x)"""
    )
    reference = httpx.post(f"{server}/api/predict", json={"frequency_hz": freq_hz}).json()
    reference = reference["iso10819"]
    trm, trh = shown_number(page, "#iso-model-trm"), shown_number(page, "#iso-model-trh")
    assert trm == pytest.approx(reference["tr_m"], rel=5e-3)
    assert trh == pytest.approx(reference["tr_h"], rel=5e-3)
    verdict = page.locator("#iso-model-verdict").inner_text()
    assert verdict.startswith("pass") == (trm < 0.90 and trh < 0.60)
    assert verdict.startswith("pass") == reference["anti_vibration"]
    measured = page.locator("#iso-measured-verdict").inner_text()
    assert measured.startswith(("pass", "fail")), measured
    # the band table: 25 to 1250 Hz, model values as the API gives them
    page.click("#iso-bands summary")
    cells = page.locator("#iso-bands-body tr td:first-child").all_inner_texts()
    assert cells[0] == "25" and cells[-1] == "1250" and len(cells) == len(reference["bands"])
    first = page.locator("#iso-bands-body tr").first.locator("td").all_inner_texts()
    assert float(first[1]) == pytest.approx(reference["bands"][0]["tr"], rel=5e-3)
    screenshot(page, "08-iso-bands")


def test_project_saves_and_opens_from_the_url(page, server, spectrum_files):
    require(server, "POST", "/api/projects")
    open_app(page, server)
    upload_files(page, spectrum_files)
    page.fill("#value-k1", "4321")
    page.locator("#value-k1").press("Enter")
    page.fill("#project-name", "e2e glove A")
    page.click("#project-save")
    page.wait_for_url(re.compile(r"\?project="))
    url = page.url
    project_id = url.split("project=")[1]
    page.wait_for_selector(f"#project-list option[value='{project_id}']", state="attached")
    other = page.context.new_page()
    other.on("console", lambda m: m.type == "error" and page.watch.errors.append(m.text))
    other.goto(url)
    other.wait_for_selector("body[data-ready=true]")
    assert float(other.locator("#value-k1").input_value()) == pytest.approx(4321)
    assert other.locator("#project-name").input_value() == "e2e glove A"
    for q in QUANTITIES:
        assert (
            other.locator(f"#dataset-{q}").input_value()
            == page.locator(f"#dataset-{q}").input_value()
        )
    other.close()


def test_downloads_csv_json_png(page, server, spectrum_files):
    open_app(page, server)
    upload_files(page, spectrum_files)
    with page.expect_download() as info:
        page.click("#download-csv")
    text = Path(info.value.path()).read_text()
    assert "series,quantity,frequency_hz,real,imag,magnitude,phase_deg" in text
    assert "\nmeasured,transmissibility," in text and "\nmodel,apparent_mass," in text
    with page.expect_download() as info:
        page.click("#download-json")
    assert '"prediction"' in Path(info.value.path()).read_text()
    with page.expect_download() as info:
        page.click("button.png[data-plot=plot-transmissibility]")
    assert Path(info.value.path()).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize(
    ("name", "width", "height"),
    [("laptop", 1280, 800), ("tablet-landscape", 1180, 820), ("tablet", 820, 1180)],
)
def test_layout_fits_laptop_and_tablet(browser, server, spectrum_files, name, width, height):
    context = browser.new_context(viewport={"width": width, "height": height}, has_touch=True)
    page = context.new_page()
    errors = []
    page.on("console", lambda m: m.type == "error" and errors.append(m.text))
    page.on("pageerror", lambda e: errors.append(str(e)))
    try:
        open_app(page, server)
        upload_files(page, spectrum_files)
        assert page.evaluate("document.documentElement.scrollWidth") <= width, "no sideways scroll"
        plot_width = page.locator("#plot-transmissibility").bounding_box()["width"]
        assert plot_width >= 380, f"the TR plot is only {plot_width} px wide"
        screenshot(page, f"06-{name}")
        assert not errors
    finally:
        context.close()


def test_drag_and_drop_upload_and_extension_sliders(page, server, spectrum_files):
    open_app(page, server)
    text = spectrum_files["apparent_mass"].read_text()
    page.evaluate(
        """([text, name]) => {
          const transfer = new DataTransfer();
          transfer.items.add(new File([text], name, { type: "text/csv" }));
          const zone = document.getElementById("drop-apparent_mass");
          zone.dispatchEvent(new DragEvent("dragover", { dataTransfer: transfer, bubbles: true }));
          zone.dispatchEvent(new DragEvent("drop", { dataTransfer: transfer, bubbles: true }));
        }""",
        [text, "dropped_am.csv"],
    )
    page.locator("#import-preview").wait_for(state="visible")  # dropped files are previewed too
    page.click("#preview-import")
    page.wait_for_function("document.getElementById('dataset-apparent_mass').value !== ''")
    assert "dropped_am" in page.locator("#dataset-apparent_mass option:checked").inner_text()
    page.wait_for_function(
        "(document.getElementById('plot-apparent_mass').data || [])"
        ".some((t) => t.uid === 'measured-mag')"
    )
    # an extension's parameters get sliders (with name = parameter) once it is switched on
    extensions = httpx.get(f"{server}/api/models").json()["extensions"]
    assert extensions, "the API lists the physics extensions"
    ext = extensions[0]
    group = page.locator(f"#group-{ext['name']}")
    assert group.is_hidden()
    page.check(f"#ext-{ext['name']}")
    assert group.is_visible()
    for p in ext["parameters"]:
        assert page.locator(f"#group-{ext['name']} input[type=range][name={p['name']}]").count()


def test_a_magnitude_only_transmissibility_is_plotted_without_a_phase(
    page, server, spectrum_files, tmp_path
):
    """An ISO 10819 table (frequency and |TR|, no phase) beside complex hand and glove data:
    its modulus is plotted and compared, no phase curve or phase residual is drawn for it, and
    the mechanical-impedance curve still comes from the complex apparent mass and stiffness."""
    require(server, "POST", "/api/datasets")
    from app.io import read_spectrum

    tr = read_spectrum(spectrum_files["transmissibility"], "transmissibility")
    table = tmp_path / "iso10819_tr.csv"
    rows = (f"{float(f)!r},{float(m)!r}" for f, m in zip(tr.freq_hz, tr.magnitude, strict=True))
    table.write_text("frequency_hz,magnitude\n" + "\n".join(rows) + "\n")
    open_app(page, server)
    page.set_input_files("input[name=file-transmissibility]", str(table))
    page.locator("#import-preview").wait_for(state="visible")
    assert "magnitude only" in page.locator("#preview-inferred").inner_text()
    page.click("#preview-cancel")
    page.locator("#import-preview").wait_for(state="hidden")
    upload_files(page, {**spectrum_files, "transmissibility": table})
    measured = page.evaluate(TRACE_Y, ["plot-transmissibility", "measured-mag"])
    np.testing.assert_allclose(measured, tr.magnitude, rtol=1e-12)
    assert page.evaluate(TRACE_Y, ["plot-transmissibility", "measured-phase"]) is None
    assert page.evaluate(TRACE_Y, ["plot-apparent_mass", "measured-phase"]), "complex data keep it"
    assert page.evaluate(TRACE_Y, ["plot-transmissibility", "impedance-mag"]), "impedance model"
    page.wait_for_function(
        "() => (document.getElementById('plot-transmissibility').data || [])"
        ".some((t) => t.uid === 'residual-mag')"
    )
    assert page.evaluate(TRACE_Y, ["plot-transmissibility", "residual-phase"]) is None
    screenshot(page, "09-magnitude-only-tr")
    with page.expect_download() as info:  # the measured TR's phase cells are left empty
        page.click("#download-csv")
    rows = [r.split(",") for r in Path(info.value.path()).read_text().splitlines()]
    measured = [r for r in rows if r[:2] == ["measured", "transmissibility"]]
    assert len(measured) == tr.freq_hz.size
    assert all(r[3] == r[4] == r[6] == "" and float(r[5]) > 0 for r in measured)
