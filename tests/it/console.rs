//! The browser console as the server serves it: `GET /` and every file it loads (followed
//! from the page's `src`/`href` attributes and the modules' imports) come with their content
//! type, the strict Content-Security-Policy and the security headers; they reference only
//! same-origin paths; no file names another origin; every file in `src/http/console/` is
//! served byte for byte and reached from the page. (The page in a browser: tests/browser.)

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use crate::support::http::{client, Reply, PROBLEM};
use crate::support::TestServer;

const CSP: &str = "default-src 'none'; script-src 'self'; style-src 'self'; \
img-src 'self' data: blob:; connect-src 'self'; base-uri 'none'; form-action 'none'; \
frame-ancestors 'none'";

/// The only absolute URL a console file may contain: the SVG namespace that
/// `createElementNS` takes, a name that is never fetched.
const SVG_NAMESPACE: &str = "http://www.w3.org/2000/svg";

const CONSOLE_DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/src/http/console");

/// A served file: its reply and headers.
struct Served {
    status: u16,
    headers: reqwest::header::HeaderMap,
    text: String,
}

async fn get(server: &TestServer, path: &str) -> Served {
    let res = client().get(server.url(path)).send().await.unwrap();
    let status = res.status().as_u16();
    let headers = res.headers().clone();
    Served {
        status,
        headers,
        text: res.text().await.unwrap(),
    }
}

fn header<'a>(s: &'a Served, name: &str) -> &'a str {
    s.headers
        .get(name)
        .unwrap_or_else(|| panic!("no {name} header"))
        .to_str()
        .unwrap()
}

/// The values of `attr="..."` in an HTML text.
fn attribute_values(html: &str, attr: &str) -> Vec<String> {
    let needle = format!(" {attr}=\"");
    html.match_indices(&needle)
        .map(|(i, _)| {
            let rest = &html[i + needle.len()..];
            rest[..rest.find('"').expect("a closed attribute")].to_string()
        })
        .collect()
}

/// The module specifiers of a JavaScript module's static imports (`from "x"`, `import "x"`).
fn imports(js: &str) -> Vec<String> {
    js.lines()
        .map(str::trim)
        .filter(|l| l.starts_with("import "))
        .map(|l| {
            let quoted = l
                .rsplit(" from ")
                .next()
                .unwrap()
                .trim_start_matches("import ");
            quoted
                .trim()
                .trim_end_matches(';')
                .trim_matches('"')
                .to_string()
        })
        .collect()
}

/// A specifier relative to `/console/` as a path, or the absolute same-origin path.
fn resolve(spec: &str) -> String {
    match spec.strip_prefix("./") {
        Some(name) => format!("/console/{name}"),
        None => spec.to_string(),
    }
}

/// Checks the reference is same-origin: a path on this server (not `//host`), or data.
#[track_caller]
fn assert_same_origin(from: &str, spec: &str) {
    let ok = (spec.starts_with('/') && !spec.starts_with("//"))
        || spec.starts_with("./")
        || spec.starts_with("data:");
    assert!(
        ok,
        "{from} references {spec:?}, which is not a same-origin path"
    );
}

fn expected_type(path: &str) -> &'static str {
    match path.rsplit('.').next() {
        Some("js") => "text/javascript; charset=utf-8",
        Some("css") => "text/css; charset=utf-8",
        _ => "text/html; charset=utf-8",
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_console_and_its_files_are_served_same_origin_with_the_security_headers() {
    let server = TestServer::default().await;
    let mut served: BTreeMap<String, String> = BTreeMap::new();
    let mut queue = vec!["/".to_string()];
    while let Some(path) = queue.pop() {
        if served.contains_key(&path) {
            continue;
        }
        let s = get(&server, &path).await;
        assert_eq!(s.status, 200, "GET {path}: {}", s.text);
        assert_eq!(header(&s, "content-type"), expected_type(&path), "{path}");
        assert_eq!(header(&s, "content-security-policy"), CSP, "{path}");
        assert_eq!(header(&s, "x-content-type-options"), "nosniff", "{path}");
        assert_eq!(header(&s, "referrer-policy"), "no-referrer", "{path}");
        assert_eq!(header(&s, "x-frame-options"), "DENY", "{path}");
        assert_eq!(header(&s, "cache-control"), "no-cache", "{path}");

        let refs: Vec<String> = if path == "/" {
            assert!(
                !s.text.contains("<script>")
                    && !s.text.contains("<style")
                    && !s.text.contains(" style="),
                "the CSP forbids inline scripts and styles"
            );
            ["src", "href"]
                .iter()
                .flat_map(|a| attribute_values(&s.text, a))
                .collect()
        } else if path.ends_with(".js") {
            imports(&s.text)
        } else {
            Vec::new()
        };
        for r in refs {
            assert_same_origin(&path, &r);
            if !r.starts_with("data:") {
                queue.push(resolve(&r));
            }
        }
        // No other origin anywhere in the file, not even in a comment.
        for scheme in ["http://", "https://"] {
            for (i, _) in s.text.match_indices(scheme) {
                assert!(
                    s.text[i..].starts_with(SVG_NAMESPACE),
                    "{path} names another origin: {:?}",
                    &s.text[i..(i + 60).min(s.text.len())]
                );
            }
        }
        served.insert(path, s.text);
    }

    // Every file in the console's folder is served as it is in the repository, and reached
    // from the page: none is left out, none is served from somewhere else.
    let mut on_disk = BTreeSet::new();
    for entry in std::fs::read_dir(CONSOLE_DIR).unwrap() {
        let entry = entry.unwrap();
        let name = entry.file_name().into_string().unwrap();
        let path = if name == "index.html" {
            "/".to_string()
        } else {
            format!("/console/{name}")
        };
        let text = std::fs::read_to_string(Path::new(CONSOLE_DIR).join(&name)).unwrap();
        assert_eq!(
            served.get(&path),
            Some(&text),
            "{name} is not served at {path} as it is in the repository"
        );
        on_disk.insert(path);
    }
    let reached: BTreeSet<String> = served.keys().cloned().collect();
    assert_eq!(
        reached, on_disk,
        "the page reaches exactly the files in {CONSOLE_DIR}"
    );
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_unknown_console_file_is_a_problem_404_and_post_is_405() {
    let server = TestServer::default().await;
    let s = get(&server, "/console/secret.txt").await;
    assert_eq!(s.status, 404);
    assert_eq!(header(&s, "content-type"), PROBLEM);
    assert!(s.text.contains("console.js"), "{}", s.text);
    // Not a way out of the folder either.
    let s = get(&server, "/console/..%2FCargo.toml").await;
    assert_eq!(s.status, 404, "{}", s.text);

    let res = client()
        .post(server.url("/"))
        .body("{}")
        .send()
        .await
        .unwrap();
    let reply = Reply::read(res).await;
    assert_eq!(reply.status, 405);
    assert_eq!(reply.content_type, PROBLEM);
    server.stop().await;
}
