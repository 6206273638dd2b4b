// Headless Debian chromium through playwright-core (no browser download).
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { chromium } from 'playwright-core';

export const CHROMIUM = process.env.CHROMIUM_PATH || '/usr/bin/chromium';
export const ARGS = ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
  '--disable-background-networking', '--disable-component-update', '--disable-sync'];

/** A fresh browser context (own user-data-dir); returns {ctx, page, close, errors}. */
export async function openBrowser({ width = 1600, height = 1000 } = {}) {
  const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'redres-chromium-'));
  const ctx = await chromium.launchPersistentContext(dir, {
    executablePath: CHROMIUM, headless: true, args: ARGS, viewport: { width, height }, deviceScaleFactor: 1,
  });
  const page = ctx.pages()[0] || (await ctx.newPage());
  const errors = [];
  const requests = [];
  page.on('request', (r) => requests.push(r.url()));
  page.on('pageerror', (e) => errors.push(`pageerror: ${e.message}`));
  page.on('console', (m) => { if (m.type() === 'error') errors.push(`console: ${m.text()}`); });
  return {
    ctx, page, errors, requests,
    async close() { await ctx.close(); fs.rmSync(dir, { recursive: true, force: true }); },
  };
}

export const artifactsDir = path.resolve(path.dirname(new URL(import.meta.url).pathname), '..', 'artifacts');
export function artifact(name) { fs.mkdirSync(artifactsDir, { recursive: true }); return path.join(artifactsDir, name); }

/** Put a token in localStorage for the origin, then load the page (optionally at a hash route). */
export async function login(page, base, token, hash = '') {
  await page.goto(`${base}/ui/`);
  await page.evaluate((t) => localStorage.setItem('redres.token', t), token);
  await page.goto(`${base}/ui/${hash}`);
  await page.reload();
  await page.waitForSelector('body[data-ready=true]');
}
