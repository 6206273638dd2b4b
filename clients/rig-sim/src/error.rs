//! The one error type of the simulator crate.

/// Errors of `redres-rig-sim`.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A CAN/CANopen error from the transport.
    #[error(transparent)]
    Can(#[from] redres_canopen::Error),
    /// A fault specification that cannot be parsed (binary's `--fault`).
    #[error("bad fault spec {0:?}: {1}")]
    BadFault(String, String),
    /// A commissioning specification that cannot be parsed (binary's `--commission`).
    #[error("bad commissioning spec {0:?}: {1}")]
    BadCommission(String, String),
    /// A robot document (`--robot`) or mechanism option that cannot be used.
    #[error("bad robot {0}: {1}")]
    BadRobot(String, String),
    /// I/O (listening socket, SDO log file).
    #[error("i/o: {0}")]
    Io(#[from] std::io::Error),
}
