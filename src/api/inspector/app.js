// kinserve web inspector: plain JavaScript over the public HTTP API, no libraries.
//
//   GET  /v1/robots                       the robot list
//   GET  /v1/robots/{robot}               joints (q order, limits), frames, tips
//   POST /v1/robots/{robot}/fk            once per robot: which joints move which frame
//                                         (one batched request), to draw the links
//   POST /v1/robots/{robot}/compute       per slider change: poses of every frame, the
//                                         Jacobian and the singularity analysis
//   POST /v1/robots/{robot}/singularity   the singularity map: one batched request
'use strict';

(function () {
  const $ = (id) => document.getElementById(id);
  const ROW_NAMES = ['wx', 'wy', 'wz', 'vx', 'vy', 'vz'];

  const state = {
    robot: null, // name
    desc: null, // GET /v1/robots/{robot}
    q: [],
    lo: [],
    hi: [],
    frame: null,
    rows: ROW_NAMES.slice(),
    parents: [], // drawing tree: parent frame index (or -1) of every frame
    extent: 1, // size of the robot (m), for axis lengths and the view
    center: [0, 0, 0],
    ellScale: 1,
    wRef: 0, // manipulability at a generic q (the map's colour scale)
    genericQ: [],
    moved: [], // per frame: the q columns that move it
    last: null, // {q, res} of the last compute answer
    view: { yaw: -0.9, pitch: 0.45, zoom: 1 },
    map: null, // {key, n, ix, iy, m, singular, max, min}
    generation: 0, // bumped when the robot changes, to drop stale answers
    ready: false, // the robot, q, frame and rows are consistent
    home: [], // the opening configuration of the robot
    // the IK target; it follows the current pose until edited (typed or dragged)
    ik: { key: null, follow: true, p: [0, 0, 0], R: [[1, 0, 0], [0, 1, 0], [0, 0, 1]], result: null },
  };

  // ---------- errors ----------

  const errors = new Map();
  function setError(source, message) {
    if (message) errors.set(source, message);
    else errors.delete(source);
    const box = $('error');
    box.textContent = [...errors.values()].join('\n');
    box.hidden = errors.size === 0;
  }

  // ---------- the API ----------

  async function api(method, path, body) {
    const opts = { method, headers: {} };
    if (body !== undefined) {
      opts.headers['content-type'] = 'application/json';
      opts.body = JSON.stringify(body);
    }
    let r;
    try {
      r = await fetch(path, opts);
    } catch (e) {
      throw new Error(`${method} ${path}: ${e.message} (is the server running?)`);
    }
    const text = await r.text();
    let json = null;
    try {
      json = JSON.parse(text);
    } catch (_) {
      json = null;
    }
    if (!r.ok) {
      const detail = json && json.error ? `${json.error.code}: ${json.error.message}` : text.slice(0, 300);
      throw new Error(`${method} ${path} → ${r.status}: ${detail}`);
    }
    if (json === null) throw new Error(`${method} ${path}: the answer is not JSON`);
    return json;
  }
  const robotPath = (suffix, name = state.robot) => `/v1/robots/${encodeURIComponent(name)}${suffix}`;

  // ---------- small linear algebra ----------

  const fmt = (x, d) => {
    if (x === null || x === undefined) return '∞';
    const s = Number(x).toFixed(d);
    return s === '-' + (0).toFixed(d) ? (0).toFixed(d) : s;
  };
  const fmtSci = (x) => {
    if (x === null || x === undefined) return '∞';
    if (x === 0) return '0';
    const a = Math.abs(x);
    return a >= 1e-3 && a < 1e4 ? x.toPrecision(5) : x.toExponential(3);
  };
  const vec = (v, d) => '[' + v.map((x) => fmt(x, d)).join(', ') + ']';

  // Unit quaternion [w, x, y, z] (w ≥ 0) of a rotation matrix (rows first).
  function quaternion(R) {
    const t = R[0][0] + R[1][1] + R[2][2];
    let w, x, y, z;
    if (t > 0) {
      const s = 2 * Math.sqrt(1 + t);
      w = s / 4; x = (R[2][1] - R[1][2]) / s; y = (R[0][2] - R[2][0]) / s; z = (R[1][0] - R[0][1]) / s;
    } else if (R[0][0] > R[1][1] && R[0][0] > R[2][2]) {
      const s = 2 * Math.sqrt(1 + R[0][0] - R[1][1] - R[2][2]);
      w = (R[2][1] - R[1][2]) / s; x = s / 4; y = (R[0][1] + R[1][0]) / s; z = (R[0][2] + R[2][0]) / s;
    } else if (R[1][1] > R[2][2]) {
      const s = 2 * Math.sqrt(1 + R[1][1] - R[0][0] - R[2][2]);
      w = (R[0][2] - R[2][0]) / s; x = (R[0][1] + R[1][0]) / s; y = s / 4; z = (R[1][2] + R[2][1]) / s;
    } else {
      const s = 2 * Math.sqrt(1 + R[2][2] - R[0][0] - R[1][1]);
      w = (R[1][0] - R[0][1]) / s; x = (R[0][2] + R[2][0]) / s; y = (R[1][2] + R[2][1]) / s; z = s / 4;
    }
    const n = Math.hypot(w, x, y, z) * (w < 0 ? -1 : 1);
    return [w / n, x / n, y / n, z / n];
  }

  // Eigen-decomposition of a symmetric 3×3 matrix (cyclic Jacobi): values descending,
  // vectors[i] the unit eigenvector of values[i].
  function symEig3(A) {
    const a = A.map((r) => r.slice());
    const V = [[1, 0, 0], [0, 1, 0], [0, 0, 1]];
    for (let sweep = 0; sweep < 50; sweep++) {
      const off = a[0][1] ** 2 + a[0][2] ** 2 + a[1][2] ** 2;
      if (off < 1e-30 * (a[0][0] ** 2 + a[1][1] ** 2 + a[2][2] ** 2 + 1e-300)) break;
      for (const [p, q] of [[0, 1], [0, 2], [1, 2]]) {
        if (Math.abs(a[p][q]) < 1e-300) continue;
        const theta = (a[q][q] - a[p][p]) / (2 * a[p][q]);
        const t = Math.sign(theta || 1) / (Math.abs(theta) + Math.sqrt(theta * theta + 1));
        const c = 1 / Math.sqrt(t * t + 1);
        const s = t * c;
        for (let k = 0; k < 3; k++) {
          const akp = a[k][p], akq = a[k][q];
          a[k][p] = c * akp - s * akq;
          a[k][q] = s * akp + c * akq;
        }
        for (let k = 0; k < 3; k++) {
          const apk = a[p][k], aqk = a[q][k];
          a[p][k] = c * apk - s * aqk;
          a[q][k] = s * apk + c * aqk;
        }
        for (let k = 0; k < 3; k++) {
          const vkp = V[k][p], vkq = V[k][q];
          V[k][p] = c * vkp - s * vkq;
          V[k][q] = s * vkp + c * vkq;
        }
      }
    }
    const order = [0, 1, 2].sort((i, j) => a[j][j] - a[i][i]);
    return {
      values: order.map((i) => Math.max(0, a[i][i])),
      vectors: order.map((i) => [V[0][i], V[1][i], V[2][i]]),
    };
  }

  // ---------- robot loading ----------

  function jointRange(j) {
    const lo = j.lower, hi = j.upper;
    if (lo !== null && hi !== null && hi > lo) {
      // Very wide limits (e.g. ±1e9) are not useful on a slider.
      const cap = j.type === 'prismatic' ? 2 : 2 * Math.PI;
      return [Math.max(lo, -cap), Math.min(hi, cap)];
    }
    return j.type === 'prismatic' ? [-1, 1] : [-Math.PI, Math.PI];
  }

  async function loadRobots() {
    try {
      const list = await api('GET', '/v1/robots');
      const sel = $('robot');
      sel.textContent = '';
      const names = list.robots.map((r) => r.name).sort();
      for (const name of names) sel.add(new Option(name, name));
      const wanted = new URLSearchParams(location.hash.slice(1)).get('robot');
      const pick = [wanted, 'ur5e', 'panda', names[0]].find((n) => n && names.includes(n));
      if (pick === undefined) {
        setError('robots', 'no robots are cached on this server');
        return;
      }
      sel.value = pick;
      setError('robots', null);
      await selectRobot(pick);
    } catch (e) {
      setError('robots', e.message);
    }
  }

  async function selectRobot(name) {
    const gen = ++state.generation;
    // No compute or map request until the robot, its q and its frame are all set.
    state.ready = false;
    state.last = null;
    state.map = null;
    document.body.dataset.robot = '';
    $('heatmap').dataset.ready = '';
    try {
      const desc = await api('GET', robotPath('', name));
      if (gen !== state.generation) return;
      // One slider per entry of q: a ball joint's quaternion (a floating base) is not
      // one value, so such robots are served by the API but not drawn here yet.
      if (desc.nq !== undefined && desc.nq !== desc.nv) {
        throw new Error(`robot \`${name}\` has a floating base or ball joint (nq = ${desc.nq}, nv = ${desc.nv}): ` +
          'the inspector does not draw those yet; use the HTTP or gRPC API');
      }
      state.robot = name;
      state.desc = desc;
      const ranges = desc.joints.map(jointRange);
      state.lo = ranges.map((r) => r[0]);
      state.hi = ranges.map((r) => r[1]);
      state.q = ranges.map(([lo, hi]) => Math.min(hi, Math.max(lo, 0)));
      const tips = desc.tips.length <= 3 ? desc.tips.join(', ') : `${desc.tips.length}`;
      $('robot-info').textContent = `${desc.dof} DOF · ${desc.frames.length} frames · tips ${tips} · ${desc.format}`;
      buildSliders();
      await analyseStructure(gen);
      if (gen !== state.generation) return;
      buildFrameSelect();
      buildMapSelects();
      await chooseDefaultRows(gen);
      if (gen !== state.generation) return;
      await chooseHome(gen);
      if (gen !== state.generation) return;
      state.home.forEach((v, i) => setQ(i, v, 'home'));
      resetIk();
      setError('robot', null);
      state.ready = true;
      document.body.dataset.robot = name;
      resetView();
      scheduleUpdate();
      scheduleMap(0);
    } catch (e) {
      if (gen === state.generation) setError('robot', e.message);
    }
  }

  function buildSliders() {
    const box = $('joints');
    box.textContent = '';
    state.desc.joints.forEach((j, i) => {
      const div = document.createElement('div');
      div.className = 'joint';
      const label = document.createElement('label');
      label.htmlFor = `q-${i}`;
      const unit = j.type === 'prismatic' ? 'm' : 'rad';
      label.append(`${i + 1}. ${j.name} `);
      const info = document.createElement('span');
      info.className = 'muted';
      info.textContent = `${j.type}, [${fmt(state.lo[i], 3)}, ${fmt(state.hi[i], 3)}] ${unit}`;
      label.append(info);
      const range = document.createElement('input');
      range.type = 'range';
      range.id = `q-${i}`;
      range.dataset.joint = j.name;
      range.min = state.lo[i];
      range.max = state.hi[i];
      range.step = (state.hi[i] - state.lo[i]) / 1000;
      range.value = state.q[i];
      const num = document.createElement('input');
      num.type = 'number';
      num.id = `qn-${i}`;
      num.step = 'any';
      num.min = state.lo[i];
      num.max = state.hi[i];
      num.value = fmt(state.q[i], 4);
      num.setAttribute('aria-label', `${j.name} value`);
      range.addEventListener('input', () => {
        setQ(i, Number(range.value), 'range');
      });
      range.addEventListener('change', () => mapAfterJoint(i));
      num.addEventListener('change', () => {
        const v = Number(num.value);
        if (!Number.isFinite(v)) {
          setError('input', `${j.name}: not a number`);
          return;
        }
        setError('input', null);
        setQ(i, Math.min(state.hi[i], Math.max(state.lo[i], v)), 'number');
        mapAfterJoint(i);
      });
      div.append(label, range, num);
      box.append(div);
    });
  }

  function setQ(i, v, from) {
    state.q[i] = v;
    if (from !== 'range') $(`q-${i}`).value = v;
    if (from !== 'number') $(`qn-${i}`).value = fmt(v, 4);
    scheduleUpdate();
  }

  // The default frame: the tip moved by the most revolute joints (then by the fewest
  // prismatic ones, e.g. a tool point rather than a gripper finger).
  function buildFrameSelect() {
    const d = state.desc;
    const sel = $('frame');
    sel.textContent = '';
    for (const f of d.frames) sel.add(new Option(f, f));
    const score = (name) => {
      const set = state.moved[d.frames.indexOf(name)] || [];
      const pris = set.filter((j) => d.joints[j].type === 'prismatic').length;
      return [set.length - pris, -pris];
    };
    let best = d.tips[0] || d.frames[d.frames.length - 1];
    for (const t of d.tips) {
      const [a, b] = score(t), [c, e] = score(best);
      if (a > c || (a === c && b > e)) best = t;
    }
    state.frame = best;
    sel.value = best;
  }

  // The map's default joints: the second and third joint moving the chosen frame
  // (shoulder and elbow of an arm), else the first two.
  function buildMapSelects() {
    const set = state.moved[state.desc.frames.indexOf(state.frame)] || [];
    const all = state.desc.joints.map((_, i) => i);
    const js = set.length >= 2 ? set : all;
    const [dx, dy] = js.length >= 3 ? [js[1], js[2]] : js.length === 2 ? [js[0], js[1]] : [0, 0];
    for (const [id, d] of [['map-x', dx], ['map-y', dy]]) {
      const sel = $(id);
      sel.textContent = '';
      state.desc.joints.forEach((j, i) => sel.add(new Option(j.name, String(i))));
      sel.value = String(d);
    }
  }

  // The home pose the page opens on: the first of a few candidates (the vendor's usual
  // home for the arms known by name, the zero pose, a bent pose, the generic q) that is
  // not near-singular on the analysed rows, by one batched singularity request; else
  // the best conditioned of them. Every candidate is clamped into the slider ranges.
  const NAMED_HOMES = [
    [/^ur\d/i, [0, -1.57, 1.57, -1.57, -1.57, 0]],
    [/panda|franka/i, [0, -0.785, 0, -2.356, 0, 1.571, 0.785]],
    [/iiwa/i, [0, 0.5, 0, -1.2, 0, 1.0, 0]],
    [/puma/i, [0, -0.6, 0.8, 0, 0.7, 0]],
  ];
  async function chooseHome(gen) {
    const n = state.desc.dof;
    const clamp = (q) => q.map((v, i) => Math.min(state.hi[i], Math.max(state.lo[i], v)));
    const cands = [];
    for (const [re, q] of NAMED_HOMES) if (re.test(state.robot) && q.length === n) cands.push(q);
    cands.push(new Array(n).fill(0));
    cands.push(state.desc.joints.map((j, i) => (j.type === 'prismatic' ? 0.5 * (state.lo[i] + state.hi[i]) : [0.3, -0.8, 1.2, -0.9, 0.7, 0.5][i % 6])));
    cands.push(state.genericQ.slice());
    const qs = cands.map(clamp);
    state.home = qs[0];
    if (n === 0) return;
    const res = await api('POST', robotPath('/singularity'), { q: qs, frame: state.frame, rows: state.rows, threshold: threshold() });
    if (gen !== state.generation) return;
    const ratio = (k) => {
      const sv = res.singular_values[k];
      return sv.length && sv[0] > 0 ? sv[sv.length - 1] / sv[0] : 0;
    };
    let pick = res.singular.findIndex((x) => !x);
    if (pick < 0) pick = qs.map((_, k) => k).sort((a, b) => ratio(b) - ratio(a))[0];
    state.home = qs[pick];
  }

  // Which q columns move which frame, from one batched FK request (q and q + δ·e_j
  // for every joint j), and from that the tree to draw: every frame hangs from the
  // closest frame before it (frames are in depth-first order) that is moved by a
  // subset of its joints and is not a tip. Also the robot's size, for the view.
  async function analyseStructure(gen) {
    const d = state.desc, n = d.dof, K = d.frames.length;
    const base = state.q.map((v, i) => v + 0.173 * (state.hi[i] - state.lo[i]) * ((i % 3) - 1) / 3);
    const qs = [base.map((v, i) => Math.min(state.hi[i], Math.max(state.lo[i], v)))];
    for (let j = 0; j < n; j++) {
      const q = qs[0].slice();
      const step = Math.min(0.2, (state.hi[j] - state.lo[j]) / 4);
      q[j] = q[j] + step <= state.hi[j] ? q[j] + step : q[j] - step;
      qs.push(q);
    }
    const res = await api('POST', robotPath('/fk'), { q: qs, frames: d.frames });
    if (gen !== state.generation) return;
    const moved = [];
    for (let f = 0; f < K; f++) {
      const set = [];
      for (let j = 0; j < n; j++) {
        let diff = 0;
        for (let r = 0; r < 3; r++)
          for (let c = 0; c < 4; c++) diff = Math.max(diff, Math.abs(res.poses[j + 1][f][r][c] - res.poses[0][f][r][c]));
        if (diff > 1e-9) set.push(j);
      }
      moved.push(new Set(set));
    }
    state.moved = moved.map((m) => [...m]);
    const subset = (a, b) => [...a].every((x) => b.has(x));
    const tips = new Set(d.tips); // a tip has no children
    state.parents = d.frames.map((_, f) => {
      for (let g = f - 1; g >= 0; g--) if (!tips.has(d.frames[g]) && subset(moved[g], moved[f])) return g;
      return -1;
    });
    // Size and centre: the reach R from the base origin over every configuration of
    // that request; the view is centred above the base, sized to 2R.
    const b0 = [res.poses[0][0][0][3], res.poses[0][0][1][3], res.poses[0][0][2][3]];
    let reach = 0, zlo = Infinity, zhi = -Infinity;
    for (const poses of res.poses)
      for (const T of poses) {
        reach = Math.max(reach, Math.hypot(T[0][3] - b0[0], T[1][3] - b0[1], T[2][3] - b0[2]));
        zlo = Math.min(zlo, T[2][3]);
        zhi = Math.max(zhi, T[2][3]);
      }
    state.extent = Math.max(0.05, 2 * reach);
    state.center = [b0[0], b0[1], (zlo + zhi) / 2];
  }

  // Rows analysed by default: the rows that are not identically zero (at a generic q),
  // cut to the translational ones when there are more rows than joints moving the
  // frame (so that the planar 2R arm is analysed on vx, vy and its q2 = 0 singularity
  // shows, and a frame in the middle of an arm on its velocity).
  async function chooseDefaultRows(gen) {
    const support = state.moved[state.desc.frames.indexOf(state.frame)];
    const n = support ? support.length : state.desc.dof;
    const q = state.q.map((v, i) => state.lo[i] + (0.31 + 0.07 * (i % 5)) * (state.hi[i] - state.lo[i]));
    state.genericQ = q;
    const res = await api('POST', robotPath('/jacobian'), { q, frame: state.frame });
    if (gen !== state.generation) return;
    const nonzero = res.rows.filter((_, r) => res.jacobians[r].some((x) => Math.abs(x) > 1e-9));
    let rows = nonzero;
    if (rows.length > n) {
      const lin = nonzero.filter((r) => r[0] === 'v');
      if (lin.length > 0 && lin.length <= n) rows = lin;
    }
    // The ellipsoid's scale: its largest semi-axis is a quarter of the robot's size at
    // this generic q (fixed per robot, so it visibly shrinks near a singularity).
    const Jv = ['vx', 'vy', 'vz'].map((r) => res.jacobians[res.rows.indexOf(r)]);
    const e = symEig3(gram(Jv));
    state.ellScale = Math.sqrt(e.values[0]) > 1e-12 ? (0.25 * state.extent) / Math.sqrt(e.values[0]) : 1;
    state.rows = rows.length > 0 ? rows : ROW_NAMES.slice();
    buildRowBoxes();
    await referenceManipulability(gen, q);
  }

  // The manipulability at a generic q: the map's colour scale tops at its own largest
  // value, but at least 1e-3 of this (so a map that is singular everywhere looks dark
  // instead of showing its rounding noise).
  async function referenceManipulability(gen, q) {
    const s = await api('POST', robotPath('/singularity'), { q, frame: state.frame, rows: state.rows });
    if (gen === state.generation) state.wRef = s.manipulability;
  }

  function gram(Jv) {
    return Jv.map((a) => Jv.map((b) => a.reduce((s, x, k) => s + x * b[k], 0)));
  }

  function buildRowBoxes() {
    const box = $('rows');
    box.textContent = '';
    for (const r of ROW_NAMES) {
      const label = document.createElement('label');
      const cb = document.createElement('input');
      cb.type = 'checkbox';
      cb.value = r;
      cb.id = `row-${r}`;
      cb.checked = state.rows.includes(r);
      cb.addEventListener('change', () => {
        const rows = ROW_NAMES.filter((x) => $(`row-${x}`).checked);
        if (rows.length === 0) {
          cb.checked = true;
          return;
        }
        state.rows = rows;
        scheduleUpdate();
        referenceManipulability(state.generation, state.genericQ)
          .catch((e) => setError('robot', e.message))
          .finally(() => scheduleMap(0));
      });
      label.append(cb, r);
      box.append(label);
    }
  }

  // ---------- the per-q update (compute), one request in flight ----------

  let pending = false;
  let inFlight = false;
  function scheduleUpdate() {
    pending = true;
    if (!inFlight) requestAnimationFrame(runUpdate);
  }

  function threshold() {
    const t = Number($('threshold').value);
    return Number.isFinite(t) && t >= 0 ? t : 0.01;
  }

  async function runUpdate() {
    if (inFlight || !pending || !state.ready) return;
    pending = false;
    inFlight = true;
    const gen = state.generation;
    const q = state.q.slice();
    const frame = state.frame;
    const body = {
      q,
      fk: { frames: state.desc.frames },
      jacobian: { frame },
      singularity: { frame, rows: state.rows, threshold: threshold() },
      static_torque: staticsPart(frame),
    };
    try {
      const res = await api('POST', robotPath('/compute'), body);
      if (gen === state.generation) {
        state.last = { q, frame, res };
        setError('compute', null);
        render();
      }
    } catch (e) {
      if (gen === state.generation) setError('compute', e.message);
    } finally {
      inFlight = false;
      if (pending) requestAnimationFrame(runUpdate);
    }
  }

  // Gravity torque; with effort limits on every joint of the model, their load ratios
  // and the payload capacity at the chosen frame.
  function staticsPart(frame) {
    const joints = state.desc.joints;
    const limited = joints.length > 0 && joints.every((j) => j.effort_limit != null);
    return limited
      ? { gravity: true, effort_limits: true, payload_capacity: { frame } }
      : { gravity: true };
  }

  function render() {
    if (state.ik.follow || state.ik.key !== `${state.robot}|${state.last.frame}`) fillIkFromPose();
    renderPose();
    renderJacobian();
    renderSingularity();
    renderStatics();
    drawView();
    drawMap();
  }

  function renderPose() {
    const { q, frame, res } = state.last;
    const k = res.fk.frames.indexOf(frame);
    const T = res.fk.poses[k];
    $('pose-frame').textContent = frame;
    const table = $('pose');
    table.textContent = '';
    for (const row of T) {
      const tr = table.insertRow();
      for (const x of row) {
        const td = tr.insertCell();
        td.textContent = fmt(x, 6);
      }
    }
    $('position').textContent = `position p = ${vec([T[0][3], T[1][3], T[2][3]], 6)} m`;
    const R = T.slice(0, 3).map((r) => r.slice(0, 3));
    $('quaternion').textContent = `quaternion [w, x, y, z] = ${vec(quaternion(R), 6)}`;
    table.dataset.q = JSON.stringify(q);
    table.dataset.frame = frame;
    table.dataset.robot = state.robot;
  }

  function renderJacobian() {
    const j = state.last.res.jacobian;
    $('jac-info').textContent = `of ${j.frame}, ${j.reference} reference, ${j.rows.length}×${j.columns.length}, rows [ω; v], analysed rows in bold`;
    const table = $('jacobian');
    table.textContent = '';
    const head = table.createTHead().insertRow();
    head.append(document.createElement('th'));
    for (const c of j.columns) {
      const th = document.createElement('th');
      th.textContent = c;
      th.scope = 'col';
      head.append(th);
    }
    const tbody = table.createTBody();
    j.rows.forEach((r, i) => {
      const tr = tbody.insertRow();
      tr.className = state.rows.includes(r) ? 'used' : 'unused';
      const th = document.createElement('th');
      th.textContent = r;
      th.scope = 'row';
      tr.append(th);
      for (const x of j.jacobians[i]) tr.insertCell().textContent = fmt(x, 4);
    });
  }

  function renderStatics() {
    const t = state.last.res.static_torque;
    const table = $('statics');
    table.textContent = '';
    const head = table.createTHead().insertRow();
    for (const h of ['joint', 'τ_g', 'limit', 'load |τ|/τ_max']) {
      const th = document.createElement('th');
      th.textContent = h;
      th.scope = 'col';
      head.append(th);
    }
    const tbody = table.createTBody();
    state.desc.joints.forEach((j, i) => {
      const tr = tbody.insertRow();
      const th = document.createElement('th');
      th.textContent = j.name;
      th.scope = 'row';
      tr.append(th);
      tr.insertCell().textContent = fmt(t.torque[i], 3);
      tr.insertCell().textContent = j.effort_limit != null ? fmt(j.effort_limit, 1) : '–';
      const cell = tr.insertCell();
      if (t.load_ratio) {
        const r = t.load_ratio[i];
        const bar = document.createElement('span');
        bar.className = r > 1 ? 'load-bar over' : 'load-bar';
        bar.style.width = `${Math.min(r, 1) * 100}%`;
        const box = document.createElement('span');
        box.className = 'load';
        box.append(bar);
        cell.append(box, document.createTextNode(` ${(r * 100).toFixed(1)} %`));
      } else {
        cell.textContent = '–';
      }
    });
    const info = $('statics-info');
    if (t.load_ratio) {
      const cap = t.payload_capacity;
      const capText = cap == null ? 'unbounded' : `${fmt(cap, 3)} kg (bounded by ${t.capacity_joint})`;
      info.textContent =
        `largest load ${(t.max_load_ratio * 100).toFixed(1)} % (${t.limiting_joint})` +
        `${t.within_limits ? '' : ' — over a limit'}; payload capacity at ${state.last.frame}: ${capText}`;
    } else {
      info.textContent = 'the model gives no effort limits: gravity torque only (N·m, N for prismatic joints)';
    }
    table.dataset.q = JSON.stringify(state.last.q);
  }

  function renderSingularity() {
    const s = state.last.res.singularity;
    const sv = s.singular_values;
    const ratio = sv.length && sv[0] > 0 ? sv[sv.length - 1] / sv[0] : 0;
    const table = $('singularity');
    table.textContent = '';
    const add = (name, value) => {
      const tr = table.insertRow();
      const th = document.createElement('th');
      th.textContent = name;
      tr.append(th);
      tr.insertCell().textContent = value;
    };
    add('rows', s.rows.join(' '));
    add('singular values σ', '[' + sv.map(fmtSci).join(', ') + ']');
    add('manipulability w = ∏σ', fmtSci(s.manipulability));
    add('condition number σ₁/σ_min', fmtSci(s.condition_number));
    add('σ_min/σ₁', fmtSci(ratio));
    if (s.determinant !== undefined) add('det J', fmtSci(s.determinant));
    add('lost direction (rows)', vec(s.lost_direction, 3));
    add('null motion (joints)', vec(s.null_motion, 3));
    const ell = ellipsoid();
    if (ell) add('ellipsoid semi-axes (m/s)', vec(ell.axes, 4));
    const w = $('singular-warning');
    if (s.singular) {
      w.textContent =
        `⚠ Near-singular: σ_min/σ₁ = ${fmtSci(ratio)} < t = ${s.threshold} on rows ${s.rows.join(' ')}. ` +
        `The frame cannot move along ${vec(s.lost_direction, 3)}; joint motion ${vec(s.null_motion, 3)} moves nothing.`;
      w.hidden = false;
    } else {
      w.hidden = true;
      w.textContent = '';
    }
    table.dataset.q = JSON.stringify(state.last.q);
  }

  // The translational manipulability ellipsoid {J_v q̇ : ‖q̇‖ ≤ 1} of the chosen frame:
  // semi-axes √λ of J_v J_vᵀ along its eigenvectors.
  function ellipsoid() {
    const j = state.last && state.last.res.jacobian;
    if (!j) return null;
    const idx = ['vx', 'vy', 'vz'].map((r) => j.rows.indexOf(r));
    if (idx.some((i) => i < 0)) return null;
    const e = symEig3(gram(idx.map((i) => j.jacobians[i])));
    return { axes: e.values.map(Math.sqrt), dirs: e.vectors };
  }

  // ---------- the 3D view ----------

  const view = $('view');
  function resetView() {
    state.view = { yaw: -0.9, pitch: 0.45, zoom: 1 };
    drawView();
  }

  function projector() {
    const w = view.width, h = view.height;
    const { yaw, pitch, zoom } = state.view;
    const cy = Math.cos(yaw), sy = Math.sin(yaw), cp = Math.cos(pitch), sp = Math.sin(pitch);
    const dist = 2.2 * state.extent;
    const focal = (0.95 * Math.min(w, h) * zoom * dist) / state.extent;
    const c = state.center;
    return (p) => {
      const x = p[0] - c[0], y = p[1] - c[1], z = p[2] - c[2];
      // yaw about the base z axis, then pitch about the screen's horizontal axis
      const x1 = cy * x - sy * y;
      const y1 = sy * x + cy * y;
      const depth = cp * y1 - sp * z; // away from the viewer
      const up = sp * y1 + cp * z;
      const s = focal / Math.max(1e-6, dist + depth);
      return [w / 2 + s * x1, h / 2 - s * up, depth];
    };
  }

  function line(ctx, P, a, b, color, width) {
    const pa = P(a), pb = P(b);
    ctx.strokeStyle = color;
    ctx.lineWidth = width;
    ctx.beginPath();
    ctx.moveTo(pa[0], pa[1]);
    ctx.lineTo(pb[0], pb[1]);
    ctx.stroke();
  }

  function drawView() {
    const ctx = view.getContext('2d');
    ctx.clearRect(0, 0, view.width, view.height);
    ctx.lineCap = 'round';
    if (!state.desc) return;
    const P = projector();
    // ground grid on z = 0 around the robot
    const g = Math.pow(10, Math.floor(Math.log10(state.extent / 2)));
    const span = Math.ceil(state.extent / g) * g;
    for (let t = -span; t <= span + 1e-9; t += g) {
      const c = state.center;
      line(ctx, P, [c[0] + t, c[1] - span, 0], [c[0] + t, c[1] + span, 0], '#e6e9ee', 1);
      line(ctx, P, [c[0] - span, c[1] + t, 0], [c[0] + span, c[1] + t, 0], '#e6e9ee', 1);
    }
    if (!state.last) return;
    const fk = state.last.res.fk;
    const origin = (T) => [T[0][3], T[1][3], T[2][3]];
    // links
    fk.frames.forEach((_, f) => {
      const p = state.parents[f];
      if (p >= 0) line(ctx, P, origin(fk.poses[p]), origin(fk.poses[f]), '#3b4252', 4);
    });
    // frame axes
    const len = 0.06 * state.extent;
    const colors = ['#d62728', '#2ca02c', '#1f5fd6'];
    fk.frames.forEach((name, f) => {
      const T = fk.poses[f];
      const o = origin(T);
      const chosen = name === state.last.frame;
      const l = chosen ? 2 * len : len;
      for (let a = 0; a < 3; a++) {
        const tip = [o[0] + l * T[0][a], o[1] + l * T[1][a], o[2] + l * T[2][a]];
        line(ctx, P, o, tip, colors[a], chosen ? 3 : 1.5);
      }
      const po = P(o);
      ctx.fillStyle = chosen ? '#8e44ad' : '#3b4252';
      ctx.beginPath();
      ctx.arc(po[0], po[1], chosen ? 4 : 2.5, 0, 2 * Math.PI);
      ctx.fill();
      if (chosen) {
        ctx.font = '12px system-ui, sans-serif';
        ctx.fillText(name, po[0] + 8, po[1] - 8);
      }
    });
    // the manipulability ellipsoid at the chosen frame
    const ell = ellipsoid();
    const k = fk.frames.indexOf(state.last.frame);
    if (ell && k >= 0) {
      const o = origin(fk.poses[k]);
      const ax = ell.dirs.map((d, i) => d.map((x) => x * ell.axes[i] * state.ellScale));
      ctx.strokeStyle = 'rgba(142, 68, 173, 0.85)';
      for (const [i, j, wdt] of [[0, 1, 1.8], [0, 2, 1.2], [1, 2, 1.2]]) {
        ctx.lineWidth = wdt;
        ctx.beginPath();
        for (let s = 0; s <= 64; s++) {
          const t = (2 * Math.PI * s) / 64;
          const c = Math.cos(t), sn = Math.sin(t);
          const p = P([0, 1, 2].map((m) => o[m] + c * ax[i][m] + sn * ax[j][m]));
          if (s === 0) ctx.moveTo(p[0], p[1]);
          else ctx.lineTo(p[0], p[1]);
        }
        ctx.stroke();
      }
      for (let i = 0; i < 3; i++) {
        line(ctx, P, o.map((x, m) => x - ax[i][m]), o.map((x, m) => x + ax[i][m]), 'rgba(142, 68, 173, 0.5)', 1);
      }
    }
    drawIkTarget(ctx, P);
  }

  // The IK target: its axes (dashed) and an orange point that can be dragged.
  function drawIkTarget(ctx, P) {
    const ik = state.ik;
    if (!ik.key) return;
    const o = ik.p;
    const l = 0.09 * state.extent;
    const colors = ['#d62728', '#2ca02c', '#1f5fd6'];
    ctx.save();
    ctx.setLineDash([4, 3]);
    for (let a = 0; a < 3; a++) line(ctx, P, o, [o[0] + l * ik.R[0][a], o[1] + l * ik.R[1][a], o[2] + l * ik.R[2][a]], colors[a], 1.5);
    ctx.restore();
    const po = P(o);
    ctx.fillStyle = 'rgba(255, 140, 0, 0.9)';
    ctx.strokeStyle = '#7a3d00';
    ctx.lineWidth = 1.5;
    ctx.beginPath();
    ctx.arc(po[0], po[1], 7, 0, 2 * Math.PI);
    ctx.fill();
    ctx.stroke();
    ctx.fillStyle = '#7a3d00';
    ctx.font = '12px system-ui, sans-serif';
    ctx.fillText('IK target', po[0] + 10, po[1] + 16);
    const k = view.clientWidth / view.width || 1;
    view.dataset.target = JSON.stringify([po[0] * k, po[1] * k]); // CSS px from the canvas's corner
  }

  // The canvas's drawing buffer follows its displayed size (the layout is fluid).
  function fitCanvas(c, w, h) {
    w = Math.max(1, Math.round(w));
    h = Math.max(1, Math.round(h));
    if (c.width === w && c.height === h) return false;
    c.width = w;
    c.height = h;
    return true;
  }
  new ResizeObserver(() => {
    if (fitCanvas(view, view.clientWidth, view.clientHeight)) drawView();
  }).observe(view);
  new ResizeObserver(() => {
    const h = $('heatmap').getBoundingClientRect().height;
    if (h > 0 && fitCanvas($('colorbar'), $('colorbar').width, h)) drawColorbar();
  }).observe($('heatmap'));

  // A drag on the IK target moves it in the screen plane (then solves); elsewhere it
  // rotates the view.
  let drag = null;
  const canvasXY = (e) => {
    const r = view.getBoundingClientRect();
    return [((e.clientX - r.left) * view.width) / r.width, ((e.clientY - r.top) * view.height) / r.height];
  };
  view.addEventListener('pointerdown', (e) => {
    view.setPointerCapture(e.pointerId);
    if (state.ik.key && state.desc) {
      const P = projector();
      const po = P(state.ik.p);
      const [x, y] = canvasXY(e);
      if (Math.hypot(x - po[0], y - po[1]) <= 12) {
        const { yaw, pitch, zoom } = state.view;
        const dist = 2.2 * state.extent;
        const focal = (0.95 * Math.min(view.width, view.height) * zoom * dist) / state.extent;
        const scale = focal / Math.max(1e-6, dist + po[2]); // px per metre at the target's depth
        const cy = Math.cos(yaw), sy = Math.sin(yaw), cp = Math.cos(pitch), sp = Math.sin(pitch);
        drag = {
          target: true, x, y, p0: state.ik.p.slice(), scale,
          right: [cy, -sy, 0], up: [sp * sy, sp * cy, cp], moved: false,
        };
        view.style.cursor = 'move';
        return;
      }
    }
    drag = { x: e.clientX, y: e.clientY, yaw: state.view.yaw, pitch: state.view.pitch };
  });
  view.addEventListener('pointermove', (e) => {
    if (!drag) return;
    if (drag.target) {
      const [x, y] = canvasXY(e);
      const du = (x - drag.x) / drag.scale, dv = -(y - drag.y) / drag.scale;
      state.ik.p = drag.p0.map((v, m) => v + du * drag.right[m] + dv * drag.up[m]);
      drag.moved = true;
      state.ik.follow = false;
      writeIkInputs('orientation');
      requestAnimationFrame(drawView);
      return;
    }
    state.view.yaw = drag.yaw - (e.clientX - drag.x) * 0.01;
    state.view.pitch = Math.max(-1.55, Math.min(1.55, drag.pitch + (e.clientY - drag.y) * 0.01));
    requestAnimationFrame(drawView);
  });
  view.addEventListener('pointerup', () => {
    const d = drag;
    drag = null;
    view.style.cursor = '';
    if (d && d.target && d.moved) solveIk();
  });
  view.addEventListener('wheel', (e) => {
    e.preventDefault();
    state.view.zoom = Math.max(0.2, Math.min(20, state.view.zoom * Math.exp(-e.deltaY * 0.001)));
    requestAnimationFrame(drawView);
  }, { passive: false });
  view.addEventListener('dblclick', resetView);

  // ---------- the singularity map: one batched request ----------

  let mapTimer = null;
  let mapSeq = 0;
  function scheduleMap(delay) {
    clearTimeout(mapTimer);
    mapTimer = setTimeout(runMap, delay);
  }
  function mapAxes() {
    return [Number($('map-x').value), Number($('map-y').value)];
  }
  function mapAfterJoint(i) {
    const [ix, iy] = mapAxes();
    if (i !== ix && i !== iy) scheduleMap(150);
  }

  async function runMap() {
    if (!state.ready) return;
    const n = Number($('map-n').value) || 40;
    const [ix, iy] = mapAxes();
    const info = $('map-info');
    const canvas = $('heatmap');
    if (state.desc.dof < 2 || ix === iy) {
      state.map = null;
      info.textContent = state.desc.dof < 2 ? 'needs two joints' : 'choose two different joints';
      drawMap();
      return;
    }
    const seq = ++mapSeq;
    const gen = state.generation;
    const q = [];
    const xs = [], ys = [];
    for (let a = 0; a < n; a++) xs.push(state.lo[ix] + ((a + 0.5) / n) * (state.hi[ix] - state.lo[ix]));
    for (let b = 0; b < n; b++) ys.push(state.lo[iy] + ((b + 0.5) / n) * (state.hi[iy] - state.lo[iy]));
    for (let b = 0; b < n; b++)
      for (let a = 0; a < n; a++) {
        const c = state.q.slice();
        c[ix] = xs[a];
        c[iy] = ys[b];
        q.push(c);
      }
    const body = { q, frame: state.frame, rows: state.rows, threshold: threshold() };
    canvas.dataset.ready = '';
    info.textContent = `computing ${n}×${n} = ${n * n} configurations…`;
    const t0 = performance.now();
    try {
      const res = await api('POST', robotPath('/singularity'), body);
      if (seq !== mapSeq || gen !== state.generation) return;
      const m = res.manipulability;
      let max = 0, min = Infinity;
      for (const v of m) {
        max = Math.max(max, v);
        min = Math.min(min, v);
      }
      state.map = { n, ix, iy, m, singular: res.singular, max, min, top: Math.max(max, 1e-3 * (state.wRef || 0)) };
      const count = res.singular.filter(Boolean).length;
      info.textContent =
        `1 request, ${n * n} configurations, ${Math.round(performance.now() - t0)} ms · ` +
        `w ∈ [${fmtSci(min)}, ${fmtSci(max)}] · ${count} singular`;
      setError('map', null);
      drawMap();
      canvas.dataset.robot = state.robot;
      canvas.dataset.ready = '1';
    } catch (e) {
      if (seq === mapSeq) {
        info.textContent = '';
        setError('map', e.message);
      }
    }
  }

  // A perceptual ramp (dark purple → blue → green → yellow), after viridis.
  const RAMP = [[68, 1, 84], [59, 82, 139], [33, 145, 140], [94, 201, 98], [253, 231, 37]];
  function ramp(t) {
    const x = Math.max(0, Math.min(1, t)) * (RAMP.length - 1);
    const i = Math.min(RAMP.length - 2, Math.floor(x));
    const f = x - i;
    return RAMP[i].map((c, k) => Math.round(c + f * (RAMP[i + 1][k] - c)));
  }

  function mapValue(v) {
    const M = state.map;
    if (!$('map-log').checked) return M.top > 0 ? v / M.top : 0;
    const floor = Math.max(M.top * 1e-6, 1e-300);
    return M.top > 0 ? (Math.log10(Math.max(v, floor)) - Math.log10(floor)) / (Math.log10(M.top) - Math.log10(floor)) : 0;
  }

  function drawMap() {
    const canvas = $('heatmap');
    const ctx = canvas.getContext('2d');
    const W = canvas.width, H = canvas.height;
    ctx.clearRect(0, 0, W, H);
    drawColorbar();
    const M = state.map;
    if (!M) return;
    const cw = W / M.n, ch = H / M.n;
    for (let b = 0; b < M.n; b++)
      for (let a = 0; a < M.n; a++) {
        const k = b * M.n + a;
        const [r, g, bl] = ramp(mapValue(M.m[k]));
        ctx.fillStyle = `rgb(${r},${g},${bl})`;
        // vertical joint increases upwards
        const x = a * cw, y = H - (b + 1) * ch;
        ctx.fillRect(Math.floor(x), Math.floor(y), Math.ceil(cw) + 1, Math.ceil(ch) + 1);
        if (M.singular[k]) {
          ctx.strokeStyle = 'rgba(255,255,255,0.8)';
          ctx.lineWidth = 1;
          ctx.beginPath();
          ctx.moveTo(x, y + ch);
          ctx.lineTo(x + cw, y);
          ctx.stroke();
        }
      }
    // axes labels
    const jx = state.desc.joints[M.ix].name, jy = state.desc.joints[M.iy].name;
    ctx.font = '11px system-ui, sans-serif';
    ctx.fillStyle = 'rgba(255,255,255,0.95)';
    ctx.fillText(`${jx} →  [${fmt(state.lo[M.ix], 2)}, ${fmt(state.hi[M.ix], 2)}]`, 6, H - 6);
    ctx.save();
    ctx.translate(14, H - 20);
    ctx.rotate(-Math.PI / 2);
    ctx.fillText(`${jy} →  [${fmt(state.lo[M.iy], 2)}, ${fmt(state.hi[M.iy], 2)}]`, 0, 0);
    ctx.restore();
    // the current q
    const u = (state.q[M.ix] - state.lo[M.ix]) / (state.hi[M.ix] - state.lo[M.ix]);
    const v = (state.q[M.iy] - state.lo[M.iy]) / (state.hi[M.iy] - state.lo[M.iy]);
    const px = u * W, py = H - v * H;
    for (const [color, width] of [['#000', 4], ['#fff', 2]]) {
      ctx.strokeStyle = color;
      ctx.lineWidth = width;
      ctx.beginPath();
      ctx.arc(px, py, 7, 0, 2 * Math.PI);
      ctx.stroke();
    }
  }

  // The colour bar; its canvas is widened to its longest label, and the labels' boxes
  // (canvas px) are kept in data-labels.
  function drawColorbar() {
    const c = $('colorbar');
    const ctx = c.getContext('2d');
    ctx.clearRect(0, 0, c.width, c.height);
    const M = state.map;
    if (!M) {
      c.dataset.labels = '[]';
      return;
    }
    const log = $('map-log').checked;
    const font = '11px system-ui, sans-serif';
    ctx.font = font;
    const texts = [fmtSci(M.top), log ? 'w (log)' : 'w', log ? fmtSci(M.top * 1e-6) : '0'];
    const bar = 16, x0 = 4, tx = x0 + bar + 6;
    const width = Math.ceil(tx + Math.max(...texts.map((t) => ctx.measureText(t).width)) + 6);
    if (c.width !== width) {
      c.width = width; // clears the canvas and its state
      c.style.width = `${width}px`;
      ctx.font = font;
    }
    const top = 10, bottom = c.height - 10;
    for (let y = top; y <= bottom; y++) {
      const t = (bottom - y) / (bottom - top);
      const [r, g, b] = ramp(t);
      ctx.fillStyle = `rgb(${r},${g},${b})`;
      ctx.fillRect(x0, y, bar, 1);
    }
    ctx.strokeStyle = '#999';
    ctx.strokeRect(x0, top, bar, bottom - top);
    ctx.fillStyle = '#1d232b';
    ctx.textBaseline = 'middle';
    const ys = [top + 6, (top + bottom) / 2, bottom - 6];
    const boxes = texts.map((t, k) => {
      ctx.fillText(t, tx, ys[k]);
      const m = ctx.measureText(t);
      return [tx - m.actualBoundingBoxLeft, ys[k] - m.actualBoundingBoxAscent, tx + m.actualBoundingBoxRight, ys[k] + m.actualBoundingBoxDescent];
    });
    c.dataset.labels = JSON.stringify(boxes);
  }

  $('heatmap').addEventListener('click', (e) => {
    const M = state.map;
    if (!M) return;
    const r = e.currentTarget.getBoundingClientRect();
    const u = (e.clientX - r.left) / r.width, v = 1 - (e.clientY - r.top) / r.height;
    setQ(M.ix, state.lo[M.ix] + u * (state.hi[M.ix] - state.lo[M.ix]), 'map');
    setQ(M.iy, state.lo[M.iy] + v * (state.hi[M.iy] - state.lo[M.iy]), 'map');
  });


  // ---------- inverse kinematics: POST /v1/robots/{robot}/ik ----------

  // Rotations: R = Rz(yaw)·Ry(pitch)·Rx(roll) (fixed axes x, y, z); quaternions [w, x, y, z].
  function rpyToR(r, p, y) {
    const cr = Math.cos(r), sr = Math.sin(r), cp = Math.cos(p), sp = Math.sin(p), cy = Math.cos(y), sy = Math.sin(y);
    return [
      [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
      [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
      [-sp, cp * sr, cp * cr],
    ];
  }
  function rToRpy(R) {
    const p = Math.asin(Math.max(-1, Math.min(1, -R[2][0])));
    if (Math.abs(R[2][0]) > 1 - 1e-12) return [0, p, Math.atan2(-R[0][1], R[1][1])];
    return [Math.atan2(R[2][1], R[2][2]), p, Math.atan2(R[1][0], R[0][0])];
  }
  function quatToR(qv) {
    const n = Math.hypot(...qv);
    const [w, x, y, z] = qv.map((v) => v / n);
    return [
      [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
      [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
      [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ];
  }

  const IK_POS = ['ik-x', 'ik-y', 'ik-z'];
  const IK_RPY = ['ik-roll', 'ik-pitch', 'ik-yaw'];
  const IK_QUAT = ['ik-qw', 'ik-qx', 'ik-qy', 'ik-qz'];
  const num = (x) => String(Number(x.toFixed(9)));

  function writeIkInputs(skip) {
    const ik = state.ik;
    if (skip !== 'pos') IK_POS.forEach((id, k) => ($(id).value = num(ik.p[k])));
    if (skip === 'orientation') return;
    if (skip !== 'rpy') rToRpy(ik.R).forEach((v, k) => ($(IK_RPY[k]).value = num(v)));
    if (skip !== 'quat') quaternion(ik.R).forEach((v, k) => ($(IK_QUAT[k]).value = num(v)));
  }

  function resetIk() {
    state.ik.key = null;
    state.ik.follow = true;
    setIkResult(null);
    const set = state.moved[state.desc.frames.indexOf(state.frame)] || [];
    $('ik-posonly').checked = set.length < 6;
  }

  // The target = the current pose of the chosen frame (the last compute answer).
  function fillIkFromPose() {
    const { frame, res } = state.last;
    const key = `${state.robot}|${frame}`;
    if (key !== state.ik.key) {
      state.ik.follow = true;
      setIkResult(null);
    }
    const T = res.fk.poses[res.fk.frames.indexOf(frame)];
    state.ik.p = [T[0][3], T[1][3], T[2][3]];
    state.ik.R = T.slice(0, 3).map((r) => r.slice(0, 3));
    state.ik.key = key;
    writeIkInputs();
  }

  function ikTarget() {
    const { p, R } = state.ik;
    return [[...R[0], p[0]], [...R[1], p[1]], [...R[2], p[2]], [0, 0, 0, 1]];
  }

  IK_POS.forEach((id, k) =>
    $(id).addEventListener('input', () => {
      const v = Number($(id).value);
      if ($(id).value === '' || !Number.isFinite(v)) return;
      state.ik.p[k] = v;
      state.ik.follow = false;
      requestAnimationFrame(drawView);
    }),
  );
  for (const id of IK_RPY)
    $(id).addEventListener('input', () => {
      const v = IK_RPY.map((i) => Number($(i).value));
      if (IK_RPY.some((i) => $(i).value === '') || !v.every(Number.isFinite)) return;
      state.ik.R = rpyToR(...v);
      state.ik.follow = false;
      quaternion(state.ik.R).forEach((x, k) => ($(IK_QUAT[k]).value = num(x)));
      requestAnimationFrame(drawView);
    });
  for (const id of IK_QUAT)
    $(id).addEventListener('input', () => {
      const v = IK_QUAT.map((i) => Number($(i).value));
      if (IK_QUAT.some((i) => $(i).value === '') || !v.every(Number.isFinite) || Math.hypot(...v) < 1e-9) return;
      state.ik.R = quatToR(v);
      state.ik.follow = false;
      IK_RPY.forEach((i, k) => ($(i).value = num(rToRpy(state.ik.R)[k])));
      requestAnimationFrame(drawView);
    });
  $('ik-orient').addEventListener('change', (e) => {
    $('ik-rpy').hidden = e.target.value !== 'rpy';
    $('ik-quat').hidden = e.target.value !== 'quat';
  });
  $('ik-from-pose').addEventListener('click', () => {
    state.ik.follow = true;
    if (state.last) fillIkFromPose();
    drawView();
  });

  function setIkResult(r) {
    state.ik.result = r;
    const status = $('ik-status');
    const table = $('ik-result');
    table.textContent = '';
    $('ik-apply').disabled = !(r && r.converged);
    if (!r) {
      status.hidden = true;
      status.textContent = '';
      delete status.dataset.converged;
      delete table.dataset.q;
      return;
    }
    status.hidden = false;
    status.className = 'ik-status ' + (r.converged ? 'ok' : 'fail');
    status.dataset.converged = String(r.converged);
    status.textContent = r.converged
      ? `✓ converged (${r.rows.join(' ')})`
      : '✗ not converged: the best attempt is shown';
    const add = (name, value, id) => {
      const tr = table.insertRow();
      const th = document.createElement('th');
      th.textContent = name;
      tr.append(th);
      const td = tr.insertCell();
      td.textContent = value;
      if (id) td.id = id;
    };
    add('position error (m)', fmtSci(r.position_error), 'ik-perr');
    add('orientation error (rad)', fmtSci(r.orientation_error), 'ik-oerr');
    add('tolerance', `${fmtSci(r.tolerance.position)} m, ${fmtSci(r.tolerance.orientation)} rad`);
    add('iterations · attempts', `${r.iterations} · ${r.attempts}`);
    add('q', vec(r.q, 4), 'ik-q');
    table.dataset.q = JSON.stringify(r.q);
    table.dataset.positionError = String(r.position_error);
    table.dataset.orientationError = String(r.orientation_error);
  }

  let ikSeq = 0;
  async function solveIk() {
    if (!state.ready) return;
    const seq = ++ikSeq;
    const gen = state.generation;
    const body = { targets: ikTarget(), frame: state.frame, seeds: state.q.slice() };
    if ($('ik-posonly').checked) body.rows = ['vx', 'vy', 'vz'];
    const status = $('ik-status');
    status.hidden = false;
    status.className = 'ik-status';
    status.dataset.converged = '';
    status.textContent = 'solving…';
    try {
      const res = await api('POST', robotPath('/ik'), body);
      if (seq !== ikSeq || gen !== state.generation) return;
      setError('ik', null);
      setIkResult(res);
    } catch (e) {
      if (seq !== ikSeq) return;
      setIkResult(null);
      setError('ik', e.message);
    }
  }
  $('ik-solve').addEventListener('click', solveIk);

  // A converged solution onto the sliders (a revolute value brought by 2π into the
  // slider's range when it can be).
  $('ik-apply').addEventListener('click', () => {
    const r = state.ik.result;
    if (!r || !r.converged) return;
    r.q.forEach((v0, i) => {
      let v = v0;
      if (state.desc.joints[i].type !== 'prismatic') {
        while (v > state.hi[i] && v - 2 * Math.PI >= state.lo[i]) v -= 2 * Math.PI;
        while (v < state.lo[i] && v + 2 * Math.PI <= state.hi[i]) v += 2 * Math.PI;
      }
      setQ(i, Math.min(state.hi[i], Math.max(state.lo[i], v)), 'ik');
    });
    scheduleMap(0);
  });

  // ---------- controls ----------

  $('robot').addEventListener('change', (e) => {
    history.replaceState(null, '', `#robot=${encodeURIComponent(e.target.value)}`);
    selectRobot(e.target.value);
  });
  $('frame').addEventListener('change', async (e) => {
    state.frame = e.target.value;
    const gen = state.generation;
    try {
      await chooseDefaultRows(gen);
      setError('robot', null);
    } catch (err) {
      setError('robot', err.message);
    }
    scheduleUpdate();
    scheduleMap(0);
  });
  $('threshold').addEventListener('change', () => {
    scheduleUpdate();
    scheduleMap(0);
  });
  for (const id of ['map-x', 'map-y', 'map-n']) $(id).addEventListener('change', () => scheduleMap(0));
  $('map-log').addEventListener('change', drawMap);
  $('zero').addEventListener('click', () => {
    state.q.forEach((_, i) => setQ(i, Math.min(state.hi[i], Math.max(state.lo[i], 0)), 'button'));
    scheduleMap(0);
  });
  $('reset-view').addEventListener('click', resetView);
  $('home').addEventListener('click', () => {
    state.home.forEach((v, i) => setQ(i, v, 'button'));
    scheduleMap(0);
  });

  loadRobots();
})();
