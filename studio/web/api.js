// SPDX-License-Identifier: MIT
// The studio's JSON API (docs/studio.md) as seen from the page. The token,
// when the server wants one, comes from the page's own address (?token=).
const token = new URLSearchParams(window.location.search).get('token');

// "name;dur=ms, ..." (the Server-Timing header) as {name: ms}.
function serverTiming(header) {
  const out = {};
  for (const part of (header ?? '').split(',')) {
    const m = part.trim().match(/^([\w-]+);dur=([\d.]+)$/);
    if (m) out[m[1]] = Number(m[2]);
  }
  return out;
}

async function call(method, path, body) {
  const headers = { 'Content-Type': 'application/json' };
  if (token) headers.Authorization = `Bearer ${token}`;
  const res = await fetch(path, {
    method,
    headers,
    body: body === undefined ? undefined : JSON.stringify(body),
  });
  const text = await res.text();
  const t0 = performance.now();
  const data = JSON.parse(text);
  api.lastParseMs = performance.now() - t0;
  api.lastServerTiming = serverTiming(res.headers.get('Server-Timing'));
  if (!res.ok) throw new Error(data.error || `${path}: HTTP ${res.status}`);
  return data;
}

export const api = {
  lastParseMs: 0,  // JSON.parse of the last answer
  lastServerTiming: {},  // the last answer's Server-Timing: {pipeline, encode} (ms)
  takes: () => call('GET', '/api/takes'),
  take: (id) => call('GET', `/api/take?id=${encodeURIComponent(id)}`),
  // buckets > 0: the dense layers decimated for display (docs/studio.md).
  process: (take, parameters, buckets = 0) => call('POST', '/api/process', { take, parameters, buckets }),
  emit: (take, parameters, formats, name, scale) =>
    call('POST', '/api/emit', { take, parameters, formats, name, scale }),
  push: (take) => call('POST', '/api/push', { take }),
};
