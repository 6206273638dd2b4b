//! `redres-agent`: the edge agent's command line.
//!
//! - `run --config agent.toml [--dry-run] [--once]`: the agent loop against the service.
//! - `execute --plan plan.json [--config agent.toml] [--dry-run] [--out record.json]`: run a
//!   local plan file (no service), print the record.
//! - `reset-faults --config agent.toml --node N [--node M ...]`: the operator's explicit
//!   fault reset of drives the agent refuses (found in FAULT, moved, or left by an interrupted
//!   execution): logged, recorded in the spool and in the next execution record.
//! - `example-plan [--out plan.json]`, `example-config`: generate inputs for trials.

use clap::{Parser, Subcommand};
use redres_agent::config::TransportConfig;
use redres_agent::service::HttpService;
use redres_agent::{Agent, AgentConfig, Error, Pass, Result};
use std::path::PathBuf;
use std::time::Duration;

#[derive(Parser, Debug)]
#[command(about = "redres edge agent: executes approved plans on the rig's EPOS2 drives")]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand, Debug)]
enum Cmd {
    /// Lease, verify, execute and report approved jobs.
    Run {
        #[arg(long)]
        config: PathBuf,
        /// Execute on the in-process simulated rig instead of the configured transport.
        #[arg(long)]
        dry_run: bool,
        /// Handle at most one job, then exit.
        #[arg(long)]
        once: bool,
    },
    /// Execute a local plan file (its hash is computed, not checked against an approval).
    Execute {
        #[arg(long)]
        plan: PathBuf,
        #[arg(long)]
        config: Option<PathBuf>,
        #[arg(long)]
        dry_run: bool,
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Write a smooth test plan (261 samples at 5 ms unless told otherwise).
    ExamplePlan {
        #[arg(long)]
        out: Option<PathBuf>,
        #[arg(long, default_value_t = 261)]
        samples: usize,
        #[arg(long, default_value_t = 0.005)]
        dt: f64,
    },
    /// Print an example configuration (the prototype rig, simulated transport).
    ExampleConfig,
    /// Clear the fault of drives the agent refuses, after someone has looked at the rig: reads
    /// each drive's statusword, error register, error history and error code, sends the fault
    /// reset to a drive in FAULT, and takes its current position as where the agent left it.
    /// Nothing is enabled and nothing moves.
    ResetFaults {
        #[arg(long)]
        config: PathBuf,
        /// Node id (repeatable).
        #[arg(long, required = true)]
        node: Vec<u8>,
    },
}

fn load(config: Option<&PathBuf>, dry_run: bool) -> Result<AgentConfig> {
    let mut c = match config {
        Some(p) => AgentConfig::load(p)?,
        None => AgentConfig::example(),
    };
    if dry_run {
        c.transport = TransportConfig::Sim;
    }
    Ok(c)
}

/// How often `run` says that it is still waiting for a job.
const STILL_WAITING_EVERY: Duration = Duration::from_secs(60);

#[tokio::main]
async fn main() {
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| "info".into()),
        )
        // colour only on a terminal: a log redirected to a file gets plain text
        .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
        .with_writer(std::io::stderr)
        .init();
    if let Err(e) = real_main(Cli::parse()).await {
        eprintln!("redres-agent: {e}");
        std::process::exit(2);
    }
}

async fn real_main(cli: Cli) -> Result<()> {
    match cli.cmd {
        Cmd::ExampleConfig => {
            print!(
                "{}",
                toml::to_string(&AgentConfig::example())
                    .map_err(|e| Error::Config(e.to_string()))?
            );
        }
        Cmd::ExamplePlan { out, samples, dt } => {
            let v = redres_agent::plan::example_plan(samples, dt);
            let s = serde_json::to_string_pretty(&v)?;
            match out {
                Some(p) => std::fs::write(p, s)?,
                None => println!("{s}"),
            }
            eprintln!("plan_sha256 {}", redres_agent::plan_sha256(&v));
        }
        Cmd::ResetFaults { config, node } => {
            let cfg = load(Some(&config), false)?;
            reset_faults(&cfg, &node).await?;
        }
        Cmd::Execute {
            plan,
            config,
            dry_run,
            out,
        } => {
            let cfg = load(config.as_ref(), dry_run)?;
            eprintln!("redres-agent: {}", cfg.crash_bound());
            let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&plan)?)?;
            let sha = redres_agent::plan_sha256(&v);
            let p = redres_agent::plan::Plan::from_json(&v)?;
            let rec = match redres_agent::motion::prepare(&cfg, &p) {
                Err(r) => redres_agent::ExecutionRecord::refused(&cfg.rig, Some(sha), r.reason),
                Ok(m) => {
                    let (t, _guard) = redres_agent::open_transport(&cfg.transport).await?;
                    redres_agent::engine::execute(t, &cfg, &m, Some(sha)).await
                }
            };
            let s = serde_json::to_string_pretty(&rec)?;
            match out {
                Some(p) => std::fs::write(p, s)?,
                None => println!("{s}"),
            }
            match &rec.cause {
                Some(c) => eprintln!("redres-agent: record status {}: {c}", rec.status.as_str()),
                None => eprintln!("redres-agent: record status {}", rec.status.as_str()),
            }
            if rec.status != redres_agent::Outcome::Completed {
                std::process::exit(1);
            }
        }
        Cmd::Run {
            config,
            dry_run,
            once,
        } => {
            let cfg = load(Some(&config), dry_run)?;
            // The documented worst case if this process dies mid-motion (README).
            eprintln!("redres-agent: {}", cfg.crash_bound());
            let service = HttpService::from_config(&cfg)?;
            let tcfg = cfg.transport.clone();
            let factory: redres_agent::TransportFactory = Box::new(move || {
                let tcfg = tcfg.clone();
                Box::pin(async move {
                    let (t, guard) = redres_agent::open_transport(&tcfg).await?;
                    // A simulated rig lives as long as the process (dry runs only).
                    std::mem::forget(guard);
                    Ok::<_, Error>(t)
                })
            });
            let poll = Duration::from_millis(cfg.poll_interval_ms);
            let waiting = format!(
                "waiting for a job approved for rig {:?} at {} (asking every {} ms)",
                cfg.rig, cfg.service_url, cfg.poll_interval_ms
            );
            let mut agent = Agent::new(cfg, service, factory)?;
            // what the loop waits for, at start, after each job, and every minute it still waits
            let mut since = std::time::Instant::now();
            let mut said = since;
            tracing::info!("{waiting}");
            loop {
                let pass = agent.run_once().await?;
                match &pass {
                    Pass::Handled { .. } if !once => {
                        since = std::time::Instant::now();
                        said = since;
                        tracing::info!("{waiting}");
                    }
                    Pass::Idle if said.elapsed() >= STILL_WAITING_EVERY => {
                        said = std::time::Instant::now();
                        tracing::info!(
                            "still {waiting}: nothing for {} min",
                            since.elapsed().as_secs() / 60
                        );
                    }
                    _ => {}
                }
                if once && matches!(pass, Pass::Handled { .. }) {
                    while agent.pending() > 0 {
                        tokio::time::sleep(poll).await;
                        agent.flush().await;
                    }
                    return Ok(());
                }
                if pass == Pass::Idle {
                    tokio::time::sleep(poll).await;
                }
            }
        }
    }
    Ok(())
}

/// `reset-faults`: the operator's explicit action, logged to stderr and to the spool's
/// `operator.jsonl` (reported in the next execution record), and the rig state of each node
/// set to the position read after the reset.
async fn reset_faults(cfg: &AgentConfig, nodes: &[u8]) -> Result<()> {
    for &n in nodes {
        if !cfg.axes.iter().any(|a| a.node == n) {
            return Err(Error::Config(format!(
                "--node {n}: not a drive of this configuration (nodes {:?})",
                cfg.axes.iter().map(|a| a.node).collect::<Vec<_>>()
            )));
        }
    }
    let (t, _guard) = redres_agent::open_transport(&cfg.transport).await?;
    let reports = redres_agent::engine::reset_faults(t, nodes)
        .await
        .map_err(Error::Plan)?;
    let spool = cfg
        .spool_dir
        .as_ref()
        .map(redres_agent::spool::Spool::open)
        .transpose()?;
    let at = time::OffsetDateTime::now_utc()
        .format(&time::format_description::well_known::Rfc3339)
        .unwrap_or_default();
    let user = std::env::var("USER").unwrap_or_else(|_| "unknown".into());
    for r in &reports {
        let line = format!(
            "reset-faults node {}: before: {}; {}; after: {}",
            r.node,
            r.before.describe(),
            if r.reset_sent {
                "fault reset sent (controlword 0x0080)"
            } else {
                "not in FAULT, no reset sent"
            },
            r.after.describe()
        );
        tracing::warn!(node = r.node, by = %user, "{line}");
        eprintln!("redres-agent: {line}");
        if let Some(sp) = &spool {
            sp.log_operator(&serde_json::json!({
                "action": "reset-faults", "at": at, "by": user, "node": r.node,
                "reset_sent": r.reset_sent,
                "before": {"statusword": r.before.statusword, "error_code": r.before.error_code,
                           "error_register": r.before.error_register, "history": r.before.history},
                "position": r.after.position,
            }))?;
            let mut st = sp.rig_state();
            st.insert(
                r.node,
                redres_agent::spool::Known::At {
                    position: r.after.position,
                    since: format!("operator reset-faults at {at} by {user}"),
                },
            );
            sp.set_rig_state(&st)?;
        }
    }
    Ok(())
}
