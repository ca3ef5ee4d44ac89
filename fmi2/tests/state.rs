//! The payload byte format: round trip and every read checked against the remaining length.

use fmi2::state::{Reader, Writer};

#[test]
fn round_trip() {
    let mut w = Writer::default();
    w.f64(-0.0);
    w.u64(u64::MAX);
    w.u32(7);
    w.i32(-3);
    w.bool(true);
    w.f64s(&[1.5, f64::MIN_POSITIVE]);
    w.str("ä\"b");
    w.raw(&[1, 2, 3]);
    let mut r = Reader::new(&w.bytes);
    assert_eq!(r.f64().unwrap().to_bits(), (-0.0f64).to_bits());
    assert_eq!(r.u64().unwrap(), u64::MAX);
    assert_eq!(r.u32().unwrap(), 7);
    assert_eq!(r.i32().unwrap(), -3);
    assert!(r.bool().unwrap());
    assert_eq!(r.f64s().unwrap(), [1.5, f64::MIN_POSITIVE]);
    assert_eq!(r.str().unwrap(), "ä\"b");
    assert_eq!(r.raw().unwrap(), [1, 2, 3]);
    assert_eq!(r.remaining(), 0);
    assert!(r.u32().unwrap_err().to_string().contains("truncated"));
}

#[test]
fn corrupt_input_is_an_error_not_a_panic() {
    // A length prefix far beyond the data (and one that overflows when multiplied by 8).
    for n in [9u64, u64::MAX / 4, u64::MAX] {
        let mut w = Writer::default();
        w.u64(n);
        w.f64(1.0);
        assert!(Reader::new(&w.bytes).f64s().is_err(), "{n}");
        assert!(Reader::new(&w.bytes).str().is_err(), "{n}");
    }
    assert!(Reader::new(&[2])
        .bool()
        .unwrap_err()
        .to_string()
        .contains("boolean byte 2"));
    let mut w = Writer::default();
    w.raw(&[0xff, 0xfe]);
    assert!(Reader::new(&w.bytes)
        .str()
        .unwrap_err()
        .to_string()
        .contains("string"));
    assert!(Reader::new(&[1, 2, 3]).f64().is_err());
}
