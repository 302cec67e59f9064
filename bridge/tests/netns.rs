//! Two network namespaces made here, joined by a veth pair: a zenoh router (`rtd-bridge
//! router`) and the remote logger in one, `rtd --sim` and the bridge in the other. Samples
//! cross; a link taken down for 2 s loses what was sent meanwhile and the same bridge process
//! carries on afterwards. Skipped, saying why, where `ip netns` is not permitted.

use flexarm_tests::{rtd_sim, synthesise_coarse, unique_name, workspace_bin};
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// The namespaces and everything started in them; deleted on drop, whatever happened.
struct Net {
    a: String,
    b: String,
    veth_b: String,
    children: Vec<Child>,
    dir: PathBuf,
    rig: String,
}

fn ip(args: &[&str]) -> Result<(), String> {
    let out = Command::new("ip")
        .args(args)
        .output()
        .map_err(|e| format!("ip: {e}"))?;
    if out.status.success() {
        Ok(())
    } else {
        Err(format!(
            "ip {}: {}",
            args.join(" "),
            String::from_utf8_lossy(&out.stderr).trim()
        ))
    }
}

impl Net {
    /// `None` (and why) where namespaces cannot be made.
    fn new(subnet: u8) -> Result<Net, String> {
        let n = std::process::id() % 10_000;
        let net = Net {
            a: format!("fxa{n}"),
            b: format!("fxb{n}"),
            veth_b: format!("fvb{n}"),
            children: Vec::new(),
            dir: std::env::temp_dir().join(unique_name("flexarm-netns")),
            rig: unique_name("netns"),
        };
        let va = format!("fva{n}");
        ip(&["netns", "add", &net.a])?;
        ip(&["netns", "add", &net.b])?;
        let (a, b, vb) = (net.a.clone(), net.b.clone(), net.veth_b.clone());
        let addr_a = format!("10.{subnet}.0.1/24");
        let addr_b = format!("10.{subnet}.0.2/24");
        for args in [
            vec!["link", "add", &va, "type", "veth", "peer", "name", &vb],
            vec!["link", "set", &va, "netns", &a],
            vec!["link", "set", &vb, "netns", &b],
            vec!["-n", &a, "addr", "add", &addr_a, "dev", &va],
            vec!["-n", &b, "addr", "add", &addr_b, "dev", &vb],
            vec!["-n", &a, "link", "set", &va, "up"],
            vec!["-n", &b, "link", "set", &vb, "up"],
            vec!["-n", &a, "link", "set", "lo", "up"],
            vec!["-n", &b, "link", "set", "lo", "up"],
        ] {
            ip(&args)?;
        }
        std::fs::create_dir_all(&net.dir).map_err(|e| e.to_string())?;
        Ok(net)
    }

    fn spawn(&mut self, ns: &str, bin: &str, args: &[String]) -> usize {
        let mut c = Command::new(workspace_bin(bin));
        c.args(args);
        self.spawn_command(ns, &c)
    }

    /// `c` run inside namespace `ns`; its index in `children`.
    fn spawn_command(&mut self, ns: &str, c: &Command) -> usize {
        let child = Command::new("ip")
            .args(["netns", "exec", ns])
            .arg(c.get_program())
            .args(c.get_args())
            .stdout(Stdio::null())
            .spawn()
            .unwrap();
        self.children.push(child);
        self.children.len() - 1
    }
}

impl Drop for Net {
    fn drop(&mut self) {
        for c in &mut self.children {
            let _ = c.kill();
            let _ = c.wait();
        }
        // The veth pair goes with its namespaces.
        let _ = ip(&["netns", "del", &self.a]);
        let _ = ip(&["netns", "del", &self.b]);
        // SAFETY: every process of this run has exited.
        let _ = unsafe { rtd::telemetry::services::force_remove_rig(&self.rig) };
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

fn s(v: &[&str]) -> Vec<String> {
    v.iter().map(|x| x.to_string()).collect()
}

#[test]
fn across_two_namespaces_samples_arrive_and_a_dropped_link_is_survived() {
    let mut net = match Net::new(213) {
        Ok(n) => n,
        Err(why) => {
            eprintln!("skipping: network namespaces are not permitted here ({why})");
            return;
        }
    };
    let art = synthesise_coarse("rig1dof-horizontal.toml", "design-1dof.toml", 3);
    let ctl_bin = net.dir.join("ctl.bin");
    ctl::save(&ctl_bin, &art).unwrap();
    let router = "tcp/10.213.0.1:7447".to_string();
    let (a, b, rig) = (net.a.clone(), net.b.clone(), net.rig.clone());
    net.spawn(
        &a,
        "rtd-bridge",
        &s(&["router", "--listen", &router, "--duration", "90"]),
    );
    let csv = net.dir.join("remote.csv");
    let summary = net.dir.join("remote.json");
    let logger = net.spawn(
        &a,
        "rtd-bridge",
        &[
            s(&[
                "log",
                "--rig",
                &rig,
                "--connect",
                &router,
                "--after-final",
                "1",
            ]),
            s(&["--duration", "90", "-o"]),
            vec![csv.display().to_string(), "--summary-json".into()],
            vec![summary.display().to_string()],
        ]
        .concat(),
    );
    let bridge = net.spawn(
        &b,
        "rtd-bridge",
        &s(&[
            "serve",
            "--rig",
            &rig,
            "--connect",
            &router,
            "--duration",
            "90",
        ]),
    );
    std::thread::sleep(Duration::from_secs(2));
    let mut rtd = rtd_sim(&net.dir, &ctl_bin, "rig1dof-horizontal", &rig, 8.0);
    rtd.args([
        "--reference",
        "hold",
        "--wait-for-subscribers",
        "1",
        "--subscriber-timeout",
        "30",
    ]);
    let daemon = net.spawn_command(&b, &rtd);
    std::thread::sleep(Duration::from_secs(3));
    let vb = net.veth_b.clone();
    ip(&["-n", &b, "link", "set", &vb, "down"]).unwrap();
    std::thread::sleep(Duration::from_secs(2));
    ip(&["-n", &b, "link", "set", &vb, "up"]).unwrap();
    let deadline = Instant::now() + Duration::from_secs(60);
    while net.children[logger].try_wait().unwrap().is_none() {
        assert!(Instant::now() < deadline, "the remote logger did not end");
        std::thread::sleep(Duration::from_millis(50));
    }
    assert!(
        net.children[daemon]
            .try_wait()
            .unwrap()
            .is_some_and(|s| s.success()),
        "rtd did not end safe"
    );
    assert!(
        net.children[bridge].try_wait().unwrap().is_none(),
        "the bridge process must carry on through the outage, not exit"
    );
    let sum: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&summary).unwrap()).unwrap();
    eprintln!("remote logger across the namespaces: {sum}");
    let last = sum["last_seq"].as_u64().unwrap();
    // The final sample (seq ≈ 8000) arrived: the bridge recovered after the link came back.
    assert!(last >= 7900, "{sum}");
    let lost = sum["lost"].as_u64().unwrap();
    let samples = sum["samples"].as_u64().unwrap();
    assert_eq!(
        samples + lost,
        last + 1 - sum["first_seq"].as_u64().unwrap(),
        "{sum}"
    );
    // The bridge drops what it cannot send (congestion control Drop) rather than hold the
    // outage: at least a good part of the 2000 samples is gone; TCP's retransmission back-off
    // after the link is up (up to ~1.6 s) costs at most about as much again.
    assert!((500..=4500).contains(&lost), "lost {lost}: {sum}");
}
