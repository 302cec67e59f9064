//! The JSON API without a browser: parameter overrides go through the rig file's own override
//! syntax and change the physics the model section shows; bad input is refused naming what is
//! wrong; the plotted series keep each bucket's extremes.

#[path = "support/guards.rs"]
mod guards;
#[path = "support/http.rs"]
mod http;

use guards::{Server, TempDir};
use http::request;
use panel::server::serve;
use panel::trust::Trust;
use panel::work::Workspace;
use serde_json::Value;
use std::net::{IpAddr, Ipv4Addr, SocketAddr};
use std::path::Path;

fn post(a: SocketAddr, path: &str, body: &str) -> (u16, Value) {
    let (code, text) = request(a, "POST", path, &[], body);
    (code, serde_json::from_str(&text).unwrap_or(Value::Null))
}

fn first_hz(v: &Value) -> f64 {
    v["modes"]["arm_hz"][0]
        .as_f64()
        .unwrap_or_else(|| panic!("{v}"))
}

#[test]
fn an_override_changes_the_model_and_bad_ones_are_named() {
    let dir = TempDir::new("panel-api");
    let lo = IpAddr::V4(Ipv4Addr::LOCALHOST);
    let configs = Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs");
    let ws = Workspace::new(&configs, &dir.0, None).unwrap();
    let r = Server(Some(
        serve(
            SocketAddr::new(lo, 0),
            Trust::new(lo, false, None).unwrap(),
            ws,
        )
        .unwrap(),
    ));
    let a = r.addr();
    let (code, base) = post(a, "/api/rig", r#"{"rig": "rig1dof-horizontal.toml"}"#);
    assert_eq!(code, 200, "{base}");
    // A thicker link is stiffer (EI ∝ t³) more than it is heavier (∝ t): its mode rises.
    let thick = r#"{"rig": "rig1dof-horizontal.toml",
        "overrides": [{"at": "links.0.beam", "field": "thickness", "value": 0.004}]}"#;
    let (code, v) = post(a, "/api/rig", thick);
    assert_eq!(code, 200, "{v}");
    assert!(
        first_hz(&v) > 1.1 * first_hz(&base),
        "{} vs {}",
        first_hz(&v),
        first_hz(&base)
    );
    let rig: toml::Table = std::fs::read_to_string(dir.0.join("rig.toml"))
        .unwrap()
        .parse()
        .unwrap();
    let beam = &rig["links"][0]["beam"];
    assert_eq!(beam["name"].as_str(), Some("alu600x3"));
    assert_eq!(beam["thickness"].as_float(), Some(0.004));
    let comps = v["components"].as_array().unwrap();
    let b = comps.iter().find(|c| c["at"] == "links.0.beam").unwrap();
    assert_eq!(b["fields"]["thickness"], 0.004);
    assert_eq!(b["overridden"], serde_json::json!(["thickness"]));

    for (body, says) in [
        (r#"{"rig": "../etc/passwd"}"#, "config folder"),
        (
            r#"{"rig": "rig1dof-horizontal.toml", "overrides": [{"at": "links.7.beam", "field": "thickness", "value": 1}]}"#,
            "links.7.beam",
        ),
        (
            r#"{"rig": "rig1dof-horizontal.toml", "overrides": [{"at": "links.0.beam", "field": "thickness", "value": -1}]}"#,
            "thickness",
        ),
        (
            r#"{"rig": "rig1dof-horizontal.toml", "overrides": [{"at": "links.0.beam", "field": "colour", "value": 1}]}"#,
            "colour",
        ),
    ] {
        let (code, v) = post(a, "/api/rig", body);
        assert_eq!(code, 400, "{body}: {v}");
        assert!(v["error"].as_str().unwrap().contains(says), "{body}: {v}");
    }
    let (code, v) = post(a, "/api/simulate", "{}");
    assert_eq!(code, 400);
    assert!(v["error"].as_str().unwrap().contains("synthesise"), "{v}");
    let (code, v) = post(a, "/api/synth", "not json");
    assert_eq!(code, 400);
    assert!(v["error"].as_str().unwrap().contains("JSON"), "{v}");
}

#[test]
fn the_plotted_series_keep_each_buckets_extremes() {
    let n = 10_000;
    let t: Vec<f64> = (0..n).map(|k| k as f64 * 1e-3).collect();
    let mut u: Vec<f64> = t.iter().map(|t| (3.0 * t).sin()).collect();
    // One-sample spikes, as ringing or a glitch would make them.
    u[1234] = 5.0;
    u[7780] = -4.0;
    let text = format!(
        "t [s],ref_tip1 [rad],u_u1 [V],fault [1],payload_est [kg],payload_conf [1]\n{}",
        t.iter()
            .zip(&u)
            .map(|(t, u)| format!("{t},0.5,{u},0,0.1,0\n"))
            .collect::<String>()
    );
    let run = design::run::Run::parse(&text, "spikes").unwrap();
    let s = panel::api::series_of(&run);
    let col = s["columns"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["name"] == "u_u1")
        .unwrap();
    let v: Vec<f64> = col["v"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert!(v.len() <= 3000, "{} points", v.len());
    assert_eq!(v.len(), s["t"].as_array().unwrap().len());
    assert!(v.contains(&5.0) && v.contains(&-4.0));
    assert_eq!(s["last"]["u_u1"].as_f64(), u.last().copied());
    assert_eq!(s["rows"], n);
}
