// The API client: every request carries the access token from the page URL.
const params = new URLSearchParams(location.search);
export const token = params.get('token') || '';

export class ApiError extends Error {
  constructor(status, body) {
    super((body && body.error) || `HTTP ${status}`);
    this.status = status;
    this.body = body;
  }
}

async function check(r) {
  if (!r.ok) {
    let body = null;
    try { body = await r.json(); } catch (_) { body = null; }
    throw new ApiError(r.status, body);
  }
  return r;
}

export async function getJson(path) {
  const r = await fetch(path, { headers: { 'X-Inbetween-Token': token } });
  return (await check(r)).json();
}

export async function post(path, body, kind = 'json') {
  const r = await fetch(path, {
    method: 'POST',
    headers: { 'X-Inbetween-Token': token, 'Content-Type': 'application/json' },
    body: JSON.stringify(body),
  });
  await check(r);
  if (kind === 'json') return r.json();
  if (kind === 'blob') return r.blob();
  return r.arrayBuffer();
}

export function fileUrl(path) {
  return `/api/file?path=${encodeURIComponent(path)}&token=${encodeURIComponent(token)}`;
}
