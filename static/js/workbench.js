// Data management and comparisons: the import preview, the stored-datasets table, the compare
// panel (projects and datasets overlaid, subject medians, ISO 10819 across gloves). Every number
// shown comes from the server; this module only lays them out.

import { api } from "./api.js";
import { formatValue } from "./params.js";
import { LABELS } from "./plots.js";

const $ = (id) => document.getElementById(id);

function cell(tag, text, className) {
  const node = document.createElement(tag);
  node.textContent = text;
  if (className) node.className = className;
  return node;
}

// ---------------------------------------------------------------- import preview

const READS_AS = {
  frequency: "frequency",
  frequency_hz: "frequency",
  real: "real part",
  imag: "imaginary part",
  magnitude: "modulus",
  phase: "phase",
  phase_deg: "phase",
  std: "standard deviation",
  coherence: "coherence",
  values: "complex values",
};
const FORMATS = { csv: "CSV text", mat: "MATLAB .mat", json: "spectrum JSON", time_history: "time history" };
const SOURCES = {
  apparent_mass: "apparent mass",
  impedance: "impedance F/v, converted to apparent mass",
  mobility: "mobility v/F, converted to apparent mass",
};

/** The upload form of one file for one quantity (the same for preview and import). */
export function uploadForm(quantity, file) {
  const form = new FormData();
  form.append("file", file, file.name);
  form.append("quantity", quantity);
  form.append("name", file.name.replace(/\.[^.]+$/, ""));
  return form;
}

function describeReading(p) {
  const parts = [FORMATS[p.format] || p.format || "file"];
  if (p.delimiter) parts.push(`${p.delimiter}-delimited`);
  if (p.decimal) parts.push(p.decimal === "mixed" ? "decimal point and comma both used" : `decimal ${p.decimal}`);
  else if (p.format === "csv") parts.push("no decimals (integers only)");
  if (p.header_line) parts.push(`header on line ${p.header_line}`);
  parts.push(`${p.n_points} points, ${formatValue(p.f_min_hz, 3)}–${formatValue(p.f_max_hz, 4)} Hz`);
  return `${parts.join(" · ")}. Nothing is stored until you press Import.`;
}

function inferred(p) {
  const rows = [
    ["quantity", `${LABELS[p.quantity].title} [${p.unit}]`],
    ["time convention", p.convention === "minus" ? "exp(−iωt): conjugated to GloveLab's exp(+iωt)" : "exp(+iωt), GloveLab's"],
  ];
  if (p.source_quantity) {
    rows.splice(1, 0, ["values read as", `${SOURCES[p.source_quantity]}${p.source_unit ? ` [${p.source_unit}]` : ""}`]);
  }
  if (p.first_rows.phase_deg == null) {
    rows.push(["phase", "not given: magnitude only (compared with the model's modulus)"]);
  }
  if (p.default_unit) rows.push(["unit line", p.default_unit]);
  rows.push(["subject", p.subject || "–"]);
  const conditions = Object.entries(p.conditions || {}).filter(([, v]) => v != null);
  if (conditions.length) rows.push(["test conditions", conditions.map(([k, v]) => `${k} = ${v}`).join(", ")]);
  for (const note of p.notes || []) rows.push(["note", note]);
  return rows;
}

function renderPreview(p) {
  $("preview-title").textContent = `Import “${p.filename}” as ${LABELS[p.quantity].title}?`;
  $("preview-read").textContent = describeReading(p);
  const dup = $("preview-duplicate");
  const same = p.same_data_as || [];
  dup.hidden = !same.length;
  dup.textContent = same.length
    ? `Same data as “${same[0].name}”${same.length > 1 ? ` and ${same.length - 1} more` : ""}, already stored: importing keeps another copy.`
    : "";
  const columns = $("preview-columns").tBodies[0];
  columns.replaceChildren(...p.columns.map((c) => {
    const row = document.createElement("tr");
    row.append(cell("td", c.header, "mono"), cell("td", READS_AS[c.reads_as] || c.reads_as), cell("td", c.unit || "–"));
    return row;
  }));
  const dl = $("preview-inferred");
  dl.replaceChildren();
  for (const [term, text] of inferred(p)) dl.append(cell("dt", term), cell("dd", text));
  const head = $("preview-head");
  head.hidden = !p.head.length;
  head.textContent = p.head.map((h) => `${String(h.line).padStart(4)} │ ${h.text}`).join("\n");
  $("preview-unit").textContent = `[${p.unit}], sorted by frequency`;
  const r = p.first_rows;
  $("preview-rows").tBodies[0].replaceChildren(...r.frequency_hz.map((f, i) => {
    const row = document.createElement("tr");
    const at = (a) => (a == null ? null : a[i]); // null: a magnitude-only spectrum's phase
    for (const [v, d] of [[f, 5], [at(r.real), 4], [at(r.imag), 4], [r.magnitude[i], 4], [at(r.phase_deg), 4]]) {
      row.append(cell("td", formatValue(v, d), "num"));
    }
    return row;
  }));
  const warnings = $("preview-warnings");
  warnings.replaceChildren(...(p.warnings || []).map((w) => cell("li", w)));
  warnings.hidden = !(p.warnings || []).length;
}

/**
 * Ask the server how it reads `file` (nothing is stored) and show it; resolve true when the user
 * presses Import, false on Cancel or Escape. A refused file rejects with the server's ApiError.
 */
export async function previewUpload(quantity, file) {
  const preview = await api("POST", "/api/datasets/preview", uploadForm(quantity, file));
  renderPreview(preview);
  const dialog = $("import-preview");
  dialog.returnValue = "";
  dialog.showModal();
  $("preview-import").focus();
  return new Promise((resolve) => {
    dialog.addEventListener("close", () => resolve(dialog.returnValue === "import"), { once: true });
  });
}

// ---------------------------------------------------------------- stored datasets

function when(iso) {
  const d = new Date(iso);
  const pad = (n) => String(n).padStart(2, "0");
  return `${d.getFullYear()}-${pad(d.getMonth() + 1)}-${pad(d.getDate())} ${pad(d.getHours())}:${pad(d.getMinutes())}`;
}

/**
 * Fill the datasets table (newest first). `plotted` holds the ids overlaid on the plots;
 * `onPlot(summary, checked)` and `onDelete(summary)` are called by the row's controls. Delete
 * asks once more on the same button before it deletes.
 */
export function renderDatasets(summaries, plotted, { onPlot, onDelete }) {
  const body = $("datasets-body");
  const list = [...summaries.values()].reverse();
  if (!list.length) {
    const row = document.createElement("tr");
    const td = cell("td", "No datasets yet: drop a file on a box above, or load the demo data.", "hint");
    td.colSpan = 8;
    row.append(td);
    body.replaceChildren(row);
    return;
  }
  body.replaceChildren(...list.map((s) => {
    const row = document.createElement("tr");
    row.dataset.id = s.id;
    const box = document.createElement("input");
    box.type = "checkbox";
    box.checked = plotted.has(s.id);
    box.setAttribute("aria-label", `plot ${s.name}`);
    box.addEventListener("change", () => onPlot(s, box.checked));
    const plotCell = document.createElement("td");
    plotCell.append(box);
    const name = cell("td", s.name, "name");
    if (s.duplicate_of) {
      const mark = cell("span", `same data as “${s.duplicate_of.name}”`, "duplicate");
      mark.title = `SHA-256 of the stored data ${s.data_sha256}: equal to that of ${s.duplicate_of.id}`;
      name.append(mark);
    }
    if ((s.warnings || []).length) {
      const warn = cell("span", `${s.warnings.length} warning${s.warnings.length > 1 ? "s" : ""}`, "flag");
      warn.title = s.warnings.join("\n");
      name.append(warn);
    }
    const del = cell("button", "Delete", "secondary delete");
    del.type = "button";
    del.setAttribute("aria-label", `delete ${s.name}`);
    del.addEventListener("click", () => {
      if (del.dataset.armed !== "true") {
        del.dataset.armed = "true";
        del.textContent = "Confirm delete";
        return;
      }
      onDelete(s);
    });
    del.addEventListener("blur", () => {
      del.dataset.armed = "false";
      del.textContent = "Delete";
    });
    const delCell = document.createElement("td");
    delCell.append(del);
    const labelled = [
      ["quantity", cell("td", LABELS[s.quantity].title, "quantity")],
      ["subject", cell("td", s.subject || "–", "subject")],
      ["points", cell("td", String(s.n_points), "num points")],
      ["range [Hz]", cell("td", `${formatValue(s.f_min_hz, 3)}–${formatValue(s.f_max_hz, 4)}`, "range")],
      ["uploaded", cell("td", when(s.created), "date")],
    ];
    for (const [label, td] of labelled) td.dataset.label = label; // shown on phones (CSS)
    plotCell.className = "plot-choice";
    delCell.className = "actions";
    row.append(plotCell, name, ...labelled.map(([, td]) => td), delCell);
    return row;
  }));
}

/** Show (or clear) the datasets panel's error line. */
export function datasetsError(message) {
  const el = $("datasets-error");
  el.textContent = message || "";
  el.hidden = !message;
}

// ---------------------------------------------------------------- compare

/** A stored dataset's curves as an overlay on the figure of its quantity (the server's arrays). */
export async function datasetOverlay(summary) {
  const d = await api("GET", `/api/datasets/${encodeURIComponent(summary.id)}`);
  const series = { frequency_hz: d.frequency_hz, magnitude: d.magnitude, phase_deg: d.phase_deg };
  return { key: `dataset-${d.id}`, kind: "dataset", label: `${d.name} (data)`, series: { [d.quantity]: series } };
}

/** A saved project's model on `grid`, as an overlay on every figure (the server's prediction). */
export async function projectOverlay(id, grid) {
  const project = await api("GET", `/api/projects/${encodeURIComponent(id)}`);
  const response = await api("POST", "/api/predict", {
    parameters: project.parameters || {},
    extensions: project.extensions || [],
    grid,
    measured_curves: false,
  });
  const series = {};
  for (const [q, s] of Object.entries(response.model)) series[q] = { ...s, frequency_hz: response.frequency_hz };
  return { key: `project-${project.id}`, kind: "project", label: `${project.name || project.id} (model)`, series };
}

/** The 14 demo subjects' median and 25-75 % band (computed on the server). */
export async function demoGroup() {
  const group = await api("POST", "/api/compare/group", {});
  return { ...group, label: `${group.members.length} demo subjects` };
}

/** Checkboxes of the saved projects; `onChange(id, checked)`. */
export function renderCompareProjects(projects, chosen, onChange) {
  const box = $("compare-projects");
  for (const old of box.querySelectorAll("label")) old.remove();
  $("compare-projects-empty").hidden = projects.length > 0;
  for (const p of projects) {
    const label = document.createElement("label");
    label.className = "choice";
    const input = document.createElement("input");
    input.type = "checkbox";
    input.value = p.id;
    input.name = "compare-project";
    input.checked = chosen.has(p.id);
    input.addEventListener("change", () => onChange(p.id, input.checked));
    label.append(input, document.createTextNode(` ${p.name || p.id}`));
    box.append(label);
  }
}

/** The ISO 10819 ratings of the compared projects (server: POST /api/compare/iso). */
export async function rateProjects(ids, rule) {
  if (!ids.length) return { rule, rows: [] };
  return api("POST", "/api/compare/iso", { projects: ids, rule });
}

function ratingCells(rating) {
  if (!rating) return [cell("td", "–", "num"), cell("td", "–", "num")];
  return [cell("td", formatValue(rating.tr_m, 3), "num"), cell("td", formatValue(rating.tr_h, 3), "num")];
}

function measuredCell(rating) {
  if (!rating) return cell("td", "–", "num measured");
  const text = `${formatValue(rating.tr_m, 3)} / ${formatValue(rating.tr_h, 3)}`;
  const td = cell("td", text, `num measured ${rating.anti_vibration ? "pass" : "fail"}`);
  td.title = rating.anti_vibration ? "measured: anti-vibration" : "measured: not anti-vibration";
  return td;
}

/** Rows: the current model (sliders), then each compared project; every number the server's. */
export function renderIsoCompare(current, table, ruleText) {
  const rows = [];
  const all = [...(current ? [{ name: "current model (sliders)", current: true, ...current }] : []), ...table.rows];
  for (const r of all) {
    const row = document.createElement("tr");
    if (r.project_id) row.dataset.project = r.project_id;
    if (r.current) row.className = "current";
    const verdict = cell("td", r.model.anti_vibration ? "pass" : "fail", r.model.anti_vibration ? "pass" : "fail");
    row.append(cell("td", r.name, "name"), ...ratingCells(r.model), verdict, measuredCell(r.measured));
    rows.push(row);
  }
  if (all.length <= 1) {
    const row = document.createElement("tr");
    const td = cell("td", "Tick saved projects to rate them side by side.", "hint");
    td.colSpan = 5;
    row.append(td);
    rows.push(row);
  }
  $("iso-compare-body").replaceChildren(...rows);
  $("iso-compare-rule").textContent = ruleText;
}
