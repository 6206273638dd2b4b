// Must show (issue 3): the review page, served by the real `redres serve`, in headless chromium:
// it loads a finished two-stage plan of the default task, draws its plots (DOM checks and a
// screenshot at artifacts/plan.png), an approver's click approves it (and GET /v1/jobs/{id} shows
// the approval), a planner cannot, and two plans compare side by side. Issue 6: the approved plan
// is then executed by the real `redres-agent` on a real `redres-rig-sim` (cannelloni TCP), and the
// record it uploads is drawn on the prediction.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { spawn } from 'node:child_process';
import fs from 'node:fs';
import net from 'node:net';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { openBrowser, login, artifact } from '../lib/browser.mjs';
import { checkPlanView, checkAnimation, checkSeek, approveViaUi, plotFacts, overflowFacts, download, pngFacts, svgFacts, seriesFacts } from '../lib/checks.mjs';
import { loadJson } from '../lib/plangen.mjs';
import { startUiProxy } from '../lib/ui-proxy.mjs';

const here = path.dirname(fileURLToPath(import.meta.url));
const BIN = process.env.REDRES_BIN || path.resolve(here, '..', '..', '..', 'target', 'debug', 'redres');
// The agent and the simulated rig, next to the service binary (`cargo build --workspace --bins`).
const AGENT_BIN = process.env.REDRES_AGENT_BIN || path.join(path.dirname(BIN), 'redres-agent');
const RIG_BIN = process.env.REDRES_RIG_SIM_BIN || path.join(path.dirname(BIN), 'redres-rig-sim');
const TOKENS = { planner: 'p-token', approver: 'a-token', reader: 'r-token', agent: 'g-token' };
const SOLVE_TIMEOUT_MS = Number(process.env.REDRES_WEB_SOLVE_TIMEOUT_MS || 600000);
const skip = !fs.existsSync(BIN) && process.env.REDRES_WEB_ALLOW_NO_BIN === '1' ? `no binary at ${BIN}` : false;

let proc, base, dataDir, browser, proxy, log = '';
// the page under test: the one the binary serves, or (REDRES_WEB_UI_FROM_DISK=1) the working tree's
let pageBase;
const jobs = {};

function freePort() {
  return new Promise((resolve, reject) => {
    const s = net.createServer();
    s.on('error', reject);
    s.listen(0, '127.0.0.1', () => { const p = s.address().port; s.close(() => resolve(p)); });
  });
}

async function call(method, p, token, body) {
  const res = await fetch(`${base}${p}`, {
    method, headers: { authorization: `Bearer ${token}`, ...(body ? { 'content-type': 'application/json' } : {}) },
    body: body ? JSON.stringify(body) : undefined,
  });
  const text = await res.text();
  let json = null;
  try { json = text ? JSON.parse(text) : null; } catch { json = text; }
  return { status: res.status, json, headers: res.headers };
}

async function waitJob(id) {
  const t0 = Date.now();
  for (;;) {
    const r = await call('GET', `/v1/jobs/${id}`, TOKENS.reader);
    assert.equal(r.status, 200);
    if (['succeeded', 'failed', 'cancelled'].includes(r.json.status)) return r.json;
    if (Date.now() - t0 > SOLVE_TIMEOUT_MS) throw new Error(`job ${id} still ${r.json.status} after ${SOLVE_TIMEOUT_MS} ms`);
    await new Promise((r2) => setTimeout(r2, 250));
  }
}

// A robot unlike the default one: every chain's links 10 % longer (and its own name), so a
// drawing made with the default robot would show the wrong lengths and chains that do not close.
function longLinkRobot() {
  const robot = loadJson('robot.default.json');
  robot.name = 'long-links';
  for (const c of robot.chains) { c.l2 *= 1.1; c.l3 *= 1.1; }
  return robot;
}

async function submit(strategy, robot) {
  const r = await call('POST', '/v1/jobs', TOKENS.planner, { task: loadJson('task.default.json'), strategy, ...(robot ? { robot } : {}) });
  assert.equal(r.status, 202, JSON.stringify(r.json));
  assert.ok(r.json.id);
  return r.json.id;
}

before(async () => {
  if (skip) return;
  assert.ok(fs.existsSync(BIN), `redres binary not found at ${BIN} (set REDRES_BIN or build it: cargo build -p redres-service)`);
  dataDir = fs.mkdtempSync(path.join(os.tmpdir(), 'redres-web-'));
  const port = await freePort();
  base = `http://127.0.0.1:${port}`;
  proc = spawn(BIN, ['serve', '--bind', `127.0.0.1:${port}`, '--data-dir', dataDir], {
    env: { ...process.env, REDRES_TOKENS: Object.entries(TOKENS).map(([r, t]) => `${r}:${t}`).join(',') },
    stdio: ['ignore', 'pipe', 'pipe'],
  });
  proc.stdout.on('data', (d) => { log += d; });
  proc.stderr.on('data', (d) => { log += d; });
  const t0 = Date.now();
  for (;;) {
    if (proc.exitCode != null) throw new Error(`redres serve exited ${proc.exitCode}:\n${log}`);
    try { if ((await fetch(`${base}/healthz`)).ok) break; } catch { /* not yet */ }
    if (Date.now() - t0 > 30000) throw new Error(`redres serve not healthy after 30 s:\n${log}`);
    await new Promise((r) => setTimeout(r, 100));
  }
  pageBase = base;
  if (process.env.REDRES_WEB_UI_FROM_DISK === '1') { proxy = await startUiProxy(base); pageBase = proxy.url; }
  jobs.twoStage = await submit('two_stage');
  jobs.baseline = await submit('non_redundant');
  jobs.customRobot = longLinkRobot();
  jobs.custom = await submit('local', jobs.customRobot);
  jobs.twoStageJob = await waitJob(jobs.twoStage);
  jobs.baselineJob = await waitJob(jobs.baseline);
  jobs.customJob = await waitJob(jobs.custom);
  assert.equal(jobs.twoStageJob.status, 'succeeded', JSON.stringify(jobs.twoStageJob));
  assert.equal(jobs.baselineJob.status, 'succeeded', JSON.stringify(jobs.baselineJob));
  jobs.plan = (await call('GET', `/v1/jobs/${jobs.twoStage}/plan`, TOKENS.reader)).json;
  jobs.robot = (await call('GET', '/v1/robots/default', TOKENS.reader)).json;
  browser = await openBrowser();
});

after(async () => {
  await browser?.close();
  await proxy?.close();
  if (proc && proc.exitCode == null) {
    proc.kill('SIGTERM');
    await new Promise((r) => { const t = setTimeout(() => { proc.kill('SIGKILL'); r(); }, 10000); proc.on('exit', () => { clearTimeout(t); r(); }); });
  }
  if (dataDir) fs.rmSync(dataDir, { recursive: true, force: true });
});

test('the page is served at /ui/ with its files', { skip }, async () => {
  for (const [p, type] of [['/ui/', 'text/html'], ['/ui/app.js', 'javascript'], ['/ui/app.css', 'text/css']]) {
    const r = await fetch(`${base}${p}`);
    assert.equal(r.status, 200, p);
    assert.match(r.headers.get('content-type'), new RegExp(type), p);
  }
});

test('approver: two-stage plan drawn, screenshot, approve by click', { skip }, async () => {
  const { page, errors } = browser;
  const plan = jobs.plan;
  assert.equal(plan.strategy, 'two_stage');
  await login(page, pageBase, TOKENS.approver);
  // the list shows both jobs; a click opens the two-stage one
  await page.waitForSelector(`#job-list tr[data-job-id="${jobs.twoStage}"]`);
  assert.match(await page.textContent(`#job-list tr[data-job-id="${jobs.twoStage}"]`), /two_stage/);
  await page.click(`#job-list tr[data-job-id="${jobs.twoStage}"] td:nth-child(3)`);
  await page.waitForSelector('[data-testid=plan-view][data-state=ready]', { timeout: 30000 });
  assert.equal(await page.getAttribute('#feasibility-badge', 'data-feasible'), String(plan.feasible));
  const { manipulator } = await checkPlanView(page, { samples: plan.t.length, robot: jobs.robot });
  assert.equal(manipulator.warning, '', 'every chain closes at t = 0');
  await checkAnimation(page);
  await checkSeek(page);
  await page.$eval('#time-slider', (s) => { s.value = String(Math.round(s.max / 2)); s.dispatchEvent(new Event('input')); });
  assert.equal(await page.$eval('[data-testid=manipulator] .closure-warning', (e) => e.textContent), '', 'every chain closes mid-task');
  await page.evaluate(() => window.scrollTo(0, 0));
  await page.screenshot({ path: artifact('plan.png'), fullPage: true });
  for (const id of ['plot-currents-revolute', 'plot-currents-prismatic', 'manipulator']) {
    await (await page.$(`[data-testid=${id}]`)).screenshot({ path: artifact(`${id}.png`) });
  }

  if (!plan.feasible) {
    assert.equal(await page.isDisabled('#approve-button'), true, 'an infeasible plan cannot be approved');
    throw new Error(`the default two-stage plan is infeasible: ${JSON.stringify(plan.violations.slice(0, 3))}`);
  }
  assert.equal(await page.isDisabled('#approve-button'), false);
  const shown = await approveViaUi(page, 'rig-1');
  assert.equal(shown.rig, 'rig-1');
  assert.match(shown.sha, /^[0-9a-f]{64}$/);
  const job = (await call('GET', `/v1/jobs/${jobs.twoStage}`, TOKENS.reader)).json;
  assert.ok(job.approval, 'GET /v1/jobs/{id} shows the approval');
  assert.equal(job.approval.rig, 'rig-1');
  assert.equal(job.approval.plan_sha256, shown.sha);
  assert.equal(job.approval.approved_by, shown.by);
  assert.equal(await page.isDisabled('#approve-button'), true, 'approved: button disabled');
  await page.evaluate(() => window.scrollTo(0, 0));
  await page.screenshot({ path: artifact('plan-approved.png'), fullPage: false });
  assert.deepEqual(errors.filter((e) => !/Failed to load resource/.test(e)), []);
  const foreign = browser.requests.filter((u) => !u.startsWith(pageBase) && !u.startsWith('data:'));
  assert.deepEqual(foreign, [], 'offline: nothing fetched from elsewhere');
});

// Runs `bin args`, resolves with the rest of the first stdout line starting with `prefix`; the
// process is killed by the returned stop().
function startProc(bin, args, prefix) {
  return new Promise((resolve, reject) => {
    const p = spawn(bin, args, { env: { ...process.env, RUST_LOG: 'warn' }, stdio: ['ignore', 'pipe', 'pipe'] });
    let out = '', err = '';
    const stop = () => { if (p.exitCode == null) p.kill('SIGKILL'); };
    p.stdout.on('data', (d) => {
      out += d;
      const line = out.split('\n').find((l) => l.startsWith(prefix));
      if (line) resolve({ value: line.slice(prefix.length).trim(), stop });
    });
    p.stderr.on('data', (d) => { err += d; });
    p.on('exit', (code) => reject(new Error(`${bin} exited ${code} before printing ${prefix}: ${err}`)));
  });
}

function runToEnd(bin, args) {
  return new Promise((resolve) => {
    const p = spawn(bin, args, { env: { ...process.env, RUST_LOG: 'info' }, stdio: ['ignore', 'pipe', 'pipe'] });
    let out = '';
    p.stdout.on('data', (d) => { out += d; });
    p.stderr.on('data', (d) => { out += d; });
    const t = setTimeout(() => p.kill('SIGKILL'), 120000);
    p.on('exit', (code) => { clearTimeout(t); resolve({ code, out }); });
  });
}

// The agent's configuration for this test: the printed example with this service, token and
// rig, the simulated rig over cannelloni TCP, and the e2e test's relaxed loss detectors (real
// time on a shared machine).
async function agentConfig(rig, address) {
  const ex = await runToEnd(AGENT_BIN, ['example-config']);
  assert.equal(ex.code, 0, ex.out);
  const set = (text, key, value) => {
    const re = new RegExp(`^${key} = .*$`, 'm');
    assert.match(text, re, `example config has ${key}`);
    return text.replace(re, `${key} = ${value}`);
  };
  let c = ex.out;
  c = set(c, 'service_url', JSON.stringify(base));
  c = set(c, 'token', JSON.stringify(TOKENS.agent));
  c = set(c, 'rig', JSON.stringify(rig));
  c = set(c, 'poll_interval_ms', '100');
  c = c.replace(/^kind = "sim"$/m, `kind = "cannelloni"\naddress = ${JSON.stringify(address)}`);
  c = set(c, 'heartbeat_timeout_ms', '500');
  c = set(c, 'max_missed_tpdos', '100');
  c = set(c, 'master_heartbeat_timeout_ms', '2000');
  c = set(c, 'prefill', '60');
  const file = path.join(dataDir, 'agent.toml');
  fs.writeFileSync(file, c);
  return file;
}

test('the record the agent uploads after running the plan on the simulated rig is overlaid on the prediction', { skip }, async () => {
  const job = (await call('GET', `/v1/jobs/${jobs.twoStage}`, TOKENS.reader)).json;
  assert.ok(job.approval, 'needs the approval of the previous test');
  // The real agent executes the approved plan on the real simulated rig (cannelloni TCP), its drives
  // commissioned to the agent's encoders (a factory-fresh rig is refused before motion).
  const rig = await startProc(RIG_BIN, ['--listen', '127.0.0.1:0', '--commissioned'], 'listening ');
  let run;
  try {
    run = await runToEnd(AGENT_BIN, ['run', '--once', '--config', await agentConfig(job.approval.rig, rig.value)]);
  } finally {
    rig.stop();
  }
  assert.equal(run.code, 0, run.out);
  const recs = await call('GET', `/v1/jobs/${jobs.twoStage}/executions`, TOKENS.reader);
  assert.equal(recs.status, 200);
  assert.equal(recs.json.items.length, 1, JSON.stringify(recs.json));
  const rec = recs.json.items[0];
  assert.equal(rec.status, 'completed', JSON.stringify(rec.events));
  assert.equal(rec.plan_sha256, job.approval.plan_sha256);
  assert.equal(rec.samples.length, 6);

  const { page } = browser;
  await login(page, pageBase, TOKENS.reader, `#/jobs/${jobs.twoStage}`);
  await page.waitForSelector('[data-testid=plan-view][data-state=ready]', { timeout: 30000 });
  assert.match(await page.textContent('#executions'), /completed on rig-1/);
  const during = rec.samples[0].t.filter((t) => t >= 0 && t <= jobs.plan.t[jobs.plan.t.length - 1]).length;
  for (const id of ['plot-zeta', 'plot-theta', 'plot-currents-revolute', 'plot-currents-prismatic']) {
    const f = await plotFacts(page, id);
    const measured = f.series.filter((x) => /measured/.test(x.kind));
    assert.equal(measured.length, 3, `${id}: three measured traces`);
    assert.ok(measured.every((x) => x.points >= during * 0.95), `${id}: measured points ${measured.map((x) => x.points)} for ${during} samples`);
    assert.ok(f.legend.includes('measured (dashed)'));
  }
  // The measured positions are drawn on the predicted ones (same units, same θ branch): on the
  // screen, at each measured point, the predicted trace of that input is within 3 px.
  for (const id of ['plot-zeta', 'plot-theta']) {
    const worst = await page.$eval(`[data-testid="${id}"]`, (svg) => {
      const pts = (p) => [...p.getAttribute('d').matchAll(/[ML]([-\d.]+),([-\d.]+)/g)].map((m) => [Number(m[1]), Number(m[2])]);
      const at = (line, x) => {
        for (let k = 1; k < line.length; k++) {
          const [x0, y0] = line[k - 1], [x1, y1] = line[k];
          if (x >= x0 && x <= x1) return x1 === x0 ? y0 : y0 + ((x - x0) / (x1 - x0)) * (y1 - y0);
        }
        return null;
      };
      const out = {};
      for (const m of svg.querySelectorAll('path.series.measured')) {
        const label = m.getAttribute('data-series').replace(' measured', '');
        const pred = [...svg.querySelectorAll('path.series')].find((p) => p.getAttribute('data-series') === label);
        const line = pts(pred);
        let w = 0;
        for (const [x, y] of pts(m)) { const yp = at(line, x); if (yp != null) w = Math.max(w, Math.abs(y - yp)); }
        out[label] = w;
      }
      return out;
    });
    console.log(`${id}: measured drawn off the prediction by at most ${JSON.stringify(worst)} px`);
    assert.equal(Object.keys(worst).length, 3, `${id}: ${JSON.stringify(worst)}`);
    for (const [label, w] of Object.entries(worst)) assert.ok(w <= 3, `${id}: ${label} measured is drawn ${w.toFixed(1)} px off the prediction`);
  }
  await (await page.$('[data-testid=plot-currents-prismatic]')).screenshot({ path: artifact('plot-currents-prismatic-measured.png') });
  await (await page.$('[data-testid=plot-zeta]')).screenshot({ path: artifact('plot-zeta-measured.png') });
});

test('a custom-robot job is drawn with its own robot (link lengths, closure)', { skip }, async () => {
  assert.equal(jobs.customJob.status, 'succeeded', JSON.stringify(jobs.customJob));
  const plan = (await call('GET', `/v1/jobs/${jobs.custom}/plan`, TOKENS.reader)).json;
  assert.equal(plan.robot_name, 'long-links');
  const { page, errors } = browser;
  await login(page, pageBase, TOKENS.reader, `#/jobs/${jobs.custom}`);
  await page.waitForSelector('[data-testid=plan-view][data-state=ready]', { timeout: 30000 });
  assert.equal(await page.$('#robot-mismatch'), null, 'no robot-mismatch warning');
  const robot = jobs.customRobot, def = jobs.robot;
  const drawn = async () => page.$eval('[data-testid=manipulator]', (svg) => {
    const len = (l) => Math.hypot(l.x2.baseVal.value - l.x1.baseVal.value, l.y2.baseVal.value - l.y1.baseVal.value);
    const k = Number(svg.getAttribute('data-px-per-m'));
    return {
      robot: svg.getAttribute('data-robot'),
      l2: [...svg.querySelectorAll('line.link1')].map((l) => len(l) / k),
      l3: [...svg.querySelectorAll('line.link2')].map((l) => len(l) / k),
      warning: svg.querySelector('.closure-warning')?.textContent,
    };
  });
  const max = Number(await page.$eval('#time-slider', (s) => s.max));
  for (const k of [0, Math.round(max / 3), Math.round((2 * max) / 3), max]) {
    await page.$eval('#time-slider', (s, v) => { s.value = String(v); s.dispatchEvent(new Event('input')); }, k);
    const d = await drawn();
    assert.equal(d.robot, 'long-links');
    assert.equal(d.warning, '', `every chain closes at sample ${k}`);
    for (let i = 0; i < 3; i++) {
      // drawn from the plan's θ and the robot's lengths; the SVG stores sub-pixel coordinates
      assert.ok(Math.abs(d.l2[i] - robot.chains[i].l2) < 1e-6, `chain ${i + 1} l2 drawn ${d.l2[i]} m, robot ${robot.chains[i].l2} m`);
      assert.ok(Math.abs(d.l3[i] - robot.chains[i].l3) < 2e-3, `chain ${i + 1} l3 drawn ${d.l3[i]} m, robot ${robot.chains[i].l3} m`);
      assert.ok(Math.abs(d.l2[i] - def.chains[i].l2) > 0.05 * def.chains[i].l2, 'not the default robot\'s link');
    }
  }
  await page.evaluate(() => window.scrollTo(0, 0));
  await (await page.$('[data-testid=manipulator]')).screenshot({ path: artifact('manipulator-custom-robot.png') });
  assert.deepEqual(errors.filter((e) => !/Failed to load resource/.test(e)), []);
});

test('the role badge comes from GET /v1/whoami; no probe of the approval route', { skip }, async () => {
  const b2 = await openBrowser();
  try {
    await login(b2.page, pageBase, TOKENS.approver, `#/jobs/${jobs.baseline}`);
    await b2.page.waitForSelector('[data-testid=plan-view][data-state=ready]', { timeout: 30000 });
    assert.match(await b2.page.textContent('#role-badge'), /role: approver/);
    const me = (await call('GET', '/v1/whoami', TOKENS.approver)).json;
    assert.equal(me.role, 'approver');
    assert.match(await b2.page.getAttribute('#role-badge', 'title'), new RegExp(me.subject));
    await login(b2.page, pageBase, TOKENS.reader, `#/jobs/${jobs.baseline}`);
    await b2.page.waitForSelector('[data-testid=plan-view][data-state=ready]', { timeout: 30000 });
    assert.match(await b2.page.textContent('#role-badge'), /role: reader/);
    assert.equal(await b2.page.$('#approve-button'), null, 'a reader gets no Approve button');
    assert.ok(b2.requests.some((u) => u.endsWith('/v1/whoami')));
    assert.deepEqual(b2.requests.filter((u) => /\/approval$/.test(u)), [], 'no request to an approval route');
  } finally {
    await b2.close();
  }
});

test('the non-redundant baseline is shown infeasible and cannot be approved', { skip }, async () => {
  const { page } = browser;
  await login(page, pageBase, TOKENS.approver, `#/jobs/${jobs.baseline}`);
  await page.waitForSelector('[data-testid=plan-view][data-state=ready]', { timeout: 30000 });
  const feasible = (await call('GET', `/v1/jobs/${jobs.baseline}/plan`, TOKENS.reader)).json.feasible;
  assert.equal(await page.getAttribute('#feasibility-badge', 'data-feasible'), String(feasible));
  if (!feasible) {
    assert.ok((await page.$$('#violations-table tbody tr')).length >= 1);
    assert.equal(await page.isDisabled('#approve-button'), true);
  }
});

test('planner: approve button absent or disabled, and the service refuses', { skip }, async () => {
  const { page } = browser;
  await login(page, pageBase, TOKENS.planner, `#/jobs/${jobs.twoStage}`);
  await page.waitForSelector('[data-testid=plan-view][data-state=ready]', { timeout: 30000 });
  const btn = await page.$('#approve-button');
  assert.ok(btn === null || (await btn.isDisabled()), 'no enabled approve button for a planner');
  const r = await call('POST', `/v1/jobs/${jobs.baseline}/approval`, TOKENS.planner, { rig: 'rig-1' });
  assert.equal(r.status, 403);
});

test('compare two plans side by side on equal scales', { skip }, async () => {
  const { page } = browser;
  await login(page, pageBase, TOKENS.reader);
  for (const id of [jobs.twoStage, jobs.baseline]) {
    await page.waitForSelector(`#job-list tr[data-job-id="${id}"]`);
    await page.check(`#job-list tr[data-job-id="${id}"] [data-testid=compare-check]`);
  }
  await page.click('#compare-button');
  await page.waitForSelector('[data-testid=compare-view]', { timeout: 30000 });
  for (const id of ['plot-zeta', 'plot-theta', 'plot-currents-revolute']) {
    const fa = await plotFacts(page, `${id}-a`), fb = await plotFacts(page, `${id}-b`);
    assert.ok(fa.series[0].points >= jobs.plan.t.length * 0.95, `${id}-a points`);
    assert.deepEqual(fa.yticks, fb.yticks, `${id}: same y scale`);
    assert.deepEqual(fa.xticks, fb.xticks, `${id}: same x scale`);
  }
  assert.equal((await page.$$('[data-testid=manipulator-a], [data-testid=manipulator-b]')).length, 2);
  const m1 = await plotFacts(page, 'plot-metric-phi1-ab');
  assert.deepEqual(m1.series.map((x) => x.label[0]), ['A', 'B'], 'metric traces of both plans in one chart');
  await page.evaluate(() => window.scrollTo(0, 0));
  await page.screenshot({ path: artifact('compare.png'), fullPage: true });
});

test('every ES module the page imports is served as JavaScript, with the caching header of the page', { skip }, async () => {
  // follow the imports from the entry module, as the browser does
  const seen = new Set();
  const todo = ['/ui/app.js'];
  while (todo.length) {
    const p = todo.pop();
    if (seen.has(p)) continue;
    seen.add(p);
    const r = await fetch(`${base}${p}`);
    assert.equal(r.status, 200, p);
    assert.match(r.headers.get('content-type'), /^text\/javascript/, p);
    assert.equal(r.headers.get('cache-control'), 'no-cache', p);
    const text = await r.text();
    for (const m of text.matchAll(/^import .* from '(\.[^']+)';$/gm)) todo.push(new URL(m[1], `http://x${p}`).pathname);
  }
  assert.ok(seen.size >= 10, `only ${seen.size} modules: ${[...seen]}`);
  assert.equal((await fetch(`${base}/ui/js/no-such.js`)).status, 404);
  assert.equal((await fetch(`${base}/ui/js/..%2Fapp.js`)).status, 404);
});

test('at 1 400 px with an execution record: no sideways overflow; the Solver and Cost tables fit', { skip }, async () => {
  const recs = await call('GET', `/v1/jobs/${jobs.twoStage}/executions`, TOKENS.reader);
  assert.ok(recs.json.items.length >= 1, 'needs the execution record of the agent test');
  const b = await openBrowser({ width: 1400, height: 900 });
  try {
    await login(b.page, pageBase, TOKENS.approver, `#/jobs/${jobs.twoStage}`);
    await b.page.waitForSelector('[data-testid=plan-view][data-state=ready]', { timeout: 30000 });
    assert.match(await b.page.textContent('#executions'), /completed on rig-1/);
    for (const id of ['#solver-report', '#current-summary', '#phi-summary', '[data-testid=plot-torque-revolute]']) assert.ok(await b.page.$(id), id);
    const o = await overflowFacts(b.page);
    console.log(`1 400 px plan view: document ${o.scrollWidth}/${o.clientWidth} px, ${o.boxes} boxes checked, over: ${JSON.stringify(o.over)}`);
    // the screenshots first, so that a failure leaves them to look at
    await b.page.evaluate(() => window.scrollTo(0, 0));
    await b.page.screenshot({ path: artifact('plan-1400.png'), fullPage: true });
    await b.page.screenshot({ path: artifact('plan-1400-top.png') });
    assert.ok(o.boxes >= 30, `${o.boxes} boxes`);
    assert.ok(o.scrollWidth <= o.clientWidth, `page ${o.scrollWidth} px wide in a ${o.clientWidth} px window`);
    assert.deepEqual(o.over, []);
    // the comparison view at the same width
    await login(b.page, pageBase, TOKENS.reader, `#/compare/${jobs.twoStage}/${jobs.baseline}`);
    await b.page.waitForSelector('[data-testid=compare-view]', { timeout: 30000 });
    const c = await overflowFacts(b.page);
    console.log(`1 400 px compare view: document ${c.scrollWidth}/${c.clientWidth} px, ${c.boxes} boxes, over: ${JSON.stringify(c.over)}`);
    await b.page.evaluate(() => window.scrollTo(0, 0));
    await b.page.screenshot({ path: artifact('compare-1400.png'), fullPage: true });
    assert.ok(c.scrollWidth <= c.clientWidth);
    assert.deepEqual(c.over, []);
  } finally {
    await b.close();
  }
});

test('a cost the plan JSON writes as null is shown −∞; undefined means are —', { skip }, async () => {
  const raw = await (await fetch(`${base}/v1/jobs/${jobs.baseline}/plan`, { headers: { authorization: `Bearer ${TOKENS.reader}` } })).text();
  const plan = JSON.parse(raw);
  assert.equal(plan.feasible, false, 'the non-redundant baseline is infeasible on the default task');
  assert.match(raw, /"cost":null/, 'the model writes the −∞ cost as null');
  const { page } = browser;
  await login(page, pageBase, TOKENS.reader, `#/jobs/${jobs.baseline}`);
  await page.waitForSelector('[data-testid=plan-view][data-state=ready]', { timeout: 30000 });
  assert.equal(await page.textContent('[data-key="cost φ"]'), '−∞');
  assert.match(await page.textContent('#cost-note'), /singular or unreachable/);
  for (const [k, v] of [['φ1 mean', plan.summary.phi1], ['φ6 (N·m)', plan.summary.phi6]]) {
    if (v == null) assert.equal(await page.textContent(`[data-key="${k}"]`), '—', k);
  }
  // in the comparison, −∞ is the worse cost
  await login(page, pageBase, TOKENS.reader, `#/compare/${jobs.twoStage}/${jobs.baseline}`);
  await page.waitForSelector('[data-testid=compare-view]', { timeout: 30000 });
  const row = await page.$$eval('#compare-table tbody tr', (trs) => trs.map((tr) => [...tr.children].map((c) => ({ text: c.textContent, cls: c.className }))).find((r) => r[0].text.startsWith('cost')));
  assert.equal(row[2].text, '−∞');
  assert.match(row[2].cls, /worse/);
  assert.match(row[1].cls, /better/);
});

test('"needs the approver role" only where the plan can be approved', { skip }, async () => {
  const { page } = browser;
  const hint = async (id) => {
    await login(page, pageBase, TOKENS.planner, `#/jobs/${id}`);
    await page.waitForSelector('[data-testid=plan-view][data-state=ready]', { timeout: 30000 });
    return /approver role/.test(await page.textContent('#plan-view'));
  };
  // approved: nothing to approve until its run has a final record, then another run may be
  // approved (issue 23); infeasible: no role can approve it
  const ts = (await call('GET', `/v1/jobs/${jobs.twoStage}`, TOKENS.reader)).json;
  assert.ok(ts.approval);
  const again = !!(ts.execution && ts.execution.recorded);
  console.log(`two_stage job: approved, execution ${JSON.stringify(ts.execution)}: approvable again ${again}`);
  assert.equal(await hint(jobs.twoStage), again, 'approved plan: the hint only where another run can be approved');
  assert.equal(await hint(jobs.baseline), false, 'infeasible plan: no role hint');
  const custom = (await call('GET', `/v1/jobs/${jobs.custom}`, TOKENS.reader)).json;
  const approvable = custom.status === 'succeeded' && custom.feasible === true && !custom.approval;
  console.log(`custom-robot job: ${custom.status}, feasible ${custom.feasible}: approvable ${approvable}`);
  assert.equal(await hint(jobs.custom), approvable, 'the hint exactly where the service would accept an approval');
  if (approvable) assert.equal(await page.$('#approve-button'), null, 'a planner gets no button');
});

test('torques, velocities and det A are plotted with the plan\'s numbers', { skip }, async () => {
  const plan = jobs.plan;
  const n = plan.t.length;
  const { page } = browser;
  await login(page, pageBase, TOKENS.reader, `#/jobs/${jobs.twoStage}`);
  await page.waitForSelector('[data-testid=plan-view][data-state=ready]', { timeout: 30000 });
  const colOf = (rows, j, k = 1) => rows.map((r) => r[j]).filter((v) => v != null).map((v) => v * k);
  const expect = {
    'plot-torque-revolute': [0, 1, 2].map((j) => colOf(plan.torque, j)),
    'plot-torque-prismatic': [3, 4, 5].map((j) => colOf(plan.torque, j)),
    'plot-theta-dot': [0, 1, 2].map((j) => colOf(plan.theta_dot, j, 180 / Math.PI)),
    'plot-zeta-dot': [0, 1, 2].map((j) => colOf(plan.zeta_dot, j, 1000)),
    'plot-metric-det_a': [plan.metrics.det_a.filter((v) => v != null)],
  };
  for (const [id, cols] of Object.entries(expect)) {
    const series = await seriesFacts(page, id);
    assert.equal(series.length, cols.length, `${id}: ${cols.length} series`);
    series.forEach((s, i) => {
      const lo = Math.min(...cols[i]), hi = Math.max(...cols[i]);
      assert.equal(s.points, n, `${id}/${s.label}: one point per sample`);
      const tol = 1e-9 * Math.max(1, Math.abs(lo), Math.abs(hi));
      assert.ok(Math.abs(s.min - lo) <= tol && Math.abs(s.max - hi) <= tol, `${id}/${s.label}: drawn ${s.min}..${s.max}, plan ${lo}..${hi}`);
      assert.ok(Math.abs(s.drawnMax - hi) <= s.halfPixel && Math.abs(s.drawnMin - lo) <= s.halfPixel, `${id}/${s.label}: pixels stand for ${s.drawnMin}..${s.drawnMax}, plan ${lo}..${hi}`);
    });
    const f = await plotFacts(page, id);
    assert.ok(f.yticks.length >= 3 && f.labels.includes('t (s)'), id);
  }
  assert.ok((await plotFacts(page, 'plot-torque-revolute')).labels.includes('τ (N·m)'));
  assert.ok((await plotFacts(page, 'plot-theta-dot')).labels.includes('θ̇ (deg/s)'));
  assert.ok((await plotFacts(page, 'plot-zeta-dot')).labels.includes('ζ̇ (mm/s)'));
  assert.ok((await plotFacts(page, 'plot-metric-det_a')).limits.some((l) => l.value === 0), 'det A = 0 drawn');
});

test('each plot saves as a valid PNG and a standalone SVG', { skip }, async () => {
  const { page } = browser;
  await login(page, pageBase, TOKENS.reader, `#/jobs/${jobs.twoStage}`);
  await page.waitForSelector('[data-testid=plan-view][data-state=ready]', { timeout: 30000 });
  const plots = await page.$$eval('.plot-tools [data-testid=download-svg]', (bs) => bs.map((b) => b.getAttribute('data-plot')));
  const onPage = await page.$$eval('#plan-view svg[data-testid]', (ss) => ss.map((s) => s.getAttribute('data-testid')));
  assert.deepEqual([...plots].sort(), [...onPage].sort(), 'a save button pair for every plot and the drawing');
  assert.ok(plots.length >= 16, `${plots.length} plots`);
  for (const id of plots) {
    const onScreen = await page.$eval(`svg[data-testid="${id}"]`, (s) => ({ series: [...s.querySelectorAll('path.series')].map((p) => Number(p.getAttribute('data-points'))), vb: s.viewBox.baseVal.width, vh: s.viewBox.baseVal.height }));
    const svg = await download(page, `[data-testid=download-svg][data-plot="${id}"]`);
    assert.equal(svg.name, `${id}-${jobs.twoStage}.svg`);
    const sf = await svgFacts(page, svg.bytes.toString('utf8'));
    assert.equal(sf.error, null, `${id}.svg parses`);
    assert.equal(sf.root, 'svg');
    assert.equal(sf.ns, 'http://www.w3.org/2000/svg');
    assert.equal(Number(sf.width), onScreen.vb);
    assert.equal(sf.testid, id);
    assert.deepEqual(sf.series, onScreen.series, `${id}.svg has the plot's series`);
    assert.ok(sf.styled, `${id}.svg carries its styles`);
    assert.ok(sf.texts >= 3 && sf.cursor === 0, `${id}.svg: labels, no time cursor`);
    const png = await download(page, `[data-testid=download-png][data-plot="${id}"]`);
    assert.equal(png.name, `${id}-${jobs.twoStage}.png`);
    const pf = await pngFacts(page, png.bytes);
    assert.equal(pf.sig, '89504e470d0a1a0a', `${id}.png signature`);
    assert.equal(pf.ihdr, 'IHDR');
    assert.equal(pf.width, Math.round(onScreen.vb * 2));
    assert.equal(pf.height, Math.round(onScreen.vh * 2));
    assert.deepEqual([pf.headerWidth, pf.headerHeight], [pf.width, pf.height], `${id}.png: IHDR and the decoded image agree`);
    assert.ok(pf.inkShare > 0.005 && pf.inkShare < 0.6, `${id}.png is a drawing (${(pf.inkShare * 100).toFixed(1)} % ink)`);
    if (id === 'plot-torque-revolute') { fs.writeFileSync(artifact(`${id}.saved.png`), png.bytes); fs.writeFileSync(artifact(`${id}.saved.svg`), svg.bytes); }
  }
});
