// The sweep's points: the results table (server-side sort by any column header, filter chips,
// status select, 50-row pages, CSV/JSON downloads of the current selection), the list of failed
// points with their errors, and the output names and labels the other views share.

import { describe, getJson } from '/assets/api.js';
import { badge, fmtNum, fmtValue, h, message, replace, tableWrap } from '/assets/dom.js';

/** Every numeric output of a result, with its label and unit. */
export const OUTPUTS = {
  mean_thrust_gf: ['Mean thrust', 'gf'],
  mean_roll_nmm: ['Mean roll moment', 'N·mm'],
  mean_pitch_nmm: ['Mean pitch moment', 'N·mm'],
  mean_yaw_nmm: ['Mean yaw moment', 'N·mm'],
  peak_roll_nmm: ['Peak roll moment', 'N·mm'],
  peak_pitch_nmm: ['Peak pitch moment', 'N·mm'],
  peak_yaw_nmm: ['Peak yaw moment', 'N·mm'],
  power_mw: ['Power', 'mW'],
  tip_displacement_mm: ['Tip displacement', 'mm'],
  pitch_amplitude_deg: ['Pitch amplitude', '°'],
  mid_stroke_aoa_deg: ['Mid-stroke angle of attack', '°'],
  wing_mass_g: ['Wing mass', 'g'],
  vehicle_mass_g: ['Vehicle mass', 'g'],
  cycles: ['Cycles', ''],
  steps: ['Steps', ''],
  newton_iterations: ['Newton iterations', ''],
  solve_s: ['Solve time', 's'],
};

/** An output's label with its unit, e.g. "Mean thrust (gf)"; other names as they are. */
export function outputLabel(name) {
  const [label, unit] = OUTPUTS[name] ?? [name, ''];
  return unit ? `${label} (${unit})` : label;
}

const TABLE_OUTPUTS = ['mean_thrust_gf', 'mean_roll_nmm', 'mean_pitch_nmm', 'mean_yaw_nmm', 'power_mw',
  'tip_displacement_mm', 'pitch_amplitude_deg', 'mid_stroke_aoa_deg', 'vehicle_mass_g', 'solve_s'];
const SHORT = {
  mean_thrust_gf: 'Thrust (gf)', mean_roll_nmm: 'Roll (N·mm)', mean_pitch_nmm: 'Pitch (N·mm)',
  mean_yaw_nmm: 'Yaw (N·mm)', power_mw: 'Power (mW)', tip_displacement_mm: 'Tip disp. (mm)',
  pitch_amplitude_deg: 'Pitch amp. (°)', mid_stroke_aoa_deg: 'AoA mid (°)', vehicle_mass_g: 'Mass (g)',
  solve_s: 'Solve (s)',
};
const OPS = { eq: '=', ne: '≠', lt: '<', le: '≤', gt: '>', ge: '≥' };
const POINT_STATUSES = ['done', 'failed', 'running', 'queued', 'cancelled'];
const PAGE = 50;

/** The results table of a sweep. `selection()` gives the status and filter query parameters
 * that the plots share; onSelectionChange runs when they change. */
export function createResults(sweep, onSelectionChange) {
  const params = Object.keys(sweep.vary ?? {});
  const state = { status: '', filters: [], sort: 'index', order: 'asc', offset: 0 };
  const table = resultsTable(sweep, params, state, () => load());
  const chips = h('ul', { class: 'chips', 'aria-label': 'Active filters' });
  const pager = createPager((offset) => {
    state.offset = offset;
    load();
  });
  const notice = h('div', { 'aria-live': 'polite' });
  const downloads = h('p', { class: 'downloads' });
  let latest = 0;

  const selection = () => {
    const q = new URLSearchParams();
    if (state.status) q.set('status', state.status);
    for (const f of state.filters) q.append('filter', `${f.name}:${f.op}:${f.value}`);
    return q;
  };
  const pageQuery = (extra) => {
    const q = selection();
    q.set('sort', state.sort);
    q.set('order', state.order);
    for (const [k, v] of Object.entries(extra)) q.set(k, v);
    return `${sweep.links.results}?${q}`;
  };
  const changeSelection = (change) => {
    change();
    state.offset = 0;
    showChips();
    load();
    onSelectionChange();
  };
  const showChips = () => replace(chips, state.filters.map((f, i) => {
    const text = `${f.name} ${OPS[f.op]} ${f.value}`;
    return h('li', { class: 'chip' }, text,
      h('button', { type: 'button', 'aria-label': `Remove filter ${text}`,
        onclick: () => {
          changeSelection(() => state.filters.splice(i, 1));
          document.getElementById('filter-value').focus();
        } }, '×'));
  }));
  const load = async () => {
    const mine = ++latest;
    table.busy(true);
    try {
      const page = await getJson(pageQuery({ limit: PAGE, offset: state.offset }));
      if (mine !== latest) return;
      table.show(page.rows);
      replace(notice, page.total ? null : message('muted', 'No point matches this selection.'));
      pager.update(page);
      showDownloads(downloads, pageQuery);
    } catch (e) {
      if (mine !== latest) return;
      table.show([]);
      replace(notice, message('error', describe(e)));
      pager.update(null);
    } finally {
      if (mine === latest) table.busy(false);
    }
  };

  const el = h('section', { class: 'panel', id: 'results-panel', 'aria-labelledby': 'results-title' },
    h('h2', { id: 'results-title' }, 'Results'),
    filterBuilder(params, state, changeSelection),
    chips,
    notice,
    tableWrap(table.el),
    pager.el,
    downloads);
  load();
  return { el, reload: load, selection };
}

/** Status select and the column/op/value filter builder. */
function filterBuilder(params, state, changeSelection) {
  const status = h('select', { id: 'results-status' },
    h('option', { value: '' }, 'Any status'),
    POINT_STATUSES.map((s) => h('option', { value: s }, s)));
  status.addEventListener('change', () => changeSelection(() => { state.status = status.value; }));
  const column = h('select', { id: 'filter-column' },
    h('optgroup', { label: 'Varied parameters' }, params.map((p) => h('option', { value: p }, p))),
    h('optgroup', { label: 'Outputs' }, Object.keys(OUTPUTS).map((o) => h('option', { value: o }, outputLabel(o)))));
  const op = h('select', { id: 'filter-op' },
    Object.entries(OPS).map(([value, text]) => h('option', { value }, text)));
  const value = h('input', { id: 'filter-value', type: 'text', inputmode: 'decimal', placeholder: 'e.g. 12' });
  const form = h('form', { class: 'filters', 'aria-label': 'Filter results' },
    h('div', { class: 'field' }, h('label', { for: 'results-status' }, 'Point status'), status),
    h('div', { class: 'field' }, h('label', { for: 'filter-column' }, 'Column'), column),
    h('div', { class: 'field narrow' }, h('label', { for: 'filter-op' }, 'Operator'), op),
    h('div', { class: 'field' }, h('label', { for: 'filter-value' }, 'Value'), value),
    h('button', { type: 'submit' }, 'Add filter'));
  form.addEventListener('submit', (event) => {
    event.preventDefault();
    const text = value.value.trim();
    if (!text) {
      value.focus();
      return;
    }
    changeSelection(() => state.filters.push({ name: column.value, op: op.value, value: text }));
    value.value = '';
  });
  return form;
}

/** The table: sortable headers (a button in each th, aria-sort on the sorted one) and rows. */
function resultsTable(sweep, params, state, reload) {
  const columns = [
    { key: 'index', label: '#', sortable: true },
    { key: 'status', label: 'Status' },
    ...params.map((p) => ({ key: p, label: p, sortable: true, param: true })),
    ...TABLE_OUTPUTS.map((o) => ({ key: o, label: SHORT[o], sortable: true })),
    { key: 'point', label: 'Point' },
  ];
  const heads = columns.map((c) => h('th', { scope: 'col', 'data-column': c.key, class: c.sortable ? 'sortable' : null },
    c.sortable ? h('button', { type: 'button', onclick: () => sortBy(c.key) }, c.label, h('span', { class: 'sort-mark', 'aria-hidden': 'true' })) : c.label));
  const tbody = h('tbody');
  const el = h('table', { id: 'results', class: 'data' },
    h('caption', { class: 'visually-hidden' }, 'Points of the sweep; the column headers sort'),
    h('thead', {}, h('tr', {}, heads)), tbody);

  const markSort = () => heads.forEach((th, i) => {
    const sorted = columns[i].key === state.sort;
    if (sorted) th.setAttribute('aria-sort', state.order === 'asc' ? 'ascending' : 'descending');
    else th.removeAttribute('aria-sort');
    const mark = th.querySelector('.sort-mark');
    if (mark) mark.textContent = sorted ? (state.order === 'asc' ? ' ▲' : ' ▼') : '';
  });
  const sortBy = (key) => {
    state.order = state.sort === key && state.order === 'asc' ? 'desc' : 'asc';
    state.sort = key;
    state.offset = 0;
    markSort();
    reload();
  };
  const show = (rows) => keepFocus(tbody, () => replace(tbody, rows.map((row) => resultRow(sweep, columns, row))));
  const busy = (on) => el.setAttribute('aria-busy', String(on));
  markSort();
  return { el, show, busy };
}

function resultRow(sweep, columns, row) {
  return h('tr', { 'data-point-id': row.point_id },
    columns.map((c) => {
      if (c.key === 'index') return h('td', { class: 'num', 'data-column': 'index' }, String(row.index));
      if (c.key === 'status') return h('td', {}, badge(row.status));
      if (c.key === 'point') {
        return h('td', {}, h('a', { class: 'mono', href: `/points/${row.hash}?sweep=${sweep.id}`,
          'aria-label': `Point ${row.index} details` }, row.hash.slice(0, 10)));
      }
      const value = c.param ? row.params[c.key] : row.outputs?.[c.key];
      return h('td', { class: typeof value === 'number' ? 'num' : null, 'data-column': c.key,
        'data-value': value ?? null }, c.param ? fmtValue(value) : fmtNum(value));
    }));
}

/** Runs a re-render of container and puts focus back on the same link if it was inside. */
function keepFocus(container, render) {
  const focused = container.contains(document.activeElement) ? document.activeElement.getAttribute('href') : null;
  render();
  if (focused) container.querySelector(`a[href="${CSS.escape(focused)}"]`)?.focus();
}

/** Previous/Next buttons and "rows a–b of N"; the buttons stay in place, so focus does too. */
function createPager(go) {
  let page = null;
  const previous = h('button', { type: 'button', onclick: () => go(Math.max(0, page.offset - PAGE)) }, 'Previous');
  const next = h('button', { type: 'button', onclick: () => go(page.offset + PAGE) }, 'Next');
  const range = h('span', { id: 'results-range', 'aria-live': 'polite' });
  const el = h('div', { class: 'pager' }, previous, range, next);
  const update = (shown) => {
    page = shown;
    el.hidden = !page;
    if (!page) return;
    const last = page.offset + page.rows.length;
    const focused = document.activeElement;
    previous.disabled = page.offset === 0;
    next.disabled = last >= page.total;
    if (focused === next && next.disabled && !previous.disabled) previous.focus();
    if (focused === previous && previous.disabled && !next.disabled) next.focus();
    range.textContent = `rows ${page.total ? page.offset + 1 : 0}–${last} of ${page.total}`;
  };
  update(null);
  return { el, update };
}

function showDownloads(el, pageQuery) {
  replace(el, 'Download this selection: ',
    h('a', { href: pageQuery({ limit: 100000, offset: 0, format: 'csv' }), download: '' }, 'CSV'), ' · ',
    h('a', { href: pageQuery({ limit: 100000, offset: 0, format: 'json' }), download: '' }, 'JSON'));
}

/** The failed points of a sweep with their errors (hidden while there are none). */
export function createFailures(sweep) {
  const list = h('ul', { class: 'failures' });
  const el = h('section', { class: 'panel', id: 'failures', 'aria-labelledby': 'failures-title', hidden: true },
    h('h2', { id: 'failures-title' }, 'Failed points'), list);
  const reload = async () => {
    try {
      const page = await getJson(`${sweep.links.results}?status=failed&limit=100`);
      el.hidden = page.total === 0;
      replace(list, page.rows.map((row) => h('li', {},
        h('a', { href: `/points/${row.hash}?sweep=${sweep.id}` }, `Point ${row.index}`),
        ` (${Object.entries(row.params).map(([k, v]) => `${k} = ${fmtValue(v)}`).join(', ')}): `,
        h('span', { class: 'error-text' }, row.error ?? 'no error recorded'))),
      page.total > page.rows.length && h('li', { class: 'muted' }, `and ${page.total - page.rows.length} more`));
    } catch (e) {
      el.hidden = false;
      replace(list, h('li', {}, message('error', describe(e))));
    }
  };
  if (sweep.counts.failed > 0) reload();
  return { el, reload };
}
