//! The study runs its many episodes (the experiment, the ablation and the local sweep) on the
//! master's one runner, [`uris::pool`].

pub use uris::pool::{cores, map};
