//! SIGHUP on a plain-HTTP `redres serve` (issue 25): the process stays up, and the tokens are
//! read again from its configuration file, so a token added while it runs works without a
//! restart; a configuration that no longer loads leaves the previous tokens in force. The log,
//! written to a file, carries no terminal colour codes.

use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn digest(token: &str) -> String {
    redres_api::canon::sha256_hex(token.as_bytes())
}

fn token_entry(name: &str, role: &str, token: &str) -> String {
    format!(
        "\n[[tokens]]\nname = \"{name}\"\nrole = \"{role}\"\nsha256 = \"{}\"\n",
        digest(token)
    )
}

async fn whoami(c: &reqwest::Client, base: &str, token: &str) -> u16 {
    c.get(format!("{base}/v1/whoami"))
        .bearer_auth(token)
        .send()
        .await
        .unwrap()
        .status()
        .as_u16()
}

fn sighup(pid: u32) {
    let rc = unsafe { libc::kill(pid as libc::pid_t, libc::SIGHUP) };
    assert_eq!(rc, 0);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sighup_rereads_the_tokens_and_never_ends_a_plain_http_service() {
    let dir = tempfile::tempdir().unwrap();
    let config = dir.path().join("lab.toml");
    let log = dir.path().join("serve.log");
    std::fs::write(
        &config,
        format!(
            "bind = \"127.0.0.1:0\"\ndata_dir = \"{}\"\n{}",
            dir.path().join("data").display(),
            token_entry("first", "reader", "first-token")
        ),
    )
    .unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_redres"))
        .args(["serve", "--config"])
        .arg(&config)
        .env("RUST_LOG", "info")
        .env_remove("REDRES_TOKENS")
        .env_remove("REDRES_CONFIG")
        .env_remove("REDRES_BIND")
        .stdout(Stdio::piped())
        .stderr(std::fs::File::create(&log).unwrap())
        .spawn()
        .unwrap();
    let mut line = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    let base = line
        .trim()
        .strip_prefix("listening on ")
        .unwrap_or_else(|| panic!("unexpected first line {line:?}"))
        .to_string();
    assert!(base.starts_with("http://"), "{base}");
    let c = reqwest::Client::new();
    assert_eq!(whoami(&c, &base, "first-token").await, 200);
    assert_eq!(whoami(&c, &base, "second-token").await, 401);

    // add a token to the running service's configuration, then SIGHUP
    let mut text = std::fs::read_to_string(&config).unwrap();
    text.push_str(&token_entry("second", "planner", "second-token"));
    std::fs::write(&config, &text).unwrap();
    sighup(child.id());
    let deadline = Instant::now() + Duration::from_secs(20);
    while whoami(&c, &base, "second-token").await != 200 {
        assert!(
            child.try_wait().unwrap().is_none(),
            "SIGHUP ended the service"
        );
        assert!(
            Instant::now() < deadline,
            "the new token was never accepted"
        );
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    assert_eq!(whoami(&c, &base, "first-token").await, 200);

    // a configuration that does not load: the tokens in force stay, the process stays
    std::fs::write(&config, "bind = [").unwrap();
    sighup(child.id());
    let deadline = Instant::now() + Duration::from_secs(20);
    loop {
        let logged = std::fs::read_to_string(&log).unwrap();
        if logged.contains("the previous tokens stay in use") {
            break;
        }
        assert!(
            Instant::now() < deadline,
            "no log of the failed reload:\n{logged}"
        );
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    assert!(
        child.try_wait().unwrap().is_none(),
        "SIGHUP ended the service"
    );
    assert_eq!(whoami(&c, &base, "second-token").await, 200);

    let _ = child.kill();
    let _ = child.wait();
    let logged = std::fs::read_to_string(&log).unwrap();
    assert!(logged.contains("SIGHUP: tokens re-read"), "{logged}");
    assert!(
        !logged.contains('\u{1b}'),
        "colour codes in a log written to a file:\n{logged}"
    );
}
