//! `redres-agent`: the edge agent on the lab PC. It leases approved jobs from the redres
//! service, verifies the plan's SHA-256 against the approval, checks the plan against the rig's
//! own limits, converts it to EPOS2 PVT points, executes it on the six drives over CANopen
//! (SocketCAN, cannelloni TCP, or the in-process simulated rig for `--dry-run`) with quick stop
//! on any fault, and uploads an execution record of measured positions and currents.

pub mod agent;
pub mod config;
pub mod engine;
pub mod error;
pub mod hash;
pub mod motion;
pub mod plan;
pub mod record;
pub mod service;
pub mod sim;
pub mod spool;

pub use agent::{Agent, Pass, TransportFactory};
pub use config::AgentConfig;
pub use error::{Error, Result};
pub use hash::{canonical_json, plan_sha256};
pub use record::{ExecutionRecord, Outcome};

use redres_canopen::Transport;
use std::sync::Arc;

/// Opens the transport named by the configuration (`Sim` starts an in-process simulated rig;
/// the returned guard keeps it alive).
pub async fn open_transport(
    cfg: &config::TransportConfig,
) -> Result<(Arc<dyn Transport>, Option<sim::SimRig>)> {
    use config::TransportConfig as T;
    match cfg {
        T::Sim => {
            let s = sim::start(redres_rig_sim::Rig::six_axes_commissioned());
            Ok((s.agent_port.clone(), Some(s)))
        }
        T::Cannelloni { address } => {
            // every failure names the transport and the address it was given
            let fail = |what: String| Error::Transport(format!("cannelloni tcp {address}: {what}"));
            let addr = tokio::net::lookup_host(address)
                .await
                .map_err(|e| fail(format!("cannot resolve: {e}")))?
                .next()
                .ok_or_else(|| fail("cannot resolve: no address".into()))?;
            let t = redres_canopen::cannelloni::CannelloniTransport::connect(addr)
                .await
                .map_err(|e| fail(e.to_string()))?;
            Ok((Arc::new(t), None))
        }
        #[cfg(feature = "socketcan")]
        T::Socketcan { interface } => {
            let t = redres_canopen::socketcan::SocketCanTransport::open(interface)
                .map_err(|e| Error::Transport(format!("socketcan {interface}: {e}")))?;
            Ok((Arc::new(t), None))
        }
        #[cfg(not(feature = "socketcan"))]
        T::Socketcan { .. } => Err(Error::Config("built without the socketcan feature".into())),
    }
}
