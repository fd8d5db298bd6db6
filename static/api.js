// The job service's API (OGC API – Processes under /api/v1): fetch wrappers that turn a
// problem document (application/problem+json) into an ApiError.

export const API = '/api/v1';

/** A failed request: the HTTP status and the problem document, if the server sent one. */
export class ApiError extends Error {
  constructor(status, problem) {
    super(problem?.detail || problem?.title || `HTTP ${status}`);
    this.status = status;
    this.problem = problem || null;
    /** The offending inputs: [{pointer, code, reason, limit}]. */
    this.errors = Array.isArray(problem?.errors) ? problem.errors : [];
  }
}

async function parse(response) {
  const type = response.headers.get('content-type') || '';
  const body = type.includes('json') ? await response.json().catch(() => null) : null;
  if (!response.ok) throw new ApiError(response.status, body);
  return body;
}

/** GET a JSON document under /api/v1. */
export async function get(path) {
  return parse(await fetch(API + path, { headers: { Accept: 'application/json' } }));
}

/** Starts a job of `process` asynchronously; resolves to its statusInfo. */
export async function execute(process, inputs) {
  const response = await fetch(`${API}/processes/${encodeURIComponent(process)}/execution`, {
    method: 'POST',
    headers: {
      'Content-Type': 'application/json',
      Accept: 'application/json',
      Prefer: 'respond-async',
    },
    body: JSON.stringify({ inputs }),
  });
  return parse(response);
}

/** Dismisses (cancels or deletes) a job. */
export async function dismiss(id) {
  return parse(await fetch(`${API}/jobs/${encodeURIComponent(id)}`, { method: 'DELETE' }));
}

/** The URL of a job's plot. */
export function plotUrl(id, name) {
  return `${API}/jobs/${encodeURIComponent(id)}/plots/${encodeURIComponent(name)}.svg`;
}

/** The URL of a comparison plot of `channel` over `jobs`. */
export function compareUrl(jobs, channel) {
  const q = new URLSearchParams({ jobs: jobs.join(','), channel });
  return `${API}/plots/compare.svg?${q}`;
}

/** Whether a job status is final. */
export function finished(status) {
  return status === 'successful' || status === 'failed' || status === 'dismissed';
}

/**
 * The plots and channels the server draws (GET /api/v1/plots); cached. Without that route the
 * dashboard still works, with the lists below.
 */
let plotCatalog = null;
export async function plots() {
  if (!plotCatalog) {
    plotCatalog = get('/plots').catch(() => FALLBACK_PLOTS);
  }
  return plotCatalog;
}

const FALLBACK_PLOTS = {
  plots: [],
  channels: [],
};
