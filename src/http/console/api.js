// The public REST API as the console uses it: same-origin fetches only, problem+json errors
// turned into ApiError, and the NDJSON session stream read line by line as it arrives.

const NDJSON = "application/x-ndjson";
const SVG = "image/svg+xml";

/** A problem+json answer (RFC 9457), or an error line that ended a stream. */
export class ApiError extends Error {
  constructor(problem) {
    super(problem.detail || problem.title || "request failed");
    this.problem = problem;
  }
}

/** The problem of a failed response: its problem+json body, or one made from the status. */
async function problemOf(res) {
  const text = await res.text();
  try {
    const body = JSON.parse(text);
    if (body && typeof body === "object" && "status" in body) return body;
  } catch (_) {
    // not JSON: described below from the status
  }
  return { title: `HTTP ${res.status}`, status: res.status, detail: text.slice(0, 500) };
}

async function checked(res) {
  if (!res.ok) throw new ApiError(await problemOf(res));
  return res;
}

export async function getJson(path) {
  const res = await checked(await fetch(path, { headers: { Accept: "application/json" } }));
  return res.json();
}

function post(path, body, accept, signal) {
  return fetch(path, {
    method: "POST",
    headers: { "Content-Type": "application/json", Accept: accept },
    body: JSON.stringify(body),
    signal,
  });
}

// How long the stream reader may hold the page before it lets input and drawing through.
const SLICE_MS = 25;

/** A task boundary: clicks, keys and frames queued meanwhile run before this resolves. When
 * the server is faster than the page, `reader.read()` resolves at once every time, and a
 * loop of resolved promises alone would never give them a turn. */
const nextTask = () => new Promise((resolve) => setTimeout(resolve, 0));

/** POST /v1/sessions as NDJSON: `onStep(step)` for each step line as soon as it is read,
 * then resolves with the summary line `{final_state, metrics}`. A last `{"error": problem}`
 * line, or a problem response before the stream, rejects with ApiError. */
export async function streamSession(body, onStep, signal) {
  const res = await checked(await post("/v1/sessions", body, NDJSON, signal));
  const reader = res.body.getReader();
  const decoder = new TextDecoder();
  let pending = "";
  let summary = null;
  const take = (line) => {
    if (!line.trim()) return;
    const value = JSON.parse(line);
    if (value.error) throw new ApiError(value.error);
    if ("k" in value) onStep(value);
    else summary = value;
  };
  // One chunk can hold thousands of lines when the server is ahead, so the page is let
  // through between lines, not only between chunks.
  let sliceStart = performance.now();
  for (;;) {
    const { value, done } = await reader.read();
    if (done) break;
    pending += decoder.decode(value, { stream: true });
    let start = 0;
    for (let nl = pending.indexOf("\n"); nl >= 0; nl = pending.indexOf("\n", start)) {
      take(pending.slice(start, nl));
      start = nl + 1;
      if (performance.now() - sliceStart > SLICE_MS) {
        await nextTask();
        sliceStart = performance.now();
      }
    }
    pending = pending.slice(start);
  }
  take(pending + decoder.decode());
  if (!summary) throw new ApiError({ title: "Stream ended early", detail: "the session stream ended without its summary line" });
  return summary;
}

/** The figure of a request (`Accept: image/svg+xml`) as a Blob. */
export async function figure(path, body) {
  const res = await checked(await post(path, body, SVG));
  return res.blob();
}
