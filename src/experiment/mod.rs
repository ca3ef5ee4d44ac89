//! `uris experiment`: the paper's experiment (SPEC §5).

pub mod figures;
pub mod record;
pub mod stats;
pub mod table;
pub mod report;
