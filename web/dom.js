// DOM building (the h() helper: data always goes in as text), in-page navigation, and the
// formatting of numbers, times, durations and statuses shared by every view.

/** Creates an element: attrs are attributes (on* keys become listeners, `value`, `checked` and
 * `disabled` are set as properties); children are nodes or strings (as text), arrays are
 * flattened, null/false skipped. There is deliberately no way to set a style attribute. */
export function h(tag, attrs, ...children) {
  const el = document.createElement(tag);
  const props = {};
  for (const [key, value] of Object.entries(attrs ?? {})) {
    if (value == null || value === false) continue;
    if (key.startsWith('on')) el.addEventListener(key.slice(2), value);
    else if (key === 'value' || key === 'checked' || key === 'disabled') props[key] = value;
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
export function fmtPercent(fraction) {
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
