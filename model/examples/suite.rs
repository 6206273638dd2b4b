//! The random-case suite as a benchmark (model/docs/MODEL.md §10, BENCHMARKS.md): every strategy
//! on `--cases` machines and tasks of [`redres_model::suite`], and the table of issue 22.
//!
//! ```text
//! cargo run --release -p redres-model --example suite -- --cases 80 [--from 0] [--verbose] [--dump DIR]
//! ```
//!
//! `--dump DIR` writes each case's robot and task documents (`DIR/robot-<seed>.json`,
//! `DIR/task-<seed>.json`), so any case can be planned again with `redres plan`.
//!
//! Per strategy: feasible plans against the known-feasible cases (where any strategy, or a
//! differential evolution over direct_global's six end values that searches only for
//! feasibility, found a feasible plan); local's count where holding the carriages is feasible;
//! two_stage's count where its stage 1 is; the worst time of one plan; and the largest gap of a
//! feasible plan's cost to the best feasible cost found for its case.

use std::time::Instant;

use redres_model::{plan, suite, Plan, Settings, SettingsSpec, SolveControl, Strategy};

struct Row {
    feasible: Vec<bool>,
    cost: Vec<f64>,
    time: Vec<f64>,
    known: bool,
    hold: bool,
}

fn arg(args: &[String], name: &str, default: u64) -> u64 {
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1))
        .map(|v| v.parse().expect("a number"))
        .unwrap_or(default)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let cases = arg(&args, "--cases", 24);
    let from = arg(&args, "--from", 0);
    let verbose = args.iter().any(|a| a == "--verbose");
    let dump = args
        .iter()
        .position(|a| a == "--dump")
        .and_then(|i| args.get(i + 1))
        .map(std::path::PathBuf::from);
    let strategies: Vec<Strategy> = Strategy::ALL.into_iter().chain([Strategy::Auto]).collect();
    let settings = Settings::default();
    // feasibility alone: every weight zero, so any feasible point is as good as another and the
    // ranking is by the violation measure; a larger budget than the default's
    let mut spec = SettingsSpec {
        weights: redres_model::settings::Weights {
            c1: 0.0,
            c2: 0.0,
            c3: 0.0,
            c4: 0.0,
            c5: 0.0,
            c6: 0.0,
        },
        ..SettingsSpec::default()
    };
    spec.direct_global.max_evaluations = 20_000;
    spec.direct_global.generations = 400;
    spec.direct_global.population = 40;
    let feasibility_only = Settings::from_spec(spec).expect("valid settings");
    let mut rows = Vec::new();
    for seed in from..from + cases {
        let case = suite::case(seed);
        if let Some(dir) = &dump {
            std::fs::create_dir_all(dir).expect("the dump directory");
            let write = |name: String, v: String| std::fs::write(dir.join(name), v).expect("write");
            write(
                format!("robot-{seed}.json"),
                serde_json::to_string_pretty(&case.robot).unwrap(),
            );
            write(
                format!("task-{seed}.json"),
                serde_json::to_string_pretty(&case.task).unwrap(),
            );
        }
        let robot = case.robot();
        let task = case.task();
        let mut row = Row {
            feasible: vec![],
            cost: vec![],
            time: vec![],
            known: false,
            hold: false,
        };
        for s in &strategies {
            let t0 = Instant::now();
            let p: Plan = plan(&robot, &task, *s, &settings, &SolveControl::new()).expect("plan");
            let dt = t0.elapsed().as_secs_f64();
            row.feasible.push(p.feasible);
            row.cost.push(p.cost);
            row.time.push(dt);
            if *s == Strategy::NonRedundant {
                row.hold = p.feasible;
            }
            if verbose {
                eprintln!(
                    "case {seed:3} {:14} feasible {:5} cost {:10.4} {:7.3} s {:?} {}",
                    s.as_str(),
                    p.feasible,
                    p.cost,
                    dt,
                    p.solver.status,
                    p.violations
                        .iter()
                        .map(|v| format!("{:?} {:.3}/{:.3}", v.kind, v.value, v.limit))
                        .collect::<Vec<_>>()
                        .join(", ")
                );
            }
        }
        row.known = row.feasible.iter().any(|f| *f);
        if !row.known {
            let p = plan(
                &robot,
                &task,
                Strategy::DirectGlobal,
                &feasibility_only,
                &SolveControl::new(),
            )
            .expect("plan");
            row.known = p.feasible;
            if verbose {
                eprintln!("case {seed:3} feasibility search: {}", p.feasible);
            }
        }
        rows.push(row);
    }
    let known = rows.iter().filter(|r| r.known).count();
    let hold = rows.iter().filter(|r| r.hold).count();
    println!(
        "{cases} cases from seed {from}: {known} known feasible, holding the carriages feasible on {hold}\n"
    );
    println!(
        "| strategy | feasible / known | worst time (s) | largest cost gap to the case's best |"
    );
    println!("|---|---|---|---|");
    for (j, s) in strategies.iter().enumerate() {
        let feasible = rows.iter().filter(|r| r.feasible[j]).count();
        let worst = rows.iter().map(|r| r.time[j]).fold(0.0, f64::max);
        let gap = rows
            .iter()
            .filter(|r| r.feasible[j])
            .map(|r| {
                let best = (0..strategies.len())
                    .filter(|&i| r.feasible[i])
                    .map(|i| r.cost[i])
                    .fold(f64::NEG_INFINITY, f64::max);
                best - r.cost[j]
            })
            .fold(0.0, f64::max);
        println!(
            "| {} | {feasible} / {known} | {worst:.3} | {gap:.4} |",
            s.as_str()
        );
    }
    let li = strategies
        .iter()
        .position(|s| *s == Strategy::Local)
        .unwrap();
    let local_on_hold = rows.iter().filter(|r| r.hold && r.feasible[li]).count();
    println!("\nlocal where holding is feasible: {local_on_hold} / {hold}");
}
