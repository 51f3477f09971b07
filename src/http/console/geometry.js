// Plane geometry for drawing: the (x, y) projection of a zonotope as a convex polygon, and
// where an obstacle is at a given time. Pure functions, no DOM.

const TINY = 1e-15;

/** The (x, y) projection of a zonotope {center, generators} as polygon vertices, counter-
 * clockwise (a point for a zonotope without generators). Each generator is turned into the
 * upper half-plane and they are sorted by angle; the lower chain adds them in that order
 * and the upper chain takes them away again. */
export function zonotopePolygon(z) {
  const cx = z.center[0];
  const cy = z.center[1];
  const gens = [];
  for (const g of z.generators) {
    let gx = g[0];
    let gy = g[1];
    if (Math.abs(gx) < TINY && Math.abs(gy) < TINY) continue;
    if (gy < 0 || (gy === 0 && gx < 0)) {
      gx = -gx;
      gy = -gy;
    }
    gens.push([gx, gy, Math.atan2(gy, gx)]);
  }
  if (gens.length === 0) return [[cx, cy]];
  gens.sort((a, b) => a[2] - b[2]);
  let x = cx;
  let y = cy;
  for (const [gx, gy] of gens) {
    x -= gx;
    y -= gy;
  }
  // Starting at the lowest vertex (c − Σg with every g pointing up), the edges 2g in
  // increasing angle go round counter-clockwise.
  const pts = [];
  for (const [gx, gy] of gens) {
    pts.push([x, y]);
    x += 2 * gx;
    y += 2 * gy;
  }
  for (const [gx, gy] of gens) {
    pts.push([x, y]);
    x -= 2 * gx;
    y -= 2 * gy;
  }
  return pts;
}

/** `points` as the text of an SVG `points` attribute. */
export function pointsAttr(points) {
  let s = "";
  for (const [x, y] of points) s += `${x},${y} `;
  return s;
}

/** The shift of a moving obstacle at time t (zero for a still one). */
export function shiftAt(obstacle, t) {
  const v = obstacle.velocity;
  return v ? [v[0] * t, v[1] * t] : [0, 0];
}


/** The bounding box [xmin, ymin, xmax, ymax] of points, grown by `box` if given. */
export function bounds(points, box = null) {
  let b = box ? [...box] : [Infinity, Infinity, -Infinity, -Infinity];
  for (const [x, y] of points) {
    if (x < b[0]) b[0] = x;
    if (y < b[1]) b[1] = y;
    if (x > b[2]) b[2] = x;
    if (y > b[3]) b[3] = y;
  }
  return b;
}

/** A regular polygon of n vertices, counter-clockwise, around (cx, cy). */
export function regularPolygon(cx, cy, r, n) {
  const out = [];
  for (let i = 0; i < n; i++) {
    const a = Math.PI / 4 + (2 * Math.PI * i) / n;
    out.push([round6(cx + r * Math.cos(a)), round6(cy + r * Math.sin(a))]);
  }
  return out;
}

/** Rounded to a micrometre, so that edited numbers stay readable. */
export function round6(x) {
  return Math.round(x * 1e6) / 1e6;
}
