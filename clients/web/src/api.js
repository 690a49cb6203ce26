// The server's API from the page (same origin): JSON calls with problem+json errors, event pages,
// and a live event stream (EventSource resumes with Last-Event-ID by itself).

export class ApiError extends Error {
  constructor(status, problem) {
    super(`${status} ${problem.title || ''}: ${problem.detail || ''}${problem.pointer ? ' (' + problem.pointer + ')' : ''}`);
    this.status = status;
    this.problem = problem;
  }
}

// A server with API tokens (docs/API.md "Authentication"): the token is asked for once on a 401
// and kept for this browser tab (sessionStorage).
function token() {
  return sessionStorage.getItem('asr-token') || '';
}

export async function api(method, path, body, retried = false) {
  const init = { method, headers: { Accept: 'application/json' } };
  if (token()) init.headers.Authorization = 'Bearer ' + token();
  if (body !== undefined) {
    init.headers['Content-Type'] = 'application/json';
    init.body = JSON.stringify(body);
  }
  const r = await fetch(path, init);
  if (r.status === 401 && !retried) {
    const t = window.prompt('This server needs an API token (read role or higher):');
    if (t) {
      sessionStorage.setItem('asr-token', t);
      return api(method, path, body, true);
    }
  }
  const text = await r.text();
  const data = text ? JSON.parse(text) : null;
  if (!r.ok) throw new ApiError(r.status, data || {});
  return data;
}

// Every page of a list resource (`key` holds the items, `next` the next page).
export async function listAll(path, key) {
  const out = [];
  let next = path + (path.includes('?') ? '&' : '?') + 'limit=1000';
  while (next) {
    const page = await api('GET', next);
    out.push(...page[key]);
    next = page.next || null;
  }
  return out;
}

// The events of a session stored after `after`, up to the last page that is not full: a running
// session adds events while they are read, and chasing them would keep a live session "loading"
// until it ends — what comes after is the event stream's (followEvents).
export const EVENT_PAGE = 1000;
export async function allEvents(id, after = 0) {
  const out = [];
  for (;;) {
    const page = await api('GET', `/v1/sessions/${encodeURIComponent(id)}/events?after=${after}&limit=${EVENT_PAGE}`);
    out.push(...page.events);
    if (page.events.length < EVENT_PAGE) return { events: out, finished: page.finished };
    after = page.next_after;
  }
}

export const EVENT_KINDS = ['transition', 'robot', 'detection', 'recognition', 'prediction', 'view', 'outcome'];

// Follows a session's events live from after `after`: onEvent(event) per event, onEnd() once the
// session will say no more. Returns a function that stops following.
export function followEvents(id, after, onEvent, onEnd, onStatus = () => {}) {
  const auth = token() ? `&access_token=${encodeURIComponent(token())}` : '';
  const source = new EventSource(`/v1/sessions/${encodeURIComponent(id)}/events?after=${after}${auth}`);
  const handler = (m) => onEvent(JSON.parse(m.data));
  for (const k of EVENT_KINDS) source.addEventListener(k, handler);
  source.addEventListener('end', () => {
    source.close();
    onStatus('finished');
    onEnd();
  });
  source.onopen = () => onStatus('live');
  source.onerror = () => onStatus(source.readyState === EventSource.CLOSED ? 'closed' : 'reconnecting');
  return () => source.close();
}
