//! The job service: submission with deduplication, the workers that claim jobs from the
//! [`Store`], run them on the simulation pool and complete them, the study coordinators, lease
//! reaping, callbacks and graceful shutdown.
//!
//! Threads: the async runtime (tokio) does I/O only — HTTP, the store, callbacks. Every
//! simulation runs on one rayon pool sized to the cores and reports back through a oneshot
//! channel, so a simulation never occupies a tokio worker thread and the API stays responsive
//! while both cores simulate.

pub mod field_plan;
pub mod metrics;
pub mod process;
pub mod series;
pub mod simulate;
pub mod status;
pub mod study;
pub mod wheel_curve;

use std::collections::HashMap;
use std::panic::AssertUnwindSafe;
use std::sync::atomic::{AtomicBool, AtomicU8, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use serde_json::{Value, json};
use tokio::sync::{Notify, Semaphore, broadcast, oneshot, watch};

use self::metrics::Metrics;
use self::process::{JobContext, JobFailure, Next, Process, ProcessDescription, SubRequest};
use self::status::{now_ms, status_info};
use crate::sim::validate::{Code, FieldError};
use crate::store::{
    Finish, Heartbeat, JobRow, Kind, NewJob, SeriesBlob, Status, Store, StoreError,
};

/// Where the API lives; links in documents the jobs produce point below it.
pub const API_ROOT: &str = "/api/v1";
const PROBLEM_BASE: &str = "https://tilth.dev/problems/";

/// Tunables of the service.
#[derive(Debug, Clone)]
pub struct Config {
    /// Leaf jobs running at once (default: the cores).
    pub workers: usize,
    /// Accepted jobs (submitted through the API) beyond which a submission is refused.
    pub queue_capacity: i64,
    /// Accepted jobs one client (API key or IP address) may have queued at once.
    pub queue_per_client: i64,
    /// How long a claim holds a job without a heartbeat.
    pub lease: Duration,
    /// Progress reaches the store, and the lease is renewed, this often per job.
    pub heartbeat: Duration,
    /// How often expired leases are returned to the queue.
    pub reap_every: Duration,
    /// Studies coordinated at once.
    pub coordinators: usize,
}

impl Default for Config {
    fn default() -> Self {
        Config {
            workers: default_workers(),
            queue_capacity: 10_000,
            queue_per_client: 1_000,
            lease: Duration::from_secs(5),
            heartbeat: Duration::from_millis(500),
            reap_every: Duration::from_secs(1),
            coordinators: 8,
        }
    }
}

pub fn default_workers() -> usize {
    std::thread::available_parallelism().map_or(2, |n| n.get())
}

/// Why a submission was refused.
#[derive(Debug)]
pub enum SubmitError {
    NoSuchProcess(String),
    Invalid(Vec<FieldError>),
    QueueFull {
        retry_after_s: u64,
    },
    /// This client already has `limit` jobs waiting in the queue.
    ClientQueueFull {
        limit: i64,
        retry_after_s: u64,
    },
    ShuttingDown,
    Store(StoreError),
}

impl From<StoreError> for SubmitError {
    fn from(e: StoreError) -> Self {
        SubmitError::Store(e)
    }
}

/// The OGC subscriber of an execute request.
#[derive(
    Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize, utoipa::ToSchema,
)]
#[serde(deny_unknown_fields)]
pub struct Subscriber {
    #[serde(rename = "successUri", skip_serializing_if = "Option::is_none")]
    pub success_uri: Option<String>,
    #[serde(rename = "inProgressUri", skip_serializing_if = "Option::is_none")]
    pub in_progress_uri: Option<String>,
    #[serde(rename = "failedUri", skip_serializing_if = "Option::is_none")]
    pub failed_uri: Option<String>,
}

/// An accepted submission.
#[derive(Debug, Clone)]
pub struct Submission {
    pub job: JobRow,
    /// `false`: an existing job with the same request key answers it.
    pub created: bool,
}

/// Why a synchronous execution did not get its job's end.
#[derive(Debug)]
pub enum WaitError {
    ShuttingDown,
    Gone,
    Store(StoreError),
}

/// Why a running job was asked to stop.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
enum StopReason {
    None = 0,
    Dismissed = 1,
    Shutdown = 2,
    /// The store says another attempt owns the job now.
    LostLease = 3,
}

/// Shared between a running job's simulation thread and its tokio task: the simulation
/// writes progress and reads the stop flag; the task reads progress for its heartbeat and
/// sets the flag. Progress sits behind a std Mutex: both sides hold it for a copy only.
struct Control {
    stop: AtomicBool,
    reason: AtomicU8,
    progress: Mutex<(f64, String)>,
}

impl Control {
    fn new() -> Control {
        Control {
            stop: AtomicBool::new(false),
            reason: AtomicU8::new(StopReason::None as u8),
            progress: Mutex::new((0.0, "queued".into())),
        }
    }

    fn stop(&self, why: StopReason) {
        // The first reason wins: a dismissal during shutdown stays a dismissal.
        let _ = self.reason.compare_exchange(
            StopReason::None as u8,
            why as u8,
            Ordering::SeqCst,
            Ordering::SeqCst,
        );
        self.stop.store(true, Ordering::SeqCst);
    }

    fn reason(&self) -> StopReason {
        match self.reason.load(Ordering::SeqCst) {
            1 => StopReason::Dismissed,
            2 => StopReason::Shutdown,
            3 => StopReason::LostLease,
            _ => StopReason::None,
        }
    }
}

/// The [`JobContext`] a simulation thread sees.
struct PoolContext(Arc<Control>);

impl JobContext for PoolContext {
    fn progress(&mut self, fraction: f64, message: &str) {
        let mut p = self.0.progress.lock().unwrap_or_else(|e| e.into_inner());
        p.0 = fraction;
        if p.1 != message {
            p.1 = message.to_owned();
        }
    }

    fn cancelled(&self) -> bool {
        self.0.stop.load(Ordering::Relaxed)
    }
}

/// What a leaf job's simulation thread hands back.
type LeafResult = Result<(Value, Option<SeriesBlob>, f64), JobFailure>;

/// The job service.
pub struct Service {
    store: Arc<dyn Store>,
    processes: Vec<Arc<dyn Process>>,
    /// Each process's description, built once: the JSON Schemas in it take milliseconds to
    /// generate, and every execute request asks whether its process runs synchronously.
    descriptions: Vec<ProcessDescription>,
    config: Config,
    pool: rayon::ThreadPool,
    worker_id: String,
    /// The controls of the jobs this process runs, by job id, so that a dismissal or the
    /// shutdown reaches a running simulation at once. A std Mutex: held for a map operation,
    /// never across an await.
    running: Mutex<HashMap<String, Arc<Control>>>,
    /// Wake the leaf and the composite dispatcher on a submission. `notify_one` keeps a
    /// permit when nobody waits, so a submission between a failed claim and the wait is not
    /// lost.
    leaf_wake: Notify,
    composite_wake: Notify,
    /// Leaf slots and coordinator slots; shutdown waits for all of them to come back.
    leaf_slots: Arc<Semaphore>,
    composite_slots: Arc<Semaphore>,
    /// Every job end this process sees, for synchronous executions waiting on a job. A
    /// broadcast: any number of waiters, none of them can hold up a worker (a slow one lags
    /// and re-reads the store).
    ends: broadcast::Sender<(String, Status)>,
    shutdown: watch::Sender<bool>,
    pub metrics: Metrics,
    http: reqwest::Client,
}

impl Service {
    /// The processes this service offers, in the order `GET /processes` lists them.
    pub fn default_processes() -> Vec<Arc<dyn Process>> {
        vec![
            Arc::new(simulate::Simulate),
            Arc::new(study::Study),
            Arc::new(wheel_curve::WheelCurve),
            Arc::new(field_plan::FieldPlanProcess),
        ]
    }

    /// Starts the workers, the coordinators and the reaper on the current tokio runtime.
    pub async fn start(store: Arc<dyn Store>, config: Config) -> Result<Arc<Service>, StoreError> {
        Self::start_with(store, config, Self::default_processes()).await
    }

    /// [`Service::start`] with other processes (tests use failing ones).
    pub async fn start_with(
        store: Arc<dyn Store>,
        config: Config,
        processes: Vec<Arc<dyn Process>>,
    ) -> Result<Arc<Service>, StoreError> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(default_workers())
            .thread_name(|i| format!("tilth-sim-{i}"))
            .start_handler(|_| lower_priority())
            .build()
            .map_err(|e| StoreError(format!("simulation pool: {e}")))?;
        let (ends, _) = broadcast::channel(1024);
        let service = Arc::new(Service {
            store,
            descriptions: processes.iter().map(|p| p.description()).collect(),
            processes,
            leaf_slots: Arc::new(Semaphore::new(config.workers.max(1))),
            composite_slots: Arc::new(Semaphore::new(config.coordinators.max(1))),
            config,
            pool,
            worker_id: format!("{}-{}", std::process::id(), uuid::Uuid::new_v4().simple()),
            running: Mutex::new(HashMap::new()),
            leaf_wake: Notify::new(),
            composite_wake: Notify::new(),
            ends,
            shutdown: watch::channel(false).0,
            metrics: Metrics::default(),
            http: reqwest::Client::builder()
                .timeout(Duration::from_secs(5))
                .build()
                .map_err(|e| StoreError(format!("HTTP client: {e}")))?,
        });
        // Jobs a crashed process left running come back once their leases expire.
        let n = service.store.requeue_expired(now_ms()).await?;
        if n > 0 {
            tracing::info!("{n} jobs with expired leases are back in the queue");
        }
        tokio::spawn(service.clone().dispatch(Kind::Leaf));
        tokio::spawn(service.clone().dispatch(Kind::Composite));
        tokio::spawn(service.clone().reap());
        Ok(service)
    }

    pub fn store(&self) -> &Arc<dyn Store> {
        &self.store
    }

    pub fn config(&self) -> &Config {
        &self.config
    }

    pub fn processes(&self) -> &[Arc<dyn Process>] {
        &self.processes
    }

    pub fn process(&self, id: &str) -> Option<&Arc<dyn Process>> {
        self.processes.iter().find(|p| p.id() == id)
    }

    /// A process's description (built at start).
    pub fn description(&self, id: &str) -> Option<&ProcessDescription> {
        self.processes
            .iter()
            .position(|p| p.id() == id)
            .map(|i| &self.descriptions[i])
    }

    pub fn running_count(&self) -> usize {
        self.lock_running().len()
    }

    fn lock_running(&self) -> std::sync::MutexGuard<'_, HashMap<String, Arc<Control>>> {
        self.running.lock().unwrap_or_else(|e| e.into_inner())
    }

    fn shutting_down(&self) -> bool {
        *self.shutdown.borrow()
    }

    /// Validates, normalizes and queues a request, or finds the job that already answers it
    /// (same request key, not failed or dismissed) unless `force`.
    pub async fn submit(
        &self,
        process_id: &str,
        inputs: &Value,
        subscriber: Option<Subscriber>,
        force: bool,
    ) -> Result<Submission, SubmitError> {
        self.submit_as(None, process_id, inputs, subscriber, force)
            .await
    }

    /// [`Service::submit`] on behalf of a client (an API key's fingerprint or an IP address),
    /// who may have at most [`Config::queue_per_client`] jobs waiting.
    pub async fn submit_as(
        &self,
        client: Option<&str>,
        process_id: &str,
        inputs: &Value,
        subscriber: Option<Subscriber>,
        force: bool,
    ) -> Result<Submission, SubmitError> {
        if self.shutting_down() {
            return Err(SubmitError::ShuttingDown);
        }
        let process = self
            .process(process_id)
            .ok_or_else(|| SubmitError::NoSuchProcess(process_id.to_owned()))?
            .clone();
        if let Some(s) = &subscriber {
            let errors = check_subscriber(s);
            if !errors.is_empty() {
                return Err(SubmitError::Invalid(errors));
            }
        }
        // Validation can resolve big scenarios and studies: keep it off the async threads.
        let owned = inputs.clone();
        let p = process.clone();
        let prepared = tokio::task::spawn_blocking(move || p.prepare(&owned))
            .await
            .map_err(|e| SubmitError::Store(StoreError(format!("validation panicked: {e}"))))?
            .map_err(SubmitError::Invalid)?;
        if self.store.queue_depth().await? >= self.config.queue_capacity {
            self.metrics.rejected_full.fetch_add(1, Ordering::Relaxed);
            // A queue this full drains by a few jobs per second at best.
            return Err(SubmitError::QueueFull { retry_after_s: 5 });
        }
        // Counted before the insert, not in the same transaction: a client's concurrent
        // submissions can overshoot the limit by how many are in flight at once, never more
        // (each one counted what the others had committed). A bound on abuse, not an invariant.
        if let Some(c) = client
            && self.store.queued_by(c).await? >= self.config.queue_per_client
        {
            self.metrics.rejected_full.fetch_add(1, Ordering::Relaxed);
            return Err(SubmitError::ClientQueueFull {
                limit: self.config.queue_per_client,
                retry_after_s: 5,
            });
        }
        let kind = if process.fan_out(&prepared.normalized).is_some() {
            Kind::Composite
        } else {
            Kind::Leaf
        };
        let submitted = self
            .store
            .submit(
                NewJob {
                    id: uuid::Uuid::new_v4().to_string(),
                    process_id: process_id.to_owned(),
                    kind,
                    request_key: prepared.key,
                    inputs: prepared.normalized,
                    subscriber: subscriber.map(|s| json!(s)),
                    parent_id: None,
                    client: client.map(str::to_owned),
                    now_ms: now_ms(),
                },
                !force,
            )
            .await?;
        self.metrics.submitted.fetch_add(1, Ordering::Relaxed);
        let created = matches!(submitted, crate::store::Submitted::Created(_));
        if created {
            self.wake(kind);
        } else {
            self.metrics.dedup_hits.fetch_add(1, Ordering::Relaxed);
        }
        Ok(Submission {
            job: submitted.row().clone(),
            created,
        })
    }

    fn wake(&self, kind: Kind) {
        match kind {
            Kind::Leaf => self.leaf_wake.notify_one(),
            Kind::Composite => self.composite_wake.notify_one(),
        }
    }

    /// Waits until the job has ended (successful, failed or dismissed).
    pub async fn wait(&self, id: &str) -> Result<JobRow, WaitError> {
        // Subscribe before reading the store, so an end between the two is not missed.
        let mut ends = self.ends.subscribe();
        let mut shutdown = self.shutdown.subscribe();
        loop {
            let row = self
                .store
                .get(id)
                .await
                .map_err(WaitError::Store)?
                .ok_or(WaitError::Gone)?;
            if row.status.is_terminal() {
                return Ok(row);
            }
            if *shutdown.borrow() {
                return Err(WaitError::ShuttingDown);
            }
            loop {
                tokio::select! {
                    end = ends.recv() => match end {
                        Ok((job, _)) if job == id => break,
                        Ok(_) => continue,
                        // Lagged or closed: read the store again.
                        Err(_) => break,
                    },
                    _ = shutdown.changed() => break,
                    // Another process (a restart, a second server) may finish it: look again.
                    _ = tokio::time::sleep(Duration::from_secs(2)) => break,
                }
            }
        }
    }

    /// Dismisses a job: a running simulation stops at its next progress report, the job's
    /// results and series are deleted; a study's unfinished cases that it created go too.
    pub async fn dismiss(&self, id: &str) -> Result<Option<JobRow>, StoreError> {
        let stop = |id: &str| {
            if let Some(c) = self.lock_running().get(id) {
                c.stop(StopReason::Dismissed);
            }
        };
        stop(id);
        let Some(row) = self.store.dismiss(id, now_ms()).await? else {
            return Ok(None);
        };
        // A worker that claimed the job between the first look and the dismissal has
        // registered by now; without this it would run until its next heartbeat fails.
        stop(id);
        for (_, child) in self.store.links(id).await? {
            if child.parent_id.as_deref() == Some(id) && !child.status.is_terminal() {
                if let Some(c) = self.lock_running().get(&child.id) {
                    c.stop(StopReason::Dismissed);
                }
                self.store.dismiss(&child.id, now_ms()).await?;
            }
        }
        let _ = self.ends.send((row.id.clone(), Status::Dismissed));
        Ok(Some(row))
    }

    /// Stops claiming, hands every running job back to the queue and waits (at most `grace`)
    /// for the workers to let go.
    pub async fn shutdown(&self, grace: Duration) {
        let _ = self.shutdown.send(true);
        for c in self.lock_running().values() {
            c.stop(StopReason::Shutdown);
        }
        let all = async {
            let _leaf = self
                .leaf_slots
                .acquire_many(self.config.workers.max(1) as u32)
                .await;
            let _composite = self
                .composite_slots
                .acquire_many(self.config.coordinators.max(1) as u32)
                .await;
        };
        if tokio::time::timeout(grace, all).await.is_err() {
            tracing::warn!("shutdown: workers still busy after {grace:?}");
        }
    }

    /// Claims jobs of one kind while slots are free.
    async fn dispatch(self: Arc<Self>, kind: Kind) {
        let slots = match kind {
            Kind::Leaf => self.leaf_slots.clone(),
            Kind::Composite => self.composite_slots.clone(),
        };
        let mut shutdown = self.shutdown.subscribe();
        loop {
            let permit = tokio::select! {
                p = slots.clone().acquire_owned() => match p { Ok(p) => p, Err(_) => return },
                _ = shutdown.changed() => return,
            };
            if self.shutting_down() {
                return;
            }
            let now = now_ms();
            let lease_until = now + self.config.lease.as_millis() as i64;
            match self
                .store
                .claim(kind, &self.worker_id, now, lease_until)
                .await
            {
                Ok(Some(row)) => {
                    let me = self.clone();
                    tokio::spawn(async move {
                        match kind {
                            Kind::Leaf => me.run_leaf(row).await,
                            Kind::Composite => me.run_composite(row).await,
                        }
                        drop(permit);
                    });
                }
                Ok(None) => {
                    drop(permit);
                    let wake = match kind {
                        Kind::Leaf => &self.leaf_wake,
                        Kind::Composite => &self.composite_wake,
                    };
                    tokio::select! {
                        _ = wake.notified() => {}
                        // Jobs requeued by the reaper or submitted by another process.
                        _ = tokio::time::sleep(Duration::from_millis(250)) => {}
                        _ = shutdown.changed() => return,
                    }
                }
                Err(e) => {
                    drop(permit);
                    tracing::error!("claim: {e}");
                    tokio::time::sleep(Duration::from_secs(1)).await;
                }
            }
        }
    }

    /// Returns expired leases to the queue, periodically.
    async fn reap(self: Arc<Self>) {
        let mut shutdown = self.shutdown.subscribe();
        loop {
            tokio::select! {
                _ = tokio::time::sleep(self.config.reap_every) => {}
                _ = shutdown.changed() => return,
            }
            match self.store.requeue_expired(now_ms()).await {
                Ok(0) => {}
                Ok(n) => {
                    self.metrics.requeued.fetch_add(n, Ordering::Relaxed);
                    tracing::info!("{n} jobs with expired leases are back in the queue");
                    self.wake(Kind::Leaf);
                    self.wake(Kind::Composite);
                }
                Err(e) => tracing::error!("requeue: {e}"),
            }
        }
    }

    fn register(&self, id: &str) -> Arc<Control> {
        let c = Arc::new(Control::new());
        self.lock_running().insert(id.to_owned(), c.clone());
        c
    }

    fn unregister(&self, id: &str) {
        self.lock_running().remove(id);
    }

    async fn beat(&self, row: &JobRow, control: &Control, progress: i64, message: &str) {
        let now = now_ms();
        let beat = Heartbeat {
            id: &row.id,
            attempt: row.attempt,
            progress,
            message,
            now_ms: now,
            lease_until_ms: now + self.config.lease.as_millis() as i64,
        };
        match self.store.heartbeat(beat).await {
            Ok(true) => {}
            Ok(false) => control.stop(StopReason::LostLease),
            Err(e) => tracing::warn!("heartbeat of {}: {e}", row.id),
        }
    }

    /// A claimed job's process and control, registered as running and its subscriber told;
    /// `None` (the job failed) when this server does not offer the process.
    async fn begin(&self, row: &JobRow) -> Option<(Arc<dyn Process>, Arc<Control>)> {
        let Some(process) = self.process(&row.process_id).cloned() else {
            self.finish_failed(
                row,
                "no_such_process",
                "this server does not offer the process",
                500,
            )
            .await;
            return None;
        };
        let control = self.register(&row.id);
        self.callback(row, Hook::InProgress).await;
        Some((process, control))
    }

    /// Runs a claimed leaf job on the simulation pool; heartbeats while it runs.
    async fn run_leaf(self: Arc<Self>, row: JobRow) {
        let Some((process, control)) = self.begin(&row).await else {
            return;
        };
        let (tx, mut rx) = oneshot::channel::<LeafResult>();
        let inputs = row.inputs.clone();
        let ctx_control = control.clone();
        let started = Instant::now();
        self.pool.spawn(move || {
            let mut ctx = PoolContext(ctx_control);
            let r = std::panic::catch_unwind(AssertUnwindSafe(|| {
                process.execute(&inputs, &mut ctx).map(|out| {
                    // Encoding compresses: do it here, not on the async runtime.
                    let series = out.series.as_ref().map(|s| s.encode());
                    (out.results, series, out.simulated_s)
                })
            }))
            .unwrap_or_else(|panic| {
                let what = panic
                    .downcast_ref::<String>()
                    .cloned()
                    .or_else(|| panic.downcast_ref::<&str>().map(|s| (*s).to_owned()))
                    .unwrap_or_default();
                Err(JobFailure::Failed {
                    code: "internal_error".into(),
                    detail: format!("the simulation panicked: {what}"),
                })
            });
            let _ = tx.send(r);
        });
        let mut tick = tokio::time::interval(self.config.heartbeat);
        tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
        tick.tick().await;
        let result = loop {
            tokio::select! {
                r = &mut rx => break r,
                _ = tick.tick() => {
                    let (fraction, message) = control.progress.lock().unwrap_or_else(|e| e.into_inner()).clone();
                    self.beat(&row, &control, (fraction * 100.0).floor() as i64, &message).await;
                }
            }
        };
        self.unregister(&row.id);
        let wall = started.elapsed().as_secs_f64();
        match result {
            Ok(Ok((results, series, simulated_s))) => {
                let finish = Finish::Successful { results, series };
                match self
                    .store
                    .complete(&row.id, row.attempt, finish, now_ms())
                    .await
                {
                    Ok(true) => {
                        self.metrics.completed.fetch_add(1, Ordering::Relaxed);
                        self.metrics.observe_job(wall, simulated_s);
                        self.ended(&row.id, Status::Successful).await;
                    }
                    Ok(false) => tracing::info!("job {} ended elsewhere; result dropped", row.id),
                    Err(e) => tracing::error!("completing {}: {e}", row.id),
                }
            }
            Ok(Err(JobFailure::Cancelled)) => match control.reason() {
                StopReason::Shutdown => self.hand_back(&row).await,
                _ => {}
            },
            Ok(Err(JobFailure::Failed { code, detail })) => {
                self.finish_failed(&row, &code, &detail, failure_status(&code))
                    .await
            }
            // The pool dropped the job without an answer.
            Err(_) => self.hand_back(&row).await,
        }
    }

    async fn hand_back(&self, row: &JobRow) {
        match self
            .store
            .release(&row.id, row.attempt, "handed back at shutdown", now_ms())
            .await
        {
            Ok(true) => {
                self.metrics.requeued.fetch_add(1, Ordering::Relaxed);
            }
            Ok(false) => {}
            Err(e) => tracing::error!("handing {} back: {e}", row.id),
        }
    }

    async fn finish_failed(&self, row: &JobRow, code: &str, detail: &str, status: u16) {
        let problem = json!({
            "type": format!("{PROBLEM_BASE}{code}"),
            "title": "The job failed",
            "status": status,
            "detail": detail,
            "instance": format!("{API_ROOT}/jobs/{}", row.id),
            "code": code,
        });
        let finish = Finish::Failed {
            problem,
            message: format!("failed: {detail}"),
        };
        match self
            .store
            .complete(&row.id, row.attempt, finish, now_ms())
            .await
        {
            Ok(true) => {
                self.metrics.failed.fetch_add(1, Ordering::Relaxed);
                self.ended(&row.id, Status::Failed).await;
            }
            Ok(false) => {}
            Err(e) => tracing::error!("failing {}: {e}", row.id),
        }
    }

    async fn ended(&self, id: &str, status: Status) {
        let _ = self.ends.send((id.to_owned(), status));
        if let Ok(Some(row)) = self.store.get(id).await {
            let hook = if status == Status::Successful {
                Hook::Success
            } else {
                Hook::Failed
            };
            self.callback(&row, hook).await;
        }
    }

    /// Coordinates a study: makes sure every case has a job (deduplicated, so a resumed study
    /// creates only its missing cases), follows them, and combines their results.
    async fn run_composite(self: Arc<Self>, row: JobRow) {
        let Some((process, control)) = self.begin(&row).await else {
            return;
        };
        let outcome = self.coordinate(&row, &process, &control).await;
        self.unregister(&row.id);
        match outcome {
            Ok(Some(results)) => {
                let finish = Finish::Successful {
                    results,
                    series: None,
                };
                match self
                    .store
                    .complete(&row.id, row.attempt, finish, now_ms())
                    .await
                {
                    Ok(true) => {
                        self.metrics.completed.fetch_add(1, Ordering::Relaxed);
                        self.ended(&row.id, Status::Successful).await;
                    }
                    Ok(false) => {}
                    Err(e) => tracing::error!("completing {}: {e}", row.id),
                }
            }
            Ok(None) => {
                if control.reason() == StopReason::Shutdown {
                    self.hand_back(&row).await;
                }
            }
            Err((code, detail)) => {
                self.finish_failed(&row, &code, &detail, failure_status(&code))
                    .await
            }
        }
    }

    /// `Ok(None)`: stopped (dismissed, shutdown, lost lease).
    ///
    /// In rounds: the sub-requests known up front get their jobs, then, each time every linked
    /// job has succeeded, the process says what more it needs ([`Process::next`]) until it has
    /// its results. A study has one round; a field plan two (each mode's short cycle depends
    /// on what its long cycle's calibration found). Every sub-job is linked (`job_links`) as
    /// it is submitted, so a resumed job waits for the jobs it already has and asks only for
    /// the rest: `next` is a function of their results.
    async fn coordinate(
        &self,
        row: &JobRow,
        process: &Arc<dyn Process>,
        control: &Control,
    ) -> Result<Option<Value>, (String, String)> {
        let subs = process.fan_out(&row.inputs).unwrap_or_default();
        if !self.link_children(row, control, 0, &subs).await? {
            return Ok(None);
        }
        let expected = {
            let (p, inputs) = (process.clone(), row.inputs.clone());
            tokio::task::spawn_blocking(move || p.expected_parts(&inputs))
                .await
                .ok()
                .flatten()
        };
        loop {
            let Some(parts) = self.await_children(row, process, control, expected).await? else {
                return Ok(None);
            };
            let (tx, rx) = oneshot::channel();
            let p = process.clone();
            let normalized = row.inputs.clone();
            let given = parts.clone();
            self.pool.spawn(move || {
                let _ = tx.send(p.next(&normalized, &given));
            });
            let more = match rx.await {
                Ok(Ok(Next::Done(v))) => return Ok(Some(v)),
                Ok(Ok(Next::More(more))) => more,
                Ok(Err(JobFailure::Failed { code, detail })) => return Err((code, detail)),
                Ok(Err(JobFailure::Cancelled)) | Err(_) => return Ok(None),
            };
            if more.is_empty() {
                return Err((
                    "internal_error".into(),
                    format!(
                        "{} asked for nothing more and gave no results",
                        row.process_id
                    ),
                ));
            }
            if !self.link_children(row, control, parts.len(), &more).await? {
                return Ok(None);
            }
        }
    }

    /// Makes sure sub-request `i` of `subs` has a job linked at `start + i` (deduplicated, so
    /// an equal request's job answers it; a failed or dismissed one is replaced). `Ok(false)`:
    /// stopped.
    async fn link_children(
        &self,
        row: &JobRow,
        control: &Control,
        start: usize,
        subs: &[SubRequest],
    ) -> Result<bool, (String, String)> {
        let store_err = |e: StoreError| ("store".to_owned(), e.to_string());
        let linked: HashMap<i64, JobRow> = self
            .store
            .links(&row.id)
            .await
            .map_err(store_err)?
            .into_iter()
            .collect();
        let mut created = 0;
        for (i, sub) in subs.iter().enumerate() {
            let idx = (start + i) as i64;
            if control.stop.load(Ordering::SeqCst) {
                return Ok(false);
            }
            if linked
                .get(&idx)
                .is_some_and(|c| !matches!(c.status, Status::Dismissed | Status::Failed))
            {
                continue;
            }
            let child = self
                .process(sub.process)
                .ok_or_else(|| ("no_such_process".to_owned(), sub.process.to_owned()))?;
            let prepared = child.prepare(&sub.inputs).map_err(|e| {
                (
                    "invalid_case".to_owned(),
                    format!("sub-request {idx}: {}", json!(e)),
                )
            })?;
            let submitted = self
                .store
                .submit(
                    NewJob {
                        id: uuid::Uuid::new_v4().to_string(),
                        process_id: sub.process.to_owned(),
                        kind: Kind::Leaf,
                        request_key: prepared.key,
                        inputs: prepared.normalized,
                        subscriber: None,
                        parent_id: Some(row.id.clone()),
                        client: None,
                        now_ms: now_ms(),
                    },
                    true,
                )
                .await
                .map_err(store_err)?;
            if matches!(submitted, crate::store::Submitted::Created(_)) {
                created += 1;
                self.leaf_wake.notify_one();
            } else {
                self.metrics.dedup_hits.fetch_add(1, Ordering::Relaxed);
            }
            self.store
                .link(&row.id, idx, &submitted.row().id)
                .await
                .map_err(store_err)?;
        }
        tracing::info!(
            "{} {}: {} sub-requests from {start}, {created} new jobs, {} answered by existing jobs",
            row.process_id,
            row.id,
            subs.len(),
            subs.len() - created
        );
        Ok(true)
    }

    /// Follows the linked jobs until every one has succeeded, heartbeating progress, and
    /// returns their results in link order; `Ok(None)`: stopped.
    async fn await_children(
        &self,
        row: &JobRow,
        process: &Arc<dyn Process>,
        control: &Control,
        expected: Option<usize>,
    ) -> Result<Option<Vec<(String, Value)>>, (String, String)> {
        let store_err = |e: StoreError| ("store".to_owned(), e.to_string());
        let mut tick = tokio::time::interval(self.config.heartbeat);
        tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
        loop {
            tick.tick().await;
            if control.stop.load(Ordering::SeqCst) {
                return Ok(None);
            }
            let links = self.store.links(&row.id).await.map_err(store_err)?;
            if let Some((i, bad)) = links
                .iter()
                .find(|(_, c)| matches!(c.status, Status::Failed | Status::Dismissed))
            {
                return Err((
                    "case_failed".into(),
                    format!(
                        "case {i} (job {}) is {}: {}",
                        bad.id,
                        bad.status.as_str(),
                        bad.message.clone().unwrap_or_default()
                    ),
                ));
            }
            let total = links.len();
            let done = links
                .iter()
                .filter(|(_, c)| c.status == Status::Successful)
                .count();
            if done == total {
                let mut parts = Vec::with_capacity(total);
                for (i, c) in &links {
                    let r = self
                        .store
                        .result(&c.id)
                        .await
                        .map_err(store_err)?
                        .ok_or_else(|| {
                            ("case_failed".to_owned(), format!("case {i}: no results"))
                        })?;
                    parts.push((c.id.clone(), r.document));
                }
                return Ok(Some(parts));
            }
            let of = expected.unwrap_or(total).max(total);
            let pct = (100 * done).checked_div(of).unwrap_or(0) as i64;
            self.beat(
                row,
                control,
                pct.min(99),
                &process.progress_message(done, total),
            )
            .await;
        }
    }

    /// POSTs the job's statusInfo to the subscriber's URI for this change, if it gave one.
    /// Fire and forget on its own task: a slow subscriber never holds up a worker.
    async fn callback(&self, row: &JobRow, hook: Hook) {
        let Some(sub) = row
            .subscriber
            .as_ref()
            .and_then(|s| serde_json::from_value::<Subscriber>(s.clone()).ok())
        else {
            return;
        };
        let uri = match hook {
            Hook::InProgress => sub.in_progress_uri,
            Hook::Success => sub.success_uri,
            Hook::Failed => sub.failed_uri,
        };
        let Some(uri) = uri else { return };
        let mut info = status_info(row, has_series(row));
        if hook == Hook::InProgress {
            // The claim's row is already `running`; its progress starts at 0.
            info.status = Status::Running;
        }
        let http = self.http.clone();
        tokio::spawn(async move {
            let r = http
                .post(&uri)
                .header("content-type", "application/json")
                .body(serde_json::to_vec(&info).expect("statusInfo serializes"))
                .send()
                .await;
            if let Err(e) = r {
                tracing::warn!("callback to {uri}: {e}");
            }
        });
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Hook {
    InProgress,
    Success,
    Failed,
}

/// Simulation threads yield to the async threads: with every core simulating, the API still
/// answers in milliseconds. (Linux keeps a nice value per thread; elsewhere this does nothing.)
fn lower_priority() {
    #[cfg(target_os = "linux")]
    // SAFETY: setpriority(2) on the calling thread (who = 0) only changes its nice value.
    unsafe {
        libc::setpriority(libc::PRIO_PROCESS, 0, 10);
    }
}

/// Whether a job's results come with a time series (a simulate job that records one).
pub fn has_series(row: &JobRow) -> bool {
    row.status == Status::Successful
        && row.process_id == simulate::ID
        && row.inputs["output"]["series_interval_s"].is_number()
}

/// The HTTP status a failed job's results answer with.
fn failure_status(code: &str) -> u16 {
    match code {
        "invalid_scenario" | "invalid_case" | "case_failed" | "infeasible" => 422,
        _ => 500,
    }
}

fn check_subscriber(s: &Subscriber) -> Vec<FieldError> {
    let mut errors = Vec::new();
    for (name, uri) in [
        ("successUri", &s.success_uri),
        ("inProgressUri", &s.in_progress_uri),
        ("failedUri", &s.failed_uri),
    ] {
        if let Some(u) = uri
            && reqwest::Url::parse(u)
                .map(|u| u.scheme() != "http" || u.host().is_none())
                .unwrap_or(true)
        {
            errors.push(FieldError::new(
                format!("/subscriber/{name}"),
                Code::UnknownValue,
                format!("must be an absolute http:// URI, got {u:?}"),
            ));
        }
    }
    errors
}
