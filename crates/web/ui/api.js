// The JSON API and the WebSocket of docs/web.md: the token (from ?token=), fetch helpers that
// turn failures into {ok:false, status, error, body}, and a self-reconnecting socket.

const params = new URLSearchParams(location.search);
export const token = params.get('token');

function headers(extra) {
  const h = Object.assign({}, extra);
  if (token) h['Authorization'] = 'Bearer ' + token;
  return h;
}

/** Result of a request: {ok, status, body, error}. Never throws. */
async function request(method, path, body) {
  const init = { method, headers: headers(body === undefined ? {} : { 'Content-Type': 'application/json' }) };
  if (body !== undefined) init.body = JSON.stringify(body);
  let res;
  try {
    res = await fetch(path, init);
  } catch (e) {
    return { ok: false, status: 0, body: null, error: `${method} ${path}: no answer from the controller (${e.message})` };
  }
  let data = null;
  const text = await res.text().catch(() => '');
  if (text) {
    try { data = JSON.parse(text); } catch { data = null; }
  }
  if (res.ok) return { ok: true, status: res.status, body: data, error: null };
  const msg = (data && data.error) || text || res.statusText || 'request failed';
  return { ok: false, status: res.status, body: data, error: msg };
}

export const get = (path) => request('GET', path);
export const post = (path, body = {}) => request('POST', path, body);

/**
 * WebSocket /api/ws with automatic reconnection (exponential backoff 0.25 s … 5 s).
 * handlers: {onMessage(msg), onOpen(), onClose()}.
 */
export function connect(handlers) {
  let delay = 250;
  let ws = null;
  let timer = null;
  const url = () => {
    const proto = location.protocol === 'https:' ? 'wss:' : 'ws:';
    const q = token ? '?token=' + encodeURIComponent(token) : '';
    return `${proto}//${location.host}/api/ws${q}`;
  };
  function open() {
    timer = null;
    const early = window.hexaglideEarlySocket;
    window.hexaglideEarlySocket = null;
    let queued = [];
    if (early && early.ws && !early.closed) {
      // The socket index.html opened before the modules loaded.
      ws = early.ws;
      queued = early.queue;
    } else {
      try {
        ws = new WebSocket(url());
      } catch {
        schedule();
        return;
      }
    }
    ws.onopen = () => {
      delay = 250;
      handlers.onOpen && handlers.onOpen();
    };
    ws.onmessage = (ev) => {
      let msg;
      try { msg = JSON.parse(ev.data); } catch { return; }
      handlers.onMessage(msg);
    };
    ws.onclose = () => {
      ws = null;
      handlers.onClose && handlers.onClose();
      schedule();
    };
    ws.onerror = () => { /* onclose follows */ };
    if (ws.readyState === WebSocket.OPEN) ws.onopen();
    for (const data of queued) ws.onmessage({ data });
  }
  function schedule() {
    if (timer) return;
    timer = setTimeout(open, delay);
    delay = Math.min(delay * 2, 5000);
  }
  open();
  return { get connected() { return ws !== null && ws.readyState === WebSocket.OPEN; } };
}
