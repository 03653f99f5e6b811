//! Writing results: files and folders written atomically, never overwriting without `--force` (`atomic.rs`, whose
//! items are re-exported here), and the exports of a rigged capture in BVH, glTF, USD and the files beside them
//! ([`export`]), FBX through Blender's exporter ([`fbx`]), the capture as a C3D trial ([`c3d`]) and the gait-lab
//! tables beside the capture ([`tables`]).

mod atomic;
pub mod c3d;
pub mod export;
pub mod fbx;
pub mod tables;

pub use atomic::*;
