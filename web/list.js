// The sweeps list (/): status and tag filters kept in the query string, and a table of sweeps
// with live progress, polled every 2 s while a listed sweep is queued or running, every 15 s
// otherwise, and not at all while the tab is hidden. Rows are updated in place, so focus stays.

import { describe, getJson } from '/assets/api.js';
import { badge, fmtPercent, fmtTime, h, message, replace, tableWrap } from '/assets/dom.js';

const STATUSES = ['queued', 'running', 'completed', 'cancelled'];
const COUNTS = ['queued', 'running', 'done', 'failed', 'cancelled'];
const FAST_MS = 2000;
const SLOW_MS = 15000;

/** Renders the list into main; returns the function that stops its polling. */
export function renderList(main) {
  document.title = 'Sweeps · flapsweep';
  const params = new URLSearchParams(location.search);
  const state = { status: params.get('status') ?? '', tag: params.get('tag') ?? '' };
  const rows = new Map();
  const tbody = h('tbody');
  const notice = h('div', { class: 'notice', 'aria-live': 'polite' });
  let timer = null;
  let stopped = false;
  let latest = 0;

  const schedule = (ms) => {
    clearTimeout(timer);
    if (!stopped) timer = setTimeout(poll, ms);
  };
  const poll = async () => {
    if (document.hidden) return; // visibilitychange polls again
    const mine = ++latest;
    try {
      const { sweeps } = await getJson(`/api/sweeps${query(state)}`);
      if (stopped || mine !== latest) return;
      showSweeps(tbody, rows, sweeps);
      replace(notice, sweeps.length ? null : message('muted', emptyText(state)));
      schedule(sweeps.some((s) => s.status === 'queued' || s.status === 'running') ? FAST_MS : SLOW_MS);
    } catch (e) {
      if (stopped || mine !== latest) return;
      replace(notice, message('error', `Could not load the sweeps: ${describe(e)}`));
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
  poll();
  return () => {
    stopped = true;
    clearTimeout(timer);
    document.removeEventListener('visibilitychange', onVisibility);
  };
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
    STATUSES.map((s) => h('option', { value: s }, s)));
  const tag = h('input', { id: 'filter-tag', type: 'search', value: state.tag, placeholder: 'e.g. nightly' });
  const form = h('form', { class: 'filters', role: 'search', 'aria-label': 'Filter sweeps' },
    h('div', { class: 'field' }, h('label', { for: 'filter-status' }, 'Status'), status),
    h('div', { class: 'field' }, h('label', { for: 'filter-tag' }, 'Tag'), tag),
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
      COUNTS.map((c) => h('th', { scope: 'col', class: 'num' }, c)),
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
  const bar = h('progress', { max: '1', 'aria-label': `Progress of ${sweep.name}` });
  const pct = h('span', { class: 'pct' });
  const counts = COUNTS.map(() => h('td', { class: 'num' }));
  const tr = h('tr', { 'data-sweep-id': sweep.id },
    h('td', {}, h('a', { href: `/sweeps/${sweep.id}` }, sweep.name)),
    h('td', {}, sweep.tags.map((t) => h('span', { class: 'tag' }, t))),
    status,
    h('td', { class: 'progress-cell' }, bar, pct),
    counts,
    h('td', { class: 'nowrap' }, fmtTime(sweep.created_at)),
    h('td', { class: 'mono' }, sweep.solver_version));
  const update = (s) => {
    if (status.firstChild?.dataset.status !== s.status) replace(status, badge(s.status));
    bar.value = s.progress;
    pct.textContent = fmtPercent(s.progress);
    COUNTS.forEach((c, i) => {
      counts[i].textContent = String(s.counts[c]);
    });
  };
  return { tr, update };
}
