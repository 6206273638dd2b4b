//! The `redres plan` / `redres evaluate` contract, driven through the real binary: exit 0 with a
//! plan, exit 2 on bad input with a message naming the file and the field, for every kind of bad
//! file (unknown field, wrong type, invalid value, missing file, malformed JSON) of each of the
//! four documents.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use redres_model::robot::{DEFAULT_ROBOT_JSON, DEFAULT_TASK_JSON};
use serde_json::{json, Value};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_redres"))
}

struct Dir(tempfile::TempDir);

impl Dir {
    fn new() -> Dir {
        Dir(tempfile::tempdir().unwrap())
    }
    fn write(&self, name: &str, text: &str) -> PathBuf {
        let p = self.0.path().join(name);
        std::fs::write(&p, text).unwrap();
        p
    }
    fn json(&self, name: &str, v: &Value) -> PathBuf {
        self.write(name, &serde_json::to_string_pretty(v).unwrap())
    }
    fn path(&self, name: &str) -> PathBuf {
        self.0.path().join(name)
    }
}

fn robot() -> Value {
    serde_json::from_str(DEFAULT_ROBOT_JSON).unwrap()
}

fn task() -> Value {
    serde_json::from_str(DEFAULT_TASK_JSON).unwrap()
}

fn short_task() -> Value {
    json!({"sample_period": 0.01, "waypoints": [
        {"t": 0.0, "pose": [0.08, 0.0, 0.0]}, {"t": 0.2, "pose": [0.08, -0.02, 0.01]}]})
}

fn carriage() -> Value {
    json!({"quintic": {"initial": [0.0, 0.0, 0.0], "final": [0.0, 0.0, 0.0]}})
}

fn run(args: &[&std::ffi::OsStr]) -> Output {
    bin().args(args).output().unwrap()
}

fn evaluate(
    d: &Dir,
    robot: &Path,
    task: &Path,
    carriage: &Path,
    settings: Option<&Path>,
) -> Output {
    let mut c = bin();
    c.arg("evaluate")
        .arg("--robot")
        .arg(robot)
        .arg("--task")
        .arg(task)
        .arg("--carriage")
        .arg(carriage)
        .arg("--out")
        .arg(d.path("out.json"));
    if let Some(s) = settings {
        c.arg("--settings").arg(s);
    }
    c.output().unwrap()
}

/// Exit 2, and stderr names the file and (when given) the field.
fn assert_bad(out: &Output, file: &Path, field: Option<&str>) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "stderr: {err}");
    let fname = file.display().to_string();
    assert!(err.contains(&fname), "stderr should name {fname}: {err}");
    if let Some(f) = field {
        assert!(
            err.contains(&format!("{fname}: {f}")),
            "stderr should name field {f}: {err}"
        );
    }
    assert!(!err.contains("panicked"), "{err}");
}

fn set(v: &mut Value, path: &[&str], x: Value) {
    let mut cur = v;
    for (i, k) in path.iter().enumerate() {
        let next = match k.parse::<usize>() {
            Ok(n) => &mut cur[n],
            Err(_) => &mut cur[*k],
        };
        if i == path.len() - 1 {
            *next = x;
            return;
        }
        cur = next;
    }
}

/// Each kind of bad file, for one document role. `good` files for the others.
fn bad_cases(role: &str) -> Vec<(String, Value, Option<&'static str>)> {
    match role {
        "robot" => {
            let mut unknown = robot();
            unknown["bogus"] = json!(1);
            let mut wrong = robot();
            set(&mut wrong, &["chains", "1", "l2"], json!("long"));
            let mut invalid = robot();
            set(&mut invalid, &["chains", "1", "l2"], json!(-0.1));
            let mut nested_unknown = robot();
            set(
                &mut nested_unknown,
                &["chains", "0", "link1", "colour"],
                json!("red"),
            );
            vec![
                ("unknown".into(), unknown, Some("bogus")),
                (
                    "nested_unknown".into(),
                    nested_unknown,
                    Some("chains[0].link1.colour"),
                ),
                ("wrong_type".into(), wrong, Some("chains[1].l2")),
                ("invalid".into(), invalid, Some("chains[1].l2")),
            ]
        }
        "task" => {
            let mut unknown = short_task();
            unknown["speed"] = json!(2);
            let mut wrong = short_task();
            wrong["sample_period"] = json!("fast");
            let mut invalid = short_task();
            invalid["sample_period"] = json!(-0.01);
            vec![
                ("unknown".into(), unknown, Some("speed")),
                ("wrong_type".into(), wrong, Some("sample_period")),
                ("invalid".into(), invalid, Some("sample_period")),
            ]
        }
        "settings" => vec![
            (
                "unknown".into(),
                json!({"weights": {"c7": 1.0}}),
                Some("weights.c7"),
            ),
            ("wrong_type".into(), json!({"c_h": "high"}), Some("c_h")),
            ("invalid".into(), json!({"c_h": -1.0}), Some("c_h")),
            (
                "invalid_weight".into(),
                json!({"weights": {"c2": -0.5}}),
                Some("weights.c2"),
            ),
        ],
        "carriage" => vec![
            (
                "unknown".into(),
                json!({"quintic": {"initial": [0, 0, 0], "final": [0, 0, 0], "speed": 1}}),
                Some("quintic.speed"),
            ),
            (
                "wrong_type".into(),
                json!({"quintic": {"initial": "zero", "final": [0, 0, 0]}}),
                Some("quintic.initial"),
            ),
            (
                "invalid".into(),
                json!({"samples": {"zeta": [[0, 0, 0]], "zeta_dot": [[0, 0, 0]], "zeta_ddot": [[0, 0, 0]]}}),
                Some("samples.zeta"),
            ),
        ],
        _ => unreachable!(),
    }
}

fn run_role(role: &str, file: &Path) -> Output {
    let d = Dir::new();
    let r = if role == "robot" {
        file.to_path_buf()
    } else {
        d.json("robot.json", &robot())
    };
    let t = if role == "task" {
        file.to_path_buf()
    } else {
        d.json("task.json", &short_task())
    };
    let c = if role == "carriage" {
        file.to_path_buf()
    } else {
        d.json("carriage.json", &carriage())
    };
    let s = if role == "settings" {
        Some(file.to_path_buf())
    } else {
        None
    };
    evaluate(&d, &r, &t, &c, s.as_deref())
}

fn check_role(role: &str) {
    let d = Dir::new();
    for (name, doc, field) in bad_cases(role) {
        let f = d.json(&format!("{role}_{name}.json"), &doc);
        assert_bad(&run_role(role, &f), &f, field);
    }
    let malformed = d.write(&format!("{role}_malformed.json"), "{ , \"x\": ");
    let out = run_role(role, &malformed);
    assert_bad(&out, &malformed, None);
    assert!(String::from_utf8_lossy(&out.stderr).contains("malformed JSON"));
    let missing = d.path(&format!("{role}_missing.json"));
    let out = run_role(role, &missing);
    assert_bad(&out, &missing, None);
    assert!(String::from_utf8_lossy(&out.stderr).contains("cannot read"));
}

#[test]
fn bad_robot_files_exit_2_naming_file_and_field() {
    check_role("robot");
}

#[test]
fn bad_task_files_exit_2_naming_file_and_field() {
    check_role("task");
}

#[test]
fn bad_settings_files_exit_2_naming_file_and_field() {
    check_role("settings");
}

#[test]
fn bad_carriage_files_exit_2_naming_file_and_field() {
    check_role("carriage");
}

#[test]
fn invalid_robot_message_has_the_contract_shape() {
    let d = Dir::new();
    let mut r = robot();
    set(&mut r, &["chains", "1", "l2"], json!(-0.1));
    let f = d.json("robot.json", &r);
    let t = d.json("task.json", &short_task());
    let out = run(&[
        "plan".as_ref(),
        "--robot".as_ref(),
        f.as_os_str(),
        "--task".as_ref(),
        t.as_os_str(),
        "--strategy".as_ref(),
        "local".as_ref(),
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        err.contains(&format!(
            "{}: chains[1].l2: must be > 0 (got -0.1)",
            f.display()
        )),
        "{err}"
    );
}

#[test]
fn plan_bad_input_also_exits_2() {
    let d = Dir::new();
    let t = d.json("task.json", &short_task());
    let bad_settings = d.json("s.json", &json!({"weights": {"c9": 1}}));
    let out = run(&[
        "plan".as_ref(),
        "--task".as_ref(),
        t.as_os_str(),
        "--strategy".as_ref(),
        "local".as_ref(),
        "--settings".as_ref(),
        bad_settings.as_os_str(),
    ]);
    assert_bad(&out, &bad_settings, Some("weights.c9"));
    let out = run(&[
        "plan".as_ref(),
        "--task".as_ref(),
        t.as_os_str(),
        "--strategy".as_ref(),
        "sideways".as_ref(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("unknown strategy"));
    let missing = d.path("nope.json");
    let out = run(&[
        "plan".as_ref(),
        "--task".as_ref(),
        missing.as_os_str(),
        "--strategy".as_ref(),
        "local".as_ref(),
    ]);
    assert_bad(&out, &missing, None);
}

#[test]
fn usage_errors_exit_2() {
    let out = run(&["plan".as_ref()]);
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn evaluate_writes_a_plan_and_exits_0() {
    let d = Dir::new();
    let r = d.json("robot.json", &robot());
    let t = d.json("task.json", &task());
    let c = d.json("carriage.json", &carriage());
    let out = evaluate(&d, &r, &t, &c, None);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let plan: Value =
        serde_json::from_str(&std::fs::read_to_string(d.path("out.json")).unwrap()).unwrap();
    assert_eq!(plan["strategy"], "evaluation");
    assert_eq!(plan["t"].as_array().unwrap().len(), 261);
}

#[test]
fn plan_prints_to_stdout_without_out_and_defaults_the_robot() {
    let d = Dir::new();
    let t = d.json("task.json", &short_task());
    let out = run(&[
        "plan".as_ref(),
        "--task".as_ref(),
        t.as_os_str(),
        "--strategy".as_ref(),
        "non_redundant".as_ref(),
    ]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let plan: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(plan["strategy"], "non_redundant");
    assert!(plan["feasible"].is_boolean());
}

fn ok(out: &Output) {
    assert_eq!(
        out.status.code(),
        Some(0),
        "stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// `evaluate` of the quintic carriage on the short task, with extra arguments.
fn evaluate_with(d: &Dir, extra: &[&str]) -> Output {
    let r = d.json("robot.json", &robot());
    let t = d.json("task.json", &short_task());
    let c = d.json(
        "carriage.json",
        &json!({"quintic": {"initial": [0.01, -0.02, 0.0], "final": [0.03, 0.0, -0.01]}}),
    );
    let mut cmd = bin();
    cmd.arg("evaluate")
        .arg("--robot")
        .arg(&r)
        .arg("--task")
        .arg(&t)
        .arg("--carriage")
        .arg(&c)
        .args(extra);
    cmd.output().unwrap()
}

#[test]
fn an_out_path_that_cannot_be_written_exits_2_naming_it() {
    let d = Dir::new();
    let bad = d.path("no-such-dir").join("plan.json");
    let bad_s = bad.display().to_string();
    for extra in [
        vec!["--out", &bad_s],
        vec!["--out", &bad_s, "--format", "csv"],
    ] {
        let out = evaluate_with(&d, &extra);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert!(err.contains(&format!("{bad_s}: cannot write")), "{err}");
        assert!(!err.contains("internal error"), "{err}");
    }
    // a directory is not a writable file either
    let dir_s = d.0.path().display().to_string();
    let t = d.json("task.json", &short_task());
    let out = run(&[
        "plan".as_ref(),
        "--task".as_ref(),
        t.as_os_str(),
        "--strategy".as_ref(),
        "non_redundant".as_ref(),
        "--out".as_ref(),
        dir_s.as_ref(),
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains(&dir_s), "{err}");
}

/// The plan JSON and the same plan as CSV, from two runs of one deterministic evaluation.
fn json_and_csv(d: &Dir) -> (Value, Vec<String>, Vec<Vec<String>>) {
    let out = evaluate_with(d, &[]);
    ok(&out);
    let plan: Value = serde_json::from_slice(&out.stdout).unwrap();
    let csv_path = d.path("plan.csv");
    let out = evaluate_with(d, &["--format", "csv", "--out", csv_path.to_str().unwrap()]);
    ok(&out);
    let text = std::fs::read_to_string(&csv_path).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect();
    (plan, header, rows)
}

#[test]
fn csv_has_a_row_per_sample_units_in_every_header_and_the_plans_numbers() {
    let d = Dir::new();
    let (plan, header, rows) = json_and_csv(&d);
    let n = plan["t"].as_array().unwrap().len();
    assert_eq!(rows.len(), n);
    assert!(rows.iter().all(|r| r.len() == header.len()));
    assert_eq!(header[0], "sample");
    for h in &header[1..] {
        assert!(
            h.ends_with(']') && h.contains(" ["),
            "header without a unit: {h}"
        );
    }
    let col = |name: &str| {
        header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("no column {name} in {header:?}"))
    };
    let num = |s: &str| s.parse::<f64>().unwrap();
    // every per-sample array of the JSON, column by column (6 inputs: θ1..θ3, ζ1..ζ3)
    // (column, JSON array of the plan, column index in its rows or None for a flat array)
    let checks: [(&str, &str, Option<usize>); 12] = [
        ("t [s]", "t", None),
        ("y [m]", "pose", Some(1)),
        ("alpha_ddot [rad/s^2]", "pose_ddot", Some(2)),
        ("theta2 [rad]", "theta", Some(1)),
        ("zeta3_dot [m/s]", "zeta_dot", Some(2)),
        ("zeta1_ddot [m/s^2]", "zeta_ddot", Some(0)),
        ("beta3 [rad]", "beta", Some(2)),
        ("torque_zeta2 [N*m]", "torque", Some(4)),
        ("current_theta1 [A]", "current", Some(0)),
        ("current_rotor_zeta3 [A]", "current_rotor", Some(5)),
        ("phi1 [1]", "metrics/phi1", None),
        ("det_a [m^4]", "metrics/det_a", None),
    ];
    let want = |path: &str, k: usize, i: Option<usize>| {
        let ptr = match i {
            Some(i) => format!("/{path}/{k}/{i}"),
            None => format!("/{path}/{k}"),
        };
        plan.pointer(&ptr).and_then(Value::as_f64).unwrap()
    };
    for (name, path, i) in checks {
        let c = col(name);
        for (k, row) in rows.iter().enumerate() {
            assert_eq!(num(&row[c]), want(path, k, i), "{name} at sample {k}");
        }
    }
    assert_eq!(
        header.len(),
        1 + 1 + 9 + 18 + 3 + 18 + 7,
        "sample, t, pose×3, θ/ζ ×3 each, β, torque/current/rotor ×6, metrics: {header:?}"
    );
}

#[test]
fn csv_leaves_undefined_values_empty() {
    // the 3RRR on the default task: carriages locked, 3 inputs; reaches a singularity (cost −∞)
    let d = Dir::new();
    let t = d.json("task.json", &short_task());
    let out = run(&[
        "plan".as_ref(),
        "--task".as_ref(),
        t.as_os_str(),
        "--strategy".as_ref(),
        "non_redundant".as_ref(),
        "--format".as_ref(),
        "csv".as_ref(),
    ]);
    ok(&out);
    let text = String::from_utf8(out.stdout).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    assert!(header.contains(&"current_theta3 [A]"));
    assert!(!header.iter().any(|h| h.starts_with("current_zeta")));
    assert!(!text.contains("NaN") && !text.contains("null"));
}

#[test]
fn summary_prints_a_short_table_with_the_plans_peak_currents() {
    let d = Dir::new();
    let out = evaluate_with(&d, &[]);
    ok(&out);
    let plan: Value = serde_json::from_slice(&out.stdout).unwrap();
    let out = evaluate_with(&d, &["--summary"]);
    ok(&out);
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.lines().count() < 30, "{text}");
    assert!(text.contains("strategy   evaluation"), "{text}");
    let feasible = if plan["feasible"].as_bool().unwrap() {
        "feasible   yes"
    } else {
        "feasible   NO"
    };
    assert!(text.contains(feasible), "{text}");
    let row = |title: &str| -> Vec<f64> {
        let line = text
            .lines()
            .find(|l| l.starts_with(title))
            .unwrap_or_else(|| panic!("no row {title}: {text}"));
        line[title.len()..]
            .split_whitespace()
            .map(|x| x.parse().unwrap())
            .collect()
    };
    let header: Vec<&str> = text
        .lines()
        .find(|l| l.starts_with("input"))
        .unwrap()
        .split_whitespace()
        .collect();
    assert_eq!(
        header,
        ["input", "theta1", "theta2", "theta3", "zeta1", "zeta2", "zeta3"]
    );
    // the table's peak per input is max |mechanism + rotor| over the samples of the JSON arrays
    let peaks = row("max |current| (A)");
    assert_eq!(peaks.len(), 6);
    for (j, p) in peaks.iter().enumerate() {
        let want = (0..plan["t"].as_array().unwrap().len())
            .map(|k| {
                (plan["current"][k][j].as_f64().unwrap()
                    + plan["current_rotor"][k][j].as_f64().unwrap())
                .abs()
            })
            .fold(0.0, f64::max);
        assert!(
            (p - want).abs() <= 0.0005 + 1e-12,
            "input {j}: {p} vs {want}"
        );
    }
    assert_eq!(row("  peak limit (A)"), vec![10.0; 6]);
    assert_eq!(row("  continuous limit (A)"), vec![5.0; 6]);
    // with --out the plan is written too, the summary still printed
    let p = d.path("p.json");
    let out = evaluate_with(&d, &["--summary", "--out", p.to_str().unwrap()]);
    ok(&out);
    assert!(String::from_utf8_lossy(&out.stdout).contains("max |current| (A)"));
    let mut written: Value = serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
    // the same plan (the solver's wall time aside, which differs between runs)
    let mut plan = plan;
    written["solver"]["wall_time_s"] = json!(0);
    plan["solver"]["wall_time_s"] = json!(0);
    assert!(written == plan, "--summary --out wrote another plan");
}

/// `redres token new` → (token, the config lines it printed).
fn token_new(args: &[&str]) -> (String, String) {
    let out = bin().args(["token", "new"]).args(args).output().unwrap();
    ok(&out);
    let text = String::from_utf8(out.stdout).unwrap();
    let (first, rest) = text.split_once('\n').unwrap();
    let token = first.strip_prefix("token: ").expect(first).to_string();
    (token, rest.to_string())
}

/// A `redres serve` child on a free port, killed on drop.
struct Serve(std::process::Child, String);

impl Drop for Serve {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn serve_with_config(d: &Dir, config: &Path) -> Serve {
    use std::io::BufRead;
    let mut child = bin()
        .args(["serve", "--bind", "127.0.0.1:0", "--data-dir"])
        .arg(d.path("data"))
        .arg("--config")
        .arg(config)
        .env_remove("REDRES_TOKENS")
        .env_remove("REDRES_CONFIG")
        .env("REDRES_WORKERS", "1")
        .env("RUST_LOG", "warn")
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut line = String::new();
    std::io::BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    let base = line
        .trim()
        .strip_prefix("listening on ")
        .unwrap_or_else(|| panic!("unexpected first line {line:?}"))
        .to_string();
    Serve(child, base)
}

fn whoami(base: &str, token: &str) -> (u16, Value) {
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap();
    rt.block_on(async {
        let r = reqwest::Client::new()
            .get(format!("{base}/v1/whoami"))
            .bearer_auth(token)
            .send()
            .await
            .unwrap();
        let status = r.status().as_u16();
        (status, r.json().await.unwrap_or(Value::Null))
    })
}

#[test]
fn token_new_authenticates_against_a_service_started_with_its_config_lines() {
    let d = Dir::new();
    let (token, lines) = token_new(&["--role", "planner", "--name", "lab-planner"]);
    assert!(token.starts_with("rr_") && token.len() == 67, "{token}");
    assert!(
        !lines.contains(&token),
        "the config lines must not hold the token"
    );
    // the printed lines, verbatim, are the whole config
    let cfg = d.write("service.toml", &lines);
    // a second token, appended by the command itself to the same file
    let out = bin()
        .args(["token", "new", "--role", "approver", "--append"])
        .arg(&cfg)
        .output()
        .unwrap();
    ok(&out);
    let approver = String::from_utf8(out.stdout).unwrap().trim().to_string();
    assert!(approver.starts_with("rr_") && approver != token);
    let s = serve_with_config(&d, &cfg);
    let (status, body) = whoami(&s.1, &token);
    assert_eq!(status, 200, "{body}");
    assert_eq!(body["subject"], "lab-planner");
    assert_eq!(body["role"], "planner");
    let (status, body) = whoami(&s.1, &approver);
    assert_eq!(status, 200, "{body}");
    assert_eq!(body["role"], "approver");
    assert!(body["subject"].as_str().unwrap().starts_with("approver-"));
    let (status, _) = whoami(&s.1, &new_random_like(&token));
    assert_eq!(status, 401);
}

/// A token of the same shape that was never configured.
fn new_random_like(token: &str) -> String {
    let mut t: Vec<char> = token.chars().collect();
    let last = t.len() - 1;
    t[last] = if t[last] == '0' { '1' } else { '0' };
    t.into_iter().collect()
}

#[test]
fn token_new_makes_a_fresh_token_each_time_and_rejects_bad_flags() {
    let (a, _) = token_new(&["--role", "reader"]);
    let (b, lines) = token_new(&["--role", "reader"]);
    assert_ne!(a, b);
    assert!(lines.contains("role = \"reader\""), "{lines}");
    let out = bin()
        .args(["token", "new", "--role", "boss"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--role: unknown role \"boss\""));
    // --append to a file that is not a valid config leaves it unchanged, exit 2 naming it
    let d = Dir::new();
    let cfg = d.write("bad.toml", "queue_capacty = 5\n");
    let out = bin()
        .args(["token", "new", "--role", "planner", "--append"])
        .arg(&cfg)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains(&cfg.display().to_string()), "{err}");
    assert_eq!(
        std::fs::read_to_string(&cfg).unwrap(),
        "queue_capacty = 5\n"
    );
    // --append to a file that does not exist yet creates it with just the entry
    let fresh = d.path("fresh.toml");
    let out = bin()
        .args([
            "token", "new", "--role", "agent", "--name", "rig-1", "--append",
        ])
        .arg(&fresh)
        .output()
        .unwrap();
    ok(&out);
    let text = std::fs::read_to_string(&fresh).unwrap();
    assert!(
        text.starts_with("[[tokens]]\nname = \"rig-1\"\nrole = \"agent\"\nsha256 = \""),
        "{text}"
    );
}

/// The README's `evaluate` example: the shipped carriage file on the shipped default task gives a
/// feasible plan.
#[test]
fn the_example_carriage_file_evaluates_on_the_default_task() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let out = bin()
        .arg("evaluate")
        .arg("--task")
        .arg(root.join("model/data/task.default.json"))
        .arg("--carriage")
        .arg(root.join("model/data/carriage.example.json"))
        .output()
        .unwrap();
    ok(&out);
    let plan: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(plan["strategy"], "evaluation");
    assert_eq!(plan["feasible"], true, "{}", plan["violations"]);
    assert_eq!(plan["zeta"][0], json!([-0.065, -0.22, -0.11]));
}

/// `redres excitation` then `redres evaluate` of what it wrote, then `redres identify` of a
/// record of a "true" robot along that motion, as a lab script would chain them: the calibrated
/// robot is written, the summary printed, and bad input is exit status 2 naming the flag or field.
#[test]
fn excitation_evaluate_and_identify_chain_on_the_command_line() {
    let d = Dir::new();
    let (t, c) = (d.path("exc-task.json"), d.path("exc-carriage.json"));
    let out = bin()
        .args(["excitation", "--task-out"])
        .arg(&t)
        .arg("--carriage-out")
        .arg(&c)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stdout).contains("regressor condition number"));
    let out = bin()
        .args(["evaluate", "--task"])
        .arg(&t)
        .arg("--carriage")
        .arg(&c)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let plan: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(plan["feasible"], true);
    let bad = bin()
        .args(["excitation", "--center", "0.08,-0.08", "--task-out"])
        .arg(&t)
        .arg("--carriage-out")
        .arg(&c)
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--center"));
    // a record of the true robot (friction on every actuator) along the excitation
    let truth = redres_model::Robot::from_spec(redres_model::suite::calibration_truth(
        redres_model::Robot::default_prototype().spec(),
    ))
    .unwrap();
    let task = redres_model::Task::from_json(&std::fs::read_to_string(&t).unwrap()).unwrap();
    let spec: redres_model::CarriageSpec =
        serde_json::from_str(&std::fs::read_to_string(&c).unwrap()).unwrap();
    let car = redres_model::Carriage::from_spec(&spec, &task).unwrap();
    let rec = redres_model::identify::ideal_record(&truth, &task, &car, "r").unwrap();
    let samples: Vec<Value> = rec
        .channels
        .iter()
        .map(|c| json!({"input": c.input, "t": c.t, "position": c.position, "current": c.current}))
        .collect();
    let record = d.json("record.json", &json!({"id": "exc-1", "samples": samples}));
    let (cal, report) = (d.path("calibrated.json"), d.path("report.json"));
    let out = bin()
        .args(["identify", "--inertial", "--record"])
        .arg(&record)
        .arg("--out")
        .arg(&cal)
        .arg("--report")
        .arg(&report)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let summary = String::from_utf8_lossy(&out.stdout);
    assert!(summary.contains("regressor condition number"), "{summary}");
    let robot = redres_model::Robot::from_json(&std::fs::read_to_string(&cal).unwrap()).unwrap();
    for j in 0..6 {
        let (got, want) = (robot.actuator(j).coulomb, truth.actuator(j).coulomb);
        assert!(
            (got - want).abs() <= 0.05 * want,
            "input {}: {got} vs {want}",
            j + 1
        );
    }
    let rep: Value = serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    assert_eq!(rep["records"][0]["name"], "exc-1");
    // a record without currents: exit 2, naming the record's field
    let mut v: Value = serde_json::from_str(&std::fs::read_to_string(&record).unwrap()).unwrap();
    v["samples"][2].as_object_mut().unwrap().remove("current");
    let broken = d.json("broken.json", &v);
    let out = bin()
        .args(["identify", "--record"])
        .arg(&broken)
        .arg("--out")
        .arg(&cal)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("broken.json") && err.contains("current"),
        "{err}"
    );
}
