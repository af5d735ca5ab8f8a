// The supervisor console's page logic. Talks only to pace-console's /api (client/console/README.md): every
// request carries "Authorization: Bearer <token>" from the token box; the token lives in this page's memory
// only (no cookie, no storage), so reloading the page asks for it again.
'use strict';

const GRID = 240;           // cells each way (README.md, "Conventions")
const CELL_M = 0.1;         // metres per cell
const VIEW_PX = 480;        // canvas size: 2 px per cell
const PX_PER_M = VIEW_PX / (GRID * CELL_M);
const NOTE_TTL_S = 60;

const state = {
  token: '',
  rateHz: 5,
  selected: null,       // robot id
  stream: null,         // AbortController of the open event stream
  retry: null,          // timer of the next reconnection
  rows: new Map(),      // robot id -> {tr, cells}
  robots: new Map(),    // robot id -> latest RobotStatus
  lastNote: new Map(),  // robot id -> {id, text, state}
  view: null,           // latest RobotView of the selected robot
  decoded: {l1: null, l1Key: '', l2: null, l2Key: ''},
  frameMs: [],          // draw times of the last frames
  views: 0,             // views drawn
  fleets: 0,            // fleet events received
  parseTimer: null,
  parsedText: null,     // the note text the shown parse belongs to
};

const $ = (id) => document.getElementById(id);

// ---------------------------------------------------------------------------------------------------------
// Messages and requests

function showMessage(text, kind) {
  const m = $('message');
  m.textContent = text || '';
  m.className = text ? kind : '';
}

function errorText(j, status) {
  if (j && j.error) return `${j.error} (${j.code || 'HTTP ' + status})`;
  return `pace-console answered HTTP ${status}`;
}

async function api(method, path, body) {
  const headers = {Authorization: 'Bearer ' + state.token};
  if (body !== undefined) headers['Content-Type'] = 'application/json';
  let resp;
  try {
    resp = await fetch(path, {method, headers, body: body === undefined ? undefined : JSON.stringify(body)});
  } catch (e) {
    return {ok: false, status: 0, json: {error: 'pace-console is unreachable: ' + e.message, code: 'UNAVAILABLE'}};
  }
  let json = null;
  try { json = await resp.json(); } catch (e) { json = null; }
  return {ok: resp.ok, status: resp.status, json};
}

function setLink(text, kind) {
  const b = $('link-state');
  b.textContent = text;
  b.className = 'badge ' + (kind || '');
}

// ---------------------------------------------------------------------------------------------------------
// The live event stream (server-sent events read with fetch, so the token travels as a header)

function openStream() {
  if (state.stream) state.stream.abort();
  clearTimeout(state.retry);
  if (!state.token) return;
  const controller = new AbortController();
  state.stream = controller;
  let url = '/api/stream?hz=' + state.rateHz;
  if (state.selected) url += '&robot=' + encodeURIComponent(state.selected);
  readStream(url, controller).catch((e) => {
    if (controller.signal.aborted) return;
    setLink('reconnecting', '');
    showMessage('live stream lost: ' + e.message + '; reconnecting', 'error');
    state.retry = setTimeout(openStream, 1000);
  });
}

async function readStream(url, controller) {
  const resp = await fetch(url, {headers: {Authorization: 'Bearer ' + state.token}, signal: controller.signal});
  if (!resp.ok) {
    let j = null;
    try { j = await resp.json(); } catch (e) { j = null; }
    showMessage(errorText(j, resp.status), 'error');
    if (resp.status === 401 || resp.status === 403) {
      setLink('token refused', 'refused');
      return;  // a wrong token stays wrong: wait for a new one
    }
    if (resp.status === 404 && state.selected) {  // the robot went away: back to the fleet
      selectRobot(null);
      return;
    }
    setLink('reconnecting', '');
    state.retry = setTimeout(openStream, 2000);
    return;
  }
  setLink('live', 'live');
  if ($('message').className === 'error') showMessage('', '');
  const reader = resp.body.getReader();
  const decoder = new TextDecoder();
  let buffer = '';
  for (;;) {
    const {value, done} = await reader.read();
    if (done) break;
    buffer += decoder.decode(value, {stream: true});
    let end;
    while ((end = buffer.indexOf('\n\n')) >= 0) {
      const block = buffer.slice(0, end);
      buffer = buffer.slice(end + 2);
      let name = 'message';
      const data = [];
      for (const line of block.split('\n')) {
        if (line.startsWith('event: ')) name = line.slice(7);
        else if (line.startsWith('data: ')) data.push(line.slice(6));
      }
      onEvent(name, data.join('\n'));
    }
  }
  if (controller.signal.aborted) return;
  // The console ended the stream: after a refused token it said why in an "error" event.
  if ($('link-state').textContent !== 'token refused') {
    setLink('reconnecting', '');
    state.retry = setTimeout(openStream, 1000);
  }
}

function onEvent(name, data) {
  let j;
  try { j = JSON.parse(data); } catch (e) { return; }
  if (name === 'fleet') {
    state.fleets += 1;
    renderFleet(j.robots || []);
  } else if (name === 'view') {
    state.view = j;
    draw();
  } else if (name === 'error') {
    showMessage(errorText(j, 0), 'error');
    if (j.code === 'UNAUTHENTICATED' || j.code === 'PERMISSION_DENIED') setLink('token refused', 'refused');
  }
}

// ---------------------------------------------------------------------------------------------------------
// The fleet table

function describe(instr) {
  if (!instr) return '';
  const dir = (instr.direction || '').replace('DIRECTION_', '').toLowerCase();
  const bin = (instr.distance || '').replace('DISTANCE_BIN_', '').toLowerCase();
  return `${dir}${instr.severity ? ' ' + instr.severity : ''}${bin && bin !== 'unspecified' ? ' ' + bin : ''}`;
}

function shortState(s) {
  return (s || '').replace('DELIVERY_STATE_', '').toLowerCase();
}

function secondsSince(unixNs) {
  const ns = Number(unixNs || 0);
  if (!ns) return null;
  return Math.max(0, (Date.now() - ns / 1e6) / 1000);
}

function makeRow(id) {
  const tr = document.createElement('tr');
  tr.dataset.robot = id;
  const cells = {};
  for (const k of ['robot', 'link', 'state', 'speed', 'instruction', 'remaining', 'age', 'note', 'stop']) {
    const td = document.createElement('td');
    td.className = 'c-' + k;
    tr.appendChild(td);
    cells[k] = td;
  }
  const button = document.createElement('button');
  button.type = 'button';
  cells.stop.appendChild(button);
  button.addEventListener('click', (ev) => {
    ev.stopPropagation();
    const r = state.robots.get(id);
    estop(!(r && r.emergency_stopped), [id]);
  });
  cells.button = button;
  tr.addEventListener('click', () => selectRobot(id));
  return {tr, cells};
}

function renderFleet(robots) {
  const tbody = $('fleet-rows');
  const seen = new Set();
  for (const r of robots) {
    seen.add(r.robot_id);
    state.robots.set(r.robot_id, r);
    let row = state.rows.get(r.robot_id);
    if (!row) {
      row = makeRow(r.robot_id);
      state.rows.set(r.robot_id, row);
      tbody.appendChild(row.tr);
    }
    const c = row.cells;
    const speed = r.velocity ? r.velocity.v : 0;
    c.robot.textContent = r.robot_id;
    const ago = secondsSince(r.last_seen_unix_ns);
    c.link.textContent = r.connected ? 'connected' : (ago === null ? 'never seen' : `lost ${ago.toFixed(0)} s ago`);
    c.state.textContent = r.emergency_stopped ? 'E-STOP ENGAGED' : (!r.connected ? '-' : Math.abs(speed) < 0.05 ? 'stopped' : 'moving');
    c.speed.textContent = r.connected ? speed.toFixed(2) + ' m/s' : '';
    const first = (r.instructions || [])[0];
    c.instruction.textContent = first ? describe(first.instruction) : '';
    c.remaining.textContent = first ? first.remaining_distance_m.toFixed(1) + ' m' : '';
    c.age.textContent = r.forecast_age_ms < 0 ? 'none' : Math.round(r.forecast_age_ms) + ' ms';
    const note = state.lastNote.get(r.robot_id);
    if (note) {
      const active = (r.instructions || []).find((a) => a.instruction_id === note.id);
      if (active) note.state = shortState(active.state);
      else if (['accepted', 'delivered', 'acknowledged'].includes(note.state)) note.state = 'passed or expired';
      c.note.textContent = `"${note.text}": ${note.state}`;
    }
    c.button.textContent = r.emergency_stopped ? 'Release' : 'Stop';
    c.button.className = r.emergency_stopped ? '' : 'stop';
    row.tr.classList.toggle('estop', !!r.emergency_stopped);
    row.tr.classList.toggle('selected', r.robot_id === state.selected);
  }
  for (const [id, row] of state.rows) {
    if (!seen.has(id)) { row.tr.remove(); state.rows.delete(id); state.robots.delete(id); }
  }
  $('fleet-count').textContent = `(${robots.length} robots, ${robots.filter((r) => r.connected).length} connected)`;
  renderEstopState();
}

function renderEstopState() {
  const b = $('estop-state');
  const r = state.selected && state.robots.get(state.selected);
  const engaged = !!(r && r.emergency_stopped);
  b.textContent = engaged ? 'E-STOP ENGAGED' : 'released';
  b.className = 'badge ' + (engaged ? 'engaged' : 'released');
  $('stop-robot').disabled = engaged;
  $('release-robot').disabled = !engaged;
}

function selectRobot(id) {
  state.selected = id;
  state.view = null;
  state.decoded = {l1: null, l1Key: '', l2: null, l2Key: ''};
  $('robot').hidden = !id;
  $('robot-title').textContent = id || '';
  $('note').value = '';
  $('parse').textContent = '';
  $('note-result').textContent = '';
  $('send-note').disabled = true;
  for (const [rid, row] of state.rows) row.tr.classList.toggle('selected', rid === id);
  renderEstopState();
  clearCanvas();
  openStream();
}

// ---------------------------------------------------------------------------------------------------------
// The map: Level-1 of the latest observation, the latest forecast's Level-2 moved into that frame, G1, G2,
// the robot. Robot frame: x forward (right on the canvas), y left (up); grid row 0 is the most negative y.

function decodeCells(b64) {
  const s = atob(b64 || '');
  const out = new Int8Array(s.length);
  for (let i = 0; i < s.length; ++i) out[i] = (s.charCodeAt(i) << 24) >> 24;
  return out;
}

// A 240 x 240 layer, unknown cells transparent.
function layer(cells, free, occupied) {
  const c = document.createElement('canvas');
  c.width = GRID;
  c.height = GRID;
  const g = c.getContext('2d');
  const img = g.createImageData(GRID, GRID);
  const d = img.data;
  for (let row = 0; row < GRID; ++row) {
    const out = (GRID - 1 - row) * GRID * 4;  // canvas rows run down, grid rows up
    for (let col = 0; col < GRID; ++col) {
      const v = cells[row * GRID + col];
      if (v !== 0 && v !== 1) continue;
      const rgb = v === 0 ? free : occupied;
      const o = out + col * 4;
      d[o] = rgb[0]; d[o + 1] = rgb[1]; d[o + 2] = rgb[2]; d[o + 3] = 255;
    }
  }
  g.putImageData(img, 0, 0);
  return c;
}

function toCanvas(x, y) { return [VIEW_PX / 2 + PX_PER_M * x, VIEW_PX / 2 - PX_PER_M * y]; }

function clearCanvas() {
  const g = $('map').getContext('2d');
  g.setTransform(1, 0, 0, 1, 0, 0);
  g.fillStyle = '#3a3f47';
  g.fillRect(0, 0, VIEW_PX, VIEW_PX);
}

function dot(g, x, y, r, color) {
  const [cx, cy] = toCanvas(x, y);
  g.beginPath();
  g.arc(cx, cy, r, 0, 2 * Math.PI);
  g.fillStyle = color;
  g.fill();
  g.lineWidth = 2;
  g.strokeStyle = '#000';
  g.stroke();
}

function draw() {
  const t0 = performance.now();
  const v = state.view;
  const g = $('map').getContext('2d');
  clearCanvas();
  if (!v || !v.observation || !v.observation.level1) {
    $('view-info').textContent = 'no observation from this robot yet';
    return;
  }
  const obs = v.observation;
  const pl = obs.pose || {x: 0, y: 0, theta: 0};
  const fc = v.forecast && v.forecast.forecast;
  let rel = null;  // the forecast's frame in the latest observation's frame
  if (fc && fc.level2) {
    const key = String(v.forecast.observation_sequence);
    if (state.decoded.l2Key !== key) {
      state.decoded.l2 = layer(decodeCells(fc.level2.cells), [127, 179, 255], [193, 60, 255]);
      state.decoded.l2Key = key;
    }
    const pf = v.forecast_pose || {x: 0, y: 0, theta: 0};
    const c = Math.cos(pl.theta), s = Math.sin(pl.theta);
    const dx = pf.x - pl.x, dy = pf.y - pl.y;
    rel = {x: c * dx + s * dy, y: -s * dx + c * dy, theta: pf.theta - pl.theta};
    // Canvas transform of the forecast layer: canvas -> metres (forecast frame) -> latest frame -> canvas.
    const rc = Math.cos(rel.theta), rs = Math.sin(rel.theta), h = VIEW_PX / 2;
    g.setTransform(rc, -rs, rs, rc, h * (1 - rc - rs) + PX_PER_M * rel.x, h * (1 + rs - rc) - PX_PER_M * rel.y);
    g.imageSmoothingEnabled = false;
    g.drawImage(state.decoded.l2, 0, 0, VIEW_PX, VIEW_PX);
    g.setTransform(1, 0, 0, 1, 0, 0);
  }
  const l1Key = String(obs.sequence);
  if (state.decoded.l1Key !== l1Key) {
    state.decoded.l1 = layer(decodeCells(obs.level1.cells), [230, 230, 230], [255, 159, 28]);
    state.decoded.l1Key = l1Key;
  }
  g.imageSmoothingEnabled = false;
  g.drawImage(state.decoded.l1, 0, 0, VIEW_PX, VIEW_PX);
  if (obs.level1_subgoal) dot(g, obs.level1_subgoal.x, obs.level1_subgoal.y, 6, '#2ecc40');
  if (fc && fc.subgoal && rel) {
    const c = Math.cos(rel.theta), s = Math.sin(rel.theta);
    dot(g, rel.x + c * fc.subgoal.x - s * fc.subgoal.y, rel.y + s * fc.subgoal.x + c * fc.subgoal.y, 6, '#ff2d55');
  }
  // The robot at the origin of its latest observation, facing +x.
  const [cx, cy] = toCanvas(0, 0);
  g.beginPath();
  g.moveTo(cx + 12, cy);
  g.lineTo(cx - 8, cy - 7);
  g.lineTo(cx - 8, cy + 7);
  g.closePath();
  g.fillStyle = '#ffd60a';
  g.fill();
  g.strokeStyle = '#000';
  g.stroke();

  const ms = performance.now() - t0;
  state.frameMs.push(ms);
  if (state.frameMs.length > 200) state.frameMs.shift();
  state.views += 1;
  const fcText = fc
    ? `forecast for observation ${v.forecast.observation_sequence}, ${Math.round(v.forecast.latency_ms)} ms server latency`
    : 'no forecast yet';
  $('view-info').textContent =
    `observation ${obs.sequence} at (${pl.x.toFixed(1)}, ${pl.y.toFixed(1)}) m, ` +
    `${(obs.velocity ? obs.velocity.v : 0).toFixed(2)} m/s; ${fcText}`;
  const sorted = [...state.frameMs].sort((a, b) => a - b);
  const p = (q) => sorted[Math.min(sorted.length - 1, Math.floor(q * sorted.length))];
  $('perf').textContent = `draw ${p(0.5).toFixed(1)} ms p50, ${p(0.95).toFixed(1)} ms p95 over ${sorted.length} frames`;
}

// For tests and for people measuring the page: its own draw times.
window.paceConsole = {
  stats: () => {
    const s = [...state.frameMs].sort((a, b) => a - b);
    return {
      views: state.views,
      fleets: state.fleets,
      sequence: state.view && state.view.observation ? Number(state.view.observation.sequence) : 0,
      p50_ms: s[Math.floor(0.5 * s.length)] || 0,
      p95_ms: s[Math.floor(0.95 * s.length)] || 0,
    };
  },
};

// ---------------------------------------------------------------------------------------------------------
// Acting: notes and emergency stops

function scheduleParse() {
  clearTimeout(state.parseTimer);
  $('send-note').disabled = true;
  state.parsedText = null;
  const text = $('note').value.trim();
  if (!text) { $('parse').textContent = ''; return; }
  $('parse').textContent = 'parsing...';
  $('parse').className = '';
  state.parseTimer = setTimeout(() => parseNote(text), 200);
}

async function parseNote(text) {
  const r = await api('POST', '/api/parse', {text});
  if ($('note').value.trim() !== text) return;  // typed on meanwhile
  const p = $('parse');
  if (!r.ok) {
    p.textContent = 'Not understood: ' + errorText(r.json, r.status);
    p.className = 'error';
    return;
  }
  let t = 'Understood as: ' + (r.json.readable || []).join('; ');
  if ((r.json.ignored_words || []).length) t += ` (ignored: ${r.json.ignored_words.join(' ')})`;
  if ((r.json.notes || []).length) t += ` - ${r.json.notes.join('; ')}`;
  p.textContent = t;
  p.className = 'ok';
  state.parsedText = text;
  $('send-note').disabled = !state.selected;
}

async function sendNote(ev) {
  ev.preventDefault();
  const text = $('note').value.trim();
  const id = state.selected;
  if (!id || !text || state.parsedText !== text) return;
  $('send-note').disabled = true;
  const r = await api('POST', '/api/robots/' + encodeURIComponent(id) + '/notes', {text, ttl_s: NOTE_TTL_S});
  const out = $('note-result');
  if (!r.ok) {
    out.textContent = 'Not sent: ' + errorText(r.json, r.status);
    out.className = 'error';
    $('send-note').disabled = false;
    return;
  }
  const res = (r.json.results || [])[0] || {};
  const st = shortState(res.state);
  state.lastNote.set(id, {id: r.json.instruction_id, text, state: st});
  out.textContent = `Sent to ${id} as ${r.json.instruction_id}: ${(r.json.readable || []).join('; ')} - ${st}` +
    (res.message ? ` (${res.message})` : '');
  out.className = st === 'rejected' ? 'error' : 'ok';
  out.dataset.instructionId = r.json.instruction_id;
  $('note').value = '';
  $('parse').textContent = '';
}

function confirmAction(text) {
  return new Promise((resolve) => {
    const d = $('confirm');
    $('confirm-text').textContent = text;
    const done = (yes) => {
      $('confirm-yes').onclick = null;
      $('confirm-no').onclick = null;
      d.close();
      resolve(yes);
    };
    $('confirm-yes').onclick = () => done(true);
    $('confirm-no').onclick = () => done(false);
    d.showModal();
  });
}

async function estop(engage, robotIds) {
  const who = robotIds ? robotIds.join(', ') : 'ALL robots';
  const ok = await confirmAction(engage ? `Engage the emergency stop for ${who}? They stop at once and stay stopped.`
                                        : `Release the emergency stop for ${who}? They may drive again.`);
  if (!ok) return;
  const body = {engage, reason: 'pace-console'};
  if (robotIds) body.robot_ids = robotIds; else body.all = true;
  const r = await api('POST', '/api/estop', body);
  if (!r.ok) {
    showMessage('Emergency stop not set: ' + errorText(r.json, r.status), 'error');
    return;
  }
  showMessage(`Emergency stop ${engage ? 'ENGAGED' : 'released'} for ${(r.json.robot_ids || []).join(', ')}`, 'info');
  for (const id of r.json.robot_ids || []) {
    const s = state.robots.get(id);
    if (s) s.emergency_stopped = engage;  // until the next fleet event confirms it
  }
  renderEstopState();
}

// ---------------------------------------------------------------------------------------------------------

document.addEventListener('DOMContentLoaded', () => {
  $('token-form').addEventListener('submit', (ev) => {
    ev.preventDefault();
    state.token = $('token').value.trim();
    if (!state.token) { showMessage('Enter the supervisor token first.', 'error'); return; }
    showMessage('', '');
    setLink('connecting', '');
    openStream();
  });
  $('note').addEventListener('input', scheduleParse);
  $('note-form').addEventListener('submit', sendNote);
  $('stop-robot').addEventListener('click', () => state.selected && estop(true, [state.selected]));
  $('release-robot').addEventListener('click', () => state.selected && estop(false, [state.selected]));
  $('stop-all').addEventListener('click', () => estop(true, null));
  $('release-all').addEventListener('click', () => estop(false, null));
  $('rate').addEventListener('change', () => { state.rateHz = Number($('rate').value); openStream(); });
  clearCanvas();
});
