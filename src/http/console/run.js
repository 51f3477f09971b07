// One session run on the canvas: each X_k becomes one `<polygon class="set">` when its NDJSON
// line arrives and is appended to the canvas with the others that arrived in the same
// FLUSH_MS (nothing already drawn is touched), the centres as one polyline grown point by
// point. Every change to the canvas repaints all of it, so appending at most a few times a
// second, not once per line, keeps a 10,000-step stream from filling every frame with paint.
// A step can then be inspected: its plan's predicted sets and model-error sets (the tube)
// and its inputs against U.

import { svgEl } from "./view.js";
import { bounds, pointsAttr, zonotopePolygon } from "./geometry.js";

const FLUSH_MS = 200;

/** The motion models (docs/motion-models.md): their inputs as the charts name them, NX, and
 * for the models planned by `core::generic` the server's default U (`input_bounds`). The
 * Ackermann vehicle is planned as (v, ω), like the unicycle. */
export const MODELS = {
  unicycle: { states: 3, inputs: [["v", "m/s"], ["ω", "rad/s"]] },
  ackermann: { states: 3, inputs: [["v", "m/s"], ["ω", "rad/s"]] },
  omni: {
    states: 3,
    inputs: [["v_x", "m/s"], ["v_y", "m/s"], ["ω", "rad/s"]],
    generic: true,
    bounds: { lower: [-0.5, -0.5, -1], upper: [0.5, 0.5, 1] },
  },
  unicycle_dynamic: {
    states: 5,
    inputs: [["a", "m/s²"], ["α", "rad/s²"]],
    generic: true,
    bounds: { lower: [-1, -2.84], upper: [0.3, 2.84] },
  },
};

/** The kind a config names (the unicycle when it names none). */
export const kindOf = (config) => config?.model?.kind || "unicycle";

export class Run {
  constructor(layer, request, config) {
    this.request = request;
    this.config = config;
    this.mode = config.error_bound;
    this.kind = kindOf(config);
    this.inputs = MODELS[this.kind].inputs;
    this.label = `${request.scenario}, ${this.kind === "unicycle" ? "" : this.kind + ", "}${this.mode}`;
    this.steps = [];
    this.summary = null;
    this.box = null;
    this.group = svgEl("g", { class: "run", "data-mode": this.mode }, layer);
    this.centres = svgEl("polyline", { class: "centres", points: "" }, this.group);
    this.current = null;
    this.pendingSets = document.createDocumentFragment();
    this.pendingCentres = [];
    this.flushTimer = 0;
  }

  /** Draws X_k of one step line (and keeps the step for inspection and the download). */
  add(step) {
    const poly = this.drawSet(step.state, step.k);
    if (typeof step.clearance === "number" && step.clearance < 0) poly.classList.add("violating");
    this.steps.push(step);
  }

  /** The summary line: its final state is X_K, the last of the K + 1 sets. */
  finish(summary) {
    this.summary = summary;
    this.drawSet(summary.final_state, this.steps.length);
    this.flush();
  }

  /** X_k as a polygon, on the canvas with the next flush; with a footprint
   * (docs/footprint.md), the body at the set's centre as `.body`. */
  drawSet(z, k) {
    const pts = zonotopePolygon(z);
    const poly = svgEl("polygon", { class: "set", points: pointsAttr(pts), "data-k": k }, this.pendingSets);
    this.drawBody(z.center, k);
    this.pendingCentres.push(z.center);
    this.box = bounds(pts, this.box);
    if (!this.flushTimer) this.flushTimer = setTimeout(() => this.flush(), FLUSH_MS);
    return poly;
  }

  /** The vehicle's body at pose [x, y, θ]: a circle for a disc, the polygon turned by θ. */
  drawBody([x, y, theta], k) {
    const f = this.config.footprint;
    if (!f || f.kind === "point") return;
    if (f.kind === "disc") {
      svgEl("circle", { class: "body", cx: x, cy: y, r: f.radius, "data-k": k }, this.pendingSets);
      return;
    }
    const [c, s] = [Math.cos(theta), Math.sin(theta)];
    const placed = f.vertices.map(([a, b]) => [x + c * a - s * b, y + s * a + c * b]);
    svgEl("polygon", { class: "body", points: pointsAttr(placed), "data-k": k }, this.pendingSets);
  }

  /** Appends the sets and centres drawn since the last flush (a run ended early keeps them). */
  flush() {
    clearTimeout(this.flushTimer);
    this.flushTimer = 0;
    const svg = this.group.ownerSVGElement;
    if (!svg) return; // not on the canvas (yet): kept for the next flush
    for (const [x, y] of this.pendingCentres) {
      const p = svg.createSVGPoint();
      p.x = x;
      p.y = y;
      this.centres.points.appendItem(p);
    }
    this.pendingCentres = [];
    this.group.appendChild(this.pendingSets);
  }

  /** The session reply as the whole-JSON endpoint gives it. */
  session() {
    return { steps: this.steps, ...(this.summary || {}) };
  }

  /** Moves the run to `layer` (the faint previous-run layer). */
  moveTo(layer) {
    this.unmark();
    layer.appendChild(this.group);
  }

  mark(k) {
    this.unmark();
    const poly = this.group.querySelector(`polygon.set[data-k="${k}"]`);
    if (poly) {
      poly.classList.add("current");
      this.current = poly;
    }
  }

  unmark() {
    if (this.current) this.current.classList.remove("current");
    this.current = null;
  }

  /** U as one [lo, hi] per input: the absolute `input_bounds` when the config has them (the
   * only U of omni and unicycle_dynamic), else the unicycle's (5.64) around u*:
   * v ∈ [v*, v* + dv_max], ω ∈ [ω* − dω_max, ω* + dω_max]. */
  inputSet() {
    const bounds = this.config.input_bounds;
    if (bounds) return bounds.lower.map((lo, i) => [lo, bounds.upper[i]]);
    const [v0, w0] = this.config.operating_point.input;
    const { dv_max: dv, dw_max: dw } = this.config.input_limits;
    return [
      [v0, v0 + dv],
      [w0 - dw, w0 + dw],
    ];
  }
}

/** Draws step k's plan tube into `layer`: X_{k+j|k} as `polygon.tube`, and each model-error
 * set L_{k+j} around its predicted centre as `polygon.model-error`. */
export function drawTube(layer, step) {
  layer.replaceChildren();
  const plan = step?.plan;
  if (!plan || !plan.predicted) return 0;
  const centres = [];
  plan.predicted.forEach((z, j) => {
    svgEl("polygon", { class: "tube", points: pointsAttr(zonotopePolygon(z)), "data-j": j }, layer);
    centres.push(z.center.slice(0, 2));
  });
  (plan.model_error || []).forEach((l, j) => {
    const at = plan.predicted[Math.min(j, plan.predicted.length - 1)].center;
    const shifted = { center: [at[0] + l.center[0], at[1] + l.center[1]], generators: l.generators };
    svgEl("polygon", { class: "model-error", points: pointsAttr(zonotopePolygon(shifted)), "data-j": j }, layer);
  });
  svgEl("polyline", { class: "tube-centres", points: pointsAttr(centres) }, layer);
  return plan.predicted.length;
}

const LIMIT_TOL = 1e-6;

/** The plan's inputs as marks inside the boxes of U (one row per input of the run's model),
 * the applied input in another colour, and the same numbers in the table (its head names
 * the model's inputs). */
export function drawInputs(chart, table, run, step) {
  chart.replaceChildren();
  const tbody = table.tBodies[0];
  tbody.replaceChildren();
  if (!run || !step) return;
  const u = run.inputSet();
  const names = run.inputs;
  const controls = step.plan?.controls || [];
  const head = table.tHead.rows[0];
  head.replaceChildren();
  for (const text of ["j", ...names.map(([name, unit]) => `${name} (${unit})`)]) {
    const th = document.createElement("th");
    th.scope = "col";
    th.textContent = text;
    head.appendChild(th);
  }
  chart.setAttribute("viewBox", `0 0 320 ${40 * names.length + 10}`);
  chart.setAttribute("aria-label", `Planned inputs ${names.map(([n]) => n).join(", ")} of this step's plan inside the input set U`);
  const atLimit = (value, [lo, hi]) => Math.abs(value - lo) < LIMIT_TOL || Math.abs(value - hi) < LIMIT_TOL;
  const x0 = 24;
  const width = 280;
  // One mark per step of the plan, stacked down the 18-unit box: tighter for a long horizon.
  const spacing = Math.min(3, 14 / Math.max(1, controls.length));
  names.forEach(([name], i) => {
    const [lo, hi] = u[i];
    const y = 15 + 40 * i;
    svgEl("rect", { class: "u-box", x: x0, y, width, height: 18 }, chart);
    const label = svgEl("text", { class: "u-label u-name", x: 2, y: y + 13, "data-input": i }, chart);
    label.textContent = name;
    svgEl("text", { class: "u-label", x: x0, y: y + 30 }, chart).textContent = lo.toFixed(3);
    const hiLabel = svgEl("text", { class: "u-label", x: x0 + width, y: y + 30, "text-anchor": "end" }, chart);
    hiLabel.textContent = hi.toFixed(3);
    const place = (value) => x0 + (width * (value - lo)) / (hi - lo || 1);
    controls.forEach((c, j) => {
      const limit = atLimit(c[i], u[i]) ? " limit" : "";
      const mark = svgEl("rect", { class: `u-mark${limit}`, x: place(c[i]) - 1.5, y: y + 2 + spacing * j, width: 3, height: spacing + 1 }, chart);
      svgEl("title", {}, mark).textContent = `j = ${j}: ${name} = ${c[i]}`;
    });
    if (step.control) {
      svgEl("rect", { class: "u-mark applied", x: place(step.control[i]) - 1, y: y - 4, width: 2, height: 4 }, chart);
    }
  });
  controls.forEach((c, j) => {
    const tr = document.createElement("tr");
    const index = document.createElement("td");
    index.textContent = String(j);
    tr.appendChild(index);
    c.forEach((value, i) => {
      const td = document.createElement("td");
      td.textContent = value.toFixed(4);
      if (u[i] && atLimit(value, u[i])) td.className = "at-limit";
      tr.appendChild(td);
    });
    tbody.appendChild(tr);
  });
}
