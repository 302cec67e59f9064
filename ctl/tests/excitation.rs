//! Excitation references: each shape's spectrum lies in its band, its amplitude is bounded as
//! claimed, the PRBS is a maximum-length sequence, and one the envelope would distort is refused
//! before it runs, naming the limit.

use ctl::reference::excitation::{multisine_frequencies, prbs_bit, prbs_orders, prbs_period};
use ctl::testing::ArtifactBuilder;
use ctl::{Reference, ReferenceContext, Runner};
use std::f64::consts::PI;

fn ctx(rate: f64, accel: Option<f64>) -> ReferenceContext {
    let a = ArtifactBuilder::new(2, 1, 2, 1).build();
    let mut c = ReferenceContext::from_artifact(&a);
    c.rate_max = vec![rate];
    c.accel_max = accel.map(|a| vec![a]);
    c
}

fn samples(spec: &str, c: &ReferenceContext, fs: f64, t_end: f64) -> Vec<f64> {
    let r = Reference::parse(spec, c).unwrap_or_else(|e| panic!("{spec}: {e}"));
    let n = (t_end * fs).round() as usize;
    let mut out = [0.0];
    (0..n)
        .map(|k| {
            r.sample(k as f64 / fs, &mut out);
            out[0]
        })
        .collect()
}

/// |X(f)|² of x (sampled at fs) at frequency f, by direct summation.
fn power_at(x: &[f64], fs: f64, f: f64) -> f64 {
    let (mut re, mut im) = (0.0, 0.0);
    for (k, v) in x.iter().enumerate() {
        let w = 2.0 * PI * f * k as f64 / fs;
        re += v * w.cos();
        im -= v * w.sin();
    }
    re * re + im * im
}

/// Share of the energy of x in [lo, hi] Hz (the DFT's bins, DC removed).
fn band_share(x: &[f64], fs: f64, lo: f64, hi: f64) -> f64 {
    let n = x.len();
    let df = fs / n as f64;
    let (mut inside, mut total) = (0.0, 0.0);
    let mut k = 1;
    while (k as f64) * df < fs / 2.0 {
        let f = k as f64 * df;
        let p = power_at(x, fs, f);
        total += p;
        if (lo..=hi).contains(&f) {
            inside += p;
        }
        k += 1;
    }
    inside / total
}

#[test]
fn every_prbs_order_is_a_maximum_length_sequence() {
    // An m-sequence of period N mapped to ±1 has the two-valued autocorrelation N at lag 0 and
    // −1 at every other lag: true of no shorter period and of no non-primitive polynomial.
    for order in prbs_orders() {
        let n = prbs_period(order) as usize;
        let s: Vec<f64> = (0..n as u64)
            .map(|k| {
                if prbs_bit(order, k).unwrap() {
                    1.0
                } else {
                    -1.0
                }
            })
            .collect();
        let ones = s.iter().filter(|&&v| v > 0.0).count();
        assert_eq!(ones, n.div_ceil(2), "order {order}: 2^(n−1) ones");
        for lag in [1, 2, 3, n / 3, n / 2, n - 1] {
            let r: f64 = (0..n).map(|k| s[k] * s[(k + lag) % n]).sum();
            assert_eq!(r, -1.0, "order {order}, lag {lag}");
        }
        // The direct evaluation of bit k is the register's recurrence, and periodic.
        assert_eq!(prbs_bit(order, 5), prbs_bit(order, 5 + n as u64));
    }
    assert_eq!(prbs_bit(3, 0), None);
}

#[test]
fn a_prbs_switches_between_its_two_levels_once_a_bit_at_most() {
    let c = ctx(10.0, None);
    let x = samples("prbs:0.01,0.02,7", &c, 1000.0, 127.0 * 0.02);
    assert!(x.iter().all(|v| (v.abs() - 0.01).abs() < 1e-15));
    let changes = x.windows(2).filter(|w| w[0] != w[1]).count();
    // 127 bits of an m-sequence: 64 runs, so 64 changes around one period (the last counted
    // at the wrap to the next).
    assert_eq!(changes + usize::from(x[0] != x[x.len() - 1]), 64);
    // Its spectrum is flat to within ±3 dB up to a third of the bit rate (sinc² envelope).
    let (p_lo, p_hi) = (
        power_at(&x, 1000.0, 1.0 / 2.54),
        power_at(&x, 1000.0, 16.0 / 2.54),
    );
    assert!(p_hi / p_lo > 0.5 && p_hi / p_lo < 2.0, "{p_lo} {p_hi}");
}

#[test]
fn a_chirp_puts_its_energy_in_its_band_and_rests_at_both_ends() {
    let c = ctx(10.0, None);
    let x = samples("chirp:0.05,1,8,10", &c, 500.0, 10.0);
    let share = band_share(&x, 500.0, 0.8, 8.5);
    assert!(share > 0.97, "share in band {share}");
    assert!(band_share(&x, 500.0, 0.0, 0.5) < 0.01);
    let peak = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(peak <= 0.05 && peak > 0.049, "peak {peak}");
    // Tapered: value and slope start and end near zero; after its duration it holds the start.
    assert!(x[0].abs() < 1e-12 && x[1].abs() < 1e-6 && x[x.len() - 1].abs() < 1e-5);
    let after = samples("chirp:0.05,1,8,10@1", &c, 100.0, 12.0);
    assert_eq!(after[(11.5 * 100.0) as usize], 0.0);
}

#[test]
fn a_multisine_peaks_at_its_amplitude_with_power_only_at_its_harmonics() {
    let c = ctx(2.0, None);
    let (period, fs) = (4.0, 400.0);
    let x = samples("multisine:0.03,0.5,20,4,12", &c, fs, period);
    let peak = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!((peak - 0.03).abs() < 3e-4, "peak {peak}");
    let mut f = [0.0; 12];
    assert_eq!(multisine_frequencies(0.5, 20.0, period, 12, &mut f), 12);
    assert!(f.windows(2).all(|w| w[1] > w[0]) && f[0] >= 0.5 && f[11] <= 20.0);
    // Over one period the DFT bins are the harmonics of 1/period: all power is in the 12.
    let total: f64 = (1..(period * fs / 2.0) as usize)
        .map(|k| power_at(&x, fs, k as f64 / period))
        .sum();
    let at: f64 = f.iter().map(|&fk| power_at(&x, fs, fk)).sum();
    assert!(at / total > 0.999_999, "{}", at / total);
    // The components are equal: each carries a twelfth of the power.
    for &fk in &f {
        let share = power_at(&x, fs, fk) / total;
        assert!((share - 1.0 / 12.0).abs() < 1e-6, "{fk} Hz: {share}");
    }
}

#[test]
fn a_triangle_ramps_at_its_rate_between_its_bounds() {
    let c = ctx(0.5, Some(20.0));
    let x = samples("triangle:0.2,0.1", &c, 100.0, 16.0);
    assert!(x.iter().all(|v| v.abs() <= 0.2 + 1e-12));
    assert!((x[100] - 0.1).abs() < 1e-12 && (x[300] - 0.1).abs() < 1e-12);
    assert!((x[600] + 0.2).abs() < 1e-12);
    let slopes: Vec<f64> = x.windows(2).map(|w| (w[1] - w[0]) * 100.0).collect();
    assert!(slopes.iter().all(|s| (s.abs() - 0.1).abs() < 1e-9));
}

#[test]
fn excitation_beyond_the_envelope_is_refused_naming_the_limit() {
    let c = ctx(2.0, Some(20.0));
    let err = |s: &str| Reference::parse(s, &c).unwrap_err().to_string();
    // 0.1 rad at 8 Hz: 2π·8·0.1 = 5 rad/s.
    let e = err("chirp:0.1,1,8,10");
    assert!(e.contains("rate_max = 2 rad/s"), "{e}");
    // 0.01 rad at 8 Hz: 0.5 rad/s but (2π·8)²·0.01 = 25 rad/s².
    let e = err("chirp:0.01,1,8,10");
    assert!(e.contains("safety.accel_max = 20"), "{e}");
    // The amplitude it names fits.
    let fit: f64 = e
        .split("at most ")
        .nth(1)
        .and_then(|s| s.split(' ').next())
        .unwrap()
        .parse()
        .unwrap();
    assert!(Reference::parse(&format!("chirp:{fit},1,8,10"), &c).is_ok());
    let e = err("multisine:0.05,0.5,20,4");
    assert!(e.contains("rate_max") || e.contains("accel_max"), "{e}");
    let e = err("prbs:0.3,0.1");
    assert!(e.contains("a quarter of the 0.1 s bit"), "{e}");
    let e = err("triangle:0.2,3");
    assert!(e.contains("rate_max = 2"), "{e}");
    for bad in [
        "chirp:0.01,8,1,10",
        "chirp:0.01,0.05,1,10",
        "chirp:0.01,1,8",
        "prbs:0.01,0.1,12",
        "multisine:0.01,1,2,4,30",
        "multisine:0.01,1,8,4,65",
        "triangle:-0.1,0.1",
    ] {
        assert!(Reference::parse(bad, &c).is_err(), "{bad}");
    }
}

#[test]
fn the_runner_refuses_an_excitation_that_swings_out_of_the_range() {
    let a = ArtifactBuilder::new(2, 1, 2, 1).build();
    let mut c = ReferenceContext::from_artifact(&a);
    c.rate_max = vec![10.0];
    // Joint range ±π less the default 10 % margin: ±2.51 rad.
    let r = Reference::parse("seq:step:2.0;triangle:0.6,0.1@1", &c).unwrap();
    let e = Runner::new(&a, r).unwrap_err().to_string();
    assert!(e.contains("swings ±0.6 rad"), "{e}");
    let r = Reference::parse("seq:step:2.0;triangle:0.4,0.1@1", &c).unwrap();
    assert!(Runner::new(&a, r).is_ok());
}
