// Thin client for the GloveLab REST API (same origin, JSON; errors carry the server's detail).

const TOKEN_KEY = "glovelab-api-token";

export class ApiError extends Error {
  /** `body` is the error response: `{detail, file?, line?, column?}`. */
  constructor(status, body) {
    const detail = body ? body.detail : null;
    let message = formatDetail(detail) || `HTTP ${status}`;
    const where = body ? location(body) : "";
    if (where && !/\bline\b/i.test(message)) message = `${where}: ${message}`;
    super(message);
    this.name = "ApiError";
    this.status = status;
    this.detail = detail;
  }
}

/** "line 3, column 2" from the fields a 422 for a refused file carries (or ""). */
function location(body) {
  const parts = [];
  if (body.line != null) parts.push(`line ${body.line}`);
  if (body.column != null) parts.push(`column ${body.column}`);
  return parts.join(", ");
}

export function setToken(token) {
  if (token) sessionStorage.setItem(TOKEN_KEY, token);
  else sessionStorage.removeItem(TOKEN_KEY);
}

export function getToken() {
  return sessionStorage.getItem(TOKEN_KEY) || "";
}

/** Turn a FastAPI `detail` (string, validation list or object) into one readable line. */
export function formatDetail(detail) {
  if (detail == null) return "";
  if (typeof detail === "string") return detail;
  if (Array.isArray(detail)) {
    return detail
      .map((d) => {
        if (typeof d === "string") return d;
        const loc = Array.isArray(d.loc) ? d.loc.filter((x) => x !== "body").join(".") : "";
        return loc ? `${loc}: ${d.msg}` : d.msg || JSON.stringify(d);
      })
      .join("; ");
  }
  if (typeof detail === "object") {
    const where = [];
    if (detail.file) where.push(detail.file);
    if (detail.line != null) where.push(`line ${detail.line}`);
    if (detail.column != null) where.push(`column ${detail.column}`);
    const message = detail.message || detail.msg || detail.error || "";
    if (where.length) return `${where.join(", ")}: ${message}`.trim();
    return message || JSON.stringify(detail);
  }
  return String(detail);
}

/**
 * Call the API. `body` is sent as JSON, or as multipart when it is a FormData.
 * Returns the parsed JSON (null for 204); throws ApiError on 4xx/5xx.
 */
export async function api(method, path, body = undefined, { signal } = {}) {
  const headers = { Accept: "application/json" };
  const token = getToken();
  if (token) headers.Authorization = `Bearer ${token}`;
  const init = { method, headers, signal };
  if (body instanceof FormData) {
    init.body = body;
  } else if (body !== undefined) {
    headers["Content-Type"] = "application/json";
    init.body = JSON.stringify(body);
  }
  const response = await fetch(path, init);
  if (response.status === 204) return null;
  const text = await response.text();
  let data = null;
  if (text) {
    try {
      data = JSON.parse(text);
    } catch {
      data = { detail: text };
    }
  }
  if (!response.ok) throw new ApiError(response.status, data);
  return data;
}
