// What to plot for one plan: ζ, θ, their rates, currents and torques against limits, metric traces
// and det A, each as a line-chart spec in display units, with the execution record overlaid.
import { isNum } from './dom.js';
import { MOTOR_COLORS, MOTOR_NAMES, RAD2DEG, fmt } from './format.js';

// angles as a continuous trace: a jump of more than π between samples is a wrap of ±2π
export function unwrap(vals) {
  let prev = null, off = 0;
  return vals.map((v) => {
    if (!isNum(v)) return null;
    if (prev != null) {
      const d = v + off - prev;
      if (d > Math.PI) off -= 2 * Math.PI * Math.round(d / (2 * Math.PI));
      else if (d < -Math.PI) off += 2 * Math.PI * Math.round(-d / (2 * Math.PI));
    }
    prev = v + off;
    return prev;
  });
}
export const deg = (vals) => vals.map((v) => (isNum(v) ? v * RAD2DEG : null));

export const col = (rows, j, scale = 1) => (rows || []).map((r) => (r && isNum(r[j]) ? r[j] * scale : null));

// What the drive supplies: mechanism + rotor + friction (the last where the plan's robot has
// friction, MODEL.md §4).
export function totalCurrent(plan, j) {
  return plan.t.map((_, k) => {
    const a = plan.current && plan.current[k] ? plan.current[k][j] : null;
    const r = plan.current_rotor && plan.current_rotor[k] ? plan.current_rotor[k][j] : 0;
    const f = plan.current_friction && plan.current_friction[k] ? plan.current_friction[k][j] : 0;
    return isNum(a) ? a + (isNum(r) ? r : 0) + (isNum(f) ? f : 0) : null;
  });
}

// The subtitle of a current plot: which parts it sums and the robot document the prediction
// used (the job's own robot: a calibrated robot from `redres identify` says so by its name).
export function currentSubtitle(plan, robot) {
  const parts = plan.current_friction ? 'mechanism + rotor + friction' : 'mechanism + rotor';
  const name = (robot && robot.name) || plan.robot_name;
  return name ? `${parts}, predicted with robot “${name}”` : parts;
}

export function actuator(robot, j) {
  const c = robot && robot.chains && robot.chains[j % 3];
  if (!c) return null;
  return j < 3 ? c.revolute_actuator : c.prismatic_actuator;
}

export function limitLines(values, colorFor, name, dash, textFor) {
  // One pair of ±lines when all motors share the limit, else one pair per motor in its colour.
  const out = [];
  const vals = values.filter(isNum);
  if (!vals.length) return out;
  const same = vals.every((v) => Math.abs(v - vals[0]) < 1e-12);
  if (same) {
    out.push({ y: vals[0], label: `${name} +${vals[0]}`, text: textFor(vals[0]), color: '#b00020', dash });
    out.push({ y: -vals[0], label: `${name} −${vals[0]}`, text: textFor(-vals[0]), color: '#b00020', dash });
  } else {
    values.forEach((v, i) => {
      if (!isNum(v)) return;
      out.push({ y: v, label: `${name} ${MOTOR_NAMES[i]} +${v}`, color: colorFor(i), dash });
      out.push({ y: -v, label: `${name} ${MOTOR_NAMES[i]} −${v}`, color: colorFor(i), dash });
    });
  }
  return out;
}

export function execDrive(bundle, j) {
  const ex = bundle.executions && bundle.executions[bundle.execIndex || 0];
  return ex && ex.drives ? ex.drives[j] : null;
}

// The plot specs of one plan, by testid. Each is plotted alone or beside another plan's.
export function planSpecs(bundle) {
  const { plan, robot } = bundle;
  const t = plan.t;
  const specs = [];
  const n = plan.current && plan.current[0] ? plan.current[0].length : 0;
  const hasExec = bundle.executions && bundle.executions.length > 0;
  const measuredLegend = hasExec ? [{ label: 'measured (dashed)', color: '#555', dash: '5 4', width: 1.6 }] : [];

  // ζ
  const zs = [];
  for (let i = 0; i < 3; i++) zs.push({ label: `ζ${i + 1}`, color: MOTOR_COLORS[3 + i], x: t, y: col(plan.zeta, i, 1000), width: 2.4 });
  if (plan.reference_zeta) for (let i = 0; i < 3; i++) zs.push({ label: `ζ${i + 1}ᴿ`, color: MOTOR_COLORS[3 + i], x: t, y: col(plan.reference_zeta, i, 1000), dash: '2 3', width: 1.4, legend: false, kind: 'reference' });
  if (hasExec) for (let i = 0; i < 3; i++) { const d = execDrive(bundle, 3 + i); if (d && d.position) zs.push({ label: `ζ${i + 1} measured`, color: MOTOR_COLORS[3 + i], x: d.t, y: d.position.map((v) => (isNum(v) ? v * 1000 : null)), dash: '5 4', width: 1.6, legend: false, kind: 'measured' }); }
  const zmin = robot.chains.map((c) => c.zeta_min * 1000), zmax = robot.chains.map((c) => c.zeta_max * 1000);
  const zl = [];
  const sameZ = zmin.every((v) => v === zmin[0]) && zmax.every((v) => v === zmax[0]);
  if (sameZ) { zl.push({ y: zmax[0], label: 'ζ_max', text: `travel limit ${fmt(zmax[0], 0)} mm`, color: '#666', dash: '7 4' }, { y: zmin[0], label: 'ζ_min', text: `travel limit ${fmt(zmin[0], 0)} mm`, color: '#666', dash: '7 4' }); }
  else for (let i = 0; i < 3; i++) zl.push({ y: zmax[i], label: `ζ${i + 1} max`, color: MOTOR_COLORS[3 + i], dash: '7 4' }, { y: zmin[i], label: `ζ${i + 1} min`, color: MOTOR_COLORS[3 + i], dash: '7 4' });
  specs.push({ testid: 'plot-zeta', group: 'joints', title: 'Carriage positions ζ', subtitle: plan.reference_zeta ? 'dotted: stage-1 reference ζᴿ' : '', yLabel: 'ζ (mm)', series: zs, hlines: zl, legend: [...zs.filter((x) => x.legend !== false), ...(plan.reference_zeta ? [{ label: 'ζᴿ', color: '#555', dash: '2 3', width: 1.4 }] : []), ...measuredLegend, { label: 'travel limits', color: '#666', dash: '7 4', width: 1.6 }] });

  // θ
  const ts = [];
  for (let i = 0; i < 3; i++) ts.push({ label: `θ${i + 1}`, color: MOTOR_COLORS[i], x: t, y: deg(unwrap(col(plan.theta, i))), width: 2.4 });
  if (hasExec) for (let i = 0; i < 3; i++) { const d = execDrive(bundle, i); if (d && d.position) ts.push({ label: `θ${i + 1} measured`, color: MOTOR_COLORS[i], x: d.t, y: deg(unwrap(d.position)), dash: '5 4', width: 1.6, legend: false, kind: 'measured' }); }
  specs.push({ testid: 'plot-theta', group: 'joints', title: 'Revolute inputs θ', subtitle: 'unwrapped (continuous through ±180°)', yLabel: 'θ (deg)', series: ts, legend: [...ts.filter((x) => x.legend !== false), ...measuredLegend] });

  // rates: ζ̇ (mm/s) and θ̇ (deg/s), the units of the position plots
  const zd = [0, 1, 2].map((i) => ({ label: `ζ̇${i + 1}`, color: MOTOR_COLORS[3 + i], x: t, y: col(plan.zeta_dot, i, 1000), width: 2.2 }));
  specs.push({ testid: 'plot-zeta-dot', group: 'rates', title: 'Carriage velocities ζ̇', subtitle: plan.strategy === 'non_redundant' ? 'ζ locked' : '', yLabel: 'ζ̇ (mm/s)', series: zd });
  const td = [0, 1, 2].map((i) => ({ label: `θ̇${i + 1}`, color: MOTOR_COLORS[i], x: t, y: col(plan.theta_dot, i, RAD2DEG), width: 2.2 }));
  specs.push({ testid: 'plot-theta-dot', group: 'rates', title: 'Revolute input velocities θ̇', yLabel: 'θ̇ (deg/s)', series: td });

  // currents, Figs. 4–5: revolute in one panel, prismatic in the other
  for (const [kind, js, title] of [['revolute', [0, 1, 2], 'Revolute motor currents (θ1–θ3)'], ['prismatic', [3, 4, 5], 'Carriage motor currents (ζ1–ζ3)']]) {
    const present = js.filter((j) => j < n);
    const series = present.map((j) => ({ label: `${MOTOR_NAMES[j]} motor`, color: MOTOR_COLORS[j], x: t, y: totalCurrent(plan, j), width: 2.2 }));
    if (hasExec) for (const j of present) { const d = execDrive(bundle, j); if (d && d.current) series.push({ label: `${MOTOR_NAMES[j]} measured`, color: MOTOR_COLORS[j], x: d.t, y: d.current, dash: '5 4', width: 1.6, legend: false, kind: 'measured' }); }
    const cont = js.map((j) => { const a = actuator(robot, j); return a ? a.current_continuous : null; });
    const peak = js.map((j) => { const a = actuator(robot, j); return a ? a.current_peak : null; });
    const hl = [
      ...limitLines(cont, (i) => MOTOR_COLORS[js[i]], 'continuous', '8 4', (v) => `continuous ${fmt(Math.abs(v), 1)} A`),
      ...limitLines(peak, (i) => MOTOR_COLORS[js[i]], 'peak', '2 3', (v) => `peak ${fmt(Math.abs(v), 1)} A`),
    ];
    specs.push({
      testid: `plot-currents-${kind}`, group: 'currents', title, subtitle: currentSubtitle(plan, robot), yLabel: 'current (A)', series, hlines: hl,
      clampAbs: 2 * Math.max(...peak.filter(isNum), 0) || null, clampWhat: 'i', clampUnit: 'A',
      legend: [...series.filter((x) => x.legend !== false), ...measuredLegend, { label: 'continuous', color: '#b00020', dash: '8 4', width: 1.6 }, { label: 'peak', color: '#b00020', dash: '2 3', width: 1.6 }],
      note: present.length ? null : 'no carriage motors: 3RRR (ζ locked)',
    });
  }

  // actuator torques τ = T·τ_g (N·m; for a carriage, the ball screw's torque), as the paper's Fig. 4
  for (const [kind, js, title] of [['revolute', [0, 1, 2], 'Revolute motor torques τ (θ1–θ3)'], ['prismatic', [3, 4, 5], 'Carriage screw torques τ (ζ1–ζ3)']]) {
    const present = js.filter((j) => j < n);
    const series = present.map((j) => ({ label: `τ ${MOTOR_NAMES[j]}`, color: MOTOR_COLORS[j], x: t, y: col(plan.torque, j), width: 2.2 }));
    // the scale stops at twice the torque a motor gives at its peak current (i = τ / (N·η·k_t),
    // model/docs/MODEL.md §4), so that a singular sample's spike does not flatten the rest; said so when cut
    const atPeak = js.map((j) => { const a = actuator(robot, j); return a && isNum(a.current_peak * a.gear_ratio * a.efficiency * a.torque_constant) ? a.current_peak * a.gear_ratio * a.efficiency * a.torque_constant : null; }).filter(isNum);
    specs.push({ testid: `plot-torque-${kind}`, group: 'torques', title, subtitle: 'joint side of the gear', yLabel: 'τ (N·m)', series,
      clampAbs: atPeak.length ? 2 * Math.max(...atPeak) : null, clampWhat: 'τ', clampUnit: 'N·m',
      note: present.length ? null : 'no carriage motors: 3RRR (ζ locked)' });
  }

  // metric traces
  const M = plan.metrics || {};
  const metricDefs = [
    ['phi1', 'φ1 = −κ(A′)  (dexterity)', 'φ1'],
    ['phi2', 'φ2  (workspace boundary)', 'φ2'],
    ['phi3', 'φ3  (carriage travel barrier)', 'φ3'],
    ['phi4', 'φ4  (carriage–platform distance)', 'φ4'],
    ['phi5', 'φ5 = σ_min(J_d⁺)  (dynamic)', 'φ5'],
    ['cond_j', 'κ(J)  (Jacobian condition number)', 'κ(J)'],
  ];
  for (const [key, title, yl] of metricDefs) {
    if (!Array.isArray(M[key])) continue;
    specs.push({ testid: `plot-metric-${key}`, group: 'metrics', title, yLabel: yl, width: 420, height: 230, series: [{ label: yl, color: '#333', x: t, y: M[key].map((v) => (isNum(v) ? v : null)), width: 2 }], legend: [] });
  }
  // det A: its sign change marks a parallel (type II) singularity; zero is drawn as a limit line
  if (Array.isArray(M.det_a)) {
    specs.push({ testid: 'plot-metric-det_a', group: 'metrics', title: 'det A  (0: parallel singularity)', yLabel: 'det A', width: 420, height: 230,
      series: [{ label: 'det A', color: '#333', x: t, y: M.det_a.map((v) => (isNum(v) ? v : null)), width: 2 }],
      hlines: [{ y: 0, label: 'det A = 0', text: 'det A = 0', color: '#b00020', dash: '6 3' }], legend: [] });
  }
  const T = t[t.length - 1];
  const vmarks = (plan.violations || []).filter((v) => isNum(v.t)).slice(0, 200);
  for (const sp of specs) { sp.xDomain = [t[0], T]; sp.vmarks = vmarks; sp.plan_strategy = plan.strategy; }
  return specs;
}
