// Results downloads: a tidy CSV of every plotted series and a JSON of the whole assessment.

const CSV_HEADER = ["series", "quantity", "frequency_hz", "real", "imag", "magnitude", "phase_deg"];

function rows(series, quantity, freq, c) {
  return freq.map((f, i) => [series, quantity, f, c.real[i], c.imag[i], c.magnitude[i], c.phase_deg[i]]);
}

/** CSV text: `#` comment lines with the parameters, then one row per series point. */
export function resultsCsv({ prediction, parameters, extensions }) {
  const lines = [
    "# GloveLab results",
    `# parameters: ${Object.entries(parameters).map(([n, v]) => `${n}=${v}`).join(" ")}`,
    `# extensions: ${extensions.join(" ") || "none"}`,
    CSV_HEADER.join(","),
  ];
  const table = [];
  for (const [q, c] of Object.entries(prediction.model)) table.push(...rows("model", q, prediction.frequency_hz, c));
  for (const [q, m] of Object.entries(prediction.measured || {})) table.push(...rows("measured", q, m.frequency_hz, m));
  const imp = prediction.impedance_transmissibility;
  if (imp) table.push(...rows("impedance_model", "transmissibility", imp.frequency_hz, imp));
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
