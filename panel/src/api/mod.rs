//! The JSON API: one function per route, each calling what the matching `design` command calls.

mod analysis;
mod ctl;
mod design_file;
mod model_view;
pub mod runs;

pub use runs::series_of;

use crate::server::Reply;
use crate::work::Workspace;
use serde_json::Value;

/// Dispatch a request that passed the trust check.
pub fn route(ws: &Workspace, method: &str, path: &str, query: &str, body: &[u8]) -> Reply {
    let q = Query::parse(query);
    let result = match (method, path) {
        ("GET", "/" | "/index.html") => return crate::assets::index(),
        ("GET", "/api/configs") => model_view::configs(ws),
        ("GET", "/api/model") => model_view::model(ws),
        ("POST", "/api/rig") => json(body).and_then(|b| model_view::select_rig(ws, &b)),
        ("GET", "/api/shapes") => model_view::shapes(ws),
        ("GET", "/api/design") => design_file::read(ws, &q),
        ("POST", "/api/synth") => json(body).and_then(|b| design_file::synth(ws, &b)),
        ("POST", "/api/simulate") => json(body).and_then(|b| runs::simulate(ws, &b)),
        ("POST", "/api/evaluate") => json(body).and_then(|b| runs::evaluate(ws, &b)),
        ("GET", "/api/run") => runs::series(ws, &q),
        ("POST", "/api/runs/exp") => runs::upload(ws, body),
        ("GET", "/api/animate") => runs::animate(ws, &q),
        ("GET", "/api/bode") => analysis::bode(ws, &q),
        ("GET", "/api/pzmap") => analysis::pzmap(ws),
        ("GET", "/api/scope") => ctl::scope(ws, &q),
        ("GET", "/api/status") => ctl::status(ws, &q),
        ("POST", p) if p.starts_with("/api/ctl/") => {
            json_or_empty(body).and_then(|b| ctl::command(ws, &p["/api/ctl/".len()..], &q, &b))
        }
        (_, p) if p.starts_with("/api/") || p == "/" => {
            return Reply::error(405, format!("{method} {path}: no such request"));
        }
        _ => return Reply::error(404, format!("{path}: not found")),
    };
    match result {
        Ok(v) => Reply::json(200, v.to_string()),
        Err(e) => Reply::error(e.status, e.message),
    }
}

/// A refused API request.
#[derive(Debug)]
pub struct ApiError {
    pub status: u16,
    pub message: String,
}

/// Bad input (400) from anything displayable.
pub fn bad(e: impl std::fmt::Display) -> ApiError {
    ApiError {
        status: 400,
        message: e.to_string(),
    }
}

type ApiResult = Result<Value, ApiError>;

fn json(body: &[u8]) -> Result<Value, ApiError> {
    serde_json::from_slice(body).map_err(|e| bad(format!("the request body is not JSON: {e}")))
}

fn json_or_empty(body: &[u8]) -> Result<Value, ApiError> {
    if body.iter().all(u8::is_ascii_whitespace) {
        Ok(Value::Null)
    } else {
        json(body)
    }
}

/// A JSON text a `design` command printed, as a value.
fn parsed(text: &str) -> ApiResult {
    serde_json::from_str(text).map_err(|e| bad(format!("unexpected output: {e}")))
}

/// The query string's parameters, percent-decoded.
pub struct Query(Vec<(String, String)>);

impl Query {
    pub fn parse(q: &str) -> Query {
        Query(
            q.split('&')
                .filter(|kv| !kv.is_empty())
                .map(|kv| {
                    let (k, v) = kv.split_once('=').unwrap_or((kv, ""));
                    (decode(k), decode(v))
                })
                .collect(),
        )
    }
    pub fn get(&self, key: &str) -> Option<&str> {
        self.0
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }
    /// A number parameter, or the default when absent.
    pub fn number(&self, key: &str, default: f64) -> Result<f64, ApiError> {
        match self.get(key) {
            None | Some("") => Ok(default),
            Some(v) => v
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| bad(format!("{key} = {v:?}: expected a number"))),
        }
    }
}

fn decode(s: &str) -> String {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        match b[i] {
            b'+' => out.push(b' '),
            b'%' if i + 2 < b.len() => {
                match u8::from_str_radix(std::str::from_utf8(&b[i + 1..i + 3]).unwrap_or("zz"), 16)
                {
                    Ok(v) => {
                        out.push(v);
                        i += 2;
                    }
                    Err(_) => out.push(b'%'),
                }
            }
            c => out.push(c),
        }
        i += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}
