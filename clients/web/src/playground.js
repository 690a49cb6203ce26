// The playground: pick stored categories and an environment, place or edit objects, and call
// recognize / predict / next-best-view; the answers are drawn over the top-down view.
import { api, listAll } from './api.js';
import { typeColour } from './geometry.js';
import { initialState } from './reducer.js';
import { drawTopology } from './topology.js';

const $ = (id) => document.getElementById(id);

export class Playground {
  constructor({ view, onChange, status }) {
    this.view = view;
    this.onChange = onChange;
    this.status = status;
    this.environment = null;
    this.loaded = false;
    this.instances = []; // the last recognition's instances
    this.predictions = []; // the last prediction round
    this.nbv = null; // the last next best view answer
    $('pg-environment').addEventListener('change', () => this.loadEnvironment().catch((e) => this.fail(e)));
    $('pg-from-truth').addEventListener('click', () => this.setObjects((this.environment?.objects || []).map(({ type, id, pose }) => ({ type, id, pose }))));
    $('pg-clear').addEventListener('click', () => this.setObjects([]));
    $('pg-objects').addEventListener('change', () => onChange());
    $('pg-recognize').addEventListener('click', () => this.recognize().catch((e) => this.fail(e)));
    $('pg-predict').addEventListener('click', () => this.predict().catch((e) => this.fail(e)));
    $('pg-nbv').addEventListener('click', () => this.nextBestView().catch((e) => this.fail(e)));
    $('pg-categories').addEventListener('change', () => this.showTopology().catch((e) => this.fail(e)));
  }

  // The relation topology of the first chosen category (its model's relations as a graph).
  async showTopology() {
    const [first] = this.categories();
    const model = first ? await api('GET', `/v1/scene-categories/${encodeURIComponent(first)}/model`) : null;
    drawTopology($('pg-topology'), model, typeColour);
  }

  async open() {
    if (this.loaded) return;
    this.loaded = true;
    const [envs, cats, types] = await Promise.all([
      listAll('/v1/environments', 'environments'),
      listAll('/v1/scene-categories', 'scene_categories'),
      listAll('/v1/object-types', 'object_types'),
    ]);
    fill($('pg-environment'), envs.map((e) => e.name));
    $('pg-environment').value = startEnvironment(envs);
    fill($('pg-categories'), cats.filter((c) => c.has_model).map((c) => c.name));
    fill($('pg-type'), types.map((t) => t.type));
    await this.loadEnvironment();
  }

  async loadEnvironment() {
    const name = $('pg-environment').value;
    if (name) remember(LAST_ENVIRONMENT, name);
    this.environment = name ? await api('GET', `/v1/environments/${encodeURIComponent(name)}`) : null;
    this.onChange();
  }

  fail(e) {
    $('pg-error').textContent = e.message;
    this.onChange();
  }

  objects() {
    try {
      const v = JSON.parse($('pg-objects').value || '[]');
      return Array.isArray(v) ? v : [];
    } catch {
      return [];
    }
  }

  setObjects(list) {
    $('pg-objects').value = JSON.stringify(list, null, 1);
    this.onChange();
  }

  // A click on the map: an object of the chosen type there, at the height of the nearest placed
  // object (or 0.75 m, a table), upright.
  place([x, y]) {
    const type = $('pg-type').value;
    if (!type) return;
    const objs = this.objects();
    let z = 0.75;
    let best = Infinity;
    for (const o of this.environment?.objects || []) {
      const d = Math.hypot(o.pose.position[0] - x, o.pose.position[1] - y);
      if (d < best) [best, z] = [d, o.pose.position[2]];
    }
    const id = String(objs.filter((o) => o.type === type).length + 1);
    objs.push({ type, id, pose: { position: [round(x), round(y), round(z)], orientation: [1, 0, 0, 0] } });
    this.setObjects(objs);
  }

  categories() {
    return [...$('pg-categories').selectedOptions].map((o) => o.value);
  }

  async recognize() {
    $('pg-error').textContent = '';
    const body = { objects: this.objects() };
    if (this.categories().length) body.categories = this.categories();
    const r = await api('POST', '/v1/recognize', body);
    // Drawn: the best instance of each category (the answer lists every one).
    const best = new Map();
    for (const i of r.instances) if (!best.has(i.category) || best.get(i.category).confidence < i.confidence) best.set(i.category, i);
    this.instances = [...best.values()];
    show({ instances: r.instances.map((i) => ({ category: i.category, confidence: i.confidence, complete: i.complete })), elapsed_ms: r.elapsed_ms });
    this.onChange();
  }

  async predict() {
    $('pg-error').textContent = '';
    const body = { objects: this.objects(), sample_size: 50, seed: 1 };
    if (this.categories().length) body.categories = this.categories();
    const r = await api('POST', '/v1/predict', body);
    this.predictions = r.predictions;
    show({ predictions: r.predictions.length, sampled_instances: r.sampled_instances, elapsed_ms: r.elapsed_ms });
    this.onChange();
  }

  async nextBestView() {
    $('pg-error').textContent = '';
    if (!this.predictions.length) await this.predict();
    if (!this.predictions.length) throw new Error('no predictions to plan for: place objects of a stored category first');
    const objs = this.objects();
    const near = objs.length ? objs[0].pose.position : [0, 0, 0];
    const body = {
      predictions: this.predictions.map((p) => ({ type: p.type, id: p.id, pose: p.pose, lines_of_sight: p.lines_of_sight })),
      robot: { x: near[0] - 1.2, y: near[1], theta: 0, pan: 0, tilt: -0.4 },
    };
    if ($('pg-environment').value) body.environment = $('pg-environment').value;
    this.nbv = await api('POST', '/v1/next-best-view', body);
    const n = this.nbv;
    show(n.found ? { utility: n.utility, rating: n.rating, inverse_costs: n.inverse_costs, object_types: n.object_types, configuration: n.configuration } : { found: false, reason: n.reason });
    this.onChange();
  }

  // The playground's objects and answers as a viewer model (drawn like a session's).
  model() {
    const m = initialState();
    for (const o of this.objects()) {
      if (o && o.pose && Array.isArray(o.pose.position)) m.found[o.type + ':' + o.id] = o;
    }
    if (this.predictions.length) {
      const types = [...new Set(this.predictions.map((p) => p.type))];
      m.cloud = {
        types,
        points: this.predictions.map((p) => [types.indexOf(p.type), ...p.pose.position, p.lines_of_sight.reduce((mask, l, i) => mask | ((l.active ? 1 : 0) << i), 0)]),
        lines: this.predictions.map((p) => p.lines_of_sight.map((l) => l.direction)),
      };
    }
    if (this.nbv && this.nbv.found) {
      const v = this.nbv.view;
      m.frustum = v.frustum;
      m.configuration = this.nbv.configuration;
      m.planned = {
        view: v.pose,
        cameras: [v.left_camera, v.right_camera],
        types: this.nbv.object_types,
        rating: { utility: this.nbv.utility, utility_max: this.nbv.utility_max, rating: this.nbv.rating, costs: this.nbv.inverse_costs },
      };
    }
    return m;
  }

  // Extra drawing in playground mode: the best recognized instances' reference poses.
  overlays(mode) {
    if (mode !== 'playground') return [];
    return [
      (view) => {
        const ctx = view.ctx;
        for (const inst of this.instances) {
          const [x, y] = view.toPx(inst.reference_pose.position[0], inst.reference_pose.position[1]);
          ctx.strokeStyle = typeColour(inst.category);
          ctx.lineWidth = 2;
          ctx.beginPath();
          ctx.moveTo(x - 8, y - 8);
          ctx.lineTo(x + 8, y + 8);
          ctx.moveTo(x + 8, y - 8);
          ctx.lineTo(x - 8, y + 8);
          ctx.stroke();
          ctx.fillStyle = '#000';
          ctx.fillText(`${inst.category} ${inst.confidence.toFixed(2)}`, x + 10, y - 10);
          ctx.lineWidth = 1;
        }
      },
    ];
  }
}

function round(v) {
  return Math.round(v * 1000) / 1000;
}

const LAST_ENVIRONMENT = 'asr.playground.environment';
const DEMO_ENVIRONMENT = 'story_1_all_in_schrank'; // make demo's world

function remember(key, value) {
  try {
    localStorage.setItem(key, value);
  } catch {
    // storage refused (private mode): the playground just opens on the default again
  }
}

function recalled(key) {
  try {
    return localStorage.getItem(key);
  } catch {
    return null;
  }
}

// The environment the playground opens on: the one used last, else the demo world, else the
// first with a map (one without draws an empty canvas), else the first.
export function startEnvironment(envs) {
  const names = envs.map((e) => e.name);
  const last = recalled(LAST_ENVIRONMENT);
  if (last && names.includes(last)) return last;
  if (names.includes(DEMO_ENVIRONMENT)) return DEMO_ENVIRONMENT;
  return (envs.find((e) => e.occupancy_grid) || envs[0] || { name: '' }).name;
}

function fill(select, names) {
  select.replaceChildren(
    ...names.map((n) => {
      const o = document.createElement('option');
      o.value = n;
      o.textContent = n;
      return o;
    }),
  );
}

function show(obj) {
  $('pg-result').textContent = JSON.stringify(obj, null, 1);
}
