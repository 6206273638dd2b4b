//! The agent's durable state on the lab PC, in `spool_dir`: what must survive a crash of the
//! agent (or the PC) in the middle of a motion.
//!
//! Why it exists: an approval may move the rig at most once, and every motion must leave a
//! record. Before the first frame that can move a drive the agent writes a **started mark**
//! (`started/{job}.json`: job, execution id, rig, digest, time) and fsyncs it and its
//! directory; only then does it tell the service and move. While the plan runs, the measured
//! samples are appended to `started/{job}.samples.jsonl` (written through to the page cache
//! every 20 ms, which survives a killed process; not fsync'd, so a power cut may lose the
//! last ones). At the end, the record is written (fsync'd) and the mark removed. A mark found
//! at start-up is an execution that started and never finished: it becomes a `failed` record
//! ("agent stopped during execution") with the samples spooled, and the rig state of every
//! drive becomes *unknown*.
//!
//! `rig-state.json` holds, per node, where the agent last left the drive (its last measured
//! position) or why it does not know; the engine refuses a drive that is elsewhere or unknown
//! until an operator runs `redres-agent reset-faults --node N`, which is logged in
//! `operator.jsonl` and reported in the next record.

use crate::record::{DriveRecord, Event, ExecutionRecord, Outcome};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use uuid::Uuid;

/// The durable "started" mark of one execution.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct StartMark {
    /// The job.
    pub job: Uuid,
    /// The execution's id (given to the service's start, named by the record).
    pub execution_id: Uuid,
    /// The rig.
    pub rig: String,
    /// The approved digest.
    pub plan_sha256: String,
    /// When the mark was written (RFC 3339, UTC).
    pub started_at: String,
}

/// Where the agent last left one drive.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(rename_all = "snake_case")]
pub enum Known {
    /// At this position actual (0x6064), qc; `since` says which execution or operator action.
    At {
        /// Position, qc.
        position: i32,
        /// Where the value comes from.
        since: String,
    },
    /// Not known (an interrupted execution): the operator must look at the rig.
    Unknown {
        /// Why.
        why: String,
    },
}

/// Per node, where the agent last left it.
pub type RigState = BTreeMap<u8, Known>;

/// One measured sample as spooled while the plan runs.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct SpooledSample {
    /// Node.
    pub node: u8,
    /// Input name.
    pub input: String,
    /// s since the start frame (agent clock; SYNC time).
    pub t: f64,
    /// Position, input units.
    pub position: f64,
    /// Position, qc.
    pub counts: i32,
    /// Current, A.
    pub current: f64,
}

/// The spool directory.
#[derive(Clone, Debug)]
pub struct Spool {
    dir: PathBuf,
}

fn now_rfc3339() -> String {
    time::OffsetDateTime::now_utc()
        .format(&time::format_description::well_known::Rfc3339)
        .unwrap_or_default()
}

/// Writes `bytes` to `path` durably: a temporary file, fsync, rename, fsync of the directory.
pub fn write_durable(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let dir = path.parent().unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir)?;
    let tmp = path.with_extension("tmp");
    {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
    }
    std::fs::rename(&tmp, path)?;
    std::fs::File::open(dir)?.sync_all()
}

impl Spool {
    /// The spool in `dir` (created if missing).
    pub fn open(dir: impl Into<PathBuf>) -> std::io::Result<Self> {
        let dir = dir.into();
        std::fs::create_dir_all(dir.join("started"))?;
        Ok(Self { dir })
    }

    /// The directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    fn mark_path(&self, job: Uuid) -> PathBuf {
        self.dir.join("started").join(format!("{job}.json"))
    }

    /// The samples journal of `job`'s running execution.
    pub fn samples_path(&self, job: Uuid) -> PathBuf {
        self.dir
            .join("started")
            .join(format!("{job}.samples.jsonl"))
    }

    /// Writes the started mark of a new execution, fsync'd (file and directory) before it
    /// returns: call it before the first frame that can move a drive.
    pub fn mark_started(
        &self,
        job: Uuid,
        execution_id: Uuid,
        rig: &str,
        sha: &str,
    ) -> std::io::Result<StartMark> {
        let m = StartMark {
            job,
            execution_id,
            rig: rig.to_string(),
            plan_sha256: sha.to_string(),
            started_at: now_rfc3339(),
        };
        let _ = std::fs::remove_file(self.samples_path(job));
        write_durable(&self.mark_path(job), &serde_json::to_vec(&m)?)?;
        Ok(m)
    }

    /// Removes the mark of `job` (its record is durably queued) and its samples journal.
    pub fn clear_started(&self, job: Uuid) {
        let _ = std::fs::remove_file(self.samples_path(job));
        if std::fs::remove_file(self.mark_path(job)).is_ok() {
            if let Ok(d) = std::fs::File::open(self.dir.join("started")) {
                let _ = d.sync_all();
            }
        }
    }

    /// Marks left by executions that never finished (a crash), oldest first.
    pub fn interrupted(&self) -> std::io::Result<Vec<StartMark>> {
        let mut out = Vec::new();
        let mut files: Vec<PathBuf> = std::fs::read_dir(self.dir.join("started"))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| {
                p.extension().is_some_and(|e| e == "json")
                    && !p.to_string_lossy().ends_with(".samples.jsonl")
            })
            .collect();
        files.sort();
        for p in files {
            match serde_json::from_slice::<StartMark>(&std::fs::read(&p)?) {
                Ok(m) => out.push(m),
                Err(e) => tracing::error!(path = %p.display(), "unreadable started mark: {e}"),
            }
        }
        out.sort_by(|a, b| a.started_at.cmp(&b.started_at));
        Ok(out)
    }

    /// The samples spooled for `job` (lines that do not parse, e.g. one cut by the crash,
    /// are skipped).
    pub fn spooled_samples(&self, job: Uuid) -> Vec<SpooledSample> {
        std::fs::read_to_string(self.samples_path(job))
            .unwrap_or_default()
            .lines()
            .filter_map(|l| serde_json::from_str(l).ok())
            .collect()
    }

    /// The `failed` record of an interrupted execution, from its mark and its spooled samples.
    pub fn interrupted_record(&self, m: &StartMark) -> ExecutionRecord {
        let samples = self.spooled_samples(m.job);
        let mut drives: BTreeMap<u8, DriveRecord> = BTreeMap::new();
        for s in &samples {
            let d = drives.entry(s.node).or_insert_with(|| DriveRecord {
                node: s.node,
                input: s.input.clone(),
                ..Default::default()
            });
            d.t.push(s.t);
            d.position.push(s.position);
            d.position_counts.push(s.counts);
            d.current.push(s.current);
        }
        let last_t = samples
            .iter()
            .map(|s| s.t)
            .fold(f64::NEG_INFINITY, f64::max);
        let last = if samples.is_empty() {
            "started (mark written; no measured sample spooled: it stopped before or at the \
             start of the motion)"
                .to_string()
        } else {
            let pos: Vec<String> = drives
                .values()
                .map(|d| {
                    format!(
                        "node {} {} at {} qc",
                        d.node,
                        d.input,
                        d.position_counts.last().copied().unwrap_or_default()
                    )
                })
                .collect();
            format!(
                "in motion; last sample spooled at t = {last_t:.3} s: {}",
                pos.join(", ")
            )
        };
        let cause = format!(
            "agent stopped during execution {} (started {}); last state known: {last}. The \
             drives' own supervision (consumer heartbeat 0x1016, IPM buffer) stopped them; where \
             they stopped is unknown to the agent",
            m.execution_id, m.started_at
        );
        ExecutionRecord {
            status: Outcome::Failed,
            cause: Some(cause.clone()),
            rig: m.rig.clone(),
            plan_sha256: Some(m.plan_sha256.clone()),
            sample_period: None,
            events: vec![Event {
                t: if last_t.is_finite() { last_t } else { 0.0 },
                kind: "agent_stopped".into(),
                node: None,
                detail: cause,
            }],
            drives: drives.into_values().collect(),
            quick_stop: None,
            execution_id: Some(m.execution_id),
        }
    }

    fn rig_state_path(&self) -> PathBuf {
        self.dir.join("rig-state.json")
    }

    /// Where the agent last left each drive (empty when it never ran here).
    pub fn rig_state(&self) -> RigState {
        std::fs::read(self.rig_state_path())
            .ok()
            .and_then(|b| serde_json::from_slice(&b).ok())
            .unwrap_or_default()
    }

    /// Replaces the rig state, durably.
    pub fn set_rig_state(&self, s: &RigState) -> std::io::Result<()> {
        write_durable(&self.rig_state_path(), &serde_json::to_vec_pretty(s)?)
    }

    /// Updates the rig state after an execution that ran on the drives: each drive's last
    /// measured position (drives without samples keep what was known).
    pub fn record_positions(&self, rec: &ExecutionRecord, job: Uuid) -> std::io::Result<()> {
        let mut s = self.rig_state();
        for d in &rec.drives {
            if let Some(&p) = d.position_counts.last() {
                s.insert(
                    d.node,
                    Known::At {
                        position: p,
                        since: format!("end of job {job} ({:?})", rec.status),
                    },
                );
            }
        }
        self.set_rig_state(&s)
    }

    /// Appends one operator action to `operator.jsonl` (fsync'd).
    pub fn log_operator(&self, entry: &serde_json::Value) -> std::io::Result<()> {
        let mut f = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(self.dir.join("operator.jsonl"))?;
        let mut line = serde_json::to_vec(entry)?;
        line.push(b'\n');
        f.write_all(&line)?;
        f.sync_all()
    }

    /// Operator actions not yet reported in a record (and marks them reported).
    pub fn take_operator_log(&self) -> Vec<serde_json::Value> {
        let p = self.dir.join("operator.jsonl");
        let out: Vec<serde_json::Value> = std::fs::read_to_string(&p)
            .unwrap_or_default()
            .lines()
            .filter_map(|l| serde_json::from_str(l).ok())
            .collect();
        if !out.is_empty() {
            let done = self.dir.join("operator.reported.jsonl");
            if let Ok(mut f) = std::fs::OpenOptions::new()
                .create(true)
                .append(true)
                .open(done)
            {
                for e in &out {
                    let _ = writeln!(f, "{e}");
                }
                let _ = f.sync_all();
            }
            let _ = std::fs::remove_file(&p);
        }
        out
    }
}

/// Appends measured samples to the journal of a running execution (buffered; written through
/// to the OS every call of [`Journal::flush`]).
pub struct Journal {
    file: std::io::BufWriter<std::fs::File>,
    /// Samples already written, per node.
    pub written: BTreeMap<u8, usize>,
}

impl Journal {
    /// Opens (appends to) `path`.
    pub fn open(path: &Path) -> std::io::Result<Self> {
        let f = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(path)?;
        Ok(Self {
            file: std::io::BufWriter::new(f),
            written: BTreeMap::new(),
        })
    }

    /// Writes one sample (buffered).
    pub fn push(&mut self, s: &SpooledSample) {
        if let Ok(mut l) = serde_json::to_vec(s) {
            l.push(b'\n');
            let _ = self.file.write_all(&l);
        }
    }

    /// Hands the buffered lines to the OS (a killed process keeps them; no fsync).
    pub fn flush(&mut self) {
        let _ = self.file.flush();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_mark_left_behind_becomes_one_failed_record_with_the_spooled_samples() {
        let dir = tempfile::tempdir().unwrap();
        let sp = Spool::open(dir.path()).unwrap();
        let (job, eid) = (Uuid::now_v7(), Uuid::now_v7());
        sp.mark_started(job, eid, "rig-1", "ab").unwrap();
        let mut j = Journal::open(&sp.samples_path(job)).unwrap();
        for k in 0..3 {
            j.push(&SpooledSample {
                node: 4,
                input: "zeta1".into(),
                t: k as f64 * 0.005,
                position: 0.001 * k as f64,
                counts: 100 * k,
                current: 0.1,
            });
        }
        j.flush();
        drop(j);
        // a line cut by the crash
        std::fs::OpenOptions::new()
            .append(true)
            .open(sp.samples_path(job))
            .and_then(|mut f| f.write_all(b"{\"node\": 4, \"inp"))
            .unwrap();
        let marks = Spool::open(dir.path()).unwrap().interrupted().unwrap();
        assert_eq!(marks.len(), 1);
        assert_eq!((marks[0].job, marks[0].execution_id), (job, eid));
        let rec = sp.interrupted_record(&marks[0]);
        assert_eq!(rec.status, Outcome::Failed);
        assert_eq!(rec.execution_id, Some(eid));
        let cause = rec.cause.unwrap();
        assert!(cause.contains("agent stopped during execution"), "{cause}");
        assert!(cause.contains("node 4 zeta1 at 200 qc"), "{cause}");
        assert_eq!(rec.drives.len(), 1);
        assert_eq!(rec.drives[0].t.len(), 3);
        sp.clear_started(job);
        assert!(sp.interrupted().unwrap().is_empty());
    }

    #[test]
    fn rig_state_round_trips_and_operator_log_is_taken_once() {
        let dir = tempfile::tempdir().unwrap();
        let sp = Spool::open(dir.path()).unwrap();
        assert!(sp.rig_state().is_empty());
        let mut st = RigState::new();
        st.insert(
            1,
            Known::At {
                position: 5,
                since: "x".into(),
            },
        );
        st.insert(2, Known::Unknown { why: "y".into() });
        sp.set_rig_state(&st).unwrap();
        assert_eq!(sp.rig_state(), st);
        sp.log_operator(&serde_json::json!({"action": "reset-faults", "node": 1}))
            .unwrap();
        assert_eq!(sp.take_operator_log().len(), 1);
        assert!(sp.take_operator_log().is_empty());
    }
}
