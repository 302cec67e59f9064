//! Every example in `design --help` and in each subcommand's `--help` runs. The examples are the
//! lines of an "Example:" / "Examples:" block that start with `design `; each runs under `sh` in
//! a scratch directory that holds what the examples name (`configs/`, a `ctl.bin`, a `run.csv`,
//! `ss.json`), with this build's `design` first on PATH, and must exit 0.

use std::path::{Path, PathBuf};
use std::process::Command;

#[path = "support/cli.rs"]
mod cli;

use cli::Scratch;

fn design() -> &'static str {
    env!("CARGO_BIN_EXE_design")
}

fn help(args: &[&str]) -> String {
    let out = Command::new(design())
        .args(args)
        .arg("--help")
        .output()
        .unwrap();
    assert!(out.status.success(), "design {args:?} --help failed");
    String::from_utf8(out.stdout).unwrap()
}

/// The subcommands `design --help` lists.
fn subcommands() -> Vec<String> {
    let text = help(&[]);
    let list = text
        .split("Commands:\n")
        .nth(1)
        .expect("design --help lists its commands");
    list.lines()
        .take_while(|l| l.starts_with("  "))
        .filter_map(|l| l.split_whitespace().next())
        .filter(|c| *c != "help")
        .map(String::from)
        .collect()
}

/// The example command lines of one help text (continuation lines joined).
fn examples(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut in_block = false;
    let mut pending = String::new();
    for line in text.lines() {
        let head = line.trim_start();
        if head.starts_with("Example") && head.ends_with(':') {
            in_block = true;
            continue;
        }
        if !in_block {
            continue;
        }
        if !pending.is_empty() {
            pending.push(' ');
            pending.push_str(head.trim_end_matches('\\').trim());
            if !line.ends_with('\\') {
                out.push(std::mem::take(&mut pending));
            }
            continue;
        }
        if head.is_empty() {
            in_block = false;
        } else if head.starts_with("design ") {
            if line.ends_with('\\') {
                pending = head.trim_end_matches('\\').trim().to_string();
            } else {
                out.push(head.to_string());
            }
        }
    }
    out
}

/// A scratch directory with the repository's configs and the files the examples read.
fn sandbox() -> Scratch {
    let root = cli::root();
    let scratch = Scratch::new("help");
    let dir = scratch.0.clone();
    // `design example` regenerates the repository's figures into docs/figures/.
    std::fs::create_dir_all(dir.join("docs/figures")).unwrap();
    std::os::unix::fs::symlink(
        root.join("configs").canonicalize().unwrap(),
        dir.join("configs"),
    )
    .unwrap();
    for prep in [
        "design synth configs/rig1dof-horizontal.toml --design configs/design-1dof.toml -o ctl.bin",
        "design simulate configs/rig1dof-horizontal.toml --controller ctl.bin --reference \"seq:hold;r2r:0.5,0.55@0.5;r2r:0,0.55@3\" --duration 6 -o run.csv",
        "cp run.csv sim.csv && cp run.csv exp.csv && cp run.csv other.csv",
        "design linearize configs/rig1dof-horizontal.toml --json > ss.json",
    ] {
        sh(&dir, prep);
    }
    std::fs::write(dir.join("my-design.toml"), own_design(&dir)).unwrap();
    scratch
}

/// A user's design file for `ss.json`: the shipped 1DOF design with a measurement noise
/// variance for each of the model's measurements (a model has no rig to take them from).
fn own_design(dir: &Path) -> String {
    let ss: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("ss.json")).unwrap()).unwrap();
    let r_v = cli::noise_by_unit(&ss);
    let shipped = std::fs::read_to_string(dir.join("configs/design-1dof.toml")).unwrap();
    shipped.replace("[noise]\n", &format!("[noise]\nr_v = {r_v:?}\n"))
}

/// A directory of its own for one command's examples (they overwrite `ctl.bin`, `run.csv`, …):
/// the sandbox's files copied, its configs linked.
fn fresh_copy(base: &Path, k: usize) -> PathBuf {
    let dir = base.join(format!("examples-{k}"));
    std::fs::create_dir_all(dir.join("docs/figures")).unwrap();
    std::os::unix::fs::symlink(base.join("configs"), dir.join("configs")).unwrap();
    for entry in std::fs::read_dir(base).unwrap() {
        let path = entry.unwrap().path();
        if path.is_file() {
            std::fs::copy(&path, dir.join(path.file_name().unwrap())).unwrap();
        }
    }
    dir
}

/// What an example promised: JSON on stdout when it asks for `--json` (and pipes nowhere), and
/// the file it names after `-o`.
fn check_output(dir: &Path, line: &str, stdout: &str) {
    let words: Vec<&str> = line.split_whitespace().collect();
    let piped = line.contains('|') || line.contains('>');
    if words.contains(&"--json") && !piped {
        serde_json::from_str::<serde_json::Value>(stdout)
            .unwrap_or_else(|e| panic!("`{line}`: stdout is not JSON: {e}"));
    }
    if let Some(k) = words.iter().position(|w| *w == "-o") {
        let out = words[k + 1];
        if !out.ends_with('/') {
            let len = std::fs::metadata(dir.join(out)).map_or(0, |m| m.len());
            assert!(len > 0, "`{line}` did not write {out}");
        }
    }
}

fn sh(dir: &Path, line: &str) -> String {
    let bin = Path::new(design()).parent().unwrap();
    let path = format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let out = Command::new("sh")
        .args(["-c", &format!("set -e; {line}")])
        .current_dir(dir)
        .env("PATH", path)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "`{line}` failed ({}):\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// A serving example (`design panel …`) runs when it answers on its port (`--port`, else the
/// panel's 8017) within a bounded time; it is stopped then.
fn serves(dir: &Path, line: &str) {
    let port: u16 = line
        .split_whitespace()
        .skip_while(|w| *w != "--port")
        .nth(1)
        .map_or(8017, |p| p.parse().unwrap());
    let bin = Path::new(design()).parent().unwrap();
    let path = format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let mut child = Command::new("sh")
        .args(["-c", &format!("exec {line}")])
        .current_dir(dir)
        .env("PATH", path)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(30);
    let answered = loop {
        if std::net::TcpStream::connect(("127.0.0.1", port)).is_ok() {
            break true;
        }
        if std::time::Instant::now() > deadline || child.try_wait().unwrap().is_some() {
            break false;
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    };
    let _ = child.kill();
    let _ = child.wait();
    assert!(answered, "`{line}` did not serve on port {port}");
}

#[test]
fn the_example_parser_joins_continuations_and_stops_at_a_blank_line() {
    let text = "Usage: x\n\nExamples:\n  design a b \\\n      --c d\n  design e   # why\n\nJSON keys: design f\n";
    assert_eq!(examples(text), ["design a b --c d", "design e   # why"]);
}

#[test]
fn every_help_example_runs() {
    let scratch = sandbox();
    let dir = &scratch.0;
    let mut ran = Vec::new();
    let mut texts = vec![help(&[])];
    for sub in subcommands() {
        texts.push(help(&[&sub]));
    }
    for (k, text) in texts.iter().enumerate() {
        let own = fresh_copy(dir, k);
        for line in examples(text) {
            if line.starts_with("design replay") {
                // Replay needs a run logged by rtd-log from rtd (not a simulated one): its
                // examples run in tests/replay.rs on such runs of every shipped rig.
                continue;
            }
            if line.starts_with("design panel") {
                serves(&own, &line);
            } else {
                let stdout = sh(&own, &line);
                check_output(&own, &line, &stdout);
            }
            ran.push(line);
        }
    }
    assert!(
        ran.len() >= 12,
        "only {} examples found: {ran:#?}",
        ran.len()
    );
}

/// `design example` without a rig finds the shipped one from any directory (here: beside the
/// binary of this cargo build), and says where it looked when it cannot.
#[test]
fn the_example_finds_its_rig_outside_the_repository() {
    let scratch = Scratch::new("example");
    let dir = scratch.0.clone();
    let out = Command::new(design())
        .args(["example", "servo", "--duration", "0.5", "-o", "servo.svg"])
        .current_dir(&scratch.0)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(dir.join("servo.svg").metadata().unwrap().len() > 1000);
    // A copy of the binary with no configs anywhere near it.
    let lone = dir.join("bin/design");
    std::fs::create_dir_all(lone.parent().unwrap()).unwrap();
    std::fs::copy(design(), &lone).unwrap();
    let out = Command::new(&lone)
        .args(["example", "servo", "-o", "servo.svg"])
        .current_dir(&scratch.0)
        .env_remove("FLEXARM_CONFIGS")
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("rig1dof-horizontal.toml is in none of configs, ")
            && err.contains("FLEXARM_CONFIGS"),
        "{err}"
    );
}

/// The completions and man pages come from the command line's own definitions: the bash script
/// parses and completes every command, and every command has a page naming it.
#[test]
fn completions_and_man_pages_cover_every_command() {
    let out = Command::new(design())
        .args(["completions", "bash"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let script = String::from_utf8(out.stdout).unwrap();
    let check = Command::new("bash")
        .args(["-n", "-c", &script])
        .status()
        .unwrap();
    assert!(check.success(), "bash -n refused the completion script");
    let scratch = Scratch::new("man");
    let dir = scratch.0.clone();
    let out = Command::new(design())
        .args(["man", "-o", dir.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(out.status.success());
    for sub in subcommands() {
        assert!(
            script.contains(&format!("design__subcmd__{sub}\"")),
            "bash: no {sub}"
        );
        let page = std::fs::read_to_string(scratch.0.join(format!("design-{sub}.1")))
            .unwrap_or_else(|e| panic!("design-{sub}.1: {e}"));
        assert!(
            page.contains(".SH NAME") && page.contains(&format!("design\\-{sub}")),
            "{sub}"
        );
    }
}
