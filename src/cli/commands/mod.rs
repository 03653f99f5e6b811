//! One module per subcommand (and `batch`, the batch side of `capture`).

pub mod batch;
pub mod bench;
pub mod capture;
pub mod eval;
pub mod export;
pub mod info;
pub mod overlay;
pub mod report;
pub mod retarget;
pub mod synth;
