# SPDX-License-Identifier: MIT
# Run by Blender: blender -b --factory-startup --python blender_sample.py -- JOB.json OUT.json
# JOB.json: a list of {"kind": "gltf", "file", "object", "times": [glTF s],
# "shading"} or {"kind": "bvh", "file", "frames": [1-based frame]}. Each
# file is imported into an empty scene with Blender's bundled importer
# (io_scene_gltf2, io_anim_bvh) and the object's world matrix (the BVH
# root bone's for a BVH) is sampled; OUT.json gets per job the samples
# [x, y, z, qw, qx, qy, qz] in Blender's frame (Z up, metres) and the
# object's custom properties.
import builtins
import json
import math
import sys

import bpy

# Two defects of Debian 12's blender 3.4.1 with its Python 3.11 and numpy
# 1.24, patched here as a user would have to:
# - io_scene_gltf2's mesh import uses np.bool (removed in numpy 1.24) with
#   the default shading "NORMALS"; the jobs pass another shading instead.
# - io_anim_bvh opens the file with mode 'rU' (removed in Python 3.11).
import io_anim_bvh.import_bvh as import_bvh  # noqa: E402

import_bvh.open = lambda path, mode="r", *a, **k: builtins.open(path, mode.replace("U", ""), *a, **k)

job_path, out_path = sys.argv[sys.argv.index("--") + 1:][:2]
results = []
for job in json.load(open(job_path)):
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    samples = []
    props = {}
    if job["kind"] == "gltf":
        bpy.ops.import_scene.gltf(filepath=job["file"], import_shading=job.get("shading", "NORMALS"))
        obj = bpy.data.objects[job["object"]]
        props = {k: obj[k] for k in obj.keys() if isinstance(obj[k], (str, int, float))}
        fps = scene.render.fps / scene.render.fps_base
        for t in job["times"]:
            frame = t * fps  # the importer puts glTF time t at frame t * fps
            whole = math.floor(frame)
            scene.frame_set(whole, subframe=frame - whole)
            m = obj.matrix_world
            q = m.to_quaternion()
            samples.append([*m.translation, q.w, q.x, q.y, q.z])
    else:
        bpy.ops.import_anim.bvh(filepath=job["file"], update_scene_fps=True, use_fps_scale=False,
                                frame_start=1)
        arm = next(o for o in bpy.data.objects if o.type == "ARMATURE")
        bone = arm.pose.bones[0]
        props = {"fps": scene.render.fps / scene.render.fps_base, "bone": bone.name}
        for f in job["frames"]:
            scene.frame_set(f)
            m = arm.matrix_world @ bone.matrix
            q = m.to_quaternion()
            samples.append([*m.translation, q.w, q.x, q.y, q.z])
    results.append({"samples": samples, "props": props})
json.dump(results, open(out_path, "w"))
