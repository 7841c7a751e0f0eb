// Parameter sliders built from GET /api/models: one labelled range + number field per parameter.

const STEPS = 400; // slider resolution: positions per full range (log10 units when logarithmic)

const GROUP_TITLES = { hand: "Hand", glove: "Glove" };

/** Format a value to `digits` significant digits without trailing noise. */
export function formatValue(value, digits = 4) {
  if (value == null || !Number.isFinite(value)) return "–";
  const abs = Math.abs(value);
  if (abs !== 0 && (abs < 1e-3 || abs >= 1e5)) return value.toExponential(digits - 1);
  return String(Number(value.toPrecision(digits)));
}

function clamp(value, lo, hi) {
  return Math.min(hi, Math.max(lo, value));
}

/** One parameter: its slider, number field and value (the slider position is log10 when `log`). */
class ParamControl {
  constructor(spec, onChange) {
    this.spec = spec;
    this.value = spec.default;
    this.onChange = onChange;
    const id = `slider-${spec.name}`;
    const row = document.createElement("div");
    row.className = "param";
    row.dataset.name = spec.name;
    row.dataset.group = spec.group;

    const label = document.createElement("label");
    label.htmlFor = id;
    label.className = "param-label";
    label.innerHTML = `<span class="sym"></span><span class="desc"></span>`;
    label.querySelector(".sym").textContent = spec.name;
    label.querySelector(".desc").textContent = spec.description || "";
    label.title = spec.description || spec.name;

    const range = document.createElement("input");
    range.type = "range";
    range.id = id;
    range.name = spec.name;
    range.dataset.log = spec.log ? "true" : "false";
    const [lo, hi] = this.positionBounds();
    range.min = String(lo);
    range.max = String(hi);
    range.step = String((hi - lo) / STEPS);

    const number = document.createElement("input");
    number.type = "number";
    number.id = `value-${spec.name}`;
    number.name = `value-${spec.name}`;
    number.step = "any";
    number.min = String(spec.min);
    number.max = String(spec.max);
    number.setAttribute("aria-label", `${spec.name} value in ${spec.unit || "1"}`);

    const unit = document.createElement("span");
    unit.className = "unit";
    unit.textContent = spec.unit || "–";

    range.addEventListener("input", () => {
      this.set(this.fromPosition(Number(range.value)), { fromSlider: true });
      this.onChange(spec.name);
    });
    number.addEventListener("change", () => {
      const parsed = Number(number.value);
      if (number.value.trim() === "" || !Number.isFinite(parsed)) {
        number.setCustomValidity(`${spec.name} must be a number`);
        number.reportValidity();
        return;
      }
      number.setCustomValidity("");
      this.set(clamp(parsed, spec.min, spec.max));
      this.onChange(spec.name);
    });

    row.append(label, range, number, unit);
    this.row = row;
    this.range = range;
    this.number = number;
    this.set(spec.default);
  }

  positionBounds() {
    const { min, max, log } = this.spec;
    return log ? [Math.log10(min), Math.log10(max)] : [min, max];
  }

  toPosition(value) {
    return this.spec.log ? Math.log10(value) : value;
  }

  fromPosition(position) {
    return this.spec.log ? 10 ** position : position;
  }

  set(value, { fromSlider = false } = {}) {
    this.value = clamp(value, this.spec.min, this.spec.max);
    if (!fromSlider) this.range.value = String(this.toPosition(this.value));
    this.number.value = String(Number(this.value.toPrecision(6)));
    this.range.setAttribute("aria-valuetext", `${formatValue(this.value)} ${this.spec.unit || ""}`.trim());
  }
}

/** All parameter controls: the base model's groups plus the active extensions' groups. */
export class ParamPanel {
  constructor(slidersEl, extensionsEl, onChange) {
    this.slidersEl = slidersEl;
    this.extensionsEl = extensionsEl;
    this.onChange = onChange;
    this.controls = new Map(); // name -> ParamControl (base and every extension)
    this.extensions = new Map(); // id -> {spec, fieldset, checkbox}
  }

  build(models) {
    const model = models.models[0];
    this.modelName = model.name;
    this.slidersEl.replaceChildren();
    const groups = new Map();
    for (const spec of model.parameters) {
      const group = spec.group || "hand";
      if (!groups.has(group)) groups.set(group, []);
      groups.get(group).push(spec);
    }
    for (const [group, specs] of groups) {
      this.slidersEl.append(this.fieldset(GROUP_TITLES[group] || group, specs, `group-${group}`));
    }
    this.extensionsEl.replaceChildren();
    for (const ext of models.extensions || []) {
      const fieldset = this.fieldset(ext.title || ext.name, ext.parameters, `group-${ext.name}`);
      fieldset.hidden = true;
      fieldset.classList.add("extension-params");
      this.slidersEl.append(fieldset);
      const item = document.createElement("label");
      item.className = "extension";
      const checkbox = document.createElement("input");
      checkbox.type = "checkbox";
      checkbox.name = "extension";
      checkbox.value = ext.name;
      checkbox.id = `ext-${ext.name}`;
      checkbox.addEventListener("change", () => {
        fieldset.hidden = !checkbox.checked;
        this.onChange(null);
      });
      const text = document.createElement("span");
      text.textContent = ext.title || ext.name;
      text.title = `${ext.name} (${ext.applies_to || ""})`;
      item.append(checkbox, text);
      this.extensionsEl.append(item);
      this.extensions.set(ext.name, { spec: ext, fieldset, checkbox });
    }
    if (!this.extensions.size) {
      this.extensionsEl.textContent = "No extensions available.";
    }
  }

  fieldset(title, specs, id) {
    const fieldset = document.createElement("fieldset");
    fieldset.className = "param-group";
    fieldset.id = id;
    const legend = document.createElement("legend");
    legend.textContent = title;
    fieldset.append(legend);
    for (const spec of specs) {
      const control = new ParamControl(spec, (name) => this.onChange(name));
      this.controls.set(spec.name, control);
      fieldset.append(control.row);
    }
    return fieldset;
  }

  activeExtensions() {
    return [...this.extensions].filter(([, e]) => e.checkbox.checked).map(([name]) => name);
  }

  setExtensions(names) {
    const wanted = new Set(names || []);
    for (const [name, ext] of this.extensions) {
      ext.checkbox.checked = wanted.has(name);
      ext.fieldset.hidden = !ext.checkbox.checked;
    }
  }

  /** Names of the parameters that are in play: the base model and the active extensions. */
  activeNames() {
    const inactive = new Set();
    for (const [, ext] of this.extensions) {
      if (!ext.checkbox.checked) for (const p of ext.spec.parameters) inactive.add(p.name);
    }
    return [...this.controls.keys()].filter((n) => !inactive.has(n));
  }

  /** Every active parameter's current value. */
  values() {
    return Object.fromEntries(this.activeNames().map((n) => [n, this.controls.get(n).value]));
  }

  /** The active parameters that differ from their defaults (what the API needs to know). */
  overrides() {
    const out = {};
    for (const name of this.activeNames()) {
      const c = this.controls.get(name);
      if (c.value !== c.spec.default) out[name] = c.value;
    }
    return out;
  }

  /** Set the known parameters of `values`; ignores names the page does not show. */
  setValues(values) {
    for (const [name, value] of Object.entries(values || {})) {
      const control = this.controls.get(name);
      if (control && Number.isFinite(value)) control.set(value);
    }
  }

  resetDefaults() {
    for (const control of this.controls.values()) control.set(control.spec.default);
  }

  spec(name) {
    const control = this.controls.get(name);
    return control ? control.spec : null;
  }
}
