//! The dashboard's files (`static/`), compiled into the binary so that an installed `tilth
//! serve` has them wherever it runs, with their content types and the Content-Security-Policy
//! they are written for (no inline script or style, nothing from another origin). The job
//! service answers `GET /` and `GET /{file}` from [`file`].

/// The policy to send with every dashboard response.
pub const CONTENT_SECURITY_POLICY: &str = "default-src 'self'; script-src 'self'; style-src 'self'; \
     img-src 'self' data:; connect-src 'self'; object-src 'none'; base-uri 'none'; \
     form-action 'self'; frame-ancestors 'none'";

macro_rules! files {
    ($( $name:literal => $type:literal, )*) => {
        /// Every file of `static/`: (name, content type, contents).
        pub const FILES: &[(&str, &str, &str)] = &[
            $( ($name, $type, include_str!(concat!("../static/", $name))), )*
        ];
    };
}

files! {
    "index.html" => "text/html; charset=utf-8",
    "style.css" => "text/css; charset=utf-8",
    "app.js" => "text/javascript; charset=utf-8",
    "api.js" => "text/javascript; charset=utf-8",
    "dom.js" => "text/javascript; charset=utf-8",
    "jobs.js" => "text/javascript; charset=utf-8",
    "newjob.js" => "text/javascript; charset=utf-8",
    "detail.js" => "text/javascript; charset=utf-8",
    "studies.js" => "text/javascript; charset=utf-8",
    "compare.js" => "text/javascript; charset=utf-8",
    "field.js" => "text/javascript; charset=utf-8",
}

/// The file at a request path (`/` is `index.html`): its content type and contents.
pub fn file(path: &str) -> Option<(&'static str, &'static str)> {
    let name = path.strip_prefix('/').unwrap_or(path);
    let name = if name.is_empty() { "index.html" } else { name };
    FILES
        .iter()
        .find(|(n, _, _)| *n == name)
        .map(|(_, t, body)| (*t, *body))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_file_of_static_is_served_and_nothing_else() {
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/static");
        let mut on_disk: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        on_disk.sort();
        let mut listed: Vec<String> = FILES.iter().map(|f| f.0.to_owned()).collect();
        listed.sort();
        assert_eq!(listed, on_disk, "list every file of static/ in FILES");
        assert_eq!(file("/").map(|f| f.0), Some("text/html; charset=utf-8"));
        assert!(file("/app.js").is_some_and(|f| f.1.contains("import")));
        assert_eq!(file("/../Cargo.toml"), None);
        assert_eq!(file("/missing.js"), None);
    }

    #[test]
    fn the_pages_need_no_inline_script_or_style() {
        for (name, _, body) in FILES.iter().filter(|f| f.0.ends_with(".html")) {
            assert!(!body.contains("<script>"), "{name}: an inline script");
            assert!(!body.contains(" style="), "{name}: an inline style");
            assert!(!body.contains("onclick="), "{name}: an inline handler");
            assert!(
                !body.contains("http://") && !body.contains("https://"),
                "{name}: another origin"
            );
        }
        for (name, _, body) in FILES.iter().filter(|f| f.0.ends_with(".js")) {
            assert!(!body.contains("innerHTML"), "{name}: markup from strings");
            assert!(!body.contains("eval("), "{name}: eval");
        }
        assert!(!CONTENT_SECURITY_POLICY.contains("unsafe-inline"));
    }
}
