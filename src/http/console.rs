//! The browser console (`GET /` and `GET /console/{asset}`): a single page compiled into the
//! binary that drives the public REST API from the browser. The files live in
//! `src/http/console/`; there is no build step, so what is in the repository is what is served.

use axum::extract::Path;
use axum::http::{header, HeaderName, HeaderValue, StatusCode};
use axum::response::{IntoResponse, Response};

use super::problem::Problem;

/// Everything the page may load or contact: its own origin only. No inline script or style,
/// no frames, no form posts; `blob:` and `data:` images for the downloads and the figure.
pub const CONTENT_SECURITY_POLICY: &str = "default-src 'none'; script-src 'self'; \
style-src 'self'; img-src 'self' data: blob:; connect-src 'self'; base-uri 'none'; \
form-action 'none'; frame-ancestors 'none'";

/// The page, compiled in.
pub const INDEX_HTML: &str = include_str!("console/index.html");

/// One file under `/console/`.
pub struct Asset {
    pub name: &'static str,
    pub content_type: &'static str,
    pub body: &'static str,
}

const JS: &str = "text/javascript; charset=utf-8";
const CSS: &str = "text/css; charset=utf-8";

const fn file(name: &'static str, content_type: &'static str, body: &'static str) -> Asset {
    Asset {
        name,
        content_type,
        body,
    }
}

/// The files under `/console/` (the names openapi.yaml lists for `{asset}`).
pub const ASSETS: &[Asset] = &[
    file("console.css", CSS, include_str!("console/console.css")),
    file("console.js", JS, include_str!("console/console.js")),
    file("api.js", JS, include_str!("console/api.js")),
    file("geometry.js", JS, include_str!("console/geometry.js")),
    file("view.js", JS, include_str!("console/view.js")),
    file("world.js", JS, include_str!("console/world.js")),
    file("run.js", JS, include_str!("console/run.js")),
];

/// `body` with its content type and the security headers every console file gets. The files
/// change with the binary, so caches must revalidate (`no-cache`) rather than keep a stale
/// page against a newer API.
fn served(content_type: &'static str, body: &'static str) -> Response {
    let mut res = (StatusCode::OK, body).into_response();
    let headers = res.headers_mut();
    let fixed: [(HeaderName, &'static str); 6] = [
        (header::CONTENT_TYPE, content_type),
        (header::CONTENT_SECURITY_POLICY, CONTENT_SECURITY_POLICY),
        (header::X_CONTENT_TYPE_OPTIONS, "nosniff"),
        (header::REFERRER_POLICY, "no-referrer"),
        (header::X_FRAME_OPTIONS, "DENY"),
        (header::CACHE_CONTROL, "no-cache"),
    ];
    for (name, value) in fixed {
        headers.insert(name, HeaderValue::from_static(value));
    }
    res
}

pub(super) async fn index() -> Response {
    served("text/html; charset=utf-8", INDEX_HTML)
}

pub(super) async fn asset(Path(name): Path<String>) -> Result<Response, Problem> {
    ASSETS
        .iter()
        .find(|a| a.name == name)
        .map(|a| served(a.content_type, a.body))
        .ok_or_else(|| {
            Problem::not_found(format!(
                "no console file {name:?}; the console serves: {}",
                ASSETS.iter().map(|a| a.name).collect::<Vec<_>>().join(", ")
            ))
        })
}
