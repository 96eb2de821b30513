// The page's entry: routes location.pathname to a view (each view's module is loaded when first
// needed), turns clicks on in-page links into history.pushState navigation (real hrefs stay, so
// bookmarks and middle-click work), gives each view an AbortSignal that is aborted when the user
// leaves it (its requests, timers and streams stop), moves focus to the new view's heading, and
// shows the solver version in the footer.

import { getJson } from '/assets/api.js';
import { h, message, replace } from '/assets/dom.js';

// A view is render(main, match, signal): it draws synchronously at least its h1, and may return
// a promise; a view that throws, at once or later, is replaced by an error.
const ROUTES = [
  { pattern: /^\/$/, nav: 'list', module: '/assets/list.js', view: (m, el, _, signal) => m.renderList(el, signal) },
  { pattern: /^\/new$/, nav: 'new', module: '/assets/form.js', view: (m, el, _, signal) => m.renderForm(el, signal) },
  { pattern: /^\/sweeps\/(\d+)$/, nav: 'list', module: '/assets/sweep.js', view: (m, el, p, signal) => m.renderSweep(el, Number(p[1]), signal) },
  { pattern: /^\/points\/([0-9a-f]{64})$/, nav: null, module: '/assets/point.js', view: (m, el, p, signal) => m.renderPoint(el, p[1], signal) },
];

const main = document.getElementById('main');
let current = new AbortController();
let firstView = true;

async function route() {
  current.abort();
  current = new AbortController();
  const { signal } = current;
  const path = location.pathname.replace(/\/+$/, '') || '/';
  const found = ROUTES.find((r) => r.pattern.test(path));
  markNav(found?.nav);
  let module = null;
  try {
    module = found && await import(found.module);
  } catch (e) {
    if (!signal.aborted) replace(main, message('error', `This view could not be loaded (${e.message}); reload the page.`));
    return;
  }
  if (signal.aborted) return;
  main.replaceChildren();
  try {
    const rendering = found ? found.view(module, main, path.match(found.pattern), signal) : notFound(main);
    focusHeading();
    await rendering;
  } catch (e) {
    if (signal.aborted) return;
    replace(main, h('h1', {}, 'Something went wrong'),
      message('error', `This view failed (${e.message}). Reload the page; if it happens again, please report it.`));
    focusHeading();
    // Also in the console, with its stack, for whoever reports it.
    console.error(e);
  }
}

/** Puts focus on the new view's heading, so that a screen reader starts reading there; not on
 * the first load, where the browser's own start is right. */
function focusHeading() {
  const heading = main.querySelector('h1');
  if (!firstView && heading) {
    heading.tabIndex = -1;
    heading.focus({ preventScroll: true });
  }
  firstView = false;
  window.scrollTo(0, 0);
}

function notFound(el) {
  document.title = 'Not found · flapsweep';
  replace(el, h('h1', {}, 'Page not found'),
    h('p', {}, 'There is nothing at this address. ', h('a', { href: '/' }, 'See all sweeps'), '.'));
}

function markNav(active) {
  for (const a of document.querySelectorAll('[data-nav]')) {
    if (a.dataset.nav === active) a.setAttribute('aria-current', 'page');
    else a.removeAttribute('aria-current');
  }
}

/** A click on a link to one of the page's own views navigates in place. */
function onClick(event) {
  if (event.defaultPrevented || event.button !== 0) return;
  if (event.metaKey || event.ctrlKey || event.shiftKey || event.altKey) return;
  const a = event.target.closest('a[href]');
  if (!a || a.target || a.hasAttribute('download')) return;
  const href = a.getAttribute('href');
  if (!href.startsWith('/') || href.startsWith('//') || /^\/(api|assets)\//.test(href)) return;
  event.preventDefault();
  if (href !== location.pathname + location.search) history.pushState(null, '', href);
  route();
}

async function showVersion() {
  try {
    const health = await getJson('/healthz');
    document.getElementById('solver-version').textContent = `· solver ${health.solver_version}`;
  } catch {
    // The footer stays without a version; every view reports its own errors.
  }
}

document.addEventListener('click', onClick);
window.addEventListener('popstate', route);
window.addEventListener('flapsweep:navigate', route);
route();
showVersion();
