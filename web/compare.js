// The baseline panel of a sweep: choose a pinned baseline and see this sweep's drift against
// it (GET /api/sweeps/{id}/compare), an output of both against a varied parameter
// (compare.svg), and pin this sweep as a new baseline once it has completed.

import { ApiError, describe, getJson, sweepUrl, write } from '/assets/api.js';
import {
  announce, badge, field, fmtNum, fmtTime, fmtValue, h, isFinal, message, newestOnly, replace, setText, tableWrap,
} from '/assets/dom.js';
import { numericParams, plotImage, select } from '/assets/analysis.js';
import { OUTPUTS, outputLabel } from '/assets/results.js';

/** Rows of the drift table shown at most; the JSON link has them all. */
const ROWS = 200;
/** What a regression compares: every output but the wall time and the step counts. */
const COMPARED = Object.keys(OUTPUTS).filter((o) => !['solve_s', 'steps', 'newton_iterations'].includes(o));

/** The panel, {el, reload}. */
export function createComparison(sweep, signal) {
  const chosen = h('select', { id: 'baseline-select' });
  const all = h('input', { id: 'compare-all', type: 'checkbox' });
  const summary = h('p', { id: 'comparison-summary', 'aria-live': 'polite' });
  const body = h('div', { id: 'comparison-body' });
  const chart = comparisonChart(sweep, () => chosen.value, signal);
  const pin = pinForm(sweep, (name) => reload(name));
  const begin = newestOnly(signal);
  const controls = h('form', { class: 'filters', 'aria-label': 'Comparison settings' },
    field('baseline-select', 'Baseline', chosen),
    h('div', { class: 'field check' }, h('label', { for: 'compare-all' }, all, ' Show rows within tolerance too')),
    h('button', { type: 'submit' }, 'Compare'));

  const compareNow = async () => {
    const current = begin();
    const name = chosen.value;
    if (!name) return;
    const q = { baseline: name, limit: String(ROWS), all: all.checked ? 'true' : '' };
    try {
      const c = await getJson(sweepUrl(sweep.id, 'compare', q), { signal });
      if (!current()) return;
      setText(summary, summaryText(c));
      replace(body, driftTable(sweep, c, sweepUrl(sweep.id, 'compare', { ...q, limit: '100000' })));
      chart.draw();
    } catch (e) {
      if (!current()) return;
      setText(summary, '');
      replace(body, message(e instanceof ApiError && e.status === 409 ? 'muted' : 'error', describe(e)));
      chart.hide('');
    }
  };
  /** Lists the baselines (choosing `prefer`, else the one chosen, else one pinned from a sweep
   * of this name, else the first), then compares once the sweep has finished (the API
   * compares nothing else). */
  const reload = async (prefer) => {
    const current = begin();
    let list;
    let status;
    try {
      [list, { status }] = await Promise.all([
        getJson('/api/baselines', { signal }).then((b) => b.baselines),
        getJson(sweepUrl(sweep.id), { signal }),
      ]);
    } catch (e) {
      if (current()) replace(body, message('error', describe(e)));
      return;
    }
    if (!current()) return;
    const keep = prefer ?? chosen.value;
    replace(chosen, list.map((b) => h('option', { value: b.name },
      `${b.name} (${b.sweep_name}, ${b.points} points, ${fmtTime(b.created_at)})`)));
    controls.hidden = list.length === 0;
    if (!list.length) {
      setText(summary, '');
      replace(body, message('muted', 'No baseline is pinned yet. Pin a completed sweep below to compare later sweeps with it.'));
      chart.hide('');
      return;
    }
    const pick = list.find((b) => b.name === keep) ?? list.find((b) => b.sweep_name === sweep.name) ?? list[0];
    chosen.value = pick.name;
    if (isFinal(status)) {
      await compareNow();
    } else {
      setText(summary, '');
      replace(body, message('muted', 'The comparison is shown once the sweep has finished.'));
      chart.hide('');
    }
  };
  controls.addEventListener('submit', (event) => {
    event.preventDefault();
    compareNow();
  });
  chosen.addEventListener('change', compareNow);
  all.addEventListener('change', compareNow);

  const el = h('section', { class: 'panel', id: 'comparison', 'aria-labelledby': 'comparison-title' },
    h('h2', { id: 'comparison-title' }, 'Baseline comparison'),
    h('p', { class: 'muted' }, 'This sweep against a pinned baseline, point by point by the varied values: '
      + 'an output drifts when |now − baseline| exceeds abs + rel·|baseline|.'),
    controls, summary, body, chart.el, pin.el);
  reload();
  return { el, reload: () => reload() };
}

function summaryText(c) {
  const against = `against “${c.baseline.name}” (solver ${c.baseline.solver_version})`;
  return c.drifted
    ? `${c.drifted} of ${c.compared} compared rows drifted, ${against}.`
    : `No drift: all ${c.compared} compared rows of ${c.points} points are within tolerance, ${against}.`;
}

/** The drift table: one row per point and output (or per point, when it is on one side only). */
function driftTable(sweep, c, fullUrl) {
  if (!c.rows.length) return null;
  const params = Object.keys(sweep.vary ?? {});
  const table = h('table', { class: 'data compact', id: 'drift-table' },
    h('thead', {}, h('tr', {},
      params.map((p) => h('th', { scope: 'col' }, p)),
      h('th', { scope: 'col' }, 'Output'),
      ['Baseline', 'Now', 'Difference', 'Tolerance'].map((t) => h('th', { scope: 'col', class: 'num' }, t)),
      h('th', { scope: 'col' }, 'Verdict'))),
    h('tbody', {}, c.rows.map((r) => h('tr', { 'data-verdict': r.verdict },
      params.map((k) => h('td', { class: 'num' }, fmtValue(r.params[k]))),
      h('td', {}, r.output ? outputLabel(r.output) : h('em', {}, 'the whole point')),
      [r.base, r.now, r.difference, r.allowed].map((v) => h('td', { class: 'num' }, fmtNum(v))),
      h('td', {}, badge(r.verdict), r.error ? h('span', { class: 'muted' }, ` ${r.error}`) : null)))));
  return [
    tableWrap(table),
    c.total > c.rows.length
      ? h('p', { class: 'hint' }, `The first ${c.rows.length} of ${c.total} rows. `, h('a', { href: fullUrl }, 'All rows as JSON'))
      : null,
  ];
}

/** An output of the sweep (dots) and the baseline (lines) against a numeric varied parameter. */
function comparisonChart(sweep, baseline, signal) {
  const numeric = numericParams(sweep.vary);
  const x = select('compare-x', numeric.map((p) => [p, p]), numeric[0]);
  const y = select('compare-y', COMPARED.map((o) => [o, outputLabel(o)]), 'mean_thrust_gf');
  const image = plotImage('compare-plot', signal);
  const draw = () => {
    if (!numeric.length) {
      image.hide('No numeric parameter is varied, so there is nothing to plot against.');
      return;
    }
    const url = sweepUrl(sweep.id, 'compare.svg', { baseline: baseline(), x: x.value, y: y.value });
    image.show(url, `${outputLabel(y.value)} against ${x.value}: baseline “${baseline()}” as lines, this sweep as dots`);
  };
  x.addEventListener('change', draw);
  y.addEventListener('change', draw);
  const el = h('div', { class: 'chart' }, h('h3', {}, 'Baseline against this sweep'),
    h('div', { class: 'controls' },
      numeric.length > 1 ? field('compare-x', 'x: parameter', x) : null,
      field('compare-y', 'y: output', y)),
    image.el);
  return { el, draw, hide: image.hide };
}

/** Pins this sweep as a baseline under a name the user gives. */
function pinForm(sweep, onPinned) {
  const name = h('input', { id: 'pin-name', type: 'text', required: true, maxlength: '64', pattern: '[A-Za-z0-9_.\\-]+',
    placeholder: 'e.g. hover-2026-12', autocomplete: 'off', 'aria-describedby': 'pin-name-hint' });
  const status = h('div', { id: 'pin-status', 'aria-live': 'polite' });
  const button = h('button', { id: 'pin', type: 'submit' }, 'Pin as baseline');
  const form = h('form', { class: 'filters', 'aria-label': 'Pin this sweep as a baseline' },
    field('pin-name', 'New baseline name', name, 'Letters, digits, _, - or .; the sweep must have completed.'),
    button);
  form.addEventListener('submit', async (event) => {
    event.preventDefault();
    button.disabled = true;
    try {
      const pinned = await write('POST', '/api/baselines', { name: name.value.trim(), sweep_id: sweep.id });
      announce(status, 'note', `Pinned as baseline “${pinned.name}” (${pinned.points} points).`);
      name.value = '';
      onPinned(pinned.name);
    } catch (e) {
      announce(status, 'error', describe(e));
    } finally {
      button.disabled = false;
    }
  });
  return { el: h('div', { class: 'pin' }, h('h3', {}, 'Pin this sweep'), form, status) };
}
