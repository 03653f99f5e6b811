//! A folder of PNG/JPEG frames, in natural numeric order, decoded in parallel batches.

use std::cmp::Ordering;
use std::path::{Path, PathBuf};

use image::{DynamicImage, ImageReader, Limits};
use rayon::prelude::*;

use super::{check_size, lower_ext, shown, Frame, InputConfig, IoError, SequenceInfo, DEFAULT_FPS};
use super::{IMAGE_EXTENSIONS, MAX_FRAME_PIXELS, MAX_FRAME_SIDE};
use crate::io::plane::Plane;

/// Frames decoded per parallel batch: enough to keep two cores busy, small enough to bound memory.
const BATCH: usize = 16;

/// Compares names the way people number frames: digit runs by value, so `frame2` < `frame10`.
pub fn natural_cmp(a: &str, b: &str) -> Ordering {
    let (mut a, mut b) = (a.as_bytes(), b.as_bytes());
    loop {
        match (a.first(), b.first()) {
            (None, None) => return Ordering::Equal,
            (None, Some(_)) => return Ordering::Less,
            (Some(_), None) => return Ordering::Greater,
            (Some(x), Some(y)) if x.is_ascii_digit() && y.is_ascii_digit() => {
                let na = a.iter().take_while(|c| c.is_ascii_digit()).count();
                let nb = b.iter().take_while(|c| c.is_ascii_digit()).count();
                let (da, db) = (&a[..na], &b[..nb]);
                // Compare by value: strip leading zeros, then longer is larger, then lexically.
                let ta = &da[da.iter().take_while(|&&c| c == b'0').count()..];
                let tb = &db[db.iter().take_while(|&&c| c == b'0').count()..];
                let ord = ta
                    .len()
                    .cmp(&tb.len())
                    .then_with(|| ta.cmp(tb))
                    .then(na.cmp(&nb));
                if ord != Ordering::Equal {
                    return ord;
                }
                a = &a[na..];
                b = &b[nb..];
            }
            (Some(x), Some(y)) => {
                let ord = x.cmp(y);
                if ord != Ordering::Equal {
                    return ord;
                }
                a = &a[1..];
                b = &b[1..];
            }
        }
    }
}

/// Lists the frame images of `dir` in natural order.
///
/// A folder with no images but a `frames/` subfolder (as written by `gaitcap synth`) is listed from there.
///
/// # Errors
/// If the folder cannot be read, is empty, or holds no PNG/JPEG files.
pub fn list_frames(dir: &Path) -> Result<Vec<PathBuf>, IoError> {
    let entries = std::fs::read_dir(dir).map_err(|source| IoError::Read {
        path: shown(dir),
        source,
    })?;
    let mut frames = Vec::new();
    let mut others = Vec::new();
    for entry in entries {
        let entry = entry.map_err(|source| IoError::Read {
            path: shown(dir),
            source,
        })?;
        let path = entry.path();
        if path.is_dir() {
            others.push(path);
            continue;
        }
        match lower_ext(&path) {
            Some(ext) if IMAGE_EXTENSIONS.contains(&ext.as_str()) => frames.push(path),
            _ => others.push(path),
        }
    }
    if frames.is_empty() {
        let sub = dir.join("frames");
        if sub.is_dir() {
            return list_frames(&sub);
        }
        if others.is_empty() {
            return Err(IoError::EmptyFolder { path: shown(dir) });
        }
        others.sort();
        return Err(IoError::NoImages {
            path: shown(dir),
            found: others.len(),
            example: others[0]
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default(),
        });
    }
    frames.sort_by(|a, b| {
        let na = a
            .file_name()
            .map(|n| n.to_string_lossy())
            .unwrap_or_default();
        let nb = b
            .file_name()
            .map(|n| n.to_string_lossy())
            .unwrap_or_default();
        natural_cmp(&na, &nb)
    });
    Ok(frames)
}

fn decode(path: &Path) -> Result<DynamicImage, IoError> {
    let bad = |reason: String| IoError::Decode {
        path: shown(path),
        reason,
    };
    let len = std::fs::metadata(path)
        .map_err(|source| IoError::Read {
            path: shown(path),
            source,
        })?
        .len();
    if len == 0 {
        return Err(bad("the file is empty (0 bytes)".into()));
    }
    let mut reader = ImageReader::open(path)
        .map_err(|source| IoError::Read {
            path: shown(path),
            source,
        })?
        .with_guessed_format()
        .map_err(|source| IoError::Read {
            path: shown(path),
            source,
        })?;
    if !has_image_magic(path) {
        return Err(bad("not a PNG or JPEG file (unrecognised content)".into()));
    }
    if file_head(path).starts_with(JPEG_MAGIC) {
        let bytes = std::fs::read(path).map_err(|source| IoError::Read {
            path: shown(path),
            source,
        })?;
        jpeg_complete(&bytes).map_err(bad)?;
    }
    let mut limits = Limits::default();
    limits.max_image_width = Some(MAX_FRAME_SIDE);
    limits.max_image_height = Some(MAX_FRAME_SIDE);
    limits.max_alloc = Some(MAX_FRAME_PIXELS * 4);
    reader.limits(limits);
    reader.decode().map_err(|e| bad(e.to_string()))
}

/// Decodes a JPEG frame straight to its luma (the Y channel, BT.601), skipping the chroma conversion that
/// a gray-only capture does not need: about twice as fast as decoding to RGB and converting. `Ok(None)`
/// when the file is not a JPEG (the general decoder then takes it, with its own messages).
fn decode_jpeg_luma(path: &Path) -> Result<Option<Plane<u8>>, IoError> {
    use zune_jpeg::zune_core::{
        bytestream::ZCursor, colorspace::ColorSpace, options::DecoderOptions,
    };
    let bytes = std::fs::read(path).map_err(|source| IoError::Read {
        path: shown(path),
        source,
    })?;
    if !bytes.starts_with(JPEG_MAGIC) {
        return Ok(None);
    }
    let bad = |reason: String| IoError::Decode {
        path: shown(path),
        reason,
    };
    jpeg_complete(&bytes).map_err(bad)?;
    let options = DecoderOptions::default()
        .jpeg_set_out_colorspace(ColorSpace::Luma)
        .set_max_width(MAX_FRAME_SIDE as usize)
        .set_max_height(MAX_FRAME_SIDE as usize);
    let mut decoder = zune_jpeg::JpegDecoder::new_with_options(ZCursor::new(&bytes), options);
    decoder.decode_headers().map_err(|e| bad(e.to_string()))?;
    let (w, h) = decoder
        .dimensions()
        .ok_or_else(|| bad("no image size in the JPEG header".into()))?;
    check_size(path, w as u32, h as u32)?;
    let pixels = decoder.decode().map_err(|e| bad(e.to_string()))?;
    if pixels.len() != w * h {
        return Err(bad(format!(
            "decoded {} bytes for a {w}x{h} gray frame",
            pixels.len()
        )));
    }
    Ok(Some(Plane::from_vec(w, h, pixels)))
}

/// Refuses a JPEG cut short: the decoders (zune-jpeg, also behind `image`) fill a truncated scan with grey
/// and report success, which would hand the pipeline a half-grey frame. A complete file has its
/// end-of-image marker `FF D9` after the start of its last scan `FF DA` (inside scan data an `FF` byte is
/// always followed by `00` or a restart marker, so neither pair can appear there; an embedded thumbnail's
/// markers come before the main image's scan).
fn jpeg_complete(bytes: &[u8]) -> Result<(), String> {
    let last = |marker: u8| bytes.windows(2).rposition(|w| w == [0xFF, marker]);
    match (last(0xDA), last(0xD9)) {
        (None, _) => Err("the JPEG has no image data (no start-of-scan marker)".into()),
        (Some(scan), Some(end)) if end > scan => Ok(()),
        _ => {
            Err("the JPEG is truncated: its image data stops before the end-of-image marker".into())
        }
    }
}

/// Whether the file starts like a PNG or a JPEG (the extension alone proves nothing).
fn has_image_magic(path: &Path) -> bool {
    const PNG: &[u8] = b"\x89PNG\r\n\x1a\n";
    let head = file_head(path);
    head.starts_with(PNG) || head.starts_with(JPEG_MAGIC)
}

/// First bytes of a JPEG file.
const JPEG_MAGIC: &[u8] = b"\xFF\xD8\xFF";

/// The first 8 bytes of a file (fewer if it is shorter or unreadable).
fn file_head(path: &Path) -> Vec<u8> {
    let mut head = [0u8; 8];
    let n = std::fs::File::open(path)
        .and_then(|mut f| std::io::Read::read(&mut f, &mut head))
        .unwrap_or(0);
    head[..n].to_vec()
}

fn header_size(path: &Path) -> Result<(u32, u32), IoError> {
    let reader = ImageReader::open(path)
        .and_then(ImageReader::with_guessed_format)
        .map_err(|source| IoError::Read {
            path: shown(path),
            source,
        })?;
    reader.into_dimensions().map_err(|e| IoError::Decode {
        path: shown(path),
        reason: e.to_string(),
    })
}

/// Streams a frame folder: decodes [`BATCH`] frames at a time in parallel, hands them out in order.
pub struct ImageDirStream {
    info: SequenceInfo,
    paths: Vec<PathBuf>,
    next: usize,
    ready: std::collections::VecDeque<Result<Frame, IoError>>,
    width: u32,
    height: u32,
    keep_colour: bool,
    failed: bool,
}

impl ImageDirStream {
    /// Lists `dir` and reads the first frame's size.
    ///
    /// # Errors
    /// If the folder holds no frames or the first frame's header cannot be read.
    pub fn open(dir: &Path, config: &InputConfig) -> Result<Self, IoError> {
        let paths = list_frames(dir)?;
        if std::fs::metadata(&paths[0]).map(|m| m.len()).unwrap_or(0) == 0 {
            return Err(IoError::Decode {
                path: shown(&paths[0]),
                reason: "the file is empty (0 bytes)".into(),
            });
        }
        let (width, height) = header_size(&paths[0])?;
        check_size(&paths[0], width, height)?;
        let info = SequenceInfo {
            width: width as usize,
            height: height as usize,
            fps: config.fps.unwrap_or(DEFAULT_FPS),
            frames: paths.len(),
            source: paths[0].parent().unwrap_or(dir).to_path_buf(),
        };
        Ok(Self {
            info,
            paths,
            next: 0,
            ready: std::collections::VecDeque::new(),
            width,
            height,
            keep_colour: config.keep_colour,
            failed: false,
        })
    }

    /// Size, rate and length.
    pub fn info(&self) -> &SequenceInfo {
        &self.info
    }

    /// The frame files, in order.
    pub fn paths(&self) -> &[PathBuf] {
        &self.paths
    }

    fn decode_frame(&self, index: usize) -> Result<Frame, IoError> {
        let path = &self.paths[index];
        if !self.keep_colour {
            if let Some(gray) = decode_jpeg_luma(path)? {
                let (w, h) = (gray.width() as u32, gray.height() as u32);
                if (w, h) != (self.width, self.height) {
                    return Err(IoError::SizeMismatch {
                        path: shown(path),
                        found_w: w,
                        found_h: h,
                        first: shown(&self.paths[0]),
                        width: self.width,
                        height: self.height,
                    });
                }
                return Ok(Frame {
                    index,
                    gray,
                    colour: None,
                });
            }
        }
        let img = decode(path)?;
        if img.width() != self.width || img.height() != self.height {
            return Err(IoError::SizeMismatch {
                path: shown(path),
                found_w: img.width(),
                found_h: img.height(),
                first: shown(&self.paths[0]),
                width: self.width,
                height: self.height,
            });
        }
        let (w, h) = (self.width as usize, self.height as usize);
        let gray = Plane::from_vec(w, h, img.to_luma8().into_raw());
        let colour = self.keep_colour.then(|| {
            let rgb = img.to_rgb8().into_raw();
            Plane::from_vec(
                w,
                h,
                rgb.chunks_exact(3).map(|p| [p[0], p[1], p[2]]).collect(),
            )
        });
        Ok(Frame {
            index,
            gray,
            colour,
        })
    }
}

impl Iterator for ImageDirStream {
    type Item = Result<Frame, IoError>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.failed {
            return None;
        }
        if self.ready.is_empty() && self.next < self.paths.len() {
            let end = (self.next + BATCH).min(self.paths.len());
            let batch: Vec<_> = (self.next..end)
                .into_par_iter()
                .map(|i| self.decode_frame(i))
                .collect();
            self.ready.extend(batch);
            self.next = end;
        }
        let item = self.ready.pop_front()?;
        if item.is_err() {
            self.failed = true;
        }
        Some(item)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn natural_order_sorts_numbers_by_value() {
        let mut v = vec![
            "frame10.png",
            "frame2.png",
            "frame1.png",
            "frame02.png",
            "a.png",
        ];
        v.sort_by(|a, b| natural_cmp(a, b));
        assert_eq!(
            v,
            [
                "a.png",
                "frame1.png",
                "frame2.png",
                "frame02.png",
                "frame10.png"
            ]
        );
        assert_eq!(natural_cmp("000009", "000010"), Ordering::Less);
    }
}
