//! The panel's trust rules over real HTTP: loopback by default (Host checked against DNS
//! rebinding, Origin against cross-site posts), a token on every request but stop once one is
//! configured, a remote bind only with --allow-remote and a private token file, stop always.

#[path = "support/guards.rs"]
mod guards;
#[path = "support/http.rs"]
mod http;

use guards::{Server, TempDir};
use http::request;
use panel::server::serve;
use panel::trust::{Trust, TrustError};
use panel::work::Workspace;
use std::net::{IpAddr, Ipv4Addr, SocketAddr};
use std::os::unix::fs::PermissionsExt;
use std::path::{Path, PathBuf};

fn configs() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs")
}

fn start(bind: IpAddr, trust: Trust, dir: &TempDir) -> Server {
    let ws = Workspace::new(&configs(), &dir.0.join("work"), None).unwrap();
    Server(Some(serve(SocketAddr::new(bind, 0), trust, ws).unwrap()))
}

fn token_file(dir: &TempDir, token: &str, mode: u32) -> PathBuf {
    let p = dir.0.join(format!("token-{mode:o}"));
    std::fs::write(&p, format!("{token}\n")).unwrap();
    std::fs::set_permissions(&p, std::fs::Permissions::from_mode(mode)).unwrap();
    p
}

const LOOPBACK: IpAddr = IpAddr::V4(Ipv4Addr::LOCALHOST);
const TOKEN: &str = "a-token-of-32-characters-0123456";

#[test]
fn loopback_answers_its_own_host_and_refuses_others_and_foreign_origins() {
    let dir = TempDir::new("loopback");
    let s = start(LOOPBACK, Trust::new(LOOPBACK, false, None).unwrap(), &dir);
    let a = s.addr();
    let (code, body) = request(a, "GET", "/api/configs", &[], "");
    assert_eq!(code, 200, "{body}");
    assert!(body.contains("rig1dof-horizontal.toml"));
    let (code, page) = request(
        a,
        "GET",
        "/",
        &[("Host", &format!("localhost:{}", a.port()))],
        "",
    );
    assert_eq!(code, 200);
    assert!(page.contains("<section id=\"scope\">") && !page.contains("/*JS*/"));
    // A rebinding attack arrives with the attacker's name in Host.
    let (code, body) = request(a, "GET", "/api/configs", &[("Host", "evil.example:80")], "");
    assert_eq!(code, 403, "{body}");
    assert!(body.contains("loopback"));
    // Another site's page posting a command to the loopback.
    let origin = [("Origin", "http://evil.example")];
    let (code, body) = request(a, "POST", "/api/ctl/start?rig=nobody", &origin, "{}");
    assert_eq!(code, 403, "{body}");
    assert!(body.contains("evil.example"));
    // The panel's own page passes the check (and then finds no daemon).
    let own = format!("http://{a}");
    let (code, body) = request(
        a,
        "POST",
        "/api/ctl/start?rig=nobody",
        &[("Origin", &own)],
        "{}",
    );
    assert_eq!(code, 503, "{body}");
    // Stop is allowed from anywhere: it reaches the command.
    let (code, body) = request(
        a,
        "POST",
        "/api/ctl/stop?rig=nobody",
        &[("Host", "evil.example"), ("Origin", "http://evil.example")],
        "",
    );
    assert_eq!(code, 503, "{body}");
    assert!(body.contains("nobody"), "{body}");
}

#[test]
fn a_token_is_required_on_every_request_but_stop() {
    let dir = TempDir::new("token");
    let file = token_file(&dir, TOKEN, 0o600);
    let s = start(
        LOOPBACK,
        Trust::new(LOOPBACK, false, Some(&file)).unwrap(),
        &dir,
    );
    let a = s.addr();
    for headers in [
        vec![],
        vec![("X-Flexarm-Token", "a-token-of-32-characters-0123457")],
    ] {
        let (code, body) = request(a, "GET", "/api/configs", &headers, "");
        assert_eq!(code, 401, "{body}");
        let (code, _) = request(a, "POST", "/api/ctl/start?rig=nobody", &headers, "");
        assert_eq!(code, 401);
        let (code, _) = request(a, "GET", "/", &headers, "");
        assert_eq!(code, 401);
    }
    let (code, _) = request(a, "GET", "/api/configs", &[("x-flexarm-token", TOKEN)], "");
    assert_eq!(code, 200);
    // The page's first load carries it in the address.
    let (code, _) = request(a, "GET", &format!("/?token={TOKEN}"), &[], "");
    assert_eq!(code, 200);
    let (code, body) = request(a, "POST", "/api/ctl/stop?rig=nobody", &[], "");
    assert_eq!(code, 503, "stop passes without the token: {body}");
}

#[test]
fn a_remote_bind_needs_allow_remote_and_a_private_token_file() {
    let dir = TempDir::new("remote");
    let any = IpAddr::V4(Ipv4Addr::UNSPECIFIED);
    assert!(matches!(
        Trust::new(any, false, None),
        Err(TrustError::RemoteNotAllowed(_))
    ));
    let e = Trust::new(any, true, None).unwrap_err();
    assert!(matches!(e, TrustError::NoToken), "{e}");
    let open = token_file(&dir, TOKEN, 0o644);
    let e = Trust::new(any, true, Some(&open)).unwrap_err().to_string();
    assert!(e.contains("0644") && e.contains("chmod 600"), "{e}");
    let short = token_file(&dir, "short", 0o600);
    let e = Trust::new(any, true, Some(&short)).unwrap_err().to_string();
    assert!(e.contains("16 characters"), "{e}");
    let missing = dir.0.join("missing");
    assert!(Trust::new(any, true, Some(&missing)).is_err());
    // Allowed remote, with the token: any Host name is fine, the token is not optional.
    let file = token_file(&dir, TOKEN, 0o600);
    let s = start(any, Trust::new(any, true, Some(&file)).unwrap(), &dir);
    let a = SocketAddr::new(LOOPBACK, s.addr().port());
    let host = [("Host", "panel.lab:8017")];
    assert_eq!(request(a, "GET", "/api/configs", &host, "").0, 401);
    let with = [("Host", "panel.lab:8017"), ("X-Flexarm-Token", TOKEN)];
    assert_eq!(request(a, "GET", "/api/configs", &with, "").0, 200);
    assert_eq!(
        request(a, "POST", "/api/ctl/stop?rig=nobody", &host, "").0,
        503
    );
}

#[test]
fn the_binary_refuses_a_remote_bind_without_the_flags() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_panel"))
        .args(["--bind", "0.0.0.0", "--port", "0"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--allow-remote") && err.contains("0.0.0.0"),
        "{err}"
    );
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_panel"))
        .args(["--bind", "0.0.0.0", "--allow-remote", "--port", "0"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--token-file"));
}
