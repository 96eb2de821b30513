// The sweep's points: the results table (server-side sort by any column header, filter chips,
// status select, 50-row pages, CSV/JSON downloads of the current selection), the list of failed
// points with their errors, and what the other views share: the output names and labels, and
// the selection (status and filters) as query parameters.

import { describe, getJson, isPointHash, sweepUrl } from '/assets/api.js';
import {
  POINT_STATUSES, announce, assignments, badge, field, fmtNum, fmtValue, h, message, newestOnly, replace, setText,
  tableWrap,
} from '/assets/dom.js';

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
  mid_stroke_geometric_aoa_deg: ['Mid-stroke geometric angle of attack', '°'],
  tip_bending_velocity_m_s: ['Tip bending velocity', 'm/s'],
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
const PAGE = 50;
/** The API's largest page: a download asks for it, so that it holds the whole selection. */
const DOWNLOAD_ROWS = 100_000;

/** The status and filter query parameters of a selection ({status, filters: [{name, op,
 * value}]}), as the results and every plot take them. */
export function selectionQuery({ status, filters }) {
  const q = new URLSearchParams();
  if (status) q.set('status', status);
  for (const f of filters) q.append('filter', `${f.name}:${f.op}:${f.value}`);
  return q;
}

/** The results table of a sweep. `selection()` gives the status and filters ({status,
 * filters}) that the plots share; onSelectionChange runs when they change. */
export function createResults(sweep, signal, onSelectionChange) {
  const params = Object.keys(sweep.vary ?? {});
  const state = { status: '', filters: [], sort: 'index', order: 'asc', offset: 0 };
  const parts = {
    table: resultsTable(sweep, params, state, () => load()),
    pager: createPager((offset) => {
      state.offset = offset;
      load();
    }),
    notice: h('div', { 'aria-live': 'polite' }),
    downloads: h('p', { class: 'downloads' }),
  };
  const load = pageLoader(sweep, state, parts, signal);
  const changeSelection = (change) => {
    change();
    state.offset = 0;
    chips.show();
    load();
    onSelectionChange();
  };
  const builder = filterBuilder(params, state, changeSelection);
  const chips = filterChips(state.filters, (i) => {
    changeSelection(() => state.filters.splice(i, 1));
    builder.value.focus();
  });

  const el = h('section', { class: 'panel', id: 'results-panel', 'aria-labelledby': 'results-title' },
    h('h2', { id: 'results-title' }, 'Results'),
    builder.el,
    chips.el,
    parts.notice,
    tableWrap(parts.table.el),
    parts.pager.el,
    parts.downloads);
  load();
  const selection = () => ({ status: state.status, filters: state.filters.map((f) => ({ ...f })) });
  return { el, reload: load, selection };
}

/** The function that loads the page of rows state names and shows it in the table, pager,
 * notice and download links. */
function pageLoader(sweep, state, { table, pager, notice, downloads }, signal) {
  const begin = newestOnly(signal);
  const pageUrl = (extra) => {
    const q = selectionQuery(state);
    q.set('sort', state.sort);
    q.set('order', state.order);
    for (const [k, v] of Object.entries(extra)) q.set(k, v);
    return sweepUrl(sweep.id, 'results', q);
  };
  const load = async () => {
    const current = begin();
    table.busy(true);
    try {
      const page = await getJson(pageUrl({ limit: PAGE, offset: state.offset }), { signal });
      if (!current()) return;
      if (state.offset > 0 && state.offset >= page.total) {
        // The selection shrank since the last page (e.g. its queued points were cancelled).
        state.offset = Math.max(0, Math.ceil(page.total / PAGE) - 1) * PAGE;
        load();
        return;
      }
      table.show(page.rows);
      announce(notice, 'muted', page.total ? '' : 'No point matches this selection.');
      pager.update(page);
      showDownloads(downloads, pageUrl);
    } catch (e) {
      if (!current()) return;
      table.show([]);
      announce(notice, 'error', describe(e));
      pager.update(null);
    } finally {
      if (current()) table.busy(false);
    }
  };
  return load;
}

/** The active filters, each with its remove button (remove(i) takes filter i out). */
function filterChips(filters, remove) {
  const el = h('ul', { class: 'chips', 'aria-label': 'Active filters' });
  const show = () => replace(el, filters.map((f, i) => {
    const text = `${f.name} ${OPS[f.op]} ${f.value}`;
    return h('li', { class: 'chip' }, text,
      h('button', { type: 'button', 'aria-label': `Remove filter ${text}`, onclick: () => remove(i) }, '×'));
  }));
  return { el, show };
}

/** Status select and the column/op/value filter builder; value is the value input. */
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
  const el = h('form', { class: 'filters', 'aria-label': 'Filter results' },
    field('results-status', 'Point status', status),
    field('filter-column', 'Column', column),
    field('filter-op', 'Operator', op),
    field('filter-value', 'Value', value),
    h('button', { type: 'submit' }, 'Add filter'));
  el.addEventListener('submit', (event) => {
    event.preventDefault();
    const text = value.value.trim();
    if (!text) {
      value.focus();
      return;
    }
    changeSelection(() => state.filters.push({ name: column.value, op: op.value, value: text }));
    value.value = '';
  });
  return { el, value };
}

/** The table: sortable headers (a button in each th, aria-sort on the sorted one) and rows. */
function resultsTable(sweep, params, state, reload) {
  const columns = [
    // Visually "#", but a button named "#" says nothing to a screen reader.
    { key: 'index', label: '#', name: 'Index', sortable: true },
    { key: 'status', label: 'Status' },
    ...params.map((p) => ({ key: p, label: p, sortable: true, param: true })),
    ...TABLE_OUTPUTS.map((o) => ({ key: o, label: SHORT[o], sortable: true })),
    { key: 'point', label: 'Point' },
  ];
  const heads = columns.map((c) => h('th', { scope: 'col', 'data-column': c.key, class: c.sortable ? 'sortable' : null },
    c.sortable ? h('button', { type: 'button', 'aria-label': c.name, onclick: () => sortBy(c.key) },
      c.label, h('span', { class: 'sort-mark', 'aria-hidden': 'true' })) : c.label));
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
        return h('td', {}, pointLink(sweep, row, String(row.hash).slice(0, 10),
          { class: 'mono', 'aria-label': `Point ${row.index} details` }));
      }
      const value = c.param ? row.params[c.key] : row.outputs?.[c.key];
      return h('td', { class: typeof value === 'number' ? 'num' : null, 'data-column': c.key,
        'data-value': value ?? null }, c.param ? fmtValue(value) : fmtNum(value));
    }));
}

/** A link to a point's page, with the sweep to go back to; text only when the server's hash
 * is not a hash, so that nothing else can end up in the address. */
function pointLink(sweep, row, text, attrs = {}) {
  if (!isPointHash(row.hash)) return h('span', {}, text);
  return h('a', { ...attrs, href: `/points/${encodeURIComponent(row.hash)}?sweep=${sweep.id}` }, text);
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
    setText(range, `rows ${page.total ? page.offset + 1 : 0}–${last} of ${page.total}`);
  };
  update(null);
  return { el, update };
}

function showDownloads(el, pageUrl) {
  replace(el, 'Download this selection: ',
    h('a', { href: pageUrl({ limit: DOWNLOAD_ROWS, offset: 0, format: 'csv' }), download: '' }, 'CSV'), ' · ',
    h('a', { href: pageUrl({ limit: DOWNLOAD_ROWS, offset: 0, format: 'json' }), download: '' }, 'JSON'));
}

/** The failed points of a sweep with their errors (hidden while there are none). */
export function createFailures(sweep, signal) {
  const list = h('ul', { class: 'failures' });
  const el = h('section', { class: 'panel', id: 'failures', 'aria-labelledby': 'failures-title', hidden: true },
    h('h2', { id: 'failures-title' }, 'Failed points'), list);
  const begin = newestOnly(signal);
  const reload = async () => {
    const current = begin();
    try {
      const page = await getJson(sweepUrl(sweep.id, 'results', { status: 'failed', limit: 100 }), { signal });
      if (!current()) return;
      el.hidden = page.total === 0;
      replace(list, page.rows.map((row) => h('li', {},
        pointLink(sweep, row, `Point ${row.index}`),
        ` (${assignments(row.params)}): `,
        h('span', { class: 'error-text' }, row.error ?? 'no error recorded'))),
      page.total > page.rows.length && h('li', { class: 'muted' }, `and ${page.total - page.rows.length} more`));
    } catch (e) {
      if (!current()) return;
      el.hidden = false;
      replace(list, h('li', {}, message('error', describe(e))));
    }
  };
  if (sweep.counts.failed > 0) reload();
  return { el, reload };
}
