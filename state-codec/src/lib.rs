//! The little-endian byte format of serialized model states: [`Writer`] appends values,
//! [`Reader`] reads them back and checks every length, [`DecodeError`] says why bytes are not
//! what was written.
//!
//! One codec for every state in the workspace: the FMI glue's framing (`fmi2::state`), the
//! vehicle face's payload, the controller's own state and configuration (`fmu-controller`), and
//! the frames of the master's isolation workers. It has no dependencies, so the pure model
//! libraries can use it without depending on the FMI glue.
//!
//! The format: integers and `f64` as their little-endian bytes, a `bool` as one byte (0 or 1),
//! a sequence ([`Writer::f64s`], [`Writer::bools`], [`Writer::str`], [`Writer::raw`]) as its
//! length (`u64`) followed by its items; [`Writer::fixed`] writes bytes without a length.

//!
//! It also holds [`Short`], the form every crate of the workspace gives a number in a message
//! (the bottom crate, so that the models, the FMI glue and the master print numbers alike).

#![forbid(unsafe_code)]

use std::fmt;

/// A number as a message shows it: Rust's shortest round-trip form, in scientific notation when
/// it is very large or very small (`1e300`, `-1.5e-300`, not 300 digits), as is for the rest
/// (`0.25`, `-7`, `NaN`, `inf`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Short(pub f64);

impl fmt::Display for Short {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let v = self.0;
        let a = v.abs();
        if v.is_finite() && v != 0.0 && !(1e-4..1e9).contains(&a) {
            write!(f, "{v:e}")
        } else {
            write!(f, "{v}")
        }
    }
}

/// Appends values to a byte buffer.
#[derive(Default, Debug)]
pub struct Writer {
    pub bytes: Vec<u8>,
}

impl Writer {
    pub fn u8(&mut self, v: u8) {
        self.bytes.push(v);
    }
    pub fn bool(&mut self, v: bool) {
        self.bytes.push(u8::from(v));
    }
    pub fn u32(&mut self, v: u32) {
        self.bytes.extend_from_slice(&v.to_le_bytes());
    }
    pub fn i32(&mut self, v: i32) {
        self.bytes.extend_from_slice(&v.to_le_bytes());
    }
    pub fn u64(&mut self, v: u64) {
        self.bytes.extend_from_slice(&v.to_le_bytes());
    }
    pub fn u128(&mut self, v: u128) {
        self.bytes.extend_from_slice(&v.to_le_bytes());
    }
    pub fn f64(&mut self, v: f64) {
        self.bytes.extend_from_slice(&v.to_le_bytes());
    }
    /// A `usize` as a `u64`.
    pub fn usize(&mut self, v: usize) {
        self.u64(v as u64);
    }
    /// A length, then the numbers.
    pub fn f64s(&mut self, v: &[f64]) {
        self.usize(v.len());
        for &x in v {
            self.f64(x);
        }
    }
    /// A length, then one byte per boolean.
    pub fn bools(&mut self, v: &[bool]) {
        self.usize(v.len());
        self.bytes.extend(v.iter().map(|&b| u8::from(b)));
    }
    /// A length, then the UTF-8 bytes.
    pub fn str(&mut self, s: &str) {
        self.raw(s.as_bytes());
    }
    /// A length, then the bytes.
    pub fn raw(&mut self, b: &[u8]) {
        self.usize(b.len());
        self.bytes.extend_from_slice(b);
    }
    /// The bytes without a length (a magic number, a key of fixed size): the reader knows how
    /// many to read ([`Reader::fixed`], [`Reader::array`]).
    pub fn fixed(&mut self, b: &[u8]) {
        self.bytes.extend_from_slice(b);
    }
}

/// Why bytes are not what a [`Writer`] wrote. The message names what was read (the
/// subject given to [`Reader::with_subject`], "serialized state" by default).
#[derive(Debug, Clone, PartialEq)]
pub struct DecodeError {
    /// What was being read, e.g. "serialized state" or "controller state".
    pub subject: &'static str,
    pub kind: DecodeErrorKind,
}

/// What was wrong with the bytes.
#[derive(Debug, Clone, PartialEq)]
pub enum DecodeErrorKind {
    /// Fewer bytes left than the next value needs.
    Truncated { needed: usize, left: usize },
    /// A length prefix larger than the bytes left.
    Sequence(usize),
    /// A length that does not fit a `usize`.
    Length,
    /// A boolean byte other than 0 or 1.
    Boolean(u8),
    /// A string that is not UTF-8.
    Utf8,
    /// A number that must be finite ([`Reader::finite_f64`]), named.
    NotFinite { what: &'static str, value: f64 },
}

impl fmt::Display for DecodeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let s = self.subject;
        match self.kind {
            DecodeErrorKind::Truncated { needed, left } => {
                write!(f, "{s} truncated: needed {needed} more bytes, {left} left")
            }
            DecodeErrorKind::Sequence(n) => write!(f, "{s} truncated: sequence of {n} items"),
            DecodeErrorKind::Length => write!(f, "{s} corrupt: length"),
            DecodeErrorKind::Boolean(b) => write!(f, "{s} corrupt: boolean byte {b}"),
            DecodeErrorKind::Utf8 => write!(f, "{s} corrupt: string"),
            DecodeErrorKind::NotFinite { what, value } => {
                write!(f, "{s} corrupt: {what} is {value}")
            }
        }
    }
}

impl std::error::Error for DecodeError {}

/// Reads values written by [`Writer`]; every read checks the remaining length.
#[derive(Debug)]
pub struct Reader<'a> {
    data: &'a [u8],
    subject: &'static str,
}

impl<'a> Reader<'a> {
    /// A reader whose errors speak of a "serialized state".
    #[must_use]
    pub fn new(data: &'a [u8]) -> Self {
        Self::with_subject(data, "serialized state")
    }
    /// A reader whose errors name `subject` (e.g. "controller state").
    #[must_use]
    pub fn with_subject(data: &'a [u8], subject: &'static str) -> Self {
        Self { data, subject }
    }
    /// The bytes not read yet.
    #[must_use]
    pub fn remaining(&self) -> usize {
        self.data.len()
    }
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }
    /// An error of this reader's subject.
    #[must_use]
    pub fn error(&self, kind: DecodeErrorKind) -> DecodeError {
        DecodeError {
            subject: self.subject,
            kind,
        }
    }
    /// The next `n` bytes (written by [`Writer::fixed`]).
    pub fn fixed(&mut self, n: usize) -> Result<&'a [u8], DecodeError> {
        if self.data.len() < n {
            return Err(self.error(DecodeErrorKind::Truncated {
                needed: n,
                left: self.data.len(),
            }));
        }
        let (head, tail) = self.data.split_at(n);
        self.data = tail;
        Ok(head)
    }
    /// The next `N` bytes as an array.
    pub fn array<const N: usize>(&mut self) -> Result<[u8; N], DecodeError> {
        let mut a = [0u8; N];
        a.copy_from_slice(self.fixed(N)?);
        Ok(a)
    }
    pub fn u8(&mut self) -> Result<u8, DecodeError> {
        Ok(self.fixed(1)?[0])
    }
    pub fn bool(&mut self) -> Result<bool, DecodeError> {
        match self.u8()? {
            0 => Ok(false),
            1 => Ok(true),
            b => Err(self.error(DecodeErrorKind::Boolean(b))),
        }
    }
    pub fn u32(&mut self) -> Result<u32, DecodeError> {
        Ok(u32::from_le_bytes(self.array()?))
    }
    pub fn i32(&mut self) -> Result<i32, DecodeError> {
        Ok(i32::from_le_bytes(self.array()?))
    }
    pub fn u64(&mut self) -> Result<u64, DecodeError> {
        Ok(u64::from_le_bytes(self.array()?))
    }
    pub fn u128(&mut self) -> Result<u128, DecodeError> {
        Ok(u128::from_le_bytes(self.array()?))
    }
    pub fn f64(&mut self) -> Result<f64, DecodeError> {
        Ok(f64::from_le_bytes(self.array()?))
    }
    /// A number that must be finite (a state never holds NaN or an infinity); `what` names it
    /// in the error.
    pub fn finite_f64(&mut self, what: &'static str) -> Result<f64, DecodeError> {
        let value = self.f64()?;
        if value.is_finite() {
            Ok(value)
        } else {
            Err(self.error(DecodeErrorKind::NotFinite { what, value }))
        }
    }
    /// A `u64` that must fit a `usize`.
    pub fn usize(&mut self) -> Result<usize, DecodeError> {
        let n = self.u64()?;
        usize::try_from(n).map_err(|_| self.error(DecodeErrorKind::Length))
    }
    /// A length prefix for `elem`-byte items, checked against the bytes left.
    fn len(&mut self, elem: usize) -> Result<usize, DecodeError> {
        let n = self.usize()?;
        if n.checked_mul(elem)
            .filter(|&b| b <= self.data.len())
            .is_none()
        {
            return Err(self.error(DecodeErrorKind::Sequence(n)));
        }
        Ok(n)
    }
    pub fn f64s(&mut self) -> Result<Vec<f64>, DecodeError> {
        let n = self.len(8)?;
        (0..n).map(|_| self.f64()).collect()
    }
    pub fn bools(&mut self) -> Result<Vec<bool>, DecodeError> {
        let n = self.len(1)?;
        (0..n).map(|_| self.bool()).collect()
    }
    pub fn str(&mut self) -> Result<String, DecodeError> {
        let n = self.len(1)?;
        let bytes = self.fixed(n)?.to_vec();
        String::from_utf8(bytes).map_err(|_| self.error(DecodeErrorKind::Utf8))
    }
    /// Bytes written by [`Writer::raw`].
    pub fn raw(&mut self) -> Result<&'a [u8], DecodeError> {
        let n = self.len(1)?;
        self.fixed(n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn short_numbers() {
        for (v, want) in [
            (1e300, "1e300"),
            (-1e308, "-1e308"),
            (1e-300, "1e-300"),
            (0.25, "0.25"),
            (-7.0, "-7"),
            (0.0, "0"),
            (123_456_789.0, "123456789"),
            (1.5e9, "1.5e9"),
            (0.00005, "5e-5"),
            (f64::NAN, "NaN"),
            (f64::INFINITY, "inf"),
        ] {
            assert_eq!(Short(v).to_string(), want);
        }
    }

    #[test]
    fn round_trip_and_layout() {
        let mut w = Writer::default();
        w.u8(7);
        w.bool(true);
        w.u32(0x0102_0304);
        w.i32(-2);
        w.u64(5);
        w.u128(1 << 70);
        w.f64(1.5);
        w.usize(3);
        w.f64s(&[0.25]);
        w.bools(&[true, false]);
        w.str("é");
        w.raw(&[9]);
        w.fixed(b"AB");
        assert_eq!(&w.bytes[2..6], &[4, 3, 2, 1], "little-endian");
        assert_eq!(
            w.bytes.len(),
            1 + 1 + 4 + 4 + 8 + 16 + 8 + 8 + 16 + 10 + 10 + 9 + 2
        );
        let mut r = Reader::new(&w.bytes);
        assert_eq!(r.u8().unwrap(), 7);
        assert!(r.bool().unwrap());
        assert_eq!(r.u32().unwrap(), 0x0102_0304);
        assert_eq!(r.i32().unwrap(), -2);
        assert_eq!(r.u64().unwrap(), 5);
        assert_eq!(r.u128().unwrap(), 1 << 70);
        assert_eq!(r.finite_f64("x").unwrap(), 1.5);
        assert_eq!(r.usize().unwrap(), 3);
        assert_eq!(r.f64s().unwrap(), [0.25]);
        assert_eq!(r.bools().unwrap(), [true, false]);
        assert_eq!(r.str().unwrap(), "é");
        assert_eq!(r.raw().unwrap(), [9]);
        assert_eq!(r.array::<2>().unwrap(), *b"AB");
        assert!(r.is_empty());
    }

    #[test]
    fn errors_name_the_subject() {
        let e = Reader::new(&[1, 2]).u32().unwrap_err();
        assert_eq!(
            e.to_string(),
            "serialized state truncated: needed 4 more bytes, 2 left"
        );
        let e = Reader::with_subject(&[2], "controller state")
            .bool()
            .unwrap_err();
        assert_eq!(e.to_string(), "controller state corrupt: boolean byte 2");
        let mut w = Writer::default();
        w.u64(u64::MAX);
        let e = Reader::new(&w.bytes).f64s().unwrap_err();
        assert!(matches!(e.kind, DecodeErrorKind::Sequence(_)), "{e}");
        let mut w = Writer::default();
        w.f64(f64::NAN);
        let e = Reader::new(&w.bytes).finite_f64("time").unwrap_err();
        assert_eq!(e.to_string(), "serialized state corrupt: time is NaN");
    }
}
