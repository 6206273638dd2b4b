// Synthetic plans for the mock server: shaped exactly like model/src/plan.rs (the JSON contract of
// service/docs/INTERFACE.md "Result (a plan)"). The kinematics (θ, β from model/docs/MODEL.md §2) are real for the given
// robot and carriage motion, so the drawing closes; the metrics and currents are plausible stand-ins
// (they are not the model's dynamics: the page only has to draw them).

import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));

export function specPath(name) {
  for (const p of [
    path.join('/work/shared/spec', name),
    path.join(here, '..', '..', '..', '..', 'shared', 'spec', name),
    path.join(here, '..', '..', '..', 'model', 'data', name),
  ]) {
    if (fs.existsSync(p)) return p;
  }
  throw new Error(`cannot find ${name}`);
}

export function loadJson(name) {
  return JSON.parse(fs.readFileSync(specPath(name), 'utf8'));
}

const s5 = (u) => 10 * u ** 3 - 15 * u ** 4 + 6 * u ** 5;
const s5d = (u) => 30 * u ** 2 - 60 * u ** 3 + 30 * u ** 4;
const s5dd = (u) => 60 * u - 180 * u ** 2 + 120 * u ** 3;

function sampleTask(task) {
  const dt = task.sample_period;
  const wp = task.waypoints;
  const T = wp[wp.length - 1].t;
  const n = Math.round(T / dt);
  const t = [], pose = [], pose_dot = [], pose_ddot = [];
  for (let k = 0; k <= n; k++) {
    const tk = k * dt;
    let j = 0;
    while (j < wp.length - 2 && tk > wp[j + 1].t) j++;
    const a = wp[j], b = wp[j + 1], D = b.t - a.t;
    const u = Math.min(1, Math.max(0, (tk - a.t) / D));
    t.push(tk);
    pose.push(a.pose.map((p, i) => p + (b.pose[i] - p) * s5(u)));
    pose_dot.push(a.pose.map((p, i) => ((b.pose[i] - p) * s5d(u)) / D));
    pose_ddot.push(a.pose.map((p, i) => ((b.pose[i] - p) * s5dd(u)) / (D * D)));
  }
  return { dt, t, pose, pose_dot, pose_ddot, T };
}

function ik(robot, pose, zeta) {
  const [x, y, al] = pose;
  const theta = [], beta = [];
  let ok = true;
  robot.chains.forEach((c, i) => {
    const A = [c.guide_center[0] + zeta[i] * Math.cos(c.guide_angle), c.guide_center[1] + zeta[i] * Math.sin(c.guide_angle)];
    const p = c.platform_anchor;
    const C = [x + Math.cos(al) * p[0] - Math.sin(al) * p[1], y + Math.sin(al) * p[0] + Math.cos(al) * p[1]];
    const r = [C[0] - A[0], C[1] - A[1]];
    const d = Math.hypot(r[0], r[1]);
    const cosv = (d * d + c.l2 * c.l2 - c.l3 * c.l3) / (2 * c.l2 * d);
    if (!(Math.abs(cosv) <= 1)) { ok = false; theta.push(null); beta.push(null); return; }
    const th = Math.atan2(r[1], r[0]) + c.elbow * Math.acos(cosv);
    const B = [A[0] + c.l2 * Math.cos(th), A[1] + c.l2 * Math.sin(th)];
    theta.push(th);
    beta.push(Math.atan2(C[1] - B[1], C[0] - B[0]));
  });
  return { theta, beta, ok };
}

function diff(rows, dt) {
  const n = rows.length;
  return rows.map((r, k) => r.map((_, i) => {
    if (k === 0 || k === n - 1) return 0;
    const a = rows[k - 1][i], b = rows[k + 1][i];
    return a == null || b == null ? null : (b - a) / (2 * dt);
  }));
}

/**
 * A plan for `strategy` on (robot, task). zeta0/zeta1: carriage end values of a quintic motion
 * (non_redundant: the locks). peakScale scales the synthetic currents (to make violations).
 */
export function makePlan({ robot, task, strategy = 'two_stage', zeta0 = [0.03, -0.06, 0.05], zeta1 = [0.11, -0.02, -0.04], peakScale = 1 }) {
  const tk = sampleTask(task);
  const N = tk.t.length;
  const locked = strategy === 'non_redundant';
  const z0 = locked ? robot.chains.map((c) => c.zeta_lock) : zeta0;
  const z1 = locked ? z0 : zeta1;
  const zeta = [], zeta_dot = [], zeta_ddot = [], theta = [], beta = [];
  for (let k = 0; k < N; k++) {
    const u = tk.t[k] / tk.T;
    zeta.push(z0.map((a, i) => a + (z1[i] - a) * s5(u)));
    zeta_dot.push(z0.map((a, i) => ((z1[i] - a) * s5d(u)) / tk.T));
    zeta_ddot.push(z0.map((a, i) => ((z1[i] - a) * s5dd(u)) / (tk.T * tk.T)));
    const s = ik(robot, tk.pose[k], zeta[k]);
    theta.push(s.theta);
    beta.push(s.beta);
  }
  const theta_dot = diff(theta, tk.dt);
  const theta_ddot = diff(theta_dot, tk.dt);
  const n = locked ? 3 : 6;
  const torque = [], current = [], current_rotor = [];
  const metrics = { phi1: [], phi2: [], phi3: [], phi4: [], phi5: [], cond_j: [], det_a: [] };
  for (let k = 0; k < N; k++) {
    const u = tk.t[k] / tk.T;
    const tq = [], cu = [], cr = [];
    for (let j = 0; j < n; j++) {
      const acc = j < 3 ? theta_ddot[k][j] : zeta_ddot[k][j - 3] * 120;
      const vel = j < 3 ? theta_dot[k][j] : zeta_dot[k][j - 3] * 120;
      const tau = acc == null ? null : (0.035 * acc + 0.01 * vel + 0.05 * Math.sin(6 * u + j)) * peakScale;
      tq.push(tau);
      const act = j < 3 ? robot.chains[j].revolute_actuator : robot.chains[j - 3].prismatic_actuator;
      cu.push(tau == null ? null : tau / (act.gear_ratio * act.efficiency * act.torque_constant));
      cr.push(acc == null ? null : ((act.rotor_inertia || 0) * act.gear_ratio * acc) / act.torque_constant * 0.2);
    }
    torque.push(tq); current.push(cu); current_rotor.push(cr);
    const kap = 3 + 1.5 * Math.sin(Math.PI * u) + (locked ? 40 * Math.exp(-((u - 0.6) ** 2) / 0.002) : 0);
    metrics.phi1.push(-kap);
    metrics.phi2.push(-(30 + 8 * Math.cos(2 * Math.PI * u)));
    metrics.phi3.push(-(16 + 2 * u));
    metrics.phi4.push(-(40 + 10 * Math.sin(3 * u)));
    metrics.phi5.push(0.02 + 0.005 * Math.cos(4 * u));
    metrics.cond_j.push(2.5 + Math.sin(2 * u) + (locked ? 60 * Math.exp(-((u - 0.6) ** 2) / 0.002) : 0));
    metrics.det_a.push(0.004 * Math.cos(Math.PI * u * (locked ? 1.3 : 0.4)));
  }
  const tot = (k, j) => (current[k][j] ?? 0) + (current_rotor[k][j] ?? 0);
  const max_current = [], rms_current = [];
  for (let j = 0; j < n; j++) {
    let m = 0, s = 0;
    for (let k = 0; k < N; k++) { m = Math.max(m, Math.abs(tot(k, j))); s += tot(k, j) ** 2; }
    max_current.push(m); rms_current.push(Math.sqrt(s / N));
  }
  const mean = (a) => a.reduce((x, y) => x + y, 0) / a.length;
  const maxTau = Math.max(...torque.flat().filter((v) => v != null).map(Math.abs));
  const violations = [];
  if (locked) {
    const k = Math.round(0.6 * (N - 1));
    violations.push({ kind: 'parallel_singularity', sample: k, t: tk.t[k], chain: null, value: -0.00012, limit: 0, message: `det A changes sign between samples ${k} and ${k + 1} (t = ${tk.t[k].toFixed(3)} s)` });
    violations.push({ kind: 'serial_singularity', sample: k + 4, t: tk.t[k + 4], chain: 2, value: 0.004, limit: 0.01, excess: 0.006, message: `chain 2: |sin(β − θ)| = 0.004 below 0.01 at t = ${tk.t[k + 4].toFixed(3)} s` });
  }
  max_current.forEach((m, j) => {
    const act = j < 3 ? robot.chains[j].revolute_actuator : robot.chains[j - 3].prismatic_actuator;
    if (m > act.current_peak) {
      let kk = 0; for (let k = 0; k < N; k++) if (Math.abs(tot(k, j)) > Math.abs(tot(kk, j))) kk = k;
      violations.push({ kind: 'current_peak', sample: kk, t: tk.t[kk], input: j + 1, value: m, limit: act.current_peak, excess: m - act.current_peak, message: `input ${j + 1}: |i| = ${m.toFixed(2)} A above the peak limit ${act.current_peak} A` });
    }
  });
  for (const v of violations) for (const key of Object.keys(v)) if (v[key] == null) delete v[key];
  const feasible = violations.length === 0;
  const summary = {
    phi1: mean(metrics.phi1), phi2: mean(metrics.phi2), phi3: mean(metrics.phi3), phi4: mean(metrics.phi4), phi5: mean(metrics.phi5),
    phi6: -maxTau, max_cond_a: Math.max(...metrics.phi1.map((v) => -v)), max_current, rms_current,
  };
  const w = [0.02, 0.95, 0.01, 0.005, 0.01, 0.005];
  const cost = locked ? null : w[0] * summary.phi1 + w[1] * summary.phi2 + w[2] * summary.phi3 + w[3] * summary.phi4 + w[4] * summary.phi5 + w[5] * summary.phi6;
  const solver = strategy === 'two_stage'
    ? { status: 'converged', iterations: 14, evaluations: 5210, wall_time_s: 0.412, substeps: 1893,
        stage1: { status: 'converged', iterations: N, evaluations: 4100, wall_time_s: 0.21, substeps: 1893 },
        stage2: { status: 'converged', iterations: 14, evaluations: 1110, wall_time_s: 0.19 } }
    : locked ? { status: 'evaluated', iterations: 0, evaluations: 1, wall_time_s: 0.004 }
      : { status: 'max_evaluations', iterations: 120, evaluations: 6000, wall_time_s: 1.2, x: [...z0, ...z1] };
  const plan = {
    strategy, robot_name: robot.name, task_name: task.name, feasible, violations, sample_period: tk.dt,
    t: tk.t, pose: tk.pose, pose_dot: tk.pose_dot, pose_ddot: tk.pose_ddot,
    theta, theta_dot, theta_ddot, zeta, zeta_dot, zeta_ddot, beta, metrics, summary,
    phi6: -maxTau, cost, torque, current, current_rotor, solver,
  };
  if (strategy === 'two_stage') plan.reference_zeta = zeta.map((r, k) => r.map((v, i) => v + 0.004 * Math.sin(9 * tk.t[k] + i)));
  return plan;
}

/** An execution record shaped like clients/api `Execution`: measured ≈ predicted with a lag and noise. */
export function makeExecution(plan, jobId, rig = 'rig-1') {
  const n = plan.current[0].length;
  const samples = [];
  for (let j = 0; j < n; j++) {
    const t = [], position = [], current = [];
    for (let k = 0; k < plan.t.length; k += 2) {
      const kl = Math.max(0, k - 3);
      t.push(plan.t[k]);
      position.push((j < 3 ? plan.theta[kl][j] : plan.zeta[kl][j - 3]) + 0.002 * Math.sin(40 * plan.t[k] + j));
      current.push((plan.current[kl][j] + plan.current_rotor[kl][j]) * 1.05 + 0.15 * Math.sin(70 * plan.t[k] + 2 * j));
    }
    samples.push({ input: j + 1, t, position, current });
  }
  return {
    id: '0193c000-0000-7000-8000-00000000e001', job_id: jobId, recorded_by: 'agent', recorded_at: '2026-12-14T23:10:02Z',
    rig, plan_sha256: '0'.repeat(64), status: 'completed',
    events: [{ t: 0, kind: 'started' }, { t: 1.3, kind: 'finished' }], samples,
  };
}
