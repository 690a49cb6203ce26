// End-to-end test of the viewer (make test): a server on the demo data, a simulated session
// running, Debian's Chromium (driven by playwright-core) on /ui following it live.
//
//   node viewer_e2e.mjs --server BUILD/bin/asr-server --manifest data/demo-data.txt --out DIR
//
// Asserts: the state timeline advances while the session runs, found objects appear in the list,
// the top-down canvas is drawn (pixels), the replay slider shows an earlier state, the 3D view and
// the playground work, the page asks nothing of another origin, and no console errors occur.
// Screenshots go to DIR. Also prints (never asserts) how long 10,000 predictions take to draw.
import { spawn, spawnSync } from 'node:child_process';
import { mkdirSync, mkdtempSync, readFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { chromium } from 'playwright-core';

const args = Object.fromEntries(
  process.argv.slice(2).reduce((acc, a, i, all) => (a.startsWith('--') ? [...acc, [a.slice(2), all[i + 1]]] : acc), []),
);
const out = args.out || mkdtempSync(join(tmpdir(), 'asr-e2e-'));
mkdirSync(out, { recursive: true });

function fail(message) {
  throw new Error(message);
}

function check(cond, message) {
  if (!cond) fail(message);
  console.log('ok -', message);
}

async function startServer() {
  const dir = mkdtempSync(join(tmpdir(), 'asr-web-'));
  const db = join(dir, 'demo.sqlite');
  const seeded = spawnSync(args.server, ['seed', '--db', db, args.manifest], { encoding: 'utf8' });
  if (seeded.status !== 0) fail('seed failed: ' + seeded.stderr);
  const proc = spawn(args.server, ['serve', '--db', db, '--port', '0', '--access-log', 'off'], { stdio: ['ignore', 'pipe', 'pipe'] });
  let stderr = '';
  proc.stderr.on('data', (d) => (stderr += d));
  const port = await new Promise((resolve, reject) => {
    let text = '';
    const timer = setTimeout(() => reject(new Error('the server did not start: ' + stderr)), 20000);
    proc.stdout.on('data', (d) => {
      text += d;
      const m = text.match(/listening on [^:]+:(\d+)\n/);
      if (m) {
        clearTimeout(timer);
        resolve(Number(m[1]));
      }
    });
  });
  return { proc, base: `http://127.0.0.1:${port}` };
}

async function post(base, path, body) {
  const r = await fetch(base + path, { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify(body) });
  if (!r.ok) fail(`${path}: ${r.status} ${await r.text()}`);
  return r.json();
}

// At the test's 1280 px the page needs no horizontal scrolling and the side panel is wholly inside
// the window (the issue: it was clipped behind a horizontal scrollbar).
async function checkFits(page, panel) {
  const fit = await page.evaluate((id) => {
    const r = document.getElementById(id).getBoundingClientRect();
    const root = document.documentElement;
    return { right: r.right, left: r.left, width: root.clientWidth, scroll: root.scrollWidth };
  }, panel);
  check(fit.scroll <= fit.width && fit.left >= 0 && fit.right <= fit.width,
    `#${panel} fits the window (${fit.left.toFixed(0)}…${fit.right.toFixed(0)} of ${fit.width} px, page ${fit.scroll} px wide)`);
}

async function main() {
  const { proc, base } = await startServer();
  let browser;
  try {
    // story_1 with the plates in the cupboard: ~70 steps, long enough to watch it advance.
    const session = await post(base, '/v1/sessions', {
      environment: 'story_1_all_in_schrank',
      categories: ['Gedeck_Schrank_2', 'Spuelkorb_3'],
      robot: { adapter: 'sim', start: { x: -1.1, y: -0.34, theta: 1.92, pan: 0, tilt: -0.61 } },
      required_scenes: [{ categories: ['Gedeck_Schrank_2'], min_confidence: 0.85 }],
      seed: 1,
    });
    browser = await chromium.launch({
      executablePath: '/usr/bin/chromium',
      args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-background-networking', '--disable-component-update', '--no-first-run', '--enable-unsafe-swiftshader'],
    });
    const page = await browser.newPage({ viewport: { width: 1280, height: 800 } });
    const errors = [];
    const foreign = [];
    page.on('console', (m) => m.type() === 'error' && errors.push(m.text()));
    page.on('pageerror', (e) => errors.push(String(e)));
    page.on('request', (r) => !r.url().startsWith(base) && !r.url().startsWith('data:') && foreign.push(r.url()));

    await page.goto(`${base}/ui/?session=${session.id}`);
    await page.waitForFunction(() => document.querySelector('#status').textContent.includes('live'), null, { timeout: 15000 });
    await post(base, `/v1/sessions/${session.id}/run`, {});
    // The timeline advances while the session runs.
    await page.waitForFunction(() => document.querySelectorAll('#timeline span').length >= 3, null, { timeout: 30000 });
    const early = await page.$$eval('#timeline span', (s) => s.length);
    await page.waitForFunction((n) => document.querySelectorAll('#timeline span').length > n + 5, early, { timeout: 60000 });
    check(true, `the state timeline advances live (${early} → more transitions)`);
    await page.screenshot({ path: join(out, 'viewer-live.png') });
    await page.waitForFunction(() => document.querySelectorAll('#found-list li').length > 0, null, { timeout: 60000 });
    check(true, 'found objects appear in the list');
    await page.waitForFunction(() => document.querySelector('#outcome').textContent.startsWith('outcome:'), null, { timeout: 120000 });
    const outcome = await page.textContent('#outcome');
    check(/found_all_required_scenes|found_all_objects/.test(outcome), `the session's outcome is shown: ${outcome}`);
    const found = await page.$$eval('#found-list li', (l) => l.length);
    const stored = await (await fetch(`${base}/v1/sessions/${session.id}`)).json();
    check(found === stored.found_objects.length, `the list holds every found object (${found} of ${stored.found_objects.length})`);

    // The canvas is drawn: many colours, much of it not background.
    const pixels = await page.evaluate(() => {
      const c = document.querySelector('#top-down');
      const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
      const colours = new Set();
      let drawn = 0;
      for (let i = 0; i < d.length; i += 4) {
        colours.add((d[i] << 16) | (d[i + 1] << 8) | d[i + 2]);
        if (!(d[i] === 244 && d[i + 1] === 244 && d[i + 2] === 242)) ++drawn;
      }
      return { colours: colours.size, drawn: drawn / (d.length / 4) };
    });
    check(pixels.colours > 20 && pixels.drawn > 0.2, `the top-down view is drawn (${pixels.colours} colours, ${(pixels.drawn * 100).toFixed(0)} % non-background)`);
    // The cursor's world coordinates: x grows to the right, y upwards.
    const box = await page.$eval('#top-down', (c) => { const r = c.getBoundingClientRect(); return { x: r.x, y: r.y, w: r.width, h: r.height }; });
    const readAt = async (fx, fy) => {
      await page.mouse.move(box.x + box.w * fx, box.y + box.h * fy);
      const m = /x (-?[0-9.]+) m, y (-?[0-9.]+) m/.exec(await page.textContent('#cursor-xy'));
      return m ? [Number(m[1]), Number(m[2])] : null;
    };
    const c0 = await readAt(0.5, 0.5);
    const c1 = await readAt(0.75, 0.25);
    check(c0 && c1 && c1[0] > c0[0] + 0.5 && c1[1] > c0[1] + 0.5, `cursor coordinates follow the mouse (${c0} -> ${c1})`);
    await page.screenshot({ path: join(out, 'viewer-finished.png') });
    await checkFits(page, 'sessions-panel');

    // Replay: an early position shows an earlier state with fewer found objects.
    await page.$eval('#replay', (r) => {
      r.value = '12';
      r.dispatchEvent(new Event('input'));
    });
    await page.waitForFunction(() => document.querySelector('#replay-label').textContent.startsWith('12 /'));
    const replayFound = await page.$$eval('#found-list li', (l) => l.length);
    check(replayFound < found, `replay at event 12 shows fewer found objects (${replayFound} < ${found})`);
    // Keyboard: '.' steps the replay forward.
    await page.focus('#top-down');
    await page.keyboard.press('.');
    await page.waitForFunction(() => document.querySelector('#replay-label').textContent.startsWith('13 /'), null, { timeout: 5000 });
    check(true, 'the keyboard steps the replay');
    await page.click('#follow');

    // The 3D view renders beside the 2D one.
    await page.click('#toggle-3d');
    await page.waitForSelector('#view-3d canvas', { timeout: 15000 });
    await page.waitForTimeout(500);
    await page.screenshot({ path: join(out, 'viewer-3d.png') });
    check(!(await page.textContent('#view-3d')).includes('unavailable'), 'the 3D view starts (three.js from /ui/vendor)');

    // Playground: ground truth objects, recognize, predict, next best view.
    await page.click('#tab-playground');
    await page.waitForFunction(() => document.querySelectorAll('#pg-environment option').length > 0);
    // It opens on the demo world (a map to draw on), not on the alphabetically first (scene_a).
    check((await page.$eval('#pg-environment', (s) => s.value)) === 'story_1_all_in_schrank',
      `the playground opens on the demo world (${await page.$eval('#pg-environment', (s) => s.value)})`);
    await page.selectOption('#pg-environment', 'story_1');
    await page.waitForTimeout(200);
    await page.reload();
    await page.click('#tab-playground');
    await page.waitForFunction(() => document.querySelectorAll('#pg-environment option').length > 0);
    await page.waitForTimeout(200);
    check((await page.$eval('#pg-environment', (s) => s.value)) === 'story_1', 'and on the one used last after a reload');
    await page.selectOption('#pg-environment', 'story_1_all_in_schrank');
    await page.waitForTimeout(300);
    await page.click('#pg-from-truth');
    await page.click('#pg-recognize');
    await page.waitForFunction(() => document.querySelector('#pg-result').textContent.includes('instances'), null, { timeout: 20000 });
    const rec = JSON.parse(await page.textContent('#pg-result'));
    check(rec.instances.length > 0, `playground recognition finds instances (${rec.instances.length})`);
    // Predict from a part of the scene, then plan a view.
    await page.$eval('#pg-objects', (t) => {
      t.value = JSON.stringify(JSON.parse(t.value).slice(0, 2));
      t.dispatchEvent(new Event('change'));
    });
    await page.click('#pg-nbv');
    await page.waitForFunction(() => document.querySelector('#pg-result').textContent.includes('utility') || document.querySelector('#pg-error').textContent, null, { timeout: 30000 });
    const pgError = await page.textContent('#pg-error');
    check(pgError === '', `playground next best view answers (${pgError || 'ok'})`);
    // The chosen category's relation topology, drawn from its model's relations.
    await page.selectOption('#pg-categories', 'Gedeck_Schrank_2');
    await page.waitForFunction(() => document.querySelectorAll('#pg-topology line.relation').length > 0, null, { timeout: 10000 });
    const drawn = await page.$$eval('#pg-topology line.relation', (l) => l.length);
    const model = await page.evaluate(() => fetch('/v1/scene-categories/Gedeck_Schrank_2/model').then((r) => r.json()));
    check(drawn === model.relation_count, `the topology graph draws every relation of the model (${drawn} of ${model.relation_count})`);
    await page.screenshot({ path: join(out, 'viewer-playground.png') });
    await checkFits(page, 'playground-panel');

    // Drawing 10,000 predictions (measured, not asserted).
    const ms = await page.evaluate(async () => {
      const { TopDownView } = await import('./draw2d.js');
      const c = document.createElement('canvas');
      c.width = 760;
      c.height = 560;
      const v = new TopDownView(c);
      const points = [];
      const lines = [];
      let s = 1;
      const rnd = () => ((s = (s * 16807) % 2147483647) / 2147483647);
      for (let i = 0; i < 10000; ++i) {
        points.push([i % 5, rnd() * 6 - 3, rnd() * 6 - 3, 0.8, 5]);
        lines.push([[1, 0, 0], [0, 1, 0], [0, 0, 1]]);
      }
      const model = { path: [], views: [], found: {}, cloud: { types: ['a', 'b', 'c', 'd', 'e'], points, lines }, active: null };
      const t0 = performance.now();
      for (let k = 0; k < 10; ++k) v.draw({ bounds: { x0: -3, y0: -3, x1: 3, y1: 3 }, environment: null, model, options: { predictions: true, lines: true } });
      return (performance.now() - t0) / 10;
    });
    console.log(`# measured: 10,000 predictions with lines of sight drawn in ${ms.toFixed(1)} ms per frame`);

    // Labels that never overlap, a legend of the types, a round scale bar.
    const drawn2d = await page.evaluate(async () => {
      const { TopDownView, scaleBarMetres } = await import('./draw2d.js');
      const c = document.createElement('canvas');
      c.width = 760;
      c.height = 560;
      const v = new TopDownView(c);
      const at = (type, id, x) => ({ type, id, pose: { position: [x, 0.5, 0.8], orientation: [1, 0, 0, 0] } });
      const found = { a: at('Cup', '1', 0.5), b: at('PlateDeep', '1', 0.5), c: at('Smacks', '0', 0.51) };
      v.draw({ bounds: { x0: -3, y0: -3, x1: 3, y1: 3 }, environment: null, model: { path: [], views: [], found, cloud: null, active: null }, options: {} });
      const overlap = (a, b) => a.x < b.x + b.w && b.x < a.x + a.w && a.y < b.y + b.h && b.y < a.y + a.h;
      return {
        labels: v.labels.map((l) => l.text),
        overlaps: v.labels.some((a, i) => v.labels.some((b, j) => i < j && overlap(a, b))),
        legend: v.legend,
        bar: v.scaleBar,
        barPx: v.scaleBar * v.scale,
        rounds: [scaleBarMetres(1000), scaleBarMetres(90), scaleBarMetres(33)],
      };
    });
    check(drawn2d.labels.length === 3 && !drawn2d.overlaps, `found objects are labelled without overlaps (${drawn2d.labels.join(', ')})`);
    check(JSON.stringify(drawn2d.legend) === JSON.stringify(['Cup', 'PlateDeep', 'Smacks']), `a legend of the types (${drawn2d.legend})`);
    check([0.1, 0.2, 0.5, 1, 2, 5].includes(drawn2d.bar) && drawn2d.barPx > 40 && drawn2d.barPx < 250,
      `a round scale bar (${drawn2d.bar} m, ${drawn2d.barPx.toFixed(0)} px)`);
    check(JSON.stringify(drawn2d.rounds) === JSON.stringify([0.1, 1, 2]), `scale bars round to 1, 2, 5 (${drawn2d.rounds})`);

    check(foreign.length === 0, `no request leaves the server's origin (${foreign.slice(0, 3).join(', ')})`);
    check(errors.length === 0, `no console errors (${errors.slice(0, 3).join(' | ')})`);
  } finally {
    if (browser) await browser.close();
    proc.kill('SIGTERM');
  }
}

main().then(
  () => process.exit(0),
  (e) => {
    console.error('not ok -', e.message);
    process.exit(1);
  },
);
