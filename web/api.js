// Same-origin requests to the flapsweep API: JSON reads and writes, the API's error shape
// ({"error": {status, field, message}}), and the bearer token, asked once in a dialog when a
// write answers 401 and kept in sessionStorage, never in a URL.

import { h } from '/assets/dom.js';

const TOKEN_KEY = 'flapsweep.token';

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
  try {
    return await request(method, path, body);
  } catch (e) {
    if (!(e instanceof ApiError) || e.status !== 401) throw e;
    const refused = sessionStorage.getItem(TOKEN_KEY) !== null;
    sessionStorage.removeItem(TOKEN_KEY);
    const token = await askToken(refused
      ? 'The server refused the API token; enter it again.'
      : 'This server needs its API token to submit, cancel or delete sweeps.');
    if (!token) throw new ApiError(401, e.field, 'Not done: this needs the API token.');
    sessionStorage.setItem(TOKEN_KEY, token);
    return request(method, path, body).catch((again) => {
      if (again.status === 401) {
        sessionStorage.removeItem(TOKEN_KEY);
        throw new ApiError(401, again.field, 'The server refused this API token.');
      }
      throw again;
    });
  }
}

/** The message of any error thrown by a request, for the user. */
export function describe(error) {
  if (error instanceof ApiError) return error.message;
  return `The server could not be reached (${error.message}).`;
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
  const response = await fetch(path, init);
  const text = await response.text();
  if (!response.ok) throw errorOf(response, text);
  return text ? JSON.parse(text) : null;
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
export async function reasonOf(url) {
  try {
    await request('GET', url);
    return 'The image could not be shown.';
  } catch (e) {
    return describe(e);
  }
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
