//! `HttpService` against a minimal local HTTP/1.1 server: the INTERFACE.md paths and verbs,
//! the bearer token, 204 = no job, and errors surfacing as `Error::Service`.

use redres_agent::record::ExecutionRecord;
use redres_agent::service::{HttpService, ServiceClient};
use std::sync::{Arc, Mutex};
use tokio::io::{AsyncReadExt, AsyncWriteExt};

type Seen = Arc<Mutex<Vec<(String, String, String)>>>;

async fn serve(listener: tokio::net::TcpListener, seen: Seen, lease_status: u16) {
    loop {
        let Ok((mut s, _)) = listener.accept().await else {
            return;
        };
        let seen = seen.clone();
        tokio::spawn(async move {
            let mut buf = Vec::new();
            let mut tmp = [0u8; 4096];
            let (head, body) = loop {
                let n = s.read(&mut tmp).await.unwrap();
                if n == 0 {
                    return;
                }
                buf.extend_from_slice(&tmp[..n]);
                if let Some(i) = buf.windows(4).position(|w| w == b"\r\n\r\n") {
                    let head = String::from_utf8_lossy(&buf[..i]).to_string();
                    let len = head
                        .lines()
                        .find_map(|l| {
                            l.to_ascii_lowercase()
                                .strip_prefix("content-length:")
                                .map(|v| v.trim().parse::<usize>().unwrap())
                        })
                        .unwrap_or(0);
                    while buf.len() < i + 4 + len {
                        let n = s.read(&mut tmp).await.unwrap();
                        buf.extend_from_slice(&tmp[..n]);
                    }
                    break (
                        head,
                        String::from_utf8_lossy(&buf[i + 4..i + 4 + len]).to_string(),
                    );
                }
            };
            let line = head.lines().next().unwrap().to_string();
            let auth = head
                .lines()
                .find(|l| l.to_ascii_lowercase().starts_with("authorization:"))
                .unwrap_or("")
                .to_string();
            seen.lock().unwrap().push((line.clone(), auth, body));
            let (status, json) = if line.starts_with("POST /v1/agent/lease ") {
                if lease_status == 204 {
                    (204, String::new())
                } else {
                    (200, r#"{"job_id":"j-7","plan_sha256":"abc","approval":{"plan_sha256":"abc","rig":"rig-1"},"lease_expires_at":"2026-12-15T02:00:00Z","plan_url":"/v1/jobs/j-7/plan"}"#.to_string())
                }
            } else if line.starts_with("GET /v1/jobs/j-7/plan ") {
                (200, r#"{"t":[0,0.005],"feasible":true}"#.to_string())
            } else if line.starts_with("POST /v1/jobs/j-7/executions ") {
                (201, r#"{"status":"refused"}"#.to_string())
            } else {
                (404, r#"{"code":"not_found"}"#.to_string())
            };
            let resp = format!(
                "HTTP/1.1 {status} X\r\ncontent-type: application/json\r\ncontent-length: {}\r\nconnection: close\r\n\r\n{json}",
                json.len()
            );
            let _ = s.write_all(resp.as_bytes()).await;
        });
    }
}

async fn start(lease_status: u16) -> (HttpService, Seen) {
    let l = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let url = format!("http://{}", l.local_addr().unwrap());
    let seen: Seen = Arc::default();
    tokio::spawn(serve(l, seen.clone(), lease_status));
    (HttpService::new(&url, "tok-123").unwrap(), seen)
}

#[tokio::test]
async fn lease_fetch_upload_follow_interface_md() {
    let (svc, seen) = start(200).await;
    let lease = svc.lease("rig-1").await.unwrap().unwrap();
    assert_eq!(
        (lease.job_id.as_str(), lease.plan_sha256.as_str()),
        ("j-7", "abc")
    );
    let plan = svc.fetch_plan("j-7").await.unwrap();
    assert_eq!(plan["feasible"], true);
    let rec = ExecutionRecord::refused("rig-1", Some("abc".into()), "test".into());
    svc.upload_execution("j-7", &rec).await.unwrap();
    let e = svc.fetch_plan("nope").await.unwrap_err().to_string();
    assert!(e.contains("404"), "{e}");
    let seen = seen.lock().unwrap().clone();
    assert!(seen[0].0.starts_with("POST /v1/agent/lease "));
    assert_eq!(
        serde_json::from_str::<serde_json::Value>(&seen[0].2).unwrap(),
        serde_json::json!({"rig": "rig-1"})
    );
    assert!(seen
        .iter()
        .all(|(_, a, _)| a.eq_ignore_ascii_case("authorization: Bearer tok-123")));
    assert!(seen[2].0.starts_with("POST /v1/jobs/j-7/executions "));
    // The body is redres-api's ExecutionReport: exactly these fields.
    let body: serde_json::Value = serde_json::from_str(&seen[2].2).unwrap();
    let mut keys: Vec<&str> = body
        .as_object()
        .unwrap()
        .keys()
        .map(|k| k.as_str())
        .collect();
    keys.sort();
    assert_eq!(keys, ["events", "plan_sha256", "rig", "samples", "status"]);
    assert_eq!(body["status"], "failed");
    assert_eq!(body["plan_sha256"], "abc");
    assert_eq!(body["events"][0]["kind"], "refused");
    for e in body["events"].as_array().unwrap() {
        let mut k: Vec<&str> = e.as_object().unwrap().keys().map(|k| k.as_str()).collect();
        k.sort();
        assert_eq!(k, ["kind", "message", "t"]);
    }
}

#[tokio::test]
async fn no_job_is_none_and_unreachable_is_an_error() {
    let (svc, _) = start(204).await;
    assert!(svc.lease("rig-1").await.unwrap().is_none());
    let down = HttpService::new("http://127.0.0.1:9", "t").unwrap();
    assert!(down.lease("rig-1").await.is_err());
}
