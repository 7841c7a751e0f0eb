// Results downloads: a tidy CSV of every plotted series and a JSON of the whole assessment.

const CSV_HEADER = ["series", "quantity", "frequency_hz", "real", "imag", "magnitude", "phase_deg"];

/** Element `i` of array `a`, empty where the series has no such array (no phase measured). */
const at = (a, i) => (a == null ? "" : a[i]);

function rows(series, quantity, freq, c) {
  return freq.map((f, i) => [series, quantity, f, at(c.real, i), at(c.imag, i), c.magnitude[i], at(c.phase_deg, i)]);
}

function isoLines(prediction) {
  const out = [];
  for (const [label, r] of [["model", prediction.iso10819], ["measured", prediction.iso10819_measured]]) {
    if (r) out.push(`# iso10819 ${label}: rule=${r.rule} TR_M=${r.tr_m} TR_H=${r.tr_h} anti_vibration=${r.anti_vibration}`);
  }
  return out;
}

/** CSV text: `#` comment lines with the parameters, then one row per series point. */
export function resultsCsv({ prediction, parameters, extensions }) {
  const lines = [
    "# GloveLab results",
    `# parameters: ${Object.entries(parameters).map(([n, v]) => `${n}=${v}`).join(" ")}`,
    `# extensions: ${extensions.join(" ") || "none"}`,
    ...isoLines(prediction),
    "# residual_sigma rows: real = ln|model/measured| / sigma_m, imag = phase error / sigma_p (noise standard deviations)",
    CSV_HEADER.join(","),
  ];
  const table = [];
  for (const [q, c] of Object.entries(prediction.model)) table.push(...rows("model", q, prediction.frequency_hz, c));
  for (const [q, m] of Object.entries(prediction.measured || {})) table.push(...rows("measured", q, m.frequency_hz, m));
  const imp = prediction.impedance_transmissibility;
  if (imp) table.push(...rows("impedance_model", "transmissibility", imp.frequency_hz, imp));
  // normalised residuals at the measured frequencies: real = magnitude, imag = phase [sigma]
  for (const [q, r] of Object.entries(prediction.residuals || {})) {
    r.frequency_hz.forEach((f, i) => table.push(["residual_sigma", q, f, r.magnitude[i], at(r.phase, i), "", ""]));
  }
  for (const row of table) lines.push(row.join(","));
  return `${lines.join("\n")}\n`;
}

/** JSON text of the whole assessment (parameters, datasets, prediction, calibration, diagnosis). */
export function resultsJson(context) {
  return JSON.stringify({ generator: "GloveLab", created: new Date().toISOString(), ...context }, null, 2);
}

/** Offer `text` as a file download (a blob URL: nothing leaves the browser). */
export function saveBlob(text, type, filename) {
  const url = URL.createObjectURL(new Blob([text], { type }));
  const link = document.createElement("a");
  link.href = url;
  link.download = filename;
  document.body.append(link);
  link.click();
  link.remove();
  setTimeout(() => URL.revokeObjectURL(url), 1000);
}

const ESCAPES = { "&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;", "'": "&#39;" };

function esc(text) {
  return String(text ?? "").replace(/[&<>"']/g, (c) => ESCAPES[c]);
}

const REPORT_CSS = `body{font:14px/1.45 system-ui,sans-serif;color:#1b2430;max-width:1000px;margin:2rem auto;padding:0 1rem}
h1{font-size:1.5rem}h2{font-size:1.1rem;margin-top:1.8rem;border-bottom:1px solid #d9dee6}
table{border-collapse:collapse;margin:.4rem 0}th,td{padding:.2rem .5rem;border-bottom:1px solid #d9dee6;text-align:left}
td.num{text-align:right;font-variant-numeric:tabular-nums}figure{margin:1rem 0}figure img{max-width:100%;border:1px solid #d9dee6}
figcaption{color:#5b6676;font-size:.9em}.muted{color:#5b6676}.pass{color:#1e7d43;font-weight:600}.fail{color:#b42318;font-weight:600}
details{margin:.3rem 0}@media print{details{display:block}}`;

/**
 * A self-contained HTML report: titled figures (PNG data URLs), data sources, parameters with
 * their calibrated uncertainties, the ISO 10819 table and verdict (with the compared projects'
 * ratings, `iso.compared`: rows of POST /api/compare/iso), and the diagnosis card.
 * Every number is the server's, as the page shows it; nothing is fetched when it is opened.
 */
export function reportHtml({ title, created, datasets, parameters, units, calibration, iso, figures, diagnosisHtml, warnings }) {
  const rows = (cells) => `<tr>${cells.map((c) => `<td${c.num ? " class='num'" : ""}>${esc(c.text ?? c)}</td>`).join("")}</tr>`;
  const fitted = {};
  for (const result of Object.values(calibration || {})) {
    for (const [name, p] of Object.entries((result && result.parameters) || {})) if (p.free) fitted[name] = p;
  }
  const fmt = (x, d = 4) => (x == null || !Number.isFinite(x) ? "–" : String(Number(x.toPrecision(d))));
  const paramRows = Object.entries(parameters).map(([name, value]) => {
    const p = fitted[name];
    const ci = p && Array.isArray(p.ci95) && p.ci95.every(Number.isFinite) ? `${fmt(p.ci95[0], 3)} – ${fmt(p.ci95[1], 3)} (${p.interval_method || ""})` : "";
    return rows([name, { text: fmt(value), num: true }, units[name] || "", { text: p && Number.isFinite(p.stderr) ? fmt(p.stderr, 2) : "", num: true }, ci]);
  });
  const isoRow = (label, r) => r
    ? `<tr><td>${esc(label)}</td><td class='num'>${fmt(r.tr_m, 3)}</td><td class='num'>${fmt(r.tr_h, 3)}</td><td class='${r.anti_vibration ? "pass" : "fail"}'>${r.anti_vibration ? "anti-vibration" : "not anti-vibration"}</td></tr>`
    : "";
  const sources = Object.entries(datasets).map(([q, d]) => rows([q.replace(/_/g, " "), d.name || d.id, d.points ? `${d.points} points` : "", d.range || ""]));
  return `<!doctype html><html lang="en"><head><meta charset="utf-8"><title>${esc(title)}</title><style>${REPORT_CSS}</style></head><body>
<h1>${esc(title)}</h1><p class="muted">GloveLab report, ${esc(created)}</p>
${(warnings || []).length ? `<ul>${warnings.map((w) => `<li>${esc(w)}</li>`).join("")}</ul>` : ""}
<h2>Data sources</h2>${sources.length ? `<table><tr><th>quantity</th><th>dataset</th><th>points</th><th>range</th></tr>${sources.join("")}</table>` : "<p>No measured data.</p>"}
<h2>Parameters</h2><table><tr><th>parameter</th><th>value</th><th>unit</th><th>std. error</th><th>95 % interval</th></tr>${paramRows.join("")}</table>
<h2>ISO 10819 rating</h2><table><tr><th></th><th>TR<sub>M</sub></th><th>TR<sub>H</sub></th><th>verdict</th></tr>${isoRow("model", iso.model)}${isoRow("measured", iso.measured)}${(iso.compared || []).map((r) => isoRow(`${r.name}: model`, r.model) + isoRow(`${r.name}: measured`, r.measured)).join("")}</table>
<p class="muted">${esc(iso.rule || "")}. Anti-vibration: TR<sub>M</sub> &lt; 0.90 and TR<sub>H</sub> &lt; 0.60.</p>
<h2>Figures</h2>${figures.map((f) => `<figure><img alt="${esc(f.title)}" src="${f.src}"><figcaption>${esc(f.title)}</figcaption></figure>`).join("")}
<h2>Diagnosis</h2>${diagnosisHtml || "<p>No diagnosis was run.</p>"}
</body></html>`;
}
