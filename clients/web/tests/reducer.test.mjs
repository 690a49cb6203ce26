// Unit tests of the viewer's event reducer (node --test clients/web/tests).
import assert from 'node:assert/strict';
import { test } from 'node:test';
import { initialState, latestConfidences, reduce, stateAt, timePerState } from '../src/reducer.js';

const pose = (x, y, z = 0.8) => ({ position: [x, y, z], orientation: [1, 0, 0, 0] });
const conf = (x, y, theta = 0) => ({ x, y, theta, pan: 0, tilt: -0.5 });

// A session as the server streams it: start, a detection, recognition, a cloud, a planned view,
// a move and a second detection, the outcome; a transition after every state.
function sessionEvents() {
  const raw = [
    { kind: 'robot', from_state: 'OBJECT_SEARCH_INIT', details: { robot_seconds: 0, configuration: conf(0, 0), frustum: { fovx_deg: 30, fovy_deg: 20, ncp_m: 0.4, fcp_m: 1.5 } } },
    { kind: 'transition', from_state: 'OBJECT_SEARCH_INIT', to_state: 'INITIAL_DETECTION', details: { robot_seconds: 0 } },
    { kind: 'detection', from_state: 'INITIAL_DETECTION', message: 'found [Cup:1]', details: { robot_seconds: 2, configuration: conf(0, 0), view: pose(0, 0, 1.4), cameras: [pose(0, 0.1, 1.4), pose(0, -0.1, 1.4)], types: ['Cup', 'Plate'], found: [{ type: 'Cup', id: '1', pose: pose(1, 0), confidence: 1 }] } },
    { kind: 'transition', from_state: 'INITIAL_DETECTION', to_state: 'SCENE_RECOGNITION', details: { robot_seconds: 2 } },
    { kind: 'recognition', from_state: 'SCENE_RECOGNITION', message: 'table=0.5', details: { robot_seconds: 2, confidences: { table: 0.5, shelf: 0.1 }, complete: [] } },
    { kind: 'transition', from_state: 'SCENE_RECOGNITION', to_state: 'OBJECT_POSE_PREDICTION', details: { robot_seconds: 2 } },
    { kind: 'transition', from_state: 'OBJECT_POSE_PREDICTION', to_state: 'NBV_SET_POINT_CLOUD', details: { robot_seconds: 2 } },
    { kind: 'prediction', from_state: 'NBV_SET_POINT_CLOUD', message: '2 predictions', details: { robot_seconds: 2, cloud: { types: ['Plate'], points: [[0, 1.2, 0.1, 0.8, 3], [0, 1.3, 0.2, 0.8, 3]], lines: [[[1, 0, 0], [0, 1, 0]], [[1, 0, 0], [0, 1, 0]]] } } },
    { kind: 'transition', from_state: 'NBV_SET_POINT_CLOUD', to_state: 'NEXT_BEST_VIEW_CALC', details: { robot_seconds: 2 } },
    { kind: 'view', from_state: 'NEXT_BEST_VIEW_CALC', message: 'planned view with utility 2', details: { robot_seconds: 2, configuration: conf(0.5, 0), view: pose(0.5, 0, 1.4), cameras: [pose(0.5, 0.1, 1.4), pose(0.5, -0.1, 1.4)], types: ['Plate'], active_lines: [1, 3], planned: { utility: 2, utility_max: 2, rating: 0.9, costs: { base_translation: 0.9, base_rotation: 1, ptu: 0.5, recognition: 1 }, iterations: 3, candidates_evaluated: 100, predictions_used: 2 } } },
    { kind: 'transition', from_state: 'NEXT_BEST_VIEW_CALC', to_state: 'MOVE_ROBOT_TO_VIEW', details: { robot_seconds: 2 } },
    { kind: 'transition', from_state: 'MOVE_ROBOT_TO_VIEW', to_state: 'OBJECT_DETECTION', details: { robot_seconds: 7 } },
    { kind: 'detection', from_state: 'OBJECT_DETECTION', message: 'found [Plate:1]', details: { robot_seconds: 9, configuration: conf(0.5, 0), view: pose(0.5, 0, 1.4), cameras: [pose(0.5, 0.1, 1.4), pose(0.5, -0.1, 1.4)], types: ['Plate'], found: [{ type: 'Plate', id: '1', pose: pose(1.25, 0.15), confidence: 1 }] } },
    { kind: 'transition', from_state: 'OBJECT_DETECTION', to_state: 'SCENE_RECOGNITION', details: { robot_seconds: 9 } },
    { kind: 'recognition', from_state: 'SCENE_RECOGNITION', message: 'table=1', details: { robot_seconds: 9, confidences: { table: 1, shelf: 0.1 }, complete: ['table'] } },
    { kind: 'outcome', from_state: 'SCENE_RECOGNITION', message: 'found_all_objects', details: { robot_seconds: 9 } },
    { kind: 'transition', from_state: 'SCENE_RECOGNITION', to_state: 'FINISHED', details: { robot_seconds: 9 } },
  ];
  return raw.map((e, i) => ({ id: i + 1, to_state: '', message: '', created_at: '', ...e }));
}

test('a whole session reduces to its final state', () => {
  const s = stateAt(sessionEvents(), Infinity);
  assert.equal(s.state, 'FINISHED');
  assert.equal(s.outcome.message, 'found_all_objects');
  assert.deepEqual(Object.keys(s.found).sort(), ['Cup:1', 'Plate:1']);
  assert.deepEqual(s.path, [[0, 0], [0.5, 0]]);
  assert.equal(s.views.length, 2);
  assert.deepEqual(s.views[1].foundKeys, ['Plate:1']);
  assert.deepEqual(latestConfidences(s), { table: 1, shelf: 0.1 });
  assert.deepEqual(s.complete, ['table']);
  assert.equal(s.confidences.table.length, 2);
  assert.deepEqual(s.active, [1, 3]);
  assert.equal(s.planned.rating.utility, 2);
  assert.equal(s.frustum.fcp_m, 1.5);
  assert.equal(s.transitions.length, 9);
});

test('the previous frustums are those of the view before', () => {
  const s = stateAt(sessionEvents(), Infinity);
  assert.deepEqual(s.cameras[0].position, [0.5, 0.1, 1.4]);
  assert.deepEqual(s.previousCameras[0].position, [0, 0.1, 1.4]);
});

test('robot time is charged to the state that spent it, and sums to the total', () => {
  const s = stateAt(sessionEvents(), Infinity);
  const perState = Object.fromEntries(timePerState(s).map((r) => [r.state, r.seconds]));
  assert.equal(perState.INITIAL_DETECTION, 2);
  assert.equal(perState.MOVE_ROBOT_TO_VIEW, 5);
  assert.equal(perState.OBJECT_DETECTION, 2);
  const total = timePerState(s).reduce((a, r) => a + r.seconds, 0);
  assert.equal(total, s.robotSeconds);
  assert.equal(timePerState(s)[0].state, 'MOVE_ROBOT_TO_VIEW'); // largest first
});

test('replaying a prefix equals reducing the same events one by one', () => {
  const events = sessionEvents();
  let s = initialState();
  for (let n = 0; n <= events.length; ++n) {
    assert.deepEqual(stateAt(events, n), s, `after ${n} events`);
    if (n < events.length) s = reduce(s, events[n]);
  }
});

test('events seen before (a reconnect resends them) change nothing', () => {
  const events = sessionEvents();
  const once = stateAt(events, Infinity);
  let twice = initialState();
  for (let n = 0; n < events.length; ++n) {
    twice = reduce(twice, events[n]);
    for (let k = Math.max(0, n - 3); k <= n; ++k) twice = reduce(twice, events[k]); // overlap
  }
  assert.deepEqual(twice, once);
});

test('reduce does not modify the state it is given', () => {
  const events = sessionEvents();
  const before = stateAt(events, 8);
  const copy = structuredClone(before);
  reduce(before, events[8]);
  reduce(before, events[9]);
  assert.deepEqual(before, copy);
});

test('a cloud starts with its own line flags; active lines of another cloud are ignored', () => {
  const events = sessionEvents();
  const afterCloud = stateAt(events, 8);
  assert.deepEqual(afterCloud.active, [3, 3]);
  const wrong = { id: 100, kind: 'view', message: 'planned', details: { view: pose(0, 0), active_lines: [1, 1, 1] } };
  assert.deepEqual(reduce(afterCloud, wrong).active, [3, 3]);
});

test('the message log is bounded', () => {
  let s = initialState();
  for (let i = 1; i <= 500; ++i) s = reduce(s, { id: i, kind: 'view', message: `m${i}`, details: {} });
  assert.equal(s.messages.length, 200);
  assert.equal(s.messages[199].text, 'm500');
});

test('a failed move puts the robot where it stopped', () => {
  const events = sessionEvents().slice(0, 11);
  const s0 = stateAt(events, Infinity);
  const failed = { id: 12, kind: 'view', message: 'move failed: blocked', details: { configuration: conf(0.2, 0.1) } };
  const s = reduce(s0, failed);
  assert.deepEqual(s.configuration, conf(0.2, 0.1));
  assert.deepEqual(s.path[s.path.length - 1], [0.2, 0.1]);
});
