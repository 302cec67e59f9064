//! A MATLAB Level 5 MAT-file writer for what a run needs: real double matrices, char arrays
//! and structs of them (MathWorks, "MAT-File Format", Level 5). Level 5 files are read by every
//! MATLAB since 5, by Octave and by `scipy.io.loadmat`; they hold up to 2 GiB a variable, far
//! beyond a run.
//!
//! Layout: a 128-byte header (text, subsystem offset, version 0x0100, endian mark "IM"), then one
//! `miMATRIX` element per variable; every element is an 8-byte tag (type, byte count) and its
//! data padded to a multiple of 8 bytes.

const MI_INT8: u32 = 1;
const MI_UINT16: u32 = 4;
const MI_INT32: u32 = 5;
const MI_UINT32: u32 = 6;
const MI_DOUBLE: u32 = 9;
const MI_MATRIX: u32 = 14;

const MX_STRUCT: u32 = 2;
const MX_CHAR: u32 = 4;
const MX_DOUBLE: u32 = 6;

/// Longest name a Level 5 file holds (MATLAB's `namelengthmax`).
pub const MAX_NAME: usize = 63;

/// A value to write.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// A real column vector.
    Column(Vec<f64>),
    /// A 1×n char array.
    Text(String),
    /// A 1×1 struct with these fields, in order.
    Struct(Vec<(String, Value)>),
}

/// Whether `name` is a MATLAB identifier of at most [`MAX_NAME`] characters.
pub fn is_identifier(name: &str) -> bool {
    let mut chars = name.chars();
    chars.next().is_some_and(|c| c.is_ascii_alphabetic())
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
        && name.len() <= MAX_NAME
}

/// The file: header and the named variables. Names must be identifiers ([`is_identifier`]),
/// which the caller ensures.
pub fn file(description: &str, variables: &[(String, Value)]) -> Vec<u8> {
    let mut out = Vec::new();
    let mut text: Vec<u8> = format!("MATLAB 5.0 MAT-file, {description}").into_bytes();
    text.resize(116, b' ');
    out.extend_from_slice(&text[..116]);
    out.extend_from_slice(&[0; 8]);
    out.extend_from_slice(&0x0100u16.to_le_bytes());
    out.extend_from_slice(b"IM");
    for (name, value) in variables {
        matrix(&mut out, name, value);
    }
    out
}

fn element(out: &mut Vec<u8>, kind: u32, data: &[u8]) {
    out.extend_from_slice(&kind.to_le_bytes());
    out.extend_from_slice(&(data.len() as u32).to_le_bytes());
    out.extend_from_slice(data);
    out.resize(out.len().next_multiple_of(8), 0);
}

fn words<T: Copy, const N: usize>(v: &[T], bytes: impl Fn(T) -> [u8; N]) -> Vec<u8> {
    v.iter().flat_map(|&x| bytes(x)).collect()
}

/// One `miMATRIX` element: flags, dimensions, name, then the class's data.
fn matrix(out: &mut Vec<u8>, name: &str, value: &Value) {
    let mut body = Vec::new();
    let (class, rows, cols) = match value {
        Value::Column(v) => (MX_DOUBLE, v.len(), 1),
        Value::Text(s) => (MX_CHAR, 1, s.encode_utf16().count()),
        Value::Struct(_) => (MX_STRUCT, 1, 1),
    };
    element(&mut body, MI_UINT32, &words(&[class, 0], u32::to_le_bytes));
    let dims = [rows as i32, cols as i32];
    element(&mut body, MI_INT32, &words(&dims, i32::to_le_bytes));
    element(&mut body, MI_INT8, name.as_bytes());
    match value {
        Value::Column(v) => element(&mut body, MI_DOUBLE, &words(v, f64::to_le_bytes)),
        Value::Text(s) => {
            let units: Vec<u16> = s.encode_utf16().collect();
            element(&mut body, MI_UINT16, &words(&units, u16::to_le_bytes));
        }
        Value::Struct(fields) => {
            let width = fields.iter().map(|(f, _)| f.len()).max().unwrap_or(0) + 1;
            element(&mut body, MI_INT32, &(width as i32).to_le_bytes());
            let mut names = vec![0u8; width * fields.len()];
            for (i, (f, _)) in fields.iter().enumerate() {
                names[i * width..i * width + f.len()].copy_from_slice(f.as_bytes());
            }
            element(&mut body, MI_INT8, &names);
            for (_, v) in fields {
                matrix(&mut body, "", v);
            }
        }
    }
    element(out, MI_MATRIX, &body);
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The bytes of a 2×1 double named `x`, by the format's tables.
    #[test]
    fn a_double_column_has_the_documented_bytes() {
        let f = file("test", &[("x".into(), Value::Column(vec![1.0, -2.5]))]);
        assert_eq!(&f[..26], b"MATLAB 5.0 MAT-file, test ");
        assert_eq!(&f[124..128], &[0x00, 0x01, b'I', b'M']);
        let m = &f[128..];
        let u32_at = |k: usize| u32::from_le_bytes(m[k..k + 4].try_into().unwrap());
        // miMATRIX of 16 (flags) + 16 (dims) + 16 (name "x", padded) + 8 + 16 (data) bytes.
        assert_eq!((u32_at(0), u32_at(4)), (MI_MATRIX, 72));
        assert_eq!(
            (u32_at(8), u32_at(12), u32_at(16)),
            (MI_UINT32, 8, MX_DOUBLE)
        );
        assert_eq!(
            (u32_at(24), u32_at(28), u32_at(32), u32_at(36)),
            (MI_INT32, 8, 2, 1)
        );
        assert_eq!((u32_at(40), u32_at(44), m[48]), (MI_INT8, 1, b'x'));
        assert_eq!((u32_at(56), u32_at(60)), (MI_DOUBLE, 16));
        assert_eq!(f64::from_le_bytes(m[64..72].try_into().unwrap()), 1.0);
        assert_eq!(f64::from_le_bytes(m[72..80].try_into().unwrap()), -2.5);
        assert_eq!(f.len(), 128 + 80);
    }

    #[test]
    fn identifiers_are_matlabs() {
        assert!(is_identifier("xhat_theta_b1"));
        for bad in ["", "1x", "a-b", "a b", "µ", &"a".repeat(64)] {
            assert!(!is_identifier(bad), "{bad}");
        }
    }
}
