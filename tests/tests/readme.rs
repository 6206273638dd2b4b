//! Must show (issue 25): the instructions work as written. The README's "First run" block,
//! INTERFACE.md's curl block and the README's "Approve and execute" block, one after the other
//! in one `bash -e`, then clients/agent/README.md's "Try it" block in another, each in a fresh
//! temporary directory, with `USER` unset (`env -u USER`), exactly as the files say — each
//! block is the fenced `sh` block after a `<!-- tested: NAME` comment, so a README edit is what
//! is run.
//!
//! What the test changes, and only this:
//! - `cargo build --release …` is not run: a `cargo` on `PATH` (first) answers those commands
//!   by checking that the binaries they name are there, and `target/release/` in the temporary
//!   directory holds links to the binaries this test run was built with (`cargo build
//!   --workspace --bins`, debug), so CI builds nothing twice. `model/data` is linked from the
//!   repository (the blocks run "from the repository root").
//! - The fixed ports of the text (`127.0.0.1:8080` for the service, `127.0.0.1:20000` for the
//!   simulated rig) become free ports, so that the test never meets a service already running
//!   on the machine, or another test: in the text, and for the service, which listens on
//!   127.0.0.1:8080 by default, with `REDRES_BIND` in the environment.
//! - An `EXIT` trap stops the processes the blocks started in the background, whatever happens.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Instant;

use redres_e2e::{binary, repo_root};

/// The fenced `sh` block that follows `<!-- tested: {name}` in `file` (relative to the root).
fn block(file: &str, name: &str) -> String {
    let text = std::fs::read_to_string(repo_root().join(file)).unwrap();
    let marker = format!("<!-- tested: {name} ");
    let at = text
        .find(&marker)
        .unwrap_or_else(|| panic!("{file}: no `{marker}` marker"));
    let rest = &text[at..];
    let open = rest
        .find("\n```sh\n")
        .expect("a ```sh block after the marker")
        + 7;
    let len = rest[open..]
        .find("\n```")
        .expect("the block's closing fence");
    rest[open..open + len + 1].to_string()
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// A directory that looks like a checkout with a release build: `target/release/` links to the
/// built binaries, `model/data` to the repository's, and `bin/cargo` stands in for `cargo build
/// --release` (it builds nothing: it fails unless every binary of the packages it is asked for
/// is there).
fn checkout(dir: &Path) -> PathBuf {
    let release = dir.join("target/release");
    std::fs::create_dir_all(&release).unwrap();
    for b in ["redres", "redres-agent", "redres-rig-sim"] {
        std::os::unix::fs::symlink(binary(b), release.join(b)).unwrap();
    }
    std::fs::create_dir_all(dir.join("model")).unwrap();
    std::os::unix::fs::symlink(repo_root().join("model/data"), dir.join("model/data")).unwrap();
    let bin = dir.join("bin");
    std::fs::create_dir_all(&bin).unwrap();
    let cargo = bin.join("cargo");
    std::fs::write(
        &cargo,
        r#"#!/bin/sh
# tests/tests/readme.rs: stands in for `cargo build --release -p PKG...` (the binaries are built)
[ "$1 $2" = "build --release" ] || { echo "test cargo: only 'cargo build --release' is expected, got: $*" >&2; exit 1; }
shift 2
while [ $# -gt 0 ]; do
  case "$1" in
    -p) shift
        case "$1" in
          redres-service) bins="redres";; redres-agent) bins="redres-agent";; redres-rig-sim) bins="redres-rig-sim";;
          *) echo "test cargo: unknown package $1" >&2; exit 1;;
        esac
        for b in $bins; do [ -x "target/release/$b" ] || { echo "test cargo: no target/release/$b" >&2; exit 1; }; done;;
    --bin) shift;;
    *) echo "test cargo: unexpected argument $1" >&2; exit 1;;
  esac
  shift
done
"#,
    )
    .unwrap();
    let mut p = std::fs::metadata(&cargo).unwrap().permissions();
    std::os::unix::fs::PermissionsExt::set_mode(&mut p, 0o755);
    std::fs::set_permissions(&cargo, p).unwrap();
    bin
}

/// Run `script` with `bash -e` in `dir`, `USER` unset, our `cargo` first on `PATH`; panics with
/// the whole output when it fails. Returns standard output and standard error.
fn run(dir: &Path, bin: &Path, script: &str, env: &[(&str, String)]) -> String {
    let file = dir.join("blocks.sh");
    std::fs::write(
        &file,
        format!(
            "trap 'kill $REDRES_PID $RIG_PID 2>/dev/null || true' EXIT\ntrap 'exit 143' TERM INT\n{script}"
        ),
    )
    .unwrap();
    let path = format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let t0 = Instant::now();
    let mut cmd = Command::new("timeout");
    cmd.args(["--kill-after=10", "600", "env", "-u", "USER", "bash", "-e"])
        .arg(&file)
        .current_dir(dir)
        .env("PATH", path)
        .env_remove("RUST_LOG");
    for (k, _) in std::env::vars() {
        if k.starts_with("REDRES_") || k == "CARGO_TARGET_DIR" {
            cmd.env_remove(k);
        }
    }
    for (k, v) in env {
        cmd.env(k, v);
    }
    let out = cmd
        .stdin(Stdio::null())
        .output()
        .expect("timeout, env, bash");
    let text = format!(
        "--- stdout\n{}\n--- stderr\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    eprintln!(
        "ran the blocks in {:.1} s, status {:?}",
        t0.elapsed().as_secs_f64(),
        out.status
    );
    assert!(
        out.status.success(),
        "the blocks failed ({:?}) as written:\n{script}\n{text}",
        out.status
    );
    text
}

#[test]
fn readme_first_run_curl_and_approve_and_execute_work_as_written() {
    let dir = tempfile::tempdir().unwrap();
    let bin = checkout(dir.path());
    let port = free_port();
    let script = [
        block("README.md", "first-run"),
        block("service/docs/INTERFACE.md", "interface-curl"),
        block("README.md", "approve-and-execute"),
    ]
    .join("\n")
    .replace("127.0.0.1:8080", &format!("127.0.0.1:{port}"));
    let bind = [("REDRES_BIND", format!("127.0.0.1:{port}"))];
    let out = run(dir.path(), &bin, &script, &bind);
    // what the blocks say they show
    assert!(out.contains("\"role\":\"planner\""), "{out}");
    assert!(out.contains("\"code\":\"invalid_field\""), "{out}");
    assert!(out.contains("task.sample_period"), "{out}");
    assert!(out.contains(": succeeded"), "{out}");
    assert!(out.contains("\"rig\":\"rig-1\""), "{out}");
    let done = out
        .lines()
        .find(|l| l.starts_with("execution "))
        .unwrap_or_else(|| panic!("no execution line:\n{out}"));
    assert!(done.ends_with(" completed"), "{done}\n{out}");
    // the tokens live as digests in lab.toml, the planner's name is the user's
    let lab = std::fs::read_to_string(dir.path().join("lab.toml")).unwrap();
    assert_eq!(lab.matches("[[tokens]]").count(), 3, "{lab}");
    let user = String::from_utf8(Command::new("id").arg("-un").output().unwrap().stdout).unwrap();
    assert!(
        lab.contains(&format!("name = \"{}\"", user.trim())),
        "{lab}"
    );
}

#[test]
fn agent_readme_try_it_works_as_written() {
    let dir = tempfile::tempdir().unwrap();
    let bin = checkout(dir.path());
    let port = free_port();
    let script = block("clients/agent/README.md", "agent-try-it")
        .replace("127.0.0.1:20000", &format!("127.0.0.1:{port}"));
    let out = run(dir.path(), &bin, &script, &[]);
    assert_eq!(out.matches("record status completed").count(), 2, "{out}");
    let agent = std::fs::read_to_string(dir.path().join("agent.toml")).unwrap();
    let parsed: toml::Value = toml::from_str(&agent).expect("agent.toml is TOML");
    assert_eq!(
        parsed["transport"]["kind"].as_str(),
        Some("cannelloni"),
        "{agent}"
    );
    for r in ["record.json", "record-tcp.json"] {
        let rec: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.path().join(r)).unwrap()).unwrap();
        assert_eq!(rec["status"], "completed", "{r}");
    }
}
