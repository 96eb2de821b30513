// The sweep detail (/sweeps/{id}): header, live progress from the sweep's event stream, the
// Cancel and Delete actions, and the request as submitted; it composes the results table
// (results.js), the plots and feasibility panel (analysis.js) and the baseline comparison
// (compare.js), refreshing them as points finish (at most every few seconds) and once more when
// the stream's end event arrives.

import { describe, getJson, sweepUrl, write } from '/assets/api.js';
import {
  DOE_LABELS, POINT_STATUSES, append, badge, fmtDuration, fmtValue, h, isFinal, message, navigate, pairList, pairsTable,
  progressMeter, replace, tagList,
} from '/assets/dom.js';
import { createFailures, createResults } from '/assets/results.js';
import { createAnalysis } from '/assets/analysis.js';
import { createComparison } from '/assets/compare.js';

const REFRESH_MS = 4000;

/** Renders the sweep into main; its stream, timers and requests stop when signal aborts. */
export async function renderSweep(main, id, signal) {
  document.title = `Sweep ${id} · flapsweep`;
  const head = sweepHeader(id);
  const loading = message('muted', 'Loading the sweep…');
  main.append(head.el, loading);
  let sweep;
  try {
    sweep = await getJson(sweepUrl(id), { signal });
  } catch (e) {
    if (!signal.aborted) replace(loading, message('error', describe(e)), h('p', {}, h('a', { href: '/' }, 'Back to all sweeps')));
    return;
  }
  if (signal.aborted) return;
  loading.remove();
  build(main, head, sweep, signal);
}

function build(main, head, sweep, signal) {
  document.title = `${sweep.name} · flapsweep`;
  const panels = sweepPanels(sweep, signal);
  const progress = progressPanel(sweep);
  const actions = actionBar(sweep, signal, (view) => show(view));
  const refresh = refresher(panels.all, signal);
  let finished = finishedOf(sweep);

  const show = (view) => {
    head.update(view);
    progress.update(view);
    actions.update(view);
    if (finishedOf(view) !== finished) {
      finished = finishedOf(view);
      refresh.soon();
    }
  };

  head.update(sweep);
  append(main, [
    actions.el,
    h('div', { class: 'columns' }, progress.el, definition(sweep)),
    panels.el,
  ]);
  if (isFinal(sweep.status)) return;
  const stream = follow(sweep.id, show, (end) => {
    if (end.status === 'deleted') {
      actions.deleted();
    } else {
      show(end);
      refresh.now();
    }
  }, progress.streamLost);
  signal.addEventListener('abort', () => stream.close());
}

const finishedOf = (s) => s.counts.done + s.counts.failed + s.counts.cancelled;

/** The results table, failed points, plots, feasibility and the baseline comparison. A new
 * results selection redraws only the plots: the other panels do not depend on it. */
function sweepPanels(sweep, signal) {
  const results = createResults(sweep, signal, () => analysis.plots.reload());
  const analysis = createAnalysis(sweep, results.selection, signal);
  const failures = createFailures(sweep, signal);
  const comparison = createComparison(sweep, signal);
  return {
    el: [results.el, failures.el, analysis.plots.el, analysis.feasibility.el, comparison.el],
    all: [results, failures, analysis.plots, analysis.feasibility, comparison],
  };
}

/** Reloads parts now, or soon: at most once every REFRESH_MS while points keep finishing, so
 * that a fast sweep does not reload the tables and plots on every event. */
function refresher(parts, signal) {
  let timer = null;
  let last = Date.now();
  const now = () => {
    clearTimeout(timer);
    last = Date.now();
    for (const part of parts) part.reload();
  };
  const soon = () => {
    clearTimeout(timer);
    timer = setTimeout(now, Math.max(0, last + REFRESH_MS - Date.now()));
  };
  signal.addEventListener('abort', () => clearTimeout(timer));
  return { now, soon };
}

/** Follows the sweep's events: every progress view, then the end view; closes on end so the
 * browser does not reconnect. An event that cannot be read is skipped; an unreadable end
 * counts as a lost stream. */
function follow(id, onProgress, onEnd, onLost) {
  const stream = new EventSource(sweepUrl(id, 'events'));
  const dataOf = (event) => {
    try {
      return JSON.parse(event.data);
    } catch {
      return null;
    }
  };
  stream.addEventListener('progress', (e) => {
    const view = dataOf(e);
    if (view) onProgress(view);
  });
  stream.addEventListener('end', (e) => {
    stream.close();
    const view = dataOf(e);
    if (view) onEnd(view);
    else onLost();
  });
  stream.addEventListener('error', () => {
    if (stream.readyState === EventSource.CLOSED) onLost();
  });
  return stream;
}

/** The header: drawn with the id while the sweep loads (so that its h1 can take focus at
 * once), filled in by update(). */
function sweepHeader(id) {
  const title = h('h1', {}, `Sweep ${id}`);
  const status = h('span', { id: 'sweep-status', 'aria-live': 'polite' });
  const meta = h('p', { class: 'meta', hidden: true });
  const update = (s) => {
    if (meta.hidden) {
      title.textContent = s.name;
      replace(meta, tagList(s.tags),
        h('span', {}, `${s.points} points · ${DOE_LABELS[s.doe] ?? s.doe} · solver `),
        h('span', { class: 'mono' }, s.solver_version));
      meta.hidden = false;
    }
    if (status.dataset.status === s.status) return;
    status.dataset.status = s.status;
    replace(status, badge(s.status));
  };
  const el = h('header', { class: 'page-head detail-head' },
    h('nav', { class: 'crumbs', 'aria-label': 'Breadcrumb' }, h('a', { href: '/' }, 'All sweeps'), ' / ', `Sweep ${id}`),
    h('div', { class: 'title-row' }, title, status),
    meta);
  return { el, update };
}

function progressPanel(sweep) {
  const meter = progressMeter({ id: 'progress', 'aria-label': 'Sweep progress' }, { id: 'progress-text' });
  const eta = h('dd', { id: 'eta' });
  const counts = Object.fromEntries(POINT_STATUSES.map((n) => [n, h('dd', { id: `count-${n}` })]));
  const lost = h('div', { 'aria-live': 'polite' });
  const el = h('section', { class: 'panel', 'aria-labelledby': 'progress-title' },
    h('h2', { id: 'progress-title' }, 'Progress'),
    h('div', { class: 'progress-line' }, meter.bar, meter.text),
    h('dl', { class: 'counts' },
      POINT_STATUSES.map((n) => h('div', { class: `count count-${n}` }, h('dt', {}, n), counts[n])),
      h('div', { class: 'count' }, h('dt', {}, 'time left'), eta)),
    lost);
  const update = (s) => {
    meter.set(s.progress);
    for (const n of POINT_STATUSES) counts[n].textContent = String(s.counts[n]);
    eta.textContent = isFinal(s.status) ? '—' : fmtDuration(s.eta_s);
  };
  update(sweep);
  const streamLost = () => replace(lost, message('note', 'Live updates stopped; reload the page to see the latest state.'));
  return { el, update, streamLost };
}

/** Cancel (while queued or running) and Delete, each after a confirmation. */
function actionBar(sweep, signal, show) {
  // Focusable, so that focus has somewhere to go when the button it was on disappears.
  const status = h('div', { class: 'action-status', 'aria-live': 'polite', tabindex: '-1' });
  const cancel = h('button', { id: 'cancel', type: 'button', onclick: () => onCancel() }, 'Cancel sweep');
  const remove = h('button', { id: 'delete', type: 'button', class: 'danger', onclick: () => onDelete() }, 'Delete sweep');
  /** Hides a button; focus on it would fall to the body, so it moves to `to` first. */
  const hide = (button, to) => {
    if (button.hidden) return;
    if (document.activeElement === button) to.focus();
    button.hidden = true;
  };
  const update = (s) => {
    if (isFinal(s.status)) hide(cancel, remove);
    else cancel.hidden = false;
  };
  const attempt = async (button, action) => {
    const hadFocus = document.activeElement === button;
    button.disabled = true;
    replace(status);
    try {
      await action();
    } catch (e) {
      if (!signal.aborted) replace(status, message('error', describe(e)));
    } finally {
      button.disabled = false;
      // Disabling the button may have dropped focus to the body.
      if (hadFocus && !signal.aborted && document.activeElement === document.body) {
        (button.hidden ? (remove.hidden ? status : remove) : button).focus();
      }
    }
  };
  const onCancel = () => {
    if (!confirm(`Cancel sweep “${sweep.name}”? Its queued points will not run.`)) return;
    attempt(cancel, async () => {
      const view = await write('POST', sweepUrl(sweep.id, 'cancel'));
      if (!signal.aborted) show(view);
    });
  };
  const onDelete = () => {
    if (!confirm(`Delete sweep “${sweep.name}”? Its computed results stay in the cache.`)) return;
    attempt(remove, async () => {
      await write('DELETE', sweepUrl(sweep.id));
      if (!signal.aborted) navigate('/');
    });
  };
  const deleted = () => {
    replace(status, message('note', 'This sweep has been deleted.'));
    hide(cancel, status);
    hide(remove, status);
  };
  update(sweep);
  return { el: h('div', { class: 'actions' }, cancel, remove, status), update, deleted };
}

/** The request as submitted: base, DOE, varied parameters, overrides; and the raw JSON. */
function definition(sweep) {
  const request = sweep.request ?? { vary: sweep.vary, doe: sweep.doe, seed: sweep.seed, priority: sweep.priority };
  const doe = request.doe ?? sweep.doe;
  const items = [
    ['Base design', baseText(request.base)],
    ['Design of experiments', DOE_LABELS[doe] ?? doe],
    request.samples != null && ['Samples', String(request.samples)],
    ['Seed', String(sweep.seed)],
    ['Priority', String(sweep.priority)],
  ].filter(Boolean);
  return h('section', { class: 'panel', 'aria-labelledby': 'definition-title' },
    h('h2', { id: 'definition-title' }, 'Definition'),
    pairList(items),
    h('h3', {}, 'Varied parameters'),
    pairsOrNone(['Parameter', 'Levels'],
      Object.entries(request.vary ?? {}).map(([k, v]) => [k, levelsText(v)])),
    h('h3', {}, 'Overrides'),
    pairsOrNone(['Field', 'Value'],
      Object.entries(request.overrides ?? {}).map(([k, v]) => [k, fmtValue(v)])),
    typeof request.base === 'object' && request.base && [
      h('h3', {}, 'Inline base design'),
      pairsOrNone(['Field', 'Value'],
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

function pairsOrNone(headings, rows) {
  return rows.length ? pairsTable(headings, rows) : h('p', { class: 'muted' }, 'None.');
}
