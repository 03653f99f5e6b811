"""gaitcap for Blender: imports a gaitcap capture in one step and puts the walk on your own rig.

- ``File > Import > gaitcap capture (capture.json)`` (operator ``gaitcap.import_capture``, property
  ``filepath``: a capture folder or its ``capture.json``): the armature and stick figure, the exact frame rate
  and the capture's frame range, the capture's camera with the source video or frames behind it, the contours
  as animated curves and each joint's confidence as an animated custom property (``capture_scene``).
- ``Object > Animation > Retarget gaitcap capture`` (operator ``gaitcap.retarget_capture``, on the active
  armature): runs ``gaitcap retarget`` on the rig and gives it the walk as an action (``retarget``).
- Both are in the 3D view's sidebar too (tab *gaitcap*). The add-on's preferences hold the path of the gaitcap
  executable (else ``$GAITCAP_BIN``, else ``gaitcap`` on PATH), needed for retargeting and for importing a
  folder without a glTF export.

A Blender 4.2+ extension (``blender_manifest.toml``); tested headless with Blender 5.0.1 (bpy) by
``scripts/blender_addon_check.py``. ``gltf_to_fbx.py`` is also the FBX converter that gaitcap runs.
"""
from __future__ import annotations

import bpy
from bpy.props import BoolProperty, EnumProperty, StringProperty
from bpy_extras.io_utils import ImportHelper

from . import capture_scene, retarget
from .runner import AddonError, find_gaitcap


def preferences(context):
    """This add-on's preferences (None when it is not registered as an add-on, e.g. imported by a script)."""
    addon = context.preferences.addons.get(__package__)
    return addon.preferences if addon else None


def gaitcap_executable(context) -> str | None:
    """The gaitcap executable (see the module documentation)."""
    prefs = preferences(context)
    return find_gaitcap(prefs.gaitcap_path if prefs else "")


class GaitcapPreferences(bpy.types.AddonPreferences):
    """Where gaitcap is."""

    bl_idname = __package__

    gaitcap_path: StringProperty(
        name="gaitcap executable",
        description="The gaitcap program (empty: $GAITCAP_BIN, else gaitcap on PATH)",
        subtype="FILE_PATH",
        default="",
    )

    def draw(self, context):
        self.layout.prop(self, "gaitcap_path")
        found = find_gaitcap(self.gaitcap_path)
        self.layout.label(text=f"Using: {found}" if found else "gaitcap not found", icon="INFO")


class GAITCAP_OT_import_capture(bpy.types.Operator, ImportHelper):
    """Import a gaitcap capture: armature, camera with the video behind it, contours and confidence"""

    bl_idname = "gaitcap.import_capture"
    bl_label = "Import gaitcap capture"
    bl_options = {"REGISTER", "UNDO", "PRESET"}

    filename_ext = ".json"
    filter_glob: StringProperty(default="*.json", options={"HIDDEN"})
    source: StringProperty(
        name="Source video or frames",
        description="The video or frame folder the capture was made from (empty: the one the capture names)",
        subtype="FILE_PATH",
        default="",
    )

    def execute(self, context):
        try:
            done = capture_scene.import_capture(context, self.filepath, source=self.source,
                                                gaitcap=gaitcap_executable(context))
        except AddonError as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        for warning in done.warnings:
            self.report({"WARNING"}, warning)
        self.report({"INFO"}, f"gaitcap: imported {len(done.frames)} frames ({done.frames[0]}-{done.frames[-1]}) "
                              f"into {done.collection.name}")
        return {"FINISHED"}


class GAITCAP_OT_retarget_capture(bpy.types.Operator):
    """Put a gaitcap capture's walk on the active armature, through gaitcap retarget"""

    bl_idname = "gaitcap.retarget_capture"
    bl_label = "Retarget gaitcap capture"
    bl_options = {"REGISTER", "UNDO"}

    capture: StringProperty(
        name="Capture",
        description="capture.json or its folder (empty: the capture imported last into this scene)",
        subtype="FILE_PATH",
        default="",
    )
    preset: EnumProperty(
        name="Bone names",
        description="How gaitcap maps its joints onto the rig's bones",
        items=[(p, p, f"gaitcap retarget --preset {p}") for p in retarget.PRESETS],
        default="auto",
    )
    bone_map: StringProperty(
        name="Bone map",
        description="A TOML bone map ([bones] thigh_l = \"LeftUpLeg\" ...), used instead of the preset",
        subtype="FILE_PATH",
        default="",
    )
    foot_ik: BoolProperty(name="Foot contact", description="Keep planted feet on the ground", default=True)

    @classmethod
    def poll(cls, context):
        obj = context.active_object
        return obj is not None and obj.type == "ARMATURE"

    def invoke(self, context, event):
        return context.window_manager.invoke_props_dialog(self)

    def execute(self, context):
        capture = self.capture or context.scene.get("gaitcap_capture", "")
        if not capture:
            self.report({"ERROR"}, "no capture: import one first (File > Import > gaitcap capture) or give its "
                                   "capture.json")
            return {"CANCELLED"}
        try:
            action, summary, warnings = retarget.retarget(
                context, context.active_object, capture, gaitcap=gaitcap_executable(context), preset=self.preset,
                bone_map=self.bone_map, foot_ik=self.foot_ik)
        except AddonError as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        for warning in warnings:
            self.report({"WARNING"}, warning)
        self.report({"INFO"}, f"gaitcap: {summary}; action {action.name}")
        return {"FINISHED"}


class GAITCAP_PT_sidebar(bpy.types.Panel):
    """The gaitcap tab of the 3D view's sidebar."""

    bl_label = "gaitcap"
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "gaitcap"

    def draw(self, context):
        col = self.layout.column()
        col.operator(GAITCAP_OT_import_capture.bl_idname, text="Import capture", icon="IMPORT")
        col.operator(GAITCAP_OT_retarget_capture.bl_idname, text="Retarget onto active armature", icon="ARMATURE_DATA")
        if context.scene.get("gaitcap_capture"):
            col.label(text=f"Capture: {context.scene['gaitcap_capture']}")


def menu_import(self, context):
    self.layout.operator(GAITCAP_OT_import_capture.bl_idname, text="gaitcap capture (capture.json)")


def menu_animation(self, context):
    self.layout.operator(GAITCAP_OT_retarget_capture.bl_idname)


CLASSES = (GaitcapPreferences, GAITCAP_OT_import_capture, GAITCAP_OT_retarget_capture, GAITCAP_PT_sidebar)


def register():
    for cls in CLASSES:
        bpy.utils.register_class(cls)
    bpy.types.TOPBAR_MT_file_import.append(menu_import)
    bpy.types.VIEW3D_MT_object_animation.append(menu_animation)


def unregister():
    bpy.types.VIEW3D_MT_object_animation.remove(menu_animation)
    bpy.types.TOPBAR_MT_file_import.remove(menu_import)
    for cls in reversed(CLASSES):
        bpy.utils.unregister_class(cls)
