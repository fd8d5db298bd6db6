//! Where jobs, their results and their series live. [`Store`] is the seam: the queue and the API
//! speak only to it, and every SQL statement stays behind it ([`sqlite::SqliteStore`] now, a
//! PostgreSQL store later).
//!
//! The queue protocol it implements: a job is `accepted`; a worker *claims* it (one atomic
//! update that sets `running`, a lease and a new attempt number), renews the lease with each
//! progress report, and completes it — results and status in one transaction, fenced by the
//! attempt number so a worker that lost its lease cannot overwrite a newer attempt. Expired
//! leases go back to `accepted`.

pub mod sqlite;

use async_trait::async_trait;
use serde::{Deserialize, Serialize};
use serde_json::Value;

/// The OGC job states.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    Accepted,
    Running,
    Successful,
    Failed,
    Dismissed,
}

impl Status {
    pub const ALL: [Status; 5] = [
        Status::Accepted,
        Status::Running,
        Status::Successful,
        Status::Failed,
        Status::Dismissed,
    ];

    pub fn as_str(self) -> &'static str {
        match self {
            Status::Accepted => "accepted",
            Status::Running => "running",
            Status::Successful => "successful",
            Status::Failed => "failed",
            Status::Dismissed => "dismissed",
        }
    }

    pub fn parse(s: &str) -> Option<Status> {
        Status::ALL.into_iter().find(|x| x.as_str() == s)
    }

    /// No further change but dismissal (which deletes the data).
    pub fn is_terminal(self) -> bool {
        matches!(
            self,
            Status::Successful | Status::Failed | Status::Dismissed
        )
    }
}

/// How a job is executed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// Runs on the simulation pool.
    Leaf,
    /// Fans out into leaf jobs and combines their results (a study).
    Composite,
}

impl Kind {
    pub fn as_str(self) -> &'static str {
        match self {
            Kind::Leaf => "leaf",
            Kind::Composite => "composite",
        }
    }
}

/// A job as stored.
#[derive(Debug, Clone, PartialEq)]
pub struct JobRow {
    /// Insertion order (the listing cursor).
    pub seq: i64,
    pub id: String,
    pub process_id: String,
    pub status: Status,
    pub request_key: String,
    /// The normalized request.
    pub inputs: Value,
    pub subscriber: Option<Value>,
    pub parent_id: Option<String>,
    /// 0–100.
    pub progress: i64,
    pub message: Option<String>,
    pub attempt: i64,
    pub created_ms: i64,
    pub started_ms: Option<i64>,
    pub updated_ms: i64,
    pub finished_ms: Option<i64>,
}

/// A job to insert.
#[derive(Debug, Clone)]
pub struct NewJob {
    pub id: String,
    pub process_id: String,
    pub kind: Kind,
    pub request_key: String,
    pub inputs: Value,
    pub subscriber: Option<Value>,
    pub parent_id: Option<String>,
    /// Who submitted it through the API (see `api::security`); `None` for a study's cases.
    pub client: Option<String>,
    pub now_ms: i64,
}

/// What a submission did.
#[derive(Debug, Clone)]
pub enum Submitted {
    Created(JobRow),
    /// A live or successful job with the same request key already exists.
    Existing(JobRow),
}

impl Submitted {
    pub fn row(&self) -> &JobRow {
        match self {
            Submitted::Created(r) | Submitted::Existing(r) => r,
        }
    }
}

/// A series as stored: columns named in `columns`, encoded as `encoding` says.
#[derive(Debug, Clone, PartialEq)]
pub struct SeriesBlob {
    pub interval_s: f64,
    pub rows: i64,
    pub columns: Vec<String>,
    pub encoding: String,
    pub data: Vec<u8>,
}

/// How a job ended.
#[derive(Debug, Clone)]
pub enum Finish {
    Successful {
        results: Value,
        series: Option<SeriesBlob>,
    },
    /// `problem` is the problem document its results answer with.
    Failed { problem: Value, message: String },
}

/// A finished job's stored document.
#[derive(Debug, Clone, PartialEq)]
pub struct StoredResult {
    pub document: Value,
    pub failed: bool,
}

/// A page of `GET /jobs`.
#[derive(Debug, Clone, Default)]
pub struct ListFilter {
    pub process_id: Option<String>,
    pub statuses: Vec<Status>,
    pub limit: i64,
    /// Only jobs older than this `seq` (newest first).
    pub before_seq: Option<i64>,
}

/// A progress report with the lease it renews.
#[derive(Debug, Clone)]
pub struct Heartbeat<'a> {
    pub id: &'a str,
    pub attempt: i64,
    pub progress: i64,
    pub message: &'a str,
    pub now_ms: i64,
    pub lease_until_ms: i64,
}

#[derive(Debug, thiserror::Error)]
#[error("store: {0}")]
pub struct StoreError(pub String);

impl From<sqlx::Error> for StoreError {
    fn from(e: sqlx::Error) -> Self {
        StoreError(e.to_string())
    }
}

impl From<serde_json::Error> for StoreError {
    fn from(e: serde_json::Error) -> Self {
        StoreError(format!("stored JSON: {e}"))
    }
}

pub type StoreResult<T> = Result<T, StoreError>;

/// Persistence of the job queue. Every method is one short transaction.
#[async_trait]
pub trait Store: Send + Sync + 'static {
    /// Inserts a job, or (with `dedup`) returns the newest job with the same request key that
    /// is accepted, running or successful. Atomic: two equal submissions create one job.
    async fn submit(&self, job: NewJob, dedup: bool) -> StoreResult<Submitted>;
    async fn get(&self, id: &str) -> StoreResult<Option<JobRow>>;
    /// Newest first.
    async fn list(&self, filter: &ListFilter) -> StoreResult<Vec<JobRow>>;
    /// Jobs per (process, status).
    async fn counts(&self) -> StoreResult<Vec<(String, Status, i64)>>;
    /// Accepted jobs submitted through the API (not a study's cases).
    async fn queue_depth(&self) -> StoreResult<i64>;
    /// Accepted jobs submitted by this client.
    async fn queued_by(&self, client: &str) -> StoreResult<i64>;
    /// Claims the oldest accepted job of this kind: `running`, a lease until `lease_until_ms`,
    /// attempt + 1.
    async fn claim(
        &self,
        kind: Kind,
        worker: &str,
        now_ms: i64,
        lease_until_ms: i64,
    ) -> StoreResult<Option<JobRow>>;
    /// Writes progress and renews the lease; `false` when the attempt no longer owns the job
    /// (dismissed, or its lease expired and another attempt took it).
    async fn heartbeat(&self, beat: Heartbeat<'_>) -> StoreResult<bool>;
    /// Finishes the attempt: status, results and series in one transaction; `false` (and
    /// nothing written) when the attempt no longer owns the job.
    async fn complete(
        &self,
        id: &str,
        attempt: i64,
        finish: Finish,
        now_ms: i64,
    ) -> StoreResult<bool>;
    /// Hands a running job back to the queue (shutdown).
    async fn release(
        &self,
        id: &str,
        attempt: i64,
        message: &str,
        now_ms: i64,
    ) -> StoreResult<bool>;
    /// Returns running jobs whose lease expired to the queue; how many.
    async fn requeue_expired(&self, now_ms: i64) -> StoreResult<u64>;
    /// Marks a job dismissed and deletes its results and series. `None`: no such job.
    async fn dismiss(&self, id: &str, now_ms: i64) -> StoreResult<Option<JobRow>>;
    async fn result(&self, id: &str) -> StoreResult<Option<StoredResult>>;
    async fn series(&self, id: &str) -> StoreResult<Option<SeriesBlob>>;
    /// Records that case `idx` of `parent` is answered by `child`.
    async fn link(&self, parent: &str, idx: i64, child: &str) -> StoreResult<()>;
    /// The linked cases of `parent`, by index, with their jobs.
    async fn links(&self, parent: &str) -> StoreResult<Vec<(i64, JobRow)>>;
    /// Bytes a job's stored rows take (inputs, results, series).
    async fn stored_bytes(&self, id: &str) -> StoreResult<i64>;
}
