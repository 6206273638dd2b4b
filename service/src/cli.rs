//! The `redres` command line: `plan`, `evaluate`, `serve`, `openapi`, `token new`.
//!
//! Why it exists: lab scripts and checks need the planning core without a server, with the same
//! JSON shapes as the HTTP API and a clear contract: exit 0 with a plan (feasible or not), exit 2
//! on a user error (bad input naming the file and the field, an output path that cannot be
//! written, naming the path), exit 1 on internal failure. Plans can also be written as CSV (one
//! row per sample, units in the column names: `model/docs/MODEL.md` and
//! `service/docs/INTERFACE.md` describe every column) or summarised as a short human table, and
//! `token new` makes the bearer tokens `redres serve` accepts (`service/docs/INTERFACE.md`,
//! "Tokens").

use std::io::Write;
use std::path::{Path, PathBuf};

use clap::{Args, Parser, Subcommand, ValueEnum};
use rand::rngs::OsRng;
use rand::RngCore;
use redres_model::excitation::{excitation, ExcitationOptions};
use redres_model::identify::{identify, Identification, IdentifyOptions, Recording};
use redres_model::{evaluate, plan, ModelError, Plan, Robot, SolveControl, Strategy};
use serde::Serialize;

use crate::auth::Role;
use crate::input::{self, InputError};
use redres_api::canon::sha256_hex;

/// Exit status: a plan was computed (feasible or not).
pub const EXIT_OK: i32 = 0;
/// Exit status: internal failure.
pub const EXIT_INTERNAL: i32 = 1;
/// Exit status: bad input.
pub const EXIT_BAD_INPUT: i32 = 2;

/// Redundancy-resolution planner for a kinematically redundant planar 3PRRR robot.
#[derive(Debug, Parser)]
#[command(name = "redres", version, about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Plan a carriage trajectory for a task with a strategy.
    Plan {
        /// Robot description (JSON); default: the prototype.
        #[arg(long)]
        robot: Option<PathBuf>,
        /// Task (JSON).
        #[arg(long)]
        task: PathBuf,
        /// non_redundant | direct_global | local | two_stage | auto (the best of the four) |
        /// excitation (carriages that excite the parameters, for identification).
        #[arg(long)]
        strategy: String,
        /// Settings (JSON); default: the paper's weights (model/docs/MODEL.md §8).
        #[arg(long)]
        settings: Option<PathBuf>,
        /// Where and how to write the plan.
        #[command(flatten)]
        output: OutputArgs,
    },
    /// Evaluate a given carriage trajectory on a task.
    Evaluate {
        /// Robot description (JSON); default: the prototype.
        #[arg(long)]
        robot: Option<PathBuf>,
        /// Task (JSON).
        #[arg(long)]
        task: PathBuf,
        /// Carriage trajectory (JSON).
        #[arg(long)]
        carriage: PathBuf,
        /// Settings (JSON); default: the paper's weights (model/docs/MODEL.md §8).
        #[arg(long)]
        settings: Option<PathBuf>,
        /// Where and how to write the plan.
        #[command(flatten)]
        output: OutputArgs,
    },
    /// Fit the robot's friction (and, with --inertial, its identifiable inertial parameters)
    /// to execution records; write the calibrated robot (model/docs/MODEL.md §11).
    Identify {
        /// Robot description the records were planned with (JSON); default: the prototype.
        #[arg(long)]
        robot: Option<PathBuf>,
        /// An execution record to fit (JSON, as `GET /v1/jobs/{id}/executions` returns it: one
        /// record or an array of them); repeatable.
        #[arg(long, required = true)]
        record: Vec<PathBuf>,
        /// A record the fit does not see, to check the prediction on; repeatable.
        #[arg(long)]
        check: Vec<PathBuf>,
        /// Also fit the inertial base parameters.
        #[arg(long)]
        inertial: bool,
        /// Width of the window that differentiates the positions (s).
        #[arg(long, default_value_t = 0.4)]
        window: f64,
        /// Where to write the calibrated robot (JSON).
        #[arg(long)]
        out: PathBuf,
        /// Where to write the whole report (JSON: estimates, standard errors, condition
        /// number, identifiability, residuals); a summary goes to stdout either way.
        #[arg(long)]
        report: Option<PathBuf>,
    },
    /// Design an excitation motion for identification: a task and its carriage motion that
    /// excite every friction and inertial base parameter within every limit, at rest at both
    /// ends. Plan it with `redres evaluate --task T --carriage C` (or `POST /v1/evaluate`).
    Excitation {
        /// Robot description (JSON); default: the prototype.
        #[arg(long)]
        robot: Option<PathBuf>,
        /// Settings (JSON) whose limits the motion keeps; default: the defaults.
        #[arg(long)]
        settings: Option<PathBuf>,
        /// Centre pose x,y,α (m, m, rad).
        #[arg(long, default_value = "0.08,-0.08,0.05", value_delimiter = ',')]
        center: Vec<f64>,
        /// Duration (s).
        #[arg(long, default_value_t = 3.0)]
        duration: f64,
        /// Seed of the candidates.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Where to write the task (JSON).
        #[arg(long)]
        task_out: PathBuf,
        /// Where to write the carriage trajectory (JSON).
        #[arg(long)]
        carriage_out: PathBuf,
    },
    /// Run the HTTP planning service.
    Serve {
        /// Address to listen on (default 127.0.0.1:8080; env REDRES_BIND).
        #[arg(long)]
        bind: Option<String>,
        /// Directory of the job store (default ./redres-data; env REDRES_DATA_DIR).
        #[arg(long)]
        data_dir: Option<PathBuf>,
        /// Service configuration (TOML; env REDRES_CONFIG).
        #[arg(long)]
        config: Option<PathBuf>,
        /// TLS certificate chain, PEM (env REDRES_TLS_CERT): serve HTTPS; re-read on SIGHUP.
        #[arg(long, requires = "tls_key")]
        tls_cert: Option<PathBuf>,
        /// Private key of --tls-cert, PEM (env REDRES_TLS_KEY).
        #[arg(long, requires = "tls_cert")]
        tls_key: Option<PathBuf>,
        /// Check the configuration (file, environment, flags, TLS files, the address free to
        /// bind) and exit: 0 when `serve` would start, else 2 with the reason on stderr.
        #[arg(long)]
        check: bool,
    },
    /// Print the OpenAPI document of the HTTP API.
    Openapi,
    /// Bearer tokens for `redres serve`.
    Token {
        /// What to do.
        #[command(subcommand)]
        command: TokenCommand,
    },
}

/// `redres token ...`.
#[derive(Debug, Subcommand)]
pub enum TokenCommand {
    /// Make a fresh random token (32 bytes from the operating system's CSPRNG) and print it with
    /// the `[[tokens]]` lines of the service's TOML config that hold its SHA-256.
    New {
        /// reader | planner | approver | agent | admin.
        #[arg(long)]
        role: String,
        /// Holder's name, recorded in approvals and executions (default: ROLE-<8 hex digits>).
        #[arg(long)]
        name: Option<String>,
        /// Append the `[[tokens]]` lines to this TOML config (created if absent; checked to load
        /// before it is written) and print only the token.
        #[arg(long)]
        append: Option<PathBuf>,
    },
}

/// Plan output format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ValueEnum)]
pub enum Format {
    /// The plan JSON (service/docs/INTERFACE.md, "Result: a plan").
    #[default]
    Json,
    /// One row per sample, one column per quantity, units in the header (`zeta1 [m]`).
    Csv,
}

/// Output options of `plan` and `evaluate`.
#[derive(Debug, Clone, Default, Args)]
pub struct OutputArgs {
    /// Write the plan here instead of standard output.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// json (default) or csv.
    #[arg(long, value_enum, default_value_t = Format::Json)]
    pub format: Format,
    /// Print a short human-readable summary (feasibility, cost, solver, peak currents against the
    /// drive limits) to standard output; the plan itself is then written only with --out.
    #[arg(long)]
    pub summary: bool,
}

/// A failure of a one-shot command.
#[derive(Debug)]
pub enum CliError {
    /// Exit 2.
    Input(InputError),
    /// Exit 1.
    Internal(String),
}

impl CliError {
    /// The process exit status.
    pub fn exit_code(&self) -> i32 {
        match self {
            CliError::Input(_) => EXIT_BAD_INPUT,
            CliError::Internal(_) => EXIT_INTERNAL,
        }
    }
}

impl std::fmt::Display for CliError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            CliError::Input(e) => write!(f, "{e}"),
            CliError::Internal(m) => write!(f, "internal error: {m}"),
        }
    }
}

impl From<InputError> for CliError {
    fn from(e: InputError) -> Self {
        CliError::Input(e)
    }
}

fn model_failure(e: ModelError, settings: Option<&Path>, carriage: Option<&Path>) -> CliError {
    match input::model_error_to_input(e, settings, carriage) {
        Ok(ie) => CliError::Input(ie),
        Err(e) => CliError::Internal(e.to_string()),
    }
}

fn write_text(text: &str, out: Option<&Path>) -> Result<(), CliError> {
    match out {
        // A path that cannot be written is the user's to fix: exit 2, naming it.
        Some(p) => std::fs::write(p, text).map_err(|e| {
            CliError::Input(InputError {
                file: p.display().to_string(),
                field: None,
                message: format!("cannot write: {e}"),
            })
        }),
        None => {
            let mut so = std::io::stdout().lock();
            so.write_all(text.as_bytes())
                .and_then(|_| so.flush())
                .map_err(|e| CliError::Internal(format!("cannot write standard output: {e}")))
        }
    }
}

fn write_plan(plan: &Plan, robot: &Robot, output: &OutputArgs) -> Result<(), CliError> {
    if output.summary {
        if output.out.is_some() {
            write_text(&plan_text(plan, output.format)?, output.out.as_deref())?;
        }
        return write_text(&summary_text(plan, robot), None);
    }
    write_text(&plan_text(plan, output.format)?, output.out.as_deref())
}

fn plan_text(plan: &Plan, format: Format) -> Result<String, CliError> {
    Ok(match format {
        Format::Json => {
            let mut text = serde_json::to_string_pretty(plan)
                .map_err(|e| CliError::Internal(e.to_string()))?;
            text.push('\n');
            text
        }
        Format::Csv => plan_csv(plan),
    })
}

use redres_api::plan_csv::input_label;
pub use redres_api::plan_csv::plan_csv;

fn fmt_num(v: f64, prec: usize) -> String {
    if v.is_nan() {
        "–".into()
    } else if v == f64::NEG_INFINITY {
        "−∞".into()
    } else {
        format!("{v:.prec$}")
    }
}

/// A short human-readable table of a plan: what a user checks before looking further.
pub fn summary_text(plan: &Plan, robot: &Robot) -> String {
    use std::fmt::Write as _;
    let mut s = String::new();
    let n = plan.t.len();
    let duration = plan.t.last().copied().unwrap_or(0.0);
    let names = |x: &Option<String>| x.clone().unwrap_or_else(|| "-".into());
    let _ = writeln!(
        s,
        "strategy   {}   robot {}   task {}",
        plan.strategy,
        names(&plan.robot_name),
        names(&plan.task_name)
    );
    let _ = writeln!(
        s,
        "samples    {n} (dt {} s, T {duration:.3} s)",
        plan.sample_period
    );
    let _ = writeln!(
        s,
        "feasible   {}",
        if plan.feasible {
            "yes".to_string()
        } else {
            format!("NO ({} violations)", plan.violations.len())
        }
    );
    let r = &plan.solver;
    let _ = writeln!(
        s,
        "solver     {} after {} iterations, {} evaluations, {:.2} s",
        serde_json::to_value(r.status)
            .ok()
            .and_then(|v| v.as_str().map(str::to_string))
            .unwrap_or_default(),
        r.iterations,
        r.evaluations,
        r.wall_time_s
    );
    let m = &plan.summary;
    let _ = writeln!(
        s,
        "cost       {}   (means: phi1 {}  phi2 {}  phi3 {}  phi4 {}  phi5 {};  phi6 {} N*m)",
        fmt_num(plan.cost, 4),
        fmt_num(m.phi1, 3),
        fmt_num(m.phi2, 3),
        fmt_num(m.phi3, 3),
        fmt_num(m.phi4, 3),
        fmt_num(m.phi5, 4),
        fmt_num(m.phi6, 3)
    );
    let _ = writeln!(s, "max κ(A′)  {}", fmt_num(m.max_cond_a, 2));
    let ni = m.max_current.len();
    let act = |j: usize| {
        if j < 3 {
            &robot.chains[j].revolute
        } else {
            &robot.chains[j - 3].prismatic
        }
    };
    let _ = write!(s, "\n{:<22}", "input");
    for j in 0..ni {
        let _ = write!(s, "{:>9}", input_label(j));
    }
    s.push('\n');
    let row = |s: &mut String, title: &str, f: &dyn Fn(usize) -> String| {
        let _ = write!(s, "{title:<22}");
        for j in 0..ni {
            let _ = write!(s, "{:>9}", f(j));
        }
        s.push('\n');
    };
    row(&mut s, "max |current| (A)", &|j| {
        fmt_num(m.max_current[j], 3)
    });
    row(&mut s, "  peak limit (A)", &|j| {
        fmt_num(act(j).current_peak, 3)
    });
    row(&mut s, "rms current (A)", &|j| {
        fmt_num(m.rms_current.get(j).copied().unwrap_or(f64::NAN), 3)
    });
    row(&mut s, "  continuous limit (A)", &|j| {
        fmt_num(act(j).current_continuous, 3)
    });
    if !plan.violations.is_empty() {
        s.push_str("\nviolations\n");
        for v in plan.violations.iter().take(8) {
            let _ = writeln!(s, "  {}", v.message);
        }
        if plan.violations.len() > 8 {
            let _ = writeln!(s, "  ... and {} more", plan.violations.len() - 8);
        }
    }
    s
}

/// `redres plan`.
pub fn run_plan(
    robot: Option<&Path>,
    task: &Path,
    strategy: &str,
    settings: Option<&Path>,
    output: &OutputArgs,
) -> Result<(), CliError> {
    let strategy: Strategy = strategy.parse().map_err(|m: String| {
        CliError::Input(InputError {
            file: "--strategy".into(),
            field: None,
            message: m,
        })
    })?;
    let robot_v = input::load_robot(robot)?;
    let task_v = input::load_task(task)?;
    let settings_v = input::load_settings(settings)?;
    let ctl = SolveControl::new();
    let p = plan(&robot_v, &task_v, strategy, &settings_v, &ctl)
        .map_err(|e| model_failure(e, settings, None))?;
    write_plan(&p, &robot_v, output)
}

/// `redres evaluate`.
pub fn run_evaluate(
    robot: Option<&Path>,
    task: &Path,
    carriage: &Path,
    settings: Option<&Path>,
    output: &OutputArgs,
) -> Result<(), CliError> {
    let robot_v = input::load_robot(robot)?;
    let task_v = input::load_task(task)?;
    let carriage_v = input::load_carriage(carriage, &task_v)?;
    let settings_v = input::load_settings(settings)?;
    let p = evaluate(&robot_v, &task_v, &carriage_v, &settings_v)
        .map_err(|e| model_failure(e, settings, Some(carriage)))?;
    write_plan(&p, &robot_v, output)
}

/// One `[[tokens]]` entry of the service's TOML config (see `crate::auth::TokenConfig`).
#[derive(Serialize)]
struct TokenEntry<'a> {
    name: &'a str,
    role: &'a str,
    sha256: &'a str,
}

#[derive(Serialize)]
struct TokenFile<'a> {
    tokens: [TokenEntry<'a>; 1],
}

/// A fresh token: `rr_` and 32 bytes from the operating system's CSPRNG, as hex (67 chars).
pub fn new_token() -> String {
    let mut bytes = [0u8; 32];
    OsRng.fill_bytes(&mut bytes);
    format!("rr_{}", hex::encode(bytes))
}

/// The `[[tokens]]` TOML lines for `token` (name, role, SHA-256 of the token).
pub fn token_config_lines(name: &str, role: Role, token: &str) -> Result<String, CliError> {
    let digest = sha256_hex(token.as_bytes());
    toml::to_string(&TokenFile {
        tokens: [TokenEntry {
            name,
            role: role.as_str(),
            sha256: &digest,
        }],
    })
    .map_err(|e| CliError::Internal(e.to_string()))
}

fn bad_flag(flag: &str, message: String) -> CliError {
    CliError::Input(InputError {
        file: flag.into(),
        field: None,
        message,
    })
}

/// `redres token new`: print a fresh token and the config lines that hold its SHA-256, or append
/// those lines to `append` (which must still load as a service config) and print the token only.
pub fn run_token_new(
    role: &str,
    name: Option<&str>,
    append: Option<&Path>,
) -> Result<(), CliError> {
    let role: Role = role.parse().map_err(|m: String| bad_flag("--role", m))?;
    let token = new_token();
    let default_name;
    let name = match name {
        Some(n) => {
            let n = n.trim();
            if n.is_empty() || n.len() > 100 || n.chars().any(char::is_control) {
                return Err(bad_flag(
                    "--name",
                    format!("must be 1 to 100 printable characters (got {n:?})"),
                ));
            }
            n
        }
        None => {
            default_name = format!("{}-{}", role.as_str(), &sha256_hex(token.as_bytes())[..8]);
            &default_name
        }
    };
    let lines = token_config_lines(name, role, &token)?;
    match append {
        None => write_text(
            &format!(
                "token: {token}\n\
                 # The token above is shown once; give it to its holder (Authorization: Bearer TOKEN).\n\
                 # The service keeps only its SHA-256: append these lines to the TOML file given to\n\
                 # `redres serve --config FILE` (or use `redres token new --append FILE`).\n\
                 {lines}"
            ),
            None,
        ),
        Some(path) => {
            let file = path.display().to_string();
            let old = match std::fs::read_to_string(path) {
                Ok(t) => t,
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => String::new(),
                Err(e) => {
                    return Err(CliError::Input(InputError {
                        file,
                        field: None,
                        message: format!("cannot read: {e}"),
                    }))
                }
            };
            let sep = if old.is_empty() || old.ends_with('\n') {
                ""
            } else {
                "\n"
            };
            let new = if old.is_empty() {
                lines
            } else {
                format!("{old}{sep}\n{lines}")
            };
            // never leave a config the service would refuse
            let parsed: Result<crate::config::Config, String> =
                toml::from_str(&new).map_err(|e| e.to_string());
            if let Err(e) = parsed.and_then(|c| c.check().map_err(|e| e.to_string())) {
                return Err(CliError::Input(InputError {
                    file,
                    field: None,
                    message: format!("not a valid service config, left unchanged: {e}"),
                }));
            }
            write_text(&new, Some(path))?;
            eprintln!("redres: added token {name:?} ({}) to {file}", role.as_str());
            write_text(&format!("{token}\n"), None)
        }
    }
}

/// The records in one file: a stored execution record (`GET /v1/jobs/{id}/executions` item)
/// or an array of them, as identification's [`Recording`]s (each unnamed one named
/// `FILE#k`). The conversion is the service's (`domain::jobs::recordings`).
pub fn load_recordings(path: &Path) -> Result<Vec<Recording>, CliError> {
    let file = path.display().to_string();
    let bad = |field: Option<String>, message: String| {
        CliError::Input(InputError {
            file: file.clone(),
            field,
            message,
        })
    };
    let text = std::fs::read_to_string(path).map_err(|e| bad(None, e.to_string()))?;
    let v: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| bad(None, format!("not JSON: {e}")))?;
    let items = match v {
        serde_json::Value::Array(a) => a,
        other => vec![other],
    };
    let mut records: Vec<redres_api::IdentifyRecord> = items
        .into_iter()
        .enumerate()
        .map(|(k, item)| {
            serde_json::from_value(item).map_err(|e| {
                bad(
                    Some(format!("records[{k}]")),
                    format!("not an execution record: {e}"),
                )
            })
        })
        .collect::<Result<_, _>>()?;
    for (k, r) in records.iter_mut().enumerate() {
        r.id.get_or_insert_with(|| format!("{file}#{k}"));
    }
    crate::domain::jobs::recordings("records", &records).map_err(|e| match e {
        crate::domain::jobs::JobError::Invalid(f) => bad(Some(f.field), f.detail),
        other => CliError::Internal(other.to_string()),
    })
}

/// A one-screen summary of an identification.
pub fn identification_summary(id: &Identification) -> String {
    use std::fmt::Write as _;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "identified from {} rows, regressor condition number {:.1}",
        id.rows, id.condition_number
    );
    for e in &id.estimates {
        let _ = writeln!(
            s,
            "  {:<48} {:>12.5} ± {:<10.5} {}{}",
            e.name,
            e.estimate,
            e.std_error,
            e.unit,
            if e.poorly_excited {
                "  (poorly excited)"
            } else {
                ""
            }
        );
    }
    let _ = writeln!(
        s,
        "current RMS residual per input θ1 θ2 θ3 ζ1 ζ2 ζ3 (A), before → after"
    );
    for r in &id.records {
        let f = |v: &[f64]| {
            v.iter()
                .map(|x| format!("{x:.4}"))
                .collect::<Vec<_>>()
                .join(" ")
        };
        let _ = writeln!(
            s,
            "  {} ({}): {} → {}",
            r.name,
            if r.fitted { "fitted" } else { "check" },
            f(&r.rms_before),
            f(&r.rms_after)
        );
    }
    for n in &id.notes {
        let _ = writeln!(s, "note: {n}");
    }
    s
}

/// `redres identify`.
#[allow(clippy::too_many_arguments)]
pub fn run_identify(
    robot: Option<&Path>,
    records: &[PathBuf],
    check: &[PathBuf],
    inertial: bool,
    window: f64,
    out: &Path,
    report: Option<&Path>,
) -> Result<(), CliError> {
    let robot_v = input::load_robot(robot)?;
    let mut fit = Vec::new();
    for r in records {
        fit.extend(load_recordings(r)?);
    }
    let mut unseen = Vec::new();
    for r in check {
        unseen.extend(load_recordings(r)?);
    }
    let opts = IdentifyOptions { inertial, window };
    let id = identify(&robot_v, &fit, &unseen, &opts).map_err(|e| {
        CliError::Input(InputError {
            file: "--record".into(),
            field: e.path(),
            message: e.message(),
        })
    })?;
    let write = |path: &Path, text: String| {
        std::fs::write(path, text + "\n").map_err(|e| {
            CliError::Input(InputError {
                file: path.display().to_string(),
                field: None,
                message: format!("cannot write: {e}"),
            })
        })
    };
    write(
        out,
        serde_json::to_string_pretty(&id.robot).map_err(|e| CliError::Internal(e.to_string()))?,
    )?;
    if let Some(path) = report {
        write(
            path,
            serde_json::to_string_pretty(&id).map_err(|e| CliError::Internal(e.to_string()))?,
        )?;
    }
    print!("{}", identification_summary(&id));
    Ok(())
}

/// `redres excitation`.
#[allow(clippy::too_many_arguments)]
pub fn run_excitation(
    robot: Option<&Path>,
    settings: Option<&Path>,
    center: &[f64],
    duration: f64,
    seed: u64,
    task_out: &Path,
    carriage_out: &Path,
) -> Result<(), CliError> {
    let robot_v = input::load_robot(robot)?;
    let settings_v = input::load_settings(settings)?;
    let opts = ExcitationOptions {
        duration,
        seed,
        ..ExcitationOptions::default()
    };
    let &[x, y, a] = center else {
        return Err(bad_flag(
            "--center",
            format!("{center:?}: give three numbers x,y,α (m, m, rad)"),
        ));
    };
    let c = [x, y, a];
    let e = excitation(&robot_v, &settings_v, c, &opts).map_err(|e| {
        CliError::Input(InputError {
            file: "--center".into(),
            field: e.path(),
            message: e.message(),
        })
    })?;
    let carriage = serde_json::json!({"samples": {
        "zeta": e.carriage.zeta,
        "zeta_dot": e.carriage.zeta_dot,
        "zeta_ddot": e.carriage.zeta_ddot,
    }});
    for (path, v) in [
        (
            task_out,
            serde_json::to_value(&e.task).map_err(|e| CliError::Internal(e.to_string()))?,
        ),
        (carriage_out, carriage),
    ] {
        std::fs::write(path, v.to_string() + "\n").map_err(|err| {
            CliError::Input(InputError {
                file: path.display().to_string(),
                field: None,
                message: format!("cannot write: {err}"),
            })
        })?;
    }
    println!(
        "excitation: {} samples, regressor condition number {:.1}, amplitude scale {:.3}",
        e.carriage.zeta.len(),
        e.condition_number,
        e.scale
    );
    Ok(())
}
