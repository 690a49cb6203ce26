// The topology graph's layout: one node per object, each relation once, degrees that add up.
import test from 'node:test';
import assert from 'node:assert/strict';
import { topologyLayout } from '../src/topology.js';

const o = (type, id = '1') => ({ type, id });

test('a star: the centre relates to every other object, each relation once', () => {
  const rel = [[o('Cup'), o('Plate')], [o('Cup'), o('Fork')], [o('Cup'), o('Knife')], [o('Plate'), o('Cup')]];
  const { nodes, edges } = topologyLayout(rel);
  assert.equal(nodes.length, 4);
  assert.equal(edges.length, 3); // Plate–Cup is Cup–Plate
  const cup = nodes.find((n) => n.type === 'Cup');
  assert.equal(cup.degree, 3);
  assert.equal(nodes.reduce((s, n) => s + n.degree, 0), 2 * edges.length);
});

test('nodes lie on the circle, in key order, and two ids of a type are two nodes', () => {
  const rel = [[o('marker', '1'), o('marker', '2')], [o('marker', '2'), o('Cup')]];
  const { nodes } = topologyLayout(rel, { centre: [0, 0], radius: 10 });
  assert.deepEqual(nodes.map((n) => n.key), ['Cup/1', 'marker/1', 'marker/2']);
  for (const n of nodes) assert.ok(Math.abs(Math.hypot(n.x, n.y) - 10) < 1e-9);
  assert.deepEqual(topologyLayout([]), { nodes: [], edges: [] });
});
