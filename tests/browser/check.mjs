// The real-browser check of flapsweep's web page: Debian's chromium (never a downloaded
// browser) driven by playwright-core against a running server.
//
//   FLAPSWEEP_URL        the server, e.g. http://127.0.0.1:8080 (required)
//   FLAPSWEEP_SWEEP_ID   a submitted 4-point frequency sweep (12, 13, 14, 15 Hz), still running (required)
//   SCREENSHOT_DIR       where the screenshots go (default target/screenshots)
//   CHROMIUM             the browser binary (default /usr/bin/chromium)
//   FLAPSWEEP_API_TOKEN  the server's API token, when it has one
//
// Prints one line per passed check, then "N passed, M failed"; exits 1 at the first failure,
// naming the check (and leaving SCREENSHOT_DIR/failure-N.png).

import { mkdir, stat } from 'node:fs/promises';
import { chromium } from 'playwright-core';

const BASE = (process.env.FLAPSWEEP_URL ?? '').replace(/\/+$/, '');
const SWEEP_ID = process.env.FLAPSWEEP_SWEEP_ID ?? '';
const SHOTS = process.env.SCREENSHOT_DIR || 'target/screenshots';
const TOKEN = process.env.FLAPSWEEP_API_TOKEN || '';
const SIZES = [[1280, 800], [390, 844]];
const VIEWS = ['list', 'detail', 'point', 'form', 'form-error'];
const CHEAP = { elements: 4, aero_stations: 10, steps_per_cycle: 300, min_cycles: 2, max_cycles: 2 };
const FINISH_MS = 90_000;
/** How long the page may take to show what a request answered (a loaded CI machine is slow). */
const UI_MS = 30_000;
const CHECK_MS = 150_000;
const MAX_FIRST_LOAD = 200 * 1024;
const INTERACTIVE = 'a[href], button, input, select, textarea, summary, [tabindex]:not([tabindex="-1"])';

if (!BASE || !/^\d+$/.test(SWEEP_ID)) {
  console.log('FAIL setup: check.mjs needs FLAPSWEEP_URL (http://HOST:PORT) and FLAPSWEEP_SWEEP_ID (a sweep id)');
  process.exit(1);
}

let passed = 0;
let browser;
let page;
/** Console errors, page errors and CSP violations seen so far (check 10). */
const problems = [];
/** "Failed to load resource" errors the current step provokes on purpose (the form's 422). */
let expectedFailedLoads = 0;

async function main() {
  await mkdir(SHOTS, { recursive: true });
  browser = await chromium.launch({
    executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
    args: ['--no-sandbox', '--headless=new'],
  });
  const context = await watchedContext();
  page = await context.newPage();

  await check(1, 'the list shows the sweep and it reaches completed without a reload', listGoesLive);
  await check(9, 'first load of / transfers at most 200 KB', firstLoadSize);
  const newSweep = await check(2, 'the form shows the API error next to its field, then submits', submitForm);
  await check(3, 'the new sweep reaches 100 % live and shows completed', () => newSweepFinishes(newSweep));
  await check(4, 'clicking the thrust header sorts the results ascending, then descending', sortByThrust);
  await check(5, 'the plot has one circle per done point', plotCircles);
  await check(6, 'the feasibility panel shows the API thresholds at 23.2 g', thresholds);
  const hash = await check(12, 'the point view opens from the results and links back to its sweep', detailAndPointShots);
  await check(7, 'Cancel (confirmed) cancels a running sweep; Delete removes it', cancelAndDelete);
  await check(8, 'Tab reaches every control of each view, and each has an accessible name', () => tabEverywhere(hash));
  await check(10, 'no console errors, page errors or CSP violations', noProblems);
  await check(11, `screenshots of ${VIEWS.length} views at ${SIZES.length} sizes`, screenshotsExist);
  await browser.close();
  console.log(`${passed} passed, 0 failed`);
}

/** Runs one check with a timeout; prints its line, or fails the run. */
async function check(n, name, fn) {
  let timer;
  try {
    const timeout = new Promise((_, reject) => {
      timer = setTimeout(() => reject(new Error(`timed out after ${CHECK_MS / 1000} s`)), CHECK_MS);
    });
    const result = await Promise.race([fn(), timeout]);
    passed += 1;
    console.log(`ok ${n} - ${name}${typeof result === 'string' && result.length < 80 ? ` (${result})` : ''}`);
    return result;
  } catch (e) {
    console.log(`FAIL ${n} - ${name}: ${e.message.split('\n')[0]}`);
    if (e.message.includes('\n')) console.log(e.message);
    await page?.screenshot({ path: `${SHOTS}/failure-${n}.png`, fullPage: true }).catch(() => {});
    console.log(`${passed} passed, 1 failed`);
    await browser?.close().catch(() => {});
    process.exit(1);
  } finally {
    clearTimeout(timer);
  }
}

function assert(condition, message) {
  if (!condition) throw new Error(message);
}

/** A browser context that records console errors, page errors and CSP violations. */
async function watchedContext() {
  const context = await browser.newContext({ viewport: { width: 1280, height: 800 } });
  await context.exposeBinding('__cspViolation', ({ page: p }, text) => problems.push(`CSP violation on ${p.url()}: ${text}`));
  await context.addInitScript((token) => {
    if (token) sessionStorage.setItem('flapsweep.token', token);
    document.addEventListener('securitypolicyviolation', (e) => {
      window.__cspViolation(`${e.violatedDirective} blocked ${e.blockedURI || 'inline'} (${e.sourceFile}:${e.lineNumber})`);
    });
  }, TOKEN);
  context.on('page', (p) => {
    p.on('console', (m) => {
      if (m.type() !== 'error') return;
      if (m.text().startsWith('Failed to load resource') && expectedFailedLoads > 0) {
        expectedFailedLoads -= 1;
        return;
      }
      problems.push(`console error on ${p.url()}: ${m.text()} (${m.location().url})`);
    });
    p.on('pageerror', (e) => problems.push(`page error on ${p.url()}: ${e.message}`));
  });
  return context;
}

async function api(path) {
  const response = await fetch(`${BASE}${path}`);
  assert(response.ok, `GET ${path} answered ${response.status}`);
  return response.json();
}

async function shots(view) {
  for (const [width, height] of SIZES) {
    await page.setViewportSize({ width, height });
    await page.waitForTimeout(300);
    await page.screenshot({ path: `${SHOTS}/${view}-${width}.png`, fullPage: true });
  }
  await page.setViewportSize({ width: 1280, height: 800 });
}

/** Marks the document, so that a later look can tell it was not reloaded. */
const markDocument = () => page.evaluate(() => { window.__sameDocument = true; });
async function assertSameDocument(what) {
  assert(await page.evaluate(() => window.__sameDocument === true), `the page was reloaded while ${what}`);
}

// 9
async function firstLoadSize() {
  const fresh = await watchedContext();
  const p = await fresh.newPage();
  const sizes = [];
  p.on('response', (r) => sizes.push(r.body().then((b) => b.length, () => 0)));
  await p.goto(`${BASE}/`, { waitUntil: 'networkidle' });
  await p.locator('#sweeps tbody tr').first().waitFor();
  const total = (await Promise.all(sizes)).reduce((a, b) => a + b, 0);
  await fresh.close();
  assert(total <= MAX_FIRST_LOAD, `${sizes.length} responses, ${total} bytes (limit ${MAX_FIRST_LOAD})`);
  return `${sizes.length} responses, ${(total / 1024).toFixed(1)} KB`;
}

// 1
async function listGoesLive() {
  await page.goto(`${BASE}/`);
  const row = page.locator(`#sweeps tr[data-sweep-id="${SWEEP_ID}"]`);
  await row.waitFor({ timeout: UI_MS }).catch(() => {
    throw new Error(`sweep ${SWEEP_ID} is not listed on / after ${UI_MS / 1000} s`);
  });
  await markDocument();
  const first = await row.locator('[data-status]').getAttribute('data-status');
  // Live means watched: a sweep that was over before the page saw it proves nothing.
  assert(first !== 'completed', `sweep ${SWEEP_ID} was already completed when the list opened; give it longer points`);
  await page.waitForFunction((id) => document.querySelector(`#sweeps tr[data-sweep-id="${id}"] [data-status]`)
    ?.dataset.status === 'completed', SWEEP_ID, { timeout: FINISH_MS, polling: 250 });
  await assertSameDocument('waiting for the sweep to complete');
  const bar = await row.locator('progress').evaluate((el) => ({ value: el.value, name: el.getAttribute('aria-label') }));
  assert(bar.value === 1, `the row's progress bar is at ${bar.value}, not 1`);
  assert(bar.name, 'the progress bar has no accessible name');
  await shots('list');
  return `first seen ${first}`;
}

// 2
async function submitForm() {
  await page.goto(`${BASE}/new`);
  await page.locator('#vary-0-count').waitFor();
  await shots('form');
  await markDocument();
  await page.fill('#sweep-name', 'browser check: form');
  await page.fill('#vary-0-start', '12');
  await page.fill('#vary-0-stop', '13');
  await page.fill('#vary-0-count', '0');
  expectedFailedLoads = 1;
  const [bad] = await Promise.all([
    page.waitForResponse((r) => r.url() === `${BASE}/api/sweeps` && r.request().method() === 'POST'),
    page.click('#submit-sweep'),
  ]);
  const { error } = await bad.json();
  assert(bad.status() === 422 || bad.status() === 400, `count 0 was answered ${bad.status()}, not 422`);
  assert(error.field.startsWith('vary.frequency_hz'), `the API named field ${error.field}, not vary.frequency_hz…`);
  const control = error.field === 'vary.frequency_hz.count' ? '#vary-0-count' : '#vary-0-field';
  await page.waitForFunction((sel) => document.querySelector(sel)?.getAttribute('aria-invalid') === 'true', control, { timeout: UI_MS });
  const shown = await page.evaluate((sel) => {
    const el = document.querySelector(sel);
    const notes = (el.getAttribute('aria-describedby') ?? '').split(/\s+/).map((id) => document.getElementById(id))
      .filter((n) => n?.classList.contains('field-error'));
    return {
      text: notes.map((n) => n.textContent).join(' '),
      adjacent: notes.some((n) => n.closest('.field') === el.closest('.field') && n.checkVisibility()),
      focused: document.activeElement === el,
    };
  }, control);
  assert(shown.text.includes(error.message), `${control} is not described by "${error.message}" (it says "${shown.text}")`);
  assert(shown.adjacent, `the error of ${control} is not shown next to it`);
  assert(shown.focused, `${control} is not focused after the error`);
  expectedFailedLoads = 0;
  await shots('form-error');

  await page.fill('#vary-0-count', '2');
  const fields = Object.entries(CHEAP);
  for (let i = 0; i < fields.length; i += 1) {
    await page.click('#add-override');
    await page.selectOption(`#override-${i}-field`, fields[i][0]);
    await page.fill(`#override-${i}-value`, String(fields[i][1]));
  }
  const [good] = await Promise.all([
    page.waitForResponse((r) => r.url() === `${BASE}/api/sweeps` && r.request().method() === 'POST'),
    page.click('#submit-sweep'),
  ]);
  assert(good.status() === 201, `the fixed form was answered ${good.status()}: ${await good.text()}`);
  const { id } = await good.json();
  await page.waitForURL(`${BASE}/sweeps/${id}`, { timeout: UI_MS });
  await assertSameDocument('submitting');
  return `sweep ${id}`;
}

// 3
async function newSweepFinishes(created) {
  await page.locator('#progress-text').waitFor();
  const first = (await page.locator('#progress-text').textContent()).trim();
  assert(first !== '100 %', `sweep ${created} was at 100 % when its page opened: nothing was watched live`);
  await page.waitForFunction(() => document.getElementById('progress-text')?.textContent.trim() === '100 %'
    && document.querySelector('#sweep-status [data-status]')?.dataset.status === 'completed', null,
  { timeout: FINISH_MS, polling: 250 });
  await assertSameDocument(`following ${created}`);
  return `${created}, first seen at ${first}`;
}

/** Waits for the results table to be loaded (not busy) with at least minRows rows. */
async function resultsReady(minRows = 0) {
  await page.waitForFunction((n) => {
    const table = document.getElementById('results');
    return table?.getAttribute('aria-busy') === 'false' && table.tBodies[0].rows.length >= n;
  }, minRows, { timeout: UI_MS });
}

async function thrustValues() {
  return page.$$eval('#results tbody td[data-column="mean_thrust_gf"]',
    (tds) => tds.map((td) => td.dataset.value).filter((v) => v != null).map(Number));
}

// 4
async function sortByThrust() {
  await page.goto(`${BASE}/sweeps/${SWEEP_ID}`);
  await resultsReady(1);
  const header = page.locator('#results th[data-column="mean_thrust_gf"]');
  for (const [order, ok] of [['ascending', (a, b) => a <= b], ['descending', (a, b) => a >= b]]) {
    await header.locator('button').click();
    await page.waitForFunction((o) => document.querySelector('#results th[data-column="mean_thrust_gf"]')
      ?.getAttribute('aria-sort') === o, order, { timeout: UI_MS });
    await resultsReady();
    const values = await thrustValues();
    assert(values.length >= 2, `only ${values.length} thrust values in the table`);
    assert(values.every((v, i) => i === 0 || ok(values[i - 1], v)), `thrust not ${order}: ${values.join(', ')}`);
  }
  return `${(await thrustValues()).length} rows`;
}

// 5
async function plotCircles() {
  const plot = page.locator('#plot');
  await page.waitForFunction(() => {
    const img = document.getElementById('plot');
    return img && !img.hidden && img.complete && img.naturalWidth > 0;
  }, null, { timeout: UI_MS });
  const circles = await plot.evaluate(async (img) => {
    const svg = await (await fetch(img.src)).text();
    return (svg.match(/<circle\b/g) ?? []).length;
  });
  const { total } = await api(`/api/sweeps/${SWEEP_ID}/results?status=done&limit=1`);
  assert(circles === total, `${circles} circles in the plot, ${total} done points`);
  assert((await plot.getAttribute('alt'))?.trim(), 'the plot has no alt text');
  return `${circles} circles`;
}

// 6
async function thresholds() {
  assert(await page.inputValue('#weight-g') === '23.2', 'the weight input does not default to 23.2');
  const report = await api(`/api/sweeps/${SWEEP_ID}/feasibility?weight_g=23.2`);
  assert(report.thresholds.length > 0, `the API reports no threshold for sweep ${SWEEP_ID} at 23.2 g, so there is nothing to compare`);
  await page.waitForFunction((n) => document.querySelectorAll('#feasibility .threshold').length === n,
    report.thresholds.length, { timeout: UI_MS });
  const shown = await page.$$eval('#feasibility .threshold', (els) => els.map((el) => ({
    parameter: el.dataset.parameter, value: Number(el.dataset.value), text: el.textContent,
  })));
  report.thresholds.forEach((t, i) => {
    const s = shown[i];
    const digits = String(Number(t.value.toPrecision(5)));
    assert(s.parameter === t.parameter, `threshold ${i} is for ${s.parameter}, the API's for ${t.parameter}`);
    assert(Math.abs(s.value - t.value) <= 1e-9, `threshold ${i}: data-value ${s.value}, the API's ${t.value}`);
    assert(s.text.includes(`${t.parameter} = ${digits}`), `threshold ${i} reads "${s.text}", not "${t.parameter} = ${digits}"`);
  });
  return shown.map((s) => s.text.split(' at ')[0]).join('; ');
}

// 12 (and the detail and point screenshots)
async function detailAndPointShots() {
  await page.waitForFunction(() => [...document.querySelectorAll('img.plot')]
    .every((img) => img.hidden || (img.complete && img.naturalWidth > 0)), null, { timeout: UI_MS });
  await shots('detail');
  const link = page.locator('#results tbody a[href^="/points/"]').first();
  const href = await link.getAttribute('href');
  await link.click();
  await page.waitForURL(`${BASE}${href}`);
  await page.locator('#design').waitFor({ timeout: UI_MS });
  await page.waitForFunction(() => [...document.querySelectorAll('img.plot')]
    .every((img) => img.complete), null, { timeout: UI_MS });
  const back = await page.locator('.crumbs a').getAttribute('href');
  assert(back === `/sweeps/${SWEEP_ID}`, `the point's back link goes to ${back}`);
  await shots('point');
  return href.split('?')[0].split('/').pop();
}

// 7
async function cancelAndDelete() {
  const request = {
    name: 'browser check: cancel',
    base: 'seed',
    overrides: CHEAP,
    vary: { frequency_hz: { start: 8, stop: 16, count: 60 } },
    tags: ['browser-check'],
  };
  const created = await page.evaluate(async ({ body, token }) => {
    const headers = { 'Content-Type': 'application/json' };
    if (token) headers.Authorization = `Bearer ${token}`;
    const r = await fetch('/api/sweeps', { method: 'POST', headers, body: JSON.stringify(body) });
    return { status: r.status, body: await r.json() };
  }, { body: request, token: TOKEN });
  assert(created.status === 201, `submitting the sweep to cancel answered ${created.status}: ${JSON.stringify(created.body)}`);
  const { id } = created.body;
  await page.goto(`${BASE}/sweeps/${id}`);
  const cancel = page.locator('#cancel');
  await cancel.waitFor({ timeout: UI_MS });
  page.once('dialog', (d) => d.accept());
  await cancel.click();
  await page.waitForFunction(() => document.querySelector('#sweep-status [data-status]')?.dataset.status === 'cancelled',
    null, { timeout: UI_MS });
  assert(await cancel.isHidden(), 'Cancel is still shown on a cancelled sweep');
  page.once('dialog', (d) => d.accept());
  await page.click('#delete');
  await page.waitForURL(`${BASE}/`, { timeout: UI_MS });
  await page.locator('#sweeps tbody tr').first().waitFor();
  assert(await page.locator(`#sweeps tr[data-sweep-id="${id}"]`).count() === 0, `sweep ${id} is still listed after Delete`);
  return `sweep ${id}`;
}

// 8
async function tabEverywhere(hash) {
  const views = [
    ['list', '/', '#sweeps tbody tr'],
    ['detail', `/sweeps/${SWEEP_ID}`, '#feasibility .threshold'],
    ['point', `/points/${hash}?sweep=${SWEEP_ID}`, '#design'],
    ['form', '/new', '#vary-0-count'],
  ];
  const counts = [];
  for (const [view, path, ready] of views) {
    await page.goto(`${BASE}${path}`);
    await page.locator(ready).first().waitFor({ timeout: UI_MS });
    if (view === 'detail') await resultsReady(1);
    const controls = await page.evaluate((selector) => {
      const nameOf = (el) => {
        const byIds = (ids) => ids.split(/\s+/).map((id) => document.getElementById(id)?.textContent ?? '').join(' ');
        return [el.getAttribute('aria-label'), el.getAttribute('aria-labelledby') && byIds(el.getAttribute('aria-labelledby')),
          el.labels && [...el.labels].map((l) => l.textContent).join(' '), el.getAttribute('alt'), el.getAttribute('title'),
          el.textContent, ['submit', 'button'].includes(el.type) ? el.value : '']
          .map((s) => (s ?? '').trim()).find(Boolean) ?? '';
      };
      const els = [...document.querySelectorAll(selector)].filter((el) => !el.disabled && el.checkVisibility({ visibilityProperty: true }));
      return els.map((el, i) => {
        el.dataset.tabCheck = String(i);
        return { describe: `${el.tagName.toLowerCase()}${el.id ? `#${el.id}` : ''} "${el.textContent.trim().slice(0, 30)}"`, name: nameOf(el) };
      });
    }, INTERACTIVE);
    const unnamed = controls.filter((c) => !c.name).map((c) => c.describe);
    assert(!unnamed.length, `${view}: no accessible name: ${unnamed.join(', ')}`);
    const reached = new Set();
    for (let i = 0; i < controls.length + 20 && reached.size < controls.length; i += 1) {
      await page.keyboard.press('Tab');
      const at = await page.evaluate(() => document.activeElement?.dataset?.tabCheck);
      if (at != null) reached.add(Number(at));
    }
    const missed = controls.filter((_, i) => !reached.has(i)).map((c) => c.describe);
    assert(!missed.length, `${view}: Tab never reached ${missed.join(', ')}`);
    counts.push(`${view} ${controls.length}`);
  }
  return counts.join(', ');
}

// 10
async function noProblems() {
  assert(!problems.length, `${problems.length} problem(s):\n  ${problems.join('\n  ')}`);
}

// 11
async function screenshotsExist() {
  const files = VIEWS.flatMap((v) => SIZES.map(([w]) => `${SHOTS}/${v}-${w}.png`));
  for (const file of files) assert((await stat(file).catch(() => null))?.size > 0, `${file} is missing`);
  return SHOTS;
}

main().catch(async (e) => {
  console.log(`FAIL setup: ${e.message}`);
  console.log(`${passed} passed, 1 failed`);
  await browser?.close().catch(() => {});
  process.exit(1);
});
