// The sweep's analysis panels: the server-drawn plots (output against a parameter with an
// optional series and the weight line, the thrust-margin map, the control moments), each with
// the results table's status and filters, and the feasibility panel (weight and margin inputs,
// thresholds, points coloured by verdict), whose weight also draws the plots' weight line.

import { describe, getJson, reasonOf } from '/assets/api.js';
import { badge, fmtNum, fmtValue, h, message, replace, tableWrap } from '/assets/dom.js';
import { OUTPUTS, outputLabel } from '/assets/results.js';

const DEFAULT_WEIGHT_G = '23.2';

/** The plots and feasibility sections of a sweep; reload() redraws both. `selection()` gives
 * the results table's status and filter parameters. */
export function createAnalysis(sweep, selection) {
  const feasibility = createFeasibility(sweep, () => plots.reload());
  const plots = createPlots(sweep, selection, feasibility.weight);
  const reload = () => {
    plots.reload();
    feasibility.reload();
  };
  return { plots: plots.el, feasibility: feasibility.el, reload };
}

/** Varied parameters whose levels are numbers (a number list or a range). */
function numericParams(vary) {
  return Object.entries(vary ?? {})
    .filter(([, levels]) => (Array.isArray(levels) ? levels.every((v) => typeof v === 'number') : true))
    .map(([name]) => name);
}

function select(id, options, chosen) {
  return h('select', { id, value: chosen },
    options.map(([value, text]) => h('option', { value }, text)));
}

function field(id, label, control) {
  return h('div', { class: 'field' }, h('label', { for: id }, label), control);
}

/** An img that shows a server-drawn SVG, or the server's reason when it cannot be drawn. */
function plotImage(id) {
  const img = h('img', { id, class: 'plot', alt: '', hidden: true });
  const note = h('div', { 'aria-live': 'polite' });
  img.addEventListener('load', () => replace(note));
  img.addEventListener('error', async () => {
    const url = img.getAttribute('src');
    if (!url) return;
    img.hidden = true;
    const reason = await reasonOf(url);
    if (img.getAttribute('src') === url) replace(note, message('muted', reason));
  });
  const show = (url, alt) => {
    img.alt = alt;
    img.hidden = false;
    if (img.getAttribute('src') !== url) img.src = url;
  };
  const hide = (text) => {
    img.hidden = true;
    img.removeAttribute('src');
    replace(note, message('muted', text));
  };
  return { el: h('div', { class: 'plot-frame' }, img, note), show, hide };
}

function createPlots(sweep, selection, weight) {
  const numeric = numericParams(sweep.vary);
  const params = Object.keys(sweep.vary ?? {});
  const el = h('section', { class: 'panel', id: 'plots', 'aria-labelledby': 'plots-title' },
    h('h2', { id: 'plots-title' }, 'Plots'));
  if (!numeric.length) {
    el.append(message('muted', 'No numeric parameter is varied, so there is nothing to plot against.'));
    return { el, reload: () => {} };
  }
  const base = (path, q) => {
    const query = selection();
    for (const [k, v] of Object.entries(q)) if (v) query.set(k, v);
    return `/api/sweeps/${sweep.id}/${path}?${query}`;
  };
  const charts = [outputChart(numeric, params, base, weight), momentsChart(numeric, base)];
  if (numeric.length >= 2) charts.splice(1, 0, marginChart(numeric, params, selection, base, weight));
  el.append(h('div', { class: 'charts' }, charts.map((c) => c.el)));

  /** Draws only when the selection has a done point, so no request is answered 409. */
  let latest = 0;
  let why = 'Loading…';
  const reload = async () => {
    const mine = ++latest;
    const reason = await nothingToPlot(sweep, selection);
    if (mine !== latest) return;
    why = reason;
    for (const chart of charts) {
      if (why) chart.image.hide(why);
      else chart.draw();
    }
  };
  for (const chart of charts) {
    chart.onChange = () => {
      if (!why) chart.draw();
    };
  }
  reload();
  return { el, reload };
}

async function nothingToPlot(sweep, selection) {
  const query = selection();
  const status = query.get('status');
  if (status && status !== 'done') return 'The plots show done points; this selection has none.';
  query.set('status', 'done');
  query.set('limit', '1');
  try {
    const page = await getJson(`${sweep.links.results}?${query}`);
    return page.total ? null : 'No point of this selection is done yet; the plots appear as points finish.';
  } catch (e) {
    return describe(e);
  }
}

/** A chart section: heading, controls that redraw it, and its image. plot() gives the image's
 * {url, alt}, or {why} when the chosen controls cannot give a plot. */
function chart(title, id, controls, plot) {
  const image = plotImage(id);
  const self = {
    image,
    onChange: () => {},
    draw: () => {
      const { url, alt, why } = plot();
      if (why) image.hide(why);
      else image.show(url, alt);
    },
  };
  for (const control of controls) control.querySelector('select, input')?.addEventListener('change', () => self.onChange());
  self.el = h('div', { class: 'chart' }, h('h3', {}, title), h('div', { class: 'controls' }, controls), image.el);
  return self;
}

function outputChart(numeric, params, base, weight) {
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
      return { url: base('plot.svg', { x: x.value, y: y.value, series: series.value, weight_g: w }), alt };
    });
}

/** The margin map needs one point per (x, y): every other varied parameter fixed by an
 * equality filter of the results table. */
function marginChart(numeric, params, selection, base, weight) {
  const x = select('margin-x', numeric.map((p) => [p, p]), numeric[0]);
  const y = select('margin-y', numeric.map((p) => [p, p]), numeric[1]);
  return chart('Thrust margin map', 'margin-plot',
    [field('margin-x', 'x: parameter', x), field('margin-y', 'y: parameter', y)],
    () => {
      if (x.value === y.value) return { why: 'Pick two different parameters for the map.' };
      const fixed = selection().getAll('filter').filter((f) => f.split(':')[1] === 'eq').map((f) => f.split(':')[0]);
      const free = params.filter((p) => p !== x.value && p !== y.value && !fixed.includes(p));
      if (free.length) {
        return { why: `${free.join(', ')} also ${free.length > 1 ? 'vary' : 'varies'}: add an “=” filter for `
          + `${free.length > 1 ? 'each' : 'it'} in the results table to draw the map.` };
      }
      const w = weight();
      const alt = `Thrust margin (thrust minus ${w ? `${w} g` : 'each design’s weight'}) over ${x.value} and ${y.value}, with the zero-margin boundary`;
      return { url: base('margin.svg', { x: x.value, y: y.value, weight_g: w }), alt };
    });
}

function momentsChart(numeric, base) {
  const preferred = numeric.find((p) => p.startsWith('control_')) ?? numeric[0];
  const x = select('moments-x', numeric.map((p) => [p, p]), preferred);
  return chart('Control moments', 'moments-plot', [field('moments-x', 'x: parameter', x)],
    () => ({ url: base('moments.svg', { x: x.value }), alt: `Mean roll, pitch and yaw moments (N·mm) against ${x.value}` }));
}

/** The feasibility panel; weight() is the weight in grams given (or '' for each design's own). */
function createFeasibility(sweep, onWeightChange) {
  const weight = h('input', { id: 'weight-g', type: 'number', step: 'any', min: '0', inputmode: 'decimal',
    value: DEFAULT_WEIGHT_G, 'aria-describedby': 'weight-hint' });
  const margin = h('input', { id: 'margin-pct', type: 'number', step: 'any', inputmode: 'decimal', value: '0' });
  const weightError = h('p', { id: 'weight-error', class: 'field-error', hidden: true });
  const summary = h('p', { id: 'feasibility-summary', 'aria-live': 'polite' });
  const body = h('div', { id: 'feasibility-body' });
  let latest = 0;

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
    const mine = ++latest;
    const w = weight.value.trim();
    if (w && !(Number(w) > 0)) {
      setWeightError('The weight must be a number greater than 0.');
      return;
    }
    const q = new URLSearchParams({ margin_pct: margin.value.trim() || '0' });
    if (w) q.set('weight_g', w);
    try {
      const report = await getJson(`${sweep.links.feasibility}?${q}`);
      if (mine !== latest) return;
      setWeightError(null);
      summary.textContent = summaryText(report);
      replace(body, feasibilityReport(sweep, report));
    } catch (e) {
      if (mine !== latest) return;
      if (e.field === 'weight_g') setWeightError(describe(e));
      else replace(body, message('error', describe(e)));
    }
  };
  const form = h('form', { class: 'filters', 'aria-label': 'Feasibility settings' },
    h('div', { class: 'field' }, h('label', { for: 'weight-g' }, 'Vehicle weight (g)'), weight),
    h('div', { class: 'field' }, h('label', { for: 'margin-pct' }, 'Climb margin (%)'), margin),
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
      ? h('ul', { class: 'thresholds' }, report.thresholds.map(thresholdItem))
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
  const at = Object.entries(t.at ?? {});
  return h('li', { class: 'threshold', 'data-value': String(t.value), 'data-parameter': t.parameter },
    h('strong', {}, `${t.parameter} = ${fmtNum(t.value, 5)}`), ` (${t.direction})`,
    at.length ? h('span', { class: 'muted' }, ` at ${at.map(([k, v]) => `${k} = ${fmtValue(v)}`).join(', ')}`) : null);
}
