//! schemathesis (property-based API testing from the OpenAPI document) against a real server:
//! every operation with generated valid and invalid requests, every check (`--checks all`: no
//! 500, status codes, content types, headers and bodies as documented, invalid data rejected).
//! Needs the venv that `.ci/run` creates (`.venv/owslib`, which has schemathesis too); without
//! it the test says so and passes, except under CI (`CI=true`), where it fails.
//!
//! Bounded: 20 examples per operation, the execution endpoint 5 (each may start a
//! simulation; the queue runs them one at a time and a short request timeout bounds a
//! synchronous one).

mod common;

use std::path::Path;
use std::time::Duration;

use tilth::api::security::SecurityConfig;

async fn run(st: &Path, root: &str, filter: &[&str], examples: u32) -> (bool, String) {
    let out = tokio::process::Command::new(st)
        .arg("run")
        .arg(format!("{root}/api/v1/openapi.json"))
        .args(["--url", root])
        .args(["--checks", "all"])
        .args(["--max-examples", &examples.to_string()])
        .args(["--request-timeout", "20"])
        .args(["--workers", "1"])
        .args(["--seed", "1"])
        .args(["--no-color"])
        .args(filter)
        .env("SCHEMATHESIS_HOOKS", "")
        .output()
        .await
        .unwrap();
    let text = format!(
        "{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    (out.status.success(), text)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn schemathesis_finds_no_failure() {
    let root = env!("CARGO_MANIFEST_DIR");
    let st = Path::new(root).join(".venv/owslib/bin/schemathesis");
    if !st.exists() {
        let msg = format!(
            "{} is missing: run .ci/run (or .venv/owslib/bin/pip install schemathesis)",
            st.display()
        );
        if std::env::var("CI").as_deref() == Ok("true") {
            panic!("{msg}");
        }
        eprintln!("skipping the schemathesis test: {msg}");
        return;
    }
    let jobs = tilth::jobs::Config {
        workers: 1,
        ..Default::default()
    };
    let security = SecurityConfig {
        // It sends hundreds of requests in seconds.
        rate_per_s: 0.0,
        request_timeout: Duration::from_secs(10),
        ..Default::default()
    };
    let s = common::start_secured(jobs, security).await;
    let (ok_rest, rest) = run(&st, &s.root, &["--exclude-path-regex", "execution$"], 20).await;
    eprintln!("{rest}");
    let (ok_exec, exec) = run(&st, &s.root, &["--include-path-regex", "execution$"], 5).await;
    eprintln!("{exec}");
    assert!(ok_rest, "schemathesis found failures:\n{rest}");
    assert!(ok_exec, "schemathesis found failures in execution:\n{exec}");
    s.stop().await;
}
