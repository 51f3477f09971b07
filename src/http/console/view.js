// The canvas: an SVG whose user units are metres (the world group flips y so that y points
// up), panned and zoomed by changing the viewBox: wheel, drag on the background, buttons and
// keys. The grid is redrawn for the visible area at a round spacing.

export const SVG_NS = "http://www.w3.org/2000/svg";

/** A new SVG element with attributes, appended to `parent` when given. */
export function svgEl(tag, attrs = {}, parent = null) {
  const e = document.createElementNS(SVG_NS, tag);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
  if (parent) parent.appendChild(e);
  return e;
}

/** The spacing 1, 2 or 5 × 10^n nearest above `raw`. */
function niceStep(raw) {
  const p = 10 ** Math.floor(Math.log10(raw));
  for (const m of [1, 2, 5, 10]) if (m * p >= raw) return m * p;
  return 10 * p;
}

const ZOOM_STEP = 1.25;
const PAN_STEP = 0.1;

export class View {
  constructor(svg, world, grid, readout) {
    this.svg = svg;
    this.world = world;
    this.grid = grid;
    this.readout = readout;
    // The visible world box (metres, y up): x, y of the lower left corner, width, height.
    this.box = { x: -0.5, y: -0.2, w: 1, h: 2.4 };
    this.touched = false; // the user moved the view since the last fit
    this.listen();
    new ResizeObserver(() => this.apply()).observe(svg);
  }

  /** The world point under a client (screen) position. */
  toWorld(clientX, clientY) {
    const m = this.world.getScreenCTM();
    if (!m) return [0, 0];
    const p = new DOMPoint(clientX, clientY).matrixTransform(m.inverse());
    return [p.x, p.y];
  }

  /** Metres per screen pixel (to size hit areas and handles). */
  metresPerPixel() {
    const w = this.svg.clientWidth || 1;
    return this.box.w / w;
  }

  apply() {
    // Widen the box to the element's aspect ratio, so the viewBox is exactly what is seen.
    const pw = this.svg.clientWidth || 1;
    const ph = this.svg.clientHeight || 1;
    const b = this.box;
    const cx = b.x + b.w / 2;
    const cy = b.y + b.h / 2;
    if (b.w / b.h < pw / ph) b.w = (b.h * pw) / ph;
    else b.h = (b.w * ph) / pw;
    b.x = cx - b.w / 2;
    b.y = cy - b.h / 2;
    this.svg.setAttribute("viewBox", `${b.x} ${-(b.y + b.h)} ${b.w} ${b.h}`);
    this.drawGrid();
  }

  drawGrid() {
    const b = this.box;
    const s = niceStep(Math.max(b.w, b.h) / 12);
    this.grid.replaceChildren();
    const far = 10 * (b.w + b.h);
    for (let x = Math.ceil(b.x / s) * s; x <= b.x + b.w; x += s) {
      const axis = Math.abs(x) < s / 2;
      svgEl("line", { x1: x, y1: b.y - far, x2: x, y2: b.y + b.h + far, class: axis ? "axis" : "" }, this.grid);
    }
    for (let y = Math.ceil(b.y / s) * s; y <= b.y + b.h; y += s) {
      const axis = Math.abs(y) < s / 2;
      svgEl("line", { x1: b.x - far, y1: y, x2: b.x + b.w + far, y2: y, class: axis ? "axis" : "" }, this.grid);
    }
    this.gridStep = s;
    this.showReadout();
  }

  showReadout(at = this.lastCursor) {
    this.lastCursor = at;
    const grid = `grid ${+this.gridStep.toPrecision(3)} m`;
    this.readout.textContent = at ? `x ${at[0].toFixed(3)} m, y ${at[1].toFixed(3)} m · ${grid}` : grid;
  }

  /** Zoom by `factor` (> 1 zooms in) keeping the world point `at` (default the centre) fixed. */
  zoom(factor, at = null) {
    const b = this.box;
    const [px, py] = at || [b.x + b.w / 2, b.y + b.h / 2];
    b.x = px - (px - b.x) / factor;
    b.y = py - (py - b.y) / factor;
    b.w /= factor;
    b.h /= factor;
    this.touched = true;
    this.apply();
  }

  /** Pan by a fraction of the visible width and height. */
  pan(fx, fy) {
    this.box.x += fx * this.box.w;
    this.box.y += fy * this.box.h;
    this.touched = true;
    this.apply();
  }

  /** Show the box [xmin, ymin, xmax, ymax] with a margin. */
  fit(bbox) {
    if (!bbox.every(Number.isFinite)) return;
    const w = Math.max(bbox[2] - bbox[0], 0.05);
    const h = Math.max(bbox[3] - bbox[1], 0.05);
    this.box = { x: bbox[0] - 0.1 * w, y: bbox[1] - 0.1 * h, w: 1.2 * w, h: 1.2 * h };
    this.touched = false;
    this.apply();
  }

  listen() {
    const svg = this.svg;
    svg.addEventListener(
      "wheel",
      (e) => {
        e.preventDefault();
        this.zoom(e.deltaY < 0 ? ZOOM_STEP : 1 / ZOOM_STEP, this.toWorld(e.clientX, e.clientY));
      },
      { passive: false },
    );
    svg.addEventListener("keydown", (e) => {
      const keys = {
        ArrowLeft: () => this.pan(-PAN_STEP, 0),
        ArrowRight: () => this.pan(PAN_STEP, 0),
        ArrowUp: () => this.pan(0, PAN_STEP),
        ArrowDown: () => this.pan(0, -PAN_STEP),
        "+": () => this.zoom(ZOOM_STEP),
        "=": () => this.zoom(ZOOM_STEP),
        "-": () => this.zoom(1 / ZOOM_STEP),
        0: () => this.onFit && this.onFit(),
      };
      const act = keys[e.key];
      if (act) {
        e.preventDefault();
        act();
      }
    });
    // Dragging the background pans; shapes that can be dragged stop the event themselves.
    let drag = null;
    svg.addEventListener("pointerdown", (e) => {
      if (e.button !== 0) return;
      drag = { at: this.toWorld(e.clientX, e.clientY), id: e.pointerId };
      svg.setPointerCapture(e.pointerId);
    });
    svg.addEventListener("pointermove", (e) => {
      const here = this.toWorld(e.clientX, e.clientY);
      this.showReadout(here);
      if (!drag || drag.id !== e.pointerId) return;
      this.box.x -= here[0] - drag.at[0];
      this.box.y -= here[1] - drag.at[1];
      this.touched = true;
      this.apply();
    });
    const end = () => {
      drag = null;
    };
    svg.addEventListener("pointerup", end);
    svg.addEventListener("pointercancel", end);
  }
}
