//! The `redres-rig-sim` binary as a separate process: it prints its cannelloni address, and a
//! cannelloni client reaches the simulated drives through it (SDO segmented upload, NMT,
//! heartbeats); `--commissioned` / `--commission` set 0x2210, `--sdo-log` writes the SDO log as
//! JSON lines. Real time, with generous timeouts (shared machine).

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
    let dir = std::env::temp_dir().join(format!("rig-sim-it-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let log = dir.join("sdo.jsonl");
    let mut child = Command::new(env!("CARGO_BIN_EXE_redres-rig-sim"))
        .args(["--listen", "127.0.0.1:0", "--commissioned"])
        .args(["--commission", "2:512:2", "--sdo-log"])
        .arg(&log)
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
        assert_eq!(name, b"EPOS2 (redres-rig-sim)");
    }
    // --commissioned: 1024 pulses; --commission 2:512:2 overrides node 2.
    assert_eq!(m.read_i32(1, 0x2210, 1).await.unwrap(), 1024);
    assert_eq!(m.read_i32(2, 0x2210, 1).await.unwrap(), 512);
    assert_eq!(m.read_u16(2, 0x2210, 2).await.unwrap(), 2);
    assert!(m
        .sdo_read(1, obj::INTERPOLATION_DATA_RECORD, 0)
        .await
        .is_err());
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
    // The SDO log: one JSON object per answered access, the refused read with its abort.
    let lines: Vec<serde_json::Value> = std::fs::read_to_string(&log)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert!(lines.len() >= 11, "{} lines", lines.len());
    let refused: Vec<_> = lines.iter().filter(|l| !l["abort"].is_null()).collect();
    assert_eq!(refused.len(), 1, "{refused:?}");
    assert_eq!(refused[0]["object"], "0x20C1:00");
    assert_eq!(refused[0]["abort"], "0x06010001");
    assert_eq!(refused[0]["kind"], "read");
    assert!(lines.iter().any(|l| l["node"] == 4
        && l["index"] == 0x1017
        && l["kind"] == "write"
        && l["value"] == 10));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn binary_refuses_a_bad_commissioning_spec() {
    for bad in ["7:1024", "1:15", "1:1024:5", "x"] {
        let out = Command::new(env!("CARGO_BIN_EXE_redres-rig-sim"))
            .args(["--listen", "127.0.0.1:0", "--commission", bad])
            .output()
            .unwrap();
        assert!(!out.status.success(), "{bad} accepted");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(bad), "{bad}: {err}");
    }
}

/// `--robot TRUE.json`: a robot document that does not load, or a home pose that does not
/// assemble it, is refused naming what is wrong; a good one serves drives whose current actual
/// is the mechanism's (at rest at the home pose: the noise only, well under 0.1 A).
#[tokio::test]
async fn binary_with_a_true_robot_refuses_bad_documents_and_serves_its_currents() {
    let dir = std::env::temp_dir().join(format!("rig-sim-robot-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let good = dir.join("true.json");
    std::fs::write(
        &good,
        serde_json::to_string(redres_model::Robot::default_prototype().spec()).unwrap(),
    )
    .unwrap();
    let bad = dir.join("bad.json");
    std::fs::write(&bad, r#"{"platform": {"mass": -1}}"#).unwrap();
    let run = |args: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_redres-rig-sim"))
            .args(["--listen", "127.0.0.1:0"])
            .args(args)
            .output()
            .unwrap()
    };
    let out = run(&["--robot", bad.to_str().unwrap()]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("bad.json"), "{err}");
    let out = run(&["--robot", good.to_str().unwrap(), "--home", "3,3,0"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("does not assemble"), "{err}");
    // the good robot: served, and 0x6078 of every drive is the mechanism's at rest
    let mut child = Command::new(env!("CARGO_BIN_EXE_redres-rig-sim"))
        .args(["--listen", "127.0.0.1:0", "--commissioned", "--robot"])
        .arg(&good)
        .args(["--current-noise", "0.005"])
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
    let (mut m, _ev) = Master::new(Arc::new(t));
    m.sdo_timeout = Duration::from_secs(2);
    for node in 1..=6u8 {
        let d = m.sdo_read(node, 0x6078, 0).await.unwrap();
        let ma = i16::from_le_bytes([d[0], d[1]]);
        assert!(ma.abs() < 100, "node {node}: {ma} mA at rest");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
