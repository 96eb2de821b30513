// The point detail (/points/{hash}): its summary outputs, the last cycle's history plots (one
// server-drawn SVG per channel) and the full design, with a link back to the sweep it was
// opened from (?sweep=ID).

import { describe, getJson, pointUrl } from '/assets/api.js';
import { append, fmtNum, fmtValue, h, message, pairList, pairsTable, replace } from '/assets/dom.js';
import { OUTPUTS, outputLabel } from '/assets/results.js';

const CHANNELS = {
  thrust_gf: 'Thrust (gf) over the last cycle',
  moments: 'Roll, pitch and yaw moments (N·mm) over the last cycle',
  tip_displacement_mm: 'Tip displacement (mm) over the last cycle',
  pitch_75_deg: 'Pitch angle at 75 % span (°) over the last cycle',
  tip_angular_velocity_rad_s: 'Tip angular velocity (rad/s) over the last cycle',
};

/** Renders the point (hash: 64 hex digits, as app.js routes it) into main. */
export async function renderPoint(main, hash, signal) {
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
  let point;
  try {
    point = await getJson(pointUrl(hash), { signal });
  } catch (e) {
    if (!signal.aborted) replace(body, message('error', describe(e)));
    return;
  }
  if (!signal.aborted) replace(body, summary(point), histories(hash, point), design(point));
}

function summary({ result }) {
  const section = h('section', { class: 'panel', 'aria-labelledby': 'summary-title' },
    h('h2', { id: 'summary-title' }, 'Outputs'));
  if (!result) return append(section, message('muted', 'This point has no result yet.'));
  const rows = Object.keys(OUTPUTS).filter((k) => k in result).map((k) => [outputLabel(k), fmtNum(result[k])]);
  rows.push(['Periodic', fmtValue(result.periodic)], ['Solver version', result.solver_version]);
  const warnings = [result.warnings].flat().filter(Boolean);
  return append(section, [
    pairList(rows, { class: 'outputs', id: 'point-outputs' }),
    warnings.length > 0 && [h('h3', {}, 'Warnings'), h('ul', { class: 'warnings' }, warnings.map((w) => h('li', {}, fmtValue(w))))],
  ]);
}

/** The history plots, addressed by the hash the page was opened with (not the answer's). */
function histories(hash, point) {
  const section = h('section', { class: 'panel', id: 'histories', 'aria-labelledby': 'histories-title' },
    h('h2', { id: 'histories-title' }, 'Last cycle'));
  if (!point.history) return append(section, message('muted', 'No history is stored for this point.'));
  return append(section, h('div', { class: 'plot-grid' },
    Object.entries(CHANNELS).map(([channel, alt]) => {
      const img = h('img', { class: 'plot', alt, src: pointUrl(hash, 'history.svg', { channel }) });
      const figure = h('figure', {}, img);
      img.addEventListener('error', () => replace(figure, message('muted', `${alt}: not available.`)));
      return figure;
    })));
}

/** The design's fields in two tables side by side (one below the other on narrow screens). */
function design({ design: fields }) {
  const entries = Object.entries(fields);
  const half = Math.ceil(entries.length / 2);
  const table = (rows, id) => pairsTable(['Field', 'Value'], rows.map(([k, v]) => [k, fmtValue(v)]), { id });
  return h('section', { class: 'panel', 'aria-labelledby': 'design-title' },
    h('h2', { id: 'design-title' }, 'Design'),
    h('div', { class: 'design-columns' }, table(entries.slice(0, half), 'design'), table(entries.slice(half), 'design-more')));
}
