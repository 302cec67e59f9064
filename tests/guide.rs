//! docs/guide.md cannot rot: its ```sh blocks run, in order, in one bash (errexit, pipefail)
//! in a temp copy of configs/ and docs/guide/ with the workspace's `design`, `rtd` and `rtd-log`
//! first on PATH, against the simulated stand-in rig; the commands of its ```sh-rig blocks (which
//! need a Comedi card) must name commands the tools have. Then the files the guide promises are
//! checked: the calibrated overrides (within 2 % of the stand-in's payload), the run of rtd.

use flexarm_tests::{root, workspace_bin};
use std::path::{Path, PathBuf};
use std::process::Command;

/// The fenced blocks of `lang` in `text`, in order.
fn blocks(text: &str, lang: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut current: Option<String> = None;
    for line in text.lines() {
        match (&mut current, line.trim_end()) {
            (None, l) if l == format!("```{lang}") => current = Some(String::new()),
            (Some(_), "```") => out.push(current.take().unwrap()),
            (Some(b), l) => {
                b.push_str(l);
                b.push('\n');
            }
            (None, _) => {}
        }
    }
    assert!(current.is_none(), "an unclosed ```{lang} block");
    out
}

struct Dir(PathBuf);

impl Drop for Dir {
    fn drop(&mut self) {
        std::fs::remove_dir_all(&self.0).ok();
    }
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        if e.file_type().unwrap().is_file() {
            std::fs::copy(e.path(), to.join(e.file_name())).unwrap();
        }
    }
}

#[test]
fn every_command_of_the_guide_runs_against_the_simulated_rig() {
    let text = std::fs::read_to_string(root().join("docs/guide.md")).unwrap();
    let sh = blocks(&text, "sh");
    assert!(sh.len() >= 10, "{} sh blocks", sh.len());
    let dir = Dir(std::env::temp_dir().join(format!("flexarm-guide-{}", std::process::id())));
    copy_dir(&root().join("configs"), &dir.0.join("configs"));
    copy_dir(&root().join("docs/guide"), &dir.0.join("docs/guide"));
    let bin = workspace_bin("design");
    let bin_dir = bin.parent().unwrap();
    let path = format!(
        "{}:{}",
        bin_dir.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let script = format!("set -euo pipefail\n{}", sh.join("\n"));
    let out = Command::new("bash")
        .arg("-c")
        .arg(&script)
        .current_dir(&dir.0)
        .env("PATH", &path)
        .output()
        .expect("bash");
    assert!(
        out.status.success(),
        "the guide failed ({}):\n--- stdout\n{}\n--- stderr\n{}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    // What the guide promises to leave.
    let rig = model::load_rig(&dir.0.join("configs/rig1dof-horizontal-cal.toml")).unwrap();
    assert!(
        (rig.payload - 0.12).abs() < 0.0024,
        "calibrated payload {}",
        rig.payload
    );
    let exp = std::fs::read_to_string(dir.0.join("out/exp.csv")).unwrap();
    assert!(
        exp.lines().count() > 3000,
        "rtd-log recorded {} lines",
        exp.lines().count()
    );
    for f in [
        "out/validation.svg",
        "out/compare.svg",
        "out/friction.svg",
        "out/integral.svg",
        "out/chirp-stats.json",
    ] {
        assert!(dir.0.join(f).exists(), "{f}");
    }

    // The real-rig blocks: every command names a (sub)command its tool has.
    for block in blocks(&text, "sh-rig") {
        for line in block.lines().filter(|l| !l.trim().is_empty()) {
            let words: Vec<&str> = line.split_whitespace().collect();
            let tool = workspace_bin(words[0]);
            let mut cmd = Command::new(tool);
            // rtd-log has no subcommands; rtd and design name theirs second.
            if let Some(sub) = words.get(1).filter(|w| !w.starts_with('-'))
                && words[0] != "rtd-log"
            {
                cmd.arg(sub);
            }
            let st = cmd.arg("--help").output().unwrap();
            assert!(
                st.status.success(),
                "{line}: {}",
                String::from_utf8_lossy(&st.stderr)
            );
        }
    }
}
