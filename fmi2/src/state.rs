//! The byte format of model payloads of serialized FMU states: the workspace's one
//! little-endian codec, [`state_codec`], re-exported (the pure model libraries use it directly,
//! without this crate), and the checksum that ends a serialized state.

pub use state_codec::{DecodeError, DecodeErrorKind, Reader, Writer};

/// FNV-1a (64 bit) of `bytes`: the checksum that ends a serialized FMU state, so that a
/// changed byte anywhere is found before any field is read. (It detects corruption; it is
/// not a defence against a state crafted on purpose, which the field checks are for.)
#[must_use]
pub fn checksum(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}
