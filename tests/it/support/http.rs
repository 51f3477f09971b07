//! REST clients for the server started by [`super::TestServer`]: one reqwest client, replies
//! kept as status, content type and text, and the problem+json pieces tests look at.

use std::time::Duration;

use serde_json::Value;

use super::TestServer;

pub const PROBLEM: &str = "application/problem+json";

/// A client with a timeout long enough for the slowest request a test sends.
pub fn client() -> reqwest::Client {
    reqwest::Client::builder()
        .timeout(Duration::from_secs(120))
        .build()
        .unwrap()
}

/// Checks that `res` is a problem+json reply with `status` (before its body is read).
#[track_caller]
pub fn assert_problem(res: &reqwest::Response, status: u16) {
    assert_eq!(res.status().as_u16(), status);
    assert_eq!(res.headers()["content-type"], PROBLEM);
}

/// A reply as the client saw it.
pub struct Reply {
    pub status: u16,
    pub content_type: String,
    pub text: String,
}

impl Reply {
    pub async fn read(res: reqwest::Response) -> Self {
        let status = res.status().as_u16();
        let content_type = res
            .headers()
            .get("content-type")
            .map(|v| v.to_str().unwrap().to_string())
            .unwrap_or_default();
        Self {
            status,
            content_type,
            text: res.text().await.unwrap(),
        }
    }

    /// The body as JSON; panics (with the body) when it is not JSON.
    pub fn json(&self) -> Value {
        serde_json::from_str(&self.text).unwrap_or_else(|e| panic!("not JSON ({e}): {}", self.text))
    }

    /// (status, content type, body as JSON or `null`).
    pub fn parts(&self) -> (u16, String, Value) {
        (
            self.status,
            self.content_type.clone(),
            serde_json::from_str(&self.text).unwrap_or(Value::Null),
        )
    }

    /// The problem's `(pointer, detail)` list, after checking it is a problem+json `status`.
    #[track_caller]
    pub fn problem(&self, status: u16) -> Vec<(String, String)> {
        assert_eq!(self.status, status, "{}", self.text);
        assert_eq!(self.content_type, PROBLEM, "{}", self.text);
        let v = self.json();
        assert_eq!(v["status"], status);
        v["errors"]
            .as_array()
            .expect("a problem lists the offending fields")
            .iter()
            .map(|e| {
                (
                    e["pointer"].as_str().unwrap().to_string(),
                    e["detail"].as_str().unwrap().to_string(),
                )
            })
            .collect()
    }
}

/// POST `body` (already serialised) as JSON, with an optional `Accept`.
pub async fn post_text(
    server: &TestServer,
    path: &str,
    body: String,
    accept: Option<&str>,
) -> Reply {
    let mut req = client()
        .post(server.url(path))
        .header("content-type", "application/json")
        .body(body);
    if let Some(a) = accept {
        req = req.header("accept", a);
    }
    Reply::read(req.send().await.unwrap()).await
}

pub async fn post(server: &TestServer, path: &str, body: &Value) -> Reply {
    post_text(server, path, body.to_string(), None).await
}

/// The JSON reply of a request that must succeed.
pub async fn ok(server: &TestServer, path: &str, body: &Value) -> Value {
    let reply = post(server, path, body).await;
    assert_eq!(reply.status, 200, "{path} {body}: {}", reply.text);
    reply.json()
}

/// The JSON pointers a problem+json body names (empty when it names none).
pub fn pointers(problem: &Value) -> Vec<String> {
    problem["errors"]
        .as_array()
        .map(|a| {
            a.iter()
                .map(|e| e["pointer"].as_str().unwrap().to_string())
                .collect()
        })
        .unwrap_or_default()
}

/// The numbers of a JSON array.
pub fn f64s(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap_or_else(|| panic!("{v} is not an array"))
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}
