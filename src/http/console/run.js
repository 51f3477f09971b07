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

export class Run {
  constructor(layer, request, config) {
    this.request = request;
    this.config = config;
    this.mode = config.error_bound;
    this.label = `${request.scenario}, ${this.mode}`;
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

  /** U (5.64) around the operating input u*: v ∈ [v*, v* + dv_max], ω ∈ [ω* − dω_max, ω* + dω_max],
   * or the absolute `input_bounds` when the config has them. */
  inputSet() {
    const bounds = this.config.input_bounds;
    if (bounds) return { v: [bounds.lower[0], bounds.upper[0]], w: [bounds.lower[1], bounds.upper[1]] };
    const [v0, w0] = this.config.operating_point.input;
    const { dv_max: dv, dw_max: dw } = this.config.input_limits;
    return { v: [v0, v0 + dv], w: [w0 - dw, w0 + dw] };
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

/** The plan's inputs as marks inside the boxes of U (one row for v, one for ω), the applied
 * input in another colour, and the same numbers in the table. */
export function drawInputs(chart, tbody, run, step) {
  chart.replaceChildren();
  tbody.replaceChildren();
  if (!run || !step) return;
  const u = run.inputSet();
  const controls = step.plan?.controls || [];
  const rows = [
    ["v", u.v, 0, 15],
    ["ω", u.w, 1, 55],
  ];
  const x0 = 24;
  const width = 280;
  for (const [name, [lo, hi], i, y] of rows) {
    svgEl("rect", { class: "u-box", x: x0, y, width, height: 18 }, chart);
    svgEl("text", { class: "u-label", x: 2, y: y + 13 }, chart).textContent = name;
    svgEl("text", { class: "u-label", x: x0, y: y + 30 }, chart).textContent = lo.toFixed(3);
    const hiLabel = svgEl("text", { class: "u-label", x: x0 + width, y: y + 30, "text-anchor": "end" }, chart);
    hiLabel.textContent = hi.toFixed(3);
    const place = (value) => x0 + (width * (value - lo)) / (hi - lo || 1);
    controls.forEach((c, j) => {
      const atLimit = Math.abs(c[i] - lo) < LIMIT_TOL || Math.abs(c[i] - hi) < LIMIT_TOL;
      const mark = svgEl("rect", { class: `u-mark${atLimit ? " limit" : ""}`, x: place(c[i]) - 1.5, y: y + 2 + 3 * j, width: 3, height: 4 }, chart);
      svgEl("title", {}, mark).textContent = `j = ${j}: ${name} = ${c[i]}`;
    });
    if (step.control) {
      svgEl("rect", { class: "u-mark applied", x: place(step.control[i]) - 1, y: y - 4, width: 2, height: 4 }, chart);
    }
  }
  controls.forEach((c, j) => {
    const tr = document.createElement("tr");
    const cells = [String(j), c[0].toFixed(4), c[1].toFixed(4)];
    cells.forEach((text, col) => {
      const td = document.createElement("td");
      td.textContent = text;
      const [lo, hi] = col === 1 ? u.v : u.w;
      if (col > 0 && (Math.abs(c[col - 1] - lo) < LIMIT_TOL || Math.abs(c[col - 1] - hi) < LIMIT_TOL)) td.className = "at-limit";
      tr.appendChild(td);
    });
    tbody.appendChild(tr);
  });
}
