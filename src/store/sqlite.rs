//! The SQLite store: one database file in WAL mode (readers never block the writer), a busy
//! timeout so concurrent writers wait for each other instead of failing, and the schema in
//! `migrations/`.
//!
//! Every transaction begins with its write, so SQLite takes the write lock at the first
//! statement (waiting up to the busy timeout) rather than failing to upgrade a read snapshot.

use std::path::Path;
use std::str::FromStr;
use std::time::Duration;

use async_trait::async_trait;
use serde_json::Value;
use sqlx::sqlite::{
    SqliteConnectOptions, SqliteJournalMode, SqlitePoolOptions, SqliteRow, SqliteSynchronous,
};
use sqlx::{AssertSqlSafe, Row, SqlitePool};

use super::{
    Finish, Heartbeat, JobRow, Kind, ListFilter, NewJob, SeriesBlob, Status, Store, StoreError,
    StoreResult, StoredResult, Submitted,
};

/// The columns [`job_row`] reads, in one place for every SELECT and RETURNING.
macro_rules! job_columns {
    () => {
        "seq, id, process_id, status, request_key, inputs, subscriber, parent_id, progress, \
         message, attempt, created, started, updated, finished"
    };
}

/// Statuses a submission deduplicates against: a failed or dismissed job is run again.
const REUSABLE: &str = "('accepted', 'running', 'successful')";

#[derive(Clone)]
pub struct SqliteStore {
    pool: SqlitePool,
}

impl SqliteStore {
    /// Opens (creating if needed) the database file and applies the migrations.
    pub async fn open(path: &Path) -> StoreResult<SqliteStore> {
        let options = SqliteConnectOptions::from_str("sqlite:")?
            .filename(path)
            .create_if_missing(true)
            .journal_mode(SqliteJournalMode::Wal)
            // WAL + NORMAL: a commit survives a process crash; only an OS crash may lose the
            // last transactions, never corrupt the file.
            .synchronous(SqliteSynchronous::Normal)
            .busy_timeout(Duration::from_secs(5))
            .foreign_keys(true);
        // SQLite serializes writers anyway; WAL lets readers run beside them, so the pool is
        // sized for concurrent status polls.
        let pool = SqlitePoolOptions::new()
            .max_connections(8)
            .connect_with(options)
            .await?;
        sqlx::migrate!("./migrations")
            .run(&pool)
            .await
            .map_err(|e| StoreError(format!("migrations: {e}")))?;
        Ok(SqliteStore { pool })
    }

    async fn by_id(&self, id: &str) -> StoreResult<Option<JobRow>> {
        let row = sqlx::query(concat!(
            "SELECT ",
            job_columns!(),
            " FROM jobs WHERE id = ?"
        ))
        .bind(id)
        .fetch_optional(&self.pool)
        .await?;
        row.as_ref().map(job_row).transpose()
    }

    async fn newest_reusable(&self, key: &str) -> StoreResult<Option<JobRow>> {
        let row = sqlx::query(concat!(
            "SELECT ",
            job_columns!(),
            " FROM jobs WHERE request_key = ? AND status IN ('accepted', 'running', 'successful') \
             ORDER BY seq DESC LIMIT 1"
        ))
        .bind(key)
        .fetch_optional(&self.pool)
        .await?;
        row.as_ref().map(job_row).transpose()
    }
}

fn json_text(v: &Value) -> String {
    serde_json::to_string(v).expect("JSON values serialize")
}

fn job_row(row: &SqliteRow) -> StoreResult<JobRow> {
    let status: String = row.try_get("status")?;
    let inputs: String = row.try_get("inputs")?;
    let subscriber: Option<String> = row.try_get("subscriber")?;
    Ok(JobRow {
        seq: row.try_get("seq")?,
        id: row.try_get("id")?,
        process_id: row.try_get("process_id")?,
        status: Status::parse(&status)
            .ok_or_else(|| StoreError(format!("unknown status {status:?}")))?,
        request_key: row.try_get("request_key")?,
        inputs: serde_json::from_str(&inputs)?,
        subscriber: subscriber.map(|s| serde_json::from_str(&s)).transpose()?,
        parent_id: row.try_get("parent_id")?,
        progress: row.try_get("progress")?,
        message: row.try_get("message")?,
        attempt: row.try_get("attempt")?,
        created_ms: row.try_get("created")?,
        started_ms: row.try_get("started")?,
        updated_ms: row.try_get("updated")?,
        finished_ms: row.try_get("finished")?,
    })
}

#[async_trait]
impl Store for SqliteStore {
    async fn submit(&self, job: NewJob, dedup: bool) -> StoreResult<Submitted> {
        // One INSERT … WHERE NOT EXISTS: atomic, so two equal submissions racing each other
        // create one job. A reusable job may be dismissed between the INSERT and the SELECT
        // that fetches it; then try again.
        for _ in 0..3 {
            let inserted = sqlx::query(AssertSqlSafe(format!(
                "INSERT INTO jobs (id, process_id, kind, status, request_key, inputs, subscriber, \
                 parent_id, client, created, updated) \
                 SELECT ?, ?, ?, 'accepted', ?, ?, ?, ?, ?, ?, ? \
                 WHERE ? = 0 OR NOT EXISTS \
                 (SELECT 1 FROM jobs WHERE request_key = ? AND status IN {REUSABLE})"
            )))
            .bind(&job.id)
            .bind(&job.process_id)
            .bind(job.kind.as_str())
            .bind(&job.request_key)
            .bind(json_text(&job.inputs))
            .bind(job.subscriber.as_ref().map(json_text))
            .bind(&job.parent_id)
            .bind(&job.client)
            .bind(job.now_ms)
            .bind(job.now_ms)
            .bind(dedup as i64)
            .bind(&job.request_key)
            .execute(&self.pool)
            .await?;
            if inserted.rows_affected() == 1 {
                let row = self
                    .by_id(&job.id)
                    .await?
                    .ok_or_else(|| StoreError("an inserted job vanished".into()))?;
                return Ok(Submitted::Created(row));
            }
            if let Some(row) = self.newest_reusable(&job.request_key).await? {
                return Ok(Submitted::Existing(row));
            }
        }
        Err(StoreError(
            "the job was dismissed while it was being submitted again; retry".into(),
        ))
    }

    async fn get(&self, id: &str) -> StoreResult<Option<JobRow>> {
        self.by_id(id).await
    }

    async fn list(&self, filter: &ListFilter) -> StoreResult<Vec<JobRow>> {
        // Built from fixed fragments only; every value is bound.
        let mut sql = String::from(concat!("SELECT ", job_columns!(), " FROM jobs WHERE 1 = 1"));
        if filter.process_id.is_some() {
            sql.push_str(" AND process_id = ?");
        }
        if !filter.statuses.is_empty() {
            sql.push_str(" AND status IN (");
            sql.push_str(&vec!["?"; filter.statuses.len()].join(", "));
            sql.push(')');
        }
        if filter.before_seq.is_some() {
            sql.push_str(" AND seq < ?");
        }
        sql.push_str(" ORDER BY seq DESC LIMIT ?");
        let mut q = sqlx::query(AssertSqlSafe(sql));
        if let Some(p) = &filter.process_id {
            q = q.bind(p.clone());
        }
        for s in &filter.statuses {
            q = q.bind(s.as_str());
        }
        if let Some(b) = filter.before_seq {
            q = q.bind(b);
        }
        q = q.bind(filter.limit);
        let rows = q.fetch_all(&self.pool).await?;
        rows.iter().map(job_row).collect()
    }

    async fn counts(&self) -> StoreResult<Vec<(String, Status, i64)>> {
        let rows = sqlx::query(
            "SELECT process_id, status, COUNT(*) AS n FROM jobs GROUP BY process_id, status",
        )
        .fetch_all(&self.pool)
        .await?;
        rows.iter()
            .map(|r| {
                let status: String = r.try_get("status")?;
                Ok((
                    r.try_get("process_id")?,
                    Status::parse(&status)
                        .ok_or_else(|| StoreError(format!("unknown status {status:?}")))?,
                    r.try_get("n")?,
                ))
            })
            .collect()
    }

    async fn queue_depth(&self) -> StoreResult<i64> {
        let n: i64 = sqlx::query_scalar(
            "SELECT COUNT(*) FROM jobs WHERE status = 'accepted' AND parent_id IS NULL",
        )
        .fetch_one(&self.pool)
        .await?;
        Ok(n)
    }

    async fn queued_by(&self, client: &str) -> StoreResult<i64> {
        let n: i64 = sqlx::query_scalar(
            "SELECT COUNT(*) FROM jobs WHERE client = ? AND status = 'accepted'",
        )
        .bind(client)
        .fetch_one(&self.pool)
        .await?;
        Ok(n)
    }

    async fn claim(
        &self,
        kind: Kind,
        worker: &str,
        now_ms: i64,
        lease_until_ms: i64,
    ) -> StoreResult<Option<JobRow>> {
        // One UPDATE … RETURNING: the claim is atomic, two workers never get the same job.
        let row = sqlx::query(concat!(
            "UPDATE jobs SET status = 'running', attempt = attempt + 1, lease_until = ?, \
             worker = ?, started = COALESCE(started, ?), updated = ?, message = 'started' \
             WHERE seq = (SELECT seq FROM jobs WHERE status = 'accepted' AND kind = ? \
             ORDER BY seq LIMIT 1) RETURNING ",
            job_columns!()
        ))
        .bind(lease_until_ms)
        .bind(worker)
        .bind(now_ms)
        .bind(now_ms)
        .bind(kind.as_str())
        .fetch_optional(&self.pool)
        .await?;
        row.as_ref().map(job_row).transpose()
    }

    async fn heartbeat(&self, b: Heartbeat<'_>) -> StoreResult<bool> {
        let r = sqlx::query(
            "UPDATE jobs SET progress = ?, message = ?, updated = ?, lease_until = ? \
             WHERE id = ? AND attempt = ? AND status = 'running'",
        )
        .bind(b.progress)
        .bind(b.message)
        .bind(b.now_ms)
        .bind(b.lease_until_ms)
        .bind(b.id)
        .bind(b.attempt)
        .execute(&self.pool)
        .await?;
        Ok(r.rows_affected() == 1)
    }

    async fn complete(
        &self,
        id: &str,
        attempt: i64,
        finish: Finish,
        now_ms: i64,
    ) -> StoreResult<bool> {
        let (status, message, progress) = match &finish {
            Finish::Successful { .. } => (Status::Successful, "finished".to_owned(), Some(100)),
            Finish::Failed { message, .. } => (Status::Failed, message.clone(), None),
        };
        let mut tx = self.pool.begin().await?;
        // The fence: only the attempt that owns the running job may finish it.
        let r = sqlx::query(
            "UPDATE jobs SET status = ?, message = ?, progress = COALESCE(?, progress), \
             updated = ?, finished = ?, lease_until = NULL \
             WHERE id = ? AND attempt = ? AND status = 'running'",
        )
        .bind(status.as_str())
        .bind(&message)
        .bind(progress)
        .bind(now_ms)
        .bind(now_ms)
        .bind(id)
        .bind(attempt)
        .execute(&mut *tx)
        .await?;
        if r.rows_affected() != 1 {
            tx.rollback().await?;
            return Ok(false);
        }
        let (document, failed, series) = match finish {
            Finish::Successful { results, series } => (results, false, series),
            Finish::Failed { problem, .. } => (problem, true, None),
        };
        sqlx::query("INSERT OR REPLACE INTO results (job_id, document, failed) VALUES (?, ?, ?)")
            .bind(id)
            .bind(json_text(&document))
            .bind(failed as i64)
            .execute(&mut *tx)
            .await?;
        if let Some(s) = series {
            sqlx::query(
                "INSERT OR REPLACE INTO series (job_id, interval_s, rows, columns, encoding, data) \
                 VALUES (?, ?, ?, ?, ?, ?)",
            )
            .bind(id)
            .bind(s.interval_s)
            .bind(s.rows)
            .bind(json_text(&Value::from(s.columns)))
            .bind(s.encoding)
            .bind(s.data)
            .execute(&mut *tx)
            .await?;
        }
        tx.commit().await?;
        Ok(true)
    }

    async fn release(
        &self,
        id: &str,
        attempt: i64,
        message: &str,
        now_ms: i64,
    ) -> StoreResult<bool> {
        let r = sqlx::query(
            "UPDATE jobs SET status = 'accepted', lease_until = NULL, worker = NULL, message = ?, \
             updated = ? WHERE id = ? AND attempt = ? AND status = 'running'",
        )
        .bind(message)
        .bind(now_ms)
        .bind(id)
        .bind(attempt)
        .execute(&self.pool)
        .await?;
        Ok(r.rows_affected() == 1)
    }

    async fn requeue_expired(&self, now_ms: i64) -> StoreResult<u64> {
        let r = sqlx::query(
            "UPDATE jobs SET status = 'accepted', lease_until = NULL, worker = NULL, \
             message = 'lease expired: back in the queue', updated = ? \
             WHERE status = 'running' AND lease_until < ?",
        )
        .bind(now_ms)
        .bind(now_ms)
        .execute(&self.pool)
        .await?;
        Ok(r.rows_affected())
    }

    async fn dismiss(&self, id: &str, now_ms: i64) -> StoreResult<Option<JobRow>> {
        let mut tx = self.pool.begin().await?;
        let r = sqlx::query(
            "UPDATE jobs SET status = 'dismissed', message = 'dismissed', updated = ?, \
             finished = COALESCE(finished, ?), lease_until = NULL WHERE id = ?",
        )
        .bind(now_ms)
        .bind(now_ms)
        .bind(id)
        .execute(&mut *tx)
        .await?;
        if r.rows_affected() == 0 {
            tx.rollback().await?;
            return Ok(None);
        }
        for sql in [
            "DELETE FROM results WHERE job_id = ?",
            "DELETE FROM series WHERE job_id = ?",
        ] {
            sqlx::query(sql).bind(id).execute(&mut *tx).await?;
        }
        tx.commit().await?;
        self.by_id(id).await
    }

    async fn result(&self, id: &str) -> StoreResult<Option<StoredResult>> {
        let row = sqlx::query("SELECT document, failed FROM results WHERE job_id = ?")
            .bind(id)
            .fetch_optional(&self.pool)
            .await?;
        row.map(|r| {
            let document: String = r.try_get("document")?;
            let failed: i64 = r.try_get("failed")?;
            Ok(StoredResult {
                document: serde_json::from_str(&document)?,
                failed: failed != 0,
            })
        })
        .transpose()
    }

    async fn series(&self, id: &str) -> StoreResult<Option<SeriesBlob>> {
        let row = sqlx::query(
            "SELECT interval_s, rows, columns, encoding, data FROM series WHERE job_id = ?",
        )
        .bind(id)
        .fetch_optional(&self.pool)
        .await?;
        row.map(|r| {
            let columns: String = r.try_get("columns")?;
            Ok(SeriesBlob {
                interval_s: r.try_get("interval_s")?,
                rows: r.try_get("rows")?,
                columns: serde_json::from_str(&columns)?,
                encoding: r.try_get("encoding")?,
                data: r.try_get("data")?,
            })
        })
        .transpose()
    }

    async fn link(&self, parent: &str, idx: i64, child: &str) -> StoreResult<()> {
        sqlx::query("INSERT OR REPLACE INTO job_links (parent_id, idx, child_id) VALUES (?, ?, ?)")
            .bind(parent)
            .bind(idx)
            .bind(child)
            .execute(&self.pool)
            .await?;
        Ok(())
    }

    async fn links(&self, parent: &str) -> StoreResult<Vec<(i64, JobRow)>> {
        let rows = sqlx::query(concat!(
            "SELECT l.idx AS idx, ",
            "j.seq, j.id, j.process_id, j.status, j.request_key, j.inputs, j.subscriber, \
             j.parent_id, j.progress, j.message, j.attempt, j.created, j.started, j.updated, \
             j.finished",
            " FROM job_links l JOIN jobs j ON j.id = l.child_id WHERE l.parent_id = ? ORDER BY l.idx"
        ))
        .bind(parent)
        .fetch_all(&self.pool)
        .await?;
        rows.iter()
            .map(|r| Ok((r.try_get("idx")?, job_row(r)?)))
            .collect()
    }

    async fn stored_bytes(&self, id: &str) -> StoreResult<i64> {
        let n: Option<i64> = sqlx::query_scalar(
            "SELECT length(inputs) + COALESCE(length(subscriber), 0) \
             + COALESCE((SELECT length(document) FROM results WHERE job_id = jobs.id), 0) \
             + COALESCE((SELECT length(data) + length(columns) FROM series WHERE job_id = jobs.id), 0) \
             FROM jobs WHERE id = ?",
        )
        .bind(id)
        .fetch_optional(&self.pool)
        .await?;
        Ok(n.unwrap_or(0))
    }
}
