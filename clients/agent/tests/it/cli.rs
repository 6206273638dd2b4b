//! The `redres-agent` binary as an operator meets it (issue 25): a transport that cannot be
//! opened is named with its address, and `run` says what it waits for.

use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};

/// A loopback port nothing listens on (bound, then released).
fn closed_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// The example configuration with `service_url` and the transport replaced.
fn config(dir: &std::path::Path, service_port: u16, transport: &str) -> std::path::PathBuf {
    let mut c = redres_agent::AgentConfig::example();
    c.service_url = format!("http://127.0.0.1:{service_port}");
    let mut text = toml::to_string(&c).unwrap();
    text = text.replace("[transport]\nkind = \"sim\"\n", transport);
    let p = dir.join("agent.toml");
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn a_transport_that_cannot_be_opened_is_named_with_its_address() {
    let dir = tempfile::tempdir().unwrap();
    let port = closed_port();
    let cfg = config(
        dir.path(),
        8080,
        &format!("[transport]\nkind = \"cannelloni\"\naddress = \"127.0.0.1:{port}\"\n"),
    );
    let plan = dir.path().join("plan.json");
    let v = redres_agent::plan::example_plan(261, 0.005);
    std::fs::write(&plan, serde_json::to_string(&v).unwrap()).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_redres-agent"))
        .args(["execute", "--plan"])
        .arg(&plan)
        .arg("--config")
        .arg(&cfg)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains(&format!("cannelloni tcp 127.0.0.1:{port}: ")) && err.contains("refused"),
        "{err}"
    );
}

#[test]
fn run_says_what_it_waits_for() {
    let dir = tempfile::tempdir().unwrap();
    let port = closed_port();
    let cfg = config(dir.path(), port, "[transport]\nkind = \"sim\"\n");
    let mut child = Command::new(env!("CARGO_BIN_EXE_redres-agent"))
        .args(["run", "--once", "--config"])
        .arg(&cfg)
        .env("RUST_LOG", "info")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut seen = Vec::new();
    for l in BufReader::new(child.stderr.take().unwrap())
        .lines()
        .map_while(Result::ok)
    {
        let found = l.contains(&format!(
            "waiting for a job approved for rig \"rig-1\" at http://127.0.0.1:{port}"
        ));
        seen.push(l);
        if found || seen.len() > 50 {
            break;
        }
    }
    let _ = child.kill();
    let _ = child.wait();
    assert!(
        seen.last()
            .is_some_and(|l| l.contains("waiting for a job approved")),
        "{seen:#?}"
    );
}
