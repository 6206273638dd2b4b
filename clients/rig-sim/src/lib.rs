//! Simulated rig for the redres edge agent: six maxon EPOS2 drives at CAN-frame level.
//!
//! Why: the agent must be tested end to end without the lab's hardware, and against drives
//! that refuse what real ones refuse. The drives' rules come from maxon's documents (the EPOS2
//! EDS, the application note "Interpolation Position Mode", CiA 301/402), never from the
//! agent's code: object attributes (access, PDO mappability, ranges, factory defaults), SDO
//! aborts, the PDO mapping procedure, NMT-dependent PDO processing, CiA 402 with the quick
//! stop ramp, profile position mode with the set-point handshake, interpolated position mode
//! with PVT end-point records and the 64-entry FIFO, EMCY — and a motor + position-loop model
//! produces actual positions and currents. With a robot document ([`mechanism`],
//! `--robot TRUE.json`) the currents are those of the whole 3PRRR along the actual motion.
//! Drives start factory-fresh unless commissioned.
//! Faults can be injected (drive fault, heartbeat loss, buffer underflow, following error,
//! bus-off, dropped frames). Every SDO access answered is logged. The `redres-rig-sim` binary
//! serves the rig over cannelloni TCP. See `node` for the rules and their sources.

pub mod error;
pub mod mechanism;
pub mod motor;
pub mod node;
pub mod rig;

pub use error::Error;
pub use node::{Commissioning, SdoKind, SdoLogEntry};
pub use rig::{run, sdo_log_line, serve_tcp, Rig, RigFault, RigHandle, Trigger};
