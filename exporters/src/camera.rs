//! The camera that maps exported world coordinates (metres) onto source image pixels, so that a
//! reprojection can be computed from an export alone.

use std::io::{Read, Write};

use glam::{DVec2, DVec3, Quat, Vec2, Vec3};
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::math::{dquat, dvec3};

/// How the camera projects.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum Projection {
    /// Parallel projection: one pixel covers `metres_per_pixel` in the image plane.
    Orthographic {
        /// Size of one pixel in world metres (> 0).
        metres_per_pixel: f64,
    },
    /// Pinhole (perspective) projection with square pixels.
    Pinhole {
        /// Focal length in pixels (> 0).
        focal_px: f64,
    },
}

/// A rigid transform: where the camera is and how it is turned.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    /// Position in the world, metres.
    pub position: Vec3,
    /// Rotation from camera axes to world axes (unit quaternion).
    pub rotation: Quat,
}

/// A camera in the glTF/Blender convention: it looks down its local −Z with +Y up and +X to the
/// right of the image. Pixels have x to the right and y down, origin at the top-left corner of
/// the image, and the principal point is the image centre `(width/2, height/2)`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Camera {
    /// Image width in pixels.
    pub image_width: u32,
    /// Image height in pixels.
    pub image_height: u32,
    /// Projection model.
    pub projection: Projection,
    /// Camera-to-world pose.
    pub world_from_camera: Pose,
    /// Near clipping distance, metres (> 0).
    pub znear: f64,
    /// Far clipping distance, metres (> `znear`).
    pub zfar: f64,
}

/// Why a camera is unusable, or its file unreadable.
#[derive(Debug, Error)]
pub enum CameraError {
    /// A field is out of range.
    #[error("invalid camera: {0}")]
    Invalid(String),
    /// The JSON could not be read or written.
    #[error("invalid camera.json")]
    Json(#[from] serde_json::Error),
    /// The file's `format`/`version` is not ours.
    #[error("not a gaitcap camera file: format `{format}` version {version}, expected `gaitcap.camera` version 1")]
    Format {
        /// The format found.
        format: String,
        /// The version found.
        version: u32,
    },
}

impl Camera {
    /// Checks sizes, projection parameters, clipping range and pose.
    ///
    /// # Errors
    /// [`CameraError::Invalid`] saying which field is wrong.
    pub fn validate(&self) -> Result<(), CameraError> {
        let bad = |msg: String| Err(CameraError::Invalid(msg));
        if self.image_width == 0 || self.image_height == 0 {
            return bad(format!(
                "image size {}×{} must be at least 1×1 pixel",
                self.image_width, self.image_height
            ));
        }
        match self.projection {
            Projection::Orthographic { metres_per_pixel }
                if !(metres_per_pixel.is_finite() && metres_per_pixel > 0.0) =>
            {
                return bad(format!(
                    "metres_per_pixel must be positive, got {metres_per_pixel}"
                ))
            }
            Projection::Pinhole { focal_px } if !(focal_px.is_finite() && focal_px > 0.0) => {
                return bad(format!("focal_px must be positive, got {focal_px}"))
            }
            _ => {}
        }
        if !(self.znear.is_finite()
            && self.zfar.is_finite()
            && self.znear > 0.0
            && self.zfar > self.znear)
        {
            return bad(format!(
                "clipping range must satisfy 0 < znear < zfar, got znear {} zfar {}",
                self.znear, self.zfar
            ));
        }
        let pose = &self.world_from_camera;
        if !pose.position.is_finite()
            || !pose.rotation.is_finite()
            || (pose.rotation.length() - 1.0).abs() > 1e-3
        {
            return bad(
                "world_from_camera needs a finite position and a unit rotation".to_string(),
            );
        }
        Ok(())
    }

    /// `world` (metres) in camera coordinates (camera looks down −Z).
    pub fn to_camera(&self, world: Vec3) -> Vec3 {
        let p = self.camera_coords(world);
        Vec3::new(p.x as f32, p.y as f32, p.z as f32)
    }

    /// Distance of `world` in front of the camera (positive when visible).
    pub fn depth(&self, world: Vec3) -> f64 {
        -self.camera_coords(world).z
    }

    /// Pixel position of `world` (x right, y down, origin top-left, principal point at the
    /// image centre). For a pinhole camera the result is meaningless when
    /// [`Camera::depth`] is not positive (the point is behind the camera).
    pub fn project(&self, world: Vec3) -> Vec2 {
        let p = self.camera_coords(world);
        let centre = DVec2::new(f64::from(self.image_width), f64::from(self.image_height)) * 0.5;
        let scale = match self.projection {
            Projection::Orthographic { metres_per_pixel } => 1.0 / metres_per_pixel,
            Projection::Pinhole { focal_px } => focal_px / -p.z,
        };
        let px = centre + DVec2::new(p.x, -p.y) * scale;
        Vec2::new(px.x as f32, px.y as f32)
    }

    /// Vertical field of view of a pinhole camera, radians: `2·atan(height / 2 / focal_px)`.
    pub fn yfov_rad(&self) -> Option<f64> {
        match self.projection {
            Projection::Pinhole { focal_px } => {
                Some(2.0 * (f64::from(self.image_height) * 0.5 / focal_px).atan())
            }
            Projection::Orthographic { .. } => None,
        }
    }

    /// Half width and half height of an orthographic view, metres.
    pub fn ortho_half_extent_m(&self) -> Option<(f64, f64)> {
        match self.projection {
            Projection::Orthographic { metres_per_pixel } => Some((
                f64::from(self.image_width) * 0.5 * metres_per_pixel,
                f64::from(self.image_height) * 0.5 * metres_per_pixel,
            )),
            Projection::Pinhole { .. } => None,
        }
    }

    fn camera_coords(&self, world: Vec3) -> DVec3 {
        let pose = &self.world_from_camera;
        dquat(pose.rotation).normalize().inverse() * (dvec3(world) - dvec3(pose.position))
    }
}

/// The contents of `camera.json`: the camera plus what is needed to line an export up with the
/// video (`first_frame`: source index of the first exported frame, e.g. the BVH's frame 1).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CameraFile {
    /// Always `"gaitcap.camera"`.
    pub format: String,
    /// Always 1.
    pub version: u32,
    /// Source video frame index of the first exported frame.
    pub first_frame: u32,
    /// Frames per second of the source video.
    pub fps: f64,
    /// The camera.
    #[serde(flatten)]
    pub camera: Camera,
}

impl CameraFile {
    /// Wraps `camera` with the timing of an export that starts at `first_frame`.
    pub fn new(camera: Camera, first_frame: u32, fps: f64) -> Self {
        CameraFile {
            format: "gaitcap.camera".to_string(),
            version: 1,
            first_frame,
            fps,
            camera,
        }
    }

    /// Writes pretty JSON.
    ///
    /// # Errors
    /// An invalid camera, or an I/O error while writing.
    pub fn write(&self, w: &mut impl Write) -> Result<(), CameraError> {
        self.camera.validate()?;
        serde_json::to_writer_pretty(&mut *w, self)?;
        w.write_all(b"\n").map_err(serde_json::Error::io)?;
        Ok(())
    }

    /// Reads and checks a camera file.
    ///
    /// # Errors
    /// Malformed JSON, a foreign format or version, or an invalid camera.
    pub fn read(r: impl Read) -> Result<Self, CameraError> {
        let file: CameraFile = serde_json::from_reader(r)?;
        if file.format != "gaitcap.camera" || file.version != 1 {
            return Err(CameraError::Format {
                format: file.format,
                version: file.version,
            });
        }
        file.camera.validate()?;
        Ok(file)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A camera 5 m in front of the walker's path (on +Z), looking back at the origin.
    pub(crate) fn side_camera(projection: Projection) -> Camera {
        Camera {
            image_width: 640,
            image_height: 360,
            projection,
            world_from_camera: Pose {
                position: Vec3::new(1.0, 1.0, 5.0),
                rotation: Quat::IDENTITY,
            },
            znear: 0.1,
            zfar: 100.0,
        }
    }

    #[test]
    fn orthographic_projection() {
        let cam = side_camera(Projection::Orthographic {
            metres_per_pixel: 0.01,
        });
        cam.validate().unwrap();
        assert_eq!(
            cam.project(Vec3::new(1.0, 1.0, 0.0)),
            Vec2::new(320.0, 180.0)
        );
        // 1 m right and 0.5 m up: 100 px right, 50 px up (y down).
        assert_eq!(
            cam.project(Vec3::new(2.0, 1.5, 0.0)),
            Vec2::new(420.0, 130.0)
        );
        assert_eq!(cam.depth(Vec3::new(1.0, 1.0, 0.0)), 5.0);
        assert_eq!(cam.ortho_half_extent_m(), Some((3.2, 1.8)));
    }

    #[test]
    fn pinhole_projection_and_rotation() {
        let mut cam = side_camera(Projection::Pinhole { focal_px: 500.0 });
        let p = cam.project(Vec3::new(2.0, 1.0, 0.0));
        assert!(
            (p - Vec2::new(320.0 + 100.0, 180.0)).length() < 1e-4,
            "{p:?}"
        );
        assert!((cam.yfov_rad().unwrap() - 2.0 * (180.0f64 / 500.0).atan()).abs() < 1e-12);
        // Turn the camera 90° left (about +Y): it now looks down world −X.
        cam.world_from_camera = Pose {
            position: Vec3::ZERO,
            rotation: Quat::from_rotation_y(std::f32::consts::FRAC_PI_2),
        };
        let p = cam.project(Vec3::new(-4.0, 0.0, -1.0));
        // World −Z is the camera's +X (right): 1 m at 4 m depth is 125 px right of centre.
        assert!(
            (p - Vec2::new(320.0 + 125.0, 180.0)).length() < 1e-3,
            "{p:?}"
        );
    }

    #[test]
    fn validation_and_file_roundtrip() {
        let mut cam = side_camera(Projection::Pinhole { focal_px: 500.0 });
        cam.zfar = 0.05;
        assert!(cam.validate().unwrap_err().to_string().contains("znear"));
        let cam = side_camera(Projection::Orthographic {
            metres_per_pixel: 0.004,
        });
        let file = CameraFile::new(cam, 12, 25.0);
        let mut buf = Vec::new();
        file.write(&mut buf).unwrap();
        let text = String::from_utf8(buf.clone()).unwrap();
        assert!(
            text.contains("\"first_frame\": 12") && text.contains("\"metres_per_pixel\": 0.004"),
            "{text}"
        );
        assert_eq!(CameraFile::read(&buf[..]).unwrap(), file);
        let foreign = text.replace("gaitcap.camera", "other");
        assert!(matches!(
            CameraFile::read(foreign.as_bytes()),
            Err(CameraError::Format { .. })
        ));
    }
}
