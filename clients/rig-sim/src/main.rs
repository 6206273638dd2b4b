//! `redres-rig-sim`: serves the six-drive simulated rig over cannelloni TCP in real time, so
//! the agent can run against it as a separate process (`--transport cannelloni`).
//!
//! The drives start factory-fresh (maxon's defaults, e.g. 0x2210:01 = 500 encoder pulses).
//! `--commissioned` sets every drive for the rig's encoders (1024 pulses, sensor type 1);
//! `--commission NODE:PULSES[:TYPE]` sets one drive to given values (repeatable, applied after
//! `--commissioned`). `--sdo-log FILE` writes every SDO access the drives answer as JSON lines.
//! `--robot TRUE.json` puts a 3PRRR behind the drives: their current actual is that robot's
//! current along the actual motion, with `--current-noise` (A) of Gaussian noise, the axes
//! starting at its pose `--home` (`redres_rig_sim::mechanism`). The robot may differ from the
//! one the plans were made with: `redres identify` on the records recovers it.

use clap::Parser;
use redres_rig_sim::node::Commissioning;
use redres_rig_sim::{serve_tcp, Error, Rig, RigFault, Trigger};
use std::time::Duration;

#[derive(Parser, Debug)]
#[command(about = "Simulated EPOS2 rig served over cannelloni TCP")]
struct Args {
    /// Address to listen on.
    #[arg(long, default_value = "127.0.0.1:20000")]
    listen: String,
    /// Faults to inject, `kind:node` (drive-fault, heartbeat-loss, underflow,
    /// following-error, bus-off, dropped-frames); repeatable.
    #[arg(long)]
    fault: Vec<String>,
    /// Delay of the injected faults after the plan's motion starts, ms.
    #[arg(long, default_value_t = 300)]
    fault_after_ms: u64,
    /// Commission every drive for its encoder (0x2210:01 = 1024 pulses, 0x2210:02 = 1);
    /// without it the drives keep maxon's factory values (500 pulses).
    #[arg(long)]
    commissioned: bool,
    /// Commission one drive: `NODE:PULSES` or `NODE:PULSES:SENSOR_TYPE`; repeatable.
    #[arg(long, value_name = "NODE:PULSES[:TYPE]")]
    commission: Vec<String>,
    /// Write every SDO access the drives answer to FILE, one JSON object per line.
    #[arg(long, value_name = "FILE")]
    sdo_log: Option<std::path::PathBuf>,
    /// Write the rig's own events (IPM start, profile move, EMCY, state changes, moving and
    /// still, clients connecting and gone) to FILE, one JSON object per line.
    #[arg(long, value_name = "FILE")]
    event_log: Option<std::path::PathBuf>,
    /// The true robot (a redres robot document, JSON): each drive's current actual is then the
    /// current this 3PRRR needs along the actual motion (inverse dynamics of the whole machine
    /// plus its friction), with --current-noise; the axes start at its assembled pose --home.
    #[arg(long, value_name = "TRUE.json")]
    robot: Option<std::path::PathBuf>,
    /// Standard deviation of the current measurement noise (A), with --robot.
    #[arg(long, default_value_t = 0.01, requires = "robot")]
    current_noise: f64,
    /// Seed of the current noise, with --robot.
    #[arg(long, default_value_t = 1, requires = "robot")]
    noise_seed: u64,
    /// The platform pose x,y,α (m, m, rad) the mechanism stands at on start, with --robot.
    #[arg(
        long,
        default_value = "0.08,0,0",
        value_delimiter = ',',
        requires = "robot"
    )]
    home: Vec<f64>,
}

/// Parses `NODE:PULSES[:TYPE]`, checking the ranges the drive would (EDS \[2210\]).
fn parse_commission(s: &str) -> Result<(u8, Commissioning), Error> {
    let bad = |m: String| Error::BadCommission(s.to_string(), m);
    let parts: Vec<&str> = s.split(':').collect();
    if !(2..=3).contains(&parts.len()) {
        return Err(bad("expected NODE:PULSES or NODE:PULSES:TYPE".into()));
    }
    let node: u8 = parts[0]
        .parse()
        .ok()
        .filter(|n| (1..=127).contains(n))
        .ok_or_else(|| bad(format!("node {:?} must be 1..=127", parts[0])))?;
    let pulses: u32 = parts[1]
        .parse()
        .ok()
        .filter(|p| (16..=2_500_000).contains(p))
        .ok_or_else(|| bad(format!("pulses {:?} must be 16..=2500000", parts[1])))?;
    let sensor_type: u16 = match parts.get(2) {
        None => 1,
        Some(t) => t
            .parse()
            .ok()
            .filter(|t| redres_rig_sim::node::od::sensor_type_valid(*t as i64))
            .ok_or_else(|| bad(format!("sensor type {t:?} must be 1..=4 or 6..=8")))?,
    };
    Ok((
        node,
        Commissioning {
            pulses_per_turn: pulses,
            sensor_type,
        },
    ))
}

#[tokio::main]
async fn main() -> Result<(), Error> {
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| "info".into()),
        )
        // colour only on a terminal: a log redirected to a file gets plain text
        .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
        .with_writer(std::io::stderr)
        .init();
    let args = Args::parse();
    let mut rig = match &args.robot {
        None => Rig::six_axes(),
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .map_err(|e| Error::BadRobot(path.display().to_string(), e.to_string()))?;
            let robot = redres_model::Robot::from_json(&text)
                .map_err(|e| Error::BadRobot(path.display().to_string(), e.to_string()))?;
            if !(args.current_noise.is_finite() && args.current_noise >= 0.0) {
                return Err(Error::BadRobot(
                    "--current-noise".into(),
                    format!("{} must be a number ≥ 0 (A)", args.current_noise),
                ));
            }
            let mech = redres_rig_sim::mechanism::Mechanism::new(
                robot,
                args.current_noise,
                args.noise_seed,
            );
            let &[x, y, a] = args.home.as_slice() else {
                return Err(Error::BadRobot(
                    "--home".into(),
                    format!("{:?}: give three numbers x,y,α (m, m, rad)", args.home),
                ));
            };
            let home = [x, y, a];
            Rig::with_mechanism(mech, home).ok_or_else(|| {
                Error::BadRobot(
                    "--home".into(),
                    format!("the pose {home:?} does not assemble the robot"),
                )
            })?
        }
    };
    if args.commissioned {
        rig.commission_all();
    }
    for spec in &args.commission {
        let (node, c) = parse_commission(spec)?;
        if !rig.commission(node, c) {
            return Err(Error::BadCommission(
                spec.clone(),
                format!("no node {node} (the rig has nodes 1..=6)"),
            ));
        }
    }
    if let Some(path) = &args.sdo_log {
        let f = std::fs::File::create(path)?;
        rig.set_sdo_log(Box::new(std::io::BufWriter::new(f)));
    }
    if let Some(path) = &args.event_log {
        let f = std::fs::File::create(path)?;
        rig.set_event_log(Box::new(std::io::BufWriter::new(f)));
    }
    for f in &args.fault {
        rig.schedule(
            Trigger::AfterMotionStart(Duration::from_millis(args.fault_after_ms)),
            RigFault::parse(f)?,
        );
    }
    let listener = tokio::net::TcpListener::bind(&args.listen).await?;
    tracing::info!("redres-rig-sim listening on {}", listener.local_addr()?);
    // Printed for scripts that start the sim on port 0.
    println!("listening {}", listener.local_addr()?);
    serve_tcp(listener, rig.into_handle()).await
}
