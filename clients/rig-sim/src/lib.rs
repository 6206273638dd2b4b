//! Simulated rig for the redres edge agent: six maxon EPOS2 drives at CAN-frame level.
//!
//! Why: the agent must be tested end to end without the lab's hardware. The nodes speak the
//! same CANopen subset as the real drives (via `redres-canopen`): SDO object dictionary, NMT,
//! heartbeats, PDOs triggered by SYNC, CiA 402, interpolated position mode with the 64-entry
//! PVT FIFO, EMCY — and a motor + position-loop model produces actual positions and currents.
//! Faults can be injected (drive fault, heartbeat loss, buffer underflow, following error,
//! bus-off, dropped frames). The `redres-rig-sim` binary serves the rig over cannelloni TCP.

pub mod error;
pub mod motor;
pub mod node;
pub mod rig;

pub use error::Error;
pub use rig::{run, serve_tcp, Rig, RigFault, RigHandle, Trigger};
