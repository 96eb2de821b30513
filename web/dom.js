// DOM building (the h() helper: data always goes in as text), in-page navigation, the pieces
// several views draw the same way (fields, tags, progress, pairs tables, live messages), the
// status and design-of-experiments vocabulary, and the formatting of numbers, times and durations.

/** A sweep's statuses, and a point's (also the order of the per-status counts). */
export const SWEEP_STATUSES = ['queued', 'running', 'completed', 'cancelled'];
export const POINT_STATUSES = ['done', 'failed', 'running', 'queued', 'cancelled'];

/** The designs of experiments the API knows, with their names in words. */
export const DOE_LABELS = {
  full_factorial: 'Full factorial',
  one_at_a_time: 'One at a time',
  latin_hypercube: 'Latin hypercube',
};

/** Whether a sweep in this status has nothing left to run (no more progress will come). */
export const isFinal = (status) => status === 'completed' || status === 'cancelled';

/** Creates an element: attrs are attributes (on* keys become listeners, `value`, `checked` and
 * `disabled` are set as properties); children are nodes or strings (as text), arrays are
 * flattened, null/false skipped. A style attribute or a listener given as a string would be
 * inline code or style, which the page's CSP forbids and which could carry data as code: both
 * throw. */
export function h(tag, attrs, ...children) {
  const el = document.createElement(tag);
  const props = {};
  for (const [key, value] of Object.entries(attrs ?? {})) {
    if (key.toLowerCase() === 'style') throw new TypeError(`h(${tag}): no style attribute; use a class`);
    if (value == null || value === false) continue;
    if (key.toLowerCase().startsWith('on')) {
      if (typeof value !== 'function') throw new TypeError(`h(${tag}): ${key} must be a function`);
      el.addEventListener(key.slice(2), value);
    } else if (key === 'value' || key === 'checked' || key === 'disabled') props[key] = value;
    else el.setAttribute(key, value === true ? '' : String(value));
  }
  append(el, children);
  Object.assign(el, props);
  return el;
}

/** Appends children (nodes, strings, arrays; null/false skipped) to el. */
export function append(el, children) {
  for (const child of [children].flat(Infinity)) {
    if (child == null || child === false) continue;
    el.append(child instanceof Node ? child : document.createTextNode(String(child)));
  }
  return el;
}

/** Replaces el's children. */
export function replace(el, ...children) {
  el.replaceChildren();
  return append(el, children);
}

/** Goes to an in-page path (pushState; app.js renders the view). */
export function navigate(path) {
  history.pushState(null, '', path);
  window.dispatchEvent(new Event('flapsweep:navigate'));
}

/** The race guard of a part that reloads: each begin() starts a load and returns current(),
 * true while that load is the newest and the view (signal) is still open, so that a slow
 * answer never overwrites a newer one, nor a view the user has left. */
export function newestOnly(signal) {
  let count = 0;
  return function begin() {
    const mine = ++count;
    return () => mine === count && !signal.aborted;
  };
}

/** A label above its control, with an optional hint (id `${id}-hint`, for aria-describedby). */
export function field(id, label, control, hint) {
  return h('div', { class: 'field' }, h('label', { for: id }, label), control,
    hint && h('p', { class: 'hint', id: `${id}-hint` }, hint));
}

/** A sweep's tags as small labels. */
export function tagList(tags) {
  return (tags ?? []).map((t) => h('span', { class: 'tag' }, t));
}

/** A progress bar with its percentage beside it; set(fraction) updates both. */
export function progressMeter(barAttrs, textAttrs) {
  const bar = h('progress', { max: '1', ...barAttrs });
  const text = h('span', textAttrs);
  const set = (fraction) => {
    bar.value = fraction ?? 0;
    text.textContent = fmtPercent(fraction);
  };
  return { bar, text, set };
}

/** [name, text] pairs as a definition list laid out in two columns. */
export function pairList(pairs, attrs = {}) {
  return h('dl', { ...attrs, class: `pairs ${attrs.class ?? ''}`.trim() },
    pairs.map(([k, v]) => h('div', {}, h('dt', {}, k), h('dd', {}, v))));
}

/** [name, text] rows as a compact two-column table, the names as row headers. */
export function pairsTable(headings, rows, attrs = {}) {
  return tableWrap(h('table', { ...attrs, class: 'data compact' },
    h('thead', {}, h('tr', {}, headings.map((t) => h('th', { scope: 'col' }, t)))),
    h('tbody', {}, rows.map(([k, v]) => h('tr', {}, h('th', { scope: 'row', class: 'mono' }, k), h('td', {}, v))))));
}

/** Parameter values as "name = value, name = value". */
export function assignments(values) {
  return Object.entries(values ?? {}).map(([k, v]) => `${k} = ${fmtValue(v)}`).join(', ');
}

/** Sets an element's text only when it changes: a live region rewritten with the same words
 * would be announced again on every refresh. */
export function setText(el, text) {
  if (el.textContent !== text) el.textContent = text;
}

/** Puts a message (kind as for message(); no text: nothing) into a live region, only when it
 * changes, for the same reason as setText. */
export function announce(region, kind, text) {
  const said = text ? `${kind}\n${text}` : '';
  if (spoken.get(region) === said) return;
  spoken.set(region, said);
  replace(region, text ? message(kind, text) : null);
}
const spoken = new WeakMap();

/** A number with about four significant digits; integers as they are; null as a dash. */
export function fmtNum(value, digits = 4) {
  if (value == null) return '—';
  if (typeof value === 'boolean') return value ? 'yes' : 'no';
  if (typeof value !== 'number') return String(value);
  if (Number.isInteger(value) || !Number.isFinite(value)) return String(value);
  const abs = Math.abs(value);
  if (abs >= 10 ** digits) return String(Math.round(value));
  if (abs < 1e-3) return value.toExponential(digits - 2).replace(/\.?0+e/, 'e');
  return String(Number(value.toPrecision(digits)));
}

/** Any parameter or design value as text (booleans as typed: true, false). */
export function fmtValue(value) {
  if (typeof value === 'boolean') return String(value);
  if (value != null && typeof value === 'object') return JSON.stringify(value);
  return fmtNum(value);
}

/** Unix seconds as a local, readable date and time. */
export function fmtTime(unixSeconds) {
  return new Date(unixSeconds * 1000).toLocaleString(undefined, {
    dateStyle: 'medium',
    timeStyle: 'short',
  });
}

/** Seconds as "1 h 5 min", "1 min 20 s" or "45 s"; null as a dash. */
export function fmtDuration(seconds) {
  if (seconds == null) return '—';
  const s = Math.round(seconds);
  if (s < 60) return `${s} s`;
  if (s < 3600) return `${Math.floor(s / 60)} min ${s % 60} s`;
  return `${Math.floor(s / 3600)} h ${Math.floor((s % 3600) / 60)} min`;
}

/** A progress fraction as a whole percentage (rounded down, so 100 % means finished). */
function fmtPercent(fraction) {
  return `${Math.floor((fraction ?? 0) * 100 + 1e-9)} %`;
}

/** A status badge (sweep or point status, or a feasibility verdict). */
export function badge(status) {
  return h('span', { class: `badge badge-${status}`, 'data-status': status }, status);
}

/** A message paragraph; kind is 'muted', 'error' or 'note'. */
export function message(kind, text) {
  return h('p', { class: `message message-${kind}`, role: kind === 'error' ? 'alert' : null }, text);
}

/** Wraps a table so that it scrolls horizontally on narrow screens. */
export function tableWrap(table) {
  return h('div', { class: 'table-wrap' }, table);
}
