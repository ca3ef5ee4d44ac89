//! The address of a recorded value, shared by [`crate::record`] and [`crate::section`] (so that
//! neither imports the other's back); re-exported as [`crate::record::Probe`].

/// Where a recorded or summarised value lives: component and position in its sample buffer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Probe {
    pub component: usize,
    pub slot: usize,
}
