//! `gaitcap._gaitcap`: the extension module under the Python package `gaitcap` (python/gaitcap/).
//!
//! A thin shell over the library: `capture` runs [`gaitcap::capture()`] (the command line's pipeline) with the
//! GIL released, `load` reads a `capture.json`, and `Capture` hands its per-frame values to Python as flat
//! little-endian `float64` bytes that the package shapes into numpy arrays (their layout is documented on each
//! method and in `gaitcap/_gaitcap.pyi`). Exports go through [`gaitcap::output::export::write_all`], the
//! command line's writer. A library error becomes `gaitcap.CaptureError` (one subclass per
//! [`ErrorKind`]) with the library's message and its causes.

use std::path::PathBuf;

use gaitcap::analysis::{cycles, events};
use gaitcap::body::Leg;
use gaitcap::capture::{FrameRecord, LegJoints};
use gaitcap::output::export::{write_all, ExportConfig, Format, Units};
use gaitcap::output::Overwrite;
use gaitcap::pipeline::PipelineConfig;
use gaitcap::rig::{self, Arms, RigConfig};
use gaitcap::{CaptureOptions, Error, ErrorKind};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyBytes;

/// The error class of `gaitcap._errors` for a library error, raised with (message, kind, exit code): the
/// exit code is the one `gaitcap` on the command line ends with for the same failure.
fn to_py(e: &Error) -> PyErr {
    let (class, kind, code) = match e.kind() {
        ErrorKind::BadInput => ("BadInputError", "bad_input", 3),
        ErrorKind::NoWalker => ("NoWalkerError", "no_walker", 4),
        ErrorKind::Output => ("OutputError", "output", 5),
        ErrorKind::Other => ("CaptureError", "other", 1),
    };
    let mut message = e.to_string();
    let mut cause = std::error::Error::source(e);
    if cause.is_some() {
        message.push_str("\n\nCaused by:");
    }
    while let Some(c) = cause {
        message.push_str(&format!("\n  {c}"));
        cause = c.source();
    }
    let message = gaitcap::output::without_staging_names(&message);
    Python::attach(|py| {
        match py
            .import("gaitcap._errors")
            .and_then(|m| m.getattr(class))
            .and_then(|c| c.call1((message.clone(), kind, code)))
        {
            Ok(err) => PyErr::from_value(err),
            Err(import_failed) => import_failed,
        }
    })
}

/// A library error, boxed to cross back from the GIL-free closures (it is large).
fn boxed(e: impl Into<Error>) -> Box<Error> {
    Box::new(e.into())
}

/// `values` as little-endian `float64` bytes.
fn f64_bytes<'py>(py: Python<'py>, values: impl Iterator<Item = f64>) -> Bound<'py, PyBytes> {
    let bytes: Vec<u8> = values.flat_map(f64::to_le_bytes).collect();
    PyBytes::new(py, &bytes)
}

/// The joints of one leg in the order the package documents: hip, knee, ankle, heel, toe.
fn joint_list(j: &LegJoints) -> [[f64; 2]; 5] {
    [j.hip, j.knee, j.ankle, j.heel, j.toe]
}

/// Leg values of every frame, left leg first.
fn per_leg<'a, T: 'a>(
    frames: &'a [FrameRecord],
    f: impl FnMut(&'a gaitcap::capture::LegRecord) -> T + 'a,
) -> impl Iterator<Item = T> + 'a {
    frames
        .iter()
        .flat_map(move |r| [&r.legs.left, &r.legs.right])
        .map(f)
}

/// A capture, as `capture.json` holds it.
#[pyclass(module = "gaitcap._gaitcap", name = "Capture", frozen)]
struct Capture {
    inner: gaitcap::capture::Capture,
}

#[pymethods]
impl Capture {
    /// Source frame index of each captured frame (frames not fully in view are absent).
    fn frame_indices(&self) -> Vec<usize> {
        self.inner.per_frame.iter().map(|f| f.index).collect()
    }

    /// Sagittal angles, frames x legs (left, right) x joints (hip, knee, ankle), degrees.
    fn angles<'py>(&self, py: Python<'py>) -> Bound<'py, PyBytes> {
        let frames = &self.inner.per_frame;
        f64_bytes(
            py,
            per_leg(frames, |l| [l.hip_deg, l.knee_deg, l.ankle_deg]).flatten(),
        )
    }

    /// Confidence in [0, 1], frames x legs (left, right).
    fn confidence<'py>(&self, py: Python<'py>) -> Bound<'py, PyBytes> {
        f64_bytes(py, per_leg(&self.inner.per_frame, |l| l.confidence))
    }

    /// Joint positions, frames x legs x joints (hip, knee, ankle, heel, toe) x (x, y), pixels.
    fn joints_px<'py>(&self, py: Python<'py>) -> Bound<'py, PyBytes> {
        let frames = &self.inner.per_frame;
        f64_bytes(
            py,
            per_leg(frames, |l| joint_list(&l.joints_px))
                .flatten()
                .flatten(),
        )
    }

    /// Pelvis centre, frames x (x, y), pixels.
    fn pelvis_px<'py>(&self, py: Python<'py>) -> Bound<'py, PyBytes> {
        let frames = &self.inner.per_frame;
        f64_bytes(py, frames.iter().flat_map(|f| f.pelvis_px))
    }

    /// Pelvic axial rotation per frame (right hip forward positive), degrees.
    fn pelvis_rotation_deg<'py>(&self, py: Python<'py>) -> Bound<'py, PyBytes> {
        let frames = &self.inner.per_frame;
        f64_bytes(py, frames.iter().map(|f| f.pelvis_rotation_deg))
    }

    /// Gait events in time order as (frame, leg, kind): fractional source frame, `"left"`/`"right"`,
    /// `"heel_strike"`/`"toe_off"`.
    fn events(&self) -> Vec<(f64, &'static str, &'static str)> {
        events::detect(&self.inner)
            .into_iter()
            .map(|e| {
                let kind = match e.kind {
                    events::EventKind::HeelStrike => "heel_strike",
                    events::EventKind::ToeOff => "toe_off",
                };
                (e.frame, Leg::from(e.side).name(), kind)
            })
            .collect()
    }

    /// The normalised cycles (the rows of `cycles.csv`) as columns: leg names, cycle numbers, percents, and
    /// the bytes of hip_deg, knee_deg, ankle_deg, pelvis_rotation_deg.
    #[allow(clippy::type_complexity)]
    fn cycles<'py>(
        &self,
        py: Python<'py>,
    ) -> (
        Vec<&'static str>,
        Vec<usize>,
        Vec<usize>,
        Vec<Bound<'py, PyBytes>>,
    ) {
        let rows = cycles::of_capture(&self.inner);
        let column = |f: fn(&cycles::CycleRow) -> f64| f64_bytes(py, rows.iter().map(f));
        (
            rows.iter().map(|r| r.leg.name()).collect(),
            rows.iter().map(|r| r.cycle).collect(),
            rows.iter().map(|r| r.percent).collect(),
            vec![
                column(|r| r.hip_deg),
                column(|r| r.knee_deg),
                column(|r| r.ankle_deg),
                column(|r| r.pelvis_rotation_deg),
            ],
        )
    }

    /// Frames per second of the source.
    #[getter]
    fn fps(&self) -> f64 {
        self.inner.source.fps
    }

    /// One stride (heel strike to heel strike of the same foot), frames.
    #[getter]
    fn period_frames(&self) -> f64 {
        self.inner.subject.gait_period_frames
    }

    /// +1 walking towards +x (left to right on screen), -1 right to left.
    #[getter]
    fn direction(&self) -> i8 {
        i8::from(self.inner.subject.direction)
    }

    /// The walker's standing height, metres.
    #[getter]
    fn height_m(&self) -> f64 {
        self.inner.subject.height_m
    }

    /// The walker's standing height, pixels.
    #[getter]
    fn height_px(&self) -> f64 {
        self.inner.subject.height_px
    }

    /// Frames in the input, and the frame width and height in pixels.
    #[getter]
    fn source(&self) -> (usize, u32, u32) {
        let s = &self.inner.source;
        (s.frames, s.width, s.height)
    }

    /// What may be wrong with the capture, as sentences.
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.inner.extras.warnings.clone().unwrap_or_default()
    }

    /// The capture as `capture.json` text.
    fn to_json(&self) -> PyResult<String> {
        serde_json::to_string_pretty(&self.inner).map_err(|e| PyValueError::new_err(e.to_string()))
    }

    /// Writes the exports into `output` (created if missing), as `gaitcap export` does; returns the paths
    /// written.
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (output, formats, name, force, arms, in_place, loop_cycle, bvh_units))]
    fn export(
        &self,
        py: Python<'_>,
        output: PathBuf,
        formats: Vec<String>,
        name: String,
        force: bool,
        arms: &str,
        in_place: bool,
        loop_cycle: bool,
        bvh_units: &str,
    ) -> PyResult<Vec<PathBuf>> {
        let formats = formats
            .iter()
            .map(|f| named(f, "format", "bvh, gltf, glb, usd, fbx or c3d"))
            .collect::<PyResult<Vec<Format>>>()?;
        let rig_cfg = RigConfig {
            arms: named::<Arms>(arms, "arms", "rest or swing")?,
            in_place,
            loop_cycle,
            ..RigConfig::default()
        };
        let export = ExportConfig {
            formats,
            name,
            bvh_units: match bvh_units {
                "m" => Units::M,
                "cm" => Units::Cm,
                other => {
                    return Err(PyValueError::new_err(format!(
                        "unknown BVH unit `{other}`; use m or cm"
                    )))
                }
            },
            ..ExportConfig::default()
        };
        let overwrite = if force {
            Overwrite::Force
        } else {
            Overwrite::Refuse
        };
        let capture = &self.inner;
        py.detach(|| {
            let rig = rig::build(capture, &rig_cfg).map_err(boxed)?;
            write_all(&output, &rig, capture, &export, overwrite).map_err(boxed)
        })
        .map_err(|e| to_py(&e))
    }
}

/// A setting named as in the command line and the files (`"bvh"`, `"swing"`): its serde name.
fn named<T: serde::de::DeserializeOwned>(value: &str, what: &str, choices: &str) -> PyResult<T> {
    serde_json::from_value(serde_json::Value::String(value.to_ascii_lowercase()))
        .map_err(|_| PyValueError::new_err(format!("unknown {what} `{value}`; use {choices}")))
}

/// Captures the walker in a frame folder or video, as `gaitcap capture` does, with the GIL released.
/// `height_m` overrides the settings file's (default 1.75 m); `fps` `None` takes the video's own (25 for a
/// frame folder).
#[pyfunction]
#[pyo3(signature = (path, height_m=None, fps=None, config=None))]
fn capture(
    py: Python<'_>,
    path: PathBuf,
    height_m: Option<f64>,
    fps: Option<f64>,
    config: Option<PathBuf>,
) -> PyResult<Capture> {
    py.detach(|| {
        let mut settings = match &config {
            Some(file) => gaitcap::config::read(file).map_err(boxed)?,
            None => PipelineConfig::default(),
        };
        if let Some(h) = height_m {
            settings.height_m = h;
        }
        gaitcap::capture(&path, &CaptureOptions { settings, fps }).map_err(boxed)
    })
    .map(|inner| Capture { inner })
    .map_err(|e| to_py(&e))
}

/// Reads a `capture.json` (or a `truth.json`) written by gaitcap.
#[pyfunction]
fn load(py: Python<'_>, path: PathBuf) -> PyResult<Capture> {
    py.detach(|| gaitcap::capture::Capture::read(&path).map_err(boxed))
        .map(|inner| Capture { inner })
        .map_err(|e| to_py(&e))
}

/// The extension module.
#[pymodule]
fn _gaitcap(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", gaitcap::VERSION)?;
    m.add_class::<Capture>()?;
    m.add_function(wrap_pyfunction!(capture, m)?)?;
    m.add_function(wrap_pyfunction!(load, m)?)?;
    Ok(())
}
