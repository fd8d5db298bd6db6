//! Wall time of the paper's whole 120-case study, calibration included, on 1 and on 2 threads
//! (or the counts given: `cargo bench --bench study -- 2`), and what the calibration costs.

use std::sync::atomic::AtomicBool;
use std::time::Instant;

use tilth::study::{self, paper};

fn main() {
    let mut threads: Vec<usize> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    if threads.is_empty() {
        threads = vec![1, 2];
    }
    let cases = study::expand(&paper::study()).expect("the paper study is valid");
    for n in threads {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .expect("a thread pool");
        let started = Instant::now();
        let results = pool
            .install(|| study::run(&cases, &|_, _| {}, &AtomicBool::new(false)))
            .expect("runs")
            .results;
        let wall = started.elapsed().as_secs_f64();
        let simulated: f64 = results.iter().map(|r| r.effort.simulated_s).sum();
        let plain: f64 = results.iter().map(|r| r.outcome.simulated_time_s).sum();
        let runs: u32 = results.iter().map(|r| r.effort.runs).sum();
        let cpu: f64 = results.iter().map(|r| r.wall_time_s).sum();
        println!("paper study: {} cases on {n} thread(s)", results.len());
        println!("wall time                      {wall:>10.1} s");
        println!(
            "simulated, calibration incl.   {simulated:>10.0} s  ({:.0} simulated s per wall s)",
            simulated / wall
        );
        println!("simulated s per thread-second  {:>10.0}", simulated / cpu);
        println!("final runs alone               {plain:>10.0} s");
        println!(
            "calibrated case / plain run    {:>10.2} × simulated time, {:.1} runs per case",
            simulated / plain,
            runs as f64 / results.len() as f64
        );
    }
}
