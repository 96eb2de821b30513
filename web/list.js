// The sweeps list (/): status and tag filters kept in the query string, and a table of sweeps
// with live progress, polled every 2 s while a listed sweep is queued or running, every 15 s
// otherwise, and not at all while the tab is hidden. Rows are updated in place, so focus stays.

import { describe, getJson } from '/assets/api.js';
import {
  POINT_STATUSES, SWEEP_STATUSES, announce, badge, field, fmtTime, h, isFinal, newestOnly, progressMeter, replace,
  tableWrap, tagList,
} from '/assets/dom.js';

const FAST_MS = 2000;
const SLOW_MS = 15000;

/** Renders the list into main; polling stops when signal aborts. */
export function renderList(main, signal) {
  document.title = 'Sweeps · flapsweep';
  const params = new URLSearchParams(location.search);
  const state = { status: params.get('status') ?? '', tag: params.get('tag') ?? '' };
  const rows = new Map();
  const tbody = h('tbody');
  const notice = h('div', { class: 'notice', 'aria-live': 'polite' });
  const begin = newestOnly(signal);
  let timer = null;

  const schedule = (ms) => {
    clearTimeout(timer);
    if (!signal.aborted) timer = setTimeout(poll, ms);
  };
  const poll = async () => {
    if (document.hidden) return; // visibilitychange polls again
    const current = begin();
    try {
      const { sweeps } = await getJson(`/api/sweeps${query(state)}`, { signal });
      if (!current()) return;
      showSweeps(tbody, rows, sweeps);
      announce(notice, 'muted', sweeps.length ? '' : emptyText(state));
      schedule(sweeps.some((s) => !isFinal(s.status)) ? FAST_MS : SLOW_MS);
    } catch (e) {
      if (!current()) return;
      announce(notice, 'error', `Could not load the sweeps: ${describe(e)}`);
      schedule(SLOW_MS);
    }
  };
  const onVisibility = () => {
    if (!document.hidden) poll();
  };
  const applyFilters = (next) => {
    Object.assign(state, next);
    history.replaceState(null, '', `/${query(state)}`);
    tbody.replaceChildren();
    rows.clear();
    poll();
  };

  main.append(
    h('div', { class: 'page-head' },
      h('h1', {}, 'Sweeps'),
      h('a', { class: 'button primary', href: '/new' }, 'New sweep')),
    filterForm(state, applyFilters),
    notice,
    tableWrap(h('table', { id: 'sweeps', class: 'data' }, h('caption', { class: 'visually-hidden' }, 'Sweeps, newest first'), sweepsHead(), tbody)));
  document.addEventListener('visibilitychange', onVisibility);
  signal.addEventListener('abort', () => {
    clearTimeout(timer);
    document.removeEventListener('visibilitychange', onVisibility);
  });
  poll();
}

function query({ status, tag }) {
  const q = new URLSearchParams();
  if (status) q.set('status', status);
  if (tag) q.set('tag', tag);
  const s = q.toString();
  return s ? `?${s}` : '';
}

function emptyText({ status, tag }) {
  return status || tag ? 'No sweep matches these filters.' : 'No sweeps yet: submit one with “New sweep”.';
}

function filterForm(state, apply) {
  const status = h('select', { id: 'filter-status', value: state.status },
    h('option', { value: '' }, 'Any status'),
    SWEEP_STATUSES.map((s) => h('option', { value: s }, s)));
  const tag = h('input', { id: 'filter-tag', type: 'search', value: state.tag, placeholder: 'e.g. nightly' });
  const form = h('form', { class: 'filters', role: 'search', 'aria-label': 'Filter sweeps' },
    field('filter-status', 'Status', status),
    field('filter-tag', 'Tag', tag),
    h('button', { type: 'submit' }, 'Apply filters'));
  form.addEventListener('submit', (event) => {
    event.preventDefault();
    apply({ status: status.value, tag: tag.value.trim() });
  });
  status.addEventListener('change', () => apply({ status: status.value, tag: tag.value.trim() }));
  return form;
}

function sweepsHead() {
  return h('thead', {},
    h('tr', {},
      ['Name', 'Tags', 'Status', 'Progress'].map((t) => h('th', { scope: 'col' }, t)),
      POINT_STATUSES.map((c) => h('th', { scope: 'col', class: 'num' }, c)),
      h('th', { scope: 'col' }, 'Created'),
      h('th', { scope: 'col' }, 'Solver')));
}

/** Puts the sweeps in the table in the server's order, reusing the rows already there. */
function showSweeps(tbody, rows, sweeps) {
  const ids = new Set(sweeps.map((s) => s.id));
  for (const [id, row] of rows) {
    if (!ids.has(id)) {
      row.tr.remove();
      rows.delete(id);
    }
  }
  sweeps.forEach((sweep, i) => {
    let row = rows.get(sweep.id);
    if (!row) {
      row = sweepRow(sweep);
      rows.set(sweep.id, row);
    }
    row.update(sweep);
    if (tbody.children[i] !== row.tr) tbody.insertBefore(row.tr, tbody.children[i] ?? null);
  });
}

function sweepRow(sweep) {
  const status = h('td');
  const progress = progressMeter({ 'aria-label': `Progress of ${sweep.name}` }, { class: 'pct' });
  const counts = POINT_STATUSES.map(() => h('td', { class: 'num' }));
  const tr = h('tr', { 'data-sweep-id': sweep.id },
    h('td', {}, h('a', { href: `/sweeps/${sweep.id}` }, sweep.name)),
    h('td', {}, tagList(sweep.tags)),
    status,
    h('td', { class: 'progress-cell' }, progress.bar, progress.text),
    counts,
    h('td', { class: 'nowrap' }, fmtTime(sweep.created_at)),
    h('td', { class: 'mono' }, sweep.solver_version));
  const update = (s) => {
    if (status.firstChild?.dataset.status !== s.status) replace(status, badge(s.status));
    progress.set(s.progress);
    POINT_STATUSES.forEach((c, i) => {
      counts[i].textContent = String(s.counts[c]);
    });
  };
  return { tr, update };
}
