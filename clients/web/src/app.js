// The viewer: a session list, the live or replayed session drawn top-down (and in 3D on demand),
// its state machine, scenes and found objects; and the playground (playground.js).
import { allEvents, api, followEvents, listAll } from './api.js';
import { TopDownView, worldBounds } from './draw2d.js';
import { typeColour } from './geometry.js';
import { Playground } from './playground.js';
import { latestConfidences, reduce, stateAt, timePerState, STATES } from './reducer.js';

const $ = (id) => document.getElementById(id);

const ui = {
  sessionId: null,
  session: null, // the resource (request, adapter)
  environment: null,
  events: [],
  live: initial(),
  position: 0, // events shown (the replay slider)
  follow: true,
  stop: null, // stops following the current stream
  view3d: null,
  mode: 'sessions',
  dirty: true,
};

function initial() {
  return stateAt([], 0);
}

const view = new TopDownView($('top-down'));
const playground = new Playground({ view, onChange: () => markDirty(), status });

function status(text) {
  $('status').textContent = text;
}

function markDirty() {
  ui.dirty = true;
}

function shownModel() {
  return ui.position >= ui.events.length ? ui.live : stateAt(ui.events, ui.position);
}

function options() {
  return {
    groundTruth: $('layer-truth').checked,
    predictions: $('layer-predictions').checked,
    lines: $('layer-lines').checked,
    frustums: $('layer-frustums').checked,
  };
}

// ---- sessions -------------------------------------------------------------------------------

async function loadSessions(selectNewest = false) {
  const sessions = await listAll('/v1/sessions?order=newest', 'sessions');
  const select = $('session-select');
  const current = ui.sessionId;
  select.replaceChildren(
    ...sessions.map((s) => {
      const o = document.createElement('option');
      o.value = s.id;
      o.textContent = `${s.id} · ${s.outcome || s.state} · ${s.steps} steps`;
      return o;
    }),
  );
  if (!sessions.length) {
    status('no sessions yet: create one (README) or use the playground');
    return;
  }
  const pick = selectNewest || !current ? sessions[0].id : current;
  select.value = pick;
  if (pick !== current) await openSession(pick);
}

async function openSession(id) {
  if (ui.stop) ui.stop();
  ui.sessionId = id;
  ui.events = [];
  ui.live = initial();
  ui.position = 0;
  status(`loading ${id}…`);
  ui.session = await api('GET', `/v1/sessions/${encodeURIComponent(id)}`);
  ui.environment = null;
  const name = ui.session.request && ui.session.request.environment;
  if (name) {
    try {
      ui.environment = await api('GET', `/v1/environments/${encodeURIComponent(name)}`);
    } catch (e) {
      status(`environment ${name}: ${e.message}`);
    }
  }
  const stored = await allEvents(id);
  for (const e of stored.events) addEvent(e);
  if (stored.finished) {
    status(`${id}: finished, ${ui.events.length} events (replay with the slider)`);
  } else {
    ui.stop = followEvents(id, ui.live.lastEventId, addEvent, () => refreshSessionList(), (s) => status(`${id}: ${s}`));
  }
  if (ui.view3d) ui.view3d.setEnvironment(ui.environment);
  markDirty();
}

async function refreshSessionList() {
  try {
    await loadSessions(false);
  } catch (e) {
    status(e.message);
  }
}

function addEvent(e) {
  if (e.id <= ui.live.lastEventId) return;
  ui.events.push(e);
  ui.live = reduce(ui.live, e);
  if (ui.follow) ui.position = ui.events.length;
  markDirty();
}

// ---- panels ---------------------------------------------------------------------------------

function stateColour(state) {
  const i = STATES.indexOf(state);
  return `hsl(${(i * 360) / STATES.length}, 55%, 55%)`;
}

function renderPanels(m) {
  $('replay').max = String(ui.events.length);
  $('replay').value = String(ui.position);
  $('replay-label').textContent = `${ui.position} / ${ui.events.length}`;
  $('follow').setAttribute('aria-pressed', String(ui.follow));
  $('state').textContent = m.state;
  $('state').style.color = stateColour(m.state);
  $('outcome').textContent = m.outcome ? `outcome: ${m.outcome.message}` : '';

  const timeline = $('timeline');
  timeline.replaceChildren(
    ...m.transitions.map((t) => {
      const s = document.createElement('span');
      s.style.background = stateColour(t.from);
      s.title = `#${t.id} ${t.from} → ${t.to} at ${t.robotSeconds.toFixed(1)} s robot time`;
      s.dataset.state = t.from;
      return s;
    }),
  );
  $('state-times').tBodies[0].replaceChildren(
    ...timePerState(m).map((r) => {
      const tr = document.createElement('tr');
      tr.innerHTML = `<td></td><td>${r.steps}</td><td>${r.seconds.toFixed(1)}</td>`;
      tr.cells[0].textContent = r.state;
      tr.cells[0].style.color = stateColour(r.state);
      return tr;
    }),
  );

  const confidences = latestConfidences(m);
  $('scenes').replaceChildren(
    ...Object.entries(confidences).map(([category, value]) => {
      const li = document.createElement('li');
      const complete = m.complete.includes(category);
      li.innerHTML = `<div><span class="name"></span> <b>${value.toFixed(3)}</b>${complete ? ' ✓ complete' : ''}</div>
        <div class="bar ${complete ? 'complete' : ''}" role="meter" aria-valuemin="0" aria-valuemax="1" aria-valuenow="${value}"><div></div></div>`;
      li.querySelector('.name').textContent = category;
      li.querySelector('.bar > div').style.width = `${(value * 100).toFixed(1)}%`;
      li.appendChild(sparkline(m.confidences[category]));
      return li;
    }),
  );

  const nbv = $('nbv');
  nbv.replaceChildren();
  const p = m.planned;
  const rows = p
    ? [
        ['types', p.types.join(', ')],
        ['view', p.view.position.map((v) => v.toFixed(2)).join(', ')],
        ...(p.rating
          ? [
              ['utility', `${p.rating.utility.toFixed(3)} (max ${p.rating.utility_max.toFixed(3)})`],
              ['rating', p.rating.rating.toFixed(3)],
              ['base translation', p.rating.costs.base_translation.toFixed(3)],
              ['base rotation', p.rating.costs.base_rotation.toFixed(3)],
              ['ptu', p.rating.costs.ptu.toFixed(3)],
              ['recognition', p.rating.costs.recognition.toFixed(3)],
              ['candidates', String(p.rating.candidates_evaluated)],
            ]
          : [['planned by', 'direct search']]),
      ]
    : [['–', 'no view planned yet']];
  for (const [k, v] of rows) {
    const dt = document.createElement('dt');
    dt.textContent = k;
    const dd = document.createElement('dd');
    dd.textContent = v;
    nbv.append(dt, dd);
  }

  $('found-list').replaceChildren(
    ...Object.values(m.found).map((o) => {
      const li = document.createElement('li');
      li.style.color = typeColour(o.type);
      li.textContent = `${o.type} ${o.id} at (${o.pose.position.map((v) => v.toFixed(2)).join(', ')})`;
      return li;
    }),
  );
  const log = $('log');
  log.replaceChildren(
    ...m.messages.slice(-40).map((msg) => {
      const li = document.createElement('li');
      li.value = msg.id;
      li.textContent = `${msg.kind}: ${msg.text}`;
      return li;
    }),
  );
  log.scrollTop = log.scrollHeight;
}

function sparkline(series) {
  const c = document.createElement('canvas');
  c.className = 'spark';
  c.width = 360;
  c.height = 24;
  const ctx = c.getContext('2d');
  ctx.strokeStyle = '#3a7bd5';
  ctx.beginPath();
  series.forEach((pt, i) => {
    const x = series.length > 1 ? (i / (series.length - 1)) * (c.width - 2) + 1 : 1;
    const y = c.height - 1 - pt.value * (c.height - 2);
    if (i === 0) ctx.moveTo(x, y);
    else ctx.lineTo(x, y);
  });
  ctx.stroke();
  return c;
}

// ---- drawing --------------------------------------------------------------------------------

function frame() {
  if (ui.dirty) {
    ui.dirty = false;
    const m = ui.mode === 'sessions' ? shownModel() : null;
    const env = ui.mode === 'sessions' ? ui.environment : playground.environment;
    const showTruth = ui.mode === 'playground' || !ui.session || ui.session.request.robot.adapter === 'sim';
    const o = { ...options(), groundTruth: options().groundTruth && showTruth };
    const model = m || playground.model();
    view.draw({ bounds: worldBounds(env, model), environment: env, model, options: o, overlays: playground.overlays(ui.mode) });
    if (m) renderPanels(m);
    if (ui.view3d) ui.view3d.update(env, model, o);
  }
  requestAnimationFrame(frame);
}

async function toggle3d() {
  const on = $('toggle-3d').getAttribute('aria-pressed') !== 'true';
  $('toggle-3d').setAttribute('aria-pressed', String(on));
  $('view-3d').hidden = !on;
  if (on && !ui.view3d) {
    try {
      const { SceneView3d } = await import('./view3d.js');
      ui.view3d = new SceneView3d($('view-3d'));
    } catch (e) {
      $('view-3d').textContent = `3D view unavailable: ${e.message}`;
      return;
    }
  }
  if (ui.view3d) ui.view3d.setVisible(on);
  markDirty();
}

// ---- controls -------------------------------------------------------------------------------

function setMode(mode) {
  ui.mode = mode;
  $('tab-sessions').setAttribute('aria-selected', String(mode === 'sessions'));
  $('tab-playground').setAttribute('aria-selected', String(mode === 'playground'));
  $('sessions-panel').hidden = mode !== 'sessions';
  $('playground-panel').hidden = mode !== 'playground';
  if (mode === 'playground') playground.open().catch((e) => status(e.message));
  markDirty();
}

function wire() {
  $('session-select').addEventListener('change', (e) => openSession(e.target.value).catch((err) => status(err.message)));
  $('refresh-sessions').addEventListener('click', () => loadSessions(true).catch((e) => status(e.message)));
  $('replay').addEventListener('input', (e) => {
    ui.position = Number(e.target.value);
    ui.follow = ui.position >= ui.events.length;
    markDirty();
  });
  $('follow').addEventListener('click', () => {
    ui.follow = !ui.follow;
    if (ui.follow) ui.position = ui.events.length;
    markDirty();
  });
  for (const id of ['layer-truth', 'layer-predictions', 'layer-lines', 'layer-frustums']) $(id).addEventListener('change', markDirty);
  $('toggle-3d').addEventListener('click', toggle3d);
  $('zoom-in').addEventListener('click', () => zoom(1.25));
  $('zoom-out').addEventListener('click', () => zoom(0.8));
  $('zoom-reset').addEventListener('click', () => {
    view.zoom = 1;
    view.pan = [0, 0];
    markDirty();
  });
  $('tab-sessions').addEventListener('click', () => setMode('sessions'));
  $('tab-playground').addEventListener('click', () => setMode('playground'));
  $('top-down').addEventListener('click', (e) => {
    if (ui.mode !== 'playground') return;
    playground.place(worldAt(e));
  });
  // The world coordinates under the cursor, in metres.
  $('top-down').addEventListener('mousemove', (e) => {
    if (!view.toWorld) return;
    const [x, y] = worldAt(e);
    $('cursor-xy').textContent = `x ${x.toFixed(2)} m, y ${y.toFixed(2)} m`;
  });
  $('top-down').addEventListener('mouseleave', () => {
    $('cursor-xy').textContent = '';
  });
  document.addEventListener('keydown', onKey);
}

function worldAt(e) {
  const r = e.target.getBoundingClientRect();
  const sx = e.target.width / r.width;
  return view.toWorld((e.clientX - r.left) * sx, (e.clientY - r.top) * sx);
}

function zoom(f) {
  view.zoom *= f;
  markDirty();
}

function onKey(e) {
  if (e.target instanceof HTMLInputElement || e.target instanceof HTMLTextAreaElement || e.target instanceof HTMLSelectElement) return;
  const step = 0.5 / view.zoom;
  const keys = {
    '+': () => zoom(1.25),
    '=': () => zoom(1.25),
    '-': () => zoom(0.8),
    0: () => $('zoom-reset').click(),
    3: () => toggle3d(),
    f: () => $('follow').click(),
    ArrowLeft: () => (view.pan[0] -= step),
    ArrowRight: () => (view.pan[0] += step),
    ArrowUp: () => (view.pan[1] += step),
    ArrowDown: () => (view.pan[1] -= step),
    ',': () => ($('replay').value = String(Math.max(0, ui.position - 1))) && $('replay').dispatchEvent(new Event('input')),
    '.': () => ($('replay').value = String(ui.position + 1)) && $('replay').dispatchEvent(new Event('input')),
  };
  if (keys[e.key]) {
    keys[e.key]();
    markDirty();
    if (e.key.startsWith('Arrow')) e.preventDefault();
  }
}

wire();
requestAnimationFrame(frame);
const wanted = new URLSearchParams(location.search).get('session');
loadSessions(!wanted)
  .then(() => (wanted ? openSession(wanted) : null))
  .catch((e) => status(e.message));
// New sessions appear in the list without a reload.
setInterval(() => {
  if (ui.mode === 'sessions') refreshSessionList();
}, 5000);
