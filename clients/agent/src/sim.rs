//! Wiring for `--dry-run` and tests: the simulated rig on an in-process bus, in this process.

use redres_canopen::bus::Bus;
use redres_canopen::Transport;
use redres_rig_sim::{Rig, RigHandle};
use std::sync::Arc;

/// A running in-process simulated rig.
pub struct SimRig {
    /// The bus (its log has every frame with its bus time).
    pub bus: Bus,
    /// The rig (inspect or inject faults while it runs).
    pub rig: RigHandle,
    /// The agent's endpoint on the bus.
    pub agent_port: Arc<dyn Transport>,
    /// Bus endpoint id of the agent (as in the bus log's `from`).
    pub agent_id: usize,
    task: tokio::task::JoinHandle<Result<(), redres_rig_sim::Error>>,
}

impl Drop for SimRig {
    fn drop(&mut self) {
        self.task.abort();
    }
}

/// Starts `rig` on a new in-process bus and returns the agent's endpoint.
pub fn start(rig: Rig) -> SimRig {
    let bus = Bus::new();
    let rig = rig.into_handle();
    let rig_port: Arc<dyn Transport> = Arc::new(bus.attach("rig"));
    let agent = bus.attach("agent");
    let agent_id = agent.id();
    let task = tokio::spawn(redres_rig_sim::run(rig.clone(), rig_port));
    SimRig {
        bus,
        rig,
        agent_port: Arc::new(agent),
        agent_id,
        task,
    }
}
