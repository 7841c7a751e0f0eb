// The diagnosis result (docs/diagnosis.md, diagnosis JSON version 2) told in plain language.

import { formatValue } from "./params.js";

const QUANTITY_NAMES = {
  apparent_mass: "apparent mass",
  dynamic_stiffness: "glove dynamic stiffness",
  transmissibility: "transmissibility",
};

const KIND_TEXT = {
  magnitude_under: "the model's magnitude is below the measurement",
  magnitude_over: "the model's magnitude is above the measurement",
  phase: "the model's phase departs from the measurement",
};

const PART_TEXT = {
  hand: "the hand",
  glove: "the glove",
  coupling: "the coupling between hand and glove (or the measurement set-up)",
};

const VERDICT_TEXT = {
  no_mismatch: "The base model explains the measurements within their noise: nothing is missing.",
  explained: "Explained: the physics below accounts for every significant mismatch.",
  partly_explained: "Partly explained: the physics below accounts for some mismatches; others remain.",
  unexplained: "Not explained by any physics GloveLab knows: the mismatches below remain.",
};

function el(tag, text, className) {
  const node = document.createElement(tag);
  if (text != null) node.textContent = text;
  if (className) node.className = className;
  return node;
}

function pct(x) {
  return Number.isFinite(x) ? `${formatValue(100 * x, 3)} %` : "–";
}

function capital(text) {
  return `${text[0].toUpperCase()}${text.slice(1)}`;
}

function band(m) {
  return `${formatValue(m.f_low_hz, 3)}–${formatValue(m.f_high_hz, 3)} Hz`;
}

/** One sentence per mismatch band. */
export function mismatchSentence(m) {
  const what = QUANTITY_NAMES[m.quantity] || m.quantity;
  const kind = KIND_TEXT[m.kind] || m.kind;
  const size = m.kind === "phase" ? `${formatValue(m.size, 3)}°` : pct(m.size);
  return `${capital(what)}, ${band(m)}: ${kind} (by ${size}; ${formatValue(m.significance, 2)} σ).`;
}

/**
 * One sentence per unexplained feature: the bands of one feature (its magnitude and phase,
 * overlapping bands of one quantity) share its shape's description, strongest band first.
 */
export function unexplainedSentences(unexplained) {
  const features = new Map();
  for (const u of unexplained) {
    const key = u.description;
    if (!features.has(key)) features.set(key, []);
    features.get(key).push(u);
  }
  return [...features.values()].map((group) => {
    const bands = group.map(band).join(", ");
    const sigma = formatValue(Math.max(...group.map((u) => u.significance)), 2);
    const where = group.length > 1 ? `bands ${bands}; up to ${sigma} σ` : `${bands}; ${sigma} σ`;
    return `${capital(group[0].description)} (${where}).`;
  });
}

/** "k1 = 2500 N/m (95 %: 2100–2900)" with the unit of `spec(name)` and the interval if known. */
function parameterText(name, value, ci, spec) {
  const unit = spec(name) ? spec(name).unit : "";
  const u = unit && unit !== "1" ? `\u00a0${unit}` : "";
  const interval = Array.isArray(ci) && ci.every(Number.isFinite)
    ? ` (95 %: ${formatValue(ci[0], 3)}–${formatValue(ci[1], 3)})`
    : "";
  return `${name} = ${formatValue(value)}${u}${interval}`;
}

function list(items, className) {
  const ul = el("ul", null, className);
  for (const item of items) ul.append(typeof item === "string" ? el("li", item) : item);
  return ul;
}

/**
 * A DOM fragment that explains the diagnosis `result`; `spec(name)` gives a parameter's spec,
 * `effect(id)` an extension's description ({title, applies_to}) or null.
 */
export function describeDiagnosis(result, spec, effect = () => null) {
  const root = el("div", null, "finding");
  const leftOut = result.left_out || [];
  const mismatches = result.mismatches || [];
  const verdict = result.verdict || (leftOut.length ? "explained" : mismatches.length ? "unexplained" : "no_mismatch");
  root.dataset.verdict = verdict;
  const headline = el("p", null, `headline verdict-${verdict}`);
  headline.id = "diagnosis-headline";
  headline.append(el("strong", VERDICT_TEXT[verdict] || verdict));
  root.append(headline);

  if (leftOut.length) {
    root.append(el("h3", "Physics left out of the model"));
    const items = leftOut.map((e) => {
      const li = el("li", null, "effect");
      li.dataset.effect = e.effect;
      li.append(el("strong", e.title || e.effect), ` · probability ${pct(e.probability)}`);
      if (e.explanation) {
        const why = el("details", null, "explanation small");
        why.append(el("summary", "What it is and why"), el("p", e.explanation));
        li.append(why);
      }
      const ci = (e.evidence && e.evidence.parameter_ci95) || {};
      const fitted = Object.entries(e.parameters || {});
      if (fitted.length) {
        li.append(el("p", `Fitted: ${fitted.map(([n, v]) => parameterText(n, v, ci[n], spec)).join("; ")}.`, "small"));
      }
      const ev = e.evidence || {};
      const score = [`ΔBIC ${formatValue(ev.delta_bic, 3)}`];
      if (Number.isFinite(ev.held_out_chi2_reduction)) {
        score.push(`held-out χ² lower by ${formatValue(ev.held_out_chi2_reduction, 3)}`);
      }
      li.append(el("p", `Evidence: ${score.join(", ")}.`, "small hint"));
      return li;
    });
    const ul = list(items, "effects");
    ul.id = "diagnosis-effects";
    root.append(ul);
  }

  root.append(...attribution(result, leftOut, effect));

  const improvement = Object.entries(result.improvement || {});
  if (improvement.length) {
    const table = el("table", null, "improvement");
    table.id = "diagnosis-improvement";
    const caption = leftOut.length ? "calibrated base model → with the physics above" : "calibrated base → base refitted over the whole range";
    table.innerHTML =
      `<caption>RMS relative error: ${caption}</caption>` +
      "<thead><tr><th scope='col'>quantity</th><th scope='col'>before</th><th scope='col'>after</th></tr></thead>";
    const body = el("tbody");
    for (const [q, v] of improvement) {
      const row = el("tr");
      row.append(el("td", QUANTITY_NAMES[q] || q), el("td", pct(v.before)), el("td", pct(v.after)));
      body.append(row);
    }
    table.append(body);
    root.append(table);
  }

  const unexplained = result.unexplained || [];
  if (unexplained.length) {
    root.append(el("h3", "What remains unexplained"));
    const ul = list(unexplainedSentences(unexplained), "unexplained");
    ul.id = "diagnosis-unexplained";
    root.append(ul);
  }

  const alternatives = result.alternatives || [];
  if (alternatives.length) {
    // with nothing named, these sets were weighed but failed an acceptance rule
    root.append(el("h3", leftOut.length ? "Alternatives that come close"
      : "Weighed, but none passed the acceptance rules"));
    const names = (ids) => ids.map((id) => (effect(id) && effect(id).title) || id).join(" + ");
    const ul = list(alternatives.map((a) => `${names(a.effects)}: probability ${pct(a.probability)}, ΔBIC ${formatValue(a.delta_bic, 3)}.`), "alternatives");
    ul.id = "diagnosis-alternatives";
    root.append(ul);
  }

  if (mismatches.length) {
    const details = el("details", null, "mismatch-list");
    details.append(el("summary", `Where the calibrated base model and the measurements disagree (${mismatches.length})`));
    details.append(list(mismatches.map(mismatchSentence), "mismatches"));
    root.append(details);
  }
  const limitations = result.limitations || [];
  if (limitations.length) {
    root.append(el("h3", "What these data cannot tell"));
    const ul = list(limitations, "limitations small");
    ul.id = "diagnosis-limitations";
    root.append(ul);
  }
  const warnings = result.warnings || [];
  if (warnings.length) root.append(list(warnings, "warnings small"));
  return root;
}

/**
 * Where the mismatch lies. With physics named, its place (hand, glove, coupling) is said, and a
 * different place suggested by the mismatch pattern alone is said as such, never as a second
 * answer; without, the pattern's attribution is all there is.
 */
function attribution(result, leftOut, effect) {
  const part = (result.attribution || {}).transmissibility;
  const out = [];
  if (leftOut.length) {
    const places = [...new Set(leftOut.map((e) => (e.evidence && e.evidence.applies_to) || (effect(e.effect) || {}).applies_to).filter(Boolean))];
    if (places.length) {
      const p = el("p", `The named physics lies in ${places.map((x) => PART_TEXT[x] || x).join(" and ")}.`, "small");
      p.id = "diagnosis-attribution";
      out.push(p);
      if (part && part !== "none" && !places.includes(part)) {
        out.push(el("p", `The transmissibility mismatch alone looked like ${PART_TEXT[part] || part}; the refit with the named physics is what the data support.`, "small hint"));
      }
    }
  } else if (part && part !== "none") {
    const p = el("p", `The transmissibility mismatch points to ${PART_TEXT[part] || part}.`, "small");
    p.id = "diagnosis-attribution";
    out.push(p);
  }
  return out;
}

/** The job's stage in plain words: effect ids become their titles. */
export function plainStage(stage, effect = () => null) {
  if (!stage) return "";
  const text = stage.replace(/\s*\([^)]*\)\s*$/, "");
  const testing = /^testing (.+)$/.exec(text);
  if (testing) {
    const ids = testing[1].split(/\s*[+,]\s*/);
    return `testing: ${ids.map((id) => (effect(id) && effect(id).title) || id.replace(/_/g, " ")).join(" + ")}`;
  }
  return text.replace(/_/g, " ");
}
