// The web inspector (GET /) in a real headless Chromium (Debian's `chromium`), driven
// by playwright-core. `run.sh` starts the release server and passes its URL in
// KINSERVE_URL. Every number the page shows is compared with the API's own answer,
// fetched here with Node's fetch.
//
//   KINSERVE_URL=http://127.0.0.1:8080 node inspector.test.mjs

import assert from 'node:assert/strict';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { chromium } from 'playwright-core';

const BASE = process.env.KINSERVE_URL || 'http://127.0.0.1:8080';
const OUT = path.resolve(process.env.SCREENSHOT_DIR || 'target/browser');
const CHROMIUM = process.env.CHROMIUM || '/usr/bin/chromium';
const WAIT = { timeout: 15000 };

async function api(method, p, body) {
  const r = await fetch(BASE + p, {
    method,
    headers: body === undefined ? {} : { 'content-type': 'application/json' },
    body: body === undefined ? undefined : JSON.stringify(body),
  });
  const json = await r.json();
  assert.equal(r.status, 200, `${method} ${p}: ${JSON.stringify(json)}`);
  return json;
}

function near(got, want, tol, what) {
  assert.ok(Number.isFinite(got), `${what}: shown ${got}, not a number`);
  assert.ok(Math.abs(got - want) <= tol, `${what}: shown ${got}, the API says ${want} (tolerance ${tol})`);
}

let step = 'start';
function log(s) {
  step = s;
  console.log(`-- ${s}`);
}

const userDataDir = fs.mkdtempSync(path.join(os.tmpdir(), 'kinserve-chromium-'));
fs.mkdirSync(OUT, { recursive: true });
const context = await chromium.launchPersistentContext(userDataDir, {
  executablePath: CHROMIUM,
  headless: true,
  viewport: { width: 1480, height: 1000 },
  args: [
    '--headless',
    '--no-sandbox',
    '--disable-gpu',
    '--disable-quic',
    '--no-first-run',
    '--disable-background-networking',
    '--disable-component-update',
    '--disable-sync',
  ],
});
const page = context.pages()[0] || (await context.newPage());
const problems = [];
page.on('pageerror', (e) => problems.push(`page error: ${e.message}`));
page.on('console', (m) => {
  if (m.type() === 'error' && !expectErrors) problems.push(`console error: ${m.text()}`);
});
let expectErrors = false;
page.on('response', (r) => {
  if (r.status() >= 400 && !expectErrors) problems.push(`${r.status()} from ${r.request().method()} ${r.url()}`);
});
page.on('requestfailed', (r) => {
  if (!expectErrors) problems.push(`request failed: ${r.method()} ${r.url()}: ${r.failure()?.errorText}`);
});

// The page's state, as shown.
const poseShown = () =>
  page.$$eval('#pose tr', (trs) => trs.map((tr) => [...tr.cells].map((td) => Number(td.textContent))));
const waitForQ = (sel, q) =>
  page.waitForFunction(
    ([s, want]) => document.querySelector(s).dataset.q === want,
    [sel, JSON.stringify(q)],
    WAIT,
  );
async function setJoint(i, value) {
  const input = page.locator(`#qn-${i}`);
  await input.fill(String(value));
  await input.press('Enter');
}
const warningVisible = () => page.locator('#singular-warning').isVisible();

async function canvasStats(sel) {
  return page.$eval(sel, (c) => {
    const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
    const colours = new Set();
    let opaque = 0;
    let hash = 0;
    for (let i = 0; i < d.length; i += 4) {
      if (d[i + 3] > 0) opaque++;
      colours.add(((d[i] >> 3) << 10) | ((d[i + 1] >> 3) << 5) | (d[i + 2] >> 3));
      hash = (hash * 31 + d[i] + 7 * d[i + 1] + 13 * d[i + 2] + 17 * d[i + 3]) | 0;
    }
    return { colours: colours.size, opaque: opaque / (d.length / 4), hash };
  });
}
// Luminance of the heat map at (u, v) in [0, 1]² (v upwards).
const mapLuminance = (u, v) =>
  page.$eval(
    '#heatmap',
    (c, [u, v]) => {
      const [r, g, b] = c.getContext('2d').getImageData(Math.floor(u * c.width), Math.floor((1 - v) * c.height), 1, 1).data;
      return 0.2126 * r + 0.7152 * g + 0.0722 * b;
    },
    [u, v],
  );

try {
  log('the page loads with the robot list');
  const resp = await page.goto(BASE + '/');
  assert.equal(resp.status(), 200);
  assert.match(resp.headers()['content-type'], /^text\/html/);
  await page.waitForSelector('body[data-robot="ur5e"]', WAIT);
  const listed = (await api('GET', '/v1/robots')).robots.map((r) => r.name).sort();
  const options = await page.$$eval('#robot option', (os) => os.map((o) => o.value));
  assert.deepEqual(options, listed);
  assert.ok(options.includes('planar_2r') && options.includes('ur5e'), options.join(' '));
  const ur5e = await api('GET', '/v1/robots/ur5e');
  const frame = await page.inputValue('#frame');
  assert.equal(frame, ur5e.tips[0]);
  let q = ur5e.joints.map(() => 0);
  await waitForQ('#pose', q);
  assert.equal(await page.locator('#error').isVisible(), false, await page.locator('#error').textContent());
  const before = await page.locator('#pose').textContent();

  log('a slider moved with the keyboard updates the pose, which matches the API FK');
  const slider = page.locator('#q-1');
  await slider.focus();
  for (let k = 0; k < 40; k++) await slider.press('ArrowRight');
  const moved = Number(await slider.inputValue());
  assert.ok(moved > 0.1, `the slider moved to ${moved}`);
  q = q.map((v, i) => (i === 1 ? moved : v));
  await waitForQ('#pose', q);
  const after = await page.locator('#pose').textContent();
  assert.notEqual(after, before, 'the pose text did not change');
  const fk = await api('POST', '/v1/robots/ur5e/fk', { q, frames: [frame] });
  const shown = await poseShown();
  assert.equal(shown.length, 4);
  for (let r = 0; r < 4; r++)
    for (let c = 0; c < 4; c++) near(shown[r][c], fk.poses[0][r][c], 6e-7, `T[${r}][${c}]`);
  const posText = await page.locator('#position').textContent();
  const pos = posText.match(/-?\d+\.\d+/g).map(Number);
  for (let k = 0; k < 3; k++) near(pos[k], fk.poses[0][k][3], 6e-7, `position[${k}]`);

  log('the Jacobian table has the API rows, columns and numbers');
  const jac = await api('POST', '/v1/robots/ur5e/jacobian', { q, frame });
  const cols = await page.$$eval('#jacobian thead th', (ths) => ths.slice(1).map((t) => t.textContent));
  assert.deepEqual(cols, jac.columns);
  assert.deepEqual(jac.columns, ur5e.joints.map((j) => j.name));
  const rows = await page.$$eval('#jacobian tbody tr', (trs) =>
    trs.map((tr) => [tr.cells[0].textContent, ...[...tr.cells].slice(1).map((c) => Number(c.textContent))]),
  );
  assert.deepEqual(rows.map((r) => r[0]), ['wx', 'wy', 'wz', 'vx', 'vy', 'vz']);
  rows.forEach((r, i) => r.slice(1).forEach((x, j) => near(x, jac.jacobians[i][j], 6e-5, `J[${r[0]}][${j}]`)));
  const sing = await api('POST', '/v1/robots/ur5e/singularity', { q, frame, threshold: 0.01 });
  const manipText = await page.locator('#singularity tr', { hasText: 'manipulability' }).locator('td').textContent();
  near(Number(manipText), sing.manipulability, 1e-4 * Math.abs(sing.manipulability) + 1e-12, 'manipulability');
  assert.equal(await warningVisible(), sing.singular);

  log('the 3D view is drawn and rotates with a mouse drag');
  const v0 = await canvasStats('#view');
  assert.ok(v0.colours >= 6, `3D view: ${v0.colours} colours`);
  const box = await page.locator('#view').boundingBox();
  await page.mouse.move(box.x + box.width / 2, box.y + box.height / 2);
  await page.mouse.down();
  await page.mouse.move(box.x + box.width / 2 + 120, box.y + box.height / 2 + 30, { steps: 8 });
  await page.mouse.up();
  await page.waitForTimeout(100);
  const v1 = await canvasStats('#view');
  assert.notEqual(v1.hash, v0.hash, 'the 3D view did not change when dragged');
  await page.waitForSelector('#heatmap[data-ready="1"]', WAIT);
  await page.screenshot({ path: path.join(OUT, 'inspector-ur5e.png'), fullPage: true });

  log('an API failure is shown on the page');
  expectErrors = true;
  await page.route('**/compute', (route) => route.abort());
  await setJoint(0, 0.5);
  await page.waitForSelector('#error:not([hidden])', WAIT);
  assert.match(await page.locator('#error').textContent(), /compute/);
  await page.unroute('**/compute');
  await setJoint(0, 0.6);
  q = q.map((v, i) => (i === 0 ? 0.6 : v));
  await waitForQ('#pose', q);
  await page.waitForSelector('#error', { ...WAIT, state: 'hidden' });
  expectErrors = false;

  log('planar_2r: q2 = 1 is regular, q2 = 0 shows the near-singular warning');
  await page.selectOption('#robot', 'planar_2r');
  await page.waitForSelector('body[data-robot="planar_2r"]', WAIT);
  const analysed = await page.$$eval('#rows input:checked', (cs) => cs.map((c) => c.value));
  assert.deepEqual(analysed, ['vx', 'vy']);
  await setJoint(0, 0.4);
  await setJoint(1, 1);
  await waitForQ('#singularity', [0.4, 1]);
  assert.equal(await warningVisible(), false, 'warning shown at q2 = 1');
  await setJoint(1, 0);
  await waitForQ('#singularity', [0.4, 0]);
  const api2r = await api('POST', '/v1/robots/planar_2r/singularity', { q: [0.4, 0], rows: ['vx', 'vy'], threshold: 0.01 });
  assert.equal(api2r.singular, true);
  assert.equal(await warningVisible(), true, 'no warning at q2 = 0');
  assert.match(await page.locator('#singular-warning').textContent(), /Near-singular/);
  await page.waitForSelector('#heatmap[data-ready="1"]', WAIT);
  await page.screenshot({ path: path.join(OUT, 'inspector-planar_2r-singular.png'), fullPage: true });
  await setJoint(1, 1);
  await waitForQ('#singularity', [0.4, 1]);
  assert.equal(await warningVisible(), false, 'warning still shown at q2 = 1');
  const fk2 = await api('POST', '/v1/robots/planar_2r/fk', { q: [0.4, 1], frames: [await page.inputValue('#frame')] });
  const shown2 = await poseShown();
  near(shown2[0][3], fk2.poses[0][0][3], 6e-7, 'planar_2r x');
  near(shown2[1][3], fk2.poses[0][1][3], 6e-7, 'planar_2r y');

  log('the singularity map is drawn, dark at q2 ≈ 0 and bright at q2 = π/2');
  await page.waitForSelector('#heatmap[data-ready="1"]', WAIT);
  const map = await canvasStats('#heatmap');
  assert.ok(map.opaque > 0.99, `heat map: ${(100 * map.opaque).toFixed(1)} % drawn`);
  assert.ok(map.colours >= 12, `heat map: only ${map.colours} colours`);
  assert.deepEqual([await page.inputValue('#map-x'), await page.inputValue('#map-y')], ['0', '1']);
  // q2 ∈ [-π, π] upwards: v = 0.5 is q2 ≈ 0 (w = a1·a2·|sin q2| ≈ 0), v = 0.75 is π/2.
  const dark = await mapLuminance(0.1, 0.5);
  const bright = await mapLuminance(0.1, 0.75);
  assert.ok(bright > dark + 100, `heat map luminance at q2 = π/2: ${bright}, at q2 ≈ 0: ${dark}`);
  await page.screenshot({ path: path.join(OUT, 'inspector-planar_2r.png'), fullPage: true });

  log('panda: another frame, other map joints, a click on the map');
  await page.selectOption('#robot', 'panda');
  await page.waitForSelector('body[data-robot="panda"]', WAIT);
  const panda = await api('GET', '/v1/robots/panda');
  const link4 = panda.frames.find((f) => f === 'panda_link4');
  assert.ok(link4, panda.frames.join(' '));
  await page.selectOption('#frame', link4);
  await page.waitForSelector(`#pose[data-frame="${link4}"]`, WAIT);
  await page.selectOption('#map-x', '0');
  await page.selectOption('#map-y', '3');
  await page.waitForSelector('#heatmap[data-ready="1"][data-robot="panda"]', WAIT);
  await page.check('#map-log');
  const hm = await page.locator('#heatmap').boundingBox();
  await page.locator('#heatmap').click({ position: { x: 0.25 * hm.width, y: 0.4 * hm.height } });
  await page.waitForFunction(
    () => JSON.parse(document.querySelector('#pose').dataset.q)[0] !== 0,
    null,
    WAIT,
  );
  const qPanda = JSON.parse(await page.$eval('#pose', (t) => t.dataset.q));
  assert.equal(qPanda.length, panda.dof);
  const [lo0, hi0] = [panda.joints[0].lower, panda.joints[0].upper];
  near(qPanda[0], lo0 + 0.25 * (hi0 - lo0), 0.02 * (hi0 - lo0), 'q1 after the click');
  const [lo3, hi3] = [panda.joints[3].lower, panda.joints[3].upper];
  near(qPanda[3], lo3 + 0.6 * (hi3 - lo3), 0.02 * (hi3 - lo3), 'q4 after the click');
  const fkPanda = await api('POST', '/v1/robots/panda/fk', { q: qPanda, frames: [link4] });
  const shownPanda = await poseShown();
  for (let r = 0; r < 3; r++)
    for (let c = 0; c < 4; c++) near(shownPanda[r][c], fkPanda.poses[0][r][c], 6e-7, `panda T[${r}][${c}]`);

  log('every robot loads without an error');
  for (const name of listed) {
    await page.selectOption('#robot', name);
    await page.waitForSelector(`body[data-robot="${name}"]`, WAIT);
    await page.waitForSelector(`#pose[data-robot="${name}"]`, WAIT);
    await page.waitForSelector(`#heatmap[data-ready="1"][data-robot="${name}"]`, WAIT);
    assert.equal(await page.locator('#error').isVisible(), false, `${name}: ${await page.locator('#error').textContent()}`);
  }
  await page.selectOption('#robot', 'dual_arm');
  await page.waitForSelector('#heatmap[data-ready="1"]', WAIT);
  await page.screenshot({ path: path.join(OUT, 'inspector-dual_arm.png'), fullPage: true });

  assert.deepEqual(problems, []);
  console.log(`ok: the inspector passed; screenshots in ${OUT}`);
} catch (e) {
  console.error(`FAILED at step "${step}": ${e.stack || e}`);
  if (problems.length) console.error(problems.join('\n'));
  try {
    await page.screenshot({ path: path.join(OUT, 'failure.png'), fullPage: true });
    console.error(`screenshot: ${path.join(OUT, 'failure.png')}`);
  } catch (_) {
    // the page may be gone
  }
  process.exitCode = 1;
} finally {
  await context.close();
  fs.rmSync(userDataDir, { recursive: true, force: true });
}
