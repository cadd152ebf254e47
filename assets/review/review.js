// The review page of `bengal-hp review`: plain script, no dependencies.
// The drawing follows src/figures/overlay.rs (draw_on): the face box (yellow),
// the 68 landmarks (cyan), the pose axis R = Rz(roll)·Ry(yaw)·Rx(pitch)
// projected orthographically (x red, y green, z blue) from the origin and with
// the length the server computes with overlay::axis_origin / axis_length, and
// the re-derived axis thin and dashed.
'use strict';

const TOKEN = document.documentElement.dataset.token;
const AXES = ['pitch', 'yaw', 'roll'];
const AXIS_COLORS = ['rgb(255,0,0)', 'rgb(0,200,0)', 'rgb(0,0,255)'];
const LANDMARK_COLOR = 'rgb(0,255,255)';
const BBOX_COLOR = 'rgb(255,215,0)';

const state = {
  queue: null, pos: 0, item: null, img: null,
  cur: { pitch: 0, yaw: 0, roll: 0 }, selected: 'yaw', showDerived: true,
  // The angles the head was shown with (the unsaved-edit mark compares with them), and
  // the axes whose typed value is refused (out of range, not a number).
  start: null, startNote: '', invalid: {},
  // Every action (keys, buttons) runs after the one before it: keys typed while a
  // head loads or a save is on its way are queued in order, never dropped.
  chain: Promise.resolve(),
  // The decisions saved from this page, last first out: what `u` undoes.
  undo: [],
  // The view: magnification (1 … 8) and the pan of the view's centre, canvas pixels.
  zoom: 1, pan: [0, 0],
};

function setZoom(z, pan) {
  state.zoom = Math.max(1, Math.min(8, z));
  const it = state.item;
  const lim = it ? [it.canvas[0] / 2, it.canvas[1] / 2] : [0, 0];
  const p = state.zoom === 1 ? [0, 0] : (pan || state.pan);
  state.pan = [Math.max(-lim[0], Math.min(lim[0], p[0])), Math.max(-lim[1], Math.min(lim[1], p[1]))];
  draw();
}

// The number fields show angles to this many decimals; a typed angle is saved exactly
// as typed, the slider moves in 0.1° steps, the keys by whole degrees.
const DECIMALS = 3;

function queued(action) {
  state.chain = state.chain.then(action).catch(e => message('error: ' + e, 'error'));
  return state.chain;
}

function api(path) {
  return path + (path.includes('?') ? '&' : '?') + 't=' + encodeURIComponent(TOKEN);
}

function rad(d) { return d * Math.PI / 180; }

// R = Rz(roll) · Ry(yaw) · Rx(pitch), as pose::EulerAngles::to_matrix.
function rotation(pose) {
  const [sp, cp] = [Math.sin(rad(pose.pitch)), Math.cos(rad(pose.pitch))];
  const [sy, cy] = [Math.sin(rad(pose.yaw)), Math.cos(rad(pose.yaw))];
  const [sr, cr] = [Math.sin(rad(pose.roll)), Math.cos(rad(pose.roll))];
  const rx = [[1, 0, 0], [0, cp, -sp], [0, sp, cp]];
  const ry = [[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]];
  const rz = [[cr, -sr, 0], [sr, cr, 0], [0, 0, 1]];
  const mul = (a, b) => a.map((row, i) => b[0].map((_, j) => row.reduce((s, _v, k) => s + a[i][k] * b[k][j], 0)));
  return mul(rz, mul(ry, rx));
}

// The image-plane ends of the x, y, z axes (overlay::axis_ends).
function axisEnds(pose, origin, length) {
  const r = rotation(pose);
  return [0, 1, 2].map(k => [origin[0] + length * r[0][k], origin[1] + length * r[1][k]]);
}

function px(v) { return Math.round(v); }

function draw() {
  const it = state.item;
  const canvas = document.getElementById('canvas');
  if (!it) return;
  const [w, h] = it.canvas;
  canvas.width = w;
  canvas.height = h;
  const ctx = canvas.getContext('2d');
  ctx.setTransform(1, 0, 0, 1, 0, 0);
  ctx.clearRect(0, 0, w, h);
  // Zoom and pan: the whole drawing magnified about the view's centre, moved by the pan.
  const z = state.zoom;
  if (z !== 1) {
    const [cx, cy] = [w / 2 + state.pan[0], h / 2 + state.pan[1]];
    ctx.setTransform(z, 0, 0, z, w / 2 - z * cx, h / 2 - z * cy);
  }
  if (state.img && state.img.complete) ctx.drawImage(state.img, 0, 0, w, h);
  const scale = Math.max(Math.max(w, h) / 400, 0.6);
  const thick = Math.max(2, Math.round(2 * scale));
  const thin = Math.max(1, Math.round(scale));
  const [dash, gap] = [6 * scale, Math.max(4 * scale, 1)];
  ctx.lineCap = 'butt';
  if (it.bbox) {
    const [x1, y1, x2, y2] = it.bbox.map(px);
    ctx.strokeStyle = BBOX_COLOR;
    ctx.lineWidth = thin;
    ctx.strokeRect(x1, y1, x2 - x1, y2 - y1);
  }
  const r = Math.max(1, Math.round(1.5 * scale));
  ctx.fillStyle = LANDMARK_COLOR;
  for (const p of it.landmarks) {
    if (!Number.isFinite(p[0]) || !Number.isFinite(p[1])) continue;
    ctx.beginPath();
    ctx.arc(px(p[0]), px(p[1]), r, 0, 2 * Math.PI);
    ctx.fill();
  }
  const o = [px(it.origin[0]), px(it.origin[1])];
  const line = (a, b, color, width, dashed) => {
    ctx.strokeStyle = color;
    ctx.lineWidth = width;
    ctx.setLineDash(dashed ? [dash, gap] : []);
    ctx.beginPath();
    ctx.moveTo(a[0], a[1]);
    ctx.lineTo(b[0], b[1]);
    ctx.stroke();
  };
  const cur = state.cur;
  if (AXES.every(a => Number.isFinite(cur[a]))) {
    axisEnds(cur, it.origin, it.length).forEach((e, k) => line(o, [px(e[0]), px(e[1])], AXIS_COLORS[k], thick, false));
  }
  if (state.showDerived && it.derived) {
    axisEnds(it.derived, it.origin, it.length).forEach((e, k) => line(o, [px(e[0]), px(e[1])], AXIS_COLORS[k], thin, true));
  }
  ctx.setLineDash([]);
}

function fmt(v) {
  if (v === null || v === undefined || !Number.isFinite(v)) return '–';
  return (Math.abs(v) < 0.05 ? 0 : v).toFixed(1);
}

function wrap180(d) { let x = ((d + 180) % 360 + 360) % 360 - 180; return x; }

function renderTable() {
  const it = state.item;
  const body = document.querySelector('#angles tbody');
  body.textContent = '';
  for (const a of AXES) {
    const tr = document.createElement('tr');
    const stored = it.stored ? it.stored[a] : null;
    const cells = [a, fmt(stored), fmt(it.derived ? it.derived[a] : null), fmt(state.cur[a]),
      stored === null ? '–' : fmt(wrap180(state.cur[a] - stored))];
    for (const c of cells) {
      const td = document.createElement('td');
      td.textContent = c;
      tr.appendChild(td);
    }
    body.appendChild(tr);
  }
  // The drawn pose in words, for a screen reader (the canvas's description).
  const words = p => p ? AXES.map(a => a + ' ' + fmt(p[a]) + '°').join(', ') : 'none';
  document.getElementById('pose-text').textContent = 'Pose drawn: ' + words(state.cur)
    + '. Stored: ' + words(it.stored) + '. Re-derived: ' + words(it.derived) + '.';
}

function buildControls() {
  const box = document.getElementById('controls');
  box.textContent = '';
  for (const a of AXES) {
    const row = document.createElement('div');
    row.className = 'axis-row';
    row.id = 'row-' + a;
    const label = document.createElement('label');
    label.textContent = a;
    label.htmlFor = 'slider-' + a;
    const slider = document.createElement('input');
    Object.assign(slider, { type: 'range', min: -180, max: 180, step: 0.1, id: 'slider-' + a });
    slider.setAttribute('aria-label', a + ' slider');
    const num = document.createElement('input');
    Object.assign(num, { type: 'number', min: -180, max: 180, step: 'any', id: 'num-' + a });
    num.setAttribute('aria-label', a + ' degrees');
    slider.addEventListener('input', () => { setInvalid(a, false); setAngle(a, parseFloat(slider.value)); });
    num.addEventListener('input', () => typed(a, num.value));
    for (const el of [slider, num]) el.addEventListener('focus', () => select(a, false));
    row.append(label, slider, num);
    box.appendChild(row);
  }
}

function clamp(v) { return Math.max(-180, Math.min(180, v)); }

// A value within a millionth of a degree of the stored one is the stored one (an
// angle moved away and back saves unchanged: "kept", no drift).
function snapToStored(a, v) {
  const it = state.item;
  const stored = it && it.stored ? it.stored[a] : null;
  return stored !== null && Math.abs(v - stored) < 1e-6 ? stored : v;
}

function setInvalid(a, why) {
  if (why) state.invalid[a] = why; else delete state.invalid[a];
  const num = document.getElementById('num-' + a);
  num.classList.toggle('invalid', !!why);
  num.setAttribute('aria-invalid', why ? 'true' : 'false');
}

// A value typed in a number field: kept exactly as typed, or refused visibly when
// out of range, never clamped. The stored value as shown (to DECIMALS) is the stored
// value itself, so that typing back what the field showed is "kept".
function typed(a, text) {
  const v = Number(text);
  if (text.trim() === '' || !Number.isFinite(v)) {
    setInvalid(a, a + ' ' + JSON.stringify(text) + ' is not a number');
  } else if (v < -180 || v > 180) {
    setInvalid(a, a + ' ' + v + ' is outside -180…180°');
  } else {
    setInvalid(a, false);
    // The stored value as the field shows it (to DECIMALS) is the stored value.
    const it = state.item;
    const stored = it && it.stored ? it.stored[a] : null;
    const back = stored !== null && Math.abs(v - stored) <= 0.5 / 10 ** DECIMALS;
    setAngle(a, back ? stored : v, true, true);
    return;
  }
  message('not set: ' + state.invalid[a], 'error');
  renderDirty();
}

// Sets an axis. `exact` keeps the value as it is (the stored or saved angles, a
// typed value, a nudge); a slider value is rounded to its 0.1° step.
function setAngle(a, v, fromNumber, exact) {
  v = exact ? v : snapToStored(a, clamp(Math.round(v * 10) / 10));
  state.cur[a] = v;
  document.getElementById('slider-' + a).value = Math.round(v * 10) / 10;
  if (!fromNumber) {
    document.getElementById('num-' + a).value = String(Math.round(v * 10 ** DECIMALS) / 10 ** DECIMALS);
    setInvalid(a, false);
  }
  renderTable();
  renderDirty();
  draw();
}

// Whether the head has edits not saved.
function dirty() {
  if (!state.item || !state.start) return false;
  return Object.keys(state.invalid).length > 0 || AXES.some(a => state.cur[a] !== state.start[a])
    || document.getElementById('note').value !== state.startNote;
}

function renderDirty() {
  const d = dirty();
  document.getElementById('unsaved').hidden = !d;
  document.title = (d ? '* ' : '') + 'bengal-hp review';
}

// Leaving a head with unsaved edits asks first (the page never saves by itself).
function mayLeave() {
  return !dirty() || window.confirm('This head has edits that are not saved. Leave it without saving?');
}

function select(a, focus) {
  state.selected = a;
  for (const x of AXES) document.getElementById('row-' + x).classList.toggle('selected', x === a);
  if (focus) document.getElementById('slider-' + a).focus();
}

function message(text, kind) {
  const m = document.getElementById('message');
  m.textContent = text;
  m.className = kind || '';
}

function renderHeader() {
  const q = state.queue;
  document.getElementById('position').textContent = 'head ' + (state.pos + 1) + ' of ' + q.total;
  document.getElementById('done').textContent = q.done + ' done';
  const bar = document.getElementById('progress');
  bar.max = Math.max(1, q.total);
  bar.value = q.done;
  bar.title = q.done + ' of ' + q.total + ' decided';
  document.getElementById('annotator').textContent = 'annotator: ' + q.annotator;
}

function renderDecision() {
  const it = state.item;
  const el = document.getElementById('decision');
  const d = it.decision;
  el.textContent = d ? ('decided: ' + d.status + ' (' + d.annotator + ', ' + d.utc + ')') : 'not decided yet';
  if (it.derived_error) el.textContent += ' · re-derivation failed: ' + it.derived_error;
}

async function show(i, leaving) {
  const q = state.queue;
  if (i < 0 || i >= q.total) { message(i < 0 ? 'this is the first head' : 'this is the last head'); return; }
  if (leaving && !mayLeave()) { message('stayed: the edits are not saved'); return; }
  document.body.dataset.ready = '0';
  const r = await fetch(api('/api/item?i=' + i));
  const it = await r.json();
  if (!r.ok) { message(it.error || ('error ' + r.status), 'error'); return; }
  state.pos = i;
  state.item = it;
  const start = (it.decision && it.decision.pitch !== null && it.decision.yaw !== null && it.decision.roll !== null)
    ? it.decision : (it.stored || it.derived || { pitch: 0, yaw: 0, roll: 0 });
  for (const a of AXES) state.cur[a] = start[a];
  state.start = Object.assign({}, state.cur);
  state.invalid = {};
  document.getElementById('name').textContent = it.split + ' / ' + it.image + ' (' + it.width + ' × ' + it.height + ')';
  document.getElementById('note').value = it.decision ? it.decision.note : '';
  state.startNote = document.getElementById('note').value;
  for (const a of AXES) setAngle(a, state.cur[a], false, true);
  renderHeader();
  renderDecision();
  const img = new Image();
  await new Promise(resolve => { img.onload = resolve; img.onerror = resolve; img.src = it.image_url; });
  if (state.item !== it) return;
  state.img = img;
  draw();
  document.body.dataset.pos = String(i);
  document.body.dataset.ready = '1';
}

function reset() {
  const it = state.item;
  if (!it || !it.stored) return;
  for (const a of AXES) setAngle(a, it.stored[a], false, true);
  message('reset to the stored angles');
}

// Posts one decision about the head at `pos` (`body` without its position); returns
// the server's answer, or null after saying why it was refused. A conflict (another tab
// decided the head since this page showed it) shows both decisions and saves nothing;
// the page then knows the other decision, so saving again overwrites it knowingly.
async function post(it, pos, body) {
  const full = Object.assign({ i: pos, split: it.split, image: it.image, version: it.version }, body);
  const r = await fetch(api('/api/save'), { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify(full) });
  const res = await r.json();
  if (r.status === 409 && res.conflict) {
    const d = res.theirs;
    const theirs = d ? d.status + (d.yaw === null ? '' : ' (yaw ' + fmt(d.yaw) + ', pitch ' + fmt(d.pitch) + ', roll ' + fmt(d.roll) + ')') : 'not decided';
    const y = res.yours;
    const yours = y.action + (y.yaw === null || y.yaw === undefined ? '' : ' (yaw ' + fmt(y.yaw) + ', pitch ' + fmt(y.pitch) + ', roll ' + fmt(y.roll) + ')');
    it.version = res.version;
    it.decision = d;
    renderDecision();
    message('NOT saved: another tab decided this head: ' + theirs + '; yours: ' + yours + '. Save again to replace it.', 'error');
    return null;
  }
  if (!r.ok || !res.ok) { message('NOT saved: ' + (res.error || r.status), 'error'); return null; }
  it.version = res.version;
  state.queue.items[pos].status = res.row ? res.row.status : null;
  state.queue.done = res.done;
  return res;
}

async function save(action) {
  if (!state.item) return;
  const bad = Object.values(state.invalid);
  if (action === 'save' && bad.length) { message('NOT saved: ' + bad.join('; '), 'error'); return; }
  if (action === 'exclude' && !window.confirm('Exclude this head from the corrected release?')) {
    message('not excluded');
    return;
  }
  const it = state.item;
  const pos = state.pos;
  const before = it.decision || null;
  try {
    const res = await post(it, pos, { action,
      pitch: state.cur.pitch, yaw: state.cur.yaw, roll: state.cur.roll,
      note: document.getElementById('note').value });
    if (!res) return;
    state.undo.push({ pos, image: it.image, before });
    it.decision = res.row;
    state.start = Object.assign({}, state.cur);
    state.startNote = document.getElementById('note').value;
    renderDirty();
    const last = pos + 1 >= state.queue.total;
    if (!last) await show(pos + 1);
    else { renderHeader(); renderDecision(); }
    message('saved: ' + res.row.status + ' (' + it.image + ')' + (last ? ': that was the last head' : ''), 'ok');
  } catch (e) {
    message('NOT saved: ' + e, 'error');
  }
}

// Undoes the last decision saved from this page (an exclude included): the head gets
// its decision from before back, or is "not decided" again.
async function undo() {
  const u = state.undo.pop();
  if (!u) { message('nothing to undo'); return; }
  if (state.pos !== u.pos) await show(u.pos, true);
  if (state.pos !== u.pos) { state.undo.push(u); return; }
  const it = state.item;
  const b = u.before;
  const body = !b ? { action: 'clear' }
    : b.status === 'excluded' ? { action: 'exclude', note: b.note }
    : { action: 'save', pitch: b.pitch, yaw: b.yaw, roll: b.roll, note: b.note };
  const res = await post(it, u.pos, body);
  if (!res) { state.undo.push(u); return; }
  await show(u.pos);
  renderHeader();
  message('undone: ' + u.image + ' is ' + (res.row ? res.row.status : 'not decided') + ' again', 'ok');
}

// ±d degrees from the current value, exactly (never snapped to a grid, so that
// moving away and back returns the stored value itself).
function nudge(d) {
  const a = state.selected;
  setInvalid(a, false);
  setAngle(a, snapToStored(a, clamp(state.cur[a] + d)), false, true);
}

// Goes to a head by its number in the queue (1-based) or its file name.
function jump() {
  const q = state.queue;
  const answer = window.prompt('Go to head (1–' + q.total + ', or a file name):', '');
  if (answer === null || answer.trim() === '') return undefined;
  const t = answer.trim();
  let i = /^[0-9]+$/.test(t) ? Number(t) - 1 : q.items.findIndex(x => x.image === t || x.image.replace(/\.[^.]*$/, '') === t);
  if (!(i >= 0 && i < q.total)) { message('no head ' + JSON.stringify(t) + ' in this queue', 'error'); return undefined; }
  return show(i, true);
}

// The first head not decided, by the server's statuses now (another tab may have
// decided some since this page loaded the queue).
async function firstUndecided() {
  const r = await fetch(api('/api/queue'));
  if (r.ok) { state.queue = await r.json(); renderHeader(); }
  const i = state.queue.items.findIndex(x => !x.status);
  return show(i < 0 ? 0 : i, true);
}

function onKey(e) {
  const t = e.target;
  const inText = t && t.id === 'note';
  const inNumber = t && t.type === 'number';
  if (e.ctrlKey || e.metaKey || e.altKey) return;
  if (inText) {
    if (e.key === 'Escape') { t.blur(); e.preventDefault(); }
    else if (e.key === 'Enter') { e.preventDefault(); t.blur(); save('save'); }
    return;
  }
  if (inNumber && e.key !== 'ArrowUp' && e.key !== 'ArrowDown' && e.key !== 'PageUp' && e.key !== 'PageDown' && e.key !== 'Escape' && e.key !== 'Enter') return;
  let handled = true;
  switch (e.key) {
    case 'ArrowRight': case 'j': queued(() => show(state.pos + 1, true)); break;
    case 'ArrowLeft': case 'k': queued(() => show(state.pos - 1, true)); break;
    case 's': case 'Enter':
      if (t && t.tagName === 'BUTTON' && e.key === 'Enter') { handled = false; break; }
      if (inNumber) t.blur();
      queued(() => save('save')); break;
    case 'x': queued(() => save('exclude')); break;
    case 'r': queued(reset); break;
    case '1': select('pitch', true); break;
    case '2': select('yaw', true); break;
    case '3': select('roll', true); break;
    case 'ArrowUp': { const d = e.shiftKey ? 5 : 1; queued(() => nudge(d)); break; }
    case 'ArrowDown': { const d = e.shiftKey ? -5 : -1; queued(() => nudge(d)); break; }
    case 'PageUp': queued(() => nudge(5)); break;
    case 'PageDown': queued(() => nudge(-5)); break;
    case 'd': state.showDerived = !state.showDerived; draw(); message(state.showDerived ? 're-derived axis shown (dashed)' : 're-derived axis hidden'); break;
    case 'n': document.getElementById('note').focus(); break;
    case 'g': queued(firstUndecided); break;
    case 'G': queued(jump); break;
    case 'u': queued(undo); break;
    case '+': case '=': setZoom(state.zoom * 2); break;
    case '-': setZoom(state.zoom / 2); break;
    case '0': setZoom(1); break;
    case 'Escape': if (t && t.blur) t.blur(); break;
    default: handled = false;
  }
  if (handled) e.preventDefault();
}

async function start() {
  buildControls();
  select(state.selected, false);
  document.addEventListener('keydown', onKey, true);
  document.getElementById('prev').addEventListener('click', () => queued(() => show(state.pos - 1, true)));
  document.getElementById('next').addEventListener('click', () => queued(() => show(state.pos + 1, true)));
  document.getElementById('save').addEventListener('click', () => queued(() => save('save')));
  document.getElementById('exclude').addEventListener('click', () => queued(() => save('exclude')));
  document.getElementById('reset').addEventListener('click', () => queued(reset));
  document.getElementById('note').addEventListener('input', renderDirty);
  // Zoom with the wheel, pan by dragging the magnified head.
  const canvas = document.getElementById('canvas');
  canvas.addEventListener('wheel', e => { e.preventDefault(); setZoom(state.zoom * (e.deltaY < 0 ? 1.25 : 0.8)); }, { passive: false });
  let drag = null;
  canvas.addEventListener('mousedown', e => { if (state.zoom > 1) drag = [e.clientX, e.clientY, state.pan[0], state.pan[1]]; });
  window.addEventListener('mouseup', () => { drag = null; });
  window.addEventListener('mousemove', e => {
    if (!drag) return;
    const k = canvas.width / canvas.getBoundingClientRect().width / state.zoom;
    setZoom(state.zoom, [drag[2] - (e.clientX - drag[0]) * k, drag[3] - (e.clientY - drag[1]) * k]);
  });
  // A reload or a closed tab with unsaved edits asks (the browser's own question).
  window.addEventListener('beforeunload', e => { if (dirty()) { e.preventDefault(); e.returnValue = ''; } });
  const r = await fetch(api('/api/queue'));
  if (!r.ok) { message('cannot load the queue: ' + r.status, 'error'); return; }
  state.queue = await r.json();
  await show(state.queue.resume);
}

// For the browser tests: the state and the axis formula.
window.bengalReview = { state, axisEnds, rotation, show, dirty };
start();
