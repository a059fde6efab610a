//! The page's files, embedded in the binary: a request names one of them, never a path on
//! the file system.

use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};

/// Every file: its name, its type and its bytes.
const FILES: [(&str, &str, &str); 7] = [
    (
        "index.html",
        "text/html; charset=utf-8",
        include_str!("../assets/index.html"),
    ),
    (
        "admin.html",
        "text/html; charset=utf-8",
        include_str!("../assets/admin.html"),
    ),
    (
        "replay.html",
        "text/html; charset=utf-8",
        include_str!("../assets/replay.html"),
    ),
    (
        "style.css",
        "text/css; charset=utf-8",
        include_str!("../assets/style.css"),
    ),
    (
        "grid.js",
        "text/javascript; charset=utf-8",
        include_str!("../assets/grid.js"),
    ),
    (
        "app.js",
        "text/javascript; charset=utf-8",
        include_str!("../assets/app.js"),
    ),
    (
        "admin.js",
        "text/javascript; charset=utf-8",
        include_str!("../assets/admin.js"),
    ),
];

/// The file `name` with its type, if it is one of the page's.
pub fn file(name: &str) -> Option<Response> {
    let (_, kind, body) = FILES
        .iter()
        .find(|(n, _, _)| *n == name && !n.ends_with(".html"))?;
    Some(respond(kind, body))
}

/// One of the pages (`index.html`, `admin.html`, `replay.html`).
pub fn page(name: &str) -> Response {
    match FILES.iter().find(|(n, _, _)| *n == name) {
        Some((_, kind, body)) => respond(kind, body),
        None => (StatusCode::NOT_FOUND, "no such page").into_response(),
    }
}

fn respond(kind: &'static str, body: &'static str) -> Response {
    let mut r = (StatusCode::OK, [(header::CONTENT_TYPE, kind)], body).into_response();
    r.headers_mut()
        .insert(header::CACHE_CONTROL, HeaderValue::from_static("no-cache"));
    r
}
