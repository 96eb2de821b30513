// The sweep's analysis panels: the server-drawn plots (output against a parameter with an
// optional series and the weight line, the thrust-margin map, the control moments), each with
// the results table's status and filters, and the feasibility panel (weight and margin inputs,
// thresholds, points coloured by verdict), whose weight also draws the plots' weight line.

import { describe, getJson, reasonOf, sweepUrl } from '/assets/api.js';
import {
  announce, assignments, badge, field, fmtNum, fmtValue, h, message, newestOnly, replace, setText, tableWrap,
} from '/assets/dom.js';
import { OUTPUTS, outputLabel, selectionQuery } from '/assets/results.js';

const DEFAULT_WEIGHT_G = '23.2';

/** The plots and feasibility sections of a sweep, each {el, reload}. `selection()` gives the
 * results table's status and filters. */
export function createAnalysis(sweep, selection, signal) {
  const feasibility = createFeasibility(sweep, signal, () => plots.reload());
  const plots = createPlots(sweep, selection, feasibility.weight, signal);
  return { plots, feasibility: { el: feasibility.el, reload: feasibility.reload } };
}

/** Varied parameters whose levels are numbers (a number list or a range). */
export function numericParams(vary) {
  return Object.entries(vary ?? {})
    .filter(([, levels]) => (Array.isArray(levels) ? levels.every((v) => typeof v === 'number') : true))
    .map(([name]) => name);
}

export function select(id, options, chosen) {
  return h('select', { id, value: chosen },
    options.map(([value, text]) => h('option', { value }, text)));
}

/** An img that shows a server-drawn SVG, or the server's reason when it cannot be drawn. */
export function plotImage(id, signal) {
  const img = h('img', { id, class: 'plot', alt: '', hidden: true });
  const note = h('div', { 'aria-live': 'polite' });
  img.addEventListener('load', () => announce(note, 'muted', ''));
  img.addEventListener('error', async () => {
    const url = img.getAttribute('src');
    if (!url) return;
    img.hidden = true;
    const reason = await reasonOf(url, { signal });
    if (img.getAttribute('src') === url && !signal.aborted) announce(note, 'muted', reason);
  });
  const show = (url, alt) => {
    img.alt = alt;
    img.hidden = false;
    if (img.getAttribute('src') !== url) img.src = url;
  };
  const hide = (text) => {
    img.hidden = true;
    img.removeAttribute('src');
    announce(note, 'muted', text);
  };
  return { el: h('div', { class: 'plot-frame' }, img, note), show, hide };
}

function createPlots(sweep, selection, weight, signal) {
  const numeric = numericParams(sweep.vary);
  const el = h('section', { class: 'panel', id: 'plots', 'aria-labelledby': 'plots-title' },
    h('h2', { id: 'plots-title' }, 'Plots'));
  if (!numeric.length) {
    el.append(message('muted', 'No numeric parameter is varied, so there is nothing to plot against.'));
    return { el, reload: () => {} };
  }
  const url = (path, q) => {
    const query = selectionQuery(selection());
    for (const [k, v] of Object.entries(q)) if (v) query.set(k, v);
    return sweepUrl(sweep.id, path, query);
  };
  const shared = { numeric, params: Object.keys(sweep.vary ?? {}), selection, url, weight, signal };
  const charts = [outputChart(shared), momentsChart(shared)];
  if (numeric.length >= 2) charts.splice(1, 0, marginChart(shared));
  el.append(h('div', { class: 'charts' }, charts.map((c) => c.el)));

  const begin = newestOnly(signal);
  // Why no chart can be drawn for the current selection, or null when they can.
  let blocked = 'Loading…';
  /** Draws only when the selection has a done point, so no request is answered 409. */
  const reload = async () => {
    const current = begin();
    const reason = await nothingToPlot(sweep, selection(), signal);
    if (!current()) return;
    blocked = reason;
    for (const c of charts) {
      if (blocked) c.hide(blocked);
      else c.draw();
    }
  };
  // A chart's own controls redraw only it (change events bubble up to the chart).
  for (const c of charts) {
    c.el.addEventListener('change', () => {
      if (!blocked) c.draw();
    });
  }
  reload();
  return { el, reload };
}

/** Why the selection has nothing to plot, or null when it has a done point. */
async function nothingToPlot(sweep, chosen, signal) {
  if (chosen.status && chosen.status !== 'done') return 'The plots show done points; this selection has none.';
  const query = selectionQuery({ ...chosen, status: 'done' });
  query.set('limit', '1');
  try {
    const page = await getJson(sweepUrl(sweep.id, 'results', query), { signal });
    return page.total ? null : 'No point of this selection is done yet; the plots appear as points finish.';
  } catch (e) {
    return describe(e);
  }
}

/** A chart section: heading, controls, and its image. plot() gives the image's {url, alt}, or
 * {reason} when the chosen controls cannot give a plot. */
function chart(title, id, controls, plot, signal) {
  const image = plotImage(id, signal);
  const draw = () => {
    const { url, alt, reason } = plot();
    if (reason) image.hide(reason);
    else image.show(url, alt);
  };
  const el = h('div', { class: 'chart' }, h('h3', {}, title), h('div', { class: 'controls' }, controls), image.el);
  return { el, draw, hide: image.hide };
}

function outputChart({ numeric, params, url, weight, signal }) {
  const x = select('plot-x', numeric.map((p) => [p, p]), numeric[0]);
  const y = select('plot-y', Object.keys(OUTPUTS).map((o) => [o, outputLabel(o)]), 'mean_thrust_gf');
  const series = h('select', { id: 'plot-series' });
  const fillSeries = () => {
    const keep = series.value;
    replace(series, h('option', { value: '' }, 'None'),
      params.filter((p) => p !== x.value).map((p) => h('option', { value: p }, p)));
    series.value = [...series.options].some((o) => o.value === keep) ? keep : '';
  };
  fillSeries();
  x.addEventListener('change', fillSeries);
  return chart('Output against a parameter', 'plot',
    [field('plot-x', 'x: parameter', x), field('plot-y', 'y: output', y), field('plot-series', 'One line per', series)],
    () => {
      const w = weight();
      const alt = `${outputLabel(y.value)} against ${x.value}${series.value ? `, one line per ${series.value}` : ''}`
        + `${w ? `, with the weight line at ${w} g` : ''}`;
      return { url: url('plot.svg', { x: x.value, y: y.value, series: series.value, weight_g: w }), alt };
    }, signal);
}

/** The margin map needs one point per (x, y): every other varied parameter fixed by an
 * equality filter of the results table. */
function marginChart({ numeric, params, selection, url, weight, signal }) {
  const x = select('margin-x', numeric.map((p) => [p, p]), numeric[0]);
  const y = select('margin-y', numeric.map((p) => [p, p]), numeric[1]);
  return chart('Thrust margin map', 'margin-plot',
    [field('margin-x', 'x: parameter', x), field('margin-y', 'y: parameter', y)],
    () => {
      if (x.value === y.value) return { reason: 'Pick two different parameters for the map.' };
      const fixed = selection().filters.filter((f) => f.op === 'eq').map((f) => f.name);
      const free = params.filter((p) => p !== x.value && p !== y.value && !fixed.includes(p));
      if (free.length) {
        return { reason: `${free.join(', ')} also ${free.length > 1 ? 'vary' : 'varies'}: add an “=” filter for `
          + `${free.length > 1 ? 'each' : 'it'} in the results table to draw the map.` };
      }
      const w = weight();
      const alt = `Thrust margin (thrust minus ${w ? `${w} g` : 'each design’s weight'}) over ${x.value} and ${y.value}, with the zero-margin boundary`;
      return { url: url('margin.svg', { x: x.value, y: y.value, weight_g: w }), alt };
    }, signal);
}

function momentsChart({ numeric, url, signal }) {
  const preferred = numeric.find((p) => p.startsWith('control_')) ?? numeric[0];
  const x = select('moments-x', numeric.map((p) => [p, p]), preferred);
  return chart('Control moments', 'moments-plot', [field('moments-x', 'x: parameter', x)],
    () => ({ url: url('moments.svg', { x: x.value }), alt: `Mean roll, pitch and yaw moments (N·mm) against ${x.value}` }),
    signal);
}

/** The feasibility panel; weight() is the weight in grams given (or '' for each design's own). */
function createFeasibility(sweep, signal, onWeightChange) {
  const weight = h('input', { id: 'weight-g', type: 'number', step: 'any', min: '0', inputmode: 'decimal',
    value: DEFAULT_WEIGHT_G, 'aria-describedby': 'weight-hint' });
  const margin = h('input', { id: 'margin-pct', type: 'number', step: 'any', inputmode: 'decimal', value: '0' });
  const weightError = h('p', { id: 'weight-error', class: 'field-error', hidden: true });
  const summary = h('p', { id: 'feasibility-summary', 'aria-live': 'polite' });
  const body = h('div', { id: 'feasibility-body' });
  const begin = newestOnly(signal);

  const setWeightError = (text) => {
    weightError.hidden = !text;
    weightError.textContent = text ?? '';
    if (text) {
      weight.setAttribute('aria-invalid', 'true');
      weight.setAttribute('aria-describedby', 'weight-hint weight-error');
    } else {
      weight.removeAttribute('aria-invalid');
      weight.setAttribute('aria-describedby', 'weight-hint');
    }
  };
  const reload = async () => {
    const current = begin();
    const w = weight.value.trim();
    if (w && !(Number(w) > 0)) {
      setWeightError('The weight must be a number greater than 0.');
      return;
    }
    const q = { margin_pct: margin.value.trim() || '0', weight_g: w };
    try {
      const report = await getJson(sweepUrl(sweep.id, 'feasibility', q), { signal });
      if (!current()) return;
      setWeightError(null);
      setText(summary, summaryText(report));
      replace(body, feasibilityReport(sweep, report));
    } catch (e) {
      if (!current()) return;
      if (e.field === 'weight_g') setWeightError(describe(e));
      else replace(body, message('error', describe(e)));
    }
  };
  const form = h('form', { class: 'filters', 'aria-label': 'Feasibility settings' },
    field('weight-g', 'Vehicle weight (g)', weight),
    field('margin-pct', 'Climb margin (%)', margin),
    h('button', { type: 'submit' }, 'Update'));
  const apply = () => {
    reload();
    onWeightChange();
  };
  form.addEventListener('submit', (event) => {
    event.preventDefault();
    apply();
  });
  weight.addEventListener('change', apply);
  margin.addEventListener('change', reload);

  const el = h('section', { class: 'panel', id: 'feasibility', 'aria-labelledby': 'feasibility-title' },
    h('h2', { id: 'feasibility-title' }, 'Feasibility'),
    h('p', { class: 'muted' }, 'Can the vehicle climb? Thrust against weight, per done point.'),
    form,
    h('p', { id: 'weight-hint', class: 'hint' }, 'An empty weight uses each design’s own mass.'),
    weightError,
    summary,
    body);
  reload();
  const validWeight = () => {
    const w = weight.value.trim();
    return Number(w) > 0 ? w : '';
  };
  return { el, reload, weight: validWeight };
}

function summaryText(report) {
  const weightText = report.weight_g != null ? `${fmtNum(report.weight_g)} g` : 'each design’s own mass';
  return `${report.points_done} of ${report.points_total} points done; ${report.climbing_points} climb `
    + `with ${weightText} and a ${fmtNum(report.margin_pct)} % margin.`;
}

/** The thresholds and the points coloured (and labelled) by verdict. */
function feasibilityReport(sweep, report) {
  const params = Object.keys(sweep.vary ?? {});
  return [
    h('h3', {}, 'Thresholds'),
    report.thresholds.length
      ? [h('p', { class: 'hint' }, 'Where the margin crosses zero between neighbouring points (interpolated), to 3 decimals.'),
        h('ul', { class: 'thresholds' }, report.thresholds.map(thresholdItem))]
      : message('muted', 'No threshold: the margin does not change sign between neighbouring points.'),
    h('h3', {}, 'Points by verdict'),
    report.points.length
      ? tableWrap(h('table', { class: 'data compact', id: 'feasibility-points' },
        h('thead', {}, h('tr', {},
          params.map((p) => h('th', { scope: 'col' }, p)),
          ['Thrust (gf)', 'Weight (g)', 'Margin (gf)', 'Margin (%)', 'Climb accel. (m/s²)'].map((t) => h('th', { scope: 'col', class: 'num' }, t)),
          h('th', { scope: 'col' }, 'Verdict'))),
        h('tbody', {}, report.points.map((p) => h('tr', { 'data-verdict': p.verdict },
          params.map((k) => h('td', { class: 'num' }, fmtValue(p.params[k]))),
          [p.thrust_gf, p.weight_g, p.margin_gf, p.margin_pct, p.climb_acceleration_m_s2].map((v) => h('td', { class: 'num' }, fmtNum(v))),
          h('td', {}, badge(p.verdict)))))))
      : message('muted', 'No point is done yet.'),
  ];
}

function thresholdItem(t) {
  return h('li', { class: 'threshold', 'data-value': String(t.value), 'data-parameter': t.parameter },
    h('strong', {}, `${t.parameter} = ${t.value.toFixed(3)}`), ` (${t.direction})`,
    Object.keys(t.at ?? {}).length ? h('span', { class: 'muted' }, ` at ${assignments(t.at)}`) : null);
}
