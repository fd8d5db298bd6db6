//! OWSLib (the Python OGC client) against a real server: conformance, the process list,
//! describe `simulate`, execute it synchronously and asynchronously, then follow the job's
//! Location to its results. Needs the venv that `.ci/run` creates (`.venv/owslib`); without it
//! the test says so and passes, except under CI (`CI=true`), where it fails.

mod common;

use std::path::Path;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn owslib_client_executes_sync_and_async() {
    let root = env!("CARGO_MANIFEST_DIR");
    let python = Path::new(root).join(".venv/owslib/bin/python");
    if !python.exists() {
        let msg = format!(
            "{} is missing: run .ci/run (or python3 -m venv .venv/owslib && .venv/owslib/bin/pip install owslib)",
            python.display()
        );
        if std::env::var("CI").as_deref() == Ok("true") {
            panic!("{msg}");
        }
        eprintln!("skipping the OWSLib test: {msg}");
        return;
    }
    let s = common::start().await;
    // A base URL ends with a slash: its paths are relative to it.
    let base = format!("{}/", s.base);
    let script = Path::new(root).join("tests/owslib/client.py");
    let out = tokio::process::Command::new(&python)
        .arg(&script)
        .arg(&base)
        .output()
        .await
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "OWSLib client failed:\n{stdout}\n{stderr}"
    );
    assert!(stdout.contains("ok"), "{stdout}");
    s.stop().await;
}
