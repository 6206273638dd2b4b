// The review page against the Node mock of the service (lib/mock-server.mjs): every view and
// interaction, independent of the Rust build. The must-show run against `redres serve` is real.test.mjs.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { startMock } from '../lib/mock-server.mjs';
import { openBrowser, login, artifact } from '../lib/browser.mjs';
import { checkPlanView, checkAnimation, checkSeek, approveViaUi, plotFacts } from '../lib/checks.mjs';
import { loadJson } from '../lib/plangen.mjs';

let mock, browser;
const robot = loadJson('robot.default.json');
const byStrategy = (s) => [...mock.jobs.values()].find((r) => r.job.strategy === s && r.job.status === 'succeeded');

before(async () => {
  mock = await startMock();
  browser = await openBrowser();
});
after(async () => {
  await browser?.close();
  await mock?.close();
});

test('job list: rows with strategy, status, progress; click opens the plan', async () => {
  const { page } = browser;
  await login(page, mock.url, 'a-token');
  const rows = await page.$$eval('#job-list tbody tr[data-job-id]', (trs) => trs.map((tr) => ({ id: tr.dataset.jobId, status: tr.dataset.status, text: tr.textContent, bars: tr.querySelectorAll('[data-testid=job-progress] .bar').length })));
  assert.equal(rows.length, 5);
  assert.ok(rows.every((r) => r.bars === 1));
  assert.ok(rows.some((r) => r.text.includes('two_stage')));
  assert.ok(rows.some((r) => r.status === 'failed'));
  assert.match(await page.textContent('#role-badge'), /approver/);
  const ts = byStrategy('two_stage');
  await page.click(`#job-list tr[data-job-id="${ts.job.id}"] td:nth-child(3)`);
  await page.waitForSelector('[data-testid=plan-view][data-state=ready]');
  assert.equal(await page.textContent('#plan-job-id'), ts.job.id);
});

test('plan view: plots, manipulator, limits, execution overlay, animation, approval', async () => {
  const { page, errors } = browser;
  const ts = byStrategy('two_stage');
  await login(page, mock.url, 'a-token', `#/jobs/${ts.job.id}`);
  await page.waitForSelector('[data-testid=plan-view][data-state=ready]');
  assert.equal(await page.getAttribute('#feasibility-badge', 'data-feasible'), 'true');
  await checkPlanView(page, { samples: ts.plan.t.length, robot });
  // execution record overlaid dashed on the currents and positions
  const cur = await plotFacts(page, 'plot-currents-prismatic');
  assert.equal(cur.series.filter((s) => /measured/.test(s.kind)).length, 3);
  assert.ok((await plotFacts(page, 'plot-zeta')).series.some((s) => /reference/.test(s.kind)), 'stage-1 reference drawn');
  await checkAnimation(page);
  await checkSeek(page);
  await page.$eval('#time-slider', (s) => { s.value = String(Math.round(s.max / 2)); s.dispatchEvent(new Event('input')); });
  await page.evaluate(() => window.scrollTo(0, 0));
  await page.screenshot({ path: artifact('mock-plan.png'), fullPage: true });
  assert.equal(await page.isDisabled('#approve-button'), false);
  const ap = await approveViaUi(page, 'rig-7');
  assert.equal(ap.rig, 'rig-7');
  assert.match(ap.sha, /^[0-9a-f]{64}$/);
  assert.equal(mock.jobs.get(ts.job.id).job.approval.rig, 'rig-7');
  assert.equal(await page.isDisabled('#approve-button'), true, 'already approved');
  assert.deepEqual(errors.filter((e) => !/Failed to load resource/.test(e)), []);
  const foreign = browser.requests.filter((u) => !u.startsWith(mock.url) && !u.startsWith('data:'));
  assert.deepEqual(foreign, [], 'offline: nothing fetched from elsewhere');
});

test('infeasible plan: badge, violations table, approve disabled', async () => {
  const { page } = browser;
  const nr = byStrategy('non_redundant');
  await login(page, mock.url, 'a-token', `#/jobs/${nr.job.id}`);
  await page.waitForSelector('[data-testid=plan-view][data-state=ready]');
  assert.equal(await page.getAttribute('#feasibility-badge', 'data-feasible'), 'false');
  const kinds = await page.$$eval('#violations-table tbody tr', (trs) => trs.map((t) => t.dataset.kind));
  assert.deepEqual(kinds, ['parallel_singularity', 'serial_singularity']);
  // each violation's margin: none for a sign change, the excess in the limit's units otherwise
  const over = await page.$$eval('#violations-table tbody [data-testid=violation-excess]', (tds) => tds.map((t) => t.textContent.trim()));
  assert.deepEqual(over, ['—', '+0.0060']);
  assert.equal(await page.isDisabled('#approve-button'), true);
  await checkPlanView(page, { samples: nr.plan.t.length, motors: 3, robot });
  const pr = await plotFacts(page, 'plot-currents-prismatic');
  assert.equal(pr.series.length, 0);
});

test('planner: no approve button', async () => {
  const { page } = browser;
  const ts = byStrategy('direct_global');
  await login(page, mock.url, 'p-token', `#/jobs/${ts.job.id}`);
  await page.waitForSelector('[data-testid=plan-view][data-state=ready]');
  assert.match(await page.textContent('#role-badge'), /planner/);
  assert.equal(await page.$('#approve-button'), null);
  assert.ok(await page.$('#approve-not-allowed'));
});

test('compare two plans side by side on equal scales', async () => {
  const { page } = browser;
  await login(page, mock.url, 'r-token');
  const a = byStrategy('direct_global'), b = byStrategy('local');
  await page.check(`#job-list tr[data-job-id="${a.job.id}"] [data-testid=compare-check]`);
  assert.equal(await page.isDisabled('#compare-button'), true);
  await page.check(`#job-list tr[data-job-id="${b.job.id}"] [data-testid=compare-check]`);
  await page.click('#compare-button');
  await page.waitForSelector('[data-testid=compare-view]');
  for (const id of ['plot-zeta', 'plot-theta', 'plot-currents-revolute', 'plot-currents-prismatic']) {
    const fa = await plotFacts(page, `${id}-a`), fb = await plotFacts(page, `${id}-b`);
    assert.ok(fa.series[0].points > 100 && fb.series[0].points > 100);
    assert.deepEqual(fa.yticks, fb.yticks, `${id}: same y scale`);
    assert.deepEqual(fa.xticks, fb.xticks, `${id}: same x scale`);
  }
  // local (peakScale 2.2) is over its peak current: the summary marks it
  assert.equal(await page.$$eval('[data-testid=manipulator-a], [data-testid=manipulator-b]', (e) => e.length), 2);
  const m1 = await plotFacts(page, 'plot-metric-phi1-ab');
  assert.deepEqual(m1.series.map((x) => x.label[0]), ['A', 'B'], 'metric traces of both plans in one chart');
  assert.match(await page.textContent('#compare-table'), /max \|i\| ζ3/);
  assert.equal(await page.getAttribute('#feasibility-badge-b', 'data-feasible'), 'false');
  await page.evaluate(() => window.scrollTo(0, 0));
  await page.screenshot({ path: artifact('mock-compare.png'), fullPage: true });
});

test('the role comes from GET /v1/whoami; nothing probes the approval route', async () => {
  const b2 = await openBrowser();
  try {
    const rec = [...mock.jobs.values()].find((r) => r.job.strategy === 'two_stage');
    await login(b2.page, mock.url, 'p-token', `#/jobs/${rec.job.id}`);
    await b2.page.waitForSelector('[data-testid=plan-view][data-state=ready]');
    assert.match(await b2.page.textContent('#role-badge'), /role: planner/);
    assert.equal(await b2.page.$('#approve-button'), null);
    await login(b2.page, mock.url, 'a-token', `#/jobs/${rec.job.id}`);
    await b2.page.waitForSelector('[data-testid=plan-view][data-state=ready]');
    assert.match(await b2.page.textContent('#role-badge'), /role: approver/);
    assert.ok(await b2.page.$('#approve-button'), 'an approver gets the Approve button');
    assert.ok(b2.requests.some((u) => u.endsWith('/v1/whoami')), 'asked /v1/whoami');
    assert.deepEqual(b2.requests.filter((u) => /\/approval$/.test(u)), [], 'no request to an approval route');
  } finally {
    await b2.close();
  }
});

test('submitting a job shows it queued then succeeded in the list', async () => {
  const { page } = browser;
  await login(page, mock.url, 'r-token');
  const res = await fetch(`${mock.url}/v1/jobs`, { method: 'POST', headers: { authorization: 'Bearer p-token', 'content-type': 'application/json' }, body: JSON.stringify({ task: loadJson('task.default.json'), strategy: 'two_stage' }) });
  assert.equal(res.status, 202);
  const { id } = await res.json();
  await page.click('#refresh-jobs');
  await page.waitForSelector(`#job-list tr[data-job-id="${id}"]`);
  await page.waitForSelector(`#job-list tr[data-job-id="${id}"][data-status=succeeded]`, { timeout: 10000 });
});

test('the approver-role hint only on plans that can be approved; −∞ cost', async () => {
  const { page } = browser;
  const panel = async (rec) => {
    await login(page, mock.url, 'p-token', `#/jobs/${rec.job.id}`);
    await page.waitForSelector('[data-testid=plan-view]');
    await page.waitForFunction(() => document.querySelector('[data-testid=plan-view]').dataset.state !== 'loading');
    return page.textContent('#plan-view');
  };
  const approvable = (rec) => rec.job.status === 'succeeded' && rec.plan.feasible && !rec.job.approval;
  const recs = [...mock.jobs.values()];
  assert.ok(recs.some(approvable) && recs.some((r) => !approvable(r)), 'both kinds in the mock');
  for (const rec of recs) {
    const text = await panel(rec);
    assert.equal(/approver role/.test(text), approvable(rec), `${rec.job.strategy} ${rec.job.status} feasible ${rec.plan.feasible}: ${text.slice(0, 200)}`);
  }
  const nr = byStrategy('non_redundant');
  assert.equal(nr.plan.cost, null);
  await panel(nr);
  assert.equal(await page.textContent('[data-key="cost φ"]'), '−∞');
});
