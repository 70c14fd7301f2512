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

// Unit quaternion [w, x, y, z] of a 4×4 pose's rotation.
function quaternionOf(T) {
  const [[a, b, c], [d, e, f], [g, h, i]] = T;
  const w = Math.sqrt(Math.max(0, 1 + a + e + i)) / 2;
  const x = Math.sqrt(Math.max(0, 1 + a - e - i)) / 2 * Math.sign(h - f || 1);
  const y = Math.sqrt(Math.max(0, 1 - a + e - i)) / 2 * Math.sign(c - g || 1);
  const z = Math.sqrt(Math.max(0, 1 - a - e + i)) / 2 * Math.sign(d - b || 1);
  const n = Math.hypot(w, x, y, z);
  return [w / n, x / n, y / n, z / n];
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
  await page.waitForSelector('#pose[data-robot="ur5e"]', WAIT);
  await page.waitForSelector('#singularity[data-q]', WAIT);
  let q = JSON.parse(await page.$eval('#pose', (t) => t.dataset.q));
  assert.equal(await page.locator('#error').isVisible(), false, await page.locator('#error').textContent());
  const before = await page.locator('#pose').textContent();

  log('it opens on a home pose inside the limits that is not singular');
  assert.equal(q.length, ur5e.dof);
  assert.ok(q.some((v) => Math.abs(v) > 0.1), `the home pose ${JSON.stringify(q)} is the zero pose`);
  q.forEach((v, i) => assert.ok(v >= ur5e.joints[i].lower && v <= ur5e.joints[i].upper, `q${i + 1} = ${v} outside the limits`));
  await waitForQ('#singularity', q);
  const rowsShown = await page.$$eval('#rows input:checked', (cs) => cs.map((c) => c.value));
  const home = await api('POST', '/v1/robots/ur5e/singularity', { q, frame, rows: rowsShown, threshold: 0.01 });
  assert.equal(home.singular, false, `the home pose is singular: ${JSON.stringify(home.singular_values)}`);
  assert.equal(await warningVisible(), false, 'the singular warning is shown on the first visit');
  await page.waitForSelector('#heatmap[data-ready="1"]', WAIT);

  log('the layout: no horizontal scroll, no large empty area, the colour bar labels visible');
  for (const width of [1280, 1400, 1600, 1920]) {
    await page.setViewportSize({ width, height: 1000 });
    await page.waitForTimeout(250);
    const L = await page.evaluate(() => {
      const de = document.documentElement;
      const rect = (el) => el.getBoundingClientRect().toJSON();
      const c = document.getElementById('colorbar');
      const panels = [...document.querySelectorAll('.panel')].map(rect);
      return {
        scrollWidth: de.scrollWidth, clientWidth: de.clientWidth,
        right: Math.max(...panels.map((r) => r.right)),
        labels: JSON.parse(c.dataset.labels || '[]'), cw: c.width, ch: c.height,
        bar: rect(c), row: rect(document.getElementById('map-row')), panel: rect(document.getElementById('map-panel')),
        heat: rect(document.getElementById('heatmap')),
      };
    });
    assert.ok(L.scrollWidth <= L.clientWidth, `${width} px: scrolls sideways (${L.scrollWidth} > ${L.clientWidth})`);
    assert.ok(L.right >= 0.95 * L.clientWidth, `${width} px: the panels end at ${L.right} of ${L.clientWidth} px`);
    assert.equal(L.labels.length, 3, `${width} px: colour bar labels ${JSON.stringify(L.labels)}`);
    for (const [x0, y0, x1, y1] of L.labels)
      assert.ok(x0 >= 0 && y0 >= 0 && x1 <= L.cw && y1 <= L.ch, `${width} px: a colour bar label [${x0}, ${y0}, ${x1}, ${y1}] outside its ${L.cw}×${L.ch} canvas`);
    for (const [name, r] of [['colour bar', L.bar], ['heat map', L.heat]])
      assert.ok(r.left >= L.panel.left && r.right <= L.panel.right && r.top >= L.panel.top && r.bottom <= L.panel.bottom,
        `${width} px: the ${name} ${JSON.stringify(r)} is not inside its panel ${JSON.stringify(L.panel)}`);
    await page.screenshot({ path: path.join(OUT, `inspector-ur5e-${width}.png`), fullPage: true });
  }
  await page.setViewportSize({ width: 1480, height: 1000 });
  await page.waitForTimeout(250);

  log('a slider moved with the keyboard updates the pose, which matches the API FK');
  const slider = page.locator('#q-1');
  await slider.focus();
  for (let k = 0; k < 40; k++) await slider.press('ArrowRight');
  const moved = Number(await slider.inputValue());
  assert.ok(Math.abs(moved - q[1]) > 0.1, `the slider moved from ${q[1]} to ${moved}`);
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

  log('the statics panel has the gravity torque, the load ratios and the payload capacity of the API');
  await waitForQ('#statics', q);
  const st = await api('POST', '/v1/robots/ur5e/static-torque', {
    q, gravity: true, effort_limits: true, payload_capacity: { frame },
  });
  const srows = await page.$$eval('#statics tbody tr', (trs) =>
    trs.map((tr) => [tr.cells[0].textContent, Number(tr.cells[1].textContent), tr.cells[3].textContent]),
  );
  assert.deepEqual(srows.map((r) => r[0]), ur5e.joints.map((j) => j.name));
  srows.forEach((r, i) => {
    near(r[1], st.torque[i], 1e-3 * Math.abs(st.torque[i]) + 1e-3, `τ_g[${i}]`);
    near(parseFloat(r[2]), 100 * st.load_ratio[i], 0.051, `load[${i}] %`);
  });
  const sinfo = await page.locator('#statics-info').textContent();
  assert.ok(sinfo.includes(`(${st.limiting_joint})`), sinfo);
  assert.ok(sinfo.includes(`bounded by ${st.capacity_joint}`), sinfo);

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

  log('IK: the default target is the current pose; a reachable target converges and applies');
  const inputNum = async (id) => Number(await page.inputValue(id));
  const fkNow = await api('POST', '/v1/robots/ur5e/fk', { q, frames: [frame] });
  for (const [k, id] of ['#ik-x', '#ik-y', '#ik-z'].entries()) near(await inputNum(id), fkNow.poses[0][k][3], 1e-8, `default target ${id}`);
  const qGoal = q.map((v, i) => v + [0.3, -0.25, 0.35, 0.2, -0.3, 0.4][i]);
  const T = (await api('POST', '/v1/robots/ur5e/fk', { q: qGoal, frames: [frame] })).poses[0];
  await page.selectOption('#ik-orient', 'quat');
  const quat = quaternionOf(T);
  const fills = [['#ik-x', T[0][3]], ['#ik-y', T[1][3]], ['#ik-z', T[2][3]], ['#ik-qw', quat[0]], ['#ik-qx', quat[1]], ['#ik-qy', quat[2]], ['#ik-qz', quat[3]]];
  for (const [id, v] of fills) await page.fill(id, String(v));
  await page.click('#ik-solve');
  await page.waitForSelector('#ik-status[data-converged="true"]', WAIT);
  assert.match(await page.locator('#ik-status').textContent(), /converged/);
  assert.doesNotMatch(await page.locator('#ik-status').textContent(), /not converged/);
  const perr = Number(await page.locator('#ik-perr').textContent());
  const oerr = Number(await page.locator('#ik-oerr').textContent());
  assert.ok(Number.isFinite(perr) && perr <= 1e-6, `position error ${perr}`);
  assert.ok(Number.isFinite(oerr) && oerr <= 1e-6, `orientation error ${oerr}`);
  const qIk = JSON.parse(await page.$eval('#ik-result', (t) => t.dataset.q));
  await page.click('#ik-apply');
  await page.waitForFunction(
    (want) => {
      const got = JSON.parse(document.querySelector('#pose').dataset.q);
      return got.length === want.length && got.every((v, i) => Math.abs(Math.sin((v - want[i]) / 2)) < 1e-9);
    },
    qIk,
    WAIT,
  );
  q = JSON.parse(await page.$eval('#pose', (t) => t.dataset.q));
  const shownIk = await poseShown();
  for (let r = 0; r < 3; r++)
    for (let c = 0; c < 4; c++) near(shownIk[r][c], T[r][c], 2e-6, `pose after IK T[${r}][${c}]`);
  const sliderQ = await Promise.all(q.map((_, i) => page.inputValue(`#q-${i}`).then(Number)));
  sliderQ.forEach((v, i) => near(v, q[i], 0.02, `slider ${i + 1} after IK`));

  log('IK: an unreachable target (x = 5 m) is not converged');
  await page.fill('#ik-x', '5');
  await page.click('#ik-solve');
  await page.waitForSelector('#ik-status[data-converged="false"]', WAIT);
  assert.match(await page.locator('#ik-status').textContent(), /not converged/);
  assert.ok(Number(await page.locator('#ik-perr').textContent()) > 1e-3);
  assert.equal(await page.locator('#ik-apply').isDisabled(), true);

  log('IK: the target point dragged in the 3D view moves the target and solves');
  await page.click('#ik-from-pose');
  const x0 = [await inputNum('#ik-x'), await inputNum('#ik-y'), await inputNum('#ik-z')];
  const [tx, ty] = JSON.parse(await page.$eval('#view', (c) => c.dataset.target));
  const vb = await page.locator('#view').boundingBox();
  await page.mouse.move(vb.x + tx, vb.y + ty);
  await page.mouse.down();
  await page.mouse.move(vb.x + tx + 30, vb.y + ty - 20, { steps: 6 });
  await page.mouse.up();
  await page.waitForSelector('#ik-status[data-converged="true"], #ik-status[data-converged="false"]', WAIT);
  const x1 = [await inputNum('#ik-x'), await inputNum('#ik-y'), await inputNum('#ik-z')];
  assert.ok(Math.hypot(...x1.map((v, k) => v - x0[k])) > 0.005, `the target did not move: ${x0} → ${x1}`);
  await page.screenshot({ path: path.join(OUT, 'inspector-ur5e-ik.png'), fullPage: true });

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

  log('planar_2r: position-only IK (checked by default for a 2-joint frame) converges');
  assert.equal(await page.isChecked('#ik-posonly'), true);
  const T2 = (await api('POST', '/v1/robots/planar_2r/fk', { q: [0.9, 0.6], frames: [await page.inputValue('#frame')] })).poses[0];
  await page.fill('#ik-x', String(T2[0][3]));
  await page.fill('#ik-y', String(T2[1][3]));
  await page.click('#ik-solve');
  await page.waitForSelector('#ik-status[data-converged="true"]', WAIT);
  assert.match(await page.locator('#ik-status').textContent(), /vx vy vz/);
  assert.ok(Number(await page.locator('#ik-perr').textContent()) <= 1e-6);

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
    assert.equal(await warningVisible(), false, `${name} opens on a near-singular pose`);
    const qHome = JSON.parse(await page.$eval('#pose', (t) => t.dataset.q));
    const desc = await api('GET', `/v1/robots/${name}`);
    qHome.forEach((v, i) => {
      const j = desc.joints[i];
      if (j.lower !== null && j.upper !== null) assert.ok(v >= j.lower && v <= j.upper, `${name}: home q${i + 1} = ${v} outside the limits`);
    });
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
