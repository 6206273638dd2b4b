//! The transport abstraction: anything that can send and receive classic CAN frames
//! asynchronously. The agent and the simulated rig are written against this trait only.

use crate::error::{Error, Result};
use crate::frame::CanFrame;
use std::time::Duration;

/// A CAN transport shared between tasks (`&self` methods; implementations lock internally).
///
/// Time is `tokio::time`, so under a paused tokio clock (tests) every timeout is in virtual
/// "bus time".
#[async_trait::async_trait]
pub trait Transport: Send + Sync {
    /// Queues one frame for transmission. Fails with [`Error::BusOff`] when the controller is
    /// bus-off and [`Error::Closed`] when the transport is gone.
    async fn send(&self, frame: CanFrame) -> Result<()>;

    /// Waits for the next received frame (frames sent by this endpoint are not echoed).
    async fn recv(&self) -> Result<CanFrame>;

    /// [`Transport::recv`] bounded by `timeout`; `Ok(None)` when nothing arrived in time.
    async fn recv_timeout(&self, timeout: Duration) -> Result<Option<CanFrame>> {
        match tokio::time::timeout(timeout, self.recv()).await {
            Ok(r) => r.map(Some),
            Err(_) => Ok(None),
        }
    }

    /// [`Transport::send`] bounded by `timeout`.
    async fn send_timeout(&self, frame: CanFrame, timeout: Duration) -> Result<()> {
        match tokio::time::timeout(timeout, self.send(frame)).await {
            Ok(r) => r,
            Err(_) => Err(Error::Timeout(format!("sending {frame:?}"))),
        }
    }
}
