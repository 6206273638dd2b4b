//! One conformance suite for every [`JobStore`] backend: each check is an async fn over
//! `Arc<dyn JobStore>`, and the `conformance!` macro runs it against SQLite (a temp dir) and
//! against the real PostgreSQL (a fresh database per test, see `pg/mod.rs`; unreachable = FAIL).
//! Lease expiry is exercised with short leases and sleeps well beyond them; nothing asserts on
//! wall-clock durations.

use std::collections::HashSet;
use std::sync::Arc;
use std::time::Duration;

use redres_api::{Approval, Execution, ExecutionReport, JobError, JobStatus};
use redres_model::Strategy;
use redres_service::store::postgres::PostgresStore;
use redres_service::store::sqlite::{Durability, SqliteStore};
use redres_service::store::{
    AddedExecution, ApproveOutcome, CancelOutcome, Inserted, JobStore, ListQuery, NewJob, Outcome,
    StartOutcome, SERVICE_RECORDER,
};
use serde_json::json;
use time::OffsetDateTime;
use uuid::Uuid;

type Store = Arc<dyn JobStore>;

const LONG: Duration = Duration::from_secs(60);
const SHORT: Duration = Duration::from_millis(50);

async fn expire() {
    // well past SHORT (and past a millisecond clock tick)
    tokio::time::sleep(Duration::from_millis(300)).await;
}

fn new_job(idem: Option<(&str, &str)>) -> NewJob {
    NewJob {
        id: Uuid::now_v7(),
        strategy: Strategy::DirectGlobal,
        request: r#"{"task":{},"strategy":"direct_global"}"#.into(),
        created_by: "planner".into(),
        created_at: OffsetDateTime::now_utc(),
        idempotency: idem.map(|(k, f)| (k.to_string(), f.to_string())),
    }
}

async fn add(s: &Store) -> Uuid {
    match s.insert(new_job(None)).await.unwrap() {
        Inserted::Created(r) => {
            assert_eq!(r.status, JobStatus::Queued);
            assert_eq!(r.attempts, 0);
            r.id
        }
        other => panic!("{other:?}"),
    }
}

fn plan_outcome(feasible: bool) -> Outcome {
    Outcome::Succeeded {
        plan: r#"{"feasible":true}"#.into(),
        sha256: "ab".repeat(32),
        feasible,
        summary: None,
    }
}

/// Insert, get, plan of a queued job, list order, cursor, status filter, counts.
async fn insert_get_list_counts(s: Store) {
    s.ping().await.unwrap();
    let ids: Vec<Uuid> = {
        let mut v = Vec::new();
        for _ in 0..5 {
            v.push(add(&s).await);
        }
        v
    };
    let r = s.get(ids[0]).await.unwrap().unwrap();
    assert_eq!(r.strategy, Strategy::DirectGlobal);
    assert_eq!(r.created_by, "planner");
    assert!(r.started_at.is_none() && r.finished_at.is_none() && r.lease_owner.is_none());
    assert!(s.get(Uuid::now_v7()).await.unwrap().is_none());
    assert!(s.plan(ids[0]).await.unwrap().is_none());
    assert_eq!(
        s.request(ids[0]).await.unwrap().as_deref(),
        Some(new_job(None).request.as_str()),
        "the request as inserted"
    );
    assert!(s.request(Uuid::now_v7()).await.unwrap().is_none());
    let page = s
        .list(&ListQuery {
            limit: 3,
            ..Default::default()
        })
        .await
        .unwrap();
    let got: Vec<Uuid> = page.iter().map(|r| r.id).collect();
    assert_eq!(got, vec![ids[4], ids[3], ids[2]], "newest first");
    let rest = s
        .list(&ListQuery {
            limit: 10,
            before: Some(ids[2]),
            ..Default::default()
        })
        .await
        .unwrap();
    assert_eq!(
        rest.iter().map(|r| r.id).collect::<Vec<_>>(),
        vec![ids[1], ids[0]]
    );
    let c = s.claim_next("w", LONG).await.unwrap().unwrap();
    assert_eq!(c.record.id, ids[0]);
    let running = s
        .list(&ListQuery {
            limit: 10,
            status: Some(JobStatus::Running),
            ..Default::default()
        })
        .await
        .unwrap();
    assert_eq!(running.len(), 1);
    let counts = s.counts().await.unwrap();
    assert_eq!(counts.len(), JobStatus::ALL.len());
    assert_eq!(counts[&JobStatus::Queued], 4);
    assert_eq!(counts[&JobStatus::Running], 1);
    assert_eq!(counts[&JobStatus::Succeeded], 0);
}

/// Same key + same request → the existing job; same key + other request → conflict.
async fn idempotency(s: Store) {
    let first = match s.insert(new_job(Some(("k1", "fp-a")))).await.unwrap() {
        Inserted::Created(r) => r,
        other => panic!("{other:?}"),
    };
    match s.insert(new_job(Some(("k1", "fp-a")))).await.unwrap() {
        Inserted::Existing(r) => assert_eq!(r.id, first.id),
        other => panic!("{other:?}"),
    }
    match s.insert(new_job(Some(("k1", "fp-b")))).await.unwrap() {
        Inserted::KeyConflict(id) => assert_eq!(id, first.id),
        other => panic!("{other:?}"),
    }
    let (r, fp) = s.find_idempotent("k1").await.unwrap().unwrap();
    assert_eq!((r.id, fp.as_str()), (first.id, "fp-a"));
    assert!(s.find_idempotent("k2").await.unwrap().is_none());
    // the losing inserts left no job behind
    assert_eq!(s.counts().await.unwrap()[&JobStatus::Queued], 1);
}

/// Concurrent inserts with one key create one job.
async fn idempotency_race(s: Store) {
    let tasks: Vec<_> = (0..8)
        .map(|_| {
            let s = s.clone();
            tokio::spawn(async move { s.insert(new_job(Some(("race", "fp")))).await.unwrap() })
        })
        .collect();
    let mut ids = HashSet::new();
    for t in tasks {
        match t.await.unwrap() {
            Inserted::Created(r) | Inserted::Existing(r) => ids.insert(r.id),
            Inserted::KeyConflict(_) => panic!("same fingerprint"),
        };
    }
    assert_eq!(ids.len(), 1);
    assert_eq!(s.counts().await.unwrap()[&JobStatus::Queued], 1);
}

/// Claims go oldest first, set the lease and count attempts; nothing left → None.
async fn claim_order_and_lease(s: Store) {
    let a = add(&s).await;
    let b = add(&s).await;
    let c1 = s.claim_next("w1", LONG).await.unwrap().unwrap();
    assert_eq!(c1.record.id, a);
    assert_eq!(c1.record.status, JobStatus::Running);
    assert_eq!(c1.record.attempts, 1);
    assert_eq!(c1.record.lease_owner.as_deref(), Some("w1"));
    assert!(c1.record.lease_expires_at.unwrap() > OffsetDateTime::now_utc());
    assert!(c1.record.started_at.is_some());
    assert!(c1.request.contains("direct_global"));
    let c2 = s.claim_next("w2", LONG).await.unwrap().unwrap();
    assert_eq!(c2.record.id, b);
    assert!(s.claim_next("w3", LONG).await.unwrap().is_none());
    // a live lease is not claimable
    assert!(s.claim_next("w3", LONG).await.unwrap().is_none());
}

/// Many workers claiming at once: every job is claimed exactly once.
async fn concurrent_claims_take_each_job_once(s: Store) {
    let n = 40;
    let mut ids = HashSet::new();
    for _ in 0..n {
        ids.insert(add(&s).await);
    }
    let tasks: Vec<_> = (0..8)
        .map(|w| {
            let s = s.clone();
            tokio::spawn(async move {
                let mut got = Vec::new();
                let me = format!("w{w}");
                while let Some(c) = s.claim_next(&me, LONG).await.unwrap() {
                    assert!(s
                        .complete(c.record.id, &me, plan_outcome(true))
                        .await
                        .unwrap());
                    got.push(c.record.id);
                }
                got
            })
        })
        .collect();
    let mut seen = Vec::new();
    for t in tasks {
        seen.extend(t.await.unwrap());
    }
    assert_eq!(seen.len(), n, "claims: {seen:?}");
    assert_eq!(seen.iter().copied().collect::<HashSet<_>>(), ids);
    for id in ids {
        assert_eq!(s.get(id).await.unwrap().unwrap().attempts, 1);
    }
}

/// A lease that is not renewed expires; another worker takes the job over; the first worker's
/// renew and complete are then refused.
async fn expired_lease_is_taken_over(s: Store) {
    let a = add(&s).await;
    let c = s.claim_next("w1", SHORT).await.unwrap().unwrap();
    assert!(s.renew(a, "w1", SHORT, 0.25).await.unwrap());
    assert_eq!(s.get(a).await.unwrap().unwrap().progress, 0.25);
    assert!(!s.renew(a, "intruder", LONG, 0.5).await.unwrap());
    expire().await;
    let t = s.claim_next("w2", LONG).await.unwrap().unwrap();
    assert_eq!(t.record.id, c.record.id);
    assert_eq!(t.record.attempts, 2);
    assert_eq!(t.record.lease_owner.as_deref(), Some("w2"));
    // progress is the furthest any attempt got: a new attempt does not take it back
    assert_eq!(t.record.progress, 0.25);
    assert!(s.renew(a, "w2", LONG, 0.1).await.unwrap());
    assert_eq!(s.get(a).await.unwrap().unwrap().progress, 0.25);
    assert!(s.renew(a, "w2", LONG, 0.3).await.unwrap());
    assert_eq!(s.get(a).await.unwrap().unwrap().progress, 0.3);
    assert!(!s.renew(a, "w1", LONG, 0.9).await.unwrap());
    assert!(!s.complete(a, "w1", plan_outcome(true)).await.unwrap());
    assert!(s.complete(a, "w2", plan_outcome(true)).await.unwrap());
    let r = s.get(a).await.unwrap().unwrap();
    assert_eq!(r.status, JobStatus::Succeeded);
    assert_eq!(r.attempts, 2);
}

/// A renewed lease stays valid past its first expiry.
async fn renewal_keeps_the_job(s: Store) {
    let a = add(&s).await;
    s.claim_next("w1", SHORT).await.unwrap().unwrap();
    assert!(s.renew(a, "w1", LONG, 0.1).await.unwrap());
    expire().await;
    assert!(s.claim_next("w2", LONG).await.unwrap().is_none());
    assert!(s.complete(a, "w1", plan_outcome(false)).await.unwrap());
}

/// Succeeded (plan, digest, feasibility), failed (error kept), cancelled; a second complete is
/// refused.
async fn complete_outcomes(s: Store) {
    let a = add(&s).await;
    let b = add(&s).await;
    let c = add(&s).await;
    for id in [a, b, c] {
        let got = s.claim_next("w", LONG).await.unwrap().unwrap();
        assert_eq!(got.record.id, id);
    }
    assert!(s.renew(b, "w", LONG, 0.4).await.unwrap());
    assert!(s.complete(a, "w", plan_outcome(false)).await.unwrap());
    let err = JobError {
        code: "time_limit".into(),
        message: "too long".into(),
        field: None,
    };
    assert!(s
        .complete(b, "w", Outcome::Failed(err.clone()))
        .await
        .unwrap());
    assert!(s.complete(c, "w", Outcome::Cancelled).await.unwrap());
    assert!(!s.complete(a, "w", plan_outcome(true)).await.unwrap());

    let ra = s.get(a).await.unwrap().unwrap();
    assert_eq!(ra.status, JobStatus::Succeeded);
    assert_eq!(ra.progress, 1.0);
    assert_eq!(ra.feasible, Some(false));
    assert_eq!(ra.plan_sha256.as_deref(), Some("ab".repeat(32).as_str()));
    assert!(ra.finished_at.is_some() && ra.lease_owner.is_none() && ra.lease_expires_at.is_none());
    assert_eq!(
        s.plan(a).await.unwrap().as_deref(),
        Some(r#"{"feasible":true}"#)
    );
    let rb = s.get(b).await.unwrap().unwrap();
    assert_eq!(rb.status, JobStatus::Failed);
    assert_eq!(rb.error, Some(err));
    assert_eq!(rb.progress, 0.4, "a failure keeps the last progress");
    assert!(s.plan(b).await.unwrap().is_none());
    assert_eq!(
        s.get(c).await.unwrap().unwrap().status,
        JobStatus::Cancelled
    );
}

/// Release gives a job back to the queue; only its holder can.
async fn release_requeues(s: Store) {
    let a = add(&s).await;
    s.claim_next("w1", LONG).await.unwrap().unwrap();
    assert!(!s.release(a, "w2").await.unwrap());
    assert!(s.release(a, "w1").await.unwrap());
    let r = s.get(a).await.unwrap().unwrap();
    assert_eq!(r.status, JobStatus::Queued);
    assert!(r.lease_owner.is_none());
    let again = s.claim_next("w2", LONG).await.unwrap().unwrap();
    assert_eq!((again.record.id, again.record.attempts), (a, 2));
}

/// Cancel: queued and running jobs are cancelled (the worker's result is then refused),
/// finished ones are left alone, unknown ids are not found.
async fn cancel_semantics(s: Store) {
    let q = add(&s).await;
    let r = add(&s).await;
    let claimed = s.claim_next("w", LONG).await.unwrap().unwrap();
    assert_eq!(claimed.record.id, q);
    // q is running now, r is queued
    match s.cancel(r, "alice", 0.0).await.unwrap() {
        CancelOutcome::Cancelled { record, was } => {
            assert_eq!(was, JobStatus::Queued);
            assert_eq!(record.status, JobStatus::Cancelled);
            let e = record.error.unwrap();
            assert_eq!(e.code, "cancelled");
            assert!(e.message.contains("alice"));
        }
        other => panic!("{other:?}"),
    }
    assert!(s.renew(q, "w", LONG, 0.5).await.unwrap());
    // the canceller saw 0.7 live: the cancelled record keeps it (and never goes below 0.5)
    match s.cancel(q, "alice", 0.7).await.unwrap() {
        CancelOutcome::Cancelled { was, record } => {
            assert_eq!(was, JobStatus::Running);
            assert_eq!(record.progress, 0.7);
        }
        other => panic!("{other:?}"),
    }
    assert!(!s.renew(q, "w", LONG, 0.5).await.unwrap());
    assert!(!s.complete(q, "w", plan_outcome(true)).await.unwrap());
    assert_eq!(
        s.get(q).await.unwrap().unwrap().status,
        JobStatus::Cancelled
    );
    assert!(matches!(
        s.cancel(q, "bob", 0.0).await.unwrap(),
        CancelOutcome::AlreadyFinished(_)
    ));
    assert!(matches!(
        s.cancel(Uuid::now_v7(), "bob", 0.0).await.unwrap(),
        CancelOutcome::NotFound
    ));
    assert!(s.claim_next("w", LONG).await.unwrap().is_none());
}

/// Recovery of expired leases: requeued, or failed as `abandoned` after `max_attempts`
/// starts; live leases are left alone.
async fn requeue_expired_orphans(s: Store) {
    let poisoned = add(&s).await;
    let orphan = add(&s).await;
    let live = add(&s).await;
    assert_eq!(
        s.claim_next("d1", SHORT).await.unwrap().unwrap().record.id,
        poisoned
    );
    expire().await;
    // its worker died: the expired job is claimable again, and is the oldest
    let again = s.claim_next("d2", SHORT).await.unwrap().unwrap();
    assert_eq!((again.record.id, again.record.attempts), (poisoned, 2));
    assert_eq!(
        s.claim_next("w", SHORT).await.unwrap().unwrap().record.id,
        orphan
    );
    assert_eq!(
        s.claim_next("alive", LONG)
            .await
            .unwrap()
            .unwrap()
            .record
            .id,
        live
    );
    expire().await;
    let rec = s.requeue_orphans(false, 2).await.unwrap();
    assert_eq!((rec.requeued, rec.abandoned), (1, 1), "{rec:?}");
    let p = s.get(poisoned).await.unwrap().unwrap();
    assert_eq!(p.status, JobStatus::Failed);
    assert_eq!(p.error.unwrap().code, "abandoned");
    assert!(p.lease_owner.is_none() && p.finished_at.is_some());
    let o = s.get(orphan).await.unwrap().unwrap();
    assert_eq!(o.status, JobStatus::Queued);
    assert!(o.lease_owner.is_none());
    let l = s.get(live).await.unwrap().unwrap();
    assert_eq!(l.status, JobStatus::Running);
    assert_eq!(l.lease_owner.as_deref(), Some("alive"));
    let rec = s.requeue_orphans(false, 2).await.unwrap();
    assert_eq!((rec.requeued, rec.abandoned), (0, 0));
}

/// `requeue_orphans(true, ..)` on a store this process owns alone: every running job.
async fn requeue_all_running_when_exclusive(s: Store) {
    let a = add(&s).await;
    let b = add(&s).await;
    s.claim_next("w", LONG).await.unwrap().unwrap();
    s.claim_next("w", LONG).await.unwrap().unwrap();
    let rec = s.requeue_orphans(true, 1).await.unwrap();
    assert_eq!((rec.requeued, rec.abandoned), (0, 2), "attempts 1 >= max 1");
    let c = add(&s).await;
    s.claim_next("w", LONG).await.unwrap().unwrap();
    let rec = s.requeue_orphans(true, 3).await.unwrap();
    assert_eq!((rec.requeued, rec.abandoned), (1, 0));
    assert_eq!(s.get(c).await.unwrap().unwrap().status, JobStatus::Queued);
    assert_eq!(s.get(a).await.unwrap().unwrap().status, JobStatus::Failed);
    assert_eq!(s.get(b).await.unwrap().unwrap().status, JobStatus::Failed);
}

fn approval(rig: &str, sha: &str) -> Approval {
    Approval {
        plan_sha256: sha.into(),
        approved_by: "approver".into(),
        approved_at: OffsetDateTime::now_utc(),
        rig: rig.into(),
    }
}

async fn succeeded(s: &Store, feasible: bool) -> Uuid {
    let id = add(s).await;
    let c = s.claim_next("w", LONG).await.unwrap().unwrap();
    assert_eq!(c.record.id, id);
    assert!(s.complete(id, "w", plan_outcome(feasible)).await.unwrap());
    id
}

/// Only succeeded feasible plans with the right digest are approved, once.
async fn approval_rules(s: Store) {
    let sha = "ab".repeat(32);
    let infeasible = succeeded(&s, false).await;
    let ok = succeeded(&s, true).await;
    let queued = add(&s).await;
    match s.approve(queued, approval("rig-1", &sha)).await.unwrap() {
        ApproveOutcome::NotApprovable(r) => assert_eq!(r.status, JobStatus::Queued),
        other => panic!("{other:?}"),
    }
    assert!(matches!(
        s.approve(infeasible, approval("rig-1", &sha))
            .await
            .unwrap(),
        ApproveOutcome::NotApprovable(_)
    ));
    assert!(matches!(
        s.approve(ok, approval("rig-1", &"cd".repeat(32)))
            .await
            .unwrap(),
        ApproveOutcome::NotApprovable(_)
    ));
    match s.approve(ok, approval("rig-1", &sha)).await.unwrap() {
        ApproveOutcome::Approved(r) => {
            let a = r.approval.unwrap();
            assert_eq!(
                (a.rig.as_str(), a.approved_by.as_str()),
                ("rig-1", "approver")
            );
        }
        other => panic!("{other:?}"),
    }
    match s.approve(ok, approval("rig-2", &sha)).await.unwrap() {
        ApproveOutcome::AlreadyApproved(r) => assert_eq!(r.approval.unwrap().rig, "rig-1"),
        other => panic!("{other:?}"),
    }
    assert!(matches!(
        s.approve(Uuid::now_v7(), approval("rig-1", &sha))
            .await
            .unwrap(),
        ApproveOutcome::NotFound
    ));
}

fn execution(job: Uuid, status: &str) -> Execution {
    let report: ExecutionReport = serde_json::from_value(json!({
        "rig": "rig-1", "plan_sha256": "ab".repeat(32), "status": status,
        "events": [{"t": 0.0, "kind": "started"}],
        "samples": [{"input": 4, "t": [0.0, 0.005], "current": [0.1, 0.12]}]
    }))
    .unwrap();
    Execution {
        id: Uuid::now_v7(),
        job_id: job,
        recorded_by: "agent".into(),
        recorded_at: OffsetDateTime::now_utc(),
        report,
    }
}

/// Agent leases: per rig, exclusive while live, re-leasable by the holder, free after expiry;
/// a final execution record ends them for good.
async fn agent_lease_and_executions(s: Store) {
    let sha = "ab".repeat(32);
    let j = succeeded(&s, true).await;
    assert!(s
        .lease_for_agent("rig-1", "a1", LONG)
        .await
        .unwrap()
        .is_none());
    s.approve(j, approval("rig-1", &sha)).await.unwrap();
    assert!(s
        .lease_for_agent("rig-2", "a1", LONG)
        .await
        .unwrap()
        .is_none());
    let l = s
        .lease_for_agent("rig-1", "a1", SHORT)
        .await
        .unwrap()
        .unwrap();
    assert_eq!(l.id, j);
    assert_eq!(l.agent_lease_owner.as_deref(), Some("a1"));
    assert!(s
        .lease_for_agent("rig-1", "a2", LONG)
        .await
        .unwrap()
        .is_none());
    assert_eq!(
        s.lease_for_agent("rig-1", "a1", SHORT)
            .await
            .unwrap()
            .unwrap()
            .id,
        j
    );
    expire().await;
    let l2 = s
        .lease_for_agent("rig-1", "a2", LONG)
        .await
        .unwrap()
        .unwrap();
    assert_eq!(l2.agent_lease_owner.as_deref(), Some("a2"));

    let progress = execution(j, "running");
    s.add_execution(&progress, false).await.unwrap();
    assert!(!s.get(j).await.unwrap().unwrap().executed);
    let done = execution(j, "completed");
    s.add_execution(&done, true).await.unwrap();
    let r = s.get(j).await.unwrap().unwrap();
    assert!(r.executed);
    assert!(r.agent_lease_owner.is_none());
    assert!(s
        .lease_for_agent("rig-1", "a2", LONG)
        .await
        .unwrap()
        .is_none());
    let ex = s.executions(j).await.unwrap();
    assert_eq!(ex.len(), 2);
    assert_eq!(ex[0].id, progress.id);
    assert_eq!(ex[1].report, done.report);
    assert_eq!(ex[1].recorded_by, "agent");
    assert!(s.executions(Uuid::now_v7()).await.unwrap().is_empty());
}

/// Issue 23: a started execution spends the approval (never leased again, not by its holder
/// either); its lease expiring without a record makes exactly one service record with the
/// execution's id, which the agent's own final record then replaces (still one); a retry of
/// the same record is answered with the stored one; a new approval is possible once the run
/// has its record, and clears the start.
async fn execution_start_spends_the_approval(s: Store) {
    let sha = "ab".repeat(32);
    let j = succeeded(&s, true).await;
    s.approve(j, approval("rig-1", &sha)).await.unwrap();
    let eid = Uuid::now_v7();
    // Not leased: no start.
    assert!(matches!(
        s.start_execution(j, "a1", eid, SHORT).await.unwrap(),
        StartOutcome::Refused(_)
    ));
    s.lease_for_agent("rig-1", "a1", LONG)
        .await
        .unwrap()
        .unwrap();
    // Another agent cannot start it.
    assert!(matches!(
        s.start_execution(j, "a2", eid, SHORT).await.unwrap(),
        StartOutcome::Refused(_)
    ));
    match s.start_execution(j, "a1", eid, SHORT).await.unwrap() {
        StartOutcome::Started(r) => {
            assert_eq!(r.execution_id, Some(eid));
            assert!(r.execution_started_at.is_some());
        }
        other => panic!("{other:?}"),
    }
    // The same start again (a lost answer): the same; another id: refused.
    assert!(matches!(
        s.start_execution(j, "a1", eid, SHORT).await.unwrap(),
        StartOutcome::Started(_)
    ));
    assert!(matches!(
        s.start_execution(j, "a1", Uuid::now_v7(), SHORT)
            .await
            .unwrap(),
        StartOutcome::Refused(_)
    ));
    // Spent: never leased again, by its holder either.
    assert!(s
        .lease_for_agent("rig-1", "a1", LONG)
        .await
        .unwrap()
        .is_none());
    // Not yet expired (SHORT from the start): at most this one, never twice (checked below).
    expire().await;
    assert!(s
        .lease_for_agent("rig-1", "a2", LONG)
        .await
        .unwrap()
        .is_none());
    let lost_recs = s.expire_started(|_| lost()).await.unwrap();
    assert_eq!(lost_recs.len(), 1);
    assert_eq!(lost_recs[0].id, eid);
    assert!(
        s.expire_started(|_| lost()).await.unwrap().is_empty(),
        "once"
    );
    let ex = s.executions(j).await.unwrap();
    assert_eq!(ex.len(), 1);
    assert_eq!(ex[0].recorded_by, SERVICE_RECORDER);
    assert!(s.get(j).await.unwrap().unwrap().executed);
    // The agent's own final record replaces the presumption; a retry is answered with it.
    let mut mine = execution(j, "failed");
    mine.id = eid;
    assert!(matches!(
        s.add_execution(&mine, true).await.unwrap(),
        AddedExecution::Replaced(_)
    ));
    let mut again = execution(j, "completed");
    again.id = eid;
    match s.add_execution(&again, true).await.unwrap() {
        AddedExecution::Existing(e) => assert_eq!(e.report, mine.report),
        other => panic!("{other:?}"),
    }
    let ex = s.executions(j).await.unwrap();
    assert_eq!(ex.len(), 1, "one record per execution id");
    assert_eq!(ex[0].recorded_by, "agent");
    // A new approval for a run that has its record: the start is cleared, leasable again.
    match s.approve(j, approval("rig-1", &sha)).await.unwrap() {
        ApproveOutcome::Approved(r) => {
            assert!(!r.executed);
            assert_eq!(r.execution_id, None);
        }
        other => panic!("{other:?}"),
    }
    assert!(matches!(
        s.approve(j, approval("rig-1", &sha)).await.unwrap(),
        ApproveOutcome::AlreadyApproved(_)
    ));
    assert_eq!(
        s.lease_for_agent("rig-1", "a1", LONG)
            .await
            .unwrap()
            .unwrap()
            .id,
        j
    );
}

fn lost() -> ExecutionReport {
    serde_json::from_value(json!({
        "rig": "rig-1", "plan_sha256": "ab".repeat(32), "status": "failed",
        "events": [{"t": 0.0, "kind": "agent_lost"}]
    }))
    .unwrap()
}

async fn with_sqlite<F, Fut>(body: F)
where
    F: FnOnce(Store) -> Fut,
    Fut: std::future::Future<Output = ()>,
{
    let dir = tempfile::tempdir().unwrap();
    let s = SqliteStore::open(dir.path(), Durability::Normal)
        .await
        .unwrap();
    let s: Store = Arc::new(s);
    body(s.clone()).await;
    s.close().await;
}

async fn with_postgres<F, Fut>(exclusive: bool, body: F)
where
    F: FnOnce(Store) -> Fut + Send + 'static,
    Fut: std::future::Future<Output = ()> + Send + 'static,
{
    crate::pg::with_db(move |url| async move {
        let s = PostgresStore::connect(&url, 8)
            .await
            .unwrap()
            .exclusive(exclusive);
        let s: Store = Arc::new(s);
        body(s.clone()).await;
        s.close().await;
    })
    .await;
}

macro_rules! conformance {
    ($($name:ident),* $(,)?) => {
        mod sqlite {
            $(
                #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
                async fn $name() {
                    super::with_sqlite(super::$name).await;
                }
            )*
        }
        mod postgres {
            $(
                #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
                async fn $name() {
                    super::with_postgres(true, super::$name).await;
                }
            )*
        }
    };
}

conformance!(
    insert_get_list_counts,
    idempotency,
    idempotency_race,
    claim_order_and_lease,
    concurrent_claims_take_each_job_once,
    expired_lease_is_taken_over,
    renewal_keeps_the_job,
    complete_outcomes,
    release_requeues,
    cancel_semantics,
    requeue_expired_orphans,
    requeue_all_running_when_exclusive,
    approval_rules,
    agent_lease_and_executions,
    execution_start_spends_the_approval,
);

/// A shared PostgreSQL store (the default) never requeues a job whose lease is live, even when
/// asked for "all running": another replica may be solving it.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn postgres_shared_store_keeps_live_leases_at_startup() {
    with_postgres(false, |s| async move {
        let a = add(&s).await;
        s.claim_next("other-replica", LONG).await.unwrap().unwrap();
        let rec = s.requeue_orphans(true, 3).await.unwrap();
        assert_eq!((rec.requeued, rec.abandoned), (0, 0));
        let r = s.get(a).await.unwrap().unwrap();
        assert_eq!(r.status, JobStatus::Running);
        assert_eq!(r.lease_owner.as_deref(), Some("other-replica"));
    })
    .await;
}

/// Two stores (two replicas' pools) on one database, claiming concurrently: each job once.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn postgres_two_pools_claim_each_job_once() {
    crate::pg::with_db(|url| async move {
        let s1: Store = Arc::new(PostgresStore::connect(&url, 4).await.unwrap());
        let s2: Store = Arc::new(PostgresStore::connect(&url, 4).await.unwrap());
        let n = 60;
        for _ in 0..n {
            add(&s1).await;
        }
        let mut tasks = Vec::new();
        for (k, s) in [s1.clone(), s2.clone()].into_iter().enumerate() {
            for w in 0..4 {
                let s = s.clone();
                tasks.push(tokio::spawn(async move {
                    let me = format!("r{k}-w{w}");
                    let mut got = Vec::new();
                    while let Some(c) = s.claim_next(&me, LONG).await.unwrap() {
                        assert!(s
                            .complete(c.record.id, &me, plan_outcome(true))
                            .await
                            .unwrap());
                        got.push(c.record.id);
                    }
                    got
                }));
            }
        }
        let mut all = Vec::new();
        for t in tasks {
            all.extend(t.await.unwrap());
        }
        assert_eq!(all.len(), n);
        assert_eq!(all.iter().collect::<HashSet<_>>().len(), n);
        let c = s1.counts().await.unwrap();
        assert_eq!(c[&JobStatus::Succeeded], n as u64);
        s1.close().await;
        s2.close().await;
    })
    .await;
}
