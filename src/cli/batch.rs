//! Batch capture planning: which sequences a `gaitcap capture` batch holds, where each one's results go, which
//! share of them one machine takes, which are already done, and the machine-readable summary of a run.
//!
//! In: input paths (several sequences, or folders whose entries are sequences) and a parent output folder, or a
//! manifest file (CSV with a header, or JSON lines) with one row per sequence; optionally a [`Shard`].
//! Out: a list of [`Job`]s (input, output folder, optional height and frame rate), in a deterministic order, and
//! the summary of a run as CSV or JSON lines ([`write_summary`]).
//!
//! Running the jobs (threads, progress, the table) is the CLI's business (`src/cli/commands/batch.rs`); this
//! module does no extraction and starts no threads.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::str::FromStr;

use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::capture::GaitSummary;
use crate::capture::{Capture, CAPTURE_FORMAT};
use crate::io::{list_frames, natural_cmp, VIDEO_EXTENSIONS};
use crate::output::{write_bytes_atomic, OutputError, Overwrite};

/// Name of the capture file whose presence marks an output folder as done.
pub const CAPTURE_FILE: &str = "capture.json";

/// A problem planning a batch or writing its summary.
#[derive(Debug, Error)]
pub enum BatchError {
    /// A manifest, or a folder of sequences, cannot be read.
    #[error("cannot read {path}")]
    Read {
        /// The file or folder.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// A manifest whose type is not known from its name.
    #[error("{path}: unknown manifest type\n\nhint: a manifest is a `.csv` file with a header line (input,output,height_m,fps) or a `.jsonl` file with one JSON object per line")]
    ManifestType {
        /// The manifest.
        path: String,
    },
    /// A manifest line that is wrong; `line` is 1-based.
    #[error("{path}:{line}: {problem}")]
    Manifest {
        /// The manifest.
        path: String,
        /// The line, counting from 1.
        line: u64,
        /// What is wrong with it.
        problem: String,
    },
    /// A manifest without any sequence.
    #[error("{path}: the manifest lists no sequences")]
    EmptyManifest {
        /// The manifest.
        path: String,
    },
    /// A `--shard` value that is not `I/N` with 1 <= I <= N.
    #[error("`{0}` is not a shard: write I/N with 1 <= I <= N, e.g. `--shard 2/8` for the second of eight")]
    Shard(String),
    /// The summary file cannot be written.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// The summary file's name ends neither in `.csv` nor `.jsonl`.
    #[error("{path}: unknown summary type\n\nhint: name the summary `*.csv` or `*.jsonl`")]
    SummaryType {
        /// The summary path.
        path: String,
    },
    /// The CSV writer failed (it writes to memory, so this is a bug or an unencodable value).
    #[error("cannot encode the summary {path}: {reason}")]
    Encode {
        /// The summary path.
        path: String,
        /// What the encoder said.
        reason: String,
    },
}

/// One sequence of a batch.
#[derive(Clone, Debug, PartialEq)]
pub struct Job {
    /// Short name for progress and the summary: the unique output folder name, or the manifest's input cell.
    pub name: String,
    /// The sequence: a frame folder or a video.
    pub input: PathBuf,
    /// Its own output folder (gets `capture.json`, the exports and the report).
    pub output: PathBuf,
    /// The walker's height in metres; `None`: the command's `--height-m`.
    pub height_m: Option<f64>,
    /// Frame rate; `None`: the command's `--fps`, else the input's own.
    pub fps: Option<f64>,
}

/// The share of a batch that one machine or process takes: every `count`-th job, starting at job `index`
/// (1-based), so shards `1/N` .. `N/N` together take every job exactly once and depend only on the job order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// Which share, 1..=count.
    pub index: usize,
    /// How many shares.
    pub count: usize,
}

impl FromStr for Shard {
    type Err = BatchError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let bad = || BatchError::Shard(s.to_string());
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let index: usize = i.trim().parse().map_err(|_| bad())?;
        let count: usize = n.trim().parse().map_err(|_| bad())?;
        if index == 0 || index > count {
            return Err(bad());
        }
        Ok(Self { index, count })
    }
}

impl Shard {
    /// Keeps this shard's jobs (round robin over the order given, so shards are balanced when similar jobs
    /// stand together).
    pub fn select<T>(&self, items: Vec<T>) -> Vec<T> {
        items
            .into_iter()
            .enumerate()
            .filter(|(k, _)| k % self.count == self.index - 1)
            .map(|(_, t)| t)
            .collect()
    }
}

/// Whether `dir` is a folder of sequences rather than a sequence itself: it holds no frames of its own (as
/// [`crate::io::list_frames`] reads them, including the `frames/` layout of `gaitcap synth`) but holds
/// sub-folders or videos. Files and folders whose names start with `.` are not looked at.
pub fn is_collection(dir: &Path) -> bool {
    dir.is_dir() && list_frames(dir).is_err() && !collection_entries(dir, None).0.is_empty()
}

/// The sequences in a folder of sequences, in natural name order, and the files passed over (neither
/// folders nor videos). `exclude` (the batch's output folder, when it lies inside) is left out.
fn collection_entries(dir: &Path, exclude: Option<&Path>) -> (Vec<PathBuf>, Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return (Vec::new(), Vec::new());
    };
    let exclude = exclude.and_then(|p| p.canonicalize().ok());
    let (mut seqs, mut other) = (Vec::new(), Vec::new());
    for entry in entries.flatten() {
        let path = entry.path();
        let name = entry.file_name().to_string_lossy().into_owned();
        if name.starts_with('.') {
            continue;
        }
        if exclude.is_some() && path.canonicalize().ok() == exclude {
            continue;
        }
        let video = path
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase())
            .is_some_and(|e| VIDEO_EXTENSIONS.contains(&e.as_str()));
        if path.is_dir() || video {
            seqs.push(path);
        } else {
            other.push(path);
        }
    }
    let by_name = |a: &PathBuf, b: &PathBuf| {
        natural_cmp(
            &a.file_name().unwrap_or_default().to_string_lossy(),
            &b.file_name().unwrap_or_default().to_string_lossy(),
        )
    };
    seqs.sort_by(by_name);
    other.sort_by(by_name);
    (seqs, other)
}

/// The jobs of a batch given as paths: each input is a sequence, or a folder of sequences (see
/// [`is_collection`]) that stands for its entries. Each sequence gets `out_root/NAME`, NAME being the
/// video's file stem or the folder's name, with `-2`, `-3`, ... added where names collide (compared
/// without case, for case-insensitive file systems), in input order. Also returns the files passed over
/// inside folders of sequences (neither folders nor videos).
pub fn jobs_from_inputs(inputs: &[PathBuf], out_root: &Path) -> (Vec<Job>, Vec<PathBuf>) {
    let mut sequences = Vec::new();
    let mut ignored = Vec::new();
    for input in inputs {
        if is_collection(input) {
            let (seqs, other) = collection_entries(input, Some(out_root));
            sequences.extend(seqs);
            ignored.extend(other);
        } else {
            sequences.push(input.clone());
        }
    }
    let mut taken: HashMap<String, usize> = HashMap::new();
    let jobs = sequences
        .into_iter()
        .map(|input| {
            let base = sequence_name(&input);
            let mut name = base.clone();
            let mut k = 1;
            while taken.contains_key(&name.to_lowercase()) {
                k += 1;
                name = format!("{base}-{k}");
            }
            taken.insert(name.to_lowercase(), k);
            Job {
                output: out_root.join(&name),
                name,
                input,
                height_m: None,
                fps: None,
            }
        })
        .collect();
    (jobs, ignored)
}

/// A sequence's own name: a file's stem, a folder's name (`.` and `..` resolved), else `sequence`.
fn sequence_name(input: &Path) -> String {
    let named = |p: &Path| {
        let n = if p.is_dir() {
            p.file_name()
        } else {
            p.file_stem()
        };
        n.map(|n| n.to_string_lossy().into_owned())
            .filter(|n| !n.is_empty() && !n.starts_with('.'))
    };
    named(input)
        .or_else(|| input.canonicalize().ok().as_deref().and_then(named))
        .unwrap_or_else(|| "sequence".into())
}

/// A manifest row: the keys of a JSON line, or the cells of a CSV row.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ManifestRow {
    input: String,
    output: String,
    #[serde(default)]
    height_m: Option<f64>,
    #[serde(default)]
    fps: Option<f64>,
}

/// Reads a manifest: `.csv` with a header line naming the columns `input`, `output` and optionally
/// `height_m` and `fps` (any order; empty cells of the optional columns fall back to the command's options),
/// or `.jsonl`/`.ndjson` with one object per line with the same keys (blank lines are skipped). Relative
/// paths are taken from the manifest's folder. Two rows with the same output are refused.
///
/// # Errors
/// A [`BatchError`] naming the manifest and the line: unreadable file, unknown type, missing or unknown
/// column or key, an empty input or output, a height or frame rate that is not a positive number, a
/// duplicated output, or no rows at all.
pub fn read_manifest(path: &Path) -> Result<Vec<Job>, BatchError> {
    let shown = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| BatchError::Read {
        path: shown.clone(),
        source,
    })?;
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    let rows = match ext.as_str() {
        "csv" => csv_rows(&text, &shown)?,
        "jsonl" | "ndjson" => json_rows(&text, &shown)?,
        _ => return Err(BatchError::ManifestType { path: shown }),
    };
    if rows.is_empty() {
        return Err(BatchError::EmptyManifest { path: shown });
    }
    let base = path.parent().unwrap_or(Path::new(""));
    let resolve = |p: &str| {
        let p = Path::new(p);
        if p.is_absolute() {
            p.to_path_buf()
        } else {
            base.join(p)
        }
    };
    let mut seen: HashMap<PathBuf, u64> = HashMap::new();
    let mut jobs = Vec::with_capacity(rows.len());
    for (line, row) in rows {
        let problem = |problem: String| BatchError::Manifest {
            path: shown.clone(),
            line,
            problem,
        };
        if row.input.trim().is_empty() {
            return Err(problem("`input` is empty".into()));
        }
        if row.output.trim().is_empty() {
            return Err(problem("`output` is empty".into()));
        }
        for (key, v) in [("height_m", row.height_m), ("fps", row.fps)] {
            if let Some(v) = v.filter(|v| !(v.is_finite() && *v > 0.0)) {
                return Err(problem(format!(
                    "`{key}` is {v}; it must be a positive number"
                )));
            }
        }
        let output = resolve(&row.output);
        if let Some(first) = seen.insert(output.clone(), line) {
            return Err(problem(format!(
                "output `{}` is also the output of line {first}; every sequence needs its own output folder",
                row.output
            )));
        }
        jobs.push(Job {
            name: row.input.clone(),
            input: resolve(&row.input),
            output,
            height_m: row.height_m,
            fps: row.fps,
        });
    }
    Ok(jobs)
}

/// CSV rows with their line numbers.
fn csv_rows(text: &str, shown: &str) -> Result<Vec<(u64, ManifestRow)>, BatchError> {
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let err = |line: u64, problem: String| BatchError::Manifest {
        path: shown.to_string(),
        line,
        problem,
    };
    let csv_err = |e: &csv::Error| {
        let line = e.position().map_or(1, csv::Position::line);
        let problem = match e.kind() {
            csv::ErrorKind::UnequalLengths {
                expected_len, len, ..
            } => format!("{len} fields, but the header has {expected_len}"),
            _ => e.to_string(),
        };
        err(line, problem)
    };
    let header = reader.headers().map_err(|e| csv_err(&e))?.clone();
    let mut column = HashMap::new();
    for (k, name) in header.iter().enumerate() {
        if !["input", "output", "height_m", "fps"].contains(&name) {
            return Err(err(
                1,
                format!("unknown column `{name}`; the columns are input, output, height_m and fps"),
            ));
        }
        if column.insert(name.to_string(), k).is_some() {
            return Err(err(1, format!("column `{name}` appears twice")));
        }
    }
    for required in ["input", "output"] {
        if !column.contains_key(required) {
            return Err(err(
                1,
                format!("the header has no `{required}` column (it reads `{}`); the first line must name the columns, e.g. `input,output,height_m`", header.iter().collect::<Vec<_>>().join(",")),
            ));
        }
    }
    let mut rows = Vec::new();
    for record in reader.records() {
        let record = record.map_err(|e| csv_err(&e))?;
        let line = record.position().map_or(0, csv::Position::line);
        let cell = |name: &str| {
            column
                .get(name)
                .and_then(|&k| record.get(k))
                .unwrap_or_default()
        };
        let number = |name: &str| -> Result<Option<f64>, BatchError> {
            let c = cell(name);
            if c.is_empty() {
                return Ok(None);
            }
            c.parse()
                .map(Some)
                .map_err(|_| err(line, format!("`{name}` is `{c}`, not a number")))
        };
        rows.push((
            line,
            ManifestRow {
                input: cell("input").to_string(),
                output: cell("output").to_string(),
                height_m: number("height_m")?,
                fps: number("fps")?,
            },
        ));
    }
    Ok(rows)
}

/// JSON-lines rows with their line numbers.
fn json_rows(text: &str, shown: &str) -> Result<Vec<(u64, ManifestRow)>, BatchError> {
    let mut rows = Vec::new();
    for (k, l) in text.lines().enumerate() {
        let line = k as u64 + 1;
        if l.trim().is_empty() {
            continue;
        }
        let row: ManifestRow = serde_json::from_str(l).map_err(|e| BatchError::Manifest {
            path: shown.to_string(),
            line,
            problem: format!("{e} (each line must be an object with keys input, output and optionally height_m, fps)"),
        })?;
        rows.push((line, row));
    }
    Ok(rows)
}

/// The capture already in `output`, when the folder holds a complete one: a readable `capture.json` of
/// format `gaitcap.capture` (a staged run renames the whole folder into place, so one is never half there).
pub fn finished_capture(output: &Path) -> Option<Capture> {
    Capture::read(&output.join(CAPTURE_FILE))
        .ok()
        .filter(|c| c.format == CAPTURE_FORMAT)
}

/// What happened to one sequence of a batch.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    /// Captured in this run.
    Ok,
    /// Its output already held a complete capture, which was kept (no `--force`).
    Skipped,
    /// The capture failed; the error says why.
    Failed,
}

impl Status {
    /// `ok`, `skipped` or `failed`.
    pub fn label(self) -> &'static str {
        match self {
            Self::Ok => "ok",
            Self::Skipped => "skipped",
            Self::Failed => "failed",
        }
    }
}

/// Gait parameters of a capture, as the summary reports them.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct SummaryNumbers {
    /// Frames in the input.
    pub frames: usize,
    /// Frames captured (walker fully in view).
    pub captured: usize,
    /// Gait period, seconds.
    pub period_s: f64,
    /// Cadence, steps per minute.
    pub cadence_steps_per_min: f64,
    /// Stride length, metres.
    pub stride_m: f64,
    /// Walking speed, metres per second.
    pub speed_m_per_s: f64,
}

impl SummaryNumbers {
    /// Reads the numbers from a capture (`source.frames`, `per_frame`, `extras.gait`).
    pub fn of(capture: &Capture) -> Self {
        let num = |f: fn(&GaitSummary) -> f64| capture.extras.gait.as_ref().map_or(f64::NAN, f);
        Self {
            frames: capture.source.frames,
            captured: capture.per_frame.len(),
            period_s: num(|g| g.period_s),
            cadence_steps_per_min: num(|g| g.cadence_steps_per_min),
            stride_m: num(|g| g.stride_m),
            speed_m_per_s: num(|g| g.speed_m_per_s),
        }
    }
}

/// One line of a batch summary; numbers are absent (empty in CSV, null in JSON) when there are none.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SummaryRow {
    /// The job's name.
    pub sequence: String,
    /// The input path.
    pub input: String,
    /// The output folder.
    pub output: String,
    /// ok, skipped or failed.
    pub status: Status,
    /// Frames in the input.
    pub frames: Option<usize>,
    /// Frames captured (walker fully in view).
    pub captured: Option<usize>,
    /// Gait period, seconds.
    pub period_s: Option<f64>,
    /// Cadence, steps per minute.
    pub cadence_steps_per_min: Option<f64>,
    /// Stride length, metres.
    pub stride_m: Option<f64>,
    /// Walking speed, metres per second.
    pub speed_m_per_s: Option<f64>,
    /// Wall time spent on it in this run, seconds, to the millisecond (0 when skipped).
    pub time_s: f64,
    /// Why it failed, on one line.
    pub error: Option<String>,
}

impl SummaryRow {
    /// A row for `job`, with the gait numbers of its capture when there is one.
    pub fn new(
        job: &Job,
        status: Status,
        gait: Option<&SummaryNumbers>,
        time_s: f64,
        error: Option<String>,
    ) -> Self {
        let finite = |f: fn(&SummaryNumbers) -> f64| gait.map(f).filter(|v| v.is_finite());
        Self {
            sequence: job.name.clone(),
            input: job.input.display().to_string(),
            output: job.output.display().to_string(),
            status,
            frames: gait.map(|g| g.frames),
            captured: gait.map(|g| g.captured),
            period_s: finite(|g| g.period_s),
            cadence_steps_per_min: finite(|g| g.cadence_steps_per_min),
            stride_m: finite(|g| g.stride_m),
            speed_m_per_s: finite(|g| g.speed_m_per_s),
            time_s: (time_s * 1000.0).round() / 1000.0,
            error,
        }
    }
}

/// The columns of a summary, in order (the CSV header; the keys of each JSON line).
pub const SUMMARY_COLUMNS: &[&str] = &[
    "sequence",
    "input",
    "output",
    "status",
    "frames",
    "captured",
    "period_s",
    "cadence_steps_per_min",
    "stride_m",
    "speed_m_per_s",
    "time_s",
    "error",
];

/// Checks, before any work, that a summary may be written to `path`: a `.csv` or `.jsonl` name, not an
/// existing file unless `overwrite` is [`Overwrite::Force`]; its folder is created.
///
/// # Errors
/// [`BatchError::SummaryType`], [`OutputError::Exists`], or a write error creating the folder.
pub fn check_summary_path(path: &Path, overwrite: Overwrite) -> Result<(), BatchError> {
    summary_kind(path)?;
    if path.exists() && overwrite == Overwrite::Refuse {
        return Err(OutputError::Exists {
            path: path.display().to_string(),
        }
        .into());
    }
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => {
            std::fs::create_dir_all(p).map_err(|source| OutputError::Write {
                path: p.display().to_string(),
                source,
            })?;
        }
        _ => {}
    }
    Ok(())
}

/// `true` for CSV, `false` for JSON lines.
fn summary_kind(path: &Path) -> Result<bool, BatchError> {
    match path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .as_deref()
    {
        Some("csv") => Ok(true),
        Some("jsonl" | "ndjson") => Ok(false),
        _ => Err(BatchError::SummaryType {
            path: path.display().to_string(),
        }),
    }
}

/// Writes the summary atomically: CSV with the header [`SUMMARY_COLUMNS`], or JSON lines with the same keys.
///
/// # Errors
/// As [`check_summary_path`], or if the file cannot be written.
pub fn write_summary(
    path: &Path,
    rows: &[SummaryRow],
    overwrite: Overwrite,
) -> Result<(), BatchError> {
    check_summary_path(path, overwrite)?;
    let encode = |reason: String| BatchError::Encode {
        path: path.display().to_string(),
        reason,
    };
    let mut bytes = Vec::new();
    if summary_kind(path)? {
        let mut w = csv::Writer::from_writer(&mut bytes);
        for r in rows {
            w.serialize(r).map_err(|e| encode(e.to_string()))?;
        }
        if rows.is_empty() {
            w.write_record(SUMMARY_COLUMNS)
                .map_err(|e| encode(e.to_string()))?;
        }
        w.flush().map_err(|e| encode(e.to_string()))?;
    } else {
        for r in rows {
            serde_json::to_writer(&mut bytes, r).map_err(|e| encode(e.to_string()))?;
            bytes.push(b'\n');
        }
    }
    write_bytes_atomic(path, &bytes)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(path: &Path, text: &str) {
        std::fs::write(path, text).unwrap();
    }

    #[test]
    fn shards_take_every_job_once() {
        let jobs: Vec<usize> = (0..11).collect();
        let mut all: Vec<usize> = (1..=4)
            .flat_map(|i| Shard { index: i, count: 4 }.select(jobs.clone()))
            .collect();
        assert_eq!(Shard { index: 2, count: 4 }.select(jobs.clone()), [1, 5, 9]);
        all.sort_unstable();
        assert_eq!(all, jobs);
        assert_eq!(
            "3/8".parse::<Shard>().unwrap(),
            Shard { index: 3, count: 8 }
        );
        for bad in ["0/4", "5/4", "1", "a/b", "1/0", "-1/3"] {
            assert!(bad.parse::<Shard>().is_err(), "{bad}");
        }
    }

    #[test]
    fn colliding_names_get_suffixes_and_folders_expand() {
        let dir = tempfile::tempdir().unwrap();
        let db = dir.path().join("db");
        for sub in ["b/walk", "walk10", "walk2"] {
            std::fs::create_dir_all(db.join(sub)).unwrap();
        }
        write(&db.join("Walk.mp4"), "");
        write(&db.join("notes.txt"), "");
        write(&db.join(".hidden.mp4"), "");
        std::fs::create_dir_all(db.join("out")).unwrap();
        assert!(is_collection(&db));
        let out = db.join("out");
        let (jobs, ignored) = jobs_from_inputs(&[db.clone(), db.join("b/walk")], &out);
        let names: Vec<&str> = jobs.iter().map(|j| j.name.as_str()).collect();
        assert_eq!(names, ["Walk", "b", "walk2", "walk10", "walk-2"]);
        assert_eq!(jobs[4].output, out.join("walk-2"));
        assert_eq!(jobs[0].input, db.join("Walk.mp4"));
        assert_eq!(ignored, [db.join("notes.txt")]);
        // A frame folder is a sequence, not a collection, even beside sub-folders.
        write(&db.join("b/0001.png"), "");
        assert!(!is_collection(&db.join("b")));
    }

    #[test]
    fn csv_and_jsonl_manifests_resolve_paths_against_their_folder() {
        let dir = tempfile::tempdir().unwrap();
        let csv = dir.path().join("m.csv");
        write(
            &csv,
            "output, input ,height_m,fps\nout/a,seq/a.mp4,1.8,\n\"out/b,c\",/abs/b,,30\n",
        );
        let jobs = read_manifest(&csv).unwrap();
        assert_eq!(jobs.len(), 2);
        assert_eq!(jobs[0].input, dir.path().join("seq/a.mp4"));
        assert_eq!(jobs[0].output, dir.path().join("out/a"));
        assert_eq!((jobs[0].height_m, jobs[0].fps), (Some(1.8), None));
        assert_eq!(jobs[1].input, PathBuf::from("/abs/b"));
        assert_eq!(jobs[1].output, dir.path().join("out/b,c"));
        assert_eq!((jobs[1].height_m, jobs[1].fps), (None, Some(30.0)));
        let jsonl = dir.path().join("m.jsonl");
        write(
            &jsonl,
            "{\"input\":\"seq/a.mp4\",\"output\":\"out/a\",\"height_m\":1.8}\n\n{\"input\":\"/abs/b\",\"output\":\"out/b,c\",\"fps\":30}\n",
        );
        let from_json = read_manifest(&jsonl).unwrap();
        assert_eq!(from_json.len(), 2);
        for (a, b) in jobs.iter().zip(&from_json) {
            assert_eq!((&a.input, &a.output, a.fps), (&b.input, &b.output, b.fps));
            assert_eq!(a.height_m, b.height_m);
        }
    }

    #[test]
    fn bad_manifests_name_the_file_and_line() {
        let dir = tempfile::tempdir().unwrap();
        let cases: &[(&str, &str, &str)] = &[
            (
                "a.csv",
                "input,output,heigth\nx,y,1.7\n",
                ":1: unknown column `heigth`",
            ),
            (
                "b.csv",
                "input,height_m\nx,1.7\n",
                ":1: the header has no `output` column",
            ),
            (
                "c.csv",
                "input,output,height_m\nx,y,1.7\nz,w,tall\n",
                ":3: `height_m` is `tall`",
            ),
            (
                "d.csv",
                "input,output\nx,y\nz\n",
                ":3: 1 fields, but the header has 2",
            ),
            (
                "e.csv",
                "input,output\nx,y\nz,y\n",
                ":3: output `y` is also the output of line 2",
            ),
            ("f.csv", "input,output,fps\nx,y,-25\n", ":2: `fps` is -25"),
            ("g.csv", "input,output\n,y\n", ":2: `input` is empty"),
            (
                "h.jsonl",
                "{\"input\":\"x\",\"output\":\"y\"}\n{\"input\":\"z\"}\n",
                ":2: missing field `output`",
            ),
            (
                "i.jsonl",
                "{\"input\":\"x\",\"output\":\"y\",\"height\":1.7}\n",
                ":1: unknown field `height`",
            ),
            ("j.jsonl", "\n\n", "lists no sequences"),
            ("k.txt", "input,output\n", "unknown manifest type"),
        ];
        for (name, text, needle) in cases {
            let p = dir.path().join(name);
            write(&p, text);
            let e = read_manifest(&p).unwrap_err().to_string();
            assert!(e.starts_with(&p.display().to_string()), "{name}: {e}");
            assert!(e.contains(needle), "{name}: `{needle}` not in `{e}`");
        }
        let missing = read_manifest(&dir.path().join("none.csv")).unwrap_err();
        assert!(missing.to_string().contains("none.csv"), "{missing}");
    }

    #[test]
    fn summary_is_written_once_unless_forced() {
        let dir = tempfile::tempdir().unwrap();
        let job = |name: &str| Job {
            name: name.into(),
            input: PathBuf::from("in").join(name),
            output: PathBuf::from("out").join(name),
            height_m: None,
            fps: None,
        };
        let gait = SummaryNumbers {
            frames: 40,
            captured: 30,
            period_s: 1.1,
            cadence_steps_per_min: 109.0909,
            stride_m: f64::NAN,
            speed_m_per_s: 1.27,
        };
        let rows = [
            SummaryRow::new(&job("a"), Status::Ok, Some(&gait), 2.5004, None),
            SummaryRow::new(
                &job("b"),
                Status::Failed,
                None,
                0.1,
                Some("in/b: no such file, really".into()),
            ),
        ];
        let csv = dir.path().join("sub/s.csv");
        write_summary(&csv, &rows, Overwrite::Refuse).unwrap();
        let text = std::fs::read_to_string(&csv).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[0], SUMMARY_COLUMNS.join(","));
        assert_eq!(lines[1], "a,in/a,out/a,ok,40,30,1.1,109.0909,,1.27,2.5,");
        assert_eq!(
            lines[2],
            "b,in/b,out/b,failed,,,,,,,0.1,\"in/b: no such file, really\""
        );
        assert!(matches!(
            write_summary(&csv, &rows, Overwrite::Refuse),
            Err(BatchError::Output(OutputError::Exists { .. }))
        ));
        let jsonl = dir.path().join("s.jsonl");
        write_summary(&jsonl, &rows, Overwrite::Refuse).unwrap();
        let text = std::fs::read_to_string(&jsonl).unwrap();
        let v: Vec<serde_json::Value> = text
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect();
        assert_eq!(v[0]["status"], "ok");
        assert_eq!(v[0]["captured"], 30);
        assert_eq!(v[1]["status"], "failed");
        assert!(v[1]["period_s"].is_null() && v[1]["frames"].is_null());
        assert!(v[0]["stride_m"].is_null(), "NaN is written as null");
        // Keys in column order, as in the CSV header.
        let first_line = text.lines().next().unwrap();
        let at: Vec<usize> = SUMMARY_COLUMNS
            .iter()
            .map(|k| first_line.find(&format!("\"{k}\":")).unwrap())
            .collect();
        assert!(at.windows(2).all(|w| w[0] < w[1]), "{first_line}");
        assert!(write_summary(&dir.path().join("s.txt"), &rows, Overwrite::Force).is_err());
    }
}
