//! The wire types as bytes: the daemon's `#[repr(C)]` layout, unchanged, so that every
//! language that reads the shared memory reads a zenoh payload the same way.

use rtd::telemetry::{Command, Event, Sample};

/// Types whose every byte is a field (no padding) and every bit pattern a valid value.
///
/// # Safety
/// Only for `#[repr(C)]` types of integers, floats and byte arrays without implicit padding.
pub unsafe trait Plain: Copy {}
// SAFETY: repr(C), integers/floats/byte arrays, padding named (rtd::telemetry::layout checks it).
unsafe impl Plain for Sample {}
// SAFETY: as above.
unsafe impl Plain for Event {}
// SAFETY: as above (two u32, four f64: 40 bytes, no padding).
unsafe impl Plain for Command {}

/// The bytes of `v`.
pub fn bytes_of<T: Plain>(v: &T) -> &[u8] {
    // SAFETY: T is Plain: all of its size_of bytes are initialised fields.
    unsafe { std::slice::from_raw_parts((v as *const T).cast::<u8>(), std::mem::size_of::<T>()) }
}

/// A `T` from exactly its size of bytes; `None` for any other length.
pub fn from_bytes<T: Plain>(b: &[u8]) -> Option<T> {
    if b.len() != std::mem::size_of::<T>() {
        return None;
    }
    // SAFETY: the length matches and every bit pattern is a valid T (Plain); read_unaligned
    // because a network buffer has no alignment.
    Some(unsafe { std::ptr::read_unaligned(b.as_ptr().cast::<T>()) })
}

/// The 16 bytes of an iceoryx2 node id (the run a sample belongs to).
pub fn node_bytes(node: u128) -> [u8; 16] {
    node.to_le_bytes()
}

pub fn node_from(b: &[u8]) -> Option<u128> {
    Some(u128::from_le_bytes(b.try_into().ok()?))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sample_round_trips_and_a_short_payload_is_refused() {
        let mut s = Sample::zeroed();
        s.seq = 7;
        s.y[0] = -0.0;
        s.u[1] = f64::MIN_POSITIVE;
        s.n_y = 3;
        let b = bytes_of(&s).to_vec();
        assert_eq!(b.len(), 816);
        let back: Sample = from_bytes(&b).unwrap();
        assert_eq!(bytes_of(&back), &b[..]);
        assert!(from_bytes::<Sample>(&b[1..]).is_none());
        assert_eq!(node_from(&node_bytes(u128::MAX - 5)), Some(u128::MAX - 5));
    }
}
