//! `--format fbx` through the real binary: `gaitcap export` and `gaitcap retarget` write an FBX with Blender's
//! exporter (found as the project's `.venv/bin/python` with bpy, the way a source checkout finds it), read back
//! by assimp when it is installed; a converter that cannot be used fails with the install hint, exit code 1,
//! and nothing written. The FBX's content (every bone within 1 mm of the glTF, rate, axes) is checked by
//! `scripts/fbx_check.py` on the binary's output (`scripts/run_python_checks.py`).

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::gaitcap;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn golden_capture() -> PathBuf {
    root().join("tests/golden/normative/capture.json")
}

/// Whether this checkout has a Python with bpy where gaitcap looks for it (CI and the dev setup do).
fn have_bpy() -> bool {
    let python = root().join(".venv/bin/python");
    let ok = Command::new(&python)
        .args([
            "-c",
            "import importlib.util,sys; sys.exit(0 if importlib.util.find_spec('bpy') else 1)",
        ])
        .status()
        .is_ok_and(|s| s.success());
    assert!(
        ok || std::env::var_os("CI").is_none(),
        "CI must have bpy in {}",
        python.display()
    );
    ok
}

/// Names and keys counted by `assimp info`, when assimp is installed.
fn assimp_info(fbx: &Path) -> Option<String> {
    let out = Command::new("assimp").arg("info").arg(fbx).output().ok()?;
    assert!(
        out.status.success(),
        "assimp info {}: {}",
        fbx.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    Some(String::from_utf8_lossy(&out.stdout).into_owned())
}

fn assert_fbx(path: &Path, take: &str) {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(
        bytes.starts_with(b"Kaydara FBX Binary"),
        "{} is not a binary FBX",
        path.display()
    );
    if let Some(info) = assimp_info(path) {
        assert!(
            info.contains("Animations:") && info.contains(take),
            "{info}"
        );
        assert!(info.contains("Armature"), "{info}");
    }
}

fn run(cmd: &mut Command) -> std::process::Output {
    // Found by the binary itself, not named.
    let out = cmd
        .env_remove("GAITCAP_BLENDER")
        .current_dir(root())
        .output()
        .unwrap();
    out
}

#[test]
fn export_writes_fbx_with_blenders_exporter_and_nothing_else_when_asked_for_fbx_only() {
    if !have_bpy() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let out = run(gaitcap()
        .arg("export")
        .arg(golden_capture())
        .arg("-o")
        .arg(tmp.path())
        .args(["--format", "fbx", "--name", "take1"]));
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_fbx(&tmp.path().join("take1.fbx"), "take1");
    let mut names: Vec<String> = std::fs::read_dir(tmp.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    // The GLB the FBX is made from and the converter script are not left behind.
    assert_eq!(names, ["camera.json", "take1.fbx", "take1_root_curve.csv"]);
}

#[test]
fn retarget_writes_fbx_on_the_rigs_own_bones() {
    if !have_bpy() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let fbx = tmp.path().join("walk_mixamo.fbx");
    let out = run(gaitcap()
        .arg("retarget")
        .arg(golden_capture())
        .arg("--rig")
        .arg(root().join("samples/rigs/mixamo.glb"))
        .arg("-o")
        .arg(&fbx));
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_fbx(&fbx, "walk_mixamo");
    if let Some(info) = assimp_info(&fbx) {
        assert!(info.contains("mixamorig:LeftFoot"), "{info}");
    }
    let left: Vec<_> = std::fs::read_dir(tmp.path()).unwrap().collect();
    assert_eq!(left.len(), 1, "only the FBX is written");
    // An existing output is refused without --force, and kept.
    let before = std::fs::read(&fbx).unwrap();
    let out = run(gaitcap()
        .arg("retarget")
        .arg(golden_capture())
        .arg("--rig")
        .arg(root().join("samples/rigs/mixamo.glb"))
        .arg("-o")
        .arg(&fbx));
    assert_eq!(
        out.status.code(),
        Some(5),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(std::fs::read(&fbx).unwrap(), before);
}

#[test]
fn an_unusable_converter_says_how_to_install_one_and_writes_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let capture_out = tmp.path().join("cap");
    let cases: [(&str, Vec<std::ffi::OsString>); 3] = [
        (
            "export",
            vec![
                "export".into(),
                golden_capture().into(),
                "-o".into(),
                tmp.path().join("exp").into(),
                "--format".into(),
                "bvh,fbx".into(),
            ],
        ),
        (
            "retarget",
            vec![
                "retarget".into(),
                golden_capture().into(),
                "--rig".into(),
                root().join("samples/rigs/mixamo.glb").into(),
                "-o".into(),
                tmp.path().join("r.fbx").into(),
            ],
        ),
        (
            "capture",
            vec![
                "capture".into(),
                root().join("samples/synth-plain").into(),
                "-o".into(),
                capture_out.clone().into(),
                "--format".into(),
                "glb,fbx".into(),
            ],
        ),
    ];
    for (name, args) in cases {
        for by_env in [false, true] {
            let mut cmd = gaitcap();
            cmd.args(&args);
            if by_env {
                cmd.env("GAITCAP_BLENDER", "/bin/true");
            } else {
                cmd.args(["--blender", "/bin/true"]);
            }
            let out = cmd.output().unwrap();
            let stderr = String::from_utf8_lossy(&out.stderr);
            assert_eq!(out.status.code(), Some(1), "{name}: {stderr}");
            assert!(
                stderr.contains("/bin/true")
                    && stderr.contains("neither Blender nor a Python")
                    && stderr.contains("pip install bpy")
                    && stderr.contains("blender.org"),
                "{name}: {stderr}"
            );
            assert_eq!(
                std::fs::read_dir(tmp.path()).unwrap().count(),
                0,
                "{name} wrote something"
            );
        }
    }
}
