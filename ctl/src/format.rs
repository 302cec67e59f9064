//! The `ctl.bin` container: a fixed 24-byte header and a postcard body.
//!
//! ```text
//! offset  size  field
//!      0     8  magic  b"FLEXCTL\0"
//!      8     4  format version, u32 little-endian (this build: FORMAT_VERSION)
//!     12     8  body length in bytes, u64 little-endian
//!     20     4  CRC-32C (Castagnoli) of the body, u32 little-endian
//!     24     …  body: postcard encoding of `Artifact`
//! ```
//!
//! The file must be exactly `24 + body length` bytes. Reading checks, in this order: header
//! length, magic, version, body length, checksum, decoding (the body must be postcard's
//! canonical encoding of what it decodes to: no overlong integers), then [`crate::validate`].

use std::path::Path;

use crate::artifact::Artifact;
use crate::error::CtlError;
use crate::validate::validate;

/// The first eight bytes of every `ctl.bin`.
pub const MAGIC: [u8; 8] = *b"FLEXCTL\0";
/// The body layout this build writes and reads (2: the payload estimator's parameters; 3: its
/// table over θ_b2 as well as the payload; 4: the rig's physics digest and the number of
/// disturbance states, so that the daemon can bind and re-certify what it loads; 5: the model
/// feedforward; 6: the payload table's θ_b1 dependence under gravity).
pub const FORMAT_VERSION: u32 = 6;
/// Size of the fixed header, bytes.
pub const HEADER_LEN: usize = 24;

/// Encode an artifact (validated first) as header + body.
pub fn to_bytes(a: &Artifact) -> Result<Vec<u8>, CtlError> {
    validate(a)?;
    to_bytes_unvalidated(a)
}

/// Encode without validating: for tests that need a well-framed file holding an invalid
/// controller (e.g. an unstable point) to check that readers refuse it.
pub fn to_bytes_unvalidated(a: &Artifact) -> Result<Vec<u8>, CtlError> {
    let body = postcard::to_allocvec(a).map_err(|e| CtlError::Encode(e.to_string()))?;
    let mut out = Vec::with_capacity(HEADER_LEN + body.len());
    out.extend_from_slice(&MAGIC);
    out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    out.extend_from_slice(&(body.len() as u64).to_le_bytes());
    out.extend_from_slice(&crc32c::crc32c(&body).to_le_bytes());
    out.extend_from_slice(&body);
    Ok(out)
}

/// Decode and validate an artifact from the bytes of a whole `ctl.bin`.
pub fn from_bytes(bytes: &[u8]) -> Result<Artifact, CtlError> {
    let header = bytes.get(..HEADER_LEN).ok_or(CtlError::Truncated {
        at: bytes.len(),
        expected: HEADER_LEN as u64,
        what: "header",
    })?;
    let field = |r: std::ops::Range<usize>| &header[r];
    let mut magic = [0u8; 8];
    magic.copy_from_slice(field(0..8));
    if magic != MAGIC {
        return Err(CtlError::BadMagic {
            found: magic,
            expected: MAGIC,
        });
    }
    let version = u32::from_le_bytes(field(8..12).try_into().unwrap_or([0; 4]));
    if version != FORMAT_VERSION {
        return Err(CtlError::Version {
            found: version,
            supported: FORMAT_VERSION,
        });
    }
    let body_len = u64::from_le_bytes(field(12..20).try_into().unwrap_or([0; 8]));
    let stored = u32::from_le_bytes(field(20..24).try_into().unwrap_or([0; 4]));
    let rest = &bytes[HEADER_LEN..];
    let total = (HEADER_LEN as u64).checked_add(body_len);
    if (rest.len() as u64) < body_len {
        return Err(CtlError::Truncated {
            at: bytes.len(),
            expected: total.unwrap_or(u64::MAX),
            what: "header + body",
        });
    }
    // rest.len() >= body_len, so body_len fits in usize.
    let (body, trailing) = rest.split_at(body_len as usize);
    if !trailing.is_empty() {
        return Err(CtlError::TrailingBytes {
            extra: trailing.len(),
            body_len,
        });
    }
    let computed = crc32c::crc32c(body);
    if computed != stored {
        return Err(CtlError::Checksum { stored, computed });
    }
    let (artifact, left): (Artifact, &[u8]) =
        postcard::take_from_bytes(body).map_err(|e| CtlError::Decode(e.to_string()))?;
    if !left.is_empty() {
        return Err(CtlError::Decode(format!(
            "{} bytes left over after the artifact",
            left.len()
        )));
    }
    // One controller, one file: postcard also reads overlong varints (0x80 0x00 for 0), so
    // without this two files with different bytes and checksums would load as the same
    // controller (shown by the `ctl_bin` fuzz check; RELIABILITY.md).
    let canonical =
        postcard::to_allocvec(&artifact).map_err(|e| CtlError::Encode(e.to_string()))?;
    if canonical != body {
        let at = canonical
            .iter()
            .zip(body)
            .position(|(a, b)| a != b)
            .unwrap_or(canonical.len().min(body.len()));
        return Err(CtlError::Decode(format!(
            "body is not in canonical postcard encoding (first difference at body byte {at}: \
             an overlong integer?)"
        )));
    }
    validate(&artifact)?;
    Ok(artifact)
}

/// Validate and write an artifact to `path`.
pub fn save(path: &Path, a: &Artifact) -> Result<(), CtlError> {
    let bytes = to_bytes(a).map_err(|e| in_file(path, e))?;
    std::fs::write(path, bytes).map_err(|source| CtlError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Largest `ctl.bin` read: [`crate::validate::MAX_GRID_POINTS`] points at `rtd`'s largest
/// dimensions (64 states, 16 measurements, 4 inputs: ≈ 60 KB a point) is ≈ 62 MB; the largest
/// shipped schedule (2DOF vertical, 135 points) is 0.65 MB.
pub const MAX_FILE_BYTES: u64 = 64 << 20;

/// Read, check and validate the artifact at `path`; errors name the file. The file must be a
/// regular file of at most [`MAX_FILE_BYTES`]; its header is checked before the body is read.
pub fn load(path: &Path) -> Result<Artifact, CtlError> {
    let mut file = model::files::BoundedFile::open(path, MAX_FILE_BYTES, "ctl.bin")?;
    let head = file.read_head(HEADER_LEN)?;
    check_head(&head, file.size()).map_err(|e| in_file(path, e))?;
    let bytes = file.read_rest(head)?;
    from_bytes(&bytes).map_err(|e| in_file(path, e))
}

/// The magic, the version and the announced length against the file's size, from the first
/// bytes: a 200 MB file that is not a ctl.bin is refused without reading it.
fn check_head(head: &[u8], size: u64) -> Result<(), CtlError> {
    if head.len() < HEADER_LEN || head[..8] != MAGIC {
        // from_bytes names the defect (truncated header, magic) as for bytes in memory.
        return from_bytes(head).map(|_| ());
    }
    let version = u32::from_le_bytes([head[8], head[9], head[10], head[11]]);
    if version != FORMAT_VERSION {
        return Err(CtlError::Version {
            found: version,
            supported: FORMAT_VERSION,
        });
    }
    let mut len = [0u8; 8];
    len.copy_from_slice(&head[12..20]);
    let body_len = u64::from_le_bytes(len);
    let total = (HEADER_LEN as u64).checked_add(body_len);
    match total {
        Some(t) if t == size => Ok(()),
        Some(t) if t < size => Err(CtlError::TrailingBytes {
            extra: (size - t) as usize,
            body_len,
        }),
        _ => Err(CtlError::Truncated {
            at: size as usize,
            expected: total.unwrap_or(u64::MAX),
            what: "header + body",
        }),
    }
}

fn in_file(path: &Path, e: CtlError) -> CtlError {
    CtlError::InFile {
        path: path.to_path_buf(),
        source: Box::new(e),
    }
}
