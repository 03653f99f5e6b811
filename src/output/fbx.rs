//! FBX, for Unity, Unreal and Mixamo, written by Blender's own FBX exporter from a glTF export.
//!
//! In: a `.glb` written by gaitcap (an export or a retarget) and the [`FbxConverter`] found by
//! [`FbxConverter::find`]. Out: the `.fbx` (armature, skin, stick mesh or the rig's own mesh, one take at the
//! exact frame rate, Y up, centimetres, facing +Z), written by the converter script
//! `blender/gaitcap_blender/gltf_to_fbx.py`, which is built into the binary and run by a Python that has
//! Blender's `bpy` module or by Blender itself.
//!
//! Where the converter is looked for, first found wins:
//! 1. the `--blender PATH` setting ([`FbxSettings::converter`]), then the environment variable
//!    [`CONVERTER_ENV`] (`GAITCAP_BLENDER`): a Blender executable or a Python with `bpy` (told apart by
//!    what `PATH --version` prints);
//! 2. a `.venv/bin/python` with `bpy` in the current folder or a folder above it, or in a folder above the
//!    gaitcap executable (a source checkout: `target/release/gaitcap` finds the project's `.venv`);
//! 3. `blender` on `PATH`, then `python3` on `PATH` when it has `bpy`.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use thiserror::Error;

/// The converter script, built into the binary so that gaitcap needs no source checkout to write FBX.
const SCRIPT: &str = include_str!("../../blender/gaitcap_blender/gltf_to_fbx.py");
/// File name the script is written under while converting.
const SCRIPT_NAME: &str = "gltf_to_fbx.py";
/// Environment variable naming a Blender executable or a Python with `bpy`.
pub const CONVERTER_ENV: &str = "GAITCAP_BLENDER";
/// The converter's exit code for an output that cannot be written (gaitcap's own code 5).
const SCRIPT_EXIT_OUTPUT: i32 = 5;
/// Python code that prints [`BPY_FOUND`] when `bpy` can be imported, without importing it (which takes
/// seconds); a program that is not Python prints something else.
const HAS_BPY: &str =
    "import importlib.util; print('gaitcap: bpy' if importlib.util.find_spec('bpy') else '')";
/// What [`HAS_BPY`] prints when `bpy` is there.
const BPY_FOUND: &str = "gaitcap: bpy";
/// What to tell a user who has neither.
const INSTALL_HINT: &str = "FBX is written by Blender's own FBX exporter: install Blender 4.2 or later \
(https://www.blender.org/download/) and put `blender` on PATH, or give a Python 3.11 with the bpy module \
(`python3.11 -m venv .venv && .venv/bin/pip install bpy==5.0.1`); name either with --blender PATH or \
GAITCAP_BLENDER=PATH";

/// Settings of the FBX export.
#[derive(Clone, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct FbxSettings {
    /// A Blender executable or a Python with `bpy` (default: looked for, see the module documentation).
    pub converter: Option<PathBuf>,
}

/// Which way the character in the glTF faces, as the converter's `--forward` takes it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Facing {
    /// Along glTF +X: gaitcap's own exports, which walk along +X, lined up with the camera.
    PlusX,
    /// Told by the converter from the rest pose's feet (a retargeted rig faces where the rig faces).
    FromFeet,
}

impl Facing {
    fn argument(self) -> &'static str {
        match self {
            Facing::PlusX => "--forward=+x",
            Facing::FromFeet => "--forward=auto",
        }
    }
}

/// A failed FBX conversion.
#[derive(Debug, Error)]
pub enum FbxError {
    /// No converter found.
    #[error(
        "cannot write FBX: no Blender and no Python with bpy found (tried {tried}). {INSTALL_HINT}"
    )]
    NotFound {
        /// What was looked at.
        tried: String,
    },
    /// The named converter is neither Blender nor a Python with `bpy`.
    #[error("cannot write FBX with {path}: {problem}. {INSTALL_HINT}")]
    Unusable {
        /// The converter named by the setting or the environment.
        path: PathBuf,
        /// Why it cannot be used.
        problem: String,
    },
    /// The converter script could not be written beside the output.
    #[error("cannot write {path}")]
    Script {
        /// The script's path.
        path: PathBuf,
        /// Cause.
        source: std::io::Error,
    },
    /// The converter ran and failed.
    #[error("cannot write {fbx}: Blender's FBX export failed ({converter}, exit code {code}): {message}")]
    Failed {
        /// The FBX being written.
        fbx: PathBuf,
        /// The converter program.
        converter: String,
        /// Its exit code (-1 when killed by a signal).
        code: i32,
        /// What it printed on stderr.
        message: String,
    },
}

impl FbxError {
    /// Whether the failure is the output's (not writable, disk full).
    pub fn is_output(&self) -> bool {
        match self {
            FbxError::Script { .. } => true,
            FbxError::Failed { code, .. } => *code == SCRIPT_EXIT_OUTPUT,
            FbxError::NotFound { .. } | FbxError::Unusable { .. } => false,
        }
    }
}

/// How the converter script is run.
#[derive(Clone, Debug, PartialEq, Eq)]
enum Runner {
    /// `python SCRIPT IN OUT ...`
    Python,
    /// `blender -b --factory-startup --python SCRIPT -- IN OUT ...`
    Blender,
}

/// A found converter: a Python with `bpy` or Blender.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FbxConverter {
    program: PathBuf,
    runner: Runner,
}

fn python_has_bpy(program: &Path) -> bool {
    Command::new(program)
        .args(["-c", HAS_BPY])
        .stdin(Stdio::null())
        .stderr(Stdio::null())
        .output()
        .is_ok_and(|o| o.status.success() && String::from_utf8_lossy(&o.stdout).trim() == BPY_FOUND)
}

/// Whether `program --version` says it is Blender.
fn is_blender(program: &Path) -> bool {
    Command::new(program)
        .arg("--version")
        .stdin(Stdio::null())
        .stderr(Stdio::null())
        .output()
        .is_ok_and(|o| {
            o.status.success() && String::from_utf8_lossy(&o.stdout).starts_with("Blender")
        })
}

/// `.venv/bin/python` in `start` and the folders above it.
fn venv_pythons(start: &Path) -> impl Iterator<Item = PathBuf> + '_ {
    start
        .ancestors()
        .map(|d| d.join(".venv").join("bin").join("python"))
}

/// `name` in a folder of `PATH`.
fn on_path(name: &str) -> Option<PathBuf> {
    std::env::split_paths(&std::env::var_os("PATH")?)
        .map(|d| d.join(name))
        .find(|p| p.is_file())
}

impl FbxConverter {
    /// Finds the converter: `setting` (or [`CONVERTER_ENV`]), else the places listed in the module
    /// documentation.
    ///
    /// # Errors
    /// [`FbxError::Unusable`] when the named program is neither Blender nor a Python with `bpy`;
    /// [`FbxError::NotFound`] when nothing is found.
    pub fn find(setting: Option<&Path>) -> Result<FbxConverter, FbxError> {
        let named = setting
            .map(Path::to_path_buf)
            .or_else(|| std::env::var_os(CONVERTER_ENV).map(PathBuf::from));
        if let Some(path) = named {
            return Self::named(&path);
        }
        let mut tried = Vec::new();
        let mut starts: Vec<PathBuf> = std::env::current_dir().into_iter().collect();
        if let Some(dir) = std::env::current_exe()
            .ok()
            .and_then(|e| e.parent().map(Path::to_path_buf))
        {
            starts.push(dir);
        }
        for start in &starts {
            for python in venv_pythons(start) {
                if python.is_file() {
                    if python_has_bpy(&python) {
                        return Ok(Self::python(python));
                    }
                    tried.push(format!("{} (no bpy)", python.display()));
                }
            }
        }
        tried.push(format!(".venv/bin/python above {}", display_all(&starts)));
        match on_path("blender") {
            Some(b) => return Ok(Self::blender(b)),
            None => tried.push("blender on PATH".into()),
        }
        match on_path("python3") {
            Some(p) if python_has_bpy(&p) => return Ok(Self::python(p)),
            Some(p) => tried.push(format!("{} (no bpy)", p.display())),
            None => tried.push("python3 on PATH".into()),
        }
        tried.push(format!("{CONVERTER_ENV} (not set)"));
        Err(FbxError::NotFound {
            tried: tried.join(", "),
        })
    }

    fn python(program: PathBuf) -> Self {
        Self {
            program,
            runner: Runner::Python,
        }
    }

    fn blender(program: PathBuf) -> Self {
        Self {
            program,
            runner: Runner::Blender,
        }
    }

    /// The converter named by the setting or the environment: Blender if it says so, else a Python with bpy.
    fn named(path: &Path) -> Result<FbxConverter, FbxError> {
        let unusable = |problem: &str| FbxError::Unusable {
            path: path.to_path_buf(),
            problem: problem.into(),
        };
        if Command::new(path)
            .arg("--version")
            .stdin(Stdio::null())
            .output()
            .is_err()
        {
            return Err(unusable("it cannot be run"));
        }
        if is_blender(path) {
            Ok(Self::blender(path.to_path_buf()))
        } else if python_has_bpy(path) {
            Ok(Self::python(path.to_path_buf()))
        } else {
            Err(unusable(
                "it is neither Blender nor a Python that can import bpy",
            ))
        }
    }

    /// The program that runs the conversion.
    pub fn program(&self) -> &Path {
        &self.program
    }

    /// Converts `gltf` into `fbx` (which must not exist). The converter script is written into `work` (a
    /// folder of the caller's staging) first.
    ///
    /// # Errors
    /// The script cannot be written, or the conversion fails (its message is kept).
    pub fn convert(
        &self,
        gltf: &Path,
        fbx: &Path,
        facing: Facing,
        work: &Path,
    ) -> Result<(), FbxError> {
        let script = work.join(SCRIPT_NAME);
        std::fs::create_dir_all(work)
            .and_then(|()| std::fs::write(&script, SCRIPT))
            .map_err(|source| FbxError::Script {
                path: script.clone(),
                source: crate::output::explain_write_error(source),
            })?;
        let mut cmd = Command::new(&self.program);
        if self.runner == Runner::Blender {
            cmd.args([
                "-b",
                "--factory-startup",
                "--python-exit-code",
                "1",
                "--python",
            ])
            .arg(&script)
            .arg("--");
        } else {
            cmd.arg(&script);
        }
        cmd.arg(gltf).arg(fbx).arg(facing.argument());
        let out = cmd.stdin(Stdio::null()).output();
        let failed = |code: i32, message: String| FbxError::Failed {
            fbx: fbx.to_path_buf(),
            converter: self.program.display().to_string(),
            code,
            message,
        };
        let out = out.map_err(|e| failed(-1, format!("cannot run it: {e}")))?;
        // Blender exits 0 even when the script's sys.exit says otherwise, unless the file is missing: check it.
        if out.status.success() && fbx.is_file() {
            return Ok(());
        }
        let stderr = String::from_utf8_lossy(&out.stderr);
        let message = stderr
            .lines()
            .filter(|l| l.starts_with("error:"))
            .map(|l| l.trim_start_matches("error:").trim())
            .collect::<Vec<_>>()
            .join("; ");
        let message = if !message.is_empty() {
            message
        } else if out.status.success() {
            "it wrote no file".into()
        } else {
            let tail: Vec<&str> = stderr.lines().rev().take(5).collect();
            tail.into_iter().rev().collect::<Vec<_>>().join(" / ")
        };
        Err(failed(out.status.code().unwrap_or(-1), message))
    }
}

fn display_all(paths: &[PathBuf]) -> String {
    paths
        .iter()
        .map(|p| p.display().to_string())
        .collect::<Vec<_>>()
        .join(" and ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_named_program_that_is_neither_blender_nor_bpy_is_refused_with_the_install_hint() {
        let e = FbxConverter::find(Some(Path::new("/bin/true"))).unwrap_err();
        assert!(matches!(e, FbxError::Unusable { .. }), "{e}");
        let text = e.to_string();
        assert!(
            text.contains("/bin/true") && text.contains("pip install bpy"),
            "{text}"
        );
        let e = FbxConverter::find(Some(Path::new("/nonexistent/blender"))).unwrap_err();
        assert!(e.to_string().contains("cannot be run"), "{e}");
    }
}
