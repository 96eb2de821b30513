// The sweep detail (/sweeps/{id}): header, live progress from the sweep's event stream, the
// Cancel and Delete actions, and the request as submitted; it composes the results table
// (results.js) and the plots and feasibility panel (analysis.js), refreshing them as points
// finish (at most every few seconds) and once more when the stream's end event arrives.

import { describe, getJson, write } from '/assets/api.js';
import { badge, fmtDuration, fmtPercent, fmtValue, h, message, navigate, replace, tableWrap } from '/assets/dom.js';
import { createFailures, createResults } from '/assets/results.js';
import { createAnalysis } from '/assets/analysis.js';

const DOE_LABELS = {
  full_factorial: 'Full factorial',
  one_at_a_time: 'One at a time',
  latin_hypercube: 'Latin hypercube',
};
const REFRESH_MS = 4000;

/** Renders the sweep into main; returns the function that closes its stream and timers. */
export function renderSweep(main, id) {
  document.title = `Sweep ${id} · flapsweep`;
  const life = { stopped: false, stream: null, timer: null };
  main.append(message('muted', 'Loading the sweep…'));
  getJson(`/api/sweeps/${id}`).then(
    (sweep) => life.stopped || build(main, sweep, life),
    (e) => life.stopped || replace(main, h('h1', {}, `Sweep ${id}`), message('error', describe(e)),
      h('p', {}, h('a', { href: '/' }, 'Back to all sweeps'))));
  return () => {
    life.stopped = true;
    life.stream?.close();
    clearTimeout(life.timer);
  };
}

function build(main, sweep, life) {
  document.title = `${sweep.name} · flapsweep`;
  const results = createResults(sweep, () => analysis.reload());
  const analysis = createAnalysis(sweep, results.selection);
  const failures = createFailures(sweep);
  const head = sweepHeader(sweep);
  const progress = progressPanel(sweep);
  const actions = actionBar(sweep, (view) => show(view));
  let finished = finishedOf(sweep);
  let lastRefresh = Date.now();

  const refresh = () => {
    clearTimeout(life.timer);
    lastRefresh = Date.now();
    results.reload();
    analysis.reload();
    failures.reload();
  };
  const show = (view) => {
    head.update(view);
    progress.update(view);
    actions.update(view);
    if (finishedOf(view) !== finished) {
      finished = finishedOf(view);
      clearTimeout(life.timer);
      life.timer = setTimeout(refresh, Math.max(0, lastRefresh + REFRESH_MS - Date.now()));
    }
  };

  replace(main,
    head.el,
    actions.el,
    h('div', { class: 'columns' }, progress.el, definition(sweep)),
    results.el,
    failures.el,
    analysis.plots,
    analysis.feasibility);
  if (isFinal(sweep.status)) return;
  life.stream = follow(sweep, show, (end) => {
    if (end.status === 'deleted') {
      actions.deleted();
    } else {
      show(end);
      refresh();
    }
  }, progress.streamLost);
}

const isFinal = (status) => status === 'completed' || status === 'cancelled';
const finishedOf = (s) => s.counts.done + s.counts.failed + s.counts.cancelled;

/** Follows the sweep's events: every progress view, then the end view; closes on end so the
 * browser does not reconnect. */
function follow(sweep, onProgress, onEnd, onLost) {
  const stream = new EventSource(sweep.links.events);
  stream.addEventListener('progress', (e) => onProgress(JSON.parse(e.data)));
  stream.addEventListener('end', (e) => {
    stream.close();
    onEnd(JSON.parse(e.data));
  });
  stream.addEventListener('error', () => {
    if (stream.readyState === EventSource.CLOSED) onLost();
  });
  return stream;
}

function sweepHeader(sweep) {
  const status = h('span', { id: 'sweep-status', 'aria-live': 'polite' });
  const update = (s) => {
    if (status.dataset.status === s.status) return;
    status.dataset.status = s.status;
    replace(status, badge(s.status));
  };
  update(sweep);
  const el = h('header', { class: 'page-head detail-head' },
    h('nav', { class: 'crumbs', 'aria-label': 'Breadcrumb' }, h('a', { href: '/' }, 'All sweeps'), ' / ', `Sweep ${sweep.id}`),
    h('div', { class: 'title-row' }, h('h1', {}, sweep.name), status),
    h('p', { class: 'meta' },
      sweep.tags.map((t) => h('span', { class: 'tag' }, t)),
      h('span', {}, `${sweep.points} points · ${DOE_LABELS[sweep.doe] ?? sweep.doe} · solver `),
      h('span', { class: 'mono' }, sweep.solver_version)));
  return { el, update };
}

function progressPanel(sweep) {
  const bar = h('progress', { id: 'progress', max: '1', 'aria-label': 'Sweep progress' });
  const pct = h('span', { id: 'progress-text' });
  const eta = h('dd', { id: 'eta' });
  const names = ['done', 'failed', 'running', 'queued', 'cancelled'];
  const counts = Object.fromEntries(names.map((n) => [n, h('dd', { id: `count-${n}` })]));
  const lost = h('div', { 'aria-live': 'polite' });
  const el = h('section', { class: 'panel', 'aria-labelledby': 'progress-title' },
    h('h2', { id: 'progress-title' }, 'Progress'),
    h('div', { class: 'progress-line' }, bar, pct),
    h('dl', { class: 'counts' },
      names.map((n) => h('div', { class: `count count-${n}` }, h('dt', {}, n), counts[n])),
      h('div', { class: 'count' }, h('dt', {}, 'time left'), eta)),
    lost);
  const update = (s) => {
    bar.value = s.progress;
    pct.textContent = fmtPercent(s.progress);
    for (const n of names) counts[n].textContent = String(s.counts[n]);
    eta.textContent = isFinal(s.status) ? '—' : fmtDuration(s.eta_s);
  };
  update(sweep);
  const streamLost = () => replace(lost, message('note', 'Live updates stopped; reload the page to see the latest state.'));
  return { el, update, streamLost };
}

/** Cancel (while queued or running) and Delete, each after a confirmation. */
function actionBar(sweep, show) {
  const status = h('div', { class: 'action-status', 'aria-live': 'polite' });
  const cancel = h('button', { id: 'cancel', type: 'button', onclick: () => onCancel() }, 'Cancel sweep');
  const remove = h('button', { id: 'delete', type: 'button', class: 'danger', onclick: () => onDelete() }, 'Delete sweep');
  const update = (s) => {
    cancel.hidden = isFinal(s.status);
  };
  const attempt = async (button, action) => {
    button.disabled = true;
    replace(status);
    try {
      await action();
    } catch (e) {
      replace(status, message('error', describe(e)));
    } finally {
      button.disabled = false;
    }
  };
  const onCancel = () => {
    if (!confirm(`Cancel sweep “${sweep.name}”? Its queued points will not run.`)) return;
    attempt(cancel, async () => show(await write('POST', `/api/sweeps/${sweep.id}/cancel`)));
  };
  const onDelete = () => {
    if (!confirm(`Delete sweep “${sweep.name}”? Its computed results stay in the cache.`)) return;
    attempt(remove, async () => {
      await write('DELETE', `/api/sweeps/${sweep.id}`);
      navigate('/');
    });
  };
  const deleted = () => {
    cancel.hidden = true;
    remove.hidden = true;
    replace(status, message('note', 'This sweep has been deleted.'));
  };
  update(sweep);
  return { el: h('div', { class: 'actions' }, cancel, remove, status), update, deleted };
}

/** The request as submitted: base, DOE, varied parameters, overrides; and the raw JSON. */
function definition(sweep) {
  const request = sweep.request ?? { vary: sweep.vary, doe: sweep.doe, seed: sweep.seed, priority: sweep.priority };
  const items = [
    ['Base design', baseText(request.base)],
    ['Design of experiments', DOE_LABELS[request.doe ?? sweep.doe] ?? request.doe],
    request.samples != null && ['Samples', String(request.samples)],
    ['Seed', String(sweep.seed)],
    ['Priority', String(sweep.priority)],
  ].filter(Boolean);
  return h('section', { class: 'panel', 'aria-labelledby': 'definition-title' },
    h('h2', { id: 'definition-title' }, 'Definition'),
    h('dl', { class: 'pairs' }, items.map(([k, v]) => h('div', {}, h('dt', {}, k), h('dd', {}, v)))),
    h('h3', {}, 'Varied parameters'),
    pairsTable(['Parameter', 'Levels'],
      Object.entries(request.vary ?? {}).map(([k, v]) => [k, levelsText(v)])),
    h('h3', {}, 'Overrides'),
    pairsTable(['Field', 'Value'],
      Object.entries(request.overrides ?? {}).map(([k, v]) => [k, fmtValue(v)])),
    typeof request.base === 'object' && request.base && [
      h('h3', {}, 'Inline base design'),
      pairsTable(['Field', 'Value'],
        Object.entries(request.base).map(([k, v]) => [k, fmtValue(v)])),
    ],
    h('details', {},
      h('summary', {}, 'Request as submitted (JSON)'),
      h('pre', { class: 'json' }, JSON.stringify(request, null, 2))));
}

function baseText(base) {
  if (base == null) return 'seed';
  return typeof base === 'string' ? base : 'inline design (below)';
}

/** A varied parameter's levels in words. */
function levelsText(levels) {
  if (Array.isArray(levels)) return levels.map(fmtValue).join(', ');
  const { start, stop, count, step } = levels;
  if (count != null) return `${fmtValue(start)} to ${fmtValue(stop)}, ${count} levels`;
  return `${fmtValue(start)} to ${fmtValue(stop)} in steps of ${fmtValue(step)}`;
}

function pairsTable(headings, rows) {
  if (!rows.length) return h('p', { class: 'muted' }, 'None.');
  return tableWrap(h('table', { class: 'data compact' },
    h('thead', {}, h('tr', {}, headings.map((t) => h('th', { scope: 'col' }, t)))),
    h('tbody', {}, rows.map(([k, v]) => h('tr', {}, h('th', { scope: 'row', class: 'mono' }, k), h('td', {}, v))))));
}
