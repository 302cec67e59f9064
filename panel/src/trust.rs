//! Who may use the panel, checked on every request before anything else runs.
//!
//! RELIABILITY.md's trust model extended to the browser: by default the server binds 127.0.0.1
//! and answers only requests whose `Host` names the loopback (a web page elsewhere cannot reach it
//! through DNS rebinding) and whose `Origin`, when a browser sends one, is the panel's own (another
//! site's page cannot post a command). A bind to any other address needs `--allow-remote` and a
//! `--token-file`; every request then carries the token (header `X-Flexarm-Token`, or `?token=` on
//! the page's first load). Stop is always allowed: stopping the arm must never be harder than
//! starting it.

use std::net::IpAddr;
use std::path::{Path, PathBuf};

/// The path of the stop command, allowed to everyone.
pub const STOP_PATH: &str = "/api/ctl/stop";
/// The header that carries the token.
pub const TOKEN_HEADER: &str = "X-Flexarm-Token";

/// Why the server will not start with these options.
#[derive(Debug, thiserror::Error)]
pub enum TrustError {
    #[error(
        "--bind {0}: not a loopback address; a remote bind needs --allow-remote and --token-file FILE"
    )]
    RemoteNotAllowed(IpAddr),
    #[error(
        "--allow-remote needs --token-file FILE (every request but stop then carries the token)"
    )]
    NoToken,
    #[error("--token-file {path}: {message}")]
    TokenFile { path: PathBuf, message: String },
}

/// Why a request was refused: the HTTP status and the reason sent back.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Denied {
    pub status: u16,
    pub reason: String,
}

/// What the trust check looks at in a request.
pub struct RequestInfo<'a> {
    pub method: &'a str,
    /// The path without the query.
    pub path: &'a str,
    pub query: &'a str,
    /// `(name, value)`, names in any case.
    pub headers: &'a [(String, String)],
}

impl RequestInfo<'_> {
    fn header(&self, name: &str) -> Option<&str> {
        self.headers
            .iter()
            .find(|(n, _)| n.eq_ignore_ascii_case(name))
            .map(|(_, v)| v.as_str())
    }
}

/// The checks of one server.
#[derive(Debug, Clone)]
pub struct Trust {
    token: Option<String>,
    loopback_only: bool,
}

/// Reads a token file: not empty, at least 16 characters, readable by its owner alone.
pub fn read_token(path: &Path) -> Result<String, TrustError> {
    use std::os::unix::fs::PermissionsExt;
    let err = |message: String| TrustError::TokenFile {
        path: path.to_path_buf(),
        message,
    };
    let meta = std::fs::metadata(path).map_err(|e| err(e.to_string()))?;
    let mode = meta.permissions().mode() & 0o777;
    if mode & 0o077 != 0 {
        return Err(err(format!(
            "mode {mode:04o}: others may read the token; chmod 600 it"
        )));
    }
    let text = std::fs::read_to_string(path).map_err(|e| err(e.to_string()))?;
    let token = text.trim().to_string();
    if token.chars().count() < 16 || token.chars().any(|c| c.is_whitespace() || c.is_control()) {
        return Err(err(
            "expected one token of at least 16 characters without spaces".into(),
        ));
    }
    Ok(token)
}

impl Trust {
    /// The trust of a server bound to `bind`.
    pub fn new(
        bind: IpAddr,
        allow_remote: bool,
        token_file: Option<&Path>,
    ) -> Result<Trust, TrustError> {
        if !bind.is_loopback() && !allow_remote {
            return Err(TrustError::RemoteNotAllowed(bind));
        }
        if allow_remote && token_file.is_none() {
            return Err(TrustError::NoToken);
        }
        let token = token_file.map(read_token).transpose()?;
        Ok(Trust {
            token,
            loopback_only: bind.is_loopback(),
        })
    }

    /// Whether the request may go on.
    pub fn check(&self, r: &RequestInfo) -> Result<(), Denied> {
        if r.method == "POST" && r.path == STOP_PATH {
            return Ok(());
        }
        let deny = |status, reason: String| Err(Denied { status, reason });
        let host = r.header("Host").unwrap_or("");
        if self.loopback_only && !is_loopback_host(host) {
            return deny(
                403,
                format!("Host {host:?}: the panel answers on the loopback only"),
            );
        }
        if let Some(token) = &self.token {
            let given = r
                .header(TOKEN_HEADER)
                .or_else(|| query_value(r.query, "token"));
            if !given.is_some_and(|g| same(g.as_bytes(), token.as_bytes())) {
                return deny(
                    401,
                    format!("missing or wrong token: send it in {TOKEN_HEADER}"),
                );
            }
        }
        if r.method != "GET"
            && r.method != "HEAD"
            && let Some(origin) = r.header("Origin")
        {
            let own = origin
                .strip_prefix("http://")
                .is_some_and(|o| o.eq_ignore_ascii_case(host));
            if !own {
                return deny(
                    403,
                    format!("Origin {origin:?} is not the panel's own (http://{host})"),
                );
            }
        }
        Ok(())
    }
}

/// `Host` names the loopback: 127.x.y.z, localhost or [::1], with any port.
fn is_loopback_host(host: &str) -> bool {
    let name = if let Some(rest) = host.strip_prefix('[') {
        rest.split(']').next().unwrap_or("")
    } else {
        host.rsplit_once(':').map_or(host, |(h, _)| h)
    };
    name.eq_ignore_ascii_case("localhost")
        || name.parse::<IpAddr>().is_ok_and(|ip| ip.is_loopback())
}

/// The value of `key` in a query string (no percent-decoding: tokens are plain characters).
pub fn query_value<'a>(query: &'a str, key: &str) -> Option<&'a str> {
    query
        .split('&')
        .filter_map(|kv| kv.split_once('='))
        .find(|(k, _)| *k == key)
        .map(|(_, v)| v)
}

/// Comparison in time independent of where the first difference is.
fn same(a: &[u8], b: &[u8]) -> bool {
    a.len() == b.len() && a.iter().zip(b).fold(0u8, |d, (x, y)| d | (x ^ y)) == 0
}
