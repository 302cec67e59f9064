//! The animation's geometry against the run it is drawn from: the drawn tip sits at the run's tip
//! angle (θ_b + w(L)/L, to within the |w/L|³/3 of atan against its argument), frames advance at
//! speed/fps of run time, the bending scales with the exaggeration, and the GIF has one image per
//! frame.

#[path = "support/shipped.rs"]
mod shipped;

use ctl::{Reference, ReferenceContext};
use design::animate::{AnimateOptions, Animation, Source, animate, draw_gif};
use design::run::Run;
use design::simulate::{SimSpec, simulate_to_run};
use design::synth::{Design, synth_rig};
use shipped::{art_1dof, cfg};

fn run_of(rig: &str, art: &ctl::Artifact, reference: &str, duration: f64) -> Run {
    let rig = model::load_rig(&cfg(rig)).unwrap();
    let r = Reference::parse(reference, &ReferenceContext::from_artifact(art)).unwrap();
    simulate_to_run(&rig, art, r, &SimSpec::new(duration, 1))
        .unwrap()
        .0
}

fn frames(rig: &str, run: &Run, opts: &AnimateOptions) -> Animation {
    animate(&model::load_rig(&cfg(rig)).unwrap(), run, opts).unwrap()
}

/// Link 1's drawn tip angle against the run's tip angle, at every frame; the same frames drawn
/// straight (K = 0) give θ_b1, so the bound is the drawn bending's own.
fn assert_tip_drawn_at_run_angle(rig: &str, run: &Run, opts: &AnimateOptions) {
    let anim = frames(rig, run, opts);
    let straight = frames(
        rig,
        run,
        &AnimateOptions {
            exaggerate: 0.0,
            ..*opts
        },
    );
    let angle = |f: &design::animate::Frame| {
        let tip = f.links[0].last().unwrap();
        tip[1].atan2(tip[0])
    };
    let mut bent = 0.0_f64;
    for (f, f0) in anim.frames.iter().zip(&straight.frames) {
        let (drawn, theta_b) = (angle(f), angle(f0));
        // θ + atan(w/L) against θ + w/L: |atan(x) − x| ≤ |x|³/3.
        let bound = (drawn - theta_b).tan().abs().powi(3) / 3.0 + 1e-12;
        assert!(
            (drawn - f.tip[0]).abs() <= bound,
            "t = {}: drawn {drawn}, run {} (bound {bound})",
            f.t,
            f.tip[0]
        );
        bent = bent.max((drawn - theta_b).abs());
    }
    // The link did bend: the test compared a bent shape, not a straight line.
    assert!(bent > 1e-4, "largest drawn bending {bent} rad");
}

#[test]
fn one_dof_drawn_tip_is_the_runs_tip_angle_for_estimate_and_truth() {
    let run = run_of(
        "rig1dof-horizontal.toml",
        art_1dof(),
        "r2r:0.5,0.55@0.2",
        1.0,
    );
    for source in [Source::Estimate, Source::Truth] {
        let opts = AnimateOptions {
            source,
            ..AnimateOptions::default()
        };
        let anim = frames("rig1dof-horizontal.toml", &run, &opts);
        assert_eq!(anim.frames.len(), 25, "1 s at 25 frames per second");
        let column = if source == Source::Truth {
            "true_tip1"
        } else {
            "yc_tip1"
        };
        for f in &anim.frames {
            assert_eq!(f.tip[0], run.column(column).unwrap()[f.row]);
        }
        assert_tip_drawn_at_run_angle("rig1dof-horizontal.toml", &run, &opts);
        // Each link is as long as the rig's (the deflection is small against it).
        let tip = anim.frames.last().unwrap().links[0]
            .last()
            .copied()
            .unwrap();
        assert!((tip[0].hypot(tip[1]) - anim.reach_m).abs() < 1e-3 * anim.reach_m);
    }
}

#[test]
fn frames_advance_by_speed_over_fps_of_run_time() {
    let run = run_of("rig1dof-horizontal.toml", art_1dof(), "step:0.2@0.1", 0.6);
    let opts = AnimateOptions {
        fps: 10.0,
        speed: 0.5,
        ..AnimateOptions::default()
    };
    let anim = frames("rig1dof-horizontal.toml", &run, &opts);
    assert_eq!(anim.frames.len(), 12);
    for (k, f) in anim.frames.iter().enumerate() {
        assert!(
            (f.t - 0.05 * k as f64).abs() < 1.5e-3,
            "frame {k} at {}",
            f.t
        );
        assert_eq!(f.t, run.time()[f.row]);
    }
}

#[test]
fn exaggeration_scales_the_deflection_from_the_straight_link() {
    let run = run_of(
        "rig1dof-horizontal.toml",
        art_1dof(),
        "r2r:0.5,0.55@0.1",
        0.4,
    );
    let at = |k: f64| {
        let opts = AnimateOptions {
            exaggerate: k,
            ..AnimateOptions::default()
        };
        frames("rig1dof-horizontal.toml", &run, &opts).frames[5].clone()
    };
    let (f0, f1, f10) = (at(0.0), at(1.0), at(10.0));
    let dev = |f: &design::animate::Frame, i: usize| {
        let (a, b) = (f.links[0][i], f0.links[0][i]);
        (a[0] - b[0]).hypot(a[1] - b[1])
    };
    let tip = f0.links[0].len() - 1;
    assert!(dev(&f1, tip) > 1e-5);
    assert!((dev(&f10, tip) / dev(&f1, tip) - 10.0).abs() < 1e-6);
}

#[test]
fn two_dof_links_join_and_link_one_tip_is_the_runs_angle() {
    let d = Design::load(&cfg("design-2dof.toml")).unwrap();
    let art = synth_rig(&cfg("rig2dof-horizontal.toml"), &d)
        .unwrap()
        .artifact;
    let run = run_of(
        "rig2dof-horizontal.toml",
        &art,
        "r2r:0.4,0.6@0.1|r2r:-0.3,0.6@0.1",
        0.8,
    );
    let opts = AnimateOptions::default();
    assert_tip_drawn_at_run_angle("rig2dof-horizontal.toml", &run, &opts);
    let anim = frames("rig2dof-horizontal.toml", &run, &opts);
    for f in &anim.frames {
        assert_eq!(f.links.len(), 2);
        assert_eq!(
            f.links[0].last(),
            f.links[1].first(),
            "link 2 starts at link 1's tip"
        );
        assert_eq!(f.links[1].last().copied().unwrap(), f.payload);
    }
}

#[test]
fn a_run_of_another_rig_is_refused_naming_the_column() {
    let run = run_of("rig1dof-horizontal.toml", art_1dof(), "step:0.2", 0.05);
    let rig = model::load_rig(&cfg("rig2dof-horizontal.toml")).unwrap();
    let e = animate(&rig, &run, &AnimateOptions::default()).unwrap_err();
    assert!(e.to_string().contains("xhat_theta_b2"), "{e}");
    let bad = AnimateOptions {
        fps: 0.0,
        ..AnimateOptions::default()
    };
    let rig1 = model::load_rig(&cfg("rig1dof-horizontal.toml")).unwrap();
    assert!(
        animate(&rig1, &run, &bad)
            .unwrap_err()
            .to_string()
            .contains("--fps")
    );
}

#[test]
fn the_gif_has_one_image_per_frame() {
    let run = run_of("rig1dof-horizontal.toml", art_1dof(), "step:0.3", 0.3);
    let opts = AnimateOptions {
        fps: 20.0,
        ..AnimateOptions::default()
    };
    let anim = frames("rig1dof-horizontal.toml", &run, &opts);
    let dir = std::env::temp_dir().join(format!("flexarm-animate-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("arm.gif");
    draw_gif(&anim, &path, (120, 120)).unwrap();
    let file = std::fs::File::open(&path).unwrap();
    let mut opts = gif::DecodeOptions::new();
    opts.set_color_output(gif::ColorOutput::RGBA);
    let mut dec = opts.read_info(file).unwrap();
    let mut images = 0;
    while dec.read_next_frame().unwrap().is_some() {
        images += 1;
    }
    std::fs::remove_dir_all(&dir).unwrap();
    assert_eq!(images, anim.frames.len());
}

#[test]
fn truth_of_a_plant_with_more_modes_is_drawn_with_all_of_them() {
    let mut rig = model::load_rig(&cfg("rig1dof-horizontal.toml")).unwrap();
    let plant = rig.with_modes(rig.fidelity.modes_per_link + 1);
    let r = Reference::parse(
        "r2r:0.5,0.55@0.1",
        &ReferenceContext::from_artifact(art_1dof()),
    )
    .unwrap();
    let run = simulate_to_run(&plant, art_1dof(), r, &SimSpec::new(0.5, 1))
        .unwrap()
        .0;
    let opts = AnimateOptions {
        source: Source::Truth,
        ..AnimateOptions::default()
    };
    // Drawn on the rig file (fewer modes), the truth's extra coordinate is still used: the tip
    // lands on true_tip1 exactly as with the plant's own rig.
    let with_file = animate(&rig, &run, &opts).unwrap();
    rig = plant;
    let with_plant = animate(&rig, &run, &opts).unwrap();
    assert_eq!(with_file.frames, with_plant.frames);
    assert_tip_drawn_at_run_angle("rig1dof-horizontal.toml", &run, &opts);
}

#[test]
fn the_command_writes_a_gif_and_refuses_another_format() {
    let dir = std::env::temp_dir().join(format!("flexarm-animate-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let ctl_bin = dir.join("ctl.bin");
    ctl::save(&ctl_bin, art_1dof()).unwrap();
    let design = env!("CARGO_BIN_EXE_design");
    let rig = cfg("rig1dof-horizontal.toml");
    let run = dir.join("run.csv");
    let sim = std::process::Command::new(design)
        .arg("simulate")
        .arg(&rig)
        .arg("--controller")
        .arg(&ctl_bin)
        .args(["--reference", "step:0.2", "--duration", "0.4", "-o"])
        .arg(&run)
        .output()
        .unwrap();
    assert!(sim.status.success());
    let animate = |out: &str| {
        std::process::Command::new(design)
            .arg("animate")
            .arg(&run)
            .arg("--rig")
            .arg(&rig)
            .args(["--size", "100", "-o"])
            .arg(dir.join(out))
            .output()
            .unwrap()
    };
    let ok = animate("arm.gif");
    let text = String::from_utf8_lossy(&ok.stdout).into_owned();
    let bad = animate("arm.svg");
    let _ = std::fs::remove_dir_all(&dir);
    assert!(
        ok.status.success(),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );
    assert!(text.contains("10 frames"), "{text}");
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains(".gif"));
}
