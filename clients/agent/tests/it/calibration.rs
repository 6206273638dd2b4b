//! The calibration loop on the in-process rig (paused tokio clock): plan with the nominal
//! robot, execute on a rig whose currents come from a *different* true robot (link and carriage
//! masses +20 %, Coulomb 0.2–0.5 A, viscous friction; `redres_rig_sim::mechanism`), identify
//! from two records (the excitation and a planned task), then predict a third, unseen plan:
//! along its measured motion, and as the re-planned plan's own current trace.

use redres_agent::config::AgentConfig;
use redres_agent::motion::prepare;
use redres_agent::plan::Plan as AgentPlan;
use redres_agent::{engine, sim, Outcome};
use redres_api::ExecutionReport;
use redres_model::eval::{Actuation, Evaluator};
use redres_model::excitation::{excitation, ExcitationOptions};
use redres_model::identify::{identify, Channel, IdentifyOptions, Recording};
use redres_model::{Plan, Robot, RobotSpec, Settings, SolveControl, Strategy, Task};
use redres_rig_sim::mechanism::Mechanism;
use redres_rig_sim::Rig;

/// The sim's current noise (A, standard deviation).
const NOISE: f64 = 0.01;

/// The nominal robot: the prototype with the agent configuration's rate limits (0.25 m/s keeps
/// the carriage motors under 6000 rpm; 2 m/s² what their loops follow within the drives'
/// 10 A).
fn nominal_spec() -> RobotSpec {
    let mut s = Robot::default_prototype().spec().clone();
    for ch in s.chains.iter_mut() {
        ch.prismatic_actuator.velocity_max = Some(0.25);
        ch.prismatic_actuator.acceleration_max = Some(2.0);
        ch.revolute_actuator.velocity_max = Some(6.0);
        ch.revolute_actuator.acceleration_max = Some(60.0);
    }
    s
}

fn true_robot() -> Robot {
    Robot::from_spec(redres_model::suite::calibration_truth(&nominal_spec())).unwrap()
}

fn excitation_plan(robot: &Robot, seed: u64) -> Plan {
    let opts = ExcitationOptions {
        seed,
        ..ExcitationOptions::default()
    };
    let e = excitation(robot, &Settings::default(), [0.08, -0.08, 0.05], &opts).unwrap();
    let task = Task::from_spec(&e.task).unwrap();
    let p = Evaluator::new(robot, Actuation::Redundant).plan(
        &task,
        &e.carriage,
        &Settings::default(),
        "excitation",
    );
    assert!(p.feasible, "{:?}", p.violations);
    p
}

/// Runs `plan` on a fresh rig whose currents are `truth`'s; the record as the service stores it.
async fn execute(plan: &Plan, truth: &Robot, seed: u64) -> ExecutionReport {
    let cfg = AgentConfig::example();
    let v = serde_json::to_value(plan).unwrap();
    let m = prepare(&cfg, &AgentPlan::from_json(&v).unwrap()).unwrap();
    let mech = Mechanism::new(truth.clone(), NOISE, seed);
    let mut rig = Rig::with_mechanism(mech, plan.pose[0]).expect("the start pose assembles");
    rig.commission_all();
    let s = sim::start(rig);
    let rec = engine::execute(s.agent_port.clone(), &cfg, &m, None).await;
    assert_eq!(rec.status, Outcome::Completed, "cause: {:?}", rec.cause);
    let unassembled = s.rig.lock().unwrap().mechanism().unwrap().unassembled;
    println!("{}: {unassembled} drive cycles unassembled", plan.strategy);
    rec.to_report()
}

/// The record's samples within the plan's time span as identification's input.
fn recording(rep: &ExecutionReport, name: &str, duration: f64) -> Recording {
    Recording {
        name: name.into(),
        channels: rep
            .samples
            .iter()
            .map(|s| {
                let keep: Vec<usize> = (0..s.t.len())
                    .filter(|&k| (0.0..=duration).contains(&s.t[k]))
                    .collect();
                let pick =
                    |v: &Option<Vec<f64>>| keep.iter().map(|&k| v.as_ref().unwrap()[k]).collect();
                Channel {
                    input: s.input,
                    t: keep.iter().map(|&k| s.t[k]).collect(),
                    position: pick(&s.position),
                    current: pick(&s.current),
                }
            })
            .collect(),
    }
}

/// RMS of measured − the plan's own predicted current (mechanism + rotor + friction, linearly
/// interpolated at the record's times) per input, over the plan's span.
fn plan_vs_measured(plan: &Plan, rec: &Recording) -> [f64; 6] {
    let total = |k: usize, j: usize| {
        plan.current[k][j]
            + plan.current_rotor[k][j]
            + plan.current_friction.as_ref().map_or(0.0, |f| f[k][j])
    };
    let dt = plan.sample_period;
    std::array::from_fn(|j| {
        let c = rec
            .channels
            .iter()
            .find(|c| c.input as usize == j + 1)
            .unwrap();
        let mut sq = 0.0;
        for (t, i) in c.t.iter().zip(&c.current) {
            let x = (t / dt).clamp(0.0, (plan.t.len() - 1) as f64);
            let k = (x.floor() as usize).min(plan.t.len() - 2);
            let w = x - k as f64;
            let p = (1.0 - w) * total(k, j) + w * total(k + 1, j);
            sq += (i - p).powi(2);
        }
        (sq / c.t.len() as f64).sqrt()
    })
}

#[tokio::test(start_paused = true)]
async fn plan_execute_identify_and_plan_again_on_a_rig_with_a_different_true_robot() {
    let nominal = Robot::from_spec(nominal_spec()).unwrap();
    let truth = true_robot();
    // 1. plans made with the nominal robot: the excitation, the default task, an unseen one
    let p1 = excitation_plan(&nominal, 1);
    let p2 = redres_model::plan(
        &nominal,
        &Task::default_task(),
        Strategy::TwoStage,
        &Settings::default(),
        &SolveControl::new(),
    )
    .unwrap();
    let p3 = excitation_plan(&nominal, 7);
    // 2. executed on the rig whose currents are the true robot's
    let span = |p: &Plan| *p.t.last().unwrap();
    let r1 = recording(&execute(&p1, &truth, 1).await, "excitation", span(&p1));
    let r2 = recording(&execute(&p2, &truth, 2).await, "default task", span(&p2));
    let r3 = recording(&execute(&p3, &truth, 3).await, "unseen", span(&p3));
    // 3. identified from the first two
    let opts = IdentifyOptions {
        inertial: true,
        ..IdentifyOptions::default()
    };
    let id = identify(&nominal, &[r1, r2], std::slice::from_ref(&r3), &opts).unwrap();
    println!(
        "{} rows, regressor condition number {:.1}",
        id.rows, id.condition_number
    );
    for e in id.estimates.iter().take(12) {
        println!(
            "{:44} {:>9.4} ± {:.4}{}",
            e.name,
            e.estimate,
            e.std_error,
            if e.poorly_excited {
                " (poorly excited)"
            } else {
                ""
            }
        );
    }
    for r in &id.records {
        println!(
            "{:14} {} before {:.4?} after {:.4?} above the bandwidth {:.4?}",
            r.name,
            if r.fitted { "fit  " } else { "check" },
            r.rms_before,
            r.rms_after,
            r.rms_high
        );
    }
    // every Coulomb and viscous coefficient within 5 % of the truth (or 2 standard errors
    // where the fit says it is poorly excited)
    for j in 0..6 {
        let a = truth.actuator(j);
        for (k, (what, want)) in [("coulomb", a.coulomb), ("viscous", a.viscous)]
            .into_iter()
            .enumerate()
        {
            let e = &id.estimates[2 * j + k];
            assert!(e.name.ends_with(what));
            let err = (e.estimate - want).abs();
            assert!(
                err <= 0.05 * want || (e.poorly_excited && err <= 2.0 * e.std_error),
                "{}: {} ± {} vs true {want}",
                e.name,
                e.estimate,
                e.std_error
            );
        }
    }
    // 4. the unseen plan: predicted along its measured motion...
    let unseen = id.records.iter().find(|r| !r.fitted).unwrap();
    // 5. ...and planned again with the calibrated robot, its own trace against the measurement
    let calibrated = Robot::from_spec(id.robot.clone()).unwrap();
    let task3 = Task {
        name: None,
        dt: p3.sample_period,
        pose: p3.pose.clone(),
        pose_dot: p3.pose_dot.clone(),
        pose_ddot: p3.pose_ddot.clone(),
    };
    let car3 = p3.carriage();
    let p3_again = Evaluator::new(&calibrated, Actuation::Redundant).plan(
        &task3,
        &car3,
        &Settings::default(),
        "excitation",
    );
    let before = plan_vs_measured(&p3, &r3);
    let after = plan_vs_measured(&p3_again, &r3);
    println!("unseen plan, plan trace vs measured: before {before:.4?} after {after:.4?}");
    for j in 0..6 {
        // along the unseen plan's measured motion, at the identification's bandwidth: the
        // carriages within 1.5× the noise, the revolute inputs within 4× (their currents ring
        // at 200 Hz on this rig: `rms_high`, printed), every input under a sixth of the
        // nominal robot's error
        let bar = if j < 3 { 4.0 } else { 1.5 };
        assert!(
            unseen.rms_after[j] <= bar * NOISE,
            "input {j}: {} A after identification",
            unseen.rms_after[j]
        );
        assert!(unseen.rms_after[j] < 0.15 * unseen.rms_before[j]);
        // the re-planned trace against the raw measurement: on the carriages; on θ the raw
        // current is dominated by what the axes do above that bandwidth
        if j >= 3 {
            assert!(
                after[j] < 0.3 * before[j],
                "input {j}: plan trace {after:?} vs {before:?}"
            );
        }
    }
}
