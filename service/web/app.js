// redres review page, entry module: routing (#/jobs/{id}, #/compare/{a}/{b}, #/studies/{id}) and
// the wiring of the token form and sidebar. Served as ES modules as they are (no bundler, no build
// step, offline; every plot is SVG drawn here): js/api.js calls the service, js/planview.js,
// js/compare.js and js/study.js are the views, js/plot.js, js/specs.js and js/manipulator.js draw,
// js/format.js writes numbers, js/state.js holds the page's state. Data shapes: model/src/plan.rs
// and clients/api.
import { stopAnim } from './js/anim.js';
import { showCompare } from './js/compare.js';
import { $, h } from './js/dom.js';
import { detectRole, loadJobs, renderJobs } from './js/jobs.js';
import { showJob } from './js/planview.js';
import { TOKEN_KEY, state } from './js/state.js';
import { loadStudies, showStudy } from './js/study.js';

function parseRoute() {
  const hsh = location.hash.replace(/^#\/?/, '');
  const parts = hsh.split('/').filter(Boolean).map(decodeURIComponent);
  if (parts[0] === 'jobs' && parts[1]) return { kind: 'job', id: parts[1] };
  if (parts[0] === 'compare' && parts[1] && parts[2]) return { kind: 'compare', a: parts[1], b: parts[2] };
  if (parts[0] === 'studies' && parts[1]) return { kind: 'study', id: parts[1] };
  return { kind: 'home' };
}

async function onRoute() {
  state.route = parseRoute();
  stopAnim();
  clearTimeout(state.pollTimer);
  renderJobs();
  const content = $('#content');
  if (state.route.kind !== 'home' && !state.token) {
    content.replaceChildren(h('div', { class: 'placeholder', id: 'need-token' }, h('p', {}, 'Enter a token above to load this view.')));
    return;
  }
  if (state.route.kind === 'job') await showJob(state.route.id);
  else if (state.route.kind === 'compare') await showCompare(state.route.a, state.route.b);
  else if (state.route.kind === 'study') await showStudy(state.route.id);
  else {
    content.replaceChildren(h('div', { id: 'placeholder', class: 'placeholder' },
      h('p', {}, state.token
        ? 'Pick a job on the left to review its plan, or tick two jobs to compare them.'
        : 'Enter a token, then pick a job on the left to review its plan, or tick two jobs to compare them.')));
  }
}

// A first `redres serve` with no token configured prints `/ui/#token=…` (the fragment never
// reaches the server): take the token from it, store it as a pasted one, and remove it from the
// address bar and the history entry, so it is not left on screen or in the browser's history.
function takeTokenFromFragment() {
  const m = /^#token=([^&]+)/.exec(location.hash);
  if (!m) return;
  let t = '';
  try { t = decodeURIComponent(m[1]).trim(); } catch { t = ''; }
  if (t) { state.token = t; localStorage.setItem(TOKEN_KEY, t); }
  history.replaceState(null, '', location.pathname + location.search);
}

function init() {
  takeTokenFromFragment();
  const input = $('#token-input');
  input.value = state.token;
  $('#token-form').addEventListener('submit', async (ev) => {
    ev.preventDefault();
    state.token = input.value.trim();
    if (state.token) localStorage.setItem(TOKEN_KEY, state.token); else localStorage.removeItem(TOKEN_KEY);
    state.robotDefault = null;
    await detectRole();
    state.cursor = null; state.cursorStack = [];
    await loadJobs();
    await loadStudies();
    await onRoute();
  });
  $('#token-clear').addEventListener('click', async () => {
    state.token = ''; input.value = ''; localStorage.removeItem(TOKEN_KEY);
    await detectRole(); state.jobs = []; renderJobs(); await onRoute();
  });
  $('#status-filter').addEventListener('change', () => { state.cursor = null; state.cursorStack = []; loadJobs(); });
  $('#refresh-jobs').addEventListener('click', () => loadJobs());
  $('#refresh-studies').addEventListener('click', () => loadStudies());
  $('#jobs-older').addEventListener('click', () => { if (!state.nextCursor) return; state.cursorStack.push(state.cursor); state.cursor = state.nextCursor; loadJobs(); });
  $('#jobs-newer').addEventListener('click', () => { if (!state.cursorStack.length) return; state.cursor = state.cursorStack.pop(); loadJobs(); });
  $('#compare-button').addEventListener('click', () => {
    const [a, b] = [...state.selected];
    if (a && b) location.hash = `#/compare/${encodeURIComponent(a)}/${encodeURIComponent(b)}`;
  });
  window.addEventListener('hashchange', onRoute);
  (async () => {
    await detectRole();
    await loadJobs();
    await loadStudies();
    await onRoute();
    document.body.setAttribute('data-ready', 'true');
  })();
}

// exposed for tests and the console
window.redres = { state, reload: () => { loadJobs(); onRoute(); } };
if (document.readyState === 'loading') document.addEventListener('DOMContentLoaded', init); else init();
