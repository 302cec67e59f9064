//! Figures: the files parse as SVG / PNG and carry the expected series.

#[path = "eval_support.rs"]
mod support;

use design::plot::{self, PoleSet, bode_data, draw_bode, draw_pole_map, log_grid, margins, style};
use nalgebra::{Complex, DMatrix};
use std::process::Command;
use support::{Synth, scratch};

fn design(args: &[&std::ffi::OsStr]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_design"))
        .args(args)
        .output()
        .unwrap()
}

/// The text of every `<text>` element of an SVG.
fn svg_texts(svg: &str) -> Vec<String> {
    svg.split("<text")
        .skip(1)
        .filter_map(|s| {
            let body = &s[s.find('>')? + 1..];
            Some(body[..body.find("</text>")?].trim().to_string())
        })
        .collect()
}

fn check_svg(svg: &str) {
    assert!(
        svg.trim_start().starts_with("<svg"),
        "{}",
        &svg[..svg.len().min(100)]
    );
    assert!(svg.trim_end().ends_with("</svg>"));
    assert_eq!(svg.matches("<text").count(), svg.matches("</text>").count());
}

/// Decode a PNG: (width, height, RGB pixels).
fn png_pixels(path: &std::path::Path) -> (u32, u32, Vec<[u8; 3]>) {
    let dec = png::Decoder::new(std::fs::File::open(path).unwrap());
    let mut reader = dec.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb, "plotters writes RGB");
    let px = buf[..info.buffer_size()]
        .chunks(3)
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    (info.width, info.height, px)
}

fn count_colour(px: &[[u8; 3]], c: plotters::style::RGBColor) -> usize {
    px.iter().filter(|p| **p == [c.0, c.1, c.2]).count()
}

fn two_runs(dir: &std::path::Path) -> (std::path::PathBuf, std::path::PathBuf) {
    let (a, b) = (dir.join("sim.csv"), dir.join("exp.csv"));
    std::fs::write(&a, Synth::default().csv()).unwrap();
    std::fs::write(
        &b,
        Synth {
            zeta: 0.3,
            strain_amp: 2e-4,
            ..Synth::default()
        }
        .csv(),
    )
    .unwrap();
    (a, b)
}

#[test]
fn plot_overlays_runs_in_svg_with_one_legend_entry_per_series() {
    let dir = scratch("plot_files_svg");
    let (a, b) = two_runs(&dir);
    let fig = dir.join("fig.svg");
    let out = design(&[
        "plot".as_ref(),
        a.as_os_str(),
        b.as_os_str(),
        "-o".as_ref(),
        fig.as_os_str(),
    ]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // Per run: tip, hub, reference (angles), strain, input: 3 panels, 10 series.
    assert!(String::from_utf8_lossy(&out.stdout).contains("3 panels, 10 series"));
    let svg = std::fs::read_to_string(&fig).unwrap();
    check_svg(&svg);
    let texts = svg_texts(&svg);
    for run in ["sim", "exp"] {
        for col in ["yc_tip1", "pot1", "ref_theta1", "sg1", "u_motor1"] {
            let label = format!("{run}: {col}");
            assert_eq!(
                texts.iter().filter(|t| **t == label).count(),
                1,
                "{label} in {texts:?}"
            );
        }
    }
    let legend = texts
        .iter()
        .filter(|t| t.starts_with("sim: ") || t.starts_with("exp: "))
        .count();
    assert_eq!(legend, 10);
    // Axes are labelled with units.
    for t in ["t [s]", "angles [rad]", "strain [1]", "inputs [V]"] {
        assert!(texts.iter().any(|x| x == t), "axis label {t} missing");
    }
    // One colour per run.
    for (i, _) in ["sim", "exp"].iter().enumerate() {
        let c = style::colour(i);
        assert!(
            svg.contains(&format!("#{:02X}{:02X}{:02X}", c.0, c.1, c.2)),
            "colour of run {i}"
        );
    }

    // A selection: tip angles and one input column, legend names given.
    let fig2 = dir.join("sel.svg");
    let out = design(&[
        "plot".as_ref(),
        a.as_os_str(),
        b.as_os_str(),
        "-o".as_ref(),
        fig2.as_os_str(),
        "--signals".as_ref(),
        "tip,u_motor1".as_ref(),
        "--labels".as_ref(),
        "A,B".as_ref(),
        "--json".as_ref(),
    ]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(
        (v["panels"].as_u64(), v["series"].as_u64()),
        (Some(2), Some(4))
    );
    let texts = svg_texts(&std::fs::read_to_string(&fig2).unwrap());
    assert!(texts.iter().any(|t| t == "B: u_motor1"));

    // Errors: unknown column, unknown format, count of labels.
    let out = design(&[
        "plot".as_ref(),
        a.as_os_str(),
        "-o".as_ref(),
        fig.as_os_str(),
        "--signals".as_ref(),
        "nope".as_ref(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no column matches `nope`"));
    let out = design(&[
        "plot".as_ref(),
        a.as_os_str(),
        "-o".as_ref(),
        "fig.pdf".as_ref(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("fig.pdf: unknown figure format"));
}

#[test]
fn plot_writes_png_with_one_colour_per_run() {
    let dir = scratch("plot_files_png");
    let (a, b) = two_runs(&dir);
    let fig = dir.join("fig.png");
    let out = design(&[
        "plot".as_ref(),
        a.as_os_str(),
        b.as_os_str(),
        "-o".as_ref(),
        fig.as_os_str(),
    ]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (w, h, px) = png_pixels(&fig);
    assert_eq!((w, h), (style::WIDTH, 3 * style::PANEL_HEIGHT));
    // The two runs' colours are drawn, the third palette colour is not.
    assert!(count_colour(&px, style::colour(0)) > 500);
    assert!(count_colour(&px, style::colour(1)) > 500);
    assert_eq!(count_colour(&px, style::colour(2)), 0);
    // Text was rendered: dark anti-aliased pixels that are no palette colour.
    let dark = px.iter().filter(|p| p.iter().all(|c| *c < 100)).count();
    assert!(dark > 2000, "{dark} dark pixels");
}

#[test]
fn bode_and_pole_map_figures() {
    let dir = scratch("plot_files_freq");
    let ts = 1e-2;
    // L(z) = K T / (z − 1)
    let l = plot::DiscreteLoop::new(
        DMatrix::from_element(1, 1, 1.0),
        DMatrix::from_element(1, 1, ts),
        DMatrix::from_element(1, 1, 20.0),
        0.0,
        ts,
    )
    .unwrap();
    let b = bode_data(&l, &log_grid(ts, 800));
    let m = margins(&l, &b);
    for ext in ["svg", "png"] {
        let path = dir.join(format!("bode.{ext}"));
        let s = draw_bode("integrator", &b, &m, &path).unwrap();
        assert_eq!((s.series, s.panels), (2, 2));
        if ext == "svg" {
            let svg = std::fs::read_to_string(&path).unwrap();
            check_svg(&svg);
            let texts = svg_texts(&svg);
            // PM = 90° − ω_c T/2 = 84.3°, GM = 20 log10(2/(KT)) = 20 dB.
            assert!(
                texts.iter().any(|t| t.starts_with("PM = 84.3°")),
                "{texts:?}"
            );
            assert!(
                texts.iter().any(|t| t.contains("GM = 20.0 dB")),
                "{texts:?}"
            );
            assert!(texts.iter().any(|t| t == "ω [rad/s]"));
        } else {
            let (w, h, px) = png_pixels(&path);
            assert_eq!((w, h), (style::WIDTH, 2 * style::PANEL_HEIGHT));
            assert!(count_colour(&px, style::colour(0)) > 200);
        }
    }
    let sets = vec![
        PoleSet {
            label: "open loop".into(),
            poles: vec![
                Complex::new(1.0, 0.0),
                Complex::new(0.9, 0.2),
                Complex::new(0.9, -0.2),
            ],
            closed: false,
        },
        PoleSet {
            label: "closed loop".into(),
            poles: vec![
                Complex::new(0.8, 0.0),
                Complex::new(0.5, 0.3),
                Complex::new(0.5, -0.3),
            ],
            closed: true,
        },
    ];
    for ext in ["svg", "png"] {
        let path = dir.join(format!("poles.{ext}"));
        let s = draw_pole_map("poles", &sets, &path).unwrap();
        assert_eq!(s.series, 2);
        if ext == "svg" {
            let svg = std::fs::read_to_string(&path).unwrap();
            check_svg(&svg);
            let texts = svg_texts(&svg);
            for t in ["open loop", "closed loop", "unit circle", "Re z", "Im z"] {
                assert!(texts.iter().any(|x| x == t), "{t} in {texts:?}");
            }
            // Three closed-loop circles plus the legend's.
            assert_eq!(svg.matches("<circle").count(), 4);
        } else {
            let (_, _, px) = png_pixels(&path);
            assert!(count_colour(&px, style::colour(0)) > 20);
            assert!(count_colour(&px, style::colour(1)) > 20);
        }
    }
}
