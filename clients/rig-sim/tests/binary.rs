//! The `redres-rig-sim` binary as a separate process: it prints its cannelloni address, and a
//! cannelloni client reaches the simulated drives through it (SDO segmented upload, NMT,
//! heartbeats). Real time, with generous timeouts (shared machine).

use redres_canopen::cannelloni::CannelloniTransport;
use redres_canopen::epos2::obj;
use redres_canopen::master::Master;
use redres_canopen::nmt::NmtCommand;
use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};
use std::sync::Arc;
use std::time::Duration;

struct Kill(std::process::Child);
impl Drop for Kill {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

#[tokio::test]
async fn binary_serves_the_rig_over_cannelloni_tcp() {
    let mut child = Command::new(env!("CARGO_BIN_EXE_redres-rig-sim"))
        .args(["--listen", "127.0.0.1:0"])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let stdout = child.stdout.take().unwrap();
    let _guard = Kill(child);
    let line = tokio::task::spawn_blocking(move || {
        let mut l = String::new();
        BufReader::new(stdout).read_line(&mut l).unwrap();
        l
    })
    .await
    .unwrap();
    let addr = line
        .trim()
        .strip_prefix("listening ")
        .unwrap_or_else(|| panic!("unexpected first line {line:?}"))
        .parse()
        .unwrap();
    let t = CannelloniTransport::connect(addr).await.unwrap();
    let (mut m, mut ev) = Master::new(Arc::new(t));
    m.sdo_timeout = Duration::from_secs(2);
    for node in 1..=6u8 {
        let name = m.sdo_read(node, obj::DEVICE_NAME, 0).await.unwrap();
        assert_eq!(name, b"EPOS2 50/5 (redres-rig-sim)");
    }
    m.sdo_write(4, obj::HEARTBEAT_PRODUCER, 0, &10u16.to_le_bytes())
        .await
        .unwrap();
    m.nmt(NmtCommand::Start, 4).await.unwrap();
    // An operational heartbeat from node 4 arrives.
    let got = tokio::time::timeout(Duration::from_secs(5), async {
        loop {
            let r = ev.recv().await.unwrap();
            if r.frame.id() == 0x704 && r.frame.data() == [0x05] {
                break;
            }
        }
    })
    .await;
    assert!(got.is_ok(), "no operational heartbeat from node 4");
}
