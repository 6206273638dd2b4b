//! `redres plan` then `redres evaluate` on the plan's own ζ samples reproduces the plan's cost and
//! currents, for every redundant strategy, through the real binary and files (issue 2).
//! Also: the non-redundant plan on the default task is infeasible with a parallel singularity,
//! and bad input exits 2 naming file and field.

use std::process::Command;

use redres_e2e::{binary, default_files};
use serde_json::{json, Value};

fn run(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(binary("redres"))
        .args(args)
        .output()
        .expect("run redres");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1e-12)
}

#[test]
fn every_plan_reevaluates_to_its_own_cost_and_currents() {
    let (robot, task) = default_files();
    let dir = tempfile::tempdir().unwrap();
    for strategy in ["direct_global", "local", "two_stage"] {
        let plan_path = dir.path().join(format!("{strategy}.json"));
        let (code, _, err) = run(&[
            "plan",
            "--robot",
            robot.to_str().unwrap(),
            "--task",
            task.to_str().unwrap(),
            "--strategy",
            strategy,
            "--out",
            plan_path.to_str().unwrap(),
        ]);
        assert_eq!(code, 0, "{strategy}: {err}");
        let plan: Value =
            serde_json::from_str(&std::fs::read_to_string(&plan_path).unwrap()).unwrap();
        assert_eq!(
            plan["feasible"],
            json!(true),
            "{strategy}: {}",
            plan["violations"]
        );
        let carriage = json!({"samples": {"zeta": plan["zeta"], "zeta_dot": plan["zeta_dot"], "zeta_ddot": plan["zeta_ddot"]}});
        let cpath = dir.path().join(format!("{strategy}.carriage.json"));
        std::fs::write(&cpath, carriage.to_string()).unwrap();
        let (code, out, err) = run(&[
            "evaluate",
            "--robot",
            robot.to_str().unwrap(),
            "--task",
            task.to_str().unwrap(),
            "--carriage",
            cpath.to_str().unwrap(),
        ]);
        assert_eq!(code, 0, "{strategy} evaluate: {err}");
        let ev: Value = serde_json::from_str(&out).unwrap();
        assert_eq!(ev["strategy"], json!("evaluation"));
        assert_eq!(ev["feasible"], json!(true));
        let (c1, c2) = (plan["cost"].as_f64().unwrap(), ev["cost"].as_f64().unwrap());
        assert!(
            close(c1, c2),
            "{strategy}: plan cost {c1}, re-evaluated {c2}"
        );
        for key in ["current", "current_rotor", "torque"] {
            let a = plan[key].as_array().unwrap();
            let b = ev[key].as_array().unwrap();
            assert_eq!(a.len(), 261);
            for (ra, rb) in a.iter().zip(b) {
                for (x, y) in ra.as_array().unwrap().iter().zip(rb.as_array().unwrap()) {
                    assert!(
                        close(x.as_f64().unwrap(), y.as_f64().unwrap()),
                        "{strategy} {key}: {x} vs {y}"
                    );
                }
            }
        }
        eprintln!(
            "{strategy}: cost {c1:.6} reproduced, max currents {}",
            plan["summary"]["max_current"]
        );
    }
}

#[test]
fn non_redundant_default_task_is_infeasible() {
    let (robot, task) = default_files();
    let (code, out, err) = run(&[
        "plan",
        "--robot",
        robot.to_str().unwrap(),
        "--task",
        task.to_str().unwrap(),
        "--strategy",
        "non_redundant",
    ]);
    assert_eq!(code, 0, "{err}");
    let plan: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(plan["feasible"], json!(false));
    assert!(plan["violations"]
        .as_array()
        .unwrap()
        .iter()
        .any(|v| v["kind"] == "parallel_singularity"));
    assert!(plan["cost"].is_null());
    assert!(!out.contains("NaN"));
}

#[test]
fn bad_input_exits_2_naming_file_and_field() {
    let (_, task) = default_files();
    let dir = tempfile::tempdir().unwrap();
    let mut robot: Value = serde_json::from_str(redres_model::robot::DEFAULT_ROBOT_JSON).unwrap();
    robot["chains"][1]["l2"] = json!(-0.1);
    let rpath = dir.path().join("bad-robot.json");
    std::fs::write(&rpath, robot.to_string()).unwrap();
    let (code, out, err) = run(&[
        "plan",
        "--robot",
        rpath.to_str().unwrap(),
        "--task",
        task.to_str().unwrap(),
        "--strategy",
        "local",
    ]);
    assert_eq!(code, 2, "stdout {out} stderr {err}");
    assert!(
        err.contains("bad-robot.json") && err.contains("chains[1].l2"),
        "{err}"
    );
    let (code, _, err) = run(&[
        "plan",
        "--task",
        task.to_str().unwrap(),
        "--strategy",
        "sideways",
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("strategy"), "{err}");
}
