//! gaitcap: markerless capture of walking people from side-on video.
//!
//! The extraction core follows Wagg & Nixon, "Automated Markerless Extraction of Walking People Using Deformable
//! Contour Models", *Computer Animation and Virtual Worlds* 15(3-4):399-406, 2004. Data flows one way, each
//! stage a module that takes one plain type and hands on the next (`docs/design.md` in the repository):
//! frames ([`io`]) -> moving edges ([`preprocess`]) -> global motion ([`global`]) -> gait model ([`model`]) ->
//! contours ([`contour`]) -> the capture ([`mod@capture`]), then rig ([`rig`]), retargeting ([`retarget`]) and
//! the exporters ([`exporters`]). Angles and sides are defined in [`body::angles`] and [`body::side`].
//!
//! The entry point is [`capture()`]: a frame folder or video in, the [`Capture`](capture::Capture) out; the
//! command line, and the Python and Blender shells, run it. Errors are one [`Error`], whose
//! [`ErrorKind`] tells bad input from no walker from output that cannot be written.
//!
//! ```
//! let frames = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("samples/synth-plain");
//! let walk = gaitcap::capture(&frames, &gaitcap::CaptureOptions::default())?;
//! assert_eq!(walk.subject.direction, gaitcap::body::Direction::LeftToRight);
//! # Ok::<(), gaitcap::Error>(())
//! ```
//!
//! Features: `cli` (default) builds the `gaitcap` command (clap, indicatif) and the HTML report (plotters);
//! depend on gaitcap with `default-features = false` for the library alone.

pub mod analysis;
pub mod body;
pub mod capture;
#[cfg(feature = "cli")]
pub mod cli;
pub mod config;
pub mod contour;
pub mod error;
pub mod global;
pub mod io;
pub mod model;
pub mod output;
pub mod pipeline;
pub mod preprocess;
pub mod report;
pub mod retarget;
pub mod rig;
pub mod synth;

pub use error::{Error, ErrorKind};
pub use gaitcap_exporters as exporters;
pub use pipeline::{capture, capture_with, CaptureOptions};

/// This gaitcap's version (the crate version), as the files it writes name it.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
