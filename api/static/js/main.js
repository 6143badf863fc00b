// The playground's wiring: load plugins and examples from the service, keep one scenario model,
// and connect the editors, the live run, the timeline, the comparison and the downloads.

import * as api from "./api.js";
import { COLOURS, routeColour } from "./colors.js";
import { Canvas } from "./draw.js";
import { clearErrors, showError } from "./errors.js";
import { parseEsriAscii, parseMovingAI } from "./files.js";
import { el } from "./forms.js";
import { download, jsonBlob, recall, remember, scenarioFromFragment, shareFragment } from "./keep.js";
import { CompareLayer, PredictionLayer, RunLayer, intervalAt } from "./layers.js";
import { Model } from "./model.js";
import { FALLBACK_PLANNERS, Panels, groupPlugins, plannerRows } from "./panels.js";
import { Runner } from "./runner.js";
import { Timeline } from "./timeline.js";

const $ = (id) => document.getElementById(id);
const MAX_PREVIEW_END = 5000; // the timeline's end before any run: the last finite T, capped
const MAX_COMPARED = 3;

const page = {
  model: new Model(20, 10),
  groups: {},
  examples: [],
  limits: null,
  field: null,
  fieldRequest: null,
  fieldTimer: null,
  canvas: new Canvas($("grid")),
  run: new RunLayer(),
  compared: new CompareLayer(),
  predicted: new PredictionLayer(predictionFor),
};
page.predicted.onReady = () => redraw();
page.canvas.layers.push(page.predicted, page.compared, page.run);
page.timeline = new Timeline(() => redraw());
page.runner = new Runner({ onState: runState, onInterval: runInterval, onResult: runResult, onError: runError });
page.panels = new Panels(page.groups, edited);

function scenario() {
  return page.model.toScenario();
}

/** What the planner knew when `interval` began (surprises up to then), predicted at its horizon. */
async function predictionFor(interval) {
  const known = scenario();
  if (known.events) known.events = known.events.filter((e) => e.at <= interval.start_time);
  return (await api.predict(known, interval.horizon)).occupied;
}

function busy() {
  return page.runner.state === "running" || page.runner.state === "paused";
}

// ---- drawing and time -------------------------------------------------------------------

function redraw() {
  page.canvas.render(page.model, page.timeline.t);
  showInterval(page.timeline.t);
}

function showInterval(t) {
  const intervals = page.run.intervals;
  const current = intervalAt(intervals, t);
  if (!current) {
    $("ts").textContent = "–";
    return;
  }
  const policy = current.policy_step !== undefined && current.policy_step !== current.step ? ` (policy ${current.policy_step})` : "";
  $("ts").textContent = `${intervals.indexOf(current) + 1} of ${intervals.length}: from t = ${current.start_time}, Ts = ${current.step}${policy}, horizon ${current.horizon}`;
}

/** The time the colours run to: the last step of what was run, or the last finite T before. */
function colourEnd() {
  const ends = [];
  if (page.run.result) ends.push(page.run.lastTime);
  for (const r of page.compared.runs) ends.push(r.result.trajectory.length - 1);
  if (ends.length) return Math.max(...ends);
  return previewEnd();
}

function previewEnd() {
  if (!page.field) return 0;
  let last = 0;
  for (const v of page.field.times) if (v !== page.field.never && v > last) last = v;
  return Math.min(last, MAX_PREVIEW_END);
}

function recolour() {
  const end = colourEnd();
  if (page.field) page.canvas.setField(page.field, end);
  if (!busy()) page.timeline.setEnd(end);
}

function scheduleField() {
  clearTimeout(page.fieldTimer);
  page.fieldTimer = setTimeout(refreshField, 250);
}

async function refreshField() {
  clearTimeout(page.fieldTimer);
  page.fieldRequest?.abort();
  const controller = new AbortController();
  page.fieldRequest = controller;
  try {
    const field = await api.field(scenario(), controller.signal);
    if (controller !== page.fieldRequest) return;
    page.field = field;
    recolour();
    redraw();
  } catch (err) {
    if (err.name !== "AbortError" && !busy()) showError(err);
  }
}

// ---- editing ----------------------------------------------------------------------------

/** After any change of the scenario: forget old results, keep it, refresh the field. */
function edited() {
  if (busy()) page.runner.cancel(); // the run was for a scenario that no longer is
  clearErrors();
  page.run.clear();
  page.predicted.clear();
  page.compared.runs = [];
  showTable();
  showLegend();
  setReadout({ status: "edited" });
  remember(scenario());
  scheduleField();
  redraw();
}

function rebuilt() {
  page.panels.build(page.model);
  edited();
}

function loadModel(model) {
  page.runner.cancel();
  page.model = model;
  page.field = null;
  page.canvas.setField(null, 0);
  page.canvas.fit(model.width, model.height);
  $("grid-width").value = String(model.width);
  $("grid-height").value = String(model.height);
  page.panels.selected = -1;
  page.timeline.setEnd(0);
  rebuilt();
  refreshField();
}

function loadScenario(data) {
  try {
    loadModel(Model.fromScenario(data));
  } catch (err) {
    showError({ code: "INVALID_SCENARIO", message: err.message, field: err.field ?? null });
  }
}

function tool() {
  return document.querySelector('input[name="tool"]:checked').value;
}

function same(a, b) {
  return a[0] === b[0] && a[1] === b[1];
}

/** Pointer editing: drag start/goal, paint or erase walls, seed obstacles and surprises. */
function wireCanvas() {
  const canvas = $("grid");
  let stroke = null; // {kind: "start" | "goal" | "wall", paint: bool}
  const apply = (cell) => {
    const model = page.model;
    if (stroke.kind === "start" || stroke.kind === "goal") {
      if (!model.isWall(...cell)) model[stroke.kind] = cell;
    } else if (stroke.kind === "wall" && !same(cell, model.start) && !same(cell, model.goal)) {
      model.setWall(...cell, stroke.paint);
    }
    page.canvas.render(model, page.timeline.t);
  };
  canvas.addEventListener("pointerdown", (event) => {
    const cell = page.canvas.cellAt(event);
    if (!cell || busy()) return;
    const model = page.model;
    const chosen = tool();
    if (same(cell, model.start) || chosen === "start") stroke = { kind: "start" };
    else if (same(cell, model.goal) || chosen === "goal") stroke = { kind: "goal" };
    else if (chosen === "wall") stroke = { kind: "wall", paint: !model.isWall(...cell) };
    else if (chosen === "erase") stroke = { kind: "wall", paint: false };
    else {
      clickTool(chosen, cell, event.shiftKey);
      return;
    }
    canvas.setPointerCapture(event.pointerId);
    apply(cell);
  });
  canvas.addEventListener("pointermove", (event) => {
    if (!stroke) return;
    const cell = page.canvas.cellAt(event);
    if (cell) apply(cell);
  });
  const end = () => {
    if (!stroke) return;
    stroke = null;
    edited();
  };
  canvas.addEventListener("pointerup", end);
  canvas.addEventListener("pointercancel", end);
}

function clickTool(chosen, cell, shift) {
  const model = page.model;
  const at = Math.max(0, Number.parseInt($("event-at").value, 10) || 0);
  if (chosen === "obstacle") {
    const hit = model.obstacleAt(...cell);
    const selected = model.obstacles[page.panels.selected];
    if (shift && selected && hit < 0) selected.cells.push(cell);
    else if (hit >= 0) {
      page.panels.select(hit);
      return;
    } else page.panels.selected = model.addObstacle(...cell);
  } else if (chosen === "surprise") model.addSurprise(...cell, at);
  else if (chosen === "move_goal") model.addGoalMove(...cell, at);
  rebuilt();
}

// ---- the live run -------------------------------------------------------------------------

function setReadout({ status, arrival = "–", length = "–", replans = "–" }) {
  $("status").textContent = status;
  $("arrival").textContent = String(arrival);
  $("length").textContent = String(length);
  $("replans").textContent = String(replans);
}

function runState(state) {
  $("run").disabled = busy();
  $("compare").disabled = busy();
  $("pause").disabled = !(state === "running" || state === "paused");
  $("pause").textContent = state === "paused" ? "Resume" : "Pause";
  $("cancel").disabled = !busy();
  if (state !== "done") $("status").textContent = state;
}

function runInterval(interval) {
  page.run.intervals.push(interval);
  page.predicted.intervals = page.run.intervals;
  $("replans").textContent = String(page.run.intervals.length);
  page.timeline.setEnd(Math.max(page.timeline.end, page.run.lastTime));
  page.timeline.set(page.run.lastTime); // follow the robot while it runs
}

function runResult(result) {
  page.run.result = result;
  page.run.intervals = result.intervals;
  page.predicted.intervals = result.intervals;
  setReadout({
    status: result.status,
    arrival: result.arrival_time ?? "none",
    length: result.path_length.toFixed(2),
    replans: result.stats.replans,
  });
  recolour();
  page.timeline.setEnd(colourEnd());
  page.timeline.set(page.run.lastTime);
  showLegend();
}

function runError(error) {
  showError(error);
}

function startRun() {
  clearErrors();
  page.timeline.pause();
  page.run.clear();
  page.predicted.clear();
  page.run.planner = page.model.planner.name ?? "adaptive";
  page.runner.paceMs = Number($("pace").value);
  setReadout({ status: "running" });
  showLegend();
  page.timeline.setEnd(0);
  refreshField();
  page.runner.start(scenario());
}

// ---- comparing planners ---------------------------------------------------------------------

function buildCompareChoices() {
  const rows = plannerRows(page.groups).filter((r) => r.status === "ok");
  // The paper's three are ticked when the service has them; otherwise the first three listed.
  const classic = rows.filter((r) => FALLBACK_PLANNERS.includes(r.name));
  const ticked = new Set((classic.length ? classic : rows).slice(0, MAX_COMPARED).map((r) => r.name));
  $("compare-choices").replaceChildren(
    ...rows.map((r) => el("label", { class: "choice" },
      el("input", { type: "checkbox", value: r.name, checked: ticked.has(r.name), "data-testid": `compare-${r.name}` }),
      ` ${r.name} `)),
  );
}

async function compare() {
  const names = [...$("compare-choices").querySelectorAll("input:checked")].map((i) => i.value);
  clearErrors();
  if (names.length < 1 || names.length > MAX_COMPARED) {
    showError({ code: "COMPARE", message: `choose one to ${MAX_COMPARED} planners, not ${names.length}`, field: null });
    return;
  }
  const base = scenario();
  $("compare").disabled = true;
  $("run").disabled = true;
  $("status").textContent = "comparing";
  try {
    const runs = [];
    for (const name of names) {
      const result = await api.plan({ ...base, planner: { ...base.planner, name } });
      runs.push({ planner: name, result });
    }
    page.compared.runs = runs;
    $("status").textContent = "compared";
    showTable();
    recolour();
    page.timeline.setEnd(colourEnd());
    page.timeline.set(colourEnd());
    showLegend();
  } catch (err) {
    showError(err);
    $("status").textContent = "failed";
  } finally {
    $("compare").disabled = false;
    $("run").disabled = false;
  }
}

function swatch(colour, dashed = false) {
  const box = el("span", { class: dashed ? "swatch dashed" : "swatch" });
  box.style.background = colour; // CSSOM, not an inline style attribute: allowed by the CSP
  return box;
}

function showTable() {
  const rows = page.compared.runs.map(({ planner, result }, i) => el("tr", { "data-testid": "compare-row" },
    el("td", {}, swatch(routeColour(planner, i)), ` ${planner}`),
    el("td", { text: result.status }),
    el("td", { text: String(result.arrival_time ?? "none") }),
    el("td", { text: result.path_length.toFixed(2) }),
    el("td", { text: String(result.stats.replans) }),
    el("td", { text: result.stats.planning_ms.toFixed(1) }),
  ));
  $("compare-table").tBodies[0].replaceChildren(...rows);
}

function showLegend() {
  const items = [];
  if (page.run.intervals.length) {
    const colour = routeColour(page.run.planner, 0);
    items.push(el("li", {}, swatch(colour), `${page.run.planner}: executed`));
    items.push(el("li", {}, swatch(colour, true), "current plan"));
    if (page.predicted.visible) items.push(el("li", {}, swatch(COLOURS.predicted), "predicted at the horizon"));
  }
  page.compared.runs.forEach(({ planner }, i) => items.push(el("li", {}, swatch(routeColour(planner, i)), planner)));
  items.push(el("li", { text: "cells: coloured by the time they are reached (viridis, dark = early)" }));
  $("legend").replaceChildren(...items);
}

// ---- keeping ------------------------------------------------------------------------------

function slug() {
  return (page.model.name || "scenario").toLowerCase().replace(/[^a-z0-9]+/g, "-").replace(/^-|-$/g, "") || "scenario";
}

async function guarded(work) {
  clearErrors();
  try {
    await work();
  } catch (err) {
    showError(err);
  }
}

function wireDownloads() {
  $("dl-scenario").onclick = () => download(`${slug()}.json`, jsonBlob(scenario()));
  $("dl-json").onclick = () => guarded(async () => {
    const result = page.run.result ?? (await api.plan(scenario()));
    download(`${slug()}-result.json`, jsonBlob(result));
  });
  for (const [id, format, ext] of [["dl-geojson", "geojson", "geojson"], ["dl-csv", "csv", "csv"]]) {
    $(id).onclick = () => guarded(async () => {
      const { text, type } = await api.planAs(scenario(), format);
      download(`${slug()}-result.${ext}`, new Blob([text], { type }));
    });
  }
  $("dl-png").onclick = () => guarded(async () => {
    const names = page.compared.runs.map((r) => r.planner);
    const planner = page.model.planner.name;
    const options = names.length > 1 && names.every((n) => FALLBACK_PLANNERS.includes(n))
      ? { compare: names }
      : { planner: FALLBACK_PLANNERS.includes(planner) ? planner : null };
    download(`${slug()}.png`, await api.render(scenario(), options));
  });
  $("share").onclick = () => guarded(async () => {
    history.replaceState(null, "", await shareFragment(scenario()));
    const link = $("share-link");
    link.hidden = false;
    link.value = location.href;
    link.select();
    await navigator.clipboard?.writeText(location.href).catch(() => {});
  });
}

// ---- files and examples -------------------------------------------------------------------

function firstFree(model, fromEnd) {
  const n = model.walls.length;
  for (let k = 0; k < n; k++) {
    const i = fromEnd ? n - 1 - k : k;
    if (!model.walls[i]) return [i % model.width, Math.floor(i / model.width)];
  }
  return [0, 0];
}

function wireFiles() {
  $("open-map").addEventListener("change", async (event) => {
    const file = event.target.files[0];
    if (!file) return;
    await guarded(async () => {
      const grid = parseMovingAI(await file.text());
      const model = new Model(grid.width, grid.height);
      model.walls = grid.walls;
      model.name = file.name.replace(/\.map$/i, "");
      model.planner = structuredClone(page.model.planner);
      model.start = firstFree(model, false);
      model.goal = firstFree(model, true);
      loadModel(model);
    });
    event.target.value = "";
  });
  $("open-asc").addEventListener("change", async (event) => {
    const file = event.target.files[0];
    if (!file) return;
    await guarded(async () => {
      const raster = parseEsriAscii(await file.text());
      const model = page.model;
      if (raster.width !== model.width || raster.height !== model.height) {
        model.resize(raster.width, raster.height);
        page.canvas.fit(raster.width, raster.height);
        $("grid-width").value = String(raster.width);
        $("grid-height").value = String(raster.height);
      }
      (model.extra.hazards ||= []).push({ id: file.name.replace(/\.asc$/i, ""), arrival: raster.arrival, per_step: 1 });
      rebuilt();
      $("hazards-box").open = true;
    });
    event.target.value = "";
  });
  $("example").addEventListener("change", () => {
    const chosen = page.examples.find((e) => e.name === $("example").value);
    if (chosen) loadScenario(chosen.scenario);
  });
  $("resize").onclick = () => {
    const width = Number.parseInt($("grid-width").value, 10);
    const height = Number.parseInt($("grid-height").value, 10);
    const most = page.limits ? page.limits.max_cells : Infinity;
    if (!(width >= 1) || !(height >= 1) || width * height > most) {
      showError({ code: "TOO_LARGE", message: `width and height of at least 1, at most ${most} cells in all`, field: "grid.width" });
      return;
    }
    page.model.resize(width, height);
    page.canvas.fit(width, height);
    page.field = null;
    rebuilt();
  };
  $("clear-walls").onclick = () => {
    page.model.walls.fill(0);
    edited();
  };
}

function wireRun() {
  $("run").onclick = startRun;
  $("pause").onclick = () => (page.runner.state === "paused" ? page.runner.resume() : page.runner.pause());
  $("cancel").onclick = () => page.runner.cancel();
  $("pace").onchange = () => (page.runner.paceMs = Number($("pace").value));
  $("compare").onclick = compare;
  $("show-prediction").onchange = () => {
    page.predicted.visible = $("show-prediction").checked;
    showLegend();
    redraw();
  };
}

async function start() {
  wireCanvas();
  wireRun();
  wireDownloads();
  wireFiles();
  try {
    const [plugins, examples, limits] = await Promise.all([api.plugins(), api.scenarios(), api.limits()]);
    Object.assign(page.groups, groupPlugins(plugins));
    page.examples = examples;
    page.limits = limits;
    $("limits-hint").textContent = `This service takes at most ${limits.max_cells.toLocaleString()} cells and ${limits.max_obstacles} obstacles.`;
    $("example").append(...examples.map((e) => el("option", { value: e.name, text: e.title })));
  } catch (err) {
    showError(err);
  }
  buildCompareChoices();
  const shared = await scenarioFromFragment(location.hash).catch(() => null);
  const initial = shared ?? recall() ?? page.examples.find((e) => e.name === "quickstart")?.scenario;
  if (initial) loadScenario(initial);
  else loadModel(page.model);
  // A share link pasted into this tab changes only the fragment: load what it holds.
  window.addEventListener("hashchange", async () => {
    const data = await scenarioFromFragment(location.hash).catch(() => null);
    if (data) loadScenario(data);
  });
  document.body.dataset.ready = "true"; // for tests: the page has loaded its plugins and scenario
}

start();
