//! A minimal little-endian encoding for the controller's state (used for FMU state
//! serialization by the FMI face, which wraps it in its own framing).

/// Appends values to a byte buffer.
#[derive(Default, Debug)]
pub struct Enc {
    pub bytes: Vec<u8>,
}

impl Enc {
    pub fn u8(&mut self, v: u8) {
        self.bytes.push(v);
    }
    pub fn bool(&mut self, v: bool) {
        self.bytes.push(u8::from(v));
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
    pub fn usize(&mut self, v: usize) {
        self.u64(v as u64);
    }
    pub fn f64s(&mut self, v: &[f64]) {
        self.usize(v.len());
        for &x in v {
            self.f64(x);
        }
    }
    pub fn bools(&mut self, v: &[bool]) {
        self.usize(v.len());
        self.bytes.extend(v.iter().map(|&b| u8::from(b)));
    }
    pub fn raw(&mut self, v: &[u8]) {
        self.bytes.extend_from_slice(v);
    }
}

/// Why bytes are not a controller state (or a configuration) that [`Enc`] wrote; the text of
/// each is the message the FMU face logs.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StateError {
    /// Fewer bytes left than the next value needs.
    #[error("controller state truncated: needed {needed} more bytes, {left} left")]
    Truncated { needed: usize, left: usize },
    /// A length prefix larger than the bytes left.
    #[error("controller state truncated: sequence of {0} items")]
    Sequence(usize),
    /// A boolean byte other than 0 or 1.
    #[error("controller state corrupt: boolean byte {0}")]
    Boolean(u8),
    /// The named part of the controller's state is out of its range.
    #[error("controller state corrupt: {0}")]
    Corrupt(&'static str),
    /// A learner's table of another size than the learner's.
    #[error(
        "controller state corrupt: table {}×{} where {}×{} was expected",
        .found.0, .found.1, .expected.0, .expected.1
    )]
    TableShape {
        found: (usize, usize),
        expected: (usize, usize),
    },
    /// A table's entries that do not make a table.
    #[error("{0}")]
    Table(String),
    /// The decoded configuration does not make a controller.
    #[error("controller state corrupt: {0}")]
    Controller(crate::controller::ConfigError),
    /// A configuration value out of its domain, or what the configuration's bytes are not.
    #[error("configuration state corrupt: {0}")]
    Config(String),
}

/// Reads values written by [`Enc`]; every read checks the remaining length.
#[derive(Debug)]
pub struct Dec<'a> {
    data: &'a [u8],
}

impl<'a> Dec<'a> {
    #[must_use]
    pub fn new(data: &'a [u8]) -> Self {
        Self { data }
    }
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }
    pub fn take(&mut self, n: usize) -> Result<&'a [u8], StateError> {
        if self.data.len() < n {
            return Err(StateError::Truncated {
                needed: n,
                left: self.data.len(),
            });
        }
        let (head, tail) = self.data.split_at(n);
        self.data = tail;
        Ok(head)
    }
    fn array<const N: usize>(&mut self) -> Result<[u8; N], StateError> {
        let mut a = [0u8; N];
        a.copy_from_slice(self.take(N)?);
        Ok(a)
    }
    pub fn u8(&mut self) -> Result<u8, StateError> {
        Ok(self.take(1)?[0])
    }
    pub fn bool(&mut self) -> Result<bool, StateError> {
        match self.u8()? {
            0 => Ok(false),
            1 => Ok(true),
            b => Err(StateError::Boolean(b)),
        }
    }
    pub fn u64(&mut self) -> Result<u64, StateError> {
        Ok(u64::from_le_bytes(self.array()?))
    }
    pub fn u128(&mut self) -> Result<u128, StateError> {
        Ok(u128::from_le_bytes(self.array()?))
    }
    pub fn f64(&mut self) -> Result<f64, StateError> {
        Ok(f64::from_le_bytes(self.array()?))
    }
    pub fn usize(&mut self) -> Result<usize, StateError> {
        usize::try_from(self.u64()?).map_err(|_| StateError::Corrupt("length"))
    }
    /// A length prefix for `elem`-byte items, checked against the bytes left.
    fn len(&mut self, elem: usize) -> Result<usize, StateError> {
        let n = self.usize()?;
        if n.checked_mul(elem)
            .filter(|&b| b <= self.data.len())
            .is_none()
        {
            return Err(StateError::Sequence(n));
        }
        Ok(n)
    }
    pub fn f64s(&mut self) -> Result<Vec<f64>, StateError> {
        let n = self.len(8)?;
        (0..n).map(|_| self.f64()).collect()
    }
    pub fn bools(&mut self) -> Result<Vec<bool>, StateError> {
        let n = self.len(1)?;
        (0..n).map(|_| self.bool()).collect()
    }
    pub fn array32(&mut self) -> Result<[u8; 32], StateError> {
        self.array()
    }
}
