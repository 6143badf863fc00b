// The side panel's editors, rebuilt from the model when it changes shape (an obstacle added,
// a scenario loaded). Each control writes straight into the model and calls `edited()`.

import { el, pluginPicker, schemaForm } from "./forms.js";

export const FALLBACK_PLANNERS = ["adaptive", "exact_time", "exact_length"];

/** Plugin rows by group, from GET /v1/plugins. */
export function groupPlugins(rows) {
  const groups = {};
  for (const row of rows) (groups[row.group] ||= []).push(row);
  return groups;
}

/** Planner rows: the caplan.planners group when the service has it, else the three built-ins.
 * The playground edits one robot, so planners for many agents (`agents: true`) are left out. */
export function plannerRows(groups) {
  const listed = (groups["caplan.planners"] || []).filter((row) => row.agents !== true);
  if (listed.length) return listed;
  return FALLBACK_PLANNERS.map((name) => ({ name, status: "ok", parameters: null, description: null }));
}

function numberRow(label, value, field, onValue, { testid = null, placeholder = "", step = "any" } = {}) {
  const id = `f-${field.replace(/[^a-zA-Z0-9]+/g, "-")}`;
  const input = el("input", { id, type: "number", step, "data-field": field, "data-testid": testid, placeholder });
  if (value !== undefined && value !== null) input.value = String(value);
  input.addEventListener("change", () => onValue(input.value.trim() === "" ? undefined : Number(input.value)));
  return el("div", { class: "row" }, el("label", { for: id, text: label }), input);
}

function checkRow(label, checked, field, onValue) {
  const id = `f-${field.replace(/[^a-zA-Z0-9]+/g, "-")}`;
  const input = el("input", { id, type: "checkbox", "data-field": field });
  input.checked = checked;
  input.addEventListener("change", () => onValue(input.checked));
  return el("div", { class: "row" }, el("label", { for: id, text: label }), input);
}

function pickerRow(label, rows, spec, field, onSpec, options) {
  const { element } = pluginPicker(rows, spec, field, onSpec, options);
  return el("div", { class: "row" }, el("label", { text: label }), element);
}

function setOrDelete(object, key, value) {
  if (value === undefined) delete object[key];
  else object[key] = value;
}

export class Panels {
  constructor(groups, edited) {
    this.groups = groups;
    this.edited = edited;
    this.selected = -1; // the obstacle that shift-click adds seed cells to
  }

  rows(group) {
    return this.groups[group] || [];
  }

  build(model) {
    this.model = model;
    this.buildPlannerSelect();
    this.buildPlannerSettings();
    this.buildRobot();
    this.buildObstacles();
    this.buildEvents();
    this.buildHazards();
  }

  buildPlannerSelect() {
    const select = document.getElementById("planner");
    const rows = plannerRows(this.groups);
    select.replaceChildren(...rows.map((r) => el("option", { value: r.name, text: r.name, disabled: r.status !== "ok" })));
    const name = this.model.planner.name ?? "adaptive";
    if (!rows.some((r) => r.name === name)) select.append(el("option", { value: name, text: `${name} (unknown)` }));
    select.value = name;
    select.onchange = () => {
      this.model.planner = { name: select.value, ...pick(this.model.planner, ["heuristic", "step_policy"]) };
      this.buildPlannerSettings();
      this.edited();
    };
  }

  /** Heuristic, step policy and, when the planner plugin declares some, its own parameters. */
  buildPlannerSettings() {
    const planner = this.model.planner;
    const box = document.getElementById("planner-settings");
    box.replaceChildren(
      pickerRow("Heuristic", this.rows("caplan.heuristics"), planner.heuristic, "planner.heuristic",
        (spec) => { setOrDelete(planner, "heuristic", spec); this.edited(); },
        { allowDefault: true, testid: "heuristic-select" }),
      pickerRow("Step policy", this.rows("caplan.step_policies"), planner.step_policy, "planner.step_policy",
        (spec) => { setOrDelete(planner, "step_policy", spec); this.edited(); },
        { allowDefault: true, testid: "step-policy-select" }),
    );
    const row = plannerRows(this.groups).find((r) => r.name === planner.name);
    if (row && row.parameters && Object.keys(row.parameters.properties || {}).length) {
      const form = schemaForm(row.parameters, planner, "planner", () => {
        const values = form.read();
        for (const key of Object.keys(row.parameters.properties)) setOrDelete(planner, key, values[key]);
        this.edited();
      });
      box.append(form.element);
    }
    const params = document.getElementById("planner-params");
    params.textContent = row && row.description ? row.description : "";
  }

  buildRobot() {
    const robot = this.model.robot;
    document.getElementById("robot-settings").replaceChildren(
      pickerRow("Moves", this.rows("caplan.neighborhoods"), robot.neighborhood, "robot.neighborhood",
        (spec) => { setOrDelete(robot, "neighborhood", spec); this.edited(); }, { allowDefault: true }),
      checkRow("Corner cutting", Boolean(robot.corner_cutting), "robot.corner_cutting",
        (on) => { setOrDelete(robot, "corner_cutting", on || undefined); this.edited(); }),
    );
  }

  buildObstacles() {
    const box = document.getElementById("obstacles");
    const items = this.model.obstacles.map((o, i) => this.obstacleEditor(o, `obstacles[${i}]`, i));
    if (items.length === 0) items.push(el("p", { class: "hint", text: "No obstacles: choose the Obstacle tool and click the grid." }));
    box.replaceChildren(...items);
  }

  /** The editor of one obstacle; `index` is its place in obstacles (-1 inside an event). */
  obstacleEditor(o, field, index) {
    const change = (key) => (value) => { setOrDelete(o, key, value); this.edited(); };
    const idInput = el("input", { type: "text", value: o.id ?? "", "data-field": `${field}.id`, "aria-label": "id" });
    idInput.addEventListener("change", () => { setOrDelete(o, "id", idInput.value || undefined); this.edited(); });
    const parts = [
      el("legend", { text: `${index >= 0 ? "Obstacle" : "Surprise obstacle"} ${o.id ?? index}` }),
      el("div", { class: "row" }, el("label", { text: "id" }), idInput),
      numberRow("Rate (rings/step)", o.rate, `${field}.rate`, change("rate"), { testid: index >= 0 ? `obstacle-${index}-rate` : null }),
      pickerRow("Neighbourhood", this.rows("caplan.neighborhoods"), o.neighborhood, `${field}.neighborhood`,
        change("neighborhood"), { allowDefault: true }),
    ];
    if (index >= 0) parts.push(numberRow("Appears at", o.appears_at, `${field}.appears_at`, change("appears_at"), { placeholder: "0", step: "1" }));
    parts.push(
      numberRow("Max extent", o.max_extent, `${field}.max_extent`, change("max_extent"), { placeholder: "unbounded", step: "1" }),
      checkRow("Through walls", o.through_walls ?? true, `${field}.through_walls`,
        (on) => { setOrDelete(o, "through_walls", on ? undefined : false); this.edited(); }),
      el("div", { class: "row", "data-field": `${field}.cells` }, el("label", { text: "Seed" }), el("span", { text: `${o.cells.length} cell(s)` })),
    );
    if (index >= 0) {
      parts.push(el("div", { class: "buttons" },
        el("button", { type: "button", text: "Select (shift-click adds cells)", onclick: () => this.select(index) }),
        el("button", { type: "button", text: "Delete", onclick: () => { this.model.obstacles.splice(index, 1); this.selected = -1; this.buildObstacles(); this.edited(); } }),
      ));
    }
    // Folded unless selected; an error at one of its fields opens it (errors.js).
    const [legend, ...rest] = parts;
    const fold = el("details", { open: index === this.selected || index < 0 },
      el("summary", { text: `${legend.textContent}: rate ${o.rate ?? "?"}, ${o.cells.length} seed cell(s)` }), ...rest);
    const set = el("fieldset", { "data-field": field, "data-testid": index >= 0 ? `obstacle-${index}` : null }, fold);
    if (index === this.selected) set.classList.add("selected");
    return set;
  }

  select(index) {
    this.selected = index;
    this.buildObstacles();
    document.getElementById("obstacles-box").open = true;
  }

  buildEvents() {
    const box = document.getElementById("events");
    const items = this.model.events.map((e, i) => {
      const field = `events[${i}]`;
      const remove = el("button", { type: "button", text: "Delete", onclick: () => { this.model.events.splice(i, 1); this.buildEvents(); this.edited(); } });
      const at = numberRow("At time", e.at, `${field}.at`, (v) => { setOrDelete(e, "at", v); this.edited(); }, { step: "1" });
      if (e.type === "add_obstacle") {
        return el("div", { class: "event", "data-field": field }, at, this.obstacleEditor(e.obstacle, `${field}.obstacle`, -1), remove);
      }
      const what = e.type === "move_goal" ? `goal moves to [${e.goal}]` : e.type;
      return el("fieldset", { "data-field": field }, el("legend", { text: what }), at, remove);
    });
    if (items.length === 0) items.push(el("p", { class: "hint", text: "No events: the Surprise and Goal-moves tools add them at time t." }));
    box.replaceChildren(...items);
  }

  buildHazards() {
    const box = document.getElementById("hazards");
    const hazards = this.model.extra.hazards || [];
    const items = hazards.map((h, i) => {
      const field = `hazards[${i}]`;
      return el("fieldset", { "data-field": field },
        el("legend", { text: `Hazard ${h.id ?? i} (${(h.arrival || []).length} rows)` }),
        numberRow("Units per step", h.per_step, `${field}.per_step`, (v) => { setOrDelete(h, "per_step", v); this.edited(); }),
        el("button", { type: "button", text: "Delete", onclick: () => {
          hazards.splice(i, 1);
          if (hazards.length === 0) delete this.model.extra.hazards;
          this.buildHazards();
          this.edited();
        } }),
      );
    });
    if (items.length === 0) items.push(el("p", { class: "hint", text: "No hazard rasters: open an ESRI .asc of arrival times." }));
    box.replaceChildren(...items);
  }
}

function pick(object, keys) {
  const out = {};
  for (const key of keys) if (object[key] !== undefined) out[key] = object[key];
  return out;
}

