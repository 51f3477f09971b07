// The console's entry point: wires the controls to the REST API. Presets come from
// GET /v1/scenarios, runs stream from POST /v1/sessions (NDJSON), the figure is the same
// request with Accept: image/svg+xml. Everything is same-origin.

import { ApiError, figure, getJson, streamSession } from "./api.js";
import { bounds, zonotopePolygon } from "./geometry.js";
import { drawInputs, drawTube, kindOf, MODELS, Run } from "./run.js";
import { View } from "./view.js";
import { World } from "./world.js";

const $ = (id) => document.getElementById(id);

const layers = {
  grid: $("layer-grid"),
  walls: $("layer-walls"),
  obstacles: $("layer-obstacles"),
  path: $("layer-path"),
  previous: $("layer-previous"),
  sets: $("layer-sets"),
  tube: $("layer-tube"),
  handles: $("layer-handles"),
};

const view = new View($("canvas"), $("world"), layers.grid, $("cursor-readout"));
// An edit shows at once on the canvas; the sets drawn are of the world as it was run.
const world = new World(view, layers, () => {
  if (current) $("run-status").textContent = "world edited: run again to see its effect";
});
view.onFit = fitAll;

let presets = new Map();
let preset = null;
let current = null; // the Run drawn now
let previous = null; // the Run kept faintly for comparison
let controller = null; // aborts the run in flight
let inspected = null; // the step the slider shows

function numberOr(input, fallback) {
  return input.value.trim() === "" ? fallback : Number(input.value);
}

// ---- errors ----

/** Shows an error; a problem's `errors` list each field by its JSON pointer. */
function showError(err) {
  const box = $("error");
  box.replaceChildren();
  const p = err instanceof ApiError ? err.problem : { title: "Error", detail: String(err.message || err) };
  const head = document.createElement("p");
  head.textContent = `${p.status ? p.status + " " : ""}${p.title || "Error"}: ${p.detail || ""}`;
  box.appendChild(head);
  if (Array.isArray(p.errors) && p.errors.length) {
    const ul = document.createElement("ul");
    for (const e of p.errors) {
      const li = document.createElement("li");
      const code = document.createElement("code");
      code.textContent = e.pointer || "(body)";
      li.append(code, ` ${e.detail}`);
      li.dataset.pointer = e.pointer;
      ul.appendChild(li);
    }
    box.appendChild(ul);
  }
  box.hidden = false;
}

function clearError() {
  $("error").hidden = true;
  $("error").replaceChildren();
}

// ---- presets ----

async function loadPresets() {
  const { scenarios } = await getJson("/v1/scenarios");
  presets = new Map(scenarios.map((s) => [s.name, s]));
  const select = $("scenario-select");
  for (const s of scenarios) {
    const opt = document.createElement("option");
    opt.value = s.name;
    opt.textContent = s.name;
    select.appendChild(opt);
  }
  choosePreset(select.value);
}

function choosePreset(name) {
  preset = presets.get(name);
  if (!preset) return;
  $("scenario-description").textContent = `${preset.description} (${preset.source})`;
  $("mode-select").value = preset.config.error_bound || "tight";
  $("passive-toggle").checked = Boolean(preset.config.passive_safety);
  $("passive-horizon").value = preset.config.passive_safety?.horizon ?? "";
  const model = preset.config.model;
  $("model-select").value = model?.kind || "unicycle";
  if (model?.kind === "ackermann") {
    $("wheelbase-input").value = model.wheelbase;
    $("steering-input").value = model.max_steering;
  }
  showModel();
  $("horizon-input").value = preset.config.horizon;
  $("step-input").value = preset.config.step;
  $("duration-input").value = preset.duration;
  $("measurement-select").value = preset.measurement?.update || "replace";
  world.load(preset);
  world.setDuration(preset.duration);
  fitAll();
}

// ---- the request ----

/** The picked model's kind, and whether `core::generic` plans it (omni, unicycle_dynamic). */
const picked = () => $("model-select").value;
const generic = () => Boolean(MODELS[picked()].generic);

/** The effective config: the preset's with this page's overrides (as the server overlays).
 * For omni and unicycle_dynamic only what the server takes: from a preset of another model
 * only the step, horizon, position weights and footprint (docs/motion-models.md). */
function config() {
  const own = {
    horizon: numberOr($("horizon-input"), preset.config.horizon),
    step: numberOr($("step-input"), preset.config.step),
    error_bound: $("mode-select").value,
  };
  if (!generic()) return { ...preset.config, ...own };
  return { footprint: preset.config.footprint, ...own, model: model(), input_bounds: inputBounds() };
}

/** U of omni and unicycle_dynamic: the preset's when it is of the picked model, else the
 * server's default for the model (one entry per input either way). */
function inputBounds() {
  const own = kindOf(preset.config) === picked() && preset.config.input_bounds;
  const b = own || MODELS[picked()].bounds;
  return { lower: [...b.lower], upper: [...b.upper] };
}

/** `config.passive_safety`: the preset's failures (all three if it has none) over the page's
 * T (N·h when blank); off turns a preset's constraint off. */
function passiveSafety() {
  const own = preset.config.passive_safety;
  if (!$("passive-toggle").checked) return own ? { enabled: false } : undefined;
  const t = Number($("passive-horizon").value);
  return {
    failures: own?.failures || ["stuck", "zero", "nominal"],
    horizon: $("passive-horizon").value !== "" && t > 0 ? t : undefined,
    enabled: true,
  };
}

/** Each control for the models that have it: the wheelbase and steering for the car;
 * passive safety and the thesis error bound for the unicycle's planner (omni and
 * unicycle_dynamic refuse them, naming the field), with a note saying so. The SVG figure
 * is every model's. */
function showModel() {
  const kind = picked();
  const car = kind === "ackermann";
  $("wheelbase-input").disabled = !car;
  $("steering-input").disabled = !car;
  const other = generic();
  const thesis = $("mode-select").querySelector("option[value='thesis']");
  thesis.disabled = other;
  if (other && $("mode-select").value === "thesis") $("mode-select").value = "tight";
  // Unchecked as well as disabled: what the page shows is what it sends.
  if (other) $("passive-toggle").checked = false;
  $("passive-toggle").disabled = other;
  $("passive-horizon").disabled = other;
  const note = $("model-note");
  note.hidden = !other;
  if (!other) return;
  const inputs = MODELS[kind].inputs.map(([name, unit]) => `${name} (${unit})`).join(", ");
  const b = inputBounds();
  const u = b.lower.map((lo, i) => `[${lo}, ${b.upper[i]}]`).join(" × ");
  const from = kindOf(preset.config);
  const source = from === kind ? "the preset's" : `the default; of this ${from} preset the run keeps the world, step, horizon and footprint`;
  note.textContent =
    `Inputs ${inputs}, U = ${u} (${source}). ` +
    "Off for this model (the unicycle planner's only): passive safety, acceleration limits, the thesis error bound.";
}

/** `config.model`: the page's choice when it differs from the preset's unicycle default
 * (absent for a unicycle preset left a unicycle); a preset's own omni or unicycle_dynamic
 * with its state bounds (heading, speed, yaw rate). */
function model() {
  const kind = picked();
  if (kind === "ackermann") {
    return {
      kind: "ackermann",
      wheelbase: Number($("wheelbase-input").value),
      max_steering: Number($("steering-input").value),
    };
  }
  if (generic()) return kindOf(preset.config) === kind ? { ...preset.config.model } : { kind };
  return preset.config.model ? { kind: "unicycle" } : undefined;
}

/** `measurement`: the preset's with the page's update. G_M of a preset with other states
 * than the picked model's is left to the server, which pads it (the dynamic unicycle's v and
 * ω): sent as it is, it would be refused. */
function measurement() {
  const { generators, ...rest } = preset.measurement || {};
  const same = preset.initial_state.center.length === MODELS[picked()].states;
  return { ...rest, ...(same && generators ? { generators } : {}), update: $("measurement-select").value };
}

function request() {
  const c = config();
  const update = $("measurement-select").value;
  const body = {
    scenario: preset.name,
    duration: numberOr($("duration-input"), preset.duration),
    config: {
      horizon: c.horizon,
      step: c.step,
      error_bound: c.error_bound,
      // omni and unicycle_dynamic: U always sent, one entry per input; no passive safety.
      ...(generic() ? { input_bounds: c.input_bounds } : { passive_safety: passiveSafety() }),
      model: model(),
    },
    ...world.requestPart(),
    measurement: measurement(),
    include_plans: $("plans-toggle").checked,
  };
  if (update === "intersect") body.measurement.seed = numberOr($("seed-input"), 0);
  if ($("failure-toggle").checked) {
    body.failure = { at_step: numberOr($("failure-step"), 0), mode: $("failure-mode").value };
  }
  return body;
}

// ---- running ----

function setRunning(on) {
  $("run-button").disabled = on;
  $("stop-button").disabled = !on;
  $("download-session").disabled = on || !current;
}

/** The run drawn now becomes the faint previous one (or goes, without "compare"). Done when
 * the new run's first step arrives, so a request refused outright leaves the canvas as it was. */
function retire() {
  layers.previous.replaceChildren();
  previous = null;
  if (current && $("compare-toggle").checked) {
    current.moveTo(layers.previous);
    previous = current;
  } else if (current) {
    current.group.remove();
  }
  layers.tube.replaceChildren();
}

async function run() {
  clearError();
  const body = request();
  const run = new Run(layers.sets, body, config());
  run.group.remove(); // attached once its first step arrives
  const slider = $("step-slider");
  controller = new AbortController();
  setRunning(true);
  $("run-status").textContent = "waiting for the first step";
  const started = performance.now();
  let pending = 0; // the requested frame, 0 when none
  // Progress text and the slider's range follow the stream once per frame, not per line.
  const progress = () => {
    pending = 0;
    slider.max = Math.max(0, run.steps.length - 1);
    slider.disabled = run.steps.length === 0;
    drawTicks(run);
    $("run-status").textContent = `streaming: ${run.steps.length} sets`;
  };
  const onStep = (step) => {
    if (run.steps.length === 0) {
      retire();
      layers.sets.appendChild(run.group);
      current = run;
      slider.value = 0;
    }
    run.add(step);
    if (!pending) pending = requestAnimationFrame(progress);
  };
  let status;
  try {
    run.finish(await streamSession(body, onStep, controller.signal));
    const seconds = ((performance.now() - started) / 1000).toFixed(2);
    status = `done: ${run.steps.length + 1} sets in ${seconds} s`;
  } catch (err) {
    if (err.name === "AbortError") {
      status = `stopped after ${run.steps.length} sets`;
    } else {
      status = run.steps.length ? `failed after ${run.steps.length} sets` : "failed";
      showError(err);
    }
  } finally {
    controller = null;
    run.flush();
    cancelAnimationFrame(pending);
    if (current === run) progress();
    $("run-status").textContent = status;
    setRunning(false);
    showMetrics();
    if (current === run && run.steps.length) inspect(Number(slider.value));
    if (!view.touched) fitAll();
  }
}

// ---- uncertified steps on the slider ----

/** A red tick under the slider at every step whose input had no certificate. */
function drawTicks(run) {
  const svg = $("step-ticks");
  svg.replaceChildren();
  const last = Math.max(1, run.steps.length - 1);
  for (const step of run.steps) {
    if (step.certificate !== "none") continue;
    const tick = document.createElementNS("http://www.w3.org/2000/svg", "rect");
    tick.setAttribute("x", String((step.k / last) * 1000 - 2));
    tick.setAttribute("y", "0");
    tick.setAttribute("width", "4");
    tick.setAttribute("height", "8");
    tick.setAttribute("class", "uncertified");
    tick.dataset.k = String(step.k);
    const title = document.createElementNS("http://www.w3.org/2000/svg", "title");
    title.textContent = `k = ${step.k}: uncertified (u* applied)`;
    tick.appendChild(title);
    svg.appendChild(tick);
  }
}

// ---- inspecting a step ----

function inspect(k) {
  const step = current?.steps[k];
  if (!step) return;
  inspected = step;
  $("zoom-step").disabled = false;
  current.mark(k);
  const drawn = drawTube(layers.tube, step);
  world.drawMovingAt(current.request.obstacles || [], step.time, layers.tube);
  $("step-label").textContent = `k = ${k}, t = ${step.time.toFixed(2)} s`;
  const info = $("step-info");
  info.replaceChildren();
  const item = (name, value) => {
    const dt = document.createElement("dt");
    dt.textContent = name;
    const dd = document.createElement("dd");
    dd.textContent = value;
    info.append(dt, dd);
  };
  const c = step.state.center;
  // The dynamic unicycle's state carries its speed and yaw rate too.
  const motion = c.length === 5 ? `, v ${c[3].toFixed(4)}, ω ${c[4].toFixed(4)}` : "";
  item("centre of X_k", `${c[0].toFixed(4)}, ${c[1].toFixed(4)}, θ ${c[2].toFixed(4)}${motion}`);
  const applied = current.inputs.map(([name], i) => `${name} ${step.control[i].toFixed(4)}`).join(", ");
  item("applied", `${step.applied}: ${applied}`);
  item("certificate", step.certified ? step.certificate : `${step.certificate} (uncertified)`);
  item("status", step.status);
  if (step.target) item("target", step.target.map((v) => v.toFixed(3)).join(", "));
  if (typeof step.clearance === "number") item("clearance", `${step.clearance.toFixed(4)} m`);
  item("plan tube", step.plan ? `${drawn} predicted sets, rule ${step.plan.rule}` : "not recorded (turn on “Record each step's plan”)");
  drawInputs($("inputs-chart"), $("inputs-table"), current, step);
}

// ---- metrics ----

const METRICS = [
  ["min_position_error", "e_p (m)", (v) => v.toFixed(5)],
  ["min_error_step", "t(e_p) (step)", String],
  ["steps", "steps K", String],
  ["violations", "violations", String],
  ["min_clearance", "min clearance (m)", (v) => (v === null ? "—" : v.toFixed(4))],
  ["infeasible_steps", "infeasible steps", String],
  ["uncertified_steps", "uncertified steps", String],
  ["estimate_misses", "true state outside X_k", String],
  ["estimate_resets", "estimate resets", String],
  ["qp_solves", "QPs", String],
  ["qp_fallbacks", "QP fallbacks", String],
  ["elapsed_ms", "server time (ms)", (v) => v.toFixed(1)],
  ["failure_first_crossing_step", "failure: first crossing step", (v) => (v === null ? "none" : String(v))],
  ["failure_struck_by_moving_obstacle", "failure: struck by a moving obstacle", String],
  ["time_to_path_end", "path: end reached at (s)", (v) => (v === null ? "never" : v.toFixed(2))],
  ["max_path_distance", "path: max distance (m)", (v) => v.toFixed(4)],
  ["mean_path_distance", "path: mean distance (m)", (v) => v.toFixed(4)],
];

/** The metrics of the current run, and of the previous one beside it when comparing. */
function showMetrics() {
  const box = $("metrics");
  box.replaceChildren();
  const runs = [
    ["current", current],
    ["previous", previous],
  ].filter(([, r]) => r && r.summary);
  if (!runs.length) return;
  const table = document.createElement("table");
  const head = table.createTHead().insertRow();
  head.appendChild(document.createElement("th"));
  for (const [which, r] of runs) {
    const th = document.createElement("th");
    th.scope = "col";
    th.textContent = `${which} (${r.label})`;
    head.appendChild(th);
  }
  const body = table.createTBody();
  for (const [key, label, fmt] of METRICS) {
    if (!runs.some(([, r]) => key in r.summary.metrics)) continue;
    const tr = body.insertRow();
    const th = document.createElement("th");
    th.scope = "row";
    th.textContent = label;
    tr.appendChild(th);
    for (const [which, r] of runs) {
      const td = tr.insertCell();
      const v = r.summary.metrics[key];
      td.textContent = v === undefined ? "" : fmt(v);
      td.dataset.metric = key;
      td.dataset.run = which;
    }
  }
  box.appendChild(table);
}

// ---- view ----

function fitAll() {
  let box = bounds(world.extent());
  for (const r of [current, previous]) if (r && r.box) box = bounds([[r.box[0], r.box[1]], [r.box[2], r.box[3]]], box);
  view.fit(box);
  world.drawPath(); // handles are sized in pixels
}

/** Shows the inspected step: its set and its plan's predicted sets. */
function fitStep() {
  if (!inspected) return;
  const sets = [inspected.state, ...(inspected.plan?.predicted || [])];
  view.fit(bounds(sets.flatMap(zonotopePolygon)));
  world.drawPath();
}

// ---- downloads ----

function download(name, blob) {
  const url = URL.createObjectURL(blob);
  const a = document.createElement("a");
  a.href = url;
  a.download = name;
  document.body.appendChild(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 10_000);
}

const jsonBlob = (v) => new Blob([JSON.stringify(v, null, 1)], { type: "application/json" });

async function downloadFigure() {
  clearError();
  const body = { ...request(), include_plans: false };
  try {
    download(`${preset.name}-${body.config.error_bound}.svg`, await figure("/v1/sessions", body));
  } catch (err) {
    showError(err);
  }
}

// ---- wiring ----

$("scenario-select").addEventListener("change", (e) => choosePreset(e.target.value));
$("model-select").addEventListener("change", showModel);
$("run-button").addEventListener("click", run);
$("stop-button").addEventListener("click", () => controller && controller.abort());
$("step-slider").addEventListener("input", (e) => inspect(Number(e.target.value)));
$("zoom-in").addEventListener("click", () => view.zoom(1.25));
$("zoom-out").addEventListener("click", () => view.zoom(1 / 1.25));
$("zoom-fit").addEventListener("click", fitAll);
$("zoom-step").addEventListener("click", fitStep);
$("reset-world").addEventListener("click", () => choosePreset(preset.name));
$("duration-input").addEventListener("input", () => world.setDuration(numberOr($("duration-input"), 0)));
$("download-request").addEventListener("click", () => download(`${preset.name}-request.json`, jsonBlob(request())));
$("download-session").addEventListener("click", () => current && download(`${preset.name}-session.json`, jsonBlob(current.session())));
$("download-svg").addEventListener("click", downloadFigure);

loadPresets().catch(showError);
