// The real-browser check of flapsweep's web page: Debian's chromium (never a downloaded
// browser) driven by playwright-core against a running server.
//
//   FLAPSWEEP_URL        the server, e.g. http://127.0.0.1:8080 (required)
//   FLAPSWEEP_SWEEP_ID   a submitted 4-point frequency sweep (12, 13, 14, 15 Hz), still running (required)
//   FLAPSWEEP_MAP_SWEEP_ID  a submitted sweep of two numeric parameters, for the margin map (required)
//   SCREENSHOT_DIR       where the screenshots go (default target/screenshots)
//   CHROMIUM             the browser binary (default /usr/bin/chromium)
//   FLAPSWEEP_API_TOKEN  the server's API token (required: check 17 needs a server that asks
//                        for one)
//
// Prints one line per passed check, then "N passed, M failed"; exits 1 at the first failure,
// naming the check (and leaving SCREENSHOT_DIR/failure-N.png).

import { mkdir, readdir, rm, stat } from 'node:fs/promises';
import { join } from 'node:path';
import { chromium } from 'playwright-core';

const BASE = (process.env.FLAPSWEEP_URL ?? '').replace(/\/+$/, '');
const SWEEP_ID = process.env.FLAPSWEEP_SWEEP_ID ?? '';
const MAP_SWEEP_ID = process.env.FLAPSWEEP_MAP_SWEEP_ID ?? '';
const SHOTS = process.env.SCREENSHOT_DIR || 'target/screenshots';
const TOKEN = process.env.FLAPSWEEP_API_TOKEN ?? '';
const SIZES = [[1280, 800], [390, 844]];
const VIEWS = ['list', 'detail', 'comparison', 'map', 'point', 'form', 'form-error'];
const CHEAP = { elements: 4, aero_stations: 10, steps_per_cycle: 300, min_cycles: 2, max_cycles: 2 };
const FINISH_MS = 90_000;
/** How long the page may take to show what a request answered (a loaded CI machine is slow). */
const UI_MS = 30_000;
/** A whole check; longer than the waits inside any check add up to, so that those fail first
 * and say what they waited for. */
const CHECK_MS = 180_000;
/** The list's polling period while a sweep runs (list.js). */
const FAST_POLL_MS = 2000;
const MAX_FIRST_LOAD = 200 * 1024;
/** A screenshot smaller than this is blank or broken. */
const MIN_SHOT_BYTES = 4096;
const STARTED = Date.now();
const INTERACTIVE = 'a[href], button, input, select, textarea, summary, [tabindex]:not([tabindex="-1"])';

if (!BASE || !/^\d+$/.test(SWEEP_ID) || !/^\d+$/.test(MAP_SWEEP_ID) || !TOKEN) {
  console.log('FAIL setup: check.mjs needs FLAPSWEEP_URL (http://HOST:PORT), FLAPSWEEP_SWEEP_ID and FLAPSWEEP_MAP_SWEEP_ID (sweep ids) and FLAPSWEEP_API_TOKEN');
  process.exit(1);
}

let passed = 0;
let browser;
let page;
/** Console errors, page errors and CSP violations seen so far (check 10). */
const problems = [];
/** "Failed to load resource" errors the current step provokes on purpose (the form's 422). */
let expectedFailedLoads = 0;
/** Every request the main context made: {method, url, authorization} (check 15). */
const requests = [];

async function main() {
  await emptyShots();
  browser = await chromium.launch({
    executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
    args: ['--no-sandbox', '--headless=new'],
  });
  const context = await watchedContext();
  context.on('request', (r) => requests.push({ method: r.method(), url: r.url(), authorization: r.headers().authorization }));
  page = await context.newPage();

  await check(1, 'the list shows the sweep and it reaches completed without a reload', listGoesLive);
  await check(9, 'first load of / transfers at most 200 KB', firstLoadSize);
  const newSweep = await check(2, 'the form shows the API error next to its field, then submits', submitForm);
  await check(3, 'the new sweep reaches 100 % live and shows completed', () => newSweepFinishes(newSweep));
  await check(4, 'the thrust header sorts the results ascending (Space key), then descending (click)', sortByThrust);
  await check(5, 'the plot has one circle per done point', plotCircles);
  await check(6, 'the feasibility panel shows the API thresholds at 23.2 g', thresholds);
  const hash = await check(12, 'the point view opens from the results by keyboard and links back to its sweep', detailAndPointShots);
  await check(16, 'Back and Forward restore the sweep and the point views in place', () => backAndForward(hash));
  await check(19, 'the sweep pinned as a baseline from its page; a changed sweep shows the API\'s drift table and the chart', baselineComparison);
  await check(13, 'a two-parameter sweep shows its thrust-margin map: one cell per done point, the boundary', marginMap);
  const running = await check(14, 'leaving a running sweep closes its event stream; leaving the list stops its polling', leavingStops);
  await check(7, 'Cancel (confirmed) cancels a running sweep; Delete removes it', () => cancelAndDelete(running.id));
  await check(17, 'a write answered 401 asks for the token once, keeps it for the tab, never puts it in a URL', tokenDialog);
  await check(18, 'markup in a sweep\'s name and tags shows as text in the list and on its page', markupAsText);
  await check(8, 'Tab reaches every control of each view, and Chromium gives each an accessible name', () => tabEverywhere(hash));
  await check(15, 'the API token goes in the Authorization header of every write, never in a URL', tokenOnlyInHeader);
  await check(10, 'no console errors, page errors or CSP violations', noProblems);
  await check(11, `screenshots of ${VIEWS.length} views at ${SIZES.length} sizes, taken by this run`, screenshotsExist);
  await browser.close();
  console.log(`${passed} passed, 0 failed`);
}

/** Runs one check with a timeout; prints its line (with the result when it is a short string
 * or has one as `note`), or fails the run. */
async function check(n, name, fn) {
  let timer;
  try {
    const timeout = new Promise((_, reject) => {
      timer = setTimeout(() => reject(new Error(`timed out after ${CHECK_MS / 1000} s`)), CHECK_MS);
    });
    const result = await Promise.race([fn(), timeout]);
    passed += 1;
    const note = typeof result === 'string' ? result : result?.note;
    console.log(`ok ${n} - ${name}${note && note.length < 80 ? ` (${note})` : ''}`);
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

/** A browser context that records console errors, page errors and CSP violations, starts with
 * the API token in the tab's sessionStorage, and keeps every EventSource in window.__streams. */
async function watchedContext() {
  const context = await browser.newContext({ viewport: { width: 1280, height: 800 } });
  context.setDefaultTimeout(UI_MS);
  context.setDefaultNavigationTimeout(UI_MS);
  await context.exposeBinding('__cspViolation', ({ page: p }, text) => problems.push(`CSP violation on ${p.url()}: ${text}`));
  await context.addInitScript((token) => {
    // about:blank has no storage to give.
    if (location.protocol.startsWith('http')) sessionStorage.setItem('flapsweep.token', token);
    document.addEventListener('securitypolicyviolation', (e) => {
      window.__cspViolation(`${e.violatedDirective} blocked ${e.blockedURI || 'inline'} (${e.sourceFile}:${e.lineNumber})`);
    });
    const streams = [];
    window.__streams = streams;
    window.EventSource = class extends window.EventSource {
      constructor(...args) {
        super(...args);
        streams.push(this);
      }
    };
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
  const response = await fetch(`${BASE}${path}`, { signal: AbortSignal.timeout(UI_MS) });
  assert(response.ok, `GET ${path} answered ${response.status}`);
  return response.json();
}

/** The text of a same-origin GET made by the page (so with its cookies and Host). */
function fetchInPage(url) {
  return page.evaluate(async ({ url, ms }) => (await fetch(url, { signal: AbortSignal.timeout(ms) })).text(), { url, ms: UI_MS });
}

/** Old screenshots would let check 11 pass without this run taking any. */
async function emptyShots() {
  await mkdir(SHOTS, { recursive: true });
  for (const name of await readdir(SHOTS)) {
    if (name.endsWith('.png')) await rm(join(SHOTS, name));
  }
}

async function shots(view) {
  for (const [width, height] of SIZES) {
    await page.setViewportSize({ width, height });
    await settled(`${view} at ${width} px`);
    await page.screenshot({ path: `${SHOTS}/${view}-${width}.png`, fullPage: true, timeout: UI_MS });
  }
  await page.setViewportSize({ width: 1280, height: 800 });
}

/** Waits until the page shows all it has loaded: every image complete, no table busy, the
 * fonts loaded, and a frame drawn at the current size. */
async function settled(what) {
  await page.waitForFunction(() => document.fonts.status === 'loaded'
    && [...document.images].every((img) => img.complete)
    && !document.querySelector('[aria-busy="true"]'), null, { timeout: UI_MS, polling: 100 })
    .catch(() => {
      throw new Error(`${what}: images or tables still loading after ${UI_MS / 1000} s`);
    });
  await page.evaluate(() => new Promise((resolve) => requestAnimationFrame(() => requestAnimationFrame(resolve))));
}

/** The in-page path of the page's URL (pathname and query). */
const inPagePath = () => {
  const url = new URL(page.url());
  return url.pathname + url.search;
};

/** Waits until condition() (checked here, not in the page) holds; fails with message after ms. */
async function until(condition, ms, message) {
  const deadline = Date.now() + ms;
  while (!condition()) {
    assert(Date.now() < deadline, message);
    await new Promise((resolve) => setTimeout(resolve, 100));
  }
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
  await p.goto(`${BASE}/`, { waitUntil: 'networkidle', timeout: UI_MS });
  await p.locator('#sweeps tbody tr').first().waitFor({ timeout: UI_MS });
  const total = (await Promise.all(sizes)).reduce((a, b) => a + b, 0);
  await fresh.close();
  assert(total <= MAX_FIRST_LOAD, `${sizes.length} responses, ${total} bytes (limit ${MAX_FIRST_LOAD})`);
  return `${sizes.length} responses, ${(total / 1024).toFixed(1)} KB`;
}

// 1
async function listGoesLive() {
  await page.goto(`${BASE}/`, { timeout: UI_MS });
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
  await page.goto(`${BASE}/new`, { timeout: UI_MS });
  await page.locator('#vary-0-count').waitFor({ timeout: UI_MS });
  await shots('form');
  await markDocument();
  await page.fill('#sweep-name', 'browser check: form');
  await page.fill('#vary-0-start', '12');
  await page.fill('#vary-0-stop', '13');
  await page.fill('#vary-0-count', '0');
  expectedFailedLoads = 1;
  const [bad] = await Promise.all([
    page.waitForResponse((r) => r.url() === `${BASE}/api/sweeps` && r.request().method() === 'POST', { timeout: UI_MS }),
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

  // Three points at the paper's numerics over three cycles: seconds of work, so that check 3
  // opens the sweep's page while it still runs.
  await page.fill('#vary-0-count', '3');
  const fields = Object.entries({ min_cycles: 3, max_cycles: 3 });
  for (let i = 0; i < fields.length; i += 1) {
    await page.click('#add-override');
    await page.selectOption(`#override-${i}-field`, fields[i][0]);
    await page.fill(`#override-${i}-value`, String(fields[i][1]));
  }
  const [good] = await Promise.all([
    page.waitForResponse((r) => r.url() === `${BASE}/api/sweeps` && r.request().method() === 'POST', { timeout: UI_MS }),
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
  await page.locator('#progress-text').waitFor({ timeout: UI_MS });
  const first = (await page.locator('#progress-text').textContent()).trim();
  assert(first !== '100 %', `${created} was at 100 % when its page opened: nothing was watched live`);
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
  await page.goto(`${BASE}/sweeps/${SWEEP_ID}`, { timeout: UI_MS });
  await resultsReady(1);
  const button = page.locator('#results th[data-column="mean_thrust_gf"] button');
  const steps = [
    ['ascending', (a, b) => a <= b, async () => {
      await button.focus();
      await page.keyboard.press('Space');
    }],
    // A click last (on the button blurred, or its keyboard focus ring would stay), so that
    // the detail screenshot shows no focus ring.
    ['descending', (a, b) => a >= b, async () => {
      await button.blur();
      await button.click();
    }],
  ];
  for (const [order, ok, activate] of steps) {
    await activate();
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
  const svg = await fetchInPage(await plot.getAttribute('src'));
  const circles = (svg.match(/<circle\b/g) ?? []).length;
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
  // The page says it gives thresholds to 3 decimals.
  report.thresholds.forEach((t, i) => {
    const s = shown[i];
    const expected = `${t.parameter} = ${t.value.toFixed(3)}`;
    assert(s.parameter === t.parameter, `threshold ${i} is for ${s.parameter}, the API's for ${t.parameter}`);
    assert(Math.abs(s.value - t.value) <= 1e-9, `threshold ${i}: data-value ${s.value}, the API's ${t.value}`);
    assert(s.text.includes(expected), `threshold ${i} reads "${s.text}", not "${expected}"`);
  });
  return shown.map((s) => s.text.split(' at ')[0]).join('; ');
}

// 19 (and the comparison screenshots)
async function baselineComparison() {
  await page.goto(`${BASE}/sweeps/${SWEEP_ID}`, { timeout: UI_MS });
  await page.locator('#pin-name').fill('browser-base');
  await page.locator('#pin').click();
  await page.locator('#pin-status').filter({ hasText: 'Pinned as baseline “browser-base”' }).waitFor({ timeout: UI_MS });
  await page.locator('#comparison-summary').filter({ hasText: 'No drift' }).waitFor({ timeout: UI_MS });
  assert(await page.inputValue('#baseline-select') === 'browser-base', 'the new baseline is not the one chosen');

  // The same sweep with a softer film: every point is there, and outputs drift.
  const original = await api(`/api/sweeps/${SWEEP_ID}`);
  const request = { ...original.request, name: 'softer film', overrides: { ...original.request.overrides, membrane_modulus_gpa: 3.0 } };
  delete request.seed;
  const created = await page.evaluate(async ({ body, token }) => {
    const r = await fetch('/api/sweeps', { method: 'POST', body: JSON.stringify(body),
      headers: { 'Content-Type': 'application/json', Authorization: `Bearer ${token}` } });
    return r.json();
  }, { body: request, token: TOKEN });
  assert(Number.isInteger(created.id), `the changed sweep was not accepted: ${JSON.stringify(created)}`);
  const deadline = Date.now() + FINISH_MS;
  while ((await api(`/api/sweeps/${created.id}`)).status !== 'completed') {
    assert(Date.now() < deadline, `sweep ${created.id} did not complete`);
    await new Promise((resolve) => setTimeout(resolve, 250));
  }
  const expected = await api(`/api/sweeps/${created.id}/compare?baseline=browser-base&limit=200`);
  assert(expected.drifted > 0, 'the API finds no drift, so there is nothing to compare');
  // Written back from JavaScript, 12.0 Hz became 12: still the same point.
  const whole = expected.rows.filter((r) => r.output == null);
  assert(!whole.length, `${whole.length} points are on one side only (${whole[0]?.verdict}), though both sweeps have the same ones`);
  await page.goto(`${BASE}/sweeps/${created.id}`, { timeout: UI_MS });
  await page.locator('#comparison-summary').filter({ hasText: `${expected.drifted} of ${expected.compared} compared rows drifted` })
    .waitFor({ timeout: UI_MS });
  const rows = await page.$$eval('#drift-table tbody tr', (trs) => trs.map((tr) => tr.dataset.verdict));
  assert(rows.length === expected.rows.length, `the table has ${rows.length} rows, the API ${expected.rows.length}`);
  expected.rows.forEach((r, i) => assert(rows[i] === r.verdict, `row ${i} is ${rows[i]}, the API's ${r.verdict}`));
  await page.waitForFunction(() => {
    const img = document.getElementById('compare-plot');
    return img && !img.hidden && img.complete && img.naturalWidth > 0;
  }, null, { timeout: UI_MS });
  assert((await page.getAttribute('#compare-plot', 'alt'))?.includes('browser-base'), 'the chart\'s alt text does not name the baseline');
  await page.locator('#comparison').scrollIntoViewIfNeeded();
  await shots('comparison');
  // The panel alone, for docs/web.md.
  await page.locator('#comparison').screenshot({ path: `${SHOTS}/comparison-panel-1280.png`, timeout: UI_MS });
  return `${expected.drifted} drifted rows`;
}

// 12 (and the detail and point screenshots)
async function detailAndPointShots() {
  await page.waitForFunction(() => [...document.querySelectorAll('img.plot')]
    .every((img) => img.hidden || (img.complete && img.naturalWidth > 0)), null, { timeout: UI_MS });
  await shots('detail');
  await markDocument();
  const link = page.locator('#results tbody a[href^="/points/"]').first();
  const href = await link.getAttribute('href');
  await link.focus();
  await page.keyboard.press('Enter');
  await page.waitForURL(`${BASE}${href}`, { timeout: UI_MS });
  await page.locator('#design').waitFor({ timeout: UI_MS });
  await assertSameDocument('opening the point');
  const focused = await page.evaluate(() => document.activeElement?.tagName);
  assert(focused === 'H1', `focus is on ${focused} after opening the point, not on its heading`);
  await page.waitForFunction(() => [...document.querySelectorAll('img.plot')]
    .every((img) => img.complete), null, { timeout: UI_MS });
  const back = await page.locator('.crumbs a').getAttribute('href');
  assert(back === `/sweeps/${SWEEP_ID}`, `the point's back link goes to ${back}`);
  await shots('point');
  return href.split('?')[0].split('/').pop();
}

// 16
async function backAndForward(hash) {
  const pointPath = `/points/${hash}?sweep=${SWEEP_ID}`;
  assert(inPagePath() === pointPath, `check 12 left the page at ${inPagePath()}, not ${pointPath}`);
  await page.goBack({ timeout: UI_MS });
  await resultsReady(1);
  assert(inPagePath() === `/sweeps/${SWEEP_ID}`, `Back went to ${inPagePath()}`);
  const { name } = await api(`/api/sweeps/${SWEEP_ID}`);
  const title = (await page.locator('h1').textContent()).trim();
  assert(title === name, `Back shows "${title}", not the sweep "${name}"`);
  await page.goForward({ timeout: UI_MS });
  await page.locator('#design').waitFor({ timeout: UI_MS });
  assert(inPagePath() === pointPath, `Forward went to ${inPagePath()}`);
  await assertSameDocument('going back and forward');
  return 'sweep, then point';
}

// 13
async function marginMap() {
  await page.goto(`${BASE}/sweeps/${MAP_SWEEP_ID}`, { timeout: UI_MS });
  await page.waitForFunction(() => document.querySelector('#sweep-status [data-status]')?.dataset.status === 'completed',
    null, { timeout: FINISH_MS, polling: 250 }).catch(() => {
    throw new Error(`sweep ${MAP_SWEEP_ID} did not show completed within ${FINISH_MS / 1000} s`);
  });
  await page.waitForFunction(() => {
    const img = document.getElementById('margin-plot');
    return img && !img.hidden && img.complete && img.naturalWidth > 0;
  }, null, { timeout: UI_MS }).catch(() => {
    throw new Error(`the margin map of sweep ${MAP_SWEEP_ID} was not shown within ${UI_MS / 1000} s`);
  });
  const svg = await fetchInPage(await page.locator('#margin-plot').getAttribute('src'));
  // Each done point is one cell with one black dot (r=3) on it; rects also draw the background
  // and the colour bar, so the dots are what is counted.
  const dots = (svg.match(/<circle\b/g) ?? []).length;
  const { total } = await api(`/api/sweeps/${MAP_SWEEP_ID}/results?status=done&limit=1`);
  assert(dots === total, `${dots} points on the map, ${total} done points`);
  // The boundary is drawn as thick black paths: a sweep whose thrust crosses the weight has one.
  assert(svg.includes('stroke-width="3"'), 'the margin map draws no boundary');
  await shots('map');
  return `${dots} cells, boundary drawn`;
}

/** Submits a sweep of many cheap points from the page (so with its Origin), to be watched
 * while it runs; answers its id. */
async function submitRunning(name) {
  const request = {
    name,
    base: 'seed',
    overrides: CHEAP,
    vary: { frequency_hz: { start: 8, stop: 16, count: 400 } },
    tags: ['browser-check'],
  };
  const created = await page.evaluate(async ({ body, token, ms }) => {
    const headers = { 'Content-Type': 'application/json', Authorization: `Bearer ${token}` };
    const r = await fetch('/api/sweeps', { method: 'POST', headers, body: JSON.stringify(body), signal: AbortSignal.timeout(ms) });
    return { status: r.status, body: await r.json() };
  }, { body: request, token: TOKEN, ms: UI_MS });
  assert(created.status === 201, `submitting "${name}" answered ${created.status}: ${JSON.stringify(created.body)}`);
  return created.body.id;
}

/** How many of the page's EventSources are not closed. */
const openStreams = () => page.evaluate(() => window.__streams.filter((s) => s.readyState !== EventSource.CLOSED).length);

// 14
async function leavingStops() {
  const id = await submitRunning('browser check: leave and cancel');
  await page.goto(`${BASE}/sweeps/${id}`, { timeout: UI_MS });
  await page.waitForFunction(() => window.__streams.some((s) => s.readyState === EventSource.OPEN), null, { timeout: UI_MS })
    .catch(() => {
      throw new Error(`the page of running sweep ${id} opened no event stream within ${UI_MS / 1000} s`);
    });
  await markDocument();
  await page.click('.crumbs a[href="/"]');
  await page.locator(`#sweeps tr[data-sweep-id="${id}"]`).waitFor({ timeout: UI_MS });
  await assertSameDocument('going from the sweep to the list');
  assert(await openStreams() === 0, `${await openStreams()} event stream(s) still open on the list`);
  const heading = await page.evaluate(() => (document.activeElement?.tagName === 'H1' ? document.activeElement.textContent : null));
  assert(heading === 'Sweeps', 'focus is not on the list\'s heading after going there in place');

  // The sweep runs, so the list polls every FAST_POLL_MS; once left, it must not ask again.
  const listPolls = () => requests.filter((r) => r.method === 'GET' && new URL(r.url).pathname === '/api/sweeps').length;
  const before = listPolls();
  await until(() => listPolls() >= before + 2, 3 * FAST_POLL_MS + UI_MS, `the list did not poll twice while sweep ${id} runs`);
  await page.click('[data-nav="new"]');
  const left = listPolls();
  await page.locator('#vary-0-count').waitFor({ timeout: UI_MS });
  await page.waitForTimeout(3 * FAST_POLL_MS);
  assert(listPolls() === left, `the list polled ${listPolls() - left} time(s) after the form replaced it`);
  await assertSameDocument('going from the list to the form');
  return { id, note: `sweep ${id}` };
}

// 7
async function cancelAndDelete(id) {
  await page.goto(`${BASE}/sweeps/${id}`, { timeout: UI_MS });
  const cancel = page.locator('#cancel');
  await cancel.waitFor({ timeout: UI_MS });
  // Cancelling a sweep that has already finished would prove nothing.
  const shown = await page.locator('#sweep-status [data-status]').getAttribute('data-status');
  const { status } = await api(`/api/sweeps/${id}`);
  assert(['queued', 'running'].includes(shown) && ['queued', 'running'].includes(status),
    `sweep ${id} is ${status} (the page shows ${shown}) before Cancel: give it more points`);
  page.once('dialog', (d) => d.accept());
  const [posted] = await Promise.all([
    page.waitForRequest((r) => r.method() === 'POST' && r.url() === `${BASE}/api/sweeps/${id}/cancel`, { timeout: UI_MS }),
    cancel.click(),
  ]);
  assert(posted.headers().authorization === `Bearer ${TOKEN}`, 'the cancel request does not carry the API token');
  await page.waitForFunction(() => document.querySelector('#sweep-status [data-status]')?.dataset.status === 'cancelled',
    null, { timeout: UI_MS });
  assert(await cancel.isHidden(), 'Cancel is still shown on a cancelled sweep');
  const focused = await page.evaluate(() => document.activeElement?.id || document.activeElement?.tagName);
  assert(focused === 'delete', `focus went to ${focused}, not to Delete, when Cancel disappeared`);
  page.once('dialog', (d) => d.accept());
  await page.click('#delete');
  await page.waitForURL(`${BASE}/`, { timeout: UI_MS });
  await page.locator('#sweeps tbody tr').first().waitFor({ timeout: UI_MS });
  assert(await page.locator(`#sweeps tr[data-sweep-id="${id}"]`).count() === 0, `sweep ${id} is still listed after Delete`);
  return `sweep ${id}, was ${status}`;
}

// 17
async function tokenDialog() {
  // A tab that has no token yet: the first write must be refused, then asked for.
  const fresh = await browser.newContext({ viewport: { width: 1280, height: 800 } });
  const tab = await fresh.newPage();
  const urls = [];
  tab.on('request', (r) => urls.push(r.url()));
  tab.on('dialog', (d) => d.accept());
  try {
    const id = await submitRunning('browser check: token');
    await tab.goto(`${BASE}/sweeps/${id}`, { timeout: UI_MS });
    await tab.locator('#cancel').waitFor({ timeout: UI_MS });
    const [refused] = await Promise.all([
      tab.waitForResponse((r) => r.url() === `${BASE}/api/sweeps/${id}/cancel`, { timeout: UI_MS }),
      tab.click('#cancel'),
    ]);
    assert(refused.status() === 401, `a cancel without the token was answered ${refused.status()}: the server must have a token for this check`);
    const input = tab.locator('#token-input');
    await input.waitFor({ timeout: UI_MS });
    await input.fill(TOKEN);
    await input.press('Enter');
    await tab.waitForFunction(() => document.querySelector('#sweep-status [data-status]')?.dataset.status === 'cancelled',
      null, { timeout: UI_MS });
    const kept = await tab.evaluate(() => sessionStorage.getItem('flapsweep.token'));
    assert(kept === TOKEN, 'the token is not kept in sessionStorage after the dialog');
    // The second write of the tab uses the kept token: no second dialog.
    await tab.click('#delete');
    await tab.waitForURL(`${BASE}/`, { timeout: UI_MS });
    assert(await tab.locator('#token-input').count() === 0, 'the token was asked for a second time');
    const leaked = urls.filter((u) => u.includes(TOKEN) || u.includes(encodeURIComponent(TOKEN)));
    assert(!leaked.length, `the token is in a URL: ${leaked[0]}`);
    return `sweep ${id}, ${urls.length} requests`;
  } finally {
    await fresh.close();
  }
}

// 18
async function markupAsText() {
  const name = 'markup <img src=x onerror="window.__injected=true"><script>window.__injected=true</script>';
  const created = await page.evaluate(async ({ body, token, ms }) => {
    const headers = { 'Content-Type': 'application/json', Authorization: `Bearer ${token}` };
    const r = await fetch('/api/sweeps', { method: 'POST', headers, body: JSON.stringify(body), signal: AbortSignal.timeout(ms) });
    return { status: r.status, body: await r.json() };
  }, { body: { name, tags: ['<b>bold</b>'], overrides: CHEAP, vary: { frequency_hz: [12] } }, token: TOKEN, ms: UI_MS });
  assert(created.status === 201, `submitting the sweep with markup answered ${created.status}`);
  const { id } = created.body;
  const shown = async (selector) => page.evaluate((sel) => ({
    text: document.querySelector(sel)?.textContent ?? '',
    elements: document.querySelectorAll('main script, main .tag b, main img:not(.plot)').length,
    ran: window.__injected === true,
  }), selector);
  await page.goto(`${BASE}/`, { timeout: UI_MS });
  const row = `#sweeps tr[data-sweep-id="${id}"]`;
  await page.locator(row).waitFor({ timeout: UI_MS });
  const listed = await shown(row);
  await page.goto(`${BASE}/sweeps/${id}`, { timeout: UI_MS });
  await page.locator('h1').filter({ hasText: 'markup' }).waitFor({ timeout: UI_MS });
  const detail = await shown('main h1');
  for (const [where, seen] of [['the list', listed], ['the sweep page', detail]]) {
    assert(seen.text.includes('<img src=x onerror=') && seen.text.includes('<script>'), `${where} does not show the name as text: "${seen.text}"`);
    assert(seen.elements === 0 && !seen.ran, `markup of the name or tag became elements or ran on ${where}`);
  }
  assert(listed.text.includes('<b>bold</b>'), `the list does not show the tag as text: "${listed.text}"`);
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
  const cdp = await page.context().newCDPSession(page);
  const counts = [];
  for (const [view, path, ready] of views) {
    await page.goto(`${BASE}${path}`, { timeout: UI_MS });
    await page.locator(ready).first().waitFor({ timeout: UI_MS });
    if (view === 'detail') await resultsReady(1);
    const controls = await page.evaluate((selector) => {
      const els = [...document.querySelectorAll(selector)].filter((el) => !el.disabled && el.checkVisibility({ visibilityProperty: true }));
      return els.map((el, i) => {
        el.dataset.tabCheck = String(i);
        return `${el.tagName.toLowerCase()}${el.id ? `#${el.id}` : ''} "${el.textContent.trim().slice(0, 30)}"`;
      });
    }, INTERACTIVE);
    const reached = new Set();
    const unnamed = new Set();
    for (let i = 0; i < controls.length + 20 && reached.size < controls.length; i += 1) {
      await page.keyboard.press('Tab');
      const at = await page.evaluate(() => document.activeElement?.dataset?.tabCheck);
      if (at == null) continue;
      reached.add(Number(at));
      if (!(await focusedName(cdp))) unnamed.add(controls[Number(at)]);
    }
    assert(!unnamed.size, `${view}: no accessible name: ${[...unnamed].join(', ')}`);
    const missed = controls.filter((_, i) => !reached.has(i));
    assert(!missed.length, `${view}: Tab never reached ${missed.join(', ')}`);
    counts.push(`${view} ${controls.length}`);
  }
  await cdp.detach();
  return counts.join(', ');
}

/** The accessible name Chromium computes for the focused element (its accessibility tree). */
async function focusedName(cdp) {
  const { result } = await cdp.send('Runtime.evaluate', { expression: 'document.activeElement' });
  if (!result.objectId) return '';
  const { node } = await cdp.send('DOM.describeNode', { objectId: result.objectId });
  await cdp.send('Runtime.releaseObject', { objectId: result.objectId });
  const { nodes } = await cdp.send('Accessibility.getPartialAXTree', { backendNodeId: node.backendNodeId, fetchRelatives: false });
  return String(nodes.find((n) => n.backendDOMNodeId === node.backendNodeId)?.name?.value ?? '').trim();
}

// 15
async function tokenOnlyInHeader() {
  const inUrl = requests.filter((r) => r.url.includes(TOKEN) || r.url.includes(encodeURIComponent(TOKEN)));
  assert(!inUrl.length, `the token is in ${inUrl.length} URL(s), e.g. ${inUrl[0]?.url}`);
  const writes = requests.filter((r) => r.method !== 'GET' && r.method !== 'OPTIONS' && new URL(r.url).pathname.startsWith('/api/'));
  assert(writes.length >= 3, `only ${writes.length} write(s) seen; the form, Cancel and Delete make at least 3`);
  const bare = writes.filter((r) => r.authorization !== `Bearer ${TOKEN}`);
  assert(!bare.length, `${bare.length} write(s) without the token, e.g. ${bare[0]?.method} ${bare[0]?.url}`);
  return `${requests.length} requests, ${writes.length} writes`;
}

// 10
async function noProblems() {
  assert(!problems.length, `${problems.length} problem(s):\n  ${problems.join('\n  ')}`);
}

// 11
async function screenshotsExist() {
  const files = VIEWS.flatMap((v) => SIZES.map(([w]) => `${SHOTS}/${v}-${w}.png`));
  for (const file of files) {
    const info = await stat(file).catch(() => null);
    assert(info, `${file} is missing`);
    assert(info.mtimeMs >= STARTED - 1000, `${file} was not written by this run`);
    assert(info.size >= MIN_SHOT_BYTES, `${file} has only ${info.size} bytes`);
  }
  return `${files.length} files in ${SHOTS}`;
}

main().catch(async (e) => {
  console.log(`FAIL setup: ${e.message}`);
  console.log(`${passed} passed, 1 failed`);
  await browser?.close().catch(() => {});
  process.exit(1);
});
