//! CANopen for the redres edge agent and the simulated rig.
//!
//! Why this crate exists: the agent drives six maxon EPOS2 drives over CANopen, and the
//! simulated rig must speak the very same protocol at frame level so that tests exercise the
//! real code paths. Everything protocol-related is written "sans-IO" (pure state machines that
//! take frames and time and return frames), and the async [`transport::Transport`] trait moves
//! frames over an in-process bus ([`bus`]), cannelloni over TCP ([`cannelloni`]) or SocketCAN
//! ([`socketcan`], cargo feature `socketcan`, on by default).
//!
//! Supported subset: NMT, SDO (expedited + segmented, client and server, CiA 301 abort codes),
//! PDO configuration helpers, SYNC, heartbeat producer/consumer, EMCY, the CiA 402 drive state
//! machine, and the EPOS2 interpolated-position-mode (PVT) specifics in [`epos2`].

pub mod bus;
pub mod cannelloni;
pub mod cia402;
pub mod emcy;
pub mod epos2;
pub mod error;
pub mod frame;
pub mod heartbeat;
pub mod master;
pub mod nmt;
pub mod pdo;
pub mod sdo;
#[cfg(feature = "socketcan")]
pub mod socketcan;
pub mod sync;
pub mod transport;

pub use error::{Error, Result};
pub use frame::CanFrame;
pub use transport::Transport;
