// Unit tests of the viewer's event pages (node --test clients/web/tests): fetch is a stand-in
// for a server whose session keeps adding events while they are read.
import assert from 'node:assert/strict';
import { test } from 'node:test';

globalThis.sessionStorage = { getItem: () => null, setItem: () => {} };
const { allEvents, EVENT_PAGE } = await import('../src/api.js');

// A running session: every request finds `perCall` more events stored than the last one read.
function runningSession(stored, perCall) {
  const calls = [];
  let total = stored;
  globalThis.fetch = async (path) => {
    calls.push(path);
    const after = Number(new URL(path, 'http://x').searchParams.get('after'));
    const limit = Number(new URL(path, 'http://x').searchParams.get('limit'));
    const events = [];
    for (let id = after + 1; id <= Math.min(total, after + limit); ++id) events.push({ id, kind: 'transition' });
    total += perCall;
    const body = { events, next_after: events.length ? events[events.length - 1].id : after, finished: false };
    return { status: 200, ok: true, text: async () => JSON.stringify(body) };
  };
  return calls;
}

test('the stored events of a running session are read up to the first page that is not full', async () => {
  const calls = runningSession(EVENT_PAGE + 10, 5);
  const { events, finished } = await allEvents('s-1');
  // What was stored when each page was read: the first page, then the rest and 5 more.
  assert.equal(events.length, EVENT_PAGE + 15);
  assert.deepEqual(events.map((e) => e.id), Array.from({ length: EVENT_PAGE + 15 }, (_, i) => i + 1));
  assert.equal(calls.length, 2); // a full page, then one that is not: the stream goes on from there
  assert.equal(finished, false);
});

test('a session that adds an event on every read does not keep the page loading', async () => {
  const calls = runningSession(3, 1);
  const { events } = await allEvents('s-2');
  assert.equal(events.length, 3);
  assert.equal(calls.length, 1);
});
