//! The gait-lab tables beside `capture.json`: `cycles.csv`, `spatiotemporal.csv` and `summary.csv`
//! (`docs/capture-format.md`).
//!
//! **In:** a [`Capture`] (its [`Tables`], [`crate::analysis::cycles`]). **Out:** the three files in a folder,
//! each written atomically.

use std::path::{Path, PathBuf};

use crate::analysis::cycles::{cycles_csv, spatiotemporal_csv, summary_csv, Tables};
use crate::capture::Capture;
use crate::output::{write_bytes_atomic, OutputError};

/// The file names, in the order written.
pub const TABLE_FILES: [&str; 3] = ["cycles.csv", "spatiotemporal.csv", "summary.csv"];

/// Writes the tables of `capture` into `dir`; returns their paths.
///
/// # Errors
/// A file that cannot be written.
pub fn write_tables(dir: &Path, capture: &Capture) -> Result<Vec<PathBuf>, OutputError> {
    let t = Tables::of(capture);
    let texts = [
        cycles_csv(&t.cycles),
        spatiotemporal_csv(&t.cycles, &t.params),
        summary_csv(&t.summary),
    ];
    let mut out = Vec::new();
    for (name, text) in TABLE_FILES.iter().zip(texts) {
        let path = dir.join(name);
        write_bytes_atomic(&path, text.as_bytes())?;
        out.push(path);
    }
    Ok(out)
}
