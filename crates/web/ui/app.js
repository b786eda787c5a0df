// hexaglide serve — the page. Talks to the JSON API and the WebSocket of docs/web.md.
// Plain ES modules, no build step. The 3D view (three.js) loads on its own: without it
// everything else works and a notice stands in its place.

import { get, post, connect } from './api.js';
import { StripChart } from './plots.js';

const $ = (id) => document.getElementById(id);
const AXES = ['x', 'y', 'z', 'a', 'b', 'c'];
const STATES = ['idle', 'running', 'holding', 'stopping', 'faulted', 'estop', 'disconnected'];
const SLIDER_COLORS = ['#ff6b6b', '#ffa94d', '#ffe066', '#69db7c', '#4dabf7', '#da77f2'];

const ui = {
  status: null,       // the latest status object
  machine: null,      // GET /api/machine
  program: null,      // the program object
  lineEls: [],        // program view: one element per source line
  currentLine: null,
  problemLines: new Set(),
  view: null,         // the 3D view, once three.js has loaded
  connected: false,
  lastJobName: null,
  hellos: 0,         // hello messages seen (the first one is the page's own start)
};

// ---------------------------------------------------------------- event log

/** Appends to the event log. `key`: the same text the server also sent as an event (within 3 s) is shown once. */
function log(level, text, key) {
  const k = key || text;
  const now = Date.now();
  for (const old of [...$('log').children].slice(-6)) {
    if (old.dataset.key === k && now - Number(old.dataset.at) < 3000) return;
  }
  const li = document.createElement('li');
  li.dataset.key = k;
  li.dataset.at = String(now);
  li.className = level;
  const t = document.createElement('span');
  t.className = 't';
  t.textContent = new Date().toLocaleTimeString([], { hour12: false }) + ' ';
  li.append(t, document.createTextNode(text));
  const box = $('log');
  box.append(li);
  while (box.children.length > 500) box.firstChild.remove();
  box.scrollTop = box.scrollHeight;
}

/** POST and log a failure with the server's `error` text; returns the result. */
async function act(path, body, what) {
  const r = await post(path, body);
  if (!r.ok) log('error', `${what || path}: ${r.error}${r.status ? ` (${r.status})` : ''}`, r.error);
  return r;
}

// ---------------------------------------------------------------- DRO and state

function fmt(x, d) {
  if (x === null || x === undefined || !Number.isFinite(x)) return '—';
  const t = x.toFixed(d);
  return /^-0\.?0*$/.test(t) ? t.slice(1) : t; // no "-0.000"
}

function setText(id, text) {
  const el = $(id);
  if (el.textContent !== text) el.textContent = text;
}

// Telemetry figures: status messages per second and the DRO's latency behind the machine
// (now − the sample's wall-clock stamp). window.hexaglideTelemetry is read by the browser test.
const telemetry = { count: 0, since: performance.now(), rate: null, latencies: [], total: 0 };
window.hexaglideTelemetry = telemetry;

function noteTelemetry(s) {
  telemetry.count++;
  telemetry.total++;
  if (Number.isFinite(s.stamp_ms)) {
    telemetry.latencies.push(Date.now() - s.stamp_ms);
    if (telemetry.latencies.length > 20000) telemetry.latencies.splice(0, 10000);
  }
  const now = performance.now();
  if (now - telemetry.since >= 1000) {
    telemetry.rate = (telemetry.count * 1000) / (now - telemetry.since);
    telemetry.count = 0;
    telemetry.since = now;
    const recent = telemetry.latencies.slice(-50);
    const lat = recent.length ? Math.max(...recent) : null;
    setText('link', `${telemetry.rate.toFixed(0)} Hz${lat === null ? '' : `, latency ≤ ${lat.toFixed(0)} ms`}`);
  }
}

function showStatus(s) {
  if (!ui.status) {
    // The page is usable: the machine is on screen (ms since the navigation started).
    telemetry.usableMs = performance.now();
    performance.mark('hexaglide-usable');
  }
  ui.status = s;
  noteTelemetry(s);
  const st = STATES.includes(s.state) ? s.state : 'unknown';
  const stEl = $('state');
  setText('state', s.state || '—');
  stEl.className = 'state state-' + st;
  stEl.dataset.state = s.state || '';
  stEl.dataset.seq = String(s.seq);

  const tcp = s.tcp || [];
  AXES.forEach((a, i) => setText('dro-' + a, fmt(tcp[i], 3)));
  const q = s.joints || [];
  const e = s.ferror_um || [];
  for (let i = 0; i < 6; i++) {
    setText('dro-q' + (i + 1), fmt(q[i], 3));
    setText('dro-e' + (i + 1), fmt(e[i], 1));
    $('dro-e' + (i + 1)).classList.toggle('big', Math.abs(e[i]) > 50);
  }
  setText('dro-feed', fmt(s.feed_mm_min, 0));
  setText('dro-feed-cmd', fmt(s.feed_cmd_mm_min, 0));
  setText('dro-override', s.override_pct === undefined ? '—' : `${Math.round(s.override_pct)} %`);
  if (s.job) {
    setText('dro-job', `${s.job.kind}${s.job.name ? ': ' + s.job.name : ''}`);
    setText('dro-time', `${fmt(s.job.t, 1)} / ${fmt(s.job.planned_t, 1)} s`);
  } else {
    setText('dro-job', '—');
    setText('dro-time', `machine ${fmt(s.time_s, 1)} s`);
  }
  setText('dro-line', s.line ? String(s.line) : '—');
  setText('fault', s.fault || '');
  const ps = $('program-stop');
  if (s.program_stop) {
    setText('program-stop', `program stop at line ${s.program_stop} — Resume to go on`);
    ps.hidden = false;
  } else if (!ps.hidden) {
    ps.hidden = true;
  }
  if (typeof s.optional_stop === 'boolean' && !optionalStopPending) $('optional-stop').checked = s.optional_stop;

  // The override slider follows the machine unless the operator is dragging it.
  if (!overrideDragging && performance.now() > overrideQuietUntil && s.override_pct !== undefined) {
    $('override').value = String(Math.round(s.override_pct));
    setText('override-value', `${Math.round(s.override_pct)} %`);
  }

  highlightLine(s.job && s.job.kind === 'program' ? s.line : null);
  updateButtons();

  ferrorChart.push(s.time_s, e.slice(0, 6));
  feedChart.push(s.time_s, [s.feed_mm_min, s.feed_cmd_mm_min]);

  if (ui.view) {
    ui.view.setTrailRecording(s.state === 'running' || s.state === 'holding' || s.state === 'stopping');
    ui.view.setPoints(s.points);
  }
  // A new program run: the trail starts afresh (jogs and MDI moves add to it).
  const jobKey = s.job ? `${s.job.kind}:${s.job.name}` : null;
  if (jobKey && jobKey !== ui.lastJobName && s.job.kind === 'program' && ui.view) ui.view.clearTrail();
  ui.lastJobName = jobKey;
}

function updateButtons() {
  const s = ui.status ? ui.status.state : 'disconnected';
  const conn = ui.connected;
  const idle = conn && s === 'idle';
  const hasProg = !!ui.program;
  $('btn-check').disabled = !hasProg;
  $('btn-start').disabled = !(idle && hasProg);
  $('btn-hold').disabled = !(conn && s === 'running');
  $('btn-resume').disabled = !(conn && s === 'holding');
  $('btn-abort').disabled = !(conn && (s === 'running' || s === 'holding' || s === 'stopping'));
  $('btn-reset').disabled = !(conn && (s === 'faulted' || s === 'estop'));
  for (const b of document.querySelectorAll('[data-jog]')) b.disabled = !idle;
  $('mdi').disabled = !idle;
}

// ---------------------------------------------------------------- program view

function showProgram(p) {
  ui.program = p;
  const box = $('program');
  box.textContent = '';
  ui.lineEls = [];
  ui.currentLine = null;
  ui.problemLines = new Set();
  $('problems').textContent = '';
  if (!p) {
    setText('program-name', 'none');
    showCheck(null);
    if (ui.view) ui.view.setProgram(null);
    updateButtons();
    return;
  }
  setText('program-name', p.name + (p.truncated ? ' (toolpath preview truncated)' : ''));
  const lines = (p.text || '').split(/\r?\n/);
  if (lines.length > 1 && lines[lines.length - 1] === '') lines.pop();
  const frag = document.createDocumentFragment();
  lines.forEach((text, i) => {
    const d = document.createElement('div');
    d.className = 'ln';
    d.dataset.line = String(i + 1);
    const no = document.createElement('span');
    no.className = 'no';
    no.textContent = String(i + 1);
    const tx = document.createElement('span');
    tx.className = 'tx';
    tx.textContent = text || ' ';
    d.append(no, tx);
    frag.append(d);
    ui.lineEls.push(d);
  });
  box.append(frag);
  box.scrollTop = 0;
  const sel = $('program-select');
  if ([...sel.options].some((o) => o.value === p.name)) sel.value = p.name;
  showCheck(p.check || null);
  if (ui.view) ui.view.setProgram(p);
  updateButtons();
}

function highlightLine(line) {
  if (line === ui.currentLine) return;
  if (ui.currentLine && ui.lineEls[ui.currentLine - 1]) ui.lineEls[ui.currentLine - 1].classList.remove('current');
  ui.currentLine = line;
  const el = line ? ui.lineEls[line - 1] : null;
  if (el) {
    el.classList.add('current');
    scrollToLine(line, false);
  }
}

function scrollToLine(line, flash) {
  const el = ui.lineEls[line - 1];
  if (!el) return;
  const box = $('program');
  const top = el.offsetTop - box.offsetTop;
  if (top < box.scrollTop || top + el.offsetHeight > box.scrollTop + box.clientHeight) {
    box.scrollTop = Math.max(0, top - box.clientHeight / 2);
  }
  if (flash) {
    el.classList.add('flash');
    setTimeout(() => el.classList.remove('flash'), 1200);
  }
}

/** The check object: a summary next to the program name, each problem at its line. */
function showCheck(c) {
  const res = $('check-result');
  for (const l of ui.problemLines) {
    const el = ui.lineEls[l - 1];
    if (el) { el.classList.remove('problem'); el.removeAttribute('title'); }
  }
  ui.problemLines = new Set();
  $('problems').textContent = '';
  if (!c) {
    res.textContent = '';
    res.className = 'check';
    delete res.dataset.ok;
    return;
  }
  const problems = c.problems || [];
  res.dataset.ok = String(!!c.ok);
  if (c.ok) {
    res.textContent = `✓ checked: ${c.motions ?? '?'} motions, ${fmt(c.path_mm, 1)} mm`;
    res.className = 'check ok';
  } else {
    const total = problems.length + (c.more || 0);
    res.textContent = `✗ ${total} problem${total === 1 ? '' : 's'}${c.more ? ` (first ${problems.length} listed)` : ''}`;
    res.className = 'check bad';
  }
  const list = $('problems');
  for (const p of problems) {
    const li = document.createElement('li');
    const where = document.createElement('span');
    where.className = 'where';
    where.textContent = p.line ? `line ${p.line}${p.col ? ':' + p.col : ''}` : (p.file || '');
    li.append(where, document.createTextNode(p.message + (p.text ? `  — ${p.text}` : '')));
    if (p.line) {
      li.addEventListener('click', () => scrollToLine(p.line, true));
      const el = ui.lineEls[p.line - 1];
      if (el) {
        el.classList.add('problem');
        el.title = (el.title ? el.title + '\n' : '') + p.message;
        ui.problemLines.add(p.line);
      }
    }
    list.append(li);
  }
}

async function loadProgram() {
  const r = await get('/api/program');
  if (r.ok && ui.program && r.body && r.body.name === ui.program.name && r.body.text === ui.program.text) {
    // The same program: keep the view (and a check result the page already shows).
    if (r.body.check) showCheck(r.body.check);
    return;
  }
  if (r.ok) showProgram(r.body);
  else if (r.status === 404) showProgram(null);
  else log('error', `program: ${r.error}`);
}

async function loadProgramList() {
  const r = await get('/api/programs');
  if (!r.ok) { log('error', `programs: ${r.error}`); return; }
  const sel = $('program-select');
  const keep = ui.program ? ui.program.name : '';
  sel.textContent = '';
  const first = document.createElement('option');
  first.value = '';
  first.textContent = r.body.folder ? `— ${r.body.folder}/ —` : '— program —';
  sel.append(first);
  for (const f of r.body.files || []) {
    const o = document.createElement('option');
    o.value = f;
    o.textContent = f;
    sel.append(o);
  }
  sel.value = [...sel.options].some((o) => o.value === keep) ? keep : '';
}

// ---------------------------------------------------------------- controls

let overrideDragging = false;
let overrideQuietUntil = 0; // the slider ignores the status until the change it sent is back
let optionalStopPending = false;
let overrideTimer = null;

function wireControls() {
  $('program-select').addEventListener('change', async (ev) => {
    const path = ev.target.value;
    if (!path) return;
    const r = await act('/api/program/open', { path }, `open ${path}`);
    if (r.ok) showProgram(r.body);
  });
  $('upload').addEventListener('change', async (ev) => {
    const f = ev.target.files && ev.target.files[0];
    if (!f) return;
    const text = await f.text();
    const r = await act('/api/program/upload', { name: f.name, text }, `upload ${f.name}`);
    if (r.ok) { showProgram(r.body); loadProgramList(); }
    ev.target.value = '';
  });
  $('btn-check').addEventListener('click', async () => {
    const res = $('check-result');
    res.textContent = 'checking…';
    res.className = 'check';
    delete res.dataset.ok;
    const r = await post('/api/check');
    if (r.ok) {
      if (ui.program) ui.program.check = r.body;
      showCheck(r.body);
      if (!r.body.ok) log('warn', `check: ${(r.body.problems || []).length} problem(s)`);
    } else {
      res.textContent = '';
      log('error', `check: ${r.error}`);
    }
  });
  $('btn-start').addEventListener('click', async () => {
    const r = await post('/api/start');
    if (!r.ok) {
      log('error', `start: ${r.error} (${r.status})`, r.error);
      // 422: the program has problems; the answer carries the check ({"error", "check"}).
      const c = r.body && (r.body.check || (r.body.problems ? r.body : null));
      if (r.status === 422 && c) {
        if (ui.program) ui.program.check = c;
        showCheck(c);
      }
    }
  });
  $('btn-hold').addEventListener('click', () => act('/api/hold', {}, 'feed hold'));
  $('btn-resume').addEventListener('click', () => act('/api/resume', {}, 'resume'));
  $('btn-abort').addEventListener('click', () => act('/api/abort', {}, 'abort'));
  $('btn-estop').addEventListener('click', () => act('/api/estop', {}, 'E-STOP'));
  $('btn-reset').addEventListener('click', () => act('/api/reset', {}, 'reset'));

  $('optional-stop').addEventListener('change', async (ev) => {
    optionalStopPending = true;
    const r = await act('/api/optional-stop', { on: ev.target.checked }, 'optional stop');
    optionalStopPending = false;
    if (r.ok) log('info', `optional stop (M1) ${ev.target.checked ? 'on' : 'off'}`);
    else ev.target.checked = !ev.target.checked;
  });

  const ov = $('override');
  const sendOverride = () => {
    overrideTimer = null;
    overrideQuietUntil = performance.now() + 1000;
    act('/api/override', { percent: Number(ov.value) }, 'override');
  };
  ov.addEventListener('pointerdown', () => { overrideDragging = true; });
  ov.addEventListener('pointerup', () => { overrideDragging = false; });
  ov.addEventListener('input', () => {
    overrideQuietUntil = performance.now() + 1000;
    setText('override-value', `${ov.value} %`);
    if (!overrideTimer) overrideTimer = setTimeout(sendOverride, 80);
  });
  ov.addEventListener('change', () => {
    overrideDragging = false;
    if (overrideTimer) { clearTimeout(overrideTimer); overrideTimer = null; }
    sendOverride();
  });

  for (const b of document.querySelectorAll('[data-jog]')) {
    b.addEventListener('click', () => {
      const step = Number($('jog-step').value) * Number(b.dataset.dir);
      const feed = Number($('jog-feed').value) || 1000;
      const ax = b.dataset.jog;
      const body = /^[1-6]$/.test(ax)
        ? { mode: 'joint', axis: Number(ax), distance: step, feed }
        : { mode: 'cartesian', axis: ax, distance: step, feed };
      act('/api/jog', body, `jog ${ax.toUpperCase()}${step > 0 ? '+' : ''}${step}`);
    });
  }

  const mdi = $('mdi');
  const history = [];
  let hpos = 0;
  mdi.addEventListener('keydown', async (ev) => {
    if (ev.key === 'ArrowUp' && hpos > 0) { mdi.value = history[--hpos]; ev.preventDefault(); return; }
    if (ev.key === 'ArrowDown') {
      hpos = Math.min(history.length, hpos + 1);
      mdi.value = history[hpos] || '';
      ev.preventDefault();
      return;
    }
    if (ev.key !== 'Enter') return;
    const line = mdi.value.trim();
    if (!line) return;
    history.push(line);
    hpos = history.length;
    const msg = $('mdi-msg');
    msg.textContent = 'sending…';
    msg.className = 'msg';
    const r = await post('/api/mdi', { line });
    if (r.ok) {
      const modes = r.body && r.body.modes;
      msg.textContent = modes ? `ok: ${line}\nmodes: ${modes}` : `ok: ${line}`;
      msg.className = 'msg ok';
      log('info', `MDI ${line}`);
      mdi.value = '';
    } else {
      const probs = (r.body && r.body.problems) || [];
      const detail = [...new Set(probs.map((p) => p.message))].filter((t) => t && !r.error.includes(t));
      const more = detail.length > 3 ? `\n… ${detail.length - 3} more` : '';
      msg.textContent = `refused: ${r.error}${detail.length ? '\n' + detail.slice(0, 3).join('\n') : ''}${more}`;
      msg.className = 'msg error';
      log('error', `MDI ${line}: ${r.error} (${r.status})`, r.error);
    }
  });

  $('btn-log-clear').addEventListener('click', () => { $('log').textContent = ''; });
  $('btn-view-reset').addEventListener('click', () => ui.view && ui.view.resetCamera());
  $('btn-trail-clear').addEventListener('click', () => ui.view && ui.view.clearTrail());

  // Keyboard: Escape is a feed hold while running (in AXIS it aborts; a hold is gentler and
  // Abort is one click away). Outside text fields, arrows and PgUp/PgDn jog one step as in AXIS.
  const keyJog = { ArrowLeft: 'jog-x-minus', ArrowRight: 'jog-x-plus', ArrowDown: 'jog-y-minus', ArrowUp: 'jog-y-plus',
    PageDown: 'jog-z-minus', PageUp: 'jog-z-plus' };
  document.addEventListener('keydown', (ev) => {
    if (ev.key === 'Escape' && ui.status && ui.status.state === 'running') { act('/api/hold', {}, 'feed hold'); return; }
    const tag = ev.target && ev.target.tagName;
    if (tag === 'INPUT' || tag === 'SELECT' || tag === 'TEXTAREA' || ev.ctrlKey || ev.altKey || ev.metaKey) return;
    const id = keyJog[ev.key];
    if (id && !$(id).disabled) {
      ev.preventDefault();
      $(id).click();
    }
  });
}

// ---------------------------------------------------------------- parameters

async function loadParams() {
  const r = await get('/api/params');
  if (r.ok) showParams(r.body);
  else log('error', `parameters: ${r.error}`);
}

function showParams(obj) {
  const table = $('params');
  const head = table.tHead;
  const body = table.tBodies[0];
  const params = (obj && obj.params) || [];
  const n = params.reduce((k, p) => Math.max(k, (p.values || []).length), 0) || 6;
  head.textContent = '';
  const hr = document.createElement('tr');
  hr.append(document.createElement('th'));
  for (let i = 0; i < n; i++) {
    const th = document.createElement('th');
    th.textContent = String(i + 1);
    hr.append(th);
  }
  const all = document.createElement('th');
  all.textContent = 'all';
  hr.append(all);
  head.append(hr);
  body.textContent = '';
  for (const p of params) {
    const tr = document.createElement('tr');
    tr.dataset.name = p.name;
    const th = document.createElement('th');
    th.textContent = p.label || p.name;
    th.title = p.name;
    if (p.unit) {
      const u = document.createElement('span');
      u.className = 'unit';
      u.textContent = p.unit;
      th.append(u);
    }
    tr.append(th);
    for (let i = 0; i <= n; i++) {
      const td = document.createElement('td');
      const inp = document.createElement('input');
      inp.type = 'text';
      inp.inputMode = 'decimal';
      const isAll = i === n;
      const v = isAll ? null : p.values[i];
      inp.value = isAll ? '' : String(roundSig(v));
      inp.dataset.orig = inp.value;
      if (isAll) { inp.className = 'all'; inp.placeholder = 'all'; }
      inp.title = `${p.name}${isAll ? ' (all axes)' : ' axis ' + (i + 1)}`;
      inp.addEventListener('keydown', (ev) => { if (ev.key === 'Enter') inp.blur(); if (ev.key === 'Escape') { inp.value = inp.dataset.orig; inp.blur(); } });
      inp.addEventListener('change', () => setParam(p.name, isAll ? null : i, inp));
      td.append(inp);
      tr.append(td);
    }
    body.append(tr);
  }
}

function roundSig(v) {
  if (!Number.isFinite(v)) return v;
  return Number(v.toPrecision(6));
}

async function setParam(name, axis, inp) {
  const value = Number(inp.value);
  if (inp.value.trim() === '' || !Number.isFinite(value)) {
    inp.value = inp.dataset.orig;
    return;
  }
  const r = await post('/api/params', { axis, name, value });
  if (r.ok) {
    showParams(r.body); // the server's event logs the change
  } else {
    log('error', `parameter ${name}${axis === null ? ' (all)' : ' axis ' + (axis + 1)} = ${value}: ${r.error}`);
    inp.classList.add('refused');
    inp.title = r.error;
    setTimeout(() => { inp.value = inp.dataset.orig; inp.classList.remove('refused'); }, 2500);
  }
}

// ---------------------------------------------------------------- plots

const ferrorChart = new StripChart($('plot-ferror'),
  SLIDER_COLORS.map((color, i) => ({ label: `e${i + 1}`, color })), { span: 30, minRange: 10, symmetric: true });
const feedChart = new StripChart($('plot-feed'),
  [{ label: 'measured', color: '#39d0ff', width: 1.6 }, { label: 'commanded', color: '#e0b23a', dash: [5, 4] }],
  { span: 30, minRange: 100 });
setInterval(() => { ferrorChart.draw(); feedChart.draw(); }, 100);

// ---------------------------------------------------------------- 3D view

async function startView() {
  const container = $('view3d');
  const notice = $('view3d-notice');
  let THREE, OrbitControls;
  try {
    THREE = await import('three');
    ({ OrbitControls } = await import('three/addons/controls/OrbitControls.js'));
  } catch (e) {
    notice.textContent = '3D view: three.js not installed — run `npm ci --prefix crates/web`';
    notice.hidden = false;
    container.dataset.rendered = 'none';
    console.warn('three.js:', e);
    return;
  }
  try {
    ui.view = (await import('./view3d.js')).createView(container, THREE, OrbitControls);
  } catch (e) {
    notice.textContent = '3D view: ' + e.message;
    notice.hidden = false;
    container.dataset.rendered = 'none';
    return;
  }
  if (ui.machine) ui.view.setMachine(ui.machine);
  if (ui.program) ui.view.setProgram(ui.program);
  if (ui.status) ui.view.setPoints(ui.status.points);
}

async function loadMachine() {
  const r = await get('/api/machine');
  if (!r.ok) { log('error', `machine: ${r.error}`); return; }
  ui.machine = r.body;
  document.title = `hexaglide — ${r.body.name || 'machine'}`;
  if (ui.view) {
    ui.view.setMachine(r.body);
    if (ui.status) ui.view.setPoints(ui.status.points);
  }
}

// ---------------------------------------------------------------- start

function onMessage(msg) {
  switch (msg.type) {
    case 'status':
      showStatus(msg);
      break;
    case 'event':
      log(msg.level || 'info', msg.text || '');
      // Jobs that change the program or its check: refresh what the page shows.
      if (/open|upload|load/i.test(msg.text || '') && !(ui.program && (msg.text || '').includes(ui.program.name))) loadProgram();
      break;
    case 'hello': {
      const name = msg.program || null;
      const have = ui.program ? ui.program.name : null;
      if (name !== have) loadProgram();
      // A reconnection: the server may have restarted; refresh what does not come by status.
      if (ui.hellos++ > 0) {
        loadParams();
        loadProgramList();
        loadMachine();
      }
      break;
    }
    default:
      break;
  }
}

wireControls();
connect({
  onMessage,
  onOpen() {
    ui.connected = true;
    $('banner').hidden = true;
    document.body.classList.remove('offline');
    updateButtons();
  },
  onClose() {
    if (ui.connected) log('warn', 'connection to the controller lost; reconnecting…');
    ui.connected = false;
    $('banner').hidden = false;
    document.body.classList.add('offline');
    const stEl = $('state');
    stEl.textContent = 'disconnected';
    stEl.className = 'state state-disconnected';
    stEl.dataset.state = 'disconnected';
    updateButtons();
  },
});
loadMachine();
loadProgramList();
loadProgram();
loadParams();
startView();
updateButtons();
