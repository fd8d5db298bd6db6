//! The dashboard in a real browser (Debian's Chromium, driven over the DevTools protocol).
//!
//! - `the_dashboard_loads_and_shows_validation_errors_at_their_fields` serves `static/` from a
//!   tiny HTTP server in this file that answers `/api/v1/presets` with the real catalog and a
//!   simulate submission with the real validation gate's errors (it runs no jobs): the pages
//!   load as modules under a strict Content-Security-Policy, the form is built from the
//!   presets, the API's errors land next to the fields their JSON pointers name, keyboard focus
//!   moves to them, and the layout holds at phone width.
//! - `a_newcomer_runs_a_simulation_through_the_dashboard` runs against the real server (`tilth
//!   serve` on an ephemeral port with a fresh SQLite file): a short simulation submitted through
//!   the form until its summary and plots show; a comparison, a grid study and a field plan
//!   through their pages; the job page at phone width.
//!
//! Screenshots are left in `target/screenshots/`.
//!
//! Without Chromium the test says it skips, except under `CI=true`, where it fails (`.ci/run`
//! installs Chromium).

use std::ffi::OsStr;
use std::io::{BufRead, BufReader};
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use headless_chrome::protocol::cdp::Page::CaptureScreenshotFormatOption;
use headless_chrome::{Browser, LaunchOptions, Tab};
use serde_json::{Value, json};
use std::io::{Read, Write};
use std::net::{TcpListener, TcpStream};
use tilth::sim::request::SimulateRequest;

const CHROMIUM: &str = "/usr/bin/chromium";

/// Chromium's path, or `None` after saying the test skips; under `CI=true` a missing Chromium
/// fails the test.
fn chromium() -> Option<PathBuf> {
    let path = std::env::var_os("TILTH_CHROMIUM")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(CHROMIUM));
    if path.exists() {
        return Some(path);
    }
    if std::env::var("CI").as_deref() == Ok("true") {
        panic!(
            "Chromium is not installed at {} (CI=true: the browser tests must run; .ci/run installs it)",
            path.display()
        );
    }
    eprintln!(
        "skipping the browser test: no Chromium at {} (apt-get install chromium)",
        path.display()
    );
    None
}

/// A directory under the system's temporary directory, removed on drop.
struct TempDir(PathBuf);

impl TempDir {
    fn new(what: &str) -> TempDir {
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos());
        let dir = std::env::temp_dir().join(format!("tilth-{what}-{}-{nanos}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        TempDir(dir)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// `tilth serve` on an ephemeral loopback port with its own SQLite file; stopped on drop.
struct Server {
    child: Child,
    /// `http://127.0.0.1:PORT`
    root: String,
    _dir: TempDir,
}

impl Server {
    fn start() -> Server {
        let dir = TempDir::new("dashboard-db");
        let child = Command::new(env!("CARGO_BIN_EXE_tilth"))
            .args(["serve", "--addr", "127.0.0.1:0", "--workers", "2", "--db"])
            .arg(dir.0.join("tilth.db"))
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("tilth serve starts");
        // Owned by the server from here, so that a failure below still stops the process.
        let mut server = Server {
            child,
            root: String::new(),
            _dir: dir,
        };
        let (tx, rx) = mpsc::channel();
        let stderr = server.child.stderr.take().unwrap();
        std::thread::spawn(move || {
            for line in BufReader::new(stderr).lines().map_while(Result::ok) {
                let _ = tx.send(line);
            }
        });
        let deadline = Instant::now() + Duration::from_secs(30);
        loop {
            let line = rx
                .recv_timeout(deadline.saturating_duration_since(Instant::now()))
                .expect("the server logs its address");
            if let Some(rest) = line.split("http://").nth(1) {
                let addr = rest.split('/').next().unwrap().to_owned();
                server.root = format!("http://{addr}");
                return server;
            }
        }
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Evaluates a JavaScript expression (awaiting a promise) and returns its JSON value.
fn js(tab: &Tab, expression: &str) -> Value {
    tab.evaluate(expression, true)
        .unwrap_or_else(|e| panic!("evaluating {expression}: {e}"))
        .value
        .unwrap_or(Value::Null)
}

/// Polls a JavaScript expression until it is truthy; returns its value.
fn wait_for(tab: &Tab, expression: &str, timeout: Duration, what: &str) -> Value {
    let deadline = Instant::now() + timeout;
    loop {
        let v = js(tab, expression);
        let truthy = match &v {
            Value::Null => false,
            Value::Bool(b) => *b,
            Value::Number(n) => n.as_f64() != Some(0.0),
            Value::String(s) => !s.is_empty(),
            _ => true,
        };
        if truthy {
            return v;
        }
        if Instant::now() > deadline {
            let body = js(tab, "document.body.innerText");
            panic!("timed out waiting for {what}; the page says:\n{body}");
        }
        std::thread::sleep(Duration::from_millis(200));
    }
}

/// Sets a form control's value as a user would leave it.
fn set(tab: &Tab, id: &str, value: &str) {
    let v = serde_json::to_string(value).unwrap();
    let ok = js(
        tab,
        &format!(
            "(() => {{ const el = document.getElementById('{id}'); if (!el) return false; \
              el.value = {v}; el.dispatchEvent(new Event('input', {{bubbles: true}})); \
              el.dispatchEvent(new Event('change', {{bubbles: true}})); return el.value === {v}; }})()"
        ),
    );
    assert_eq!(ok, Value::Bool(true), "the field #{id} takes {value}");
}

fn screenshot(tab: &Tab, name: &str) -> PathBuf {
    let png = tab
        .capture_screenshot(CaptureScreenshotFormatOption::Png, None, None, true)
        .unwrap();
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/screenshots");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, png).unwrap();
    eprintln!("screenshot: {}", path.display());
    path
}

fn browser(profile: &TempDir, size: (u32, u32)) -> Browser {
    let path = chromium().expect("checked");
    let args: Vec<&OsStr> = [
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
    ]
    .iter()
    .map(OsStr::new)
    .collect();
    let options = LaunchOptions::default_builder()
        .path(Some(path))
        .headless(true)
        .sandbox(false)
        .window_size(Some(size))
        .user_data_dir(Some(profile.0.clone()))
        .args(args)
        .idle_browser_timeout(Duration::from_secs(180))
        .build()
        .unwrap();
    Browser::new(options).expect("Chromium starts")
}

#[test]
fn a_newcomer_runs_a_simulation_through_the_dashboard() {
    if chromium().is_none() {
        return;
    }
    let server = Server::start();
    let profile = TempDir::new("chromium-profile");
    let chrome = browser(&profile, (1280, 800));
    let tab = chrome.new_tab().unwrap();
    tab.set_default_timeout(Duration::from_secs(30));

    // First page: what tilth does, where to start, and an empty job list.
    tab.navigate_to(&format!("{}/", server.root))
        .unwrap()
        .wait_until_navigated()
        .unwrap();
    wait_for(
        &tab,
        "document.querySelector('#job-list .empty, #job-list table') !== null",
        Duration::from_secs(20),
        "the job list",
    );
    let first = js(&tab, "document.body.innerText").to_string();
    assert!(
        first.contains("Jobs") && first.contains("New simulation"),
        "{first}"
    );
    assert!(first.contains("No jobs yet"), "{first}");
    // The page runs under a Content-Security-Policy without inline scripts.
    let csp = js(
        &tab,
        "fetch('/').then(r => r.headers.get('content-security-policy'))",
    );
    let csp = csp.as_str().unwrap_or_default().to_owned();
    assert!(
        csp.contains("script-src 'self'") && !csp.contains("unsafe-inline"),
        "{csp}"
    );
    screenshot(&tab, "01-first-page-1280.png");

    // A short simulation through the form.
    tab.navigate_to(&format!("{}/#/new", server.root)).unwrap();
    wait_for(
        &tab,
        "document.querySelectorAll('#robot option').length",
        Duration::from_secs(20),
        "the form built from the presets",
    );
    for (id, value) in [
        ("robot", "rwd2"),
        ("soil", "sandy_loam"),
        ("depth_mode", "set"),
        ("depth_m", "0.074"),
        ("speed_kmh", "8"),
        ("distance_m", "20"),
        ("p_gain", "10"),
    ] {
        set(&tab, id, value);
    }
    tab.find_element("#submit").unwrap().click().unwrap();
    let hash = wait_for(
        &tab,
        "location.hash.startsWith('#/jobs/') && location.hash",
        Duration::from_secs(20),
        "the job's page",
    );
    let id = hash
        .as_str()
        .unwrap()
        .trim_start_matches("#/jobs/")
        .to_owned();
    let verdict = wait_for(
        &tab,
        "document.querySelector('.verdict')?.innerText",
        Duration::from_secs(120),
        "the job to finish",
    );
    assert!(
        verdict.as_str().unwrap().contains("did the job"),
        "{verdict}"
    );
    let summary = js(&tab, "document.querySelector('.summary').innerText").to_string();
    for word in ["Wh/km", "kWh/ha", "area per charge", "time to target speed"] {
        assert!(summary.contains(word), "{word} in {summary}");
    }
    let losses = js(&tab, "document.querySelector('table.numbers').innerText").to_string();
    assert!(
        losses.contains("robot tires") && losses.contains("total"),
        "{losses}"
    );
    // The plots are images the server drew; wait until the speed plot has loaded.
    let loaded = wait_for(
        &tab,
        "(() => { const i = [...document.querySelectorAll('figure.plot img')] \
           .find(i => i.src.endsWith('/plots/speed.svg')); \
           return i && i.complete && i.naturalWidth > 0 ? i.naturalWidth : 0; })()",
        Duration::from_secs(30),
        "the speed plot",
    );
    assert!(loaded.as_f64().unwrap() > 100.0, "{loaded}");
    let plots = js(&tab, "document.querySelectorAll('figure.plot img').length");
    assert!(plots.as_u64().unwrap() >= 9, "{plots} plots");
    let csv = js(
        &tab,
        "document.querySelector('a[href$=\"series?format=csv\"]')?.getAttribute('href')",
    );
    assert_eq!(
        csv.as_str(),
        Some(format!("/api/v1/jobs/{id}/series?format=csv").as_str())
    );
    screenshot(&tab, "02-job-detail-1280.png");
    js(
        &tab,
        "(document.querySelector('section.plots').scrollIntoView(), true)",
    );
    screenshot(&tab, "02b-job-plots-1280.png");

    // A validation error, shown next to the field its pointer names.
    tab.navigate_to(&format!("{}/#/new", server.root)).unwrap();
    wait_for(
        &tab,
        "document.querySelectorAll('#robot option').length",
        Duration::from_secs(20),
        "the form again",
    );
    set(&tab, "speed_kmh", "500");
    tab.find_element("#submit").unwrap().click().unwrap();
    let error = wait_for(
        &tab,
        "document.querySelector('#error-speed_kmh span')?.innerText",
        Duration::from_secs(20),
        "the error at the speed field",
    );
    assert!(!error.as_str().unwrap().is_empty());
    assert_eq!(
        js(
            &tab,
            "document.querySelector('#error-speed_kmh span').dataset.pointer"
        )
        .as_str()
        .map(|p| p.ends_with("/scenario/cycle/speed_kmh")),
        Some(true)
    );
    assert_eq!(
        js(
            &tab,
            "document.getElementById('speed_kmh').getAttribute('aria-invalid')"
        ),
        Value::String("true".into())
    );
    assert_eq!(
        js(&tab, "document.activeElement.id"),
        Value::String("speed_kmh".into()),
        "focus moves to the offending field"
    );
    screenshot(&tab, "03-validation-error-1280.png");

    // The job list now shows the finished job with a link to it.
    tab.navigate_to(&format!("{}/#/jobs", server.root)).unwrap();
    let row = wait_for(
        &tab,
        &format!("document.querySelector('tr[data-job=\"{id}\"]')?.innerText"),
        Duration::from_secs(20),
        "the job in the list",
    );
    assert!(row.as_str().unwrap().contains("successful"), "{row}");

    // Compare: the finished job is offered and one channel of it is overlaid.
    tab.navigate_to(&format!("{}/#/compare", server.root))
        .unwrap();
    wait_for(
        &tab,
        &format!("document.querySelector('input[name=jobs][value=\"{id}\"]')?.checked"),
        Duration::from_secs(20),
        "the job among the simulations to compare",
    );
    set(&tab, "channel", "state_of_charge");
    js(
        &tab,
        "(document.querySelector('#comparison').closest('main').querySelector('form').requestSubmit(), true)",
    );
    let overlaid = wait_for(
        &tab,
        "(() => { const i = document.querySelector('#comparison img'); \
           return i && i.complete && i.naturalWidth > 0 && i.getAttribute('src'); })()",
        Duration::from_secs(30),
        "the comparison plot",
    );
    let src = overlaid.as_str().unwrap();
    assert!(
        src.contains(&id) && src.contains("channel=state_of_charge"),
        "{src}"
    );
    screenshot(&tab, "04-compare-1280.png");

    // A grid study through the studies page: its matrix fills in, then the report shows.
    tab.navigate_to(&format!("{}/#/studies", server.root))
        .unwrap();
    wait_for(
        &tab,
        "document.querySelectorAll('input[name=robots]').length",
        Duration::from_secs(20),
        "the study form",
    );
    set(&tab, "target_depths_m", "0.05");
    set(&tab, "speeds_kmh", "6");
    js(
        &tab,
        "(document.querySelector('input[name=target_depths_m]').form.requestSubmit(), true)",
    );
    wait_for(
        &tab,
        "location.hash.startsWith('#/jobs/') && location.hash",
        Duration::from_secs(20),
        "the study's page",
    );
    let report = wait_for(
        &tab,
        "[...document.querySelectorAll('#job-results p')].map(p => p.innerText).find(t => / cases successful/.test(t))",
        Duration::from_secs(240),
        "the study's report",
    );
    assert!(
        report.as_str().unwrap().ends_with("of 2 cases successful."),
        "{report}"
    );
    let matrix = wait_for(
        &tab,
        "(() => { const i = [...document.querySelectorAll('figure.plot img')] \
           .find(i => i.src.includes('/plots/success_matrix.svg')); \
           return i && i.complete && i.naturalWidth > 0 ? i.naturalWidth : 0; })()",
        Duration::from_secs(30),
        "the success matrix",
    );
    assert!(matrix.as_f64().unwrap() > 100.0);
    let paper_free = js(&tab, "document.body.innerText").to_string();
    assert!(paper_free.contains("Trends"), "{paper_free}");
    screenshot(&tab, "05-study-1280.png");

    // A field plan from the form's example: its summary, map and speed trade-off.
    tab.navigate_to(&format!("{}/#/field", server.root))
        .unwrap();
    wait_for(
        &tab,
        "document.getElementById('field-request')?.value.includes('boundary')",
        Duration::from_secs(20),
        "the field-plan form with its example",
    );
    tab.find_element("#field-submit").unwrap().click().unwrap();
    wait_for(
        &tab,
        "location.hash.startsWith('#/jobs/') && location.hash",
        Duration::from_secs(20),
        "the field plan's page",
    );
    let summary = wait_for(
        &tab,
        "document.querySelector('#field-summary-h')?.closest('section').innerText",
        Duration::from_secs(300),
        "the field plan to finish",
    );
    for word in ["total energy", "charges", "field capacity", "turns"] {
        assert!(
            summary.as_str().unwrap().contains(word),
            "{word} in {summary}"
        );
    }
    for plot in ["field_map", "speed_tradeoff"] {
        let width = wait_for(
            &tab,
            &format!(
                "(() => {{ const i = [...document.querySelectorAll('figure.plot img')] \
                   .find(i => i.src.endsWith('/plots/{plot}.svg')); \
                   return i && i.complete && i.naturalWidth > 0 ? i.naturalWidth : 0; }})()"
            ),
            Duration::from_secs(30),
            plot,
        );
        assert!(width.as_f64().unwrap() > 100.0, "{plot}: {width}");
    }
    js(
        &tab,
        "(document.querySelector('#field-plots-h').scrollIntoView(), true)",
    );
    screenshot(&tab, "07-field-plan-1280.png");

    // At phone width the job page still reads top to bottom without sideways scrolling.
    let phone_profile = TempDir::new("chromium-profile-phone");
    let phone_browser = browser(&phone_profile, (390, 844));
    let phone = phone_browser.new_tab().unwrap();
    phone
        .navigate_to(&format!("{}/#/jobs/{id}", server.root))
        .unwrap();
    wait_for(
        &phone,
        "document.querySelector('.verdict')?.innerText",
        Duration::from_secs(30),
        "the job page at phone width",
    );
    let overflow = js(
        &phone,
        "document.documentElement.scrollWidth <= window.innerWidth + 1",
    );
    assert_eq!(
        overflow,
        Value::Bool(true),
        "no sideways scrolling at 390 px"
    );
    screenshot(&phone, "06-job-detail-phone.png");
}

/// The Content-Security-Policy the tiny server sends with every page: no inline script or
/// style, nothing from another origin.
const CSP: &str = "default-src 'self'; script-src 'self'; style-src 'self'; img-src 'self' data:; \
                   connect-src 'self'; object-src 'none'; base-uri 'none'; frame-ancestors 'none'";

/// A tiny HTTP/1.1 server for the dashboard without the job service: the files of `static/`,
/// the real preset catalog, an empty job list, and the real validation gate for a simulate
/// submission (a valid one is refused: this server runs no jobs). One request per connection.
struct StaticServer {
    root: String,
}

impl StaticServer {
    fn start() -> StaticServer {
        let listener = TcpListener::bind("127.0.0.1:0").unwrap();
        let root = format!("http://{}", listener.local_addr().unwrap());
        std::thread::spawn(move || {
            for stream in listener.incoming().map_while(Result::ok) {
                std::thread::spawn(move || answer(stream));
            }
        });
        StaticServer { root }
    }
}

/// Reads one request: method, path (with query) and body.
fn read_request(stream: &mut TcpStream) -> Option<(String, String, Vec<u8>)> {
    let mut reader = BufReader::new(stream.try_clone().ok()?);
    let mut line = String::new();
    reader.read_line(&mut line).ok()?;
    let mut parts = line.split_whitespace();
    let (method, path) = (parts.next()?.to_owned(), parts.next()?.to_owned());
    let mut length = 0;
    loop {
        let mut header = String::new();
        reader.read_line(&mut header).ok()?;
        let header = header.trim_end();
        if header.is_empty() {
            break;
        }
        if let Some((k, v)) = header.split_once(':')
            && k.eq_ignore_ascii_case("content-length")
        {
            length = v.trim().parse().unwrap_or(0);
        }
    }
    let mut body = vec![0; length];
    reader.read_exact(&mut body).ok()?;
    Some((method, path, body))
}

fn respond(stream: &mut TcpStream, status: &str, content_type: &str, body: &[u8]) {
    let head = format!(
        "HTTP/1.1 {status}\r\nContent-Type: {content_type}\r\nContent-Length: {}\r\n\
         Content-Security-Policy: {CSP}\r\nCache-Control: no-store\r\nConnection: close\r\n\r\n",
        body.len()
    );
    let _ = stream.write_all(head.as_bytes());
    let _ = stream.write_all(body);
}

fn problem(status: u16, detail: &str, errors: Value) -> Vec<u8> {
    json!({"type": "about:blank", "title": detail, "status": status, "detail": detail, "errors": errors})
        .to_string()
        .into_bytes()
}

fn answer(mut stream: TcpStream) {
    let Some((method, path, body)) = read_request(&mut stream) else {
        return;
    };
    let path = path.split('?').next().unwrap_or("").to_owned();
    const PROBLEM: &str = "application/problem+json";
    match (method.as_str(), path.as_str()) {
        ("GET", "/api/v1/presets") => {
            let catalog = serde_json::to_vec(&tilth::sim::presets::catalog()).unwrap();
            respond(&mut stream, "200 OK", "application/json", &catalog)
        }
        ("GET", "/api/v1/jobs") => respond(
            &mut stream,
            "200 OK",
            "application/json",
            br#"{"jobs": [], "links": []}"#,
        ),
        ("POST", "/api/v1/processes/simulate/execution") => {
            let doc: Value = serde_json::from_slice(&body).unwrap_or(Value::Null);
            let checked = SimulateRequest::from_json(&doc["inputs"]).and_then(|r| r.validate());
            match checked {
                Err(e) => {
                    let errors: Vec<Value> = e
                        .errors
                        .iter()
                        .map(|f| {
                            let mut v = serde_json::to_value(f).unwrap();
                            v["pointer"] = json!(format!("/inputs{}", f.pointer));
                            v
                        })
                        .collect();
                    let p = problem(400, "The request is invalid", json!(errors));
                    respond(&mut stream, "400 Bad Request", PROBLEM, &p)
                }
                Ok(_) => {
                    let p = problem(501, "this test server runs no jobs", json!([]));
                    respond(&mut stream, "501 Not Implemented", PROBLEM, &p)
                }
            }
        }
        ("GET", file) => {
            let name = if file == "/" {
                "index.html"
            } else {
                &file[1..]
            };
            let ok = !name.contains("..") && !name.contains('/');
            let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
                .join("static")
                .join(name);
            let content_type = match name.rsplit('.').next() {
                Some("html") => "text/html; charset=utf-8",
                Some("js") => "text/javascript; charset=utf-8",
                Some("css") => "text/css; charset=utf-8",
                _ => "application/octet-stream",
            };
            match std::fs::read(&path) {
                Ok(bytes) if ok => respond(&mut stream, "200 OK", content_type, &bytes),
                _ => respond(
                    &mut stream,
                    "404 Not Found",
                    PROBLEM,
                    &problem(404, "no such file", json!([])),
                ),
            }
        }
        _ => respond(
            &mut stream,
            "405 Method Not Allowed",
            PROBLEM,
            &problem(405, "no", json!([])),
        ),
    }
}

/// Console messages and exceptions of the page, collected by a script added before any other.
const WATCH_ERRORS: &str = "window.__errors = []; \
    window.addEventListener('error', e => window.__errors.push(String(e.message || e))); \
    document.addEventListener('securitypolicyviolation', e => window.__errors.push('CSP: ' + e.violatedDirective));";

#[test]
fn the_dashboard_loads_and_shows_validation_errors_at_their_fields() {
    if chromium().is_none() {
        return;
    }
    let server = StaticServer::start();
    let profile = TempDir::new("chromium-profile-static");
    let chrome = browser(&profile, (1280, 800));
    let tab = chrome.new_tab().unwrap();
    tab.set_default_timeout(Duration::from_secs(30));
    tab.call_method(
        headless_chrome::protocol::cdp::Page::AddScriptToEvaluateOnNewDocument {
            source: WATCH_ERRORS.to_owned(),
            world_name: None,
            include_command_line_api: None,
            run_immediately: None,
        },
    )
    .unwrap();

    // The first page: what tilth does, where to start, the (empty) job list.
    tab.navigate_to(&format!("{}/", server.root))
        .unwrap()
        .wait_until_navigated()
        .unwrap();
    wait_for(
        &tab,
        "document.querySelector('#job-list .empty') !== null",
        Duration::from_secs(20),
        "the job list",
    );
    let first = js(&tab, "document.querySelector('main').innerText").to_string();
    for words in [
        "Jobs",
        "tilth simulates",
        "New simulation",
        "Run the paper study",
        "No jobs yet",
    ] {
        assert!(first.contains(words), "{words} in {first}");
    }
    assert_eq!(
        js(
            &tab,
            "document.querySelector('nav a[aria-current=page]').textContent"
        ),
        json!("Jobs")
    );
    // Keyboard: the first Tab reaches the skip link, and it is a real link.
    tab.press_key("Tab").unwrap();
    assert_eq!(js(&tab, "document.activeElement.className"), json!("skip"));
    screenshot(&tab, "static-01-first-page-1280.png");

    // The form is built from the real catalog: every robot and soil preset is offered.
    tab.navigate_to(&format!("{}/#/new", server.root)).unwrap();
    let robots = wait_for(
        &tab,
        "[...document.querySelectorAll('#robot option')].map(o => o.value).join(',')",
        Duration::from_secs(20),
        "the form built from the presets",
    );
    assert_eq!(robots, json!("awd,fwd1,fwd2,rwd1,rwd2"));
    assert_eq!(
        js(
            &tab,
            "[...document.querySelectorAll('#soil option')].map(o => o.value).join(',')"
        ),
        json!("clayey_loam,sandy_loam")
    );
    // Every control has a label.
    assert_eq!(
        js(
            &tab,
            "[...document.querySelectorAll('form input, form select, form textarea')] \
                  .filter(el => !document.querySelector(`label[for=\"${el.id}\"]`)).length"
        ),
        json!(0)
    );

    // Three problems at once, each shown next to its field; focus goes to the first.
    set(&tab, "speed_kmh", "500");
    set(&tab, "mass_kg", "-5");
    set(&tab, "depth_mode", "set");
    set(&tab, "depth_m", "-0.02");
    tab.find_element("#submit").unwrap().click().unwrap();
    let pointer = wait_for(
        &tab,
        "document.querySelector('#error-speed_kmh span')?.dataset.pointer",
        Duration::from_secs(20),
        "the error at the speed field",
    );
    assert_eq!(pointer, json!("/inputs/scenario/cycle/speed_kmh"));
    assert_eq!(
        js(
            &tab,
            "document.querySelector('#error-mass_kg span')?.dataset.pointer"
        ),
        json!("/inputs/scenario/robot/mass_kg")
    );
    assert_eq!(
        js(
            &tab,
            "document.querySelector('#error-depth_m span')?.dataset.pointer"
        ),
        json!("/inputs/scenario/implement/set_depth_m"),
        "a set depth's error lands at the depth field"
    );
    for id in ["speed_kmh", "mass_kg", "depth_m"] {
        assert_eq!(
            js(
                &tab,
                &format!("document.getElementById('{id}').getAttribute('aria-invalid')")
            ),
            json!("true"),
            "{id}"
        );
    }
    assert_eq!(
        js(&tab, "document.querySelector('#error-robot span')"),
        Value::Null,
        "a robot error goes to the mass field, the longest matching pointer"
    );
    let focused = js(&tab, "document.activeElement.id");
    assert!(
        ["speed_kmh", "mass_kg", "depth_m"].contains(&focused.as_str().unwrap()),
        "{focused}"
    );
    let summary = js(&tab, "document.getElementById('form-errors').innerText").to_string();
    assert!(summary.contains("3 problems"), "{summary}");
    screenshot(&tab, "static-02-validation-errors-1280.png");

    // A fix clears its error on the next submission.
    set(&tab, "speed_kmh", "8");
    tab.find_element("#submit").unwrap().click().unwrap();
    wait_for(
        &tab,
        "document.querySelector('#error-speed_kmh span') === null && \
         document.querySelector('#error-mass_kg span') !== null",
        Duration::from_secs(20),
        "the speed error to clear",
    );
    // Overrides that are not JSON are caught in the page, at their field.
    set(&tab, "overrides", "{not json");
    tab.find_element("#submit").unwrap().click().unwrap();
    wait_for(
        &tab,
        "document.querySelector('#error-overrides span')?.innerText.includes('not JSON')",
        Duration::from_secs(10),
        "the overrides error",
    );
    assert_eq!(
        js(&tab, "JSON.stringify(window.__errors)"),
        json!("[]"),
        "no script error or CSP violation"
    );

    // Phone width: one column, nothing wider than the screen.
    let phone_profile = TempDir::new("chromium-profile-phone");
    let phone = browser(&phone_profile, (390, 844));
    let tab = phone.new_tab().unwrap();
    tab.navigate_to(&format!("{}/#/new", server.root)).unwrap();
    wait_for(
        &tab,
        "document.querySelectorAll('#robot option').length",
        Duration::from_secs(20),
        "the form at phone width",
    );
    assert_eq!(
        js(
            &tab,
            "document.documentElement.scrollWidth <= window.innerWidth"
        ),
        json!(true),
        "no horizontal scrolling at phone width"
    );
    screenshot(&tab, "static-03-new-simulation-phone.png");
}
