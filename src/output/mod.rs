//! Writing results: files and folders written atomically, never overwriting without `--force` (`atomic.rs`, whose
//! items are re-exported here), and the exports of a rigged capture in BVH, glTF, USD and the files beside them
//! ([`export`]), FBX through Blender's exporter ([`fbx`]).

mod atomic;
pub mod export;
pub mod fbx;

pub use atomic::*;
