// The service's public endpoints, and nothing else: every request the page makes is here.
// A failed request rejects with a ServiceError carrying the service's {code, message, field}.

export class ServiceError extends Error {
  constructor(code, message, field = null, status = 0) {
    super(message);
    this.code = code;
    this.field = field;
    this.status = status;
  }
}

const JSON_HEADERS = { "Content-Type": "application/json", Accept: "application/json" };

async function failure(response) {
  let body = null;
  try {
    body = await response.json();
  } catch {
    // Not our JSON error body (a proxy's page, say): report the HTTP status alone.
  }
  const err = body && body.error ? body.error : {};
  return new ServiceError(
    err.code || `HTTP_${response.status}`,
    err.message || `the service answered ${response.status} ${response.statusText}`,
    err.field || null,
    response.status,
  );
}

async function call(path, options = {}) {
  let response;
  try {
    response = await fetch(path, options);
  } catch (exc) {
    if (exc.name === "AbortError") throw exc;
    throw new ServiceError("UNREACHABLE", `the service did not answer: ${exc.message}`);
  }
  if (!response.ok) throw await failure(response);
  return response;
}

function post(path, body, signal) {
  return call(path, { method: "POST", headers: JSON_HEADERS, body: JSON.stringify(body), signal });
}

export async function plugins() {
  return (await call("/v1/plugins")).json();
}

export async function scenarios() {
  return (await call("/v1/scenarios")).json();
}

export async function limits() {
  return (await call("/v1/limits")).json();
}

export async function plan(scenario, signal) {
  // format=json said outright: an Accept of application/json alone can pick another JSON format.
  return (await post("/v1/plan?format=json", scenario, signal)).json();
}

/** The result in another format (geojson, csv): the answer's text and media type. */
export async function planAs(scenario, format) {
  const response = await post(`/v1/plan?format=${encodeURIComponent(format)}`, scenario);
  return { text: await response.text(), type: response.headers.get("content-type") || "" };
}

export async function predict(scenario, at) {
  return (await post("/v1/predict", { scenario, at })).json();
}

/** The PNG figure of a run (several planners with `compare`). */
export async function render(scenario, { planner = null, compare = null, width = 900 } = {}) {
  const query = new URLSearchParams({ width: String(width) });
  if (planner) query.set("planner", planner);
  if (compare) query.set("compare", compare.join(","));
  return (await post(`/v1/render?${query}`, scenario)).blob();
}

/** The true occupancy-time field: {width, height, never, times: Int32Array}. */
export async function field(scenario, signal) {
  const answer = await (await post("/v1/field", scenario, signal)).json();
  if (answer.dtype !== "int32" || answer.byteorder !== "little") {
    throw new ServiceError("BAD_FIELD", `unexpected field encoding ${answer.dtype}/${answer.byteorder}`);
  }
  const bytes = Uint8Array.from(atob(answer.data), (c) => c.charCodeAt(0));
  const view = new DataView(bytes.buffer);
  const times = new Int32Array(answer.width * answer.height);
  for (let i = 0; i < times.length; i++) times[i] = view.getInt32(4 * i, true);
  return { width: answer.width, height: answer.height, never: answer.never, times };
}

/**
 * POST /v1/plan/stream, calling onLine(object) for each NDJSON line as it arrives.
 * Resolves when the stream ends; a 4xx before the stream rejects like any other call.
 */
export async function planStream(scenario, onLine, signal) {
  const response = await post("/v1/plan/stream", scenario, signal);
  const reader = response.body.getReader();
  const decoder = new TextDecoder();
  let buffered = "";
  for (;;) {
    const { value, done } = await reader.read();
    if (done) break;
    buffered += decoder.decode(value, { stream: true });
    let newline;
    while ((newline = buffered.indexOf("\n")) >= 0) {
      const line = buffered.slice(0, newline).trim();
      buffered = buffered.slice(newline + 1);
      if (line) onLine(JSON.parse(line));
    }
  }
  if (buffered.trim()) onLine(JSON.parse(buffered));
}
