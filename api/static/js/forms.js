// Forms generated from JSON schemas (the parameter models `GET /v1/plugins` returns), so a
// plugin installed later gets its form without a change here. Every control carries
// data-field = the scenario path the service names in its errors (e.g. planner.step_policy.steps).

export function el(tag, attrs = {}, ...children) {
  const node = document.createElement(tag);
  for (const [key, value] of Object.entries(attrs)) {
    if (value === null || value === undefined || value === false) continue;
    if (key === "text") node.textContent = value;
    else if (key.startsWith("on")) node.addEventListener(key.slice(2), value);
    else node.setAttribute(key, value === true ? "" : String(value));
  }
  for (const child of children) if (child) node.append(child);
  return node;
}

function resolve(schema, root) {
  if (schema && schema.$ref) {
    const name = schema.$ref.split("/").pop();
    return resolve((root.$defs || root.definitions || {})[name] || {}, root);
  }
  if (schema && Array.isArray(schema.anyOf)) {
    const real = schema.anyOf.filter((s) => s.type !== "null");
    if (real.length === 1) return { ...resolve(real[0], root), ...without(schema, "anyOf"), nullable: true };
  }
  if (schema && Array.isArray(schema.allOf) && schema.allOf.length === 1) {
    return { ...resolve(schema.allOf[0], root), ...without(schema, "allOf") };
  }
  return schema || {};
}

function without(object, key) {
  const copy = { ...object };
  delete copy[key];
  return copy;
}

/** One control for one property; `read()` gives its value or undefined when left empty. */
function control(key, prop, value, field, onChange) {
  const id = `f-${field.replace(/[^a-zA-Z0-9]+/g, "-")}`;
  const common = { id, "data-field": field, title: prop.description || null, onchange: onChange };
  let input;
  let read;
  if (Array.isArray(prop.enum)) {
    input = el("select", common, ...(prop.nullable ? [el("option", { value: "", text: "(default)" })] : []),
      ...prop.enum.map((v) => el("option", { value: JSON.stringify(v), text: String(v) })));
    if (value !== undefined) input.value = JSON.stringify(value);
    read = () => (input.value === "" ? undefined : JSON.parse(input.value));
  } else if (prop.type === "boolean") {
    input = el("input", { ...common, type: "checkbox" });
    input.checked = value ?? prop.default ?? false;
    read = () => input.checked;
  } else if (prop.type === "integer" || prop.type === "number") {
    input = el("input", {
      ...common,
      type: "number",
      step: prop.type === "integer" ? "1" : "any",
      placeholder: prop.default !== undefined && prop.default !== null ? String(prop.default) : "",
    });
    if (value !== undefined && value !== null) input.value = String(value);
    // Sent as typed, even when out of range: the service's error then names this box.
    read = () => (input.value.trim() === "" ? undefined : Number(input.value));
  } else if (prop.type === "string") {
    input = el("input", { ...common, type: "text", placeholder: prop.default ?? "" });
    if (value !== undefined && value !== null) input.value = String(value);
    read = () => (input.value === "" ? undefined : input.value);
  } else {
    // Arrays, objects, unions: JSON typed by hand, checked by the service.
    input = el("input", { ...common, type: "text", placeholder: prop.default !== undefined ? JSON.stringify(prop.default) : "JSON" });
    if (value !== undefined) input.value = JSON.stringify(value);
    read = () => {
      if (input.value.trim() === "") return undefined;
      try {
        return JSON.parse(input.value);
      } catch {
        return input.value; // the service says why it is not valid
      }
    };
  }
  const label = el("label", { for: id, text: prop.title || key });
  return { row: el("div", { class: "row" }, label, input), read };
}

/** A form for an object schema: {element, read()} with read() giving the filled-in values. */
export function schemaForm(schema, values, prefix, onChange) {
  const root = schema || {};
  const props = resolve(root, root).properties || {};
  const reads = [];
  const element = el("div", { class: "params" });
  for (const [key, raw] of Object.entries(props)) {
    const prop = resolve(raw, root);
    const { row, read } = control(key, prop, values?.[key], `${prefix}.${key}`, onChange);
    element.append(row);
    reads.push([key, read]);
  }
  const read = () => {
    const out = {};
    for (const [key, get] of reads) {
      const v = get();
      if (v !== undefined) out[key] = v;
    }
    return out;
  };
  return { element, read };
}

/** A plugin spec's name and parameters: "moore" or {"name": "moore", "range": 2}. */
export function splitSpec(spec) {
  if (spec && typeof spec === "object") {
    const { name, ...params } = spec;
    return { name, params };
  }
  return { name: spec ?? null, params: {} };
}

export function joinSpec(name, params) {
  return Object.keys(params).length ? { name, ...params } : name;
}

/**
 * A select of the plugins of one group plus the form of the chosen one's parameters.
 * `onChange(spec)` gets the new spec (undefined for "default" when `allowDefault`).
 */
export function pluginPicker(rows, spec, field, onChange, { allowDefault = false, testid = null } = {}) {
  const { name, params } = splitSpec(spec);
  const select = el("select", { "data-field": `${field}`, "data-testid": testid });
  if (allowDefault) select.append(el("option", { value: "", text: "(default)" }));
  for (const row of rows) {
    const usable = row.status === "ok";
    select.append(el("option", {
      value: row.name,
      text: usable ? row.name : `${row.name} (${row.status})`,
      disabled: !usable,
      title: row.error || row.description || null,
    }));
  }
  if (name && !rows.some((r) => r.name === name)) select.append(el("option", { value: name, text: `${name} (unknown)` }));
  select.value = name ?? "";
  const holder = el("div", { class: "plugin-params" });
  let form = null;
  const emit = () => {
    if (select.value === "") onChange(undefined);
    else onChange(joinSpec(select.value, form ? form.read() : {}));
  };
  const build = (values) => {
    holder.replaceChildren();
    const row = rows.find((r) => r.name === select.value);
    form = null;
    if (row && row.parameters && Object.keys(row.parameters.properties || {}).length) {
      form = schemaForm(row.parameters, values, field, emit);
      holder.append(form.element);
    }
    const about = row ? row.description : null;
    select.title = about || "";
  };
  select.addEventListener("change", () => {
    build({});
    emit();
  });
  build(params);
  return { element: el("div", { class: "picker" }, select, holder), select };
}
