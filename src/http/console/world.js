// The editable world of a run: walls, obstacles (half-planes, convex polygons, discs, each
// polygon or disc with an optional velocity), the reference point and the waypoints. Drawn on
// the canvas (shapes and handles drag to move) and edited in the side panel (numeric fields,
// keyboard usable); `requestPart()` is its share of the session request.

import { svgEl } from "./view.js";
import { pointsAttr, regularPolygon, round6, shiftAt } from "./geometry.js";

const BIG = 1e4; // metres: how far a wall's or half-plane's shading reaches
const WALL_KEYS = ["x_min", "x_max", "y_min", "y_max"];

const clone = (v) => (v === undefined ? undefined : JSON.parse(JSON.stringify(v)));

/** A number field's value, or null when empty; NaN (sent as null) names a bad field. */
function numberOf(input) {
  return input.value.trim() === "" ? null : Number(input.value);
}

/** "x y" per line (commas allowed) as [[x, y], ...]; unreadable lines are kept as NaN so the
 * server names them. */
function parsePoints(text) {
  return text
    .split("\n")
    .map((l) => l.trim())
    .filter((l) => l)
    .map((l) => {
      const p = l.split(/[\s,;]+/).map(Number);
      return [p[0], p.length > 1 ? p[1] : NaN];
    });
}

const pointsText = (pts) => pts.map(([x, y]) => `${x} ${y}`).join("\n");

export class World {
  constructor(view, layers, onChange) {
    this.view = view;
    this.layers = layers;
    this.onChange = onChange;
    this.list = document.getElementById("obstacle-list");
    this.walls = {};
    this.obstacles = [];
    this.reference = null;
    this.waypoints = [];
    this.duration = 0;
    this.wire();
  }

  /** Start from a preset's world. */
  load(preset) {
    this.walls = clone(preset.walls) || {};
    this.obstacles = clone(preset.obstacles) || [];
    this.reference = clone(preset.reference) || null;
    this.waypoints = preset.path ? clone(preset.path.waypoints) : [];
    document.getElementById("switch-radius").value = preset.path?.switch_radius ?? 0.05;
    document.getElementById("path-speed").value = preset.path?.speed ?? "";
    this.initial = preset.initial_state;
    for (const k of WALL_KEYS) {
      const v = this.walls[k];
      document.getElementById(`wall-${k}`).value = v === null || v === undefined ? "" : v;
    }
    document.getElementById("reference-x").value = this.reference ? this.reference[0] : "";
    document.getElementById("reference-y").value = this.reference ? this.reference[1] : "";
    document.getElementById("waypoints-input").value = pointsText(this.waypoints);
    this.renderList();
    this.draw();
  }

  /** The world's fields of a session request. */
  requestPart() {
    const part = { walls: { ...this.walls }, obstacles: clone(this.obstacles) };
    if (this.waypoints.length > 0) {
      part.path = { waypoints: clone(this.waypoints), switch_radius: numberOf(document.getElementById("switch-radius")) };
      // A path at a speed (docs/api.md, "Paths at a speed"); empty: waypoint by waypoint.
      const speed = numberOf(document.getElementById("path-speed"));
      if (speed !== null) part.path.speed = speed;
    } else if (this.reference) {
      part.reference = [...this.reference];
    }
    return part;
  }

  /** Points that should be in view: the start, the target and the shapes' vertices. */
  extent() {
    const pts = [];
    if (this.initial) pts.push(this.initial.center.slice(0, 2));
    if (this.reference) pts.push(this.reference);
    pts.push(...this.waypoints);
    for (const o of this.obstacles) {
      if (o.kind === "polygon") pts.push(...o.vertices);
      if (o.kind === "disc") pts.push([o.center[0] - o.radius, o.center[1] - o.radius], [o.center[0] + o.radius, o.center[1] + o.radius]);
    }
    for (const k of WALL_KEYS) {
      const v = this.walls[k];
      if (typeof v === "number" && Math.abs(v) < 1e3 && pts.length) {
        pts.push(k.startsWith("x") ? [v, pts[0][1]] : [pts[0][0], v]);
      }
    }
    return pts.filter((p) => p.every(Number.isFinite));
  }

  changed() {
    this.draw();
    this.onChange();
  }

  // ---- drawing ----

  draw() {
    this.drawWalls();
    this.drawObstacles();
    this.drawPath();
  }

  drawWalls() {
    const g = this.layers.walls;
    g.replaceChildren();
    const w = this.walls;
    const rect = (x, y, width, height) => svgEl("rect", { x, y, width, height, class: "wall" }, g);
    const has = (v) => typeof v === "number" && Number.isFinite(v) && Math.abs(v) < 1e20;
    if (has(w.x_max)) rect(w.x_max, -BIG, BIG, 2 * BIG);
    if (has(w.x_min)) rect(w.x_min - BIG, -BIG, BIG, 2 * BIG);
    if (has(w.y_max)) rect(-BIG, w.y_max, 2 * BIG, BIG);
    if (has(w.y_min)) rect(-BIG, w.y_min - BIG, 2 * BIG, BIG);
  }

  drawObstacles() {
    const g = this.layers.obstacles;
    g.replaceChildren();
    this.obstacles.forEach((o, i) => {
      const shape = this.shape(o, 0, g);
      if (!shape) return;
      shape.classList.add("obstacle");
      shape.dataset.obstacle = i;
      if (o.kind === "half_plane") {
        shape.classList.add("half-plane");
      } else {
        this.draggable(shape, i);
        // A moving obstacle also as a dashed outline where it is at the end of the run.
        if (o.velocity && this.duration > 0) {
          const ghost = this.shape(o, this.duration, g);
          if (ghost) ghost.setAttribute("class", "obstacle ghost");
        }
      }
    });
  }

  /** Each moving obstacle of `obstacles` (a run's) where it is at time t, dashed, into
   * `layer` (the inspected step's). */
  drawMovingAt(obstacles, t, layer) {
    for (const o of obstacles) {
      if (!o.velocity) continue;
      const s = this.shape(o, t, layer);
      if (s) s.setAttribute("class", "obstacle ghost at-step");
    }
  }

  /** The SVG shape of an obstacle at time t (null when its numbers cannot be drawn). */
  shape(o, t, parent) {
    if (o.kind === "polygon") {
      const [dx, dy] = shiftAt(o, t);
      const pts = (o.vertices || []).map(([x, y]) => [x + dx, y + dy]);
      if (!pts.flat().every(Number.isFinite)) return null;
      return svgEl("polygon", { points: pointsAttr(pts) }, parent);
    }
    if (o.kind === "disc") {
      const [dx, dy] = shiftAt(o, t);
      const ok = [o.center?.[0], o.center?.[1], o.radius].every(Number.isFinite) && o.radius > 0;
      return ok ? svgEl("circle", { cx: o.center[0] + dx, cy: o.center[1] + dy, r: o.radius }, parent) : null;
    }
    if (o.kind === "half_plane") {
      const [nx, ny] = o.normal || [NaN, NaN];
      const len = Math.hypot(nx, ny);
      if (!(len > 0) || !Number.isFinite(o.offset)) return null;
      const [ux, uy] = [nx / len, ny / len];
      const d = o.offset / len;
      const [px, py] = [ux * d, uy * d];
      const pts = [
        [px - BIG * uy, py + BIG * ux],
        [px + BIG * uy, py - BIG * ux],
        [px + BIG * uy + BIG * ux, py - BIG * ux + BIG * uy],
        [px - BIG * uy + BIG * ux, py + BIG * ux + BIG * uy],
      ];
      return svgEl("polygon", { points: pointsAttr(pts) }, parent);
    }
    return null;
  }

  drawPath() {
    const g = this.layers.path;
    const h = this.layers.handles;
    g.replaceChildren();
    h.replaceChildren();
    const r = 6 * this.view.metresPerPixel();
    if (this.waypoints.length > 0) {
      const start = this.initial ? [this.initial.center.slice(0, 2)] : [];
      svgEl("polyline", { points: pointsAttr([...start, ...this.waypoints]), class: "path-line" }, g);
      this.waypoints.forEach((p, i) => {
        const c = svgEl("circle", { cx: p[0], cy: p[1], r, class: "waypoint" }, h);
        this.draggableHandle(c, () => this.waypoints[i], (q) => {
          this.waypoints[i] = q;
          document.getElementById("waypoints-input").value = pointsText(this.waypoints);
        });
      });
    } else if (this.reference && this.reference.every(Number.isFinite)) {
      const c = svgEl("circle", { cx: this.reference[0], cy: this.reference[1], r, class: "reference" }, h);
      this.draggableHandle(c, () => this.reference, (q) => {
        this.reference = q;
        document.getElementById("reference-x").value = q[0];
        document.getElementById("reference-y").value = q[1];
      });
    }
  }

  // ---- dragging ----

  /** Drags `el` (a point handle): `get()` its point, `set(p)` on each move. */
  draggableHandle(el, get, set) {
    this.onDrag(el, (dx, dy) => {
      const [x, y] = get();
      set([round6(x + dx), round6(y + dy)]);
      el.setAttribute("cx", x + dx);
      el.setAttribute("cy", y + dy);
    });
  }

  /** Drags obstacle i's shape: moves the obstacle by the pointer's displacement. */
  draggable(shape, i) {
    this.onDrag(shape, (dx, dy) => {
      const o = this.obstacles[i];
      if (o.kind === "polygon") o.vertices = o.vertices.map(([x, y]) => [round6(x + dx), round6(y + dy)]);
      else o.center = [round6(o.center[0] + dx), round6(o.center[1] + dy)];
      this.drawObstacles();
      this.fillItem(i);
    });
  }

  /** Calls move(dx, dy) in metres while `el` is dragged, then redraws and reports a change. */
  onDrag(el, move) {
    el.addEventListener("pointerdown", (e) => {
      if (e.button !== 0) return;
      e.stopPropagation();
      const svg = this.view.svg;
      let last = this.view.toWorld(e.clientX, e.clientY);
      const id = e.pointerId;
      svg.setPointerCapture(id);
      const onMove = (m) => {
        if (m.pointerId !== id) return;
        const here = this.view.toWorld(m.clientX, m.clientY);
        move(here[0] - last[0], here[1] - last[1]);
        last = here;
      };
      const onUp = (u) => {
        if (u.pointerId !== id) return;
        svg.removeEventListener("pointermove", onMove);
        svg.removeEventListener("pointerup", onUp);
        svg.removeEventListener("pointercancel", onUp);
        this.changed();
      };
      svg.addEventListener("pointermove", onMove);
      svg.addEventListener("pointerup", onUp);
      svg.addEventListener("pointercancel", onUp);
    });
  }

  // ---- the side panel ----

  wire() {
    for (const k of WALL_KEYS) {
      document.getElementById(`wall-${k}`).addEventListener("input", (e) => {
        this.walls[k] = numberOf(e.target);
        this.changed();
      });
    }
    const ref = () => {
      const x = numberOf(document.getElementById("reference-x"));
      const y = numberOf(document.getElementById("reference-y"));
      this.reference = x === null && y === null ? null : [x, y];
      this.changed();
    };
    document.getElementById("reference-x").addEventListener("input", ref);
    document.getElementById("reference-y").addEventListener("input", ref);
    document.getElementById("waypoints-input").addEventListener("input", (e) => {
      this.waypoints = parsePoints(e.target.value);
      this.changed();
    });
    document.getElementById("switch-radius").addEventListener("input", () => this.onChange());
    document.getElementById("add-waypoint").addEventListener("click", () => {
      this.waypoints.push(this.viewCentre());
      document.getElementById("waypoints-input").value = pointsText(this.waypoints);
      this.changed();
    });
    const size = () => 0.1 * Math.min(this.view.box.w, this.view.box.h);
    document.getElementById("add-polygon").addEventListener("click", () => {
      const [x, y] = this.viewCentre();
      this.add({ kind: "polygon", vertices: regularPolygon(x, y, size(), 4) });
    });
    document.getElementById("add-disc").addEventListener("click", () => {
      const [x, y] = this.viewCentre();
      this.add({ kind: "disc", center: [x, y], radius: round6(size() / 2) });
    });
  }

  viewCentre() {
    const b = this.view.box;
    return [round6(b.x + b.w / 2), round6(b.y + b.h / 2)];
  }

  add(o) {
    this.obstacles.push(o);
    this.renderList();
    this.changed();
    // The new item's first field, so a keyboard user can type its numbers at once.
    this.list.lastElementChild?.querySelector("input, textarea")?.focus();
  }

  /** One list item per obstacle, with its numbers as fields (ids obstacle-i-FIELD). */
  renderList() {
    this.list.replaceChildren();
    this.obstacles.forEach((o, i) => this.list.appendChild(this.item(o, i)));
  }

  item(o, i) {
    const li = document.createElement("li");
    const head = document.createElement("div");
    head.className = "head";
    head.textContent = `${i}: ${o.kind.replace("_", "-")}${o.velocity ? " (moving)" : ""}`;
    const del = document.createElement("button");
    del.type = "button";
    del.textContent = "Delete";
    del.id = `obstacle-${i}-delete`;
    del.setAttribute("aria-label", `Delete obstacle ${i}`);
    del.addEventListener("click", () => {
      this.obstacles.splice(i, 1);
      this.renderList();
      this.changed();
    });
    head.appendChild(del);
    li.appendChild(head);
    const row = document.createElement("div");
    row.className = "row";
    li.appendChild(row);
    const num = (key, label, get, set) => {
      const f = document.createElement("div");
      f.className = "field";
      const id = `obstacle-${i}-${key}`;
      const l = document.createElement("label");
      l.htmlFor = id;
      l.textContent = label;
      const input = document.createElement("input");
      input.type = "number";
      input.step = "any";
      input.id = id;
      input.dataset.key = key;
      const v = get();
      input.value = v === null || v === undefined ? "" : v;
      input.addEventListener("input", () => {
        set(numberOf(input));
        this.changed();
      });
      f.append(l, input);
      return f;
    };
    if (o.kind === "disc") {
      row.append(
        num("cx", "centre x", () => o.center[0], (v) => (o.center[0] = v)),
        num("cy", "centre y", () => o.center[1], (v) => (o.center[1] = v)),
        num("radius", "radius", () => o.radius, (v) => (o.radius = v)),
      );
    } else if (o.kind === "half_plane") {
      row.append(
        num("nx", "normal x", () => o.normal[0], (v) => (o.normal[0] = v)),
        num("ny", "normal y", () => o.normal[1], (v) => (o.normal[1] = v)),
        num("offset", "offset", () => o.offset, (v) => (o.offset = v)),
      );
    } else if (o.kind === "polygon") {
      const f = document.createElement("div");
      f.className = "field";
      const id = `obstacle-${i}-vertices`;
      const l = document.createElement("label");
      l.htmlFor = id;
      l.textContent = 'vertices, one "x y" per line, in order around';
      const ta = document.createElement("textarea");
      ta.id = id;
      ta.rows = Math.min(o.vertices.length, 6);
      ta.spellcheck = false;
      ta.value = pointsText(o.vertices);
      ta.addEventListener("input", () => {
        o.vertices = parsePoints(ta.value);
        this.changed();
      });
      f.append(l, ta);
      li.appendChild(f);
    }
    if (o.kind !== "half_plane") {
      const vel = document.createElement("div");
      vel.className = "row";
      const setV = (axis) => (v) => {
        const cur = o.velocity || [0, 0];
        cur[axis] = v ?? 0;
        o.velocity = cur[0] === 0 && cur[1] === 0 ? undefined : cur;
      };
      vel.append(
        num("vx", "velocity x (m/s)", () => o.velocity?.[0] ?? 0, setV(0)),
        num("vy", "velocity y (m/s)", () => o.velocity?.[1] ?? 0, setV(1)),
      );
      li.appendChild(vel);
    }
    return li;
  }

  /** Refreshes the fields of item i after a drag, without rebuilding it (keeps focus). */
  fillItem(i) {
    const o = this.obstacles[i];
    const li = this.list.children[i];
    if (!li) return;
    const set = (key, v) => {
      const input = li.querySelector(`[data-key="${key}"]`);
      if (input) input.value = v;
    };
    if (o.kind === "disc") {
      set("cx", o.center[0]);
      set("cy", o.center[1]);
    } else if (o.kind === "polygon") {
      const ta = li.querySelector("textarea");
      if (ta) ta.value = pointsText(o.vertices);
    }
  }

  setDuration(t) {
    this.duration = t;
    this.drawObstacles();
  }
}
