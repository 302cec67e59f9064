//! Inputs the `ctl_bin` fuzz check (fuzz/checks, RELIABILITY.md "Fuzzing") showed the loader
//! mishandling, each refused now with a clear error.

use ctl::testing::ArtifactBuilder;
use ctl::{CtlError, HEADER_LEN, from_bytes, to_bytes};

/// `body` framed with a correct header.
fn framed(body: &[u8]) -> Vec<u8> {
    let mut out = Vec::new();
    out.extend_from_slice(&ctl::MAGIC);
    out.extend_from_slice(&ctl::FORMAT_VERSION.to_le_bytes());
    out.extend_from_slice(&(body.len() as u64).to_le_bytes());
    out.extend_from_slice(&crc32c::crc32c(body).to_le_bytes());
    out.extend_from_slice(body);
    out
}

/// postcard reads the varint 0x92 0x00 as 18, like 0x12: a file with a correct checksum and
/// an overlong length prefix loaded as the same controller as the canonical file, so one
/// controller had many files (different bytes, CRCs and digests).
#[test]
fn overlong_varint_in_the_body_is_refused() {
    let a = ArtifactBuilder::new(2, 1, 2, 1).build();
    let good = to_bytes(&a).unwrap();
    let body = &good[HEADER_LEN..];
    let len = body[0];
    assert!(len < 0x80, "the first field is a short string");
    let mut long = vec![len | 0x80, 0x00];
    long.extend_from_slice(&body[1..]);
    let e = from_bytes(&framed(&long)).unwrap_err();
    assert!(matches!(e, CtlError::Decode(_)), "{e}");
    let m = e.to_string();
    assert!(
        m.contains("not in canonical postcard encoding") && m.contains("body byte 0"),
        "{m}"
    );
    // The canonical file still loads.
    assert_eq!(from_bytes(&good).unwrap(), a);
}

/// The input kept in fuzz/regressions/ctl_bin/: a real `design synth` artifact (1DOF
/// horizontal, coarse grid) whose first length prefix is made overlong, checksum corrected.
#[test]
fn overlong_varint_regression_file_is_refused() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../fuzz/regressions/ctl_bin/overlong-varint.bin"
    );
    let bytes = std::fs::read(path).unwrap();
    let m = from_bytes(&bytes).unwrap_err().to_string();
    assert!(m.contains("not in canonical postcard encoding"), "{m}");
}
