//! CI's replay of the fuzz corpus on stable: every file of `fuzz/corpus/<target>/` (the
//! minimised seed corpus) and `fuzz/regressions/<target>/` (inputs that once broke a check)
//! goes through the very function the fuzz target calls.

use std::path::{Path, PathBuf};

fn files(dir: &Path) -> Vec<PathBuf> {
    let Ok(rd) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut v: Vec<PathBuf> = rd
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_file())
        .collect();
    v.sort();
    v
}

/// Replays the corpus and the regressions of `target`; returns how many corpus files ran.
fn replay(target: &str) -> usize {
    let check = fuzz_checks::TARGETS
        .iter()
        .find(|(name, _)| *name == target)
        .map(|(_, f)| *f)
        .expect("a known target");
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let corpus = files(&root.join("corpus").join(target));
    let regressions = files(&root.join("regressions").join(target));
    for path in corpus.iter().chain(&regressions) {
        let data = std::fs::read(path).expect("readable corpus file");
        if std::panic::catch_unwind(|| check(&data)).is_err() {
            panic!("{target}: {} fails its check", path.display());
        }
    }
    corpus.len()
}

#[test]
fn ctl_bin_corpus_replays() {
    assert!(replay("ctl_bin") > 0, "empty corpus");
}

#[test]
fn rig_config_corpus_replays() {
    assert!(replay("rig_config") > 0, "empty corpus");
}

#[test]
fn design_config_corpus_replays() {
    assert!(replay("design_config") > 0, "empty corpus");
}

#[test]
fn reference_spec_corpus_replays() {
    assert!(replay("reference_spec") > 0, "empty corpus");
}

#[test]
fn command_corpus_replays() {
    assert!(replay("command") > 0, "empty corpus");
}

#[test]
fn every_target_has_a_corpus_folder() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../corpus");
    for (name, _) in fuzz_checks::TARGETS {
        assert!(root.join(name).is_dir(), "no fuzz/corpus/{name}");
    }
}
