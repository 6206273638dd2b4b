// The plan view of one job: feasibility and approval, cost and solver tables, the drawing and
// every plot of the plan.
import { animationControls, stopAnim } from './anim.js';
import { api, loadBundle } from './api.js';
import { $, h, isNum } from './dom.js';
import { MOTOR_COLORS, MOTOR_NAMES, fmt, fmtShortTime, fmtTime, shortId } from './format.js';
import { jobStrategy, loadJobs } from './jobs.js';
import { plotBox } from './export.js';
import { manipulatorView } from './manipulator.js';
import { lineChart } from './plot.js';
import { actuator, planSpecs } from './specs.js';
import { TERMINAL, hasRole, state } from './state.js';
import { section, showError } from './ui.js';

export function feasibilityBadge(plan) {
  return h('span', { id: 'feasibility-badge', 'data-testid': 'feasibility-badge', class: `badge ${plan.feasible ? 'ok' : 'bad'}`, 'data-feasible': String(!!plan.feasible) },
    plan.feasible ? '✔ feasible' : `✘ infeasible (${(plan.violations || []).length} violation${(plan.violations || []).length === 1 ? '' : 's'})`);
}

export function violationsTable(plan, { compact = false } = {}) {
  const v = plan.violations || [];
  if (!v.length) return h('p', { class: 'muted', id: 'violations-none' }, 'No violations: every sample reachable and non-singular, every limit respected.');
  const byKind = {};
  for (const x of v) byKind[x.kind] = (byKind[x.kind] || 0) + 1;
  const joint = (x) => (x.input != null && x.input <= 3 ? 'rad' : 'm');
  const unit = (x) => ({ unreachable: 'm', zeta_limit: 'm', current_peak: 'A', current_continuous: 'A', rate_limit: `${joint(x)}/s`, acceleration_limit: `${joint(x)}/s²` }[x.kind] || '');
  const rows = v.slice(0, 60).map((x) => h('tr', { 'data-kind': x.kind, title: x.message || '' },
    h('td', {}, h('span', { class: 'kind' }, x.kind)),
    compact ? null : h('td', { class: 'num' }, x.sample ?? '—'),
    h('td', { class: 'num' }, x.t != null ? fmt(x.t, 3) : '—'),
    h('td', {}, x.input != null ? `${MOTOR_NAMES[x.input - 1] || 'input ' + x.input}${compact ? '' : ' motor'}` : x.chain != null ? `chain ${x.chain}` : '—'),
    h('td', { class: 'num' }, `${fmt(x.value, 4)} ${unit(x)}`),
    h('td', { class: 'num' }, `${fmt(x.limit, 4)} ${unit(x)}`),
    // the margin: by how much the limit is broken, in its units (absent for a sign change)
    h('td', { class: 'num', 'data-testid': 'violation-excess' }, x.excess != null ? `+${fmt(x.excess, 4)} ${unit(x)}` : '—'),
    compact ? null : h('td', {}, x.message || '')));
  return h('div', {},
    h('p', { class: 'summary-line' }, Object.entries(byKind).map(([k, n]) => `${n} × ${k}`).join(' · ')),
    h('table', { id: compact ? null : 'violations-table', 'data-testid': compact ? 'violations-table-compact' : 'violations-table', class: `data${compact ? ' compact' : ''}` },
      h('thead', {}, h('tr', {}, ['kind', compact ? null : 'sample', 't (s)', 'where', 'value', 'limit', 'over by', compact ? null : 'message'].filter(Boolean).map((x) => h('th', {}, x)))),
      h('tbody', {}, rows)),
    v.length > 60 ? h('p', { class: 'muted' }, `… and ${v.length - 60} more`) : null);
}

export function solverReport(plan) {
  const sv = plan.solver || {};
  const stages = [['overall', sv], ['stage 1 (local)', sv.stage1], ['stage 2 (DDP)', sv.stage2]].filter(([, st]) => st);
  const stage = ([name, st]) => h('tr', {}, h('th', { class: 'nowrap' }, name), h('td', {}, st.status), h('td', { class: 'num' }, st.iterations ?? '—'), h('td', { class: 'num' }, st.evaluations ?? '—'), h('td', { class: 'num' }, st.substeps ?? '—'), h('td', { class: 'num' }, fmt(st.wall_time_s, 3)));
  // the solvers' free-text notes under the table, where a long one can wrap
  const notes = stages.filter(([, st]) => st.message).map(([name, st]) => h('li', {}, h('strong', {}, `${name}: `), st.message));
  // auto: every strategy it weighed, and which won
  const cands = Array.isArray(sv.candidates) && sv.candidates.length
    ? h('table', { class: 'data compact', id: 'auto-candidates', 'data-testid': 'auto-candidates' },
      h('caption', {}, `auto chose ${plan.strategy}`),
      h('thead', {}, h('tr', {}, ['strategy', 'feasible', 'cost', 'violation', 'status'].map((x) => h('th', {}, x)))),
      h('tbody', {}, sv.candidates.map((c) => h('tr', { 'data-strategy': c.strategy, 'data-chosen': String(!!c.chosen), class: c.chosen ? 'chosen' : '' },
        h('td', {}, `${c.chosen ? '▶ ' : ''}${c.strategy}`),
        h('td', {}, c.feasible ? '✔' : '✘'),
        h('td', { class: 'num' }, c.cost == null ? '—' : fmt(c.cost, 6)),
        h('td', { class: 'num' }, fmt(c.violation, 4)),
        h('td', {}, c.status)))))
    : null;
  return h('div', { class: 'table-wrap' },
    cands,
    h('table', { class: 'data', id: 'solver-report', 'data-testid': 'solver-report' },
      h('thead', {}, h('tr', {}, ['', 'status', 'iterations', 'evaluations', 'sub-steps', 'wall time (s)'].map((x) => h('th', {}, x)))),
      h('tbody', {}, stages.map(stage)),
      sv.x ? h('caption', {}, `optimum ζᴵ, ζᶠ (mm): ${sv.x.map((v) => fmt(v * 1000, 1)).join(', ')}`) : null),
    notes.length ? h('ul', { class: 'solver-notes small' }, notes) : null);
}

export function metricSummary(plan) {
  const sm = plan.summary || {};
  const cells = [['cost φ', plan.cost], ['φ1 mean', sm.phi1], ['φ2 mean', sm.phi2], ['φ3 mean', sm.phi3], ['φ4 mean', sm.phi4], ['φ5 mean', sm.phi5], ['φ6 (N·m)', sm.phi6 ?? plan.phi6], ['max κ(A′)', sm.max_cond_a]];
  // cost −∞ (normalizePlan): a sample is singular or unreachable, and the model leaves the
  // task means undefined (null, shown —)
  const singular = plan.cost === -Infinity;
  const why = singular ? 'undefined: a sample is singular or unreachable' : 'not available';
  const grid = h('div', { class: 'kv-grid', id: 'phi-summary', 'data-testid': 'phi-summary' },
    cells.map(([k, v]) => h('div', { class: 'kv' + (k === 'cost φ' ? ' cost' : ''), title: v == null ? why : '' }, h('span', { class: 'k' }, k), h('span', { class: 'v', 'data-key': k }, fmt(v, 3)))));
  if (!singular) return grid;
  return h('div', {}, grid, h('p', { class: 'muted small', id: 'cost-note' }, 'Cost −∞: the plan reaches a singular or unreachable sample; the means over the task are undefined (—).'));
}

export function currentTable(plan, robot) {
  const sm = plan.summary || {};
  const n = (sm.max_current || []).length;
  if (!n) return null;
  const rows = [];
  for (let j = 0; j < n; j++) {
    const a = actuator(robot, j) || {};
    const mx = sm.max_current[j], rms = sm.rms_current ? sm.rms_current[j] : null;
    rows.push(h('tr', {},
      h('th', {}, h('span', { class: 'swatch', style: `background:${MOTOR_COLORS[j]}` }), `${MOTOR_NAMES[j]} motor`),
      h('td', { class: `num ${isNum(mx) && mx > a.current_peak ? 'over' : ''}` }, fmt(mx, 2)),
      h('td', { class: 'num' }, fmt(a.current_peak, 1)),
      h('td', { class: `num ${isNum(rms) && rms > a.current_continuous ? 'over' : ''}` }, fmt(rms, 2)),
      h('td', { class: 'num' }, fmt(a.current_continuous, 1))));
  }
  return h('table', { class: 'data compact', id: 'current-summary', 'data-testid': 'current-summary' },
    h('thead', {}, h('tr', {}, ['', 'max |i| (A)', 'peak limit', 'RMS i (A)', 'cont. limit'].map((x) => h('th', { title: x === 'cont. limit' ? 'continuous current limit (A), against the RMS' : x === 'peak limit' ? 'peak current limit (A), against max |i|' : '' }, x)))),
    h('tbody', {}, rows));
}

export function approvalPanel(bundle, rerender) {
  const { job, plan } = bundle;
  const wrap = h('div', { class: 'approval', id: 'approval-panel', 'data-testid': 'approval-panel' });
  const ap = job.approval;
  const canApprove = hasRole('approver'); // true, false, or null when the service does not say
  // what the service accepts (POST /v1/jobs/{id}/approval): a succeeded, feasible plan that is
  // not approved, or whose approval was spent on a run that has its final record (issue 23: a
  // new run needs a new approval)
  const ex = job.execution;
  const spent = !!ap && !!ex && !!ex.recorded;
  const approvable = job.status === 'succeeded' && !!plan && !!plan.feasible && (!ap || spent);
  if (canApprove !== false && !bundle.denied) {
    let reason = null;
    if (job.status !== 'succeeded') reason = 'only a succeeded plan can be approved';
    else if (!plan || !plan.feasible) reason = 'plan is infeasible: it cannot be approved';
    else if (ap && ex && !ex.recorded) reason = `approved and running (execution ${ex.execution_id}); a new approval is possible once it has a record`;
    else if (ap && !spent) reason = 'already approved and not yet run (an approval allows one run)';
    const label = spent ? 'Approve another run…' : 'Approve for a rig…';
    const btn = h('button', { type: 'button', id: 'approve-button', 'data-testid': 'approve-button', class: 'primary approve', disabled: !!reason, title: reason || (spent ? 'the last approval was spent on a run; approve this plan for one more run' : 'approve this plan for a rig') }, label);
    btn.addEventListener('click', () => openApproveDialog(bundle, rerender));
    wrap.append(btn);
    if (reason) wrap.append(h('span', { class: 'muted reason' }, reason));
    else if (canApprove == null) wrap.append(h('span', { class: 'muted reason' }, 'needs the approver role'));
  } else if (bundle.denied) {
    wrap.append(h('span', { class: 'muted reason', id: 'approve-denied' }, `approval refused: ${bundle.denied}`));
  } else if (approvable) {
    // the role hint only where an approver could approve: not on an infeasible, unfinished or
    // already approved plan, where it would suggest that the role is what is missing
    wrap.append(h('span', { class: 'muted reason', id: 'approve-not-allowed' }, 'approving needs the approver role'));
  }
  if (ap) {
    wrap.append(h('div', { id: 'approval-info', 'data-testid': 'approval-info', class: 'approval-info' },
      h('strong', {}, '✔ Approved'), ' for rig ', h('strong', { 'data-field': 'rig' }, ap.rig || '—'),
      ' by ', h('strong', { 'data-field': 'approved_by' }, ap.approved_by || '—'),
      ' at ', h('span', { 'data-field': 'approved_at' }, fmtTime(ap.approved_at)),
      h('div', { class: 'mono sha' }, 'plan sha256 ', h('span', { 'data-field': 'plan_sha256' }, ap.plan_sha256 || '—'))));
    if (ex) {
      wrap.append(h('div', { id: 'execution-info', 'data-testid': 'execution-info', class: 'approval-info' },
        spent ? 'Approval spent on execution ' : 'Running: execution ',
        h('span', { class: 'mono', 'data-field': 'execution_id' }, ex.execution_id),
        ' started by ', h('strong', {}, ex.started_by || '—'), ' at ', h('span', {}, fmtTime(ex.started_at)),
        spent ? ' (recorded)' : ''));
    }
  }
  return wrap;
}

export function openApproveDialog(bundle, rerender) {
  const dlg = $('#approve-dialog');
  const input = $('#approve-rig');
  const err = $('#approve-error');
  err.hidden = true;
  input.value = localStorage.getItem('redres.rig') || '';
  const form = $('#approve-form');
  const onSubmit = async (ev) => {
    ev.preventDefault();
    const rig = input.value.trim();
    if (!rig) { err.textContent = 'enter the rig id'; err.hidden = false; return; }
    $('#approve-confirm').disabled = true;
    try {
      const ap = await api(`/v1/jobs/${encodeURIComponent(bundle.id)}/approval`, { method: 'POST', body: { rig } });
      localStorage.setItem('redres.rig', rig);
      bundle.job.approval = ap;
      try { bundle.job = await api(`/v1/jobs/${encodeURIComponent(bundle.id)}`); if (!bundle.job.approval) bundle.job.approval = ap; } catch { /* keep ap */ }
      cleanup(); dlg.close();
      rerender();
      loadJobs();
    } catch (e) {
      if (e.status === 403) { bundle.denied = e.message || 'forbidden'; cleanup(); dlg.close(); rerender(); showError(e, 'approval'); return; }
      err.textContent = `${e.message}${e.code ? ' [' + e.code + ']' : ''}`;
      err.hidden = false;
    } finally {
      $('#approve-confirm').disabled = false;
    }
  };
  const onCancel = () => { cleanup(); dlg.close(); };
  function cleanup() { form.removeEventListener('submit', onSubmit); $('#approve-cancel').removeEventListener('click', onCancel); }
  form.addEventListener('submit', onSubmit);
  $('#approve-cancel').addEventListener('click', onCancel);
  dlg.showModal();
  input.focus();
}

export function executionsPanel(bundle, rerender) {
  const ex = bundle.executions || [];
  if (!ex.length) return h('p', { class: 'muted', id: 'executions-none' }, 'No execution records yet.');
  const label = (e) => `${e.status} on ${e.rig || '?'} · ${fmtShortTime(e.when)}`;
  const detail = (e) => `${label(e)}${e.by ? ' · by ' + e.by : ''}${e.events.length ? ' · ' + e.events.length + ' events' : ''}`;
  const cur = ex[bundle.execIndex || 0];
  const sel = h('select', { id: 'execution-select', 'aria-label': 'execution record to overlay', title: cur ? detail(cur) : '' }, ex.map((e, i) => h('option', { value: i, selected: i === (bundle.execIndex || 0), title: detail(e) }, label(e))));
  sel.addEventListener('change', () => { bundle.execIndex = Number(sel.value); rerender(); });
  return h('div', { id: 'executions', 'data-testid': 'executions', class: 'executions' },
    h('label', { for: 'execution-select' }, `${ex.length} execution record${ex.length > 1 ? 's' : ''}, overlaid dashed:`), sel,
    cur ? h('p', { class: 'muted small' }, [`recorded ${fmtTime(cur.when)}`, cur.by ? `by ${cur.by}` : null, cur.events.length ? `${cur.events.length} events` : null].filter(Boolean).join(' · ')) : null);
}

export function robotNotice(bundle) {
  const pn = bundle.plan.robot_name, rn = bundle.robot && bundle.robot.name;
  if (pn && rn && pn !== rn) return h('p', { class: 'error', id: 'robot-mismatch' }, `The plan was made for robot “${pn}”, but only “${rn}” is known to this page: the drawing uses the latter and may not close.`);
  return null;
}

export async function showJob(id) {
  const content = $('#content');
  content.replaceChildren(h('p', { class: 'muted' }, `loading job ${id} …`));
  let bundle;
  try {
    bundle = await loadBundle(id);
  } catch (e) {
    showError(e, `job ${shortId(id)}`);
    content.replaceChildren(h('p', { class: 'error', id: 'plan-error' }, `Cannot load job ${id}: ${e.message}`));
    return;
  }
  if (!state.route || state.route.kind !== 'job' || state.route.id !== id) return;
  showError(null);
  renderJob(bundle);
}

export function renderJob(bundle) {
  const content = $('#content');
  stopAnim();
  const { job, plan, robot } = bundle;
  const head = h('div', { class: 'plan-head' },
    h('h2', {}, `Job `, h('span', { class: 'mono', id: 'plan-job-id' }, job.id)),
    h('div', { class: 'meta' },
      h('span', { class: `status status-${job.status}`, id: 'job-status' }, job.status),
      h('span', {}, `strategy ${plan ? plan.strategy : jobStrategy(job)}`),
      h('span', {}, `created ${fmtTime(job.created_at)}`),
      job.finished_at ? h('span', {}, `finished ${fmtTime(job.finished_at)}`) : null,
      job.study_id ? h('a', { id: 'job-study-link', 'data-testid': 'job-study-link', href: `#/studies/${encodeURIComponent(job.study_id)}` }, `study ${shortId(job.study_id)}`) : null));
  if (!plan) {
    const pct = Math.round((isNum(job.progress) ? job.progress : 0) * 100);
    content.replaceChildren(h('div', { id: 'plan-view', 'data-testid': 'plan-view', 'data-state': job.status }, head,
      section('Status',
        h('div', { class: 'progress big' }, h('div', { class: 'bar', style: `width:${pct}%` })),
        h('p', {}, job.status === 'failed' ? `failed: ${job.error ? `${job.error.message || job.error.detail || job.error.title || ''}${job.error.code ? ' [' + job.error.code + ']' : ''}${job.error.field ? ' at ' + job.error.field : ''}` : 'no reason given'}` : job.status === 'cancelled' ? 'cancelled' : `${job.status}, ${pct} %`))));
    if (!TERMINAL.has(job.status)) state.pollTimer = setTimeout(() => showJob(bundle.id), 1000);
    return;
  }
  const rerender = () => renderJob(bundle);
  const specs = planSpecs(bundle);
  const plots = [];
  const mk = (spec) => { const p = lineChart(spec); plots.push(p); return plotBox(p.el, `${spec.testid}-${job.id}`); };
  const view = manipulatorView(bundle);
  const T = plan.t[plan.t.length - 1];
  const controls = animationControls([{ view, plan }], plots, T, plan.sample_period);
  const byGroup = (g) => specs.filter((x) => x.group === g).map(mk);
  const root = h('div', { id: 'plan-view', 'data-testid': 'plan-view', 'data-state': 'ready', 'data-strategy': plan.strategy, 'data-feasible': String(!!plan.feasible) },
    head,
    h('div', { class: 'top-grid plan-top' },
      section('Feasibility', feasibilityBadge(plan), approvalPanel(bundle, rerender), plan.feasible || !(plan.violations || []).length ? violationsTable(plan) : h('p', { class: 'muted' }, 'See the violations below; red marks on the plots show when they happen.')),
      section('Cost and metrics', metricSummary(plan), currentTable(plan, robot)),
      section('Solver', solverReport(plan), h('p', { class: 'muted small' }, `${plan.t.length} samples, Δt = ${fmt(plan.sample_period * 1000, 1)} ms, T = ${fmt(T, 3)} s · task ${plan.task_name || '—'} · robot ${plan.robot_name || robot.name || '—'}`))),
    plan.feasible || !(plan.violations || []).length ? null : section('Violations', violationsTable(plan)),
    section('Manipulator along the task',
      h('div', { class: 'drawing-row' }, plotBox(view.el, `manipulator-${job.id}`, { cls: 'drawing-box' }),
        h('div', { class: 'drawing-legend' },
          h('p', {}, 'Grey bars: linear guides, end ticks at the travel limits ζ_min, ζ_max. Coloured blocks: carriages (ζ motors). Coloured links: link 1 from the revolute motor θ; dark: link 2. Blue dashed: platform path (○ start, □ end). Click in any plot to move to that time.'),
          controls, executionsPanel(bundle, rerender), robotNotice(bundle)))),
    section('Joint trajectories', h('div', { class: 'plot-grid' }, byGroup('joints'))),
    section('Joint velocities', h('div', { class: 'plot-grid' }, byGroup('rates'))),
    section('Motor currents against limits (cf. paper Figs. 4–5)', h('div', { class: 'plot-grid' }, byGroup('currents'))),
    section('Actuator torques (cf. paper Fig. 4)', h('div', { class: 'plot-grid' }, byGroup('torques'))),
    section('Metric traces and det A', h('div', { class: 'plot-grid metrics' }, byGroup('metrics'))));
  content.replaceChildren(root);
  state.anim.setT(0);
}
