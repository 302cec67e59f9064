//! The HTTP layer: a few worker threads on one `tiny_http` server, the trust check first on every
//! request, then the API or the page.

use crate::trust::{RequestInfo, Trust};
use crate::work::Workspace;
use std::io::Read;
use std::net::SocketAddr;
use std::sync::Arc;
use std::thread::JoinHandle;

/// Requests are small JSON or a run file; anything larger is refused before it is read whole.
pub const MAX_BODY: usize = 64 << 20;
const WORKERS: usize = 4;

/// An answer: status, content type and body.
pub struct Reply {
    pub status: u16,
    pub content_type: &'static str,
    pub body: Vec<u8>,
}

impl Reply {
    pub fn json(status: u16, body: String) -> Reply {
        Reply {
            status,
            content_type: "application/json",
            body: body.into_bytes(),
        }
    }
    /// An error as `{"error": "..."}`.
    pub fn error(status: u16, message: impl std::fmt::Display) -> Reply {
        Reply::json(
            status,
            serde_json::json!({ "error": message.to_string() }).to_string(),
        )
    }
}

/// A running server; dropping it does not stop it, [`Running::stop`] does.
pub struct Running {
    pub addr: SocketAddr,
    server: Arc<tiny_http::Server>,
    workers: Vec<JoinHandle<()>>,
}

impl Running {
    /// Stop accepting and wait for the workers to finish their request.
    pub fn stop(self) {
        for _ in &self.workers {
            self.server.unblock();
        }
        for w in self.workers {
            let _ = w.join();
        }
    }
    /// Serve until the process ends.
    pub fn wait(self) {
        for w in self.workers {
            let _ = w.join();
        }
    }
}

/// Bind `addr` and serve `ws` under `trust`.
pub fn serve(
    addr: SocketAddr,
    trust: Trust,
    ws: Workspace,
) -> Result<Running, Box<dyn std::error::Error + Send + Sync>> {
    let server = Arc::new(
        tiny_http::Server::http(addr).map_err(|e| format!("cannot listen on {addr}: {e}"))?,
    );
    let addr = server
        .server_addr()
        .to_ip()
        .ok_or("the server has no IP address")?;
    let (trust, ws) = (Arc::new(trust), Arc::new(ws));
    let workers = (0..WORKERS)
        .map(|_| {
            let (server, trust, ws) = (server.clone(), trust.clone(), ws.clone());
            std::thread::spawn(move || {
                while let Ok(req) = server.recv() {
                    answer(req, &trust, &ws);
                }
            })
        })
        .collect();
    Ok(Running {
        addr,
        server,
        workers,
    })
}

fn answer(mut req: tiny_http::Request, trust: &Trust, ws: &Workspace) {
    let method = req.method().as_str().to_string();
    let url = req.url().to_string();
    let (path, query) = url.split_once('?').unwrap_or((&url, ""));
    let headers: Vec<(String, String)> = req
        .headers()
        .iter()
        .map(|h| (h.field.as_str().to_string(), h.value.as_str().to_string()))
        .collect();
    let info = RequestInfo {
        method: &method,
        path,
        query,
        headers: &headers,
    };
    let reply = match trust.check(&info) {
        Err(d) => Reply::error(d.status, d.reason),
        Ok(()) => match read_body(&mut req) {
            Ok(body) => crate::api::route(ws, &method, path, query, &body),
            Err(r) => r,
        },
    };
    let content_type =
        tiny_http::Header::from_bytes("Content-Type", reply.content_type).expect("a valid header");
    // The page and its data are the panel's own: never cached, never framed by another site.
    let no_store =
        tiny_http::Header::from_bytes("Cache-Control", "no-store").expect("a valid header");
    let frames = tiny_http::Header::from_bytes("X-Frame-Options", "DENY").expect("a valid header");
    let resp = tiny_http::Response::from_data(reply.body)
        .with_status_code(reply.status)
        .with_header(content_type)
        .with_header(no_store)
        .with_header(frames);
    // A browser that went away is not an error of the panel.
    let _ = req.respond(resp);
}

fn read_body(req: &mut tiny_http::Request) -> Result<Vec<u8>, Reply> {
    if req.body_length().is_some_and(|n| n > MAX_BODY) {
        return Err(Reply::error(413, format!("body over {MAX_BODY} bytes")));
    }
    let mut body = Vec::new();
    req.as_reader()
        .take(MAX_BODY as u64 + 1)
        .read_to_end(&mut body)
        .map_err(|e| Reply::error(400, format!("reading the body: {e}")))?;
    if body.len() > MAX_BODY {
        return Err(Reply::error(413, format!("body over {MAX_BODY} bytes")));
    }
    Ok(body)
}
