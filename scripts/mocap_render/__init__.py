"""The realistic renderer behind ``scripts/render_mocap.py``: real CMU walks rendered with Blender (bpy 5.0.1).

Modules, in the order a sequence passes through them: :mod:`take` (import, clean-up, levelling, timing),
:mod:`body` (the skinned, dressed person) with :mod:`geometry`, :mod:`materials` and :mod:`palettes`,
:mod:`contact` (toes meet the floor), :mod:`camera`, :mod:`scene` (sets, lights, distractors), :mod:`truth`
(joints, angles, masks, events), :mod:`sequence` (one sequence end to end) and :mod:`check` (contact sheets).
"""
