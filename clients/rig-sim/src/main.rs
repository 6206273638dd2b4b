//! `redres-rig-sim`: serves the six-drive simulated rig over cannelloni TCP in real time, so
//! the agent can run against it as a separate process (`--transport cannelloni`).

use clap::Parser;
use redres_rig_sim::{serve_tcp, Rig, RigFault, Trigger};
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
}

#[tokio::main]
async fn main() -> Result<(), redres_rig_sim::Error> {
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| "info".into()),
        )
        .with_writer(std::io::stderr)
        .init();
    let args = Args::parse();
    let mut rig = Rig::six_axes();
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
