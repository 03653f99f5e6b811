"""Builds a Blender scene from a gaitcap capture: what ``File > Import > gaitcap capture`` does.

In: a capture folder (or its ``capture.json``) as ``gaitcap capture`` or ``gaitcap export`` writes it:
``capture.json`` (format ``gaitcap.capture`` v1), ``camera.json`` and ``walk.glb`` (or ``walk.gltf``). Without a
glTF, ``gaitcap export`` makes one in a temporary folder when gaitcap can be found.

Out, in the current scene, inside a new collection named after the folder:

- the armature and its skinned stick figure, imported from the glTF with every key on its source frame at
  exactly the capture's rate (``gltf_to_fbx.import_gltf``);
- the scene's rate set exactly (29.97 as fps 30 / fps_base 1.001, 25 as 25 / 1; ``gltf_to_fbx.scene_rate``),
  its frame range to the first and last captured frame, and the render size to the source's;
- the capture's camera (``camera.json``: orthographic ``ortho_scale = max(W, H) * metres_per_pixel``, or a
  pinhole with ``lens = focal_px * 36 / W``; its pose turned from Y up to Blender's Z up) as the scene camera,
  with the source frames (an image sequence) or video (a movie) as its background image, scene frame ``i``
  showing source frame ``i``, so that through the camera the skeleton sits on the walker's legs;
- the contours (both legs' front and back edges and the body outline) as curves in the walker's plane
  (glTF z = 0), their points keyed on every captured frame and hidden on frames the capture left out (a
  capture without contours gets no curves, with a warning);
- each joint's confidence (``animations[0].extras.gaitcap.confidence`` of the glTF, per frame and joint) as the
  animated custom property ``confidence`` of its pose bone, 0 on frames the capture left out.

Every key is written with Blender's F-curve API (layered actions and slots from Blender 4.4, the older
``Action.fcurves`` before), never by ``keyframe_insert`` per point.
"""
from __future__ import annotations

import json
import math
import re
import shutil
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import bpy
from mathutils import Matrix, Quaternion, Vector

from . import gltf_to_fbx
from .runner import AddonError, run_gaitcap

#: The glTF files looked for in a capture folder, in order.
GLTF_NAMES = ("walk.glb", "walk.gltf")
IMAGE_EXTENSIONS = (".png", ".jpg", ".jpeg")
VIDEO_EXTENSIONS = (".mp4", ".avi", ".mov", ".mkv", ".webm")
#: The capture file's format and the newest version this add-on reads.
CAPTURE_FORMAT, CAPTURE_VERSION = "gaitcap.capture", 1
#: Sensor width of a pinhole camera, mm (any value works: the lens follows it).
SENSOR_WIDTH_MM = 36.0
#: The contours: (capture key, edge or None, curve name suffix, closed, colour RGBA).
CONTOURS = (
    ("left_leg", "front", "left leg front", False, (0.20, 0.55, 1.00, 1.0)),
    ("left_leg", "back", "left leg back", False, (0.10, 0.35, 0.85, 1.0)),
    ("right_leg", "front", "right leg front", False, (1.00, 0.55, 0.15, 1.0)),
    ("right_leg", "back", "right leg back", False, (0.85, 0.35, 0.05, 1.0)),
    ("body", None, "body", True, (0.25, 0.85, 0.35, 1.0)),
)
#: Width of the contour curves in a render through the capture's camera, source pixels.
CONTOUR_WIDTH_PX = 2.0


@dataclass
class Imported:
    """What one capture import made.

    Attributes
    ----------
    armature : bpy.types.Object
    camera : bpy.types.Object
    curves : list of bpy.types.Object
    collection : bpy.types.Collection
    frames : list of int
        The captured source frame indices.
    warnings : list of str
        Things the user should know (no source found, an in-place export...).
    """

    armature: object
    camera: object
    curves: list
    collection: object
    frames: list
    warnings: list = field(default_factory=list)


# --- files --------------------------------------------------------------------------------------------------

def read_json(path: Path, what: str) -> dict:
    """Reads a JSON file, with an error naming it."""
    try:
        return json.loads(Path(path).read_text())
    except OSError as e:
        raise AddonError(f"{path}: cannot read the {what}: {e.strerror or e}") from e
    except ValueError as e:
        raise AddonError(f"{path}: the {what} is not valid JSON: {e}") from e


def read_capture(path: Path) -> tuple:
    """``(capture.json path, its contents)`` for a capture folder or file; checks format and version."""
    path = Path(path)
    file = path / "capture.json" if path.is_dir() else path
    if not file.is_file():
        raise AddonError(f"{path}: no capture.json here; pick a folder written by `gaitcap capture` or its "
                         "capture.json")
    capture = read_json(file, "capture")
    if capture.get("format") != CAPTURE_FORMAT:
        raise AddonError(f"{file}: not a gaitcap capture (format {capture.get('format')!r})")
    version = capture.get("version")
    if not isinstance(version, int) or version > CAPTURE_VERSION:
        raise AddonError(f"{file}: capture format version {version}; this add-on reads up to version "
                         f"{CAPTURE_VERSION} (update the add-on)")
    if not capture.get("per_frame"):
        raise AddonError(f"{file}: the capture has no captured frames")
    return file, capture


def export_files(capture_file: Path, gaitcap: str | None) -> tuple:
    """``(glTF, camera.json, temporary folder or None)``: the folder's own files, else a ``gaitcap export``."""
    folder = capture_file.parent
    gltf = next((folder / n for n in GLTF_NAMES if (folder / n).is_file()), None)
    camera = folder / "camera.json"
    if gltf is not None and camera.is_file():
        return gltf, camera, None
    if gaitcap is None:
        missing = "walk.glb or walk.gltf" if gltf is None else "camera.json"
        raise AddonError(f"{folder}: no {missing}, and gaitcap to export them is not found. Run "
                         f"`gaitcap export {capture_file} -o {folder}`, or set gaitcap's path in the add-on's "
                         "preferences")
    tmp = Path(tempfile.mkdtemp(prefix="gaitcap_blender_"))
    run_gaitcap(gaitcap, ["export", capture_file, "-o", tmp, "--format", "glb"])
    return (gltf or tmp / "walk.glb"), (camera if camera.is_file() else tmp / "camera.json"), tmp


def natural_key(name: str):
    """Sort key that puts frame2 before frame10."""
    return [int(t) if t.isdigit() else t.lower() for t in re.split(r"(\d+)", name)]


def find_source(capture: dict, capture_file: Path, override: str = "") -> Path | None:
    """The source frames folder or video: ``override``, else the capture's ``extras.input`` as it was given
    (absolute, or relative to the capture's folder, any folder above it, or the current folder, where gaitcap
    was most likely run)."""
    if override:
        path = Path(bpy.path.abspath(override))
        if not path.exists():
            raise AddonError(f"{path}: the source given does not exist")
        return path
    raw = (capture.get("extras") or {}).get("input")
    if not raw:
        return None
    raw = Path(raw)
    bases = [Path()] if raw.is_absolute() else [capture_file.parent, *capture_file.parent.parents, Path.cwd()]
    return next((b / raw for b in bases if (b / raw).exists()), None)


# --- camera -------------------------------------------------------------------------------------------------

def camera_pose(camera: dict) -> Matrix:
    """The camera's world matrix in Blender's Z-up axes (``world_from_camera`` is Y up, like glTF)."""
    pose = camera["world_from_camera"]
    x, y, z, w = pose["rotation"]
    y_up = Matrix.Translation(Vector(pose["position"])) @ Quaternion((w, x, y, z)).to_matrix().to_4x4()
    return Matrix.Rotation(math.radians(90.0), 4, "X") @ y_up


def build_camera(camera: dict, name: str, collection=None):
    """A Blender camera object from ``camera.json`` (see the module documentation)."""
    width, height = camera["image_width"], camera["image_height"]
    data = bpy.data.cameras.new(name)
    proj = camera["projection"]
    if proj["type"] == "orthographic":
        data.type = "ORTHO"
        data.sensor_fit = "AUTO"
        data.ortho_scale = max(width, height) * proj["metres_per_pixel"]
    else:
        data.type = "PERSP"
        data.sensor_fit = "HORIZONTAL"
        data.sensor_width = SENSOR_WIDTH_MM
        data.lens = proj["focal_px"] * SENSOR_WIDTH_MM / width
    # The principal point is the image centre (gaitcap's camera convention), so no shift.
    data.shift_x = data.shift_y = 0.0
    data.clip_start, data.clip_end = camera["znear"], camera["zfar"]
    obj = bpy.data.objects.new(name, data)
    (collection or bpy.context.scene.collection).objects.link(obj)
    obj.matrix_world = camera_pose(camera)
    return obj


def use_camera(scene, cam, camera: dict) -> None:
    """Makes ``cam`` the scene camera, with the render size of the source."""
    scene.camera = cam
    scene.render.resolution_x, scene.render.resolution_y = camera["image_width"], camera["image_height"]
    scene.render.resolution_percentage = 100
    scene.render.pixel_aspect_x = scene.render.pixel_aspect_y = 1.0


def pixel_to_world(camera: dict, x: float, y: float) -> Vector:
    """The point of the walker's plane (glTF z = 0) seen at pixel ``(x, y)``, in Blender's axes."""
    width, height = camera["image_width"], camera["image_height"]
    pose = camera["world_from_camera"]
    qx, qy, qz, qw = pose["rotation"]
    rot = Quaternion((qw, qx, qy, qz)).to_matrix()
    eye = Vector(pose["position"])
    proj = camera["projection"]
    dx, dy = x - width / 2.0, height / 2.0 - y
    if proj["type"] == "orthographic":
        mpp = proj["metres_per_pixel"]
        origin, direction = eye + rot @ Vector((dx * mpp, dy * mpp, 0.0)), rot @ Vector((0.0, 0.0, -1.0))
    else:
        f = proj["focal_px"]
        origin, direction = eye, rot @ Vector((dx / f, dy / f, -1.0))
    if abs(direction.z) < 1e-9:
        raise AddonError("the camera looks along the walker's plane; the contours cannot be placed")
    p = origin + direction * (-origin.z / direction.z)
    return Vector((p.x, -p.z, p.y))


def metres_per_pixel(camera: dict) -> float:
    """The size of one source pixel in the walker's plane (glTF z = 0), metres."""
    proj = camera["projection"]
    if proj["type"] == "orthographic":
        return proj["metres_per_pixel"]
    centre = pixel_to_world(camera, camera["image_width"] / 2.0, camera["image_height"] / 2.0)
    eye = camera_pose(camera).to_translation()
    return (centre - eye).length / proj["focal_px"]


# --- background ---------------------------------------------------------------------------------------------

def frame_files(folder: Path) -> list:
    """The image files of a frame folder in natural order (``frames/`` inside a synth folder too)."""
    files = sorted((p for p in folder.iterdir() if p.suffix.lower() in IMAGE_EXTENSIONS),
                   key=lambda p: natural_key(p.name))
    if not files and (folder / "frames").is_dir():
        return frame_files(folder / "frames")
    return files


def load_background(source: Path, n_frames: int) -> tuple:
    """``(image, frame_offset, warnings)``: the source as a Blender image sequence or movie, and the offset that
    makes scene frame ``i`` show source frame ``i``."""
    if source.is_dir():
        files = frame_files(source)
        numbers = [re.search(r"(\d+)$", p.stem) for p in files]
        if not files or not all(numbers):
            return None, 0, [f"{source}: no numbered frames; the camera has no background"]
        first = int(numbers[0].group(1))
        if [int(m.group(1)) for m in numbers] != list(range(first, first + len(files))):
            return None, 0, [f"{source}: the frames are not numbered one after another, which Blender's image "
                             "sequences need; the camera has no background"]
        image = bpy.data.images.load(str(files[0]), check_existing=True)
        image.source = "SEQUENCE"
        warn = [] if len(files) == n_frames else [f"{source}: {len(files)} frames, the capture has {n_frames}"]
        # Blender shows file number (scene frame - frame_start + 1) + frame_offset.
        return image, first - 1, warn
    if source.suffix.lower() in VIDEO_EXTENSIONS:
        image = bpy.data.images.load(str(source), check_existing=True)
        image.source = "MOVIE"
        return image, 0, []
    return None, 0, [f"{source}: not a frame folder or a video; the camera has no background"]


def set_background(cam, source: Path, n_frames: int) -> list:
    """Puts the source behind the camera (viewport background, scene frame i = source frame i)."""
    image, offset, warnings = load_background(source, n_frames)
    if image is None:
        return warnings
    data = cam.data
    data.show_background_images = True
    bg = data.background_images.new()
    bg.source = "IMAGE"
    bg.image = image
    bg.frame_method = "FIT"
    bg.display_depth = "BACK"
    bg.alpha = 1.0
    user = bg.image_user
    user.frame_start = 0
    user.frame_duration = n_frames
    user.frame_offset = offset
    user.use_auto_refresh = True
    return warnings


# --- animation ----------------------------------------------------------------------------------------------

def ensure_action(id_data, name: str):
    """The action animating ``id_data``, made and assigned if there is none."""
    ad = id_data.animation_data or id_data.animation_data_create()
    if ad.action is None:
        ad.action = bpy.data.actions.new(name)
    return ad.action


def new_fcurve(id_data, data_path: str, index: int = 0):
    """An F-curve of ``id_data``'s action (Blender 4.4+ slots and layers, or the older ``Action.fcurves``)."""
    action = id_data.animation_data.action
    if hasattr(action, "fcurve_ensure_for_datablock"):
        return action.fcurve_ensure_for_datablock(id_data, data_path, index=index)
    return action.fcurves.new(data_path, index=index)


def set_keys(fcurve, frames, values, interpolation: str) -> None:
    """Keys ``values`` on ``frames`` in one call."""
    points = fcurve.keyframe_points
    points.add(len(frames))
    points.foreach_set("co", [v for pair in zip(frames, values) for v in (float(pair[0]), float(pair[1]))])
    for point in points:
        point.interpolation = interpolation
    fcurve.update()


# --- contours and confidence --------------------------------------------------------------------------------

def contour_points(record: dict, key: str, edge) -> list:
    """One contour of one per-frame record, as pixel pairs."""
    contour = record["contours"][key]
    return contour[edge] if edge else contour


def contour_material(name: str, rgba: tuple):
    """A flat material of one colour (Workbench's material colour and the node tree's base colour)."""
    mat = bpy.data.materials.get(name) or bpy.data.materials.new(name)
    mat.diffuse_color = rgba
    if mat.node_tree is not None:
        bsdf = mat.node_tree.nodes.get("Principled BSDF")
        if bsdf is not None:
            bsdf.inputs["Base Color"].default_value = rgba
    return mat


def add_contour(records: list, camera: dict, spec: tuple, prefix: str, collection, span: tuple):
    """One contour as a curve whose points are keyed on every captured frame that has it, hidden on the
    others (see the module docs); None when no frame has it."""
    key, edge, label, closed, rgba = spec
    records = [r for r in records if contour_points(r, key, edge)]
    if not records:
        return None
    frames = [r["index"] for r in records]
    tracks = [[pixel_to_world(camera, x, y) for x, y in contour_points(r, key, edge)] for r in records]
    count = max(len(t) for t in tracks)
    # A snake keeps its point count, but pad with the last point should a frame have fewer.
    tracks = [t + [t[-1]] * (count - len(t)) for t in tracks]
    data = bpy.data.curves.new(f"{prefix} {label}", "CURVE")
    data.dimensions = "3D"
    data.bevel_depth = 0.5 * CONTOUR_WIDTH_PX * metres_per_pixel(camera)
    spline = data.splines.new("POLY")
    spline.points.add(count - 1)
    spline.use_cyclic_u = closed
    for i, point in enumerate(spline.points):
        point.co = (*tracks[0][i], 1.0)
    data.materials.append(contour_material(f"gaitcap {label}", rgba))
    obj = bpy.data.objects.new(f"{prefix} {label}", data)
    collection.objects.link(obj)
    ensure_action(data, f"{prefix} {label}")
    for i in range(count):
        for axis in range(3):
            set_keys(new_fcurve(data, f"splines[0].points[{i}].co", axis), frames,
                     [t[i][axis] for t in tracks], "LINEAR")
    hide_on_gaps(obj, set(frames), span, f"{prefix} {label}")
    return obj


def hide_on_gaps(obj, captured: set, span: tuple, name: str) -> None:
    """Keys the object hidden (viewport and render) on the frames of ``span`` the capture left out."""
    ensure_action(obj, name)
    frames = list(range(span[0], span[1] + 1))
    hidden = [float(f not in captured) for f in frames]
    for path in ("hide_viewport", "hide_render"):
        set_keys(new_fcurve(obj, path), frames, hidden, "CONSTANT")


def add_confidence(arm, gltf_doc: dict, span: tuple) -> list:
    """Each joint's confidence as the animated custom property ``confidence`` of its pose bone; returns
    warnings (none when the glTF carries gaitcap's confidence)."""
    extras = ((gltf_doc.get("animations") or [{}])[0].get("extras") or {}).get("gaitcap") or {}
    joints, table, indices = extras.get("joints"), extras.get("confidence"), extras.get("frame_indices")
    if not (joints and table and indices):
        return ["the glTF has no per-joint confidence (animations[0].extras.gaitcap); none was added"]
    by_frame = dict(zip(indices, table))
    frames = list(range(span[0], span[1] + 1))
    for j, name in enumerate(joints):
        bone = arm.pose.bones.get(name)
        if bone is None:
            continue
        values = [by_frame[f][j] if f in by_frame else 0.0 for f in frames]
        bone["confidence"] = values[0]
        bone.id_properties_ui("confidence").update(min=0.0, max=1.0, description=(
            "gaitcap's confidence in this joint on this frame (0 where the capture has no frame)"))
        set_keys(new_fcurve(arm, f'pose.bones["{name}"]["confidence"]'), frames, values, "CONSTANT")
    return []


# --- the import ---------------------------------------------------------------------------------------------

def import_capture(context, path, *, source: str = "", gaitcap: str | None = None) -> Imported:
    """Imports a capture folder or ``capture.json`` into the current scene (see the module documentation).

    Parameters
    ----------
    context : bpy.types.Context
    path : str or pathlib.Path
        The capture folder or its ``capture.json``.
    source : str, optional
        The source frames folder or video (default: the capture's ``extras.input``, found from the folder).
    gaitcap : str, optional
        The gaitcap executable, used only when the folder has no glTF.

    Returns
    -------
    Imported
        The new objects and any warnings.
    """
    capture_file, capture = read_capture(Path(bpy.path.abspath(str(path))))
    gltf, camera_file, tmp = export_files(capture_file, gaitcap)
    try:
        return build_scene(context, capture_file, capture, gltf, read_json(camera_file, "camera"), source)
    finally:
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)


def build_scene(context, capture_file: Path, capture: dict, gltf: Path, camera: dict, source: str) -> Imported:
    """Everything after the files are found: glTF, rate and range, camera and background, contours, confidence."""
    scene = context.scene
    name = f"gaitcap {capture_file.parent.name}"
    collection = bpy.data.collections.new(name)
    scene.collection.children.link(collection)
    context.view_layer.active_layer_collection = context.view_layer.layer_collection.children[collection.name]
    fps = float(capture["source"]["fps"])
    doc = gltf_to_fbx.gltf_json(gltf)
    try:
        imported = gltf_to_fbx.import_gltf(bpy, gltf, fps)
    except gltf_to_fbx.ConversionError as e:
        raise AddonError(str(e)) from e
    for obj in imported.others:
        bpy.data.objects.remove(obj, do_unlink=True)
    records = sorted(capture["per_frame"], key=lambda r: r["index"])
    frames = [r["index"] for r in records]
    scene.frame_start, scene.frame_end = frames[0], frames[-1]
    scene.frame_set(frames[0])
    warnings = export_warnings(gltf, doc)
    cam = build_camera(camera, f"{name} camera", collection)
    use_camera(scene, cam, camera)
    found = find_source(capture, capture_file, source)
    if found is None:
        named = (capture.get("extras") or {}).get("input")
        where = f"the source frames or video ({named}) were not found" if named else (
            "the capture does not say which video or frames it was made from")
        warnings.append(f"{where}; give them as the source to see them behind the camera")
    else:
        warnings += set_background(cam, found, int(capture["source"]["frames"]))
    span = (frames[0], frames[-1])
    curves = [add_contour(records, camera, spec, name, collection, span) for spec in CONTOURS]
    if not any(curves):
        warnings.append(f"{capture_file}: the capture has no contours; no curves were made")
    warnings += add_confidence(imported.armature, doc, span)
    # New F-curves on an existing action and new custom properties reach the evaluated scene only after this.
    imported.armature.update_tag()
    context.view_layer.update()
    for target in (imported.armature, scene):
        target["gaitcap_capture"] = str(capture_file)
    return Imported(imported.armature, cam, [c for c in curves if c], collection, frames, warnings)


def export_warnings(gltf: Path, doc: dict) -> list:
    """Warnings about a glTF that will not line up with the video (in-place or looped exports)."""
    extras = (((doc.get("animations") or [{}])[0].get("extras") or {}).get("gaitcap") or {}).get("extras") or {}
    out = []
    if extras.get("root_motion") not in (None, "full"):
        out.append(f"{gltf.name} was exported with root motion {extras['root_motion']!r}: the skeleton does not "
                   "follow the walker across the video (re-export it without --in-place to line it up)")
    if extras.get("loop"):
        out.append(f"{gltf.name} is a looped cycle (--loop): it does not follow the video frame for frame")
    return out
