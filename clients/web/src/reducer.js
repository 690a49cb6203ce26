// The viewer's model of a session: built from the session's events alone (GET
// /v1/sessions/{id}/events), one event at a time, by `reduce`. Pure: no DOM, no fetch, so that
// the live view, the replay slider and the unit tests (clients/web/tests) share it.

export const STATES = [
  'OBJECT_SEARCH_INIT', 'INITIAL_DETECTION', 'DIRECT_SEARCH', 'SCENE_RECOGNITION',
  'OBJECT_POSE_PREDICTION', 'NBV_SET_POINT_CLOUD', 'NEXT_BEST_VIEW_CALC', 'MOVE_ROBOT_TO_VIEW',
  'OBJECT_DETECTION', 'UPDATE_POSE_PREDICTIONS', 'FINISHED',
];

export function initialState() {
  return {
    lastEventId: 0,
    state: 'OBJECT_SEARCH_INIT',
    transitions: [], // {id, from, to, robotSeconds}
    robotSecondsByState: {}, // robot time spent in each state (from the transitions)
    stepsByState: {},
    configuration: null, // the robot's last known configuration {x, y, theta, pan, tilt}
    path: [], // [x, y] of every configuration the robot reported, in order
    views: [], // visited views: {id, view, cameras, types, foundKeys}
    cameras: null, // the current camera poses [left, right]
    previousCameras: null,
    found: {}, // "type:id" -> {type, id, pose, confidence, eventId}
    cloud: null, // {types, points: [[typeIndex, x, y, z, mask]], lines: [[[dx, dy, dz]]]}
    cloudEventId: 0,
    active: null, // per cloud point: bitmask of active lines (after the last planned view)
    planned: null, // {view, cameras, types, configuration, rating: {utility, costs, ...}}
    confidences: {}, // category -> [{eventId, robotSeconds, value}]
    complete: [], // categories whose best instance is complete (last recognition)
    frustum: null, // {fovx_deg, fovy_deg, ncp_m, fcp_m}
    outcome: null, // {eventId, message}
    robotSeconds: 0,
    robotSecondsAtTransition: 0, // the robot time of the last transition (a state's time since)
    messages: [], // the last messages: {id, kind, text}
  };
}

const MAX_MESSAGES = 200;

function keyOf(o) {
  return o.type + ':' + o.id;
}

function withMessage(s, e) {
  if (!e.message) return s.messages;
  const messages = s.messages.concat([{ id: e.id, kind: e.kind, text: e.message }]);
  return messages.length > MAX_MESSAGES ? messages.slice(messages.length - MAX_MESSAGES) : messages;
}

function moved(s, configuration) {
  if (!configuration) return { configuration: s.configuration, path: s.path };
  const last = s.path[s.path.length - 1];
  const here = [configuration.x, configuration.y];
  const path = last && last[0] === here[0] && last[1] === here[1] ? s.path : s.path.concat([here]);
  return { configuration, path };
}

function transition(s, e, d) {
  const from = e.from_state;
  const now = d.robot_seconds ?? s.robotSeconds;
  const spent = now - s.robotSecondsAtTransition;
  const robotSecondsByState = { ...s.robotSecondsByState };
  robotSecondsByState[from] = (robotSecondsByState[from] || 0) + Math.max(0, spent);
  const stepsByState = { ...s.stepsByState, [from]: (s.stepsByState[from] || 0) + 1 };
  return {
    state: e.to_state,
    transitions: s.transitions.concat([
      { id: e.id, from, to: e.to_state, robotSeconds: now },
    ]),
    robotSecondsAtTransition: now,
    robotSecondsByState,
    stepsByState,
  };
}

function detection(s, e, d) {
  const found = { ...s.found };
  const keys = [];
  for (const o of d.found || []) {
    const k = keyOf(o);
    keys.push(k);
    if (!found[k]) found[k] = { ...o, eventId: e.id };
  }
  return {
    ...moved(s, d.configuration),
    found,
    views: d.view
      ? s.views.concat([{ id: e.id, view: d.view, cameras: d.cameras || [], types: d.types || [], foundKeys: keys }])
      : s.views,
    previousCameras: d.cameras ? s.cameras : s.previousCameras,
    cameras: d.cameras || s.cameras,
  };
}

function recognition(s, e, d) {
  const confidences = { ...s.confidences };
  for (const [category, value] of Object.entries(d.confidences || {})) {
    confidences[category] = (confidences[category] || []).concat([
      { eventId: e.id, robotSeconds: d.robot_seconds ?? s.robotSeconds, value },
    ]);
  }
  return { confidences, complete: d.complete || [] };
}

function view(s, e, d) {
  const out = { ...moved(s, e.message.startsWith('move failed') ? d.configuration : null) };
  if (d.view) {
    out.planned = {
      id: e.id,
      view: d.view,
      cameras: d.cameras || [],
      types: d.types || [],
      configuration: d.configuration || null,
      rating: d.planned || null,
    };
  }
  if (d.active_lines && s.cloud && d.active_lines.length === s.cloud.points.length) out.active = d.active_lines;
  return out;
}

// The state after `event`. Events must come in id order; one seen before changes nothing.
export function reduce(s, event) {
  if (!event || event.id <= s.lastEventId) return s;
  const d = event.details || {};
  let change = {};
  switch (event.kind) {
    case 'transition':
      change = transition(s, event, d);
      break;
    case 'robot':
      change = { ...moved(s, d.configuration), frustum: d.frustum || s.frustum };
      break;
    case 'detection':
      change = detection(s, event, d);
      break;
    case 'recognition':
      change = recognition(s, event, d);
      break;
    case 'prediction':
      if (d.cloud) {
        change = { cloud: d.cloud, cloudEventId: event.id, active: d.cloud.points.map((p) => p[4]) };
      }
      break;
    case 'view':
      change = view(s, event, d);
      break;
    case 'outcome':
      change = { outcome: { eventId: event.id, message: event.message } };
      break;
    default:
      break;
  }
  return {
    ...s,
    ...change,
    lastEventId: event.id,
    robotSeconds: d.robot_seconds ?? s.robotSeconds,
    messages: withMessage(s, event),
  };
}

// The state after the first `count` events (the replay slider).
export function stateAt(events, count) {
  let s = initialState();
  for (let i = 0; i < Math.min(count, events.length); ++i) s = reduce(s, events[i]);
  return s;
}

// The best confidence so far per category, for the bars.
export function latestConfidences(s) {
  const out = {};
  for (const [category, series] of Object.entries(s.confidences)) out[category] = series[series.length - 1].value;
  return out;
}

// Robot seconds per state, largest first, for the timeline legend.
export function timePerState(s) {
  return Object.entries(s.robotSecondsByState)
    .map(([state, seconds]) => ({ state, seconds, steps: s.stepsByState[state] || 0 }))
    .sort((a, b) => b.seconds - a.seconds || a.state.localeCompare(b.state));
}
