// A category's relation topology (the model's `relations`) as a graph: its objects on a circle,
// each modelled relation a line between two of them. Pure layout here (tested under node);
// drawing into an <svg> below.

const key = (o) => `${o.type}/${o.id}`;

// Nodes (one per object of the relations, ordered by key, evenly on a circle of `radius` about
// `centre`) and edges (index pairs, each relation once).
export function topologyLayout(relations, { centre = [120, 120], radius = 95 } = {}) {
  const names = new Map();
  for (const pair of relations || []) for (const o of pair) names.set(key(o), o);
  const keys = [...names.keys()].sort();
  const index = new Map(keys.map((k, i) => [k, i]));
  const n = keys.length;
  const nodes = keys.map((k, i) => {
    const a = -Math.PI / 2 + (2 * Math.PI * i) / Math.max(1, n);
    return { key: k, type: names.get(k).type, x: centre[0] + radius * Math.cos(a), y: centre[1] + radius * Math.sin(a), degree: 0 };
  });
  const seen = new Set();
  const edges = [];
  for (const [a, b] of relations || []) {
    const [i, j] = [index.get(key(a)), index.get(key(b))].sort((p, q) => p - q);
    if (i === j || seen.has(`${i}-${j}`)) continue;
    seen.add(`${i}-${j}`);
    edges.push([i, j]);
    nodes[i].degree += 1;
    nodes[j].degree += 1;
  }
  return { nodes, edges };
}

const SVG = 'http://www.w3.org/2000/svg';

function el(name, attrs, text) {
  const e = document.createElementNS(SVG, name);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, String(v));
  if (text !== undefined) e.textContent = text;
  return e;
}

// Draws the model's topology into `svg`, with a caption naming its trainer.
export function drawTopology(svg, model, colour) {
  svg.replaceChildren();
  if (!model) return;
  const { nodes, edges } = topologyLayout(model.relations);
  for (const [i, j] of edges)
    svg.append(el('line', { x1: nodes[i].x, y1: nodes[i].y, x2: nodes[j].x, y2: nodes[j].y, class: 'relation' }));
  for (const n of nodes) {
    const g = el('g', { class: 'object' });
    g.append(el('circle', { cx: n.x, cy: n.y, r: 6, fill: colour(n.type) }));
    g.append(el('title', {}, `${n.key}: ${n.degree} relations`));
    g.append(el('text', { x: n.x, y: n.y - 9, 'text-anchor': 'middle' }, n.type));
    svg.append(g);
  }
  const how = model.trainer ? `learnt by the ${model.trainer} trainer` : model.source;
  svg.append(el('text', { x: 4, y: 236, class: 'caption' }, `${model.category}: ${edges.length} relations, ${model.ism_count} ISMs (${how})`));
}
