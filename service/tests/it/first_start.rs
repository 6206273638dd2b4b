//! Issue 25, Deliver 1: `redres serve` with no token configured, on a loopback address, makes one
//! admin token at its first start, keeps only its SHA-256 in the data directory, and prints the
//! review page's URL with the token in its fragment; a later start (and a SIGHUP) keeps that
//! digest and prints no token. With tokens configured, or off loopback, nothing changes. And
//! `serve --check`: exit 0 when `serve` would start, else 2 with the reason on stderr.

use std::io::{BufRead, BufReader, Read};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

struct Serve {
    child: Child,
    base: String,
    /// Standard error up to the announcement.
    stderr: String,
    /// The lines of standard error after that.
    rest: std::sync::mpsc::Receiver<String>,
}

impl Serve {
    /// Wait (at most 20 s) for a line of standard error that contains `needle`.
    fn wait_for(&self, needle: &str) {
        let deadline = Instant::now() + Duration::from_secs(20);
        loop {
            match self
                .rest
                .recv_timeout(deadline.saturating_duration_since(Instant::now()))
            {
                Ok(l) if l.contains(needle) => return,
                Ok(_) => {}
                Err(e) => panic!("no line with {needle:?} on stderr: {e}"),
            }
        }
    }
}

impl Drop for Serve {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// `redres serve --bind BIND --data-dir DATA` with no `REDRES_*` from this environment, plus
/// `env`; returns once it listens and its stderr has said what it says at start.
fn serve(data: &Path, bind: &str, env: &[(&str, &str)]) -> Serve {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_redres"));
    cmd.args(["serve", "--bind", bind, "--data-dir"])
        .arg(data)
        .env("RUST_LOG", "info");
    for (k, _) in std::env::vars() {
        if k.starts_with("REDRES_") {
            cmd.env_remove(k);
        }
    }
    for (k, v) in env {
        cmd.env(k, v);
    }
    let mut child = cmd
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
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
    // stderr up to the start's last line, the log's "redres serving" (after any first-start text)
    let err = child.stderr.take().unwrap();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        for l in BufReader::new(err).lines().map_while(Result::ok) {
            if tx.send(l).is_err() {
                break;
            }
        }
    });
    let mut stderr = String::new();
    let deadline = Instant::now() + Duration::from_secs(30);
    while let Ok(l) = rx.recv_timeout(deadline.saturating_duration_since(Instant::now())) {
        stderr.push_str(&l);
        stderr.push('\n');
        if l.contains("redres serving") {
            break;
        }
    }
    Serve {
        child,
        base,
        stderr,
        rest: rx,
    }
}

async fn whoami(base: &str, token: &str) -> (u16, serde_json::Value) {
    let r = reqwest::Client::new()
        .get(format!("{base}/v1/whoami"))
        .bearer_auth(token)
        .send()
        .await
        .unwrap();
    let s = r.status().as_u16();
    (s, r.json().await.unwrap_or_default())
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn first_start_mints_one_admin_token_keeps_its_digest_and_prints_its_url_once() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    let file = data.join("first-start-token.toml");

    let s = serve(&data, "127.0.0.1:0", &[]);
    let url_at = s
        .stderr
        .find(&format!("{}/ui/#token=rr_", s.base))
        .unwrap_or_else(|| panic!("no review-page URL with a token:\n{}", s.stderr));
    let token: String = s.stderr[url_at + s.base.len() + "/ui/#token=".len()..]
        .chars()
        .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
        .collect();
    assert_eq!(token.len(), 67, "{token}");
    let (status, me) = whoami(&s.base, &token).await;
    assert_eq!(status, 200);
    assert_eq!(me["role"], "admin");
    assert_eq!(me["subject"], "first-start-admin");
    let text = std::fs::read_to_string(&file).unwrap();
    assert!(text.contains(&redres_api::canon::sha256_hex(token.as_bytes())));
    assert!(!text.contains(&token), "the token itself is stored");
    use std::os::unix::fs::PermissionsExt;
    assert_eq!(
        std::fs::metadata(&file).unwrap().permissions().mode() & 0o777,
        0o600
    );

    // SIGHUP with a configuration that still has no token: the first-start token stays
    let rc = unsafe { libc::kill(s.child.id() as libc::pid_t, libc::SIGHUP) };
    assert_eq!(rc, 0);
    s.wait_for("SIGHUP: tokens re-read");
    assert_eq!(whoami(&s.base, &token).await.0, 200);
    drop(s);

    // a later start: the digest is loaded, no token printed, the file named
    let s = serve(&data, "127.0.0.1:0", &[]);
    assert!(
        !s.stderr.contains("#token=") && !s.stderr.contains("rr_"),
        "{}",
        s.stderr
    );
    assert!(s.stderr.contains("first-start-token.toml"), "{}", s.stderr);
    assert_eq!(whoami(&s.base, &token).await.0, 200);
    assert_eq!(std::fs::read_to_string(&file).unwrap(), text);
    drop(s);

    // tokens configured: the first-start token is not used, nothing is printed
    let s = serve(&data, "127.0.0.1:0", &[("REDRES_TOKENS", "reader:r-token")]);
    assert!(!s.stderr.contains("first start"), "{}", s.stderr);
    assert_eq!(whoami(&s.base, &token).await.0, 401);
    assert_eq!(whoami(&s.base, "r-token").await.0, 200);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn off_loopback_no_token_is_made() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    // a non-loopback bind (plain HTTP allowed there only behind a TLS proxy)
    let s = serve(&data, "0.0.0.0:0", &[("REDRES_BEHIND_TLS_PROXY", "true")]);
    assert!(!s.stderr.contains("#token="), "{}", s.stderr);
    assert!(!data.join("first-start-token.toml").exists());
    let base = s.base.replace("0.0.0.0", "127.0.0.1");
    let r = reqwest::get(format!("{base}/v1/whoami")).await.unwrap();
    assert_eq!(r.status(), 401);
}

fn check(dir: &Path, config: &str, extra: &[&str]) -> (i32, String) {
    let f = dir.join("lab.toml");
    std::fs::write(&f, config).unwrap();
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_redres"));
    cmd.args(["serve", "--config"])
        .arg(&f)
        .arg("--check")
        .args(extra);
    for (k, _) in std::env::vars() {
        if k.starts_with("REDRES_") {
            cmd.env_remove(k);
        }
    }
    let mut child = cmd
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut err = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    (child.wait().unwrap().code().unwrap(), err)
}

#[test]
fn serve_check_exits_2_with_the_reason_on_stderr() {
    let dir = tempfile::tempdir().unwrap();
    let (code, err) = check(dir.path(), "bind = \"127.0.0.1:0\"\n", &[]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("configuration OK"), "{err}");
    let (code, err) = check(dir.path(), "queue_capacty = 5\n", &[]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("queue_capacty"), "{err}");
    // the address is taken
    let busy = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = busy.local_addr().unwrap().to_string();
    let (code, err) = check(dir.path(), &format!("bind = \"{addr}\"\n"), &[]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains(&format!("cannot listen on {addr}")), "{err}");
    // plain HTTP off loopback
    let (code, err) = check(dir.path(), "bind = \"0.0.0.0:0\"\n", &[]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("behind_tls_proxy"), "{err}");
}
