//! gaitcap: markerless capture of walking people from side-on video.
//!
//! The extraction core follows Wagg & Nixon, "Automated Markerless Extraction of Walking People Using Deformable
//! Contour Models", *Computer Animation and Virtual Worlds* 15(3-4):399-406, 2004. Data flows one way, each
//! stage a module that takes one plain type and hands on the next (see `DESIGN.md`):
//! frames ([`io`]) -> moving edges -> global motion -> gait model ([`model`]) -> contours -> [`capture`],
//! then rig and exporters ([`exporters`]). Conventions for angles, units and the capture file are in
//! [`angles`] and [`capture`].

pub mod angles;
pub mod batch;
pub mod body;
pub mod capture;
pub mod cli;
pub mod contour;
pub mod eval;
pub mod eval_set;
pub mod events;
pub mod export;
pub mod global;
pub mod io;
pub mod model;
pub mod output;
pub mod pipeline;
pub mod plane;
pub mod preprocess;
pub mod report;
pub mod retarget;
pub mod rig;
pub mod synth;
#[cfg(test)]
mod test_walker;

pub use gaitcap_exporters as exporters;
