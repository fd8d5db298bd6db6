//! The service's own counters (this process's life), rendered with the store's job counts as
//! Prometheus text by `GET /metrics`.

use std::fmt::Write;
use std::sync::atomic::{AtomicU64, Ordering};

use crate::store::Status;

/// Upper bounds [s] of the job wall-time histogram.
const WALL_BUCKETS: [f64; 10] = [0.05, 0.1, 0.25, 0.5, 1.0, 2.5, 5.0, 10.0, 30.0, 120.0];

/// Lock-free counters: bumped by workers and handlers, read by the metrics handler.
#[derive(Default)]
pub struct Metrics {
    pub submitted: AtomicU64,
    /// Submissions answered by an existing job (the request cache).
    pub dedup_hits: AtomicU64,
    pub rejected_full: AtomicU64,
    pub completed: AtomicU64,
    pub failed: AtomicU64,
    pub requeued: AtomicU64,
    wall_buckets: [AtomicU64; WALL_BUCKETS.len()],
    wall_count: AtomicU64,
    wall_us: AtomicU64,
    simulated_ms: AtomicU64,
}

impl Metrics {
    pub fn observe_job(&self, wall_s: f64, simulated_s: f64) {
        for (b, le) in self.wall_buckets.iter().zip(WALL_BUCKETS) {
            if wall_s <= le {
                b.fetch_add(1, Ordering::Relaxed);
            }
        }
        self.wall_count.fetch_add(1, Ordering::Relaxed);
        self.wall_us
            .fetch_add((wall_s * 1e6) as u64, Ordering::Relaxed);
        self.simulated_ms
            .fetch_add((simulated_s * 1e3) as u64, Ordering::Relaxed);
    }

    /// Prometheus text exposition.
    pub fn render(
        &self,
        counts: &[(String, Status, i64)],
        queue_depth: i64,
        running: usize,
    ) -> String {
        let mut o = String::new();
        let g = |x: &AtomicU64| x.load(Ordering::Relaxed);
        o.push_str(
            "# HELP tilth_jobs Jobs in the store by process and status.\n# TYPE tilth_jobs gauge\n",
        );
        for (p, s, n) in counts {
            let _ = writeln!(
                o,
                "tilth_jobs{{process=\"{p}\",status=\"{}\"}} {n}",
                s.as_str()
            );
        }
        let _ = writeln!(
            o,
            "# HELP tilth_queue_depth Accepted jobs waiting for a worker (submitted through the API).\n# TYPE tilth_queue_depth gauge\ntilth_queue_depth {queue_depth}"
        );
        let _ = writeln!(
            o,
            "# HELP tilth_jobs_running Jobs this process is running now.\n# TYPE tilth_jobs_running gauge\ntilth_jobs_running {running}"
        );
        for (name, help, v) in [
            (
                "tilth_submissions_total",
                "Execute requests accepted.",
                g(&self.submitted),
            ),
            (
                "tilth_cache_hits_total",
                "Execute requests answered by an existing job with the same request key.",
                g(&self.dedup_hits),
            ),
            (
                "tilth_rejected_queue_full_total",
                "Execute requests refused because the queue was full.",
                g(&self.rejected_full),
            ),
            (
                "tilth_jobs_completed_total",
                "Jobs this process completed successfully.",
                g(&self.completed),
            ),
            (
                "tilth_jobs_failed_total",
                "Jobs this process completed as failed.",
                g(&self.failed),
            ),
            (
                "tilth_jobs_requeued_total",
                "Running jobs returned to the queue (expired lease or shutdown).",
                g(&self.requeued),
            ),
        ] {
            let _ = writeln!(o, "# HELP {name} {help}\n# TYPE {name} counter\n{name} {v}");
        }
        o.push_str("# HELP tilth_job_wall_seconds Wall time of the jobs this process ran.\n# TYPE tilth_job_wall_seconds histogram\n");
        for (b, le) in self.wall_buckets.iter().zip(WALL_BUCKETS) {
            let _ = writeln!(o, "tilth_job_wall_seconds_bucket{{le=\"{le}\"}} {}", g(b));
        }
        let count = g(&self.wall_count);
        let wall_s = g(&self.wall_us) as f64 / 1e6;
        let simulated_s = g(&self.simulated_ms) as f64 / 1e3;
        let _ = writeln!(o, "tilth_job_wall_seconds_bucket{{le=\"+Inf\"}} {count}");
        let _ = writeln!(o, "tilth_job_wall_seconds_sum {wall_s}");
        let _ = writeln!(o, "tilth_job_wall_seconds_count {count}");
        let _ = writeln!(
            o,
            "# HELP tilth_simulated_seconds_total Simulated time of the jobs this process ran.\n# TYPE tilth_simulated_seconds_total counter\ntilth_simulated_seconds_total {simulated_s}"
        );
        let rate = if wall_s > 0.0 {
            simulated_s / wall_s
        } else {
            0.0
        };
        let _ = writeln!(
            o,
            "# HELP tilth_simulated_seconds_per_second Simulated seconds per wall second of job time (per worker).\n# TYPE tilth_simulated_seconds_per_second gauge\ntilth_simulated_seconds_per_second {rate}"
        );
        o
    }
}
