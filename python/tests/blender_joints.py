# SPDX-License-Identifier: BSD-3-Clause
# Independent import check (python/tests/test_export.py), run as
#   blender -b --factory-startup --python blender_joints.py -- JOBS.json OUT.json
# JOBS.json: [{"file": "a.bvh" | "a.glb" | "a.fbx", "frames": F, "fps": 30[, "start": 1, "mesh_frames": [k, ...]]}, ...]. Each file is imported
# into an empty scene with Blender's bundled importer (import_anim.bvh, import_scene.gltf, .fbx), and
# the world position of every bone's head (the joint) is evaluated in each of its F frames. Writes
# {"version": ..., "results": [{"file", "names", "positions" [F][J][3] (Blender's z-up world), "meshes"
# [len(mesh_frames)][N][3] the evaluated mesh's vertices}]}.
import builtins
import json
import sys

# Debian's Blender 3.4.1 runs on Python 3.11, whose open() refuses the mode 'rU' its BVH importer
# passes: drop the 'U' (it meant universal newlines, the default since Python 3).
_open = builtins.open


def _open_without_u(file, mode="r", *args, **kwargs):
    if isinstance(mode, str) and "U" in mode:
        mode = mode.replace("U", "") or "r"
    return _open(file, mode, *args, **kwargs)


builtins.open = _open_without_u

# Its glTF importer (3.4.1) uses np.bool, which numpy 1.24 removed (Debian 12 ships 1.24).
import numpy  # noqa: E402

if not hasattr(numpy, "bool") or numpy.bool is not bool:
    numpy.bool = bool

import bpy  # noqa: E402

jobs_path, out_path = sys.argv[sys.argv.index("--") + 1:][:2]
jobs = json.load(open(jobs_path))
results = []
for job in jobs:
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.render.fps = int(round(job["fps"]))
    scene.render.fps_base = 1.0
    f = job["file"]
    if f.endswith(".bvh"):
        bpy.ops.import_anim.bvh(filepath=f, frame_start=1, use_fps_scale=False, update_scene_fps=False,
                                update_scene_duration=False, rotate_mode="NATIVE")
    elif f.endswith(".fbx"):
        bpy.ops.import_scene.fbx(filepath=f)
    else:
        bpy.ops.import_scene.gltf(filepath=f)
    # Blender 3.4's glTF importer leaves shape-key sliders at 0..1, clamping the negative weights of
    # SMPL's pose correctives (R - I): open them to Blender's limits, as a user would.
    for mesh in bpy.data.meshes:
        if mesh.shape_keys:
            for kb in mesh.shape_keys.key_blocks:
                kb.slider_min, kb.slider_max = -10.0, 10.0
    arm = [o for o in scene.objects if o.type == "ARMATURE"][0]
    action = arm.animation_data.action if arm.animation_data else None
    # The frame of the file's first frame: the job's "start", else the action's first key.
    start = job.get("start", int(round(action.frame_range[0])) if action else 1)
    names = [b.name for b in arm.pose.bones]
    positions = []
    for k in range(job["frames"]):
        scene.frame_set(start + k)
        mw = arm.matrix_world
        positions.append([list(mw @ b.head) for b in arm.pose.bones])
    # Optionally the skinned mesh itself (shape keys and armature evaluated) at a few frames.
    meshes = []
    mesh_obj = [o for o in scene.objects if o.type == "MESH"]
    for k in job.get("mesh_frames", []):
        scene.frame_set(start + k)
        deps = bpy.context.evaluated_depsgraph_get()
        ev = mesh_obj[0].evaluated_get(deps)
        m = ev.to_mesh()
        mw = ev.matrix_world
        meshes.append([list(mw @ v.co) for v in m.vertices])
        ev.to_mesh_clear()
    results.append({"file": f, "names": names, "start": start, "positions": positions, "meshes": meshes})
json.dump({"version": bpy.app.version_string, "results": results}, open(out_path, "w"))
