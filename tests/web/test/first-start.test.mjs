// Must show (issue 25, Deliver 1): the first start of `redres serve` with no token configured,
// on a loopback address, prints a URL of the review page that carries a fresh admin token in its
// fragment. That URL, opened as printed, gives a working page (the token's role shown, the job
// list loaded, a job submitted with that token listed), and the token is gone from the address
// bar. The data directory holds the token's SHA-256 and not the token; a second start prints no
// token, says where the digest is, and the first token still works.
import { test, after } from 'node:test';
import assert from 'node:assert/strict';
import { spawn } from 'node:child_process';
import crypto from 'node:crypto';
import fs from 'node:fs';
import net from 'node:net';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { openBrowser } from '../lib/browser.mjs';
import { loadJson } from '../lib/plangen.mjs';

const here = path.dirname(fileURLToPath(import.meta.url));
const BIN = process.env.REDRES_BIN || path.resolve(here, '..', '..', '..', 'target', 'debug', 'redres');
const skip = !fs.existsSync(BIN) && process.env.REDRES_WEB_ALLOW_NO_BIN === '1' ? `no binary at ${BIN}` : false;

const dataDir = fs.mkdtempSync(path.join(os.tmpdir(), 'redres-first-start-'));
let proc = null;
let browser = null;

function freePort() {
  return new Promise((resolve, reject) => {
    const s = net.createServer();
    s.on('error', reject);
    s.listen(0, '127.0.0.1', () => { const p = s.address().port; s.close(() => resolve(p)); });
  });
}

// `redres serve` as a new user starts it: no config, no REDRES_TOKENS. Resolves once it
// answers /healthz, with everything it wrote to stdout and stderr so far (and later, in .out()).
async function serve(port) {
  const env = { ...process.env };
  for (const k of Object.keys(env)) if (k.startsWith('REDRES_')) delete env[k];
  let out = '';
  const p = spawn(BIN, ['serve', '--bind', `127.0.0.1:${port}`, '--data-dir', dataDir], { env, stdio: ['ignore', 'pipe', 'pipe'] });
  p.stdout.on('data', (d) => { out += d; });
  p.stderr.on('data', (d) => { out += d; });
  const t0 = Date.now();
  for (;;) {
    if (p.exitCode != null) throw new Error(`redres serve exited ${p.exitCode}:\n${out}`);
    try { if ((await fetch(`http://127.0.0.1:${port}/healthz`)).ok) break; } catch { /* not yet */ }
    if (Date.now() - t0 > 30000) throw new Error(`redres serve not healthy after 30 s:\n${out}`);
    await new Promise((r) => setTimeout(r, 100));
  }
  // the announcement follows the "listening on" line: give it a moment to be flushed
  for (let i = 0; i < 50 && !/redres: (first start|no token configured)/.test(out); i++) await new Promise((r) => setTimeout(r, 100));
  return { proc: p, out: () => out };
}

async function stop(p) {
  if (!p || p.exitCode != null) return;
  p.kill('SIGTERM');
  await new Promise((r) => { const t = setTimeout(() => { p.kill('SIGKILL'); r(); }, 10000); p.on('exit', () => { clearTimeout(t); r(); }); });
}

after(async () => {
  await browser?.close();
  await stop(proc);
  fs.rmSync(dataDir, { recursive: true, force: true });
});

test('first start: the printed URL opens a working page, and the token leaves the address bar', { skip }, async () => {
  const port = await freePort();
  const s = await serve(port);
  proc = s.proc;
  const printed = s.out();
  const m = /(http:\/\/127\.0\.0\.1:\d+\/ui\/#token=(rr_[0-9a-f]{64}))\s/.exec(printed);
  assert.ok(m, `no review-page URL with a token printed:\n${printed}`);
  const [, url, token] = m;
  assert.equal(url, `http://127.0.0.1:${port}/ui/#token=${token}`);

  // the data directory keeps the digest, never the token, readable by its owner only
  const file = path.join(dataDir, 'first-start-token.toml');
  const text = fs.readFileSync(file, 'utf8');
  const digest = crypto.createHash('sha256').update(token).digest('hex');
  assert.ok(text.includes(digest), text);
  assert.ok(!text.includes(token), 'the token itself is stored');
  assert.equal(fs.statSync(file).mode & 0o777, 0o600);
  assert.ok(printed.includes(file) || printed.includes('first-start-token.toml'), `the output names the digest's file:\n${printed}`);

  // a job submitted with that token, to see it listed on the page
  const sub = await fetch(`http://127.0.0.1:${port}/v1/jobs`, {
    method: 'POST', headers: { authorization: `Bearer ${token}`, 'content-type': 'application/json' },
    body: JSON.stringify({ task: loadJson('task.default.json'), strategy: 'non_redundant' }),
  });
  const subText = await sub.text();
  assert.equal(sub.status, 202, subText);
  const job = JSON.parse(subText).id;

  browser = await openBrowser();
  const { page, errors, requests } = browser;
  await page.goto(url);
  await page.waitForSelector('body[data-ready=true]');
  assert.equal(page.url(), `http://127.0.0.1:${port}/ui/`, 'the token is still in the address bar');
  assert.ok(!(await page.evaluate(() => location.href)).includes(token));
  assert.equal(await page.evaluate(() => localStorage.getItem('redres.token')), token, 'the token is stored as a pasted one');
  assert.equal((await page.textContent('#role-badge')).trim(), 'role: admin');
  await page.waitForSelector(`#job-list tr[data-job-id="${job}"]`);
  // the page no longer asks for a token it has
  assert.doesNotMatch(await page.textContent('#content'), /Enter a token/);
  // no request the page made carries the token in its URL (the navigation to the printed URL
  // itself aside: its fragment stays in the browser)
  const leaked = requests.filter((r) => r !== url && r.includes(token));
  assert.deepEqual(leaked, [], 'a request carried the token in its URL');
  // a reload keeps working (the token came from storage, the URL has none)
  await page.reload();
  await page.waitForSelector('body[data-ready=true]');
  assert.equal((await page.textContent('#role-badge')).trim(), 'role: admin');
  assert.deepEqual(errors, []);

  // second start: no new token printed, where the digest lives said, the first token still works
  await stop(proc);
  const port2 = await freePort();
  const s2 = await serve(port2);
  proc = s2.proc;
  const again = s2.out();
  assert.ok(!/#token=/.test(again) && !/rr_[0-9a-f]{64}/.test(again), `a token printed on the second start:\n${again}`);
  assert.match(again, /first-start-token\.toml/);
  assert.match(again, /delete that\s+(redres: )?file/);
  const who = await fetch(`http://127.0.0.1:${port2}/v1/whoami`, { headers: { authorization: `Bearer ${token}` } });
  assert.equal(who.status, 200);
  assert.equal((await who.json()).role, 'admin');
  assert.equal(fs.readFileSync(file, 'utf8'), text, 'the digest file changed on the second start');
});
