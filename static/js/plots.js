// Plotly figures: magnitude (top) and phase (bottom) against a log frequency axis, one per quantity.

/* global Plotly */

export const QUANTITIES = ["transmissibility", "apparent_mass", "dynamic_stiffness"];

export const LABELS = {
  transmissibility: {
    title: "transmissibility", article: "a", figure: "Transmissibility to the palm",
    symbol: "|TR|", unit: "1", logY: false,
  },
  apparent_mass: {
    title: "apparent mass", article: "an", figure: "Apparent mass of the hand",
    symbol: "|M<sub>ap</sub>| [kg]", unit: "kg", logY: true,
  },
  dynamic_stiffness: {
    title: "dynamic stiffness", article: "a", figure: "Dynamic stiffness of the glove",
    symbol: "|K<sub>g</sub>| [N/m]", unit: "N/m", logY: true,
  },
};

const MAX_MARKERS = 120; // more measured points than this are drawn as a line only (fast redraws)

const STYLE = {
  model: { name: "model", color: "#1f5fbf", dash: "solid", width: 2.5 },
  measured: { name: "measured", color: "#444444", dash: "solid", width: 1.5, markers: true },
  impedance: { name: "impedance model", color: "#d9730d", dash: "dash", width: 2 },
  before: { name: "before: without the effect", color: "#8a8a8a", dash: "dot", width: 2 },
  after: { name: "after: with the effect", color: "#2a9d55", dash: "dashdot", width: 2.5 },
  comparison: { name: "compared", color: "#9a3fb0", dash: "longdash", width: 2 },
};

/** Colours of overlaid projects and datasets, in the order they are chosen. */
const OVERLAY_COLOURS = ["#9a3fb0", "#0b8a8a", "#c2185b", "#5c6bc0", "#5f8f1f", "#6d4c41"];

/** Median line and 25-75 % band over subjects (the server's numbers). */
function groupTraces(group) {
  const colour = "#b07d0b";
  const traces = [];
  for (const [part, axis] of [["magnitude", ["x", "y"]], ["phase_deg", ["x2", "y2"]]]) {
    const common = { type: "scatter", mode: "lines", x: group.frequency_hz, xaxis: axis[0], yaxis: axis[1], legendgroup: "group" };
    const phase = part === "phase_deg";
    traces.push(
      { ...common, uid: `group-q1-${part}`, name: "25 %", y: group.q1[part], line: { width: 0, color: colour }, showlegend: false, hoverinfo: "skip" },
      {
        ...common, uid: `group-q3-${part}`, name: `${group.label}: 25–75 % band`, y: group.q3[part],
        line: { width: 0, color: colour }, fill: "tonexty", fillcolor: "rgba(176, 125, 11, 0.25)",
        showlegend: !phase, hoverinfo: "skip",
      },
      {
        ...common, uid: `group-median-${part}`, name: `${group.label}: median${phase ? " (phase)" : ""}`, y: group.median[part],
        line: { width: 2, color: colour, dash: "dot" }, showlegend: !phase,
        hovertemplate: `median of ${group.members.length}<br>%{x:.4g} Hz: %{y:.4g}<extra></extra>`,
      },
    );
  }
  return traces;
}

/** Magnitude and phase traces of an overlaid project (model) or dataset (measured). */
function overlayTraces(overlay, series, index) {
  const colour = OVERLAY_COLOURS[index % OVERLAY_COLOURS.length];
  const measured = overlay.kind === "dataset";
  const style = { name: overlay.label, color: colour, dash: measured ? "solid" : "dash", width: measured ? 1.2 : 2, markers: measured };
  return seriesTraces(`overlay-${overlay.key}`, series.frequency_hz, series, overlay.label, style);
}

const BAND_COLOURS = {
  magnitude_under: "rgba(214, 69, 65, 0.14)",
  magnitude_over: "rgba(214, 69, 65, 0.14)",
  phase: "rgba(120, 80, 200, 0.14)",
};

const KIND_SHORT = { magnitude_under: "model low", magnitude_over: "model high", phase: "phase" };

export const PLOT_CONFIG = {
  responsive: true,
  displaylogo: false,
  modeBarButtonsToRemove: ["select2d", "lasso2d", "zoomIn2d", "zoomOut2d", "toggleSpikelines",
    "hoverClosestCartesian", "hoverCompareCartesian"],
  toImageButtonOptions: { format: "png", width: 1100, height: 650, scale: 1 },
};

/**
 * Magnitude and phase traces of one complex series ({real, imag, magnitude, phase_deg}); a
 * magnitude-only series (phase_deg null: an ISO 10819 transmissibility) has no phase trace.
 */
function seriesTraces(key, freq, series, label, style = STYLE[key]) {
  const s = label ? { ...style, name: label } : style;
  const markers = s.markers && freq.length <= MAX_MARKERS;
  const mode = markers ? "lines+markers" : "lines";
  const common = {
    type: "scatter",
    mode,
    x: freq,
    legendgroup: key,
    line: { color: s.color, dash: s.dash, width: s.width },
    hovertemplate: `${s.name}<br>%{x:.4g} Hz: %{y:.4g}<extra></extra>`,
  };
  if (markers) common.marker = { size: 3, color: s.color };
  const traces = [
    { ...common, uid: `${key}-mag`, name: s.name, y: series.magnitude, xaxis: "x", yaxis: "y" },
  ];
  if (series.phase_deg != null) {
    traces.push({
      ...common,
      uid: `${key}-phase`,
      name: `${s.name} (phase)`,
      y: series.phase_deg,
      xaxis: "x2",
      yaxis: "y2",
      showlegend: false,
    });
  }
  return traces;
}

const MARGIN = { l: 64, r: 12, t: 34, b: 76 };
const LABEL_FONT_PX = 11;
const LABEL_ROW_PX = 17; // one row of band labels above the magnitude plot
const CHAR_PX = 0.62 * LABEL_FONT_PX; // a generous mean glyph width of the sans-serif font

/**
 * Place one label per mismatch band above the magnitude plot (never over the curves): centred on
 * the band where it fits, shifted to stay inside the plot, and moved up a row while it would
 * overlap a label already placed. `xRange` is [lo, hi] in log10(Hz); `widthPx` the plot area.
 */
export function placeBandLabels(bands, xRange, widthPx) {
  const groups = new Map(); // one label per band, naming every kind of mismatch in it
  for (const band of bands) {
    const key = `${band.f_low_hz}-${band.f_high_hz}`;
    if (!groups.has(key)) groups.set(key, { band, kinds: [] });
    const kind = KIND_SHORT[band.kind] || band.kind;
    if (!groups.get(key).kinds.includes(kind)) groups.get(key).kinds.push(kind);
  }
  const [lo, hi] = xRange;
  const toPx = (f) => ((Math.log10(f) - lo) / (hi - lo)) * widthPx;
  const rows = []; // per row: occupied [left, right] pixel spans
  const labels = [];
  const sorted = [...groups.values()].sort((a, b) => a.band.f_low_hz - b.band.f_low_hz);
  for (const { band, kinds } of sorted) {
    const text = kinds.join(", ");
    const w = text.length * CHAR_PX + 8;
    const centre = toPx(Math.sqrt(band.f_low_hz * band.f_high_hz));
    const left = Math.min(Math.max(centre - w / 2, 0), Math.max(widthPx - w, 0));
    let row = rows.findIndex((spans) => spans.every(([a, b]) => left + w + 4 <= a || left >= b + 4));
    if (row < 0) {
      rows.push([]);
      row = rows.length - 1;
    }
    rows[row].push([left, left + w]);
    labels.push({ band, text, row, x: lo + ((left + w / 2) / widthPx) * (hi - lo) });
  }
  return { labels, rows: rows.length };
}

const RESIDUAL_PX = 110; // height of the residual panel under magnitude and phase

/** Normalised residuals (the server's, in noise standard deviations) on the third panel. */
function residualTraces(res) {
  // lines, not markers: one path per trace keeps the slider-to-redraw time low
  const common = { type: "scatter", mode: "lines", x: res.frequency_hz, xaxis: "x3", yaxis: "y3" };
  const traces = [
    {
      ...common,
      uid: "residual-mag",
      name: "residual: magnitude",
      y: res.magnitude,
      line: { color: "#1f5fbf", width: 1 },
      hovertemplate: "magnitude residual<br>%{x:.4g} Hz: %{y:.3g} σ<extra></extra>",
    },
  ];
  if (res.phase != null) { // null: a magnitude-only spectrum has no phase residual
    traces.push({
      ...common,
      uid: "residual-phase",
      name: "residual: phase",
      y: res.phase,
      line: { color: "#8a4fc8", width: 1, dash: "dot" },
      hovertemplate: "phase residual<br>%{x:.4g} Hz: %{y:.3g} σ<extra></extra>",
    });
  }
  return traces;
}

function layout(quantity, bands, xRange, widthPx, residuals = false) {
  const label = LABELS[quantity];
  const yaxis = {
    domain: [0.4, 1],
    type: label.logY ? "log" : "linear",
    title: { text: label.symbol, standoff: 4 },
    exponentformat: "power",
  };
  if (label.logY) yaxis.dtick = "D2"; // label 1, 2 and 5 of each decade, not every digit
  if (!label.logY) yaxis.rangemode = "tozero";
  const [lo, hi] = xRange;
  const shapes = [];
  const inRange = bands
    .map((b) => ({ ...b, f_low_hz: Math.max(b.f_low_hz, 10 ** lo), f_high_hz: Math.min(b.f_high_hz, 10 ** hi) }))
    .filter((b) => b.f_high_hz > b.f_low_hz);
  const panels = residuals ? ["y domain", "y2 domain", "y3 domain"] : ["y domain", "y2 domain"];
  for (const band of inRange) {
    const fill = BAND_COLOURS[band.kind] || BAND_COLOURS.magnitude_under;
    for (const yref of panels) {
      shapes.push({
        type: "rect",
        xref: "x",
        yref,
        x0: band.f_low_hz,
        x1: band.f_high_hz,
        y0: 0,
        y1: 1,
        fillcolor: fill,
        line: { width: 0 },
        layer: "below",
      });
    }
  }
  const placed = placeBandLabels(inRange, xRange, widthPx);
  const annotations = placed.labels.map(({ text, row, x }) => ({
    xref: "x",
    yref: "y domain",
    x, // log axes place annotations in log10
    y: 1,
    yanchor: "bottom",
    yshift: 2 + row * LABEL_ROW_PX,
    showarrow: false,
    text,
    font: { size: LABEL_FONT_PX, color: "#a0302c" },
    bgcolor: "rgba(255,255,255,0.85)",
    name: "band-label",
  }));
  const margin = { ...MARGIN, t: Math.max(MARGIN.t, 8 + placed.rows * LABEL_ROW_PX) };
  const extra = residuals ? RESIDUAL_PX : 0;
  const out = {
    margin,
    height: 420 + extra + margin.t - MARGIN.t,
    showlegend: true,
    legend: { orientation: "h", x: 0, y: -0.16, yanchor: "top", font: { size: 11 } },
    xaxis: { type: "log", anchor: "y", matches: "x2", showticklabels: false, showgrid: true, range: [lo, hi] },
    yaxis,
    xaxis2: { type: "log", anchor: "y2", range: [lo, hi], title: { text: "frequency [Hz]", standoff: 2 } },
    yaxis2: { domain: [0, 0.32], title: { text: "phase [deg]", standoff: 4 } },
    shapes,
    annotations,
    uirevision: quantity,
    font: { family: "system-ui, sans-serif", size: 12 },
    paper_bgcolor: "rgba(0,0,0,0)",
    plot_bgcolor: "#ffffff",
  };
  if (residuals) {
    // magnitude, phase and residual panels; the residuals' +-2 sigma band is shaded
    out.yaxis.domain = [0.47, 1];
    out.yaxis2.domain = [0.25, 0.41];
    out.xaxis2.title = undefined;
    out.xaxis2.showticklabels = false;
    out.xaxis3 = { type: "log", anchor: "y3", matches: "x2", range: [lo, hi], title: { text: "frequency [Hz]", standoff: 2 } };
    out.yaxis3 = { domain: [0, 0.19], title: { text: "resid. [σ]", standoff: 4 }, zeroline: true, rangemode: "normal" };
    out.shapes.push({
      type: "rect", xref: "x3 domain", x0: 0, x1: 1, yref: "y3", y0: -2, y1: 2,
      fillcolor: "rgba(42, 157, 85, 0.12)", line: { width: 0 }, layer: "below",
    });
    out.legend.y = -0.1;
  }
  return out;
}

/** [lo, hi] in log10(Hz) over every trace's frequencies. */
function frequencyRange(data) {
  let lo = Infinity;
  let hi = -Infinity;
  for (const t of data) {
    for (const f of t.x) {
      if (f > 0) {
        lo = Math.min(lo, f);
        hi = Math.max(hi, f);
      }
    }
  }
  return Number.isFinite(lo) && hi > lo ? [Math.log10(lo), Math.log10(hi)] : [0, 4];
}

/**
 * The figure of one quantity from the latest prediction and (optionally) a diagnosis result.
 * `prediction` is the POST /api/predict response; `diagnosis` the job result or null.
 */
export function figure(quantity, prediction, diagnosis, widthPx = 600) {
  const data = [];
  const measured = prediction.measured && prediction.measured[quantity];
  if (measured) data.push(...seriesTraces("measured", measured.frequency_hz, measured));
  if (quantity === "transmissibility" && prediction.impedance_transmissibility) {
    const imp = prediction.impedance_transmissibility;
    data.push(...seriesTraces("impedance", imp.frequency_hz, imp));
  }
  const curves = diagnosis && diagnosis.curves && diagnosis.curves[quantity];
  if (curves) {
    data.push(...seriesTraces("before", curves.base.frequency_hz, curves.base));
    data.push(...seriesTraces("after", curves.improved.frequency_hz, curves.improved));
  }
  const comparison = prediction.comparison;
  if (comparison) {
    data.push(...seriesTraces("comparison", comparison.frequency_hz, comparison.model[quantity], comparison.label));
  }
  const group = prediction.group;
  if (group && group.quantity === quantity) data.push(...groupTraces(group));
  (prediction.overlays || []).forEach((overlay, i) => {
    const series = overlay.series[quantity];
    if (series) data.push(...overlayTraces(overlay, series, i));
  });
  data.push(...seriesTraces("model", prediction.frequency_hz, prediction.model[quantity]));
  const bands = ((diagnosis && diagnosis.mismatches) || []).filter((m) => m.quantity === quantity);
  const range = frequencyRange(data);
  const res = prediction.residuals && prediction.residuals[quantity];
  if (res) data.push(...residualTraces(res));
  return { data, layout: layout(quantity, bands, range, widthPx, Boolean(res)) };
}

/** The width [px] of the plotting area of the div `id` (its width less the margins). */
function plotWidth(id) {
  const div = document.getElementById(id);
  return Math.max(120, (div ? div.clientWidth : 600) - MARGIN.l - MARGIN.r);
}

/** Draw (or update in place) the figure of `quantity` into its div `plot-<quantity>`. */
export function draw(quantity, prediction, diagnosis) {
  const { data, layout: lay } = figure(quantity, prediction, diagnosis, plotWidth(`plot-${quantity}`));
  return Plotly.react(`plot-${quantity}`, data, lay, PLOT_CONFIG);
}

/** A figure as a PNG data URL with its title drawn in (rendered in the browser). */
export function figurePng(divId, title) {
  const gd = document.getElementById(divId);
  const name = divId.replace(/^plot-/, "");
  const heading = title || (LABELS[name] && LABELS[name].figure) || name;
  const margin = { ...gd.layout.margin, t: (gd.layout.margin.t || MARGIN.t) + 34 };
  const layout = {
    ...gd.layout,
    margin,
    height: undefined,
    title: { text: heading, x: 0.01, xanchor: "left", y: 0.985, yanchor: "top", font: { size: 17 } },
    paper_bgcolor: "#ffffff",
  };
  return Plotly.toImage({ data: gd.data, layout }, { format: "png", width: 1100, height: 650 });
}

/** Download a figure as a PNG with its title (nothing leaves the browser). */
export async function downloadPng(divId, title) {
  const link = document.createElement("a");
  link.href = await figurePng(divId, title);
  link.download = `glovelab-${divId.replace(/^plot-/, "")}.png`;
  document.body.append(link);
  link.click();
  link.remove();
}
