// The page of `saltus explore`. Every number shown comes from the server as the text the CLI's
// --json writes (the `shown` objects); the page formats none itself.
import { Plot, extent } from '/plot.js';

const $ = (id) => document.getElementById(id);

// Timings of slider changes, read by the browser tests: {what, ms}.
window.saltusTimings = [];

function setStatus(text) {
  $('status').textContent = text;
}

// ---- errors beside fields -------------------------------------------------------------------

function clearErrors(scope) {
  for (const e of document.querySelectorAll(`${scope} .error`)) e.textContent = '';
}

// Shows the server's one-line error beside its field (or in `fallback`), marks the field.
function showError(err, fallback) {
  const field = err.field;
  const target = field && $('err-' + field) ? $('err-' + field) : $(fallback);
  target.textContent = err.error;
  if (field && $(field)) $(field).classList.add('bad');
}

function clearBad(ids) {
  for (const id of ids) if ($(id)) $(id).classList.remove('bad');
}

async function postJSON(path, body) {
  const r = await fetch(path, {
    method: 'POST',
    headers: { 'Content-Type': 'application/json' },
    body: JSON.stringify(body),
  });
  const v = await r.json();
  return { ok: r.ok, v };
}

// ---- downloads ------------------------------------------------------------------------------

const lastJob = {};

function currentBody(view) {
  if (['timeseries', 'phase', 'section'].includes(view)) return modelValues();
  if (['scenario', 'assess', 'forces'].includes(view)) return scenarioValues();
  return {};
}

async function download(view, format) {
  const body = { ...currentBody(view), view, format };
  const job = { sweep: 'sweep', branches: 'sweep', map: 'map', assess: 'assess', 'rate-sweep': 'rate' }[view];
  if (job) body.job = lastJob[job];
  const r = await fetch('/api/download', {
    method: 'POST',
    headers: { 'Content-Type': 'application/json' },
    body: JSON.stringify(body),
  });
  if (!r.ok) {
    const v = await r.json();
    setStatus(v.error);
    return;
  }
  const blob = await r.blob();
  const name = (r.headers.get('Content-Disposition') || '').match(/filename="([^"]+)"/);
  const a = document.createElement('a');
  a.href = URL.createObjectURL(blob);
  a.download = name ? name[1] : `${view}.${format}`;
  document.body.appendChild(a);
  a.click();
  setTimeout(() => {
    URL.revokeObjectURL(a.href);
    a.remove();
  }, 1000);
  setStatus(`downloaded ${a.download} (also written to ${r.headers.get('X-Saltus-File')})`);
}

for (const span of document.querySelectorAll('.dl')) {
  for (const f of span.dataset.formats.split(' ')) {
    const b = document.createElement('button');
    b.className = 'small';
    b.textContent = f.toUpperCase();
    b.dataset.download = `${span.dataset.view}.${f}`;
    b.addEventListener('click', () => download(span.dataset.view, f));
    span.appendChild(b);
  }
}

// ---- tabs -----------------------------------------------------------------------------------

const plots = {};
let currentView = 'attractor';

function showView(name) {
  currentView = name;
  for (const b of document.querySelectorAll('#tabs button')) b.classList.toggle('on', b.dataset.view === name);
  for (const s of document.querySelectorAll('.view')) s.hidden = s.id !== 'view-' + name;
  for (const p of Object.values(plots)) p.draw();
}

for (const b of document.querySelectorAll('#tabs button')) b.addEventListener('click', () => showView(b.dataset.view));

plots.timeseries = new Plot($('c-timeseries'), { xlabel: 'tau / T (forcing cycles)', ylabel: 'z, f, u0' });
plots.phase = new Plot($('c-phase'), { xlabel: 'z', ylabel: "z'" });
plots.section = new Plot($('c-section'), { xlabel: 'z', ylabel: "z'" });
plots.bifurcation = new Plot($('c-bifurcation'), { xlabel: 'eta', ylabel: 'z at tau = nT' });
plots.map = new Plot($('c-map'), { xlabel: 'Omega', ylabel: 'eta' });
plots.accel = new Plot($('c-accel'), { xlabel: 't, s', ylabel: 'm/s^2' });
plots.force = new Plot($('c-force'), { xlabel: 't, s', ylabel: 'N per person' });
plots.rate = new Plot($('c-rate'), { xlabel: 'jumping rate, Hz', ylabel: 'max 1-s RMS (Wb), m/s^2' });
window.addEventListener('resize', () => {
  for (const p of Object.values(plots)) p.draw();
});

// ---- the paper's model: sliders and fields --------------------------------------------------

const PARAMS = ['eta', 'omega', 'gamma'];

function modelValues() {
  return { gamma: $('gamma').value, omega: $('omega').value, eta: $('eta').value };
}

// One request in flight; the latest values wait for it (a dragged slider sends what it shows
// when the previous answer is drawn).
let simBusy = false;
let simPending = null;
let selectedEta = null;

function requestSimulate(started) {
  const values = modelValues();
  if (simBusy) {
    simPending = { started, values };
    return;
  }
  runSimulate(values, started);
}

async function runSimulate(values, started) {
  simBusy = true;
  clearErrors('#controls');
  clearBad(PARAMS);
  try {
    const { ok, v } = await postJSON('/api/simulate', values);
    if (!ok) {
      showError(v, 'err-model');
      document.body.dataset.simError = v.error;
    } else {
      drawSimulation(v);
      const ms = performance.now() - started;
      window.saltusTimings.push({ what: 'simulate', ms, values });
      document.body.dataset.simDrawn = JSON.stringify(values);
      delete document.body.dataset.simError;
      $('n-lambda1').textContent = '…';
      lyapunov(values);
    }
  } catch (e) {
    $('err-model').textContent = 'the server did not answer: ' + e;
  }
  simBusy = false;
  if (simPending) {
    const p = simPending;
    simPending = null;
    runSimulate(modelValues(), p.started);
  }
}

// lambda1 (10 000 periods, about 20 ms) after the figures; an answer for values no longer shown
// is dropped.
async function lyapunov(values) {
  const { ok, v } = await postJSON('/api/lyapunov', values);
  if (JSON.stringify(values) !== document.body.dataset.simDrawn) return;
  $('n-lambda1').textContent = ok ? v.shown.lambda1 : v.error;
  document.body.dataset.lyapDrawn = JSON.stringify(values);
}

function drawSimulation(v) {
  for (const [k, text] of Object.entries(v.shown)) {
    if ($('n-' + k)) $('n-' + k).textContent = text;
  }
  $('n-regime').title = v.regime_description;
  const s = v.timeseries;
  plots.timeseries.set(extent([s.cycles], 0), extent([s.z, s.f, s.u0]), [
    { type: 'hline', y: 0, color: '#bbb' },
    { type: 'line', x: s.cycles, y: s.u0, color: '#999' },
    { type: 'line', x: s.cycles, y: s.f, color: '#c0392b' },
    { type: 'line', x: s.cycles, y: s.z, color: '#1f5fa8', width: 1.6 },
  ]);
  const ph = v.phase;
  plots.phase.set(extent([ph.z]), extent([ph.zdot]), [
    { type: 'line', x: ph.z, y: ph.zdot, color: '#1f5fa8' },
    { type: 'points', x: v.summary.poincare.map((p) => p[0]), y: v.summary.poincare.map((p) => p[1]), color: '#c0392b', size: 5 },
  ]);
  const sx = v.section.map((p) => p[0]);
  const sy = v.section.map((p) => p[1]);
  $('section-n').textContent = String(v.section_periods);
  plots.section.set(extent([sx]), extent([sy]), [{ type: 'points', x: sx, y: sy, color: '#1f5fa8', size: 2 }]);
  if (sweepData) drawSweep();
  if (mapData) drawMap();
}

for (const p of PARAMS) {
  const slider = $(p + '-slider');
  const field = $(p);
  slider.addEventListener('input', () => {
    const t0 = performance.now();
    field.value = slider.value;
    requestSimulate(t0);
  });
  field.addEventListener('change', () => {
    const t0 = performance.now();
    const x = Number(field.value);
    if (Number.isFinite(x)) slider.value = field.value;
    requestSimulate(t0);
  });
}

// Sets eta (a click on the diagram or the map) and recomputes.
function selectEta(eta, omega) {
  const t0 = performance.now();
  $('eta').value = eta;
  $('eta-slider').value = eta;
  if (omega !== undefined) {
    $('omega').value = omega;
    $('omega-slider').value = omega;
  }
  selectedEta = Number(eta);
  document.body.dataset.selectedEta = eta;
  requestSimulate(t0);
}

// A clicked value, shortened to the digits the plot can resolve (so that the field shows a
// number a person would type, and the CLI can be given the same text).
function roundTo(x, span, pixels) {
  const digits = Math.max(0, Math.ceil(-Math.log10(span / pixels)) + 1);
  return String(Number(x.toFixed(digits)));
}

// ---- streamed jobs --------------------------------------------------------------------------

// Reads an NDJSON stream, calling `onLine` with each object.
async function readLines(response, onLine) {
  const reader = response.body.getReader();
  const dec = new TextDecoder();
  let buf = '';
  for (;;) {
    const { value, done } = await reader.read();
    if (done) break;
    buf += dec.decode(value, { stream: true });
    let i;
    while ((i = buf.indexOf('\n')) >= 0) {
      const line = buf.slice(0, i);
      buf = buf.slice(i + 1);
      if (line.trim()) onLine(JSON.parse(line));
    }
  }
}

// Starts a job: its controls, progress bar and cancel button; `onLine` gets every line.
function jobRunner(name, path, body, errScope, fallback, onLine) {
  const run = $(name + '-run');
  const cancel = $(name + '-cancel');
  const bar = $(name + '-progress');
  return async () => {
    clearErrors(errScope);
    for (const i of document.querySelectorAll(`${errScope} input`)) i.classList.remove('bad');
    run.disabled = true;
    bar.value = 0;
    const t0 = performance.now();
    let job = null;
    let outcome = 'error';
    try {
      const r = await fetch(path, {
        method: 'POST',
        headers: { 'Content-Type': 'application/json' },
        body: JSON.stringify(body()),
      });
      if (!r.ok) {
        showError(await r.json(), fallback);
        run.disabled = false;
        document.body.dataset[name + 'State'] = 'error';
        return;
      }
      cancel.disabled = false;
      document.body.dataset[name + 'State'] = 'running';
      await readLines(r, (m) => {
        if (m.job !== undefined && job === null) {
          job = m.job;
          cancel.onclick = () => postJSON('/api/cancel', { job });
          bar.max = m.total || 1;
        }
        if (m.progress !== undefined) bar.value = m.progress;
        if (m.error !== undefined) {
          showError(m, fallback);
          outcome = 'error';
        }
        if (m.cancelled) outcome = 'cancelled';
        if (m.done !== undefined) {
          outcome = 'done';
          lastJob[name] = job;
          bar.value = bar.max;
        }
        onLine(m, performance.now() - t0);
      });
    } catch (e) {
      $(fallback).textContent = 'the stream broke: ' + e;
    }
    run.disabled = false;
    cancel.disabled = true;
    document.body.dataset[name + 'State'] = outcome;
    setStatus(`${name}: ${outcome} in ${((performance.now() - t0) / 1000).toFixed(2)} s`);
  };
}

// ---- the bifurcation diagram ----------------------------------------------------------------

let sweepData = null;

function drawSweep() {
  const d = sweepData;
  if (!d) return;
  const xs = [];
  const ys = [];
  for (const p of d.points) for (const z of p.z) {
    xs.push(p.value);
    ys.push(z);
  }
  const layers = [{ type: 'points', x: xs, y: ys, color: '#777', size: 1.6 }];
  const colours = ['#1f5fa8', '#c0392b', '#27ae60', '#8e44ad', '#d35400'];
  for (const b of d.branches) {
    const col = colours[Math.round(Math.log2(b.period)) % colours.length];
    // Split the branch into stable and unstable runs.
    let i = 0;
    while (i < b.value.length) {
      const st = b.stable[i];
      let j = i;
      while (j + 1 < b.value.length && b.stable[j + 1] === st) j++;
      const x = b.value.slice(i, Math.min(j + 2, b.value.length));
      const y = b.z.slice(i, Math.min(j + 2, b.value.length));
      layers.push({ type: 'line', x, y, color: col, width: st ? 2 : 1.2, dash: st ? [] : [5, 4] });
      i = j + 1;
    }
  }
  for (const b of d.bifurcations) {
    layers.push({ type: 'marker', x: b.value, y: b.z, color: '#000', size: 4 });
  }
  if (selectedEta !== null) layers.push({ type: 'vline', x: selectedEta, color: '#e67e22', width: 2 });
  const x0 = Number(d.from);
  const x1 = Number(d.to);
  const zs = ys.concat(...d.branches.map((b) => b.z));
  plots.bifurcation.set([x0, x1], extent([zs]), layers);
}

const runSweep = jobRunner(
  'sweep',
  '/api/sweep',
  () => ({ gamma: $('gamma').value, omega: $('omega').value, eta_from: $('eta_from').value, eta_to: $('eta_to').value, steps: $('steps').value }),
  '#view-bifurcation',
  'err-eta_from',
  (m) => {
    if (m.done) {
      sweepData = { ...m.done, from: $('eta_from').value, to: $('eta_to').value };
      const tb = document.querySelector('#bifurcations tbody');
      tb.innerHTML = '';
      for (const b of m.done.bifurcations) {
        const tr = document.createElement('tr');
        for (const t of [b.kind, b.shown, String(b.period)]) {
          const td = document.createElement('td');
          td.textContent = t;
          tr.appendChild(td);
        }
        tb.appendChild(tr);
      }
      if (m.done.continuation_error) setStatus('continuation: ' + m.done.continuation_error);
      drawSweep();
    }
  },
);
$('sweep-run').addEventListener('click', runSweep);

$('c-bifurcation').addEventListener('click', (e) => {
  if (!sweepData) return;
  const r = e.target.getBoundingClientRect();
  const p = plots.bifurcation.toData(e.clientX - r.left, e.clientY - r.top);
  if (!p) return;
  const span = plots.bifurcation.xrange[1] - plots.bifurcation.xrange[0];
  selectEta(roundTo(p[0], span, plots.bifurcation.area().w));
});

// ---- the regime map -------------------------------------------------------------------------

let mapData = null;
let selectedPoint = null;

function regimeColour(code) {
  if (code === undefined || code === null) return null;
  if (code === 0) return '#d6eaf8'; // bobbing
  if (code === 100) return '#c0392b'; // chaotic
  if (code === 101) return '#f5b041'; // long-period
  if (code === 102) return '#7f8c8d'; // airborne
  const palette = ['#27ae60', '#2e86c1', '#8e44ad', '#16a085', '#d35400', '#f1c40f', '#6c3483', '#1abc9c'];
  return palette[(code - 1) % palette.length];
}

function drawMap() {
  const d = mapData;
  if (!d) return;
  const layers = [
    { type: 'grid', x: d.x, y: d.y, colour: (ix, iy) => (d.codes[iy] ? regimeColour(d.codes[iy][ix]) : null) },
    { type: 'line', x: d.grazing.omega, y: d.grazing.eta.map((g) => (g === null ? NaN : g)), color: '#000', width: 2 },
  ];
  if (selectedPoint) layers.push({ type: 'marker', x: selectedPoint[0], y: selectedPoint[1], color: '#e67e22', size: 5 });
  plots.map.set(extent([d.x], 0.01), extent([d.y], 0.01), layers);
  $('map-legend').innerHTML = '';
  for (const [label, code] of [...d.seen.entries()].sort((a, b) => a[1] - b[1])) {
    const s = document.createElement('span');
    s.className = 'swatch';
    s.style.background = regimeColour(code);
    $('map-legend').appendChild(s);
    $('map-legend').appendChild(document.createTextNode(label + ' '));
  }
}

// A streamed map is drawn at most once per frame: drawing it for every message of rows drew the
// whole map again each time (and the legend's search was quadratic), which froze the page on a
// map of a few thousand rows.
let mapDrawQueued = false;
function queueDrawMap() {
  if (mapDrawQueued) return;
  mapDrawQueued = true;
  requestAnimationFrame(() => {
    mapDrawQueued = false;
    drawMap();
  });
}

const runMap = jobRunner(
  'map',
  '/api/map',
  () => ({
    gamma: $('gamma').value,
    omega_from: $('omega_from').value,
    omega_to: $('omega_to').value,
    nx: $('nx').value,
    map_eta_from: $('map_eta_from').value,
    map_eta_to: $('map_eta_to').value,
    ny: $('ny').value,
  }),
  '#view-map',
  'err-omega_from',
  (m, ms) => {
    if (m.frame) {
      mapData = { ...m.frame, codes: [], labels: [], rowsIn: 0, seen: new Map() };
      document.body.dataset.mapRows = '0';
      queueDrawMap();
    }
    if (m.rows && mapData) {
      for (const row of m.rows) {
        mapData.codes[row.iy] = row.code;
        mapData.labels[row.iy] = row.label;
        row.label.forEach((l, i) => mapData.seen.set(l, row.code[i]));
        mapData.rowsIn += 1;
      }
      if (mapData.firstRowsMs === undefined) {
        mapData.firstRowsMs = ms;
        window.saltusTimings.push({ what: 'map-first-rows', ms });
      }
      document.body.dataset.mapRows = String(mapData.rowsIn);
      queueDrawMap();
    }
  },
);
$('map-run').addEventListener('click', runMap);

$('c-map').addEventListener('click', (e) => {
  if (!mapData) return;
  const r = e.target.getBoundingClientRect();
  const p = plots.map.toData(e.clientX - r.left, e.clientY - r.top);
  if (!p) return;
  const a = plots.map.area();
  const om = roundTo(p[0], plots.map.xrange[1] - plots.map.xrange[0], a.w);
  const eta = roundTo(p[1], plots.map.yrange[1] - plots.map.yrange[0], a.h);
  selectedPoint = [Number(om), Number(eta)];
  selectEta(eta, om);
});

// ---- a scenario -----------------------------------------------------------------------------

let scenario = null;

function scenarioValues() {
  const people = [];
  if (scenario) scenario.groups.forEach((_, k) => people.push($('people_' + (k + 1)).value));
  const values = {
    rate_hz: $('rate_hz').value,
    structure_hz: $('structure_hz').value,
    structure_damping: $('structure_damping').value,
    people,
  };
  if (scenario && scenario.mode_controls) {
    scenario.modes.forEach((_, j) => {
      for (const f of ['mode_hz_', 'mode_damping_']) values[f + (j + 1)] = $(f + (j + 1)).value;
    });
  }
  return values;
}

// Several modes the file lists: each mode's frequency (with a slider) and damping ratio.
function setupModes(sc) {
  const box = $('sc-modes');
  box.textContent = '';
  sc.modes.forEach((m, j) => {
    const n = j + 1;
    const add = (id, label, value, size) => {
      const l = document.createElement('label');
      l.textContent = label;
      const i = document.createElement('input');
      i.type = 'text';
      i.id = id;
      i.size = size;
      i.value = value;
      i.dataset.field = id;
      l.appendChild(i);
      const e = document.createElement('span');
      e.className = 'error';
      e.id = 'err-' + id;
      box.append(l, e);
      i.addEventListener('change', () => {
        if ($(id + '-slider')) $(id + '-slider').value = i.value;
        requestAssess(performance.now());
      });
      return l;
    };
    add('mode_hz_' + n, `mode ${n}, Hz `, m.natural_hz, 6);
    const s = document.createElement('input');
    s.type = 'range';
    s.id = 'mode_hz_' + n + '-slider';
    s.min = String(Math.max(0.1, 0.5 * Number(m.natural_hz)));
    s.max = String(1.5 * Number(m.natural_hz));
    s.step = '0.01';
    s.value = m.natural_hz;
    s.setAttribute('aria-label', `mode ${n} frequency slider`);
    s.addEventListener('input', () => {
      const t0 = performance.now();
      $('mode_hz_' + n).value = s.value;
      requestAssess(t0);
    });
    box.appendChild(s);
    add('mode_damping_' + n, 'damping ', m.damping_ratio, 6);
  });
}

let scBusy = false;
let scPending = null;

function requestAssess(started) {
  if (scBusy) {
    scPending = started;
    return;
  }
  runAssess(started);
}

async function runAssess(started) {
  scBusy = true;
  const values = scenarioValues();
  clearErrors('#sc-controls');
  $('err-scenario').textContent = '';
  for (const i of document.querySelectorAll('#sc-controls input')) i.classList.remove('bad');
  try {
    const { ok, v } = await postJSON('/api/assess', values);
    if (!ok) {
      showError(v, 'err-scenario');
      document.body.dataset.assessError = v.error;
    } else {
      lastJob.assess = v.job;
      drawAssessment(v);
      window.saltusTimings.push({ what: 'assess', ms: performance.now() - started, values });
      document.body.dataset.assessDrawn = JSON.stringify(values);
      delete document.body.dataset.assessError;
    }
  } catch (e) {
    $('err-scenario').textContent = 'the server did not answer: ' + e;
  }
  scBusy = false;
  if (scPending !== null) {
    const t = scPending;
    scPending = null;
    runAssess(t);
  }
}

function cell(tr, text, cls) {
  const td = document.createElement('td');
  td.textContent = text;
  if (cls) td.className = cls;
  tr.appendChild(td);
}

// Each response point's colours: its running RMS (dark) and its acceleration's envelope (light).
const POINT_DARK = ['#1f5fa8', '#27ae60', '#8e44ad', '#d35400', '#7f6000', '#c2185b'];
const POINT_LIGHT = ['#aaa', '#a9dfbf', '#d7bde2', '#f5cba7', '#e0d39a', '#f4b6c9'];

function drawAssessment(v) {
  const layers = [];
  const all = [];
  const legend = $('accel-legend');
  legend.innerHTML = '';
  // The envelopes first, so that every point's RMS is drawn over them.
  v.points.forEach((p, i) => {
    layers.push({ type: 'range', x: p.acceleration.t, lo: p.acceleration.lo, hi: p.acceleration.hi, color: POINT_LIGHT[i % POINT_LIGHT.length] });
    all.push(p.acceleration.lo, p.acceleration.hi);
  });
  v.points.forEach((p, i) => {
    layers.push({ type: 'range', x: p.rms_wb.t, lo: p.rms_wb.lo, hi: p.rms_wb.hi, color: POINT_DARK[i % POINT_DARK.length], width: 2 });
    const s = document.createElement('span');
    s.className = 'swatch';
    s.style.background = POINT_DARK[i % POINT_DARK.length];
    legend.appendChild(s);
    legend.appendChild(document.createTextNode(p.name + ' '));
  });
  if (v.rms_limit !== null) {
    layers.push({ type: 'hline', y: v.rms_limit, color: '#c0392b', width: 1.5, dash: [6, 4] });
    all.push([v.rms_limit]);
  }
  const t = v.points[0].acceleration.t;
  plots.accel.set(extent([t], 0), extent(all), layers);
  const fl = [];
  const fall = [];
  const colours = ['#1f5fa8', '#27ae60', '#8e44ad', '#d35400'];
  const forceLegend = $('force-legend');
  forceLegend.innerHTML = '';
  v.forces.forEach((g, k) => {
    fl.push({ type: 'line', x: g.t_s, y: g.force_n, color: colours[k % colours.length], width: 1.5 });
    fall.push(g.force_n);
    const s = document.createElement('span');
    s.className = 'swatch';
    s.style.background = colours[k % colours.length];
    forceLegend.appendChild(s);
    forceLegend.appendChild(document.createTextNode(g.name + ' '));
  });
  plots.force.set(extent([v.forces[0].t_s], 0), extent(fall), fl);
  const checks = document.querySelector('#sc-checks tbody');
  checks.innerHTML = '';
  for (const c of v.shown.checks) {
    const tr = document.createElement('tr');
    tr.dataset.key = c.key;
    if (c.point !== null) tr.dataset.point = c.point;
    cell(tr, c.point === null ? c.key : `${c.key} at ${c.point}`);
    cell(tr, c.value);
    cell(tr, `${c.bound} ${c.limit} ${c.unit}`);
    cell(tr, c.pass ? 'pass' : 'FAIL', c.pass ? 'pass' : 'fail');
    checks.appendChild(tr);
  }
  const groups = document.querySelector('#sc-groups tbody');
  groups.innerHTML = '';
  v.shown.groups.forEach((g, k) => {
    const tr = document.createElement('tr');
    const sw = document.createElement('td');
    const swatch = document.createElement('span');
    swatch.className = 'swatch';
    swatch.style.background = colours[k % colours.length];
    sw.appendChild(swatch);
    sw.appendChild(document.createTextNode(g.name));
    tr.appendChild(sw);
    for (const x of [String(g.people), g.contact_ratio, g.jump_height_mm, g.f_min_n, g.dlf1, g.admissible ? 'yes' : 'NO']) cell(tr, x);
    groups.appendChild(tr);
  });
  const sum = document.querySelector('#sc-summary tbody');
  sum.innerHTML = '';
  const rows = [
    ['regime', v.shown.regime],
    ['lambda1 per period', v.shown.lambda1],
    ['rate, Hz', v.shown.rate_hz],
    ['max 1-s RMS (Wb), m/s^2', v.shown.max_rms_wb],
    ['peak acceleration, %g', v.shown.peak_acceleration_percent_g],
  ];
  for (const m of v.empty_modes) rows.push([`empty mode ${m.index}`, `${m.natural_hz} Hz, damping ${m.damping_ratio}`]);
  for (const m of v.modes) rows.push([`occupied mode ${m.index}${m.structure ? ' (structure)' : ''}`, `${m.natural_hz} Hz, damping ${m.damping_ratio}`]);
  if (v.notice !== null) rows.push(['note', v.notice]);
  for (const [k, x] of rows) {
    const tr = document.createElement('tr');
    tr.dataset.key = k;
    cell(tr, k);
    cell(tr, x);
    sum.appendChild(tr);
  }
}

let rateData = null;

function drawRate() {
  const d = rateData;
  if (!d) return;
  const x0 = d.values[0];
  const x1 = d.values[d.values.length - 1];
  const layers = [];
  for (const r of d.resonances) {
    layers.push({ type: 'band', x0: r.band[0], x1: r.band[1], color: '#c0392b', alpha: 0.15 });
    layers.push({ type: 'vline', x: r.rate_hz, color: '#c0392b', dash: [4, 4] });
  }
  if (d.rms_limit !== null) layers.push({ type: 'hline', y: d.rms_limit, color: '#c0392b', width: 1.5, dash: [6, 4] });
  const xs = d.rows.map((r) => r.value);
  const ys = d.rows.map((r) => r.max_rms_wb);
  layers.push({ type: 'line', x: xs, y: ys, color: '#1f5fa8', width: 2 });
  layers.push({ type: 'points', x: xs, y: ys, color: '#1f5fa8', size: 4 });
  const [lo, hi] = extent([ys, d.rms_limit === null ? [] : [d.rms_limit], [0]]);
  plots.rate.set(x0 < x1 ? [x0, x1] : [x0 - 0.5, x0 + 0.5], [lo, hi], layers);
}

const runRate = jobRunner(
  'rate',
  '/api/rate-sweep',
  () => ({ ...scenarioValues(), sweep_from: $('sweep_from').value, sweep_to: $('sweep_to').value, sweep_n: $('sweep_n').value }),
  '#view-scenario',
  'err-sweep_from',
  (m) => {
    if (m.frame) {
      rateData = { ...m.frame, rows: [] };
      drawRate();
    }
    if (m.rows && rateData) {
      rateData.rows.push(...m.rows);
      document.body.dataset.rateRows = String(rateData.rows.length);
      drawRate();
    }
  },
);
$('rate-run').addEventListener('click', runRate);

function setupScenario(sc) {
  scenario = sc;
  $('tab-scenario').hidden = false;
  $('sc-title').textContent = `${sc.title || 'untitled'} (${sc.file})`;
  for (const k of ['rate_hz', 'structure_hz', 'structure_damping']) $(k).value = sc[k];
  $('rate_hz-slider').value = sc.rate_hz;
  $('structure_hz-slider').value = sc.structure_hz;
  if (sc.modes) {
    // Several modes (or one on the crowd engine): each mode's controls where the file lists
    // the modes, else the modes shown (a modes file the page does not change).
    $('sc-structure').hidden = true;
    $('sc-modes').hidden = false;
    if (sc.mode_controls) setupModes(sc);
    else $('sc-modes').textContent = 'modes of the file: ' + sc.modes.map((m, j) => `${j + 1}: ${m.natural_hz} Hz, damping ${m.damping_ratio}`).join('; ');
  }
  const people = $('sc-people');
  sc.groups.forEach((name, k) => {
    const id = 'people_' + (k + 1);
    const l = document.createElement('label');
    l.textContent = `${name}: people `;
    const i = document.createElement('input');
    i.type = 'text';
    i.id = id;
    i.size = 5;
    i.value = sc.people[k];
    i.dataset.field = id;
    l.appendChild(i);
    const s = document.createElement('input');
    s.type = 'range';
    s.id = id + '-slider';
    s.min = '0';
    s.max = String(Math.max(10, 4 * Number(sc.people[k])));
    s.step = '1';
    s.value = sc.people[k];
    s.setAttribute('aria-label', `${name} people slider`);
    const e = document.createElement('span');
    e.className = 'error';
    e.id = 'err-' + id;
    people.append(l, s, e);
    s.addEventListener('input', () => {
      const t0 = performance.now();
      i.value = s.value;
      requestAssess(t0);
    });
    i.addEventListener('change', () => {
      s.value = i.value;
      requestAssess(performance.now());
    });
  });
  for (const k of ['rate_hz', 'structure_hz']) {
    $(k + '-slider').addEventListener('input', () => {
      const t0 = performance.now();
      $(k).value = $(k + '-slider').value;
      requestAssess(t0);
    });
  }
  for (const k of ['rate_hz', 'structure_hz', 'structure_damping']) {
    $(k).addEventListener('change', () => {
      if ($(k + '-slider')) $(k + '-slider').value = $(k).value;
      requestAssess(performance.now());
    });
  }
  requestAssess(performance.now());
}

// ---- start ----------------------------------------------------------------------------------

async function start() {
  const r = await fetch('/api/info');
  const info = await r.json();
  if (info.scenario) setupScenario(info.scenario);
  setStatus(`downloads are also written to ${info.out_dir}`);
  requestSimulate(performance.now());
  document.body.dataset.ready = '1';
}

start();
window.saltusPlots = plots;
