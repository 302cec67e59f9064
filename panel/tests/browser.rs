//! The panel in a real headless browser (Debian's chromium through chromedriver): load it,
//! change a weight and synthesise, simulate and see the plot drawn with the values of
//! `design simulate` for the same inputs, play the animation and check the drawn tip against the
//! run's tip angle. With FLEXARM_PANEL_SCREENSHOTS=DIR each section is also saved as DIR/<id>.png
//! (scripts/panel-screenshots.sh writes docs/panel/).

#[path = "support/guards.rs"]
mod guards;
#[path = "support/webdriver.rs"]
mod webdriver;

use flexarm_tests::{config, workspace_bin};
use guards::{Kill, Server, TempDir};
use panel::server::serve;
use panel::trust::Trust;
use panel::work::Workspace;
use serde_json::Value;
use std::net::{IpAddr, Ipv4Addr, SocketAddr};
use std::path::Path;
use std::process::Command;
use webdriver::Browser;

fn start_panel(dir: &Path, daemon: Option<String>) -> (Server, String) {
    let lo = IpAddr::V4(Ipv4Addr::LOCALHOST);
    let ws = Workspace::new(&config(""), &dir.join("work"), daemon).unwrap();
    let r = serve(
        SocketAddr::new(lo, 0),
        Trust::new(lo, false, None).unwrap(),
        ws,
    )
    .unwrap();
    let url = format!("http://{}/", r.addr);
    (Server(Some(r)), url)
}

fn screenshot(b: &Browser, id: &str) {
    if let Ok(dir) = std::env::var("FLEXARM_PANEL_SCREENSHOTS") {
        let png = b.screenshot(&format!("#{id}"));
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "a PNG of #{id}");
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(Path::new(&dir).join(format!("{id}.png")), png).unwrap();
    }
}

/// The polyline points of an SVG element, as numbers.
fn points(b: &Browser, css: &str) -> Vec<[f64; 2]> {
    let s = b.js(
        "const e = document.querySelector(arguments[0]); return e ? e.getAttribute('points') : '';",
        vec![Value::from(css)],
    );
    s.as_str()
        .unwrap_or("")
        .split_whitespace()
        .map(|p| {
            let (x, y) = p.split_once(',').expect("x,y");
            [x.parse().unwrap(), y.parse().unwrap()]
        })
        .collect()
}

fn design_cli(args: &[&str]) -> String {
    let out = Command::new(workspace_bin("design"))
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "design {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

#[test]
fn synthesise_simulate_plot_and_animate_in_the_browser() {
    let dir = TempDir::new("panel-browser");
    let (_server, url) = start_panel(&dir.0, None);
    let work = dir.0.join("work");
    let b = Browser::start();
    b.goto(&url);
    // The page loads the first rig (rig1dof-horizontal) and its design file by itself.
    b.wait_for("document.querySelector('#d-weights-q_p')", 60);
    b.wait_for("document.querySelector('#shapes-svg polyline.series')", 60);
    assert!(b.text("#model-info").contains("rig1dof-horizontal"));
    screenshot(&b, "model");

    // A weight changed on the page reaches the design file the CLI reads.
    b.type_into("#d-weights-q_p", "900");
    b.click("#synth");
    b.wait_for(
        "document.querySelector('#synth-result').dataset.worstRho",
        120,
    );
    let design_toml = std::fs::read_to_string(work.join("design.toml")).unwrap();
    let table: toml::Table = design_toml.parse().unwrap();
    let q_p = &table["weights"]["q_p"];
    let q_p = q_p.as_float().or(q_p.as_integer().map(|i| i as f64));
    assert_eq!(q_p, Some(900.0), "{design_toml}");
    // `design synth` on that file certifies the same worst ρ the page shows, and it differs
    // from the shipped weights' (so the edit took effect).
    let rig = config("rig1dof-horizontal.toml");
    let rig_s = rig.to_str().unwrap();
    let cli_ctl = dir.0.join("cli-ctl.bin");
    let synth = |design: &Path| -> f64 {
        let out = design_cli(&[
            "synth",
            rig_s,
            "--design",
            design.to_str().unwrap(),
            "-o",
            cli_ctl.to_str().unwrap(),
            "--json",
        ]);
        serde_json::from_str::<Value>(&out).unwrap()["worst_rho"]
            .as_f64()
            .unwrap()
    };
    let shown: f64 = b
        .js(
            "return document.querySelector('#synth-result').dataset.worstRho",
            vec![],
        )
        .as_str()
        .unwrap()
        .parse()
        .unwrap();
    assert_eq!(shown, synth(&work.join("design.toml")));
    assert_ne!(shown, synth(&config("design-1dof.toml")));
    synth(&work.join("design.toml"));
    screenshot(&b, "design");

    // Simulate from the page; `design simulate` with the same inputs writes the same run.
    let reference = "r2r:0.5,0.55@0.2";
    b.type_into("#ref-spec", reference);
    b.type_into("#duration", "1");
    b.click("#simulate");
    b.wait_for("document.querySelector('#sim-last').dataset.rows", 120);
    let cli_run = dir.0.join("cli-run.csv");
    design_cli(&[
        "simulate",
        rig_s,
        "--controller",
        cli_ctl.to_str().unwrap(),
        "--reference",
        reference,
        "--duration",
        "1",
        "--seed",
        "1",
        "-o",
        cli_run.to_str().unwrap(),
    ]);
    let cli_text = std::fs::read_to_string(&cli_run).unwrap();
    assert_eq!(
        std::fs::read_to_string(work.join("sim.csv")).unwrap(),
        cli_text,
        "the panel's run is the CLI's, byte for byte"
    );
    let run = design::run::Run::read(&cli_run).unwrap();
    assert!(b.text("#sim-last").contains(&format!("{} rows", run.len())));
    for col in ["yc_tip1", "true_tip1", "u_u1", "pot1", "ref_tip1"] {
        let shown: f64 = b.text(&format!("#last-{col}")).parse().unwrap();
        assert_eq!(shown, *run.column(col).unwrap().last().unwrap(), "{col}");
    }
    // The time plot is drawn: the tip's line spans the run and reaches the target.
    let tip = points(&b, "#plot-time polyline[data-label='sim true_tip1']");
    assert!(tip.len() > 500, "{} points", tip.len());
    let (x0, x1) = (tip[0][0], tip[tip.len() - 1][0]);
    assert!(x1 - x0 > 400.0, "the line spans the plot: {x0}..{x1}");
    // An experiment run uploaded (here `design simulate`'s own file) is overlaid on the
    // simulation: the same data, the same line.
    b.send_keys("#upload-exp", cli_run.to_str().unwrap());
    b.wait_for(
        "document.querySelector(\"#plot-time polyline[data-label='exp true_tip1']\")",
        60,
    );
    assert_eq!(
        points(&b, "#plot-time polyline[data-label='exp true_tip1']"),
        tip
    );
    b.click("#draw-analysis");
    b.wait_for("document.querySelector('#plot-pz g.series path')", 60);
    assert!(points(&b, "#plot-bode polyline.series").len() > 100);
    screenshot(&b, "reference");
    screenshot(&b, "plots");

    b.click("#evaluate");
    b.wait_for("document.querySelector('#eval-verdict')", 60);
    screenshot(&b, "commands");

    // The animation at true scale: frames advance when playing, and the drawn tip at a frame is
    // the run's tip angle at that time (θ_b + atan(w/L) against θ_b + w/L: within |w/L|³/3).
    b.type_into("#anim-exaggerate", "1");
    b.click("#anim-load");
    b.wait_for(
        "document.querySelector('#anim-a').dataset.frame !== undefined",
        60,
    );
    b.click("#anim-play");
    b.wait_for(
        "parseInt(document.querySelector('#anim-a').dataset.frame) >= 5",
        30,
    );
    b.click("#anim-pause");
    let check_frame = |b: &Browser| {
        let t: f64 = b
            .js("return document.querySelector('#anim-a').dataset.t", vec![])
            .as_str()
            .unwrap()
            .parse()
            .unwrap();
        let line = points(b, "#anim-a-link0");
        let [x, y] = *line.last().unwrap();
        let drawn = y.atan2(x);
        let row = run
            .time()
            .iter()
            .position(|&s| s == t)
            .expect("a row at the frame's time");
        let tip = run.column("yc_tip1").unwrap()[row];
        let theta_b = run.column("xhat_theta_b1").unwrap()[row];
        let bound = (drawn - theta_b).tan().abs().powi(3) / 3.0 + 1e-12;
        assert!(
            (drawn - tip).abs() <= bound,
            "t = {t}: drawn {drawn}, run {tip}"
        );
        (drawn - theta_b).abs()
    };
    check_frame(&b);
    // Scrub to the middle of the move, where the link bends most.
    b.js(
        "const s = document.querySelector('#anim-scrub'); s.value = 8; s.dispatchEvent(new Event('input'));",
        vec![],
    );
    assert_eq!(
        b.js(
            "return document.querySelector('#anim-a').dataset.frame",
            vec![]
        ),
        Value::from("8")
    );
    assert!(check_frame(&b) > 1e-4, "the drawn link bends");
    // Two runs side by side: the simulation and the uploaded experiment.
    b.js(
        "document.querySelector('#anim-run-b').value = 'exp'; document.querySelector('#anim-exaggerate').value = 10;",
        vec![],
    );
    b.click("#anim-load");
    b.wait_for("document.querySelector('#anim-b-link0')", 30);
    assert_eq!(points(&b, "#anim-a-link0"), points(&b, "#anim-b-link0"));
    b.js(
        "const s = document.querySelector('#anim-scrub'); s.value = 9; s.dispatchEvent(new Event('input'));",
        vec![],
    );
    screenshot(&b, "animation");
}

/// The daemon's telemetry services, removed even when the test fails.
struct Services(String);
impl Drop for Services {
    fn drop(&mut self) {
        // SAFETY: the daemon of this name has been killed by now (the Kill guard drops first);
        // nobody else uses its unique name.
        let _ = unsafe { rtd::telemetry::services::force_remove_rig(&self.0) };
    }
}

#[test]
fn the_scope_follows_rtd_sim_and_the_stop_button_ends_it_safe() {
    let dir = TempDir::new("panel-scope");
    let name = flexarm_tests::unique_name("panel-scope");
    let _services = Services(name.clone());
    let ctl_bin = dir.0.join("ctl.bin");
    let art = flexarm_tests::synthesise_coarse("rig1dof-horizontal.toml", "design-1dof.toml", 3);
    ctl::save(&ctl_bin, &art).unwrap();
    let stats = dir.0.join("stats.json");
    let mut rtd = Command::new(workspace_bin("rtd"));
    rtd.arg("--controller")
        .arg(&ctl_bin)
        .arg("--sim")
        .arg(config("rig1dof-horizontal.toml"))
        .args([
            "--telemetry-name",
            &name,
            "--allow-non-rt",
            "--wait-for-start",
        ])
        .args(["--duration", "120", "--reference", "sine:0.3,0.5"])
        // A shared machine is not a PREEMPT_RT lab PC: the test is about the panel.
        .args(["--overrun-consecutive", "0", "--overrun-per-second", "0"])
        .arg("--state-dir")
        .arg(dir.0.join("state"))
        .arg("--lock-dir")
        .arg(dir.0.join("lock"))
        .arg("--stats-json")
        .arg(&stats)
        .stdout(std::process::Stdio::null())
        .stderr(std::fs::File::create(dir.0.join("rtd.err")).unwrap())
        .env("RUST_LOG", "warn");
    if unsafe { libc::geteuid() } == 0 {
        rtd.arg("--allow-root");
    }
    let mut daemon = Kill(rtd.spawn().unwrap());
    let (_server, url) = start_panel(&dir.0, Some(name.clone()));
    let b = Browser::start();
    b.goto(&url);
    b.wait_for(
        &format!("document.querySelector('#daemon-name').value === '{name}'"),
        60,
    );
    b.click("#scope-connect");
    b.wait_for(
        "document.querySelector('#scope-state').textContent === 'armed'",
        60,
    );
    // Run through the daemon, then watch the samples advance.
    b.click("#ctl-start");
    b.wait_for(
        "document.querySelector('#ctl-answer').textContent.startsWith('start: accepted')",
        30,
    );
    let seen = |b: &Browser| -> u64 { b.text("#scope-seen").parse().unwrap() };
    b.wait_for(
        "document.querySelector('#scope-state').textContent === 'running'",
        30,
    );
    let first = seen(&b);
    b.wait_for(
        &format!("parseInt(document.querySelector('#scope-seen').textContent) > {first} + 500"),
        30,
    );
    b.wait_for("document.querySelector('#scope-tip polygon.series')", 30);
    b.wait_for(
        "document.querySelector('#scope-latency polyline.series')",
        30,
    );
    let lost: u64 = b.text("#scope-lost").parse().unwrap();
    assert!(lost <= seen(&b), "lost {lost}");
    screenshot(&b, "scope");

    b.click("#ctl-stop");
    b.wait_for(
        "document.querySelector('#ctl-answer').textContent.startsWith('stop: accepted')",
        30,
    );
    let end = std::time::Instant::now() + std::time::Duration::from_secs(30);
    let code = loop {
        if let Some(s) = daemon.0.try_wait().unwrap() {
            break s.code();
        }
        assert!(
            std::time::Instant::now() < end,
            "rtd did not end after stop"
        );
        std::thread::sleep(std::time::Duration::from_millis(50));
    };
    let err = std::fs::read_to_string(dir.0.join("rtd.err")).unwrap_or_default();
    assert_eq!(code, Some(0), "{err}");
    let s: Value = serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    assert_eq!(s["final_state"], "safe", "{s}");
    b.wait_for(
        "document.querySelector('#scope-state').textContent === 'safe'",
        30,
    );
    b.wait_for("[...document.querySelectorAll('#scope-events li')].some(li => li.textContent.includes('stop'))", 30);
    screenshot(&b, "scope");
}

#[test]
fn chromedriver_on_a_taken_port_gives_way_to_another() {
    let held = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let port = held.local_addr().unwrap().port();
    assert!(Browser::spawn_driver(port).is_none());
    drop(held);
    assert!(Browser::spawn_driver(port).is_some());
}
