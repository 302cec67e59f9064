//! The `ctl.bin` container: round trip and every corruption class rejected with its message.

use ctl::testing::ArtifactBuilder;
use ctl::{Artifact, AxisVar, CtlError, FORMAT_VERSION, HEADER_LEN, Mat, from_bytes, to_bytes};

/// A scheduled artifact with distinct, irrational-looking numbers everywhere.
fn sample_artifact() -> Artifact {
    ArtifactBuilder::new(3, 1, 2, 1)
        .axis(AxisVar::Payload, &[0.0, 0.2, 0.5])
        .point(|at, pt| {
            let s = at[0];
            for (k, v) in pt.k_c.data.iter_mut().enumerate() {
                *v = (k as f64 + 1.0).sqrt() * (1.0 + s) / 3.0;
            }
            for (k, v) in pt.k_est.data.iter_mut().enumerate() {
                *v = 0.1 / (k as f64 + 7.0) - s * 1e-17;
            }
            pt.k_z.data[0] = -std::f64::consts::PI * (s + 0.1);
            pt.x0[1] = 1e-300 * (s + 1.0);
            pt.rho = 0.9 + s / 10.0;
        })
        .build()
}

fn small_artifact() -> Artifact {
    ArtifactBuilder::new(1, 1, 1, 1).build()
}

fn msg(e: &CtlError) -> String {
    e.to_string()
}

#[test]
fn round_trip_is_bit_identical() {
    let a = sample_artifact();
    let bytes = to_bytes(&a).unwrap();
    let b = from_bytes(&bytes).unwrap();
    assert_eq!(a, b);
    for (p, q) in a.points.iter().zip(&b.points) {
        for (m1, m2) in [(&p.k_c, &q.k_c), (&p.k_est, &q.k_est), (&p.a_d, &q.a_d)] {
            let bits1: Vec<u64> = m1.data.iter().map(|x| x.to_bits()).collect();
            let bits2: Vec<u64> = m2.data.iter().map(|x| x.to_bits()).collect();
            assert_eq!(bits1, bits2);
        }
        assert_eq!(p.x0[1].to_bits(), q.x0[1].to_bits());
    }
    // And the bytes are reproducible.
    assert_eq!(to_bytes(&b).unwrap(), bytes);
}

#[test]
fn save_then_load_from_a_file() {
    let a = sample_artifact();
    let dir = std::env::temp_dir().join(format!("ctl-format-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("ctl.bin");
    ctl::save(&path, &a).unwrap();
    assert_eq!(ctl::load(&path).unwrap(), a);
    // A truncated file names the file.
    let bytes = std::fs::read(&path).unwrap();
    std::fs::write(&path, &bytes[..bytes.len() - 1]).unwrap();
    let e = msg(&ctl::load(&path).unwrap_err());
    assert!(
        e.contains("ctl.bin") && e.contains("truncated at byte"),
        "{e}"
    );
    let missing = msg(&ctl::load(&dir.join("missing.bin")).unwrap_err());
    assert!(missing.contains("missing.bin"), "{missing}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn header_layout_is_as_documented() {
    let bytes = to_bytes(&small_artifact()).unwrap();
    assert_eq!(&bytes[..8], b"FLEXCTL\0");
    assert_eq!(
        u32::from_le_bytes(bytes[8..12].try_into().unwrap()),
        FORMAT_VERSION
    );
    let len = u64::from_le_bytes(bytes[12..20].try_into().unwrap());
    assert_eq!(len as usize, bytes.len() - HEADER_LEN);
    let crc = u32::from_le_bytes(bytes[20..24].try_into().unwrap());
    assert_eq!(crc, crc32c::crc32c(&bytes[HEADER_LEN..]));
}

#[test]
fn every_truncation_is_rejected() {
    let bytes = to_bytes(&small_artifact()).unwrap();
    for cut in 0..bytes.len() {
        let e = from_bytes(&bytes[..cut]).unwrap_err();
        let m = msg(&e);
        assert!(
            m.contains(&format!("truncated at byte {cut}")),
            "cut {cut}: {m}"
        );
    }
}

#[test]
fn every_header_bit_flip_is_rejected() {
    let bytes = to_bytes(&small_artifact()).unwrap();
    for bit in 0..HEADER_LEN * 8 {
        let mut b = bytes.clone();
        b[bit / 8] ^= 1 << (bit % 8);
        let e = from_bytes(&b).unwrap_err();
        let m = msg(&e);
        let expected = match bit / 8 {
            0..=7 => "not a ctl.bin file",
            8..=11 => "format version",
            12..=19 => {
                // Longer → truncated; shorter → trailing bytes.
                if matches!(e, CtlError::Truncated { .. }) {
                    "truncated at byte"
                } else {
                    "trailing bytes"
                }
            }
            _ => "checksum mismatch",
        };
        assert!(m.contains(expected), "bit {bit}: {m}");
    }
}

#[test]
fn every_body_bit_flip_is_rejected_by_the_checksum() {
    let bytes = to_bytes(&small_artifact()).unwrap();
    for bit in HEADER_LEN * 8..bytes.len() * 8 {
        let mut b = bytes.clone();
        b[bit / 8] ^= 1 << (bit % 8);
        assert!(
            matches!(from_bytes(&b), Err(CtlError::Checksum { .. })),
            "bit {bit}"
        );
    }
}

#[test]
fn wrong_version_is_named() {
    // 1: before the payload estimator's parameters joined the body (format 2); 2: before its
    // table gained the θ_b2 axis (format 3); 3: before the rig's physics digest and the
    // disturbance-state count (format 4); 4: before the model feedforward (format 5); 5: before
    // the table's θ_b1 dependence (format 6).
    for v in [1u32, 2, 3, 4, 5, 7] {
        let mut bytes = to_bytes(&small_artifact()).unwrap();
        bytes[8..12].copy_from_slice(&v.to_le_bytes());
        assert_eq!(
            msg(&from_bytes(&bytes).unwrap_err()),
            format!("format version {v}, this build reads 6")
        );
    }
    assert_eq!(ctl::FORMAT_VERSION, 6);
}

#[test]
fn garbage_body_with_a_valid_checksum_does_not_decode() {
    // A body that passes the CRC but is not an artifact: decoding fails cleanly.
    let body = vec![0xffu8; 40];
    let mut bytes = Vec::new();
    bytes.extend_from_slice(b"FLEXCTL\0");
    bytes.extend_from_slice(&ctl::FORMAT_VERSION.to_le_bytes());
    bytes.extend_from_slice(&(body.len() as u64).to_le_bytes());
    bytes.extend_from_slice(&crc32c::crc32c(&body).to_le_bytes());
    bytes.extend_from_slice(&body);
    let m = msg(&from_bytes(&bytes).unwrap_err());
    assert!(m.contains("does not decode"), "{m}");
}

/// Encode an artifact without validating, as a buggy writer might.
fn raw_bytes(a: &Artifact) -> Vec<u8> {
    let body = postcard::to_allocvec(a).unwrap();
    let mut bytes = Vec::new();
    bytes.extend_from_slice(b"FLEXCTL\0");
    bytes.extend_from_slice(&ctl::FORMAT_VERSION.to_le_bytes());
    bytes.extend_from_slice(&(body.len() as u64).to_le_bytes());
    bytes.extend_from_slice(&crc32c::crc32c(&body).to_le_bytes());
    bytes.extend_from_slice(&body);
    assert_eq!(ctl::format::to_bytes_unvalidated(a).unwrap(), bytes);
    bytes
}

fn rejected(a: &Artifact) -> String {
    let direct = ctl::validate(a).unwrap_err().to_string();
    let loaded = from_bytes(&raw_bytes(a)).unwrap_err().to_string();
    assert_eq!(direct, loaded);
    assert!(
        to_bytes(a).is_err(),
        "to_bytes must refuse an invalid artifact"
    );
    direct
}

#[test]
fn nan_in_a_gain_is_rejected() {
    let mut a = sample_artifact();
    a.points[1].k_c.data[2] = f64::NAN;
    let m = rejected(&a);
    assert_eq!(
        m,
        "invalid artifact: k_c[0,2] at point (payload=0.2) = NaN is not finite"
    );
    let mut a = sample_artifact();
    a.points[0].x0[0] = f64::INFINITY;
    assert!(rejected(&a).contains("x0 at point (payload=0)[0] = inf is not finite"));
}

#[test]
fn an_unstable_point_is_rejected() {
    let mut a = sample_artifact();
    a.points[2].rho = 1.02;
    a.worst_rho = 1.02;
    let m = rejected(&a);
    assert!(
        m.contains("unstable closed loop at point (payload=0.5): rho = 1.02"),
        "{m}"
    );
    let mut a = sample_artifact();
    a.worst_rho = f64::NAN;
    assert!(rejected(&a).contains("stability certificate missing"));
    let mut a = sample_artifact();
    a.worst_rho = 0.5; // below the points' rho
    assert!(rejected(&a).contains("worst_rho = 0.5 is smaller"));
}

#[test]
fn wrong_dimensions_are_named_with_the_point() {
    let mut a = ArtifactBuilder::new(12, 2, 4, 2)
        .axis(AxisVar::Theta2, &[0.0, 0.52])
        .axis(AxisVar::Payload, &[0.0, 0.2])
        .build();
    a.points[3].k_c = Mat::zeros(2, 3);
    assert_eq!(
        rejected(&a),
        "invalid artifact: k_c at point (theta_b2=0.52, payload=0.2) has 3 columns, expected 12"
    );
    let mut a = sample_artifact();
    a.points[0].a_d.data.pop();
    assert!(rejected(&a).contains("a_d at point (payload=0) has 8 entries, expected 3×3 = 9"));
    let mut a = sample_artifact();
    a.points[0].y0.push(0.0);
    assert!(rejected(&a).contains("y0 at point (payload=0) has 3 entries, expected 2"));
}

#[test]
fn grid_and_point_problems_are_named() {
    let mut a = sample_artifact();
    a.axes[0].grid = vec![0.0, 0.5, 0.2];
    assert!(rejected(&a).contains("not strictly increasing: grid[1] = 0.5, grid[2] = 0.2"));
    let mut a = sample_artifact();
    a.points.pop();
    assert!(rejected(&a).contains("points has 2 entries, expected 3"));
    let mut a = sample_artifact();
    a.points.swap(0, 1);
    assert!(rejected(&a).contains("points[0] is at (payload=0.2), but the grid puts payload = 0"));
    let mut a = sample_artifact();
    a.axes[0].var = AxisVar::Theta2;
    for p in &mut a.points {
        p.at[0] += 0.0;
    }
    assert!(rejected(&a).contains("axis theta_b2 needs joint 2"));
}

#[test]
fn period_and_limits_are_checked() {
    let mut a = sample_artifact();
    a.ts = 0.0;
    assert!(rejected(&a).contains("ts = 0.0 s"));
    let mut a = sample_artifact();
    a.ts = f64::NAN;
    assert!(rejected(&a).contains("ts = NaN s"));
    let mut a = sample_artifact();
    a.limits.u_min[0] = 11.0;
    assert!(rejected(&a).contains("limits.u_min[0] = 11 is not below limits.u_max[0] = 10"));
    let mut a = sample_artifact();
    a.limits.joint_max.push(1.0);
    assert!(rejected(&a).contains("limits.joint_max has 2 entries, expected 1"));
    let mut a = sample_artifact();
    a.limits.rate_max[0] = 0.0;
    assert!(rejected(&a).contains("limits.rate_max[0] = 0 must be > 0"));
    let mut a = sample_artifact();
    a.joint_angle_measurement = vec![5];
    assert!(rejected(&a).contains("joint_angle_measurement[0] = 5"));
    let mut a = sample_artifact();
    a.controlled.pop();
    assert!(rejected(&a).contains("controlled has 1 signals"));
}
