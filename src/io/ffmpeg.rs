//! Video input through the `ffmpeg` and `ffprobe` executables (Debian package `ffmpeg`).
//!
//! `ffprobe` gives size and frame rate; `ffmpeg` decodes and pipes raw gray (or RGB) frames on stdout, which are
//! read one at a time, so only the frames asked for are ever held.

use std::io::Read;
use std::path::Path;
use std::process::{Child, ChildStdout, Command, Stdio};

use serde::Deserialize;

use super::{check_size, shown, Frame, InputConfig, IoError, SequenceInfo};
use crate::io::plane::Plane;
use crate::io::working::Reduction;

/// What ffprobe says of a video's first video stream.
#[derive(Clone, Debug, PartialEq)]
pub struct VideoInfo {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Frames per second (average rate, else nominal rate).
    pub fps: f64,
    /// Frame count if the container states it.
    pub frames: Option<usize>,
    /// How the luma plane can be taken as gray without a full-frame conversion.
    pub luma: Luma,
}

/// What a video's first plane is, for a reduced decode that takes it as gray directly (`extractplanes`,
/// about free) instead of converting every full-size frame (which costs as much as decoding it).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Luma {
    /// Y'CbCr in limited range (16-235): taken and expanded to 0-255 after the reduction, as ffmpeg's own
    /// conversion to gray expands it.
    Limited,
    /// Y'CbCr in full range (`yuvj*` or `color_range=pc`): taken as it is.
    Full,
    /// Not Y'CbCr (RGB, gray, palette): converted.
    Other,
}

fn luma(pix_fmt: Option<&str>, range: Option<&str>) -> Luma {
    match pix_fmt {
        Some(f) if f.starts_with("yuvj") => Luma::Full,
        Some(f) if f.starts_with("yuv") || f.starts_with("nv") => {
            if range == Some("pc") {
                Luma::Full
            } else {
                Luma::Limited
            }
        }
        _ => Luma::Other,
    }
}

#[derive(Deserialize)]
struct Probe {
    #[serde(default)]
    streams: Vec<ProbeStream>,
}

#[derive(Deserialize)]
struct ProbeStream {
    width: Option<u32>,
    height: Option<u32>,
    avg_frame_rate: Option<String>,
    r_frame_rate: Option<String>,
    nb_frames: Option<String>,
    pix_fmt: Option<String>,
    color_range: Option<String>,
}

fn rate(text: Option<&str>) -> Option<f64> {
    let text = text?;
    let (n, d) = text.split_once('/').unwrap_or((text, "1"));
    let (n, d): (f64, f64) = (n.parse().ok()?, d.parse().ok()?);
    let r = n / d;
    (r.is_finite() && r > 0.0).then_some(r)
}

fn spawn_error(path: &Path, program: &str, e: &std::io::Error) -> IoError {
    if e.kind() == std::io::ErrorKind::NotFound {
        IoError::FfmpegMissing {
            path: shown(path),
            program: program.into(),
        }
    } else {
        IoError::Video {
            path: shown(path),
            reason: format!("cannot run {program}: {e}"),
        }
    }
}

fn last_lines(text: &str) -> String {
    let lines: Vec<&str> = text.lines().filter(|l| !l.trim().is_empty()).collect();
    let tail = &lines[lines.len().saturating_sub(3)..];
    if tail.is_empty() {
        "no video stream could be decoded".into()
    } else {
        tail.join("; ")
    }
}

/// Asks ffprobe for a video's size, rate and length.
///
/// # Errors
/// If ffprobe is missing, cannot open the file, or finds no video stream.
pub fn probe_video(path: &Path) -> Result<VideoInfo, IoError> {
    let out = Command::new("ffprobe")
        .args([
            "-v",
            "error",
            "-select_streams",
            "v:0",
            "-show_entries",
            "stream=width,height,avg_frame_rate,r_frame_rate,nb_frames,pix_fmt,color_range",
            "-of",
            "json",
        ])
        .arg(path)
        .stdin(Stdio::null())
        .output()
        .map_err(|e| spawn_error(path, "ffprobe", &e))?;
    let video_error = |reason: String| IoError::Video {
        path: shown(path),
        reason,
    };
    if !out.status.success() {
        return Err(video_error(last_lines(&String::from_utf8_lossy(
            &out.stderr,
        ))));
    }
    let probe: Probe = serde_json::from_slice(&out.stdout)
        .map_err(|e| video_error(format!("unexpected ffprobe output: {e}")))?;
    let s = probe
        .streams
        .into_iter()
        .next()
        .ok_or_else(|| video_error("the file has no video stream".into()))?;
    let (width, height) = match (s.width, s.height) {
        (Some(w), Some(h)) if w > 0 && h > 0 => (w, h),
        _ => return Err(video_error("the video stream has no frame size".into())),
    };
    let fps = rate(s.avg_frame_rate.as_deref())
        .or_else(|| rate(s.r_frame_rate.as_deref()))
        .ok_or_else(|| video_error("the video stream has no frame rate; give --fps".into()))?;
    Ok(VideoInfo {
        width,
        height,
        fps,
        frames: s.nb_frames.and_then(|n| n.parse().ok()),
        luma: luma(s.pix_fmt.as_deref(), s.color_range.as_deref()),
    })
}

/// Frames piped from a running ffmpeg.
pub struct VideoStream {
    info: SequenceInfo,
    child: Option<Child>,
    stdout: Option<ChildStdout>,
    stderr: Option<std::thread::JoinHandle<String>>,
    keep_colour: bool,
    index: usize,
    done: bool,
    /// Buffer of [`Self::skip_frame`].
    scratch: Vec<u8>,
}

impl VideoStream {
    /// Probes `path` and starts ffmpeg decoding it.
    ///
    /// # Errors
    /// If ffmpeg/ffprobe is missing, the video cannot be opened, or its frames exceed the size limit.
    pub fn open(path: &Path, config: &InputConfig) -> Result<Self, IoError> {
        Self::open_reduced(path, config, None)
    }

    /// [`Self::open`], with ffmpeg cropping and reducing each frame to gray at `reduction` inside the
    /// decoder, so full-resolution frames never leave it; [`Self::info`] then gives the reduced size.
    ///
    /// # Errors
    /// As [`Self::open`]; a reduction is gray only.
    pub fn open_reduced(
        path: &Path,
        config: &InputConfig,
        reduction: Option<&Reduction>,
    ) -> Result<Self, IoError> {
        let probe = probe_video(path)?;
        check_size(path, probe.width, probe.height)?;
        let pix_fmt = if config.keep_colour { "rgb24" } else { "gray" };
        let mut command = Command::new("ffmpeg");
        command.args(["-nostdin", "-v", "error", "-i"]).arg(path);
        let (mut width, mut height) = (probe.width as usize, probe.height as usize);
        if let Some(r) = reduction {
            if config.keep_colour {
                return Err(IoError::Video {
                    path: shown(path),
                    reason: "a reduced decode is gray only".into(),
                });
            }
            // The luma plane taken as it is, so the crop is not held to the chroma grid and no full-size
            // frame is converted; limited range expanded on the reduced frame, as `-pix_fmt gray` would.
            let filter = match probe.luma {
                Luma::Limited => format!(
                    "extractplanes=y,{},lut=c0='clip((val-16)*255/219,0,255)'",
                    r.ffmpeg_filter()
                ),
                Luma::Full => format!("extractplanes=y,{}", r.ffmpeg_filter()),
                Luma::Other => format!("format=gray,{}", r.ffmpeg_filter()),
            };
            command.args(["-vf", &filter]);
            (width, height) = r.output_size();
        }
        let mut child = command
            .args(["-map", "0:v:0", "-f", "rawvideo", "-pix_fmt", pix_fmt, "-"])
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|e| spawn_error(path, "ffmpeg", &e))?;
        let stdout = child.stdout.take();
        let mut err_pipe = child.stderr.take();
        let stderr = std::thread::spawn(move || {
            let mut s = String::new();
            if let Some(p) = err_pipe.as_mut() {
                let _ = p.read_to_string(&mut s);
            }
            s
        });
        Ok(Self {
            info: SequenceInfo {
                width,
                height,
                fps: config.fps.unwrap_or(probe.fps),
                frames: probe.frames.unwrap_or(0),
                source: path.to_path_buf(),
            },
            child: Some(child),
            stdout,
            stderr: Some(stderr),
            keep_colour: config.keep_colour,
            index: 0,
            done: false,
            scratch: Vec::new(),
        })
    }

    /// Size, rate and length (length as the container states it; 0 when unknown).
    pub fn info(&self) -> &SequenceInfo {
        &self.info
    }

    /// Passes over the next frame without converting it (for readers that want only some frames); `None`
    /// at the end of the video, as [`Iterator::next`].
    pub fn skip_frame(&mut self) -> Option<Result<(), IoError>> {
        let channels = if self.keep_colour { 3 } else { 1 };
        let mut buf = std::mem::take(&mut self.scratch);
        buf.resize(self.info.width * self.info.height * channels, 0);
        let r = self.read_frame(&mut buf);
        self.scratch = buf;
        r
    }

    /// Fills `buf` with the next frame's bytes and counts it; `None` at the end of the video (a partial last
    /// frame is dropped, as ffmpeg only writes whole frames), an error if reading fails or ffmpeg failed.
    fn read_frame(&mut self, buf: &mut [u8]) -> Option<Result<(), IoError>> {
        if self.done {
            return None;
        }
        let read = match self.stdout.as_mut() {
            Some(out) => out.read_exact(buf),
            None => Err(std::io::ErrorKind::UnexpectedEof.into()),
        };
        match read {
            Ok(()) => {
                self.index += 1;
                Some(Ok(()))
            }
            Err(e) if e.kind() == std::io::ErrorKind::UnexpectedEof => self.finish().err().map(Err),
            Err(e) => {
                self.done = true;
                Some(Err(IoError::Read {
                    path: shown(&self.info.source),
                    source: e,
                }))
            }
        }
    }

    fn finish(&mut self) -> Result<(), IoError> {
        self.done = true;
        drop(self.stdout.take());
        let status = self.child.take().map(|mut c| c.wait());
        let stderr = self
            .stderr
            .take()
            .and_then(|h| h.join().ok())
            .unwrap_or_default();
        let ok = matches!(status, Some(Ok(s)) if s.success());
        if !ok || self.index == 0 {
            return Err(IoError::Video {
                path: shown(&self.info.source),
                reason: last_lines(&stderr),
            });
        }
        Ok(())
    }
}

impl Iterator for VideoStream {
    type Item = Result<Frame, IoError>;

    fn next(&mut self) -> Option<Self::Item> {
        let (w, h) = (self.info.width, self.info.height);
        let channels = if self.keep_colour { 3 } else { 1 };
        let mut buf = vec![0u8; w * h * channels];
        if let Err(e) = self.read_frame(&mut buf)? {
            return Some(Err(e));
        }
        let index = self.index - 1;
        let frame = if self.keep_colour {
            let rgb: Vec<[u8; 3]> = buf.chunks_exact(3).map(|p| [p[0], p[1], p[2]]).collect();
            // ITU-R BT.601 luma, the weights ffmpeg's own rgb24 -> gray conversion uses.
            let gray = rgb
                .iter()
                .map(|p| {
                    let y = 299 * u32::from(p[0]) + 587 * u32::from(p[1]) + 114 * u32::from(p[2]);
                    ((y + 500) / 1000) as u8
                })
                .collect();
            Frame {
                index,
                gray: Plane::from_vec(w, h, gray),
                colour: Some(Plane::from_vec(w, h, rgb)),
            }
        } else {
            Frame {
                index,
                gray: Plane::from_vec(w, h, buf),
                colour: None,
            }
        };
        Some(Ok(frame))
    }
}

impl Drop for VideoStream {
    fn drop(&mut self) {
        if let Some(mut c) = self.child.take() {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_rates_parse_as_ffprobe_writes_them() {
        assert_eq!(rate(Some("30/1")), Some(30.0));
        assert!((rate(Some("30000/1001")).unwrap() - 29.97).abs() < 0.01);
        assert_eq!(rate(Some("0/0")), None);
        assert_eq!(rate(Some("25")), Some(25.0));
        assert_eq!(rate(None), None);
    }

    #[test]
    fn luma_ranges_follow_the_pixel_format() {
        assert_eq!(luma(Some("yuv420p"), None), Luma::Limited);
        assert_eq!(luma(Some("yuv420p"), Some("tv")), Luma::Limited);
        assert_eq!(luma(Some("yuv420p"), Some("pc")), Luma::Full);
        assert_eq!(luma(Some("yuvj420p"), None), Luma::Full);
        assert_eq!(luma(Some("rgb24"), None), Luma::Other);
        assert_eq!(luma(None, None), Luma::Other);
    }
}
