// Same-origin requests to the flapsweep API: the addresses of a sweep's and a point's
// endpoints, JSON reads and writes, the API's error shape ({"error": {status, field, message}})
// told apart from an unreachable server and from the page's own bugs, and the bearer token,
// asked once in a dialog when a write answers 401 and kept in sessionStorage, never in a URL.

import { h } from '/assets/dom.js';

const TOKEN_KEY = 'flapsweep.token';
const HASH = /^[0-9a-f]{64}$/;

/** Whether text is a point's hash (SHA-256, 64 lowercase hex digits). */
export const isPointHash = (text) => typeof text === 'string' && HASH.test(text);

/** The address of a sweep's endpoint (part: '' for the sweep, 'results', 'events',
 * 'feasibility', 'cancel', 'plot.svg', …) with an optional query. Built from the id the page
 * routed to, never from a server answer's links, so that no answer can point a request
 * elsewhere. */
export function sweepUrl(id, part = '', query = undefined) {
  if (!Number.isSafeInteger(id) || id < 0) throw new TypeError(`not a sweep id: ${id}`);
  return withQuery(`/api/sweeps/${id}${part ? `/${part}` : ''}`, query);
}

/** The address of a point's endpoint (part: '' or 'history.svg'), as sweepUrl. */
export function pointUrl(hash, part = '', query = undefined) {
  if (!isPointHash(hash)) throw new TypeError('not a point hash');
  return withQuery(`/api/points/${encodeURIComponent(hash)}${part ? `/${part}` : ''}`, query);
}

/** path?query; query is URLSearchParams or an object whose empty values are left out. */
function withQuery(path, query) {
  const q = query instanceof URLSearchParams ? query
    : new URLSearchParams(Object.entries(query ?? {}).filter(([, v]) => v != null && v !== ''));
  const text = q.toString();
  return text ? `${path}?${text}` : path;
}

/** An API answer that is not 2xx: status, the field it names (or null) and its message. */
export class ApiError extends Error {
  constructor(status, field, message) {
    super(message);
    this.status = status;
    this.field = field;
  }
}

/** GET a JSON document. */
export function getJson(path, { signal } = {}) {
  return request('GET', path, undefined, signal);
}

/** A write (POST/DELETE): JSON body when given, none otherwise. Asks for the token on a 401
 * and retries once with it. Resolves to the JSON answer, or null for an empty one. */
export async function write(method, path, body) {
  const sent = sessionStorage.getItem(TOKEN_KEY);
  try {
    return await request(method, path, body);
  } catch (e) {
    if (!(e instanceof ApiError) || e.status !== 401) throw e;
    // Another write may have been answered 401 too and asked already: share its dialog, or
    // the token it got.
    let token = sessionStorage.getItem(TOKEN_KEY);
    if (token === null || token === sent) {
      sessionStorage.removeItem(TOKEN_KEY);
      token = await askTokenOnce(sent !== null
        ? 'The server refused the API token; enter it again.'
        : 'This server needs its API token to submit, cancel or delete sweeps.');
      if (!token) throw new ApiError(401, e.field, 'Not done: this needs the API token.');
      sessionStorage.setItem(TOKEN_KEY, token);
    }
    return request(method, path, body).catch((again) => {
      if (again.status === 401) {
        sessionStorage.removeItem(TOKEN_KEY);
        throw new ApiError(401, again.field, 'The server refused this API token.');
      }
      throw again;
    });
  }
}

/** fetch itself failed (it rejects with a TypeError): nothing came back from the server. */
class NetworkError extends Error {}

/** The message of any error thrown by a request, for the user. Anything but an API answer or
 * an unreachable server is a bug of the page, and is said so rather than blamed on the server. */
export function describe(error) {
  if (error instanceof ApiError) return error.message;
  if (error instanceof NetworkError) return `The server could not be reached (${error.message}).`;
  return `Something went wrong in this page (${error?.message ?? error}); reload it.`;
}

async function request(method, path, body, signal) {
  const headers = { Accept: 'application/json' };
  const token = sessionStorage.getItem(TOKEN_KEY);
  if (token) headers.Authorization = `Bearer ${token}`;
  const init = { method, headers, signal, credentials: 'same-origin' };
  if (body !== undefined) {
    headers['Content-Type'] = 'application/json';
    init.body = JSON.stringify(body);
  }
  let response;
  let text;
  try {
    response = await fetch(path, init);
    text = await response.text();
  } catch (e) {
    throw e instanceof TypeError ? new NetworkError(e.message) : e;
  }
  if (!response.ok) throw errorOf(response, text);
  try {
    return text ? JSON.parse(text) : null;
  } catch {
    throw new ApiError(response.status, null, `The server's answer could not be read (${response.status}, not JSON).`);
  }
}

function errorOf(response, text) {
  try {
    const { error } = JSON.parse(text);
    return new ApiError(response.status, error.field ?? null, error.message);
  } catch {
    return new ApiError(response.status, null, `${response.status} ${response.statusText}`);
  }
}

/** Fetches a failed image's URL again to learn why (e.g. 409 "no point is finished yet"). */
export async function reasonOf(url, { signal } = {}) {
  try {
    await request('GET', url, undefined, signal);
    return 'The image could not be shown.';
  } catch (e) {
    return describe(e);
  }
}

let asking = null;

/** The token dialog, opened once for any number of writes answered 401 at the same time. */
function askTokenOnce(reason) {
  asking ??= askToken(reason).finally(() => {
    asking = null;
  });
  return asking;
}

/** A modal dialog asking for the API token; resolves to it, or null when dismissed. */
function askToken(reason) {
  const input = h('input', { id: 'token-input', type: 'password', autocomplete: 'off', required: true });
  const dialog = h('dialog', { class: 'token-dialog', 'aria-labelledby': 'token-title', 'aria-describedby': 'token-reason' },
    h('form', { class: 'stack' },
      h('h2', { id: 'token-title' }, 'API token needed'),
      h('p', { id: 'token-reason' }, reason),
      h('p', { class: 'muted' }, 'It is kept for this browser tab only.'),
      h('label', { for: 'token-input' }, 'API token'),
      input,
      h('div', { class: 'actions' },
        h('button', { type: 'submit', class: 'primary' }, 'Use token'),
        h('button', { type: 'button', onclick: () => dialog.close('') }, 'Cancel'))));
  return new Promise((resolve) => {
    dialog.querySelector('form').addEventListener('submit', (event) => {
      event.preventDefault();
      dialog.close(input.value.trim());
    });
    dialog.addEventListener('close', () => {
      dialog.remove();
      resolve(dialog.returnValue || null);
    });
    document.body.append(dialog);
    dialog.showModal();
    input.focus();
  });
}
