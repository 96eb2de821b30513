// The page's entry: routes location.pathname to a view (each view's module is loaded when first
// needed), turns clicks on in-page links into history.pushState navigation (real hrefs stay, so
// bookmarks and middle-click work), stops the previous view's timers and streams, and shows the
// solver version in the footer.

import { getJson } from '/assets/api.js';
import { h, message, replace } from '/assets/dom.js';

const ROUTES = [
  { pattern: /^\/$/, nav: 'list', module: '/assets/list.js', view: (m, el) => m.renderList(el) },
  { pattern: /^\/new$/, nav: 'new', module: '/assets/form.js', view: (m, el) => m.renderForm(el) },
  { pattern: /^\/sweeps\/(\d+)$/, nav: 'list', module: '/assets/sweep.js', view: (m, el, p) => m.renderSweep(el, Number(p[1])) },
  { pattern: /^\/points\/([0-9a-f]+)$/i, nav: null, module: '/assets/point.js', view: (m, el, p) => m.renderPoint(el, p[1]) },
];

const main = document.getElementById('main');
let stopView = () => {};
let firstView = true;
let latest = 0;

async function route() {
  stopView();
  stopView = () => {};
  const mine = ++latest;
  const path = location.pathname.replace(/\/+$/, '') || '/';
  const found = ROUTES.find((r) => r.pattern.test(path));
  markNav(found?.nav);
  let module = null;
  try {
    module = found && await import(found.module);
  } catch (e) {
    replace(main, message('error', `This view could not be loaded (${e.message}); reload the page.`));
    return;
  }
  if (mine !== latest) return;
  main.replaceChildren();
  stopView = (found ? found.view(module, main, path.match(found.pattern)) : notFound(main)) ?? (() => {});
  if (!firstView) main.focus({ preventScroll: true });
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
