// The point detail (/points/{hash}): its summary outputs, the last cycle's history plots (one
// server-drawn SVG per channel) and the full design, with a link back to the sweep it was
// opened from (?sweep=ID).

import { describe, getJson } from '/assets/api.js';
import { append, fmtNum, fmtValue, h, message, replace, tableWrap } from '/assets/dom.js';
import { OUTPUTS, outputLabel } from '/assets/results.js';

const CHANNELS = {
  thrust_gf: 'Thrust (gf) over the last cycle',
  moments: 'Roll, pitch and yaw moments (N·mm) over the last cycle',
  tip_displacement_mm: 'Tip displacement (mm) over the last cycle',
  pitch_75_deg: 'Pitch angle at 75 % span (°) over the last cycle',
  tip_angular_velocity_rad_s: 'Tip angular velocity (rad/s) over the last cycle',
};

/** Renders the point into main. */
export function renderPoint(main, hash) {
  document.title = `Point ${hash.slice(0, 10)} · flapsweep`;
  const sweepId = new URLSearchParams(location.search).get('sweep');
  const back = /^\d+$/.test(sweepId ?? '')
    ? h('a', { href: `/sweeps/${sweepId}` }, `Sweep ${sweepId}`)
    : h('a', { href: '/' }, 'All sweeps');
  const head = h('header', { class: 'page-head detail-head' },
    h('nav', { class: 'crumbs', 'aria-label': 'Breadcrumb' }, back, ' / point'),
    h('h1', {}, 'Design point'),
    h('p', { class: 'mono hash' }, hash));
  const body = h('div', {}, message('muted', 'Loading the point…'));
  main.append(head, body);
  let stopped = false;
  getJson(`/api/points/${hash}`).then(
    (point) => stopped || replace(body, summary(point), histories(point), design(point)),
    (e) => stopped || replace(body, message('error', describe(e))));
  return () => {
    stopped = true;
  };
}

function summary({ result }) {
  const section = h('section', { class: 'panel', 'aria-labelledby': 'summary-title' },
    h('h2', { id: 'summary-title' }, 'Outputs'));
  if (!result) return append(section, message('muted', 'This point has no result yet.'));
  const rows = Object.keys(OUTPUTS).filter((k) => k in result).map((k) => [outputLabel(k), fmtNum(result[k])]);
  rows.push(['Periodic', fmtValue(result.periodic)], ['Solver version', result.solver_version]);
  const warnings = [result.warnings].flat().filter(Boolean);
  return append(section, [
    h('dl', { class: 'pairs outputs', id: 'point-outputs' }, rows.map(([k, v]) => h('div', {}, h('dt', {}, k), h('dd', {}, v)))),
    warnings.length > 0 && [h('h3', {}, 'Warnings'), h('ul', { class: 'warnings' }, warnings.map((w) => h('li', {}, fmtValue(w))))],
  ]);
}

function histories(point) {
  const section = h('section', { class: 'panel', id: 'histories', 'aria-labelledby': 'histories-title' },
    h('h2', { id: 'histories-title' }, 'Last cycle'));
  if (!point.history) return append(section, message('muted', 'No history is stored for this point.'));
  return append(section, h('div', { class: 'plot-grid' },
    Object.entries(CHANNELS).map(([channel, alt]) => {
      const img = h('img', { class: 'plot', alt, src: `/api/points/${point.hash}/history.svg?channel=${channel}` });
      const figure = h('figure', {}, img);
      img.addEventListener('error', () => replace(figure, message('muted', `${alt}: not available.`)));
      return figure;
    })));
}

/** The design's fields in two tables side by side (one below the other on narrow screens). */
function design({ design: fields }) {
  const entries = Object.entries(fields);
  const half = Math.ceil(entries.length / 2);
  const table = (rows, id) => tableWrap(h('table', { class: 'data compact', id },
    h('thead', {}, h('tr', {}, h('th', { scope: 'col' }, 'Field'), h('th', { scope: 'col' }, 'Value'))),
    h('tbody', {}, rows.map(([k, v]) => h('tr', {}, h('th', { scope: 'row', class: 'mono' }, k), h('td', {}, fmtValue(v)))))));
  return h('section', { class: 'panel', 'aria-labelledby': 'design-title' },
    h('h2', { id: 'design-title' }, 'Design'),
    h('div', { class: 'design-columns' }, table(entries.slice(0, half), 'design'), table(entries.slice(half), 'design-more')));
}
