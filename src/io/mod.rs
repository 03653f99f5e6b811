//! Frame input: a folder of PNG/JPEG frames or a video decoded by the `ffmpeg` executable.
//!
//! In: a path (folder or video file) and an [`InputConfig`]. Out: a [`Sequence`] of gray `u8` frames (and colour
//! frames when asked), or a [`FrameStream`] that yields them one at a time. Frames in a folder are taken in
//! natural numeric order (`frame2` before `frame10`) and must all have the same size. Every error names the
//! file and the problem.

pub mod plane;
pub mod working;

mod ffmpeg;
mod image_dir;

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use thiserror::Error;

pub use ffmpeg::{probe_video, Luma, VideoInfo};
pub use image_dir::{list_frames, natural_cmp};

use crate::io::plane::Plane;
use crate::io::working::Reduction;

/// Image file extensions read from a frame folder (lower case).
pub const IMAGE_EXTENSIONS: &[&str] = &["png", "jpg", "jpeg"];
/// Video file extensions decoded through ffmpeg (lower case).
pub const VIDEO_EXTENSIONS: &[&str] = &["mp4", "avi", "mov", "mkv", "webm"];
/// Largest accepted frame side in pixels (8K UHD is 7680 wide); larger frames are refused, not decoded.
pub const MAX_FRAME_SIDE: u32 = 8192;
/// Largest accepted frame area in pixels (about 8K UHD, 7680 x 4320 = 33.2 Mpx, with margin).
pub const MAX_FRAME_PIXELS: u64 = 40_000_000;

/// How to read the input.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct InputConfig {
    /// Frame rate to use. `None`: the video's own (from ffprobe), or [`DEFAULT_FPS`] for a frame folder.
    pub fps: Option<f64>,
    /// Also keep RGB colour frames (for overlays); gray only by default, which is all extraction needs.
    pub keep_colour: bool,
}

/// Frame rate assumed for a folder of frames when `--fps` is not given (`docs/conventions.md`).
pub const DEFAULT_FPS: f64 = 25.0;

/// Size, rate and length of a sequence.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SequenceInfo {
    /// Frame width in pixels.
    pub width: usize,
    /// Frame height in pixels.
    pub height: usize,
    /// Frames per second.
    pub fps: f64,
    /// Number of frames.
    pub frames: usize,
    /// Where the frames came from.
    pub source: PathBuf,
}

/// A decoded sequence: gray frames, and colour frames when asked for.
#[derive(Clone, Debug, PartialEq)]
pub struct Sequence {
    /// Size, rate and length.
    pub info: SequenceInfo,
    /// Gray (luma) frames.
    pub gray: Vec<Plane<u8>>,
    /// RGB frames, present when [`InputConfig::keep_colour`] was set.
    pub colour: Option<Vec<Plane<[u8; 3]>>>,
}

/// One decoded frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    /// Frame index, 0-based.
    pub index: usize,
    /// Gray (luma) pixels.
    pub gray: Plane<u8>,
    /// RGB pixels when colour was asked for.
    pub colour: Option<Plane<[u8; 3]>>,
}

/// A problem with the input.
#[derive(Debug, Error)]
pub enum IoError {
    /// The path does not exist.
    #[error("{path}: no such file or folder")]
    NotFound {
        /// The path given.
        path: String,
    },
    /// A folder with nothing in it.
    #[error(
        "{path}: the folder is empty\n\nhint: give a folder of PNG or JPEG frames, or a video file"
    )]
    EmptyFolder {
        /// The folder.
        path: String,
    },
    /// A folder with files, none of them frames.
    #[error("{path}: no PNG or JPEG frames in the folder (found {found} other files, e.g. `{example}`)\n\nhint: frames must end in .png, .jpg or .jpeg")]
    NoImages {
        /// The folder.
        path: String,
        /// How many other files it holds.
        found: usize,
        /// One of them.
        example: String,
    },
    /// A file that is neither a frame image nor a supported video.
    #[error("{path}: unsupported file type `.{ext}`\n\nhint: give a folder of .png/.jpg frames or a video (.mp4, .avi, .mov, .mkv, .webm)")]
    UnsupportedExtension {
        /// The file.
        path: String,
        /// Its extension.
        ext: String,
    },
    /// A file or folder that cannot be read.
    #[error("{path}: cannot read")]
    Read {
        /// The file.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// An image that does not decode (corrupt, truncated, empty, or not really an image).
    #[error("{path}: cannot decode image: {reason}")]
    Decode {
        /// The file.
        path: String,
        /// What the decoder said.
        reason: String,
    },
    /// A frame of another size than the first one.
    #[error("{path}: frame is {found_w}x{found_h} but `{first}` is {width}x{height}; all frames must have the same size")]
    SizeMismatch {
        /// The frame that differs.
        path: String,
        /// Its width.
        found_w: u32,
        /// Its height.
        found_h: u32,
        /// The first frame.
        first: String,
        /// The first frame's width.
        width: u32,
        /// The first frame's height.
        height: u32,
    },
    /// Frames larger than the documented limit.
    #[error("{path}: frame is {width}x{height}, larger than gaitcap's limit of {MAX_FRAME_SIDE} px a side and {MAX_FRAME_PIXELS} px in all\n\nhint: downscale the video first, e.g. `ffmpeg -i IN -vf scale=1920:-2 OUT.mp4`")]
    TooLarge {
        /// The file.
        path: String,
        /// Width.
        width: u32,
        /// Height.
        height: u32,
    },
    /// The `ffmpeg`/`ffprobe` executables are not installed.
    #[error("{path}: reading video needs the `{program}` executable, which was not found on PATH\n\nhint: install it with `sudo apt-get install ffmpeg` (Debian/Ubuntu), `brew install ffmpeg` (macOS), or extract the video to PNG frames and give the folder")]
    FfmpegMissing {
        /// The video.
        path: String,
        /// `ffmpeg` or `ffprobe`.
        program: String,
    },
    /// ffmpeg/ffprobe could not open or decode the video.
    #[error("{path}: ffmpeg cannot read this video: {reason}")]
    Video {
        /// The video.
        path: String,
        /// What ffmpeg said.
        reason: String,
    },
    /// A frame rate that is not a positive number.
    #[error("invalid frame rate {0}: it must be a positive number of frames per second")]
    BadFps(f64),
}

/// Shows a path for messages (lossy for non-UTF-8 bytes, never panics).
pub(crate) fn shown(path: &Path) -> String {
    path.display().to_string()
}

/// Checks frame dimensions against the documented limits.
pub(crate) fn check_size(path: &Path, width: u32, height: u32) -> Result<(), IoError> {
    if width == 0
        || height == 0
        || width > MAX_FRAME_SIDE
        || height > MAX_FRAME_SIDE
        || u64::from(width) * u64::from(height) > MAX_FRAME_PIXELS
    {
        return Err(IoError::TooLarge {
            path: shown(path),
            width,
            height,
        });
    }
    Ok(())
}

fn lower_ext(path: &Path) -> Option<String> {
    path.extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
}

/// A stream of frames from a folder or a video, decoded on demand.
pub enum FrameStream {
    /// Frames from a folder of images.
    Images(image_dir::ImageDirStream),
    /// Frames piped from ffmpeg.
    Video(ffmpeg::VideoStream),
}

impl FrameStream {
    /// Opens `path` (a frame folder or a video) for streaming.
    ///
    /// A folder that holds no images but a `frames/` subfolder (the layout `gaitcap synth` writes) is read from
    /// that subfolder.
    ///
    /// # Errors
    /// If the path is missing, unsupported, holds no frames, or its first frame cannot be read.
    pub fn open(path: &Path, config: &InputConfig) -> Result<Self, IoError> {
        if let Some(fps) = config.fps {
            if !(fps.is_finite() && fps > 0.0) {
                return Err(IoError::BadFps(fps));
            }
        }
        let meta = std::fs::metadata(path).map_err(|e| match e.kind() {
            std::io::ErrorKind::NotFound => IoError::NotFound { path: shown(path) },
            _ => IoError::Read {
                path: shown(path),
                source: e,
            },
        })?;
        if meta.is_dir() {
            let stream = image_dir::ImageDirStream::open(path, config)?;
            return Ok(Self::Images(stream));
        }
        match lower_ext(path) {
            Some(ext) if VIDEO_EXTENSIONS.contains(&ext.as_str()) => {
                Ok(Self::Video(ffmpeg::VideoStream::open(path, config)?))
            }
            Some(ext) if IMAGE_EXTENSIONS.contains(&ext.as_str()) => {
                Err(IoError::UnsupportedExtension {
                    path: shown(path),
                    ext: format!("{ext} (a single image; give the folder that holds the frames)"),
                })
            }
            ext => Err(IoError::UnsupportedExtension {
                path: shown(path),
                ext: ext.unwrap_or_default(),
            }),
        }
    }

    /// Size, rate and (expected) length of the stream.
    pub fn info(&self) -> &SequenceInfo {
        match self {
            Self::Images(s) => s.info(),
            Self::Video(s) => s.info(),
        }
    }
}

impl Iterator for FrameStream {
    type Item = Result<Frame, IoError>;

    fn next(&mut self) -> Option<Self::Item> {
        match self {
            Self::Images(s) => s.next(),
            Self::Video(s) => s.next(),
        }
    }
}

/// Reads a whole sequence into memory (gray frames; colour when asked).
///
/// # Errors
/// Any [`IoError`]: the first bad frame stops the read and is named.
pub fn open(path: &Path, config: &InputConfig) -> Result<Sequence, IoError> {
    read(FrameStream::open(path, config)?, path, config, None)
}

/// Size, rate and length of a frame folder or video, without decoding it all.
///
/// # Errors
/// As [`FrameStream::open`].
pub fn probe(path: &Path, config: &InputConfig) -> Result<SequenceInfo, IoError> {
    Ok(FrameStream::open(path, config)?.info().clone())
}

/// Reads a whole sequence cropped and reduced to `reduction` (gray only): a video is reduced by ffmpeg inside
/// the decoder, a frame folder frame by frame as it is read, so no full-resolution sequence is ever held.
///
/// # Errors
/// As [`open`]; a reduction that does not fit the frames is [`IoError::Video`].
pub fn open_reduced(
    path: &Path,
    config: &InputConfig,
    reduction: &Reduction,
) -> Result<Sequence, IoError> {
    let config = InputConfig {
        keep_colour: false,
        ..config.clone()
    };
    let stream = FrameStream::open(path, &config)?;
    let info = stream.info();
    if reduction.x0 + reduction.width > info.width || reduction.y0 + reduction.height > info.height
    {
        return Err(IoError::Video {
            path: shown(path),
            reason: format!(
                "the crop {}x{} at ({}, {}) does not fit the {}x{} frames",
                reduction.width,
                reduction.height,
                reduction.x0,
                reduction.y0,
                info.width,
                info.height
            ),
        });
    }
    match stream {
        FrameStream::Video(_) => read(
            FrameStream::Video(ffmpeg::VideoStream::open_reduced(
                path,
                &config,
                Some(reduction),
            )?),
            path,
            &config,
            None,
        ),
        images => read(images, path, &config, Some(reduction)),
    }
}

/// Collects a stream, reducing each gray frame as it arrives when `reduction` is given.
fn read(
    stream: FrameStream,
    path: &Path,
    config: &InputConfig,
    reduction: Option<&Reduction>,
) -> Result<Sequence, IoError> {
    let mut info = stream.info().clone();
    if let Some(r) = reduction {
        (info.width, info.height) = r.output_size();
    }
    let mut gray = Vec::with_capacity(info.frames);
    let mut colour = config.keep_colour.then(Vec::new);
    for frame in stream {
        let frame = frame?;
        gray.push(match reduction {
            Some(r) => r.apply(&frame.gray),
            None => frame.gray,
        });
        if let (Some(c), Some(f)) = (colour.as_mut(), frame.colour) {
            c.push(f);
        }
    }
    if gray.is_empty() {
        return Err(IoError::Video {
            path: shown(path),
            reason: "no frames could be decoded".into(),
        });
    }
    info.frames = gray.len();
    Ok(Sequence { info, gray, colour })
}
