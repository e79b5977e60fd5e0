# Blender's own importers read mocap's figure files as we meant them.
#
#   blender -b --factory-startup --python tests/blender/import_check.py -- \
#       FILE.bvh FILE.glb EXPECTED.json
#
# EXPECTED.json (figure_io/write_sample_files.cc) holds, for a few frames, every segment's
# joint centre and world rotation (world_from_segment) in the files' axes (Y up) and metres,
# and the markers' positions (null: hidden). Each file is imported into an empty scene with the
# importer's defaults (both turn Y up into Blender's Z up the same way: Blender (x, y, z) =
# file (x, -z, y)), the frames are sampled, and the imported joints are compared:
#   - BVH (bpy.ops.import_anim.bvh, global_scale = 1 / the file's units per metre): BVH frame f
#     is Blender frame 1 + f. A pose bone keeps Blender's rest orientation (pointing head to
#     tail), so the segment's rotation is the pose bone's world rotation times the inverse of its
#     rest world rotation (in our zero pose every segment frame is parallel to the world, so this
#     is world_from_segment); its position is the bone's head.
#   - glTF (bpy.ops.import_scene.gltf): every node an object named as the node; keyframe t s is
#     frame t * fps, so the scene's fps is set to the file's rate first and keyframe f is frame
#     f. The object's world matrix is compared directly; a hidden marker must be scaled to 0.
# Tolerances: 0.01 mm and 0.001 deg. The files carry 6 decimals (BVH: 1e-8 m, 2e-8 rad per
# value) or float32 (glTF: 1e-7 relative, i.e. 3e-7 m at 3 m), and Blender keeps its curves in
# float32, so a correct import lands within about 1e-6 m and 1e-4 deg (measured: see the
# printed worst errors); a wrong axis, order, sign, unit or frame offset misses by centimetres
# and degrees.
# Exit status 0 when every comparison holds, 1 otherwise (each mismatch printed).

import json
import math
import sys
import traceback

import bpy
from mathutils import Matrix, Quaternion, Vector

TOLERANCE_M = 1e-5
TOLERANCE_DEG = 1e-3
BLENDER_FROM_FILE = Matrix(((1, 0, 0), (0, 0, -1), (0, 1, 0)))


class Comparison:
    def __init__(self, label):
        self.label = label
        self.worst_m = 0.0
        self.worst_deg = 0.0
        self.count = 0
        self.failures = []

    def position(self, where, got, expected_file):
        expected = BLENDER_FROM_FILE @ Vector(expected_file)
        error = (Vector(got) - expected).length
        self.worst_m = max(self.worst_m, error)
        self.count += 1
        if not error <= TOLERANCE_M:
            self.failures.append(f"{where}: position {tuple(got)} vs expected {tuple(expected)} "
                                 f"({error * 1000:.4f} mm off)")

    def rotation(self, where, got_matrix, expected_wxyz):
        expected = BLENDER_FROM_FILE @ Quaternion(expected_wxyz).to_matrix() @ BLENDER_FROM_FILE.transposed()
        # The angle between the two from their matrices' difference in Python's doubles:
        # |R1 - R2| (Frobenius) = 2 sqrt(2) sin(angle / 2). (A quaternion's angle, 2 acos(w) in
        # mathutils' float32, cannot see less than about 0.04 deg.)
        difference = math.sqrt(sum((got_matrix[i][j] - expected[i][j]) ** 2 for i in range(3) for j in range(3)))
        error = math.degrees(2 * math.asin(min(1.0, difference / (2 * math.sqrt(2)))))
        self.worst_deg = max(self.worst_deg, error)
        self.count += 1
        if not error <= TOLERANCE_DEG:
            self.failures.append(f"{where}: rotation off by {error:.4f} deg")

    def report(self):
        print(f"{self.label}: {self.count} comparisons, worst {self.worst_m * 1000:.6f} mm, "
              f"{self.worst_deg:.6f} deg, {len(self.failures)} mismatches")
        for f in self.failures[:40]:
            print(f"  {self.label}: {f}")
        return not self.failures


def empty_scene():
    bpy.ops.wm.read_factory_settings(use_empty=True)


def allow_bvh_importer_on_python_311():
    # Debian's Blender 3.4 runs on the system's Python 3.11, which dropped open()'s 'U' mode,
    # and its BVH importer still opens files with 'rU' (upstream Blender bundles Python 3.10).
    # The importer module looks `open` up in its globals first: give it one without 'U'.
    import builtins
    import io_anim_bvh.import_bvh as importer

    def open_without_u(file, mode='r', *args, **kwargs):
        return builtins.open(file, mode.replace('U', ''), *args, **kwargs)

    if sys.version_info >= (3, 11):
        importer.open = open_without_u


def check_bvh(path, expected):
    empty_scene()
    allow_bvh_importer_on_python_311()
    scale = 1.0 / expected["bvh_units_per_metre"]
    result = bpy.ops.import_anim.bvh(filepath=path, global_scale=scale, frame_start=1, rotate_mode='NATIVE')
    if result != {'FINISHED'}:
        raise RuntimeError(f"{path}: BVH import failed: {result}")
    armatures = [o for o in bpy.context.scene.objects if o.type == 'ARMATURE']
    if len(armatures) != 1:
        raise RuntimeError(f"{path}: expected one armature, got {len(armatures)}")
    armature = armatures[0]
    c = Comparison("bvh")
    names = expected["samples"][0]["segments"].keys()
    missing = [n for n in names if n not in armature.pose.bones]
    if missing:
        c.failures.append(f"bones missing: {missing}")
    for sample in expected["samples"]:
        frame = sample["frame"]
        bpy.context.scene.frame_set(1 + frame)
        for name, want in sample["segments"].items():
            if name not in armature.pose.bones:
                continue
            bone = armature.pose.bones[name]
            world = armature.matrix_world @ bone.matrix
            rest = armature.matrix_world @ bone.bone.matrix_local
            _, world_rotation, _ = world.decompose()
            _, rest_rotation, _ = rest.decompose()
            where = f"frame {frame} {name}"
            c.position(where, world.translation, want["position"])
            c.rotation(where, (world_rotation @ rest_rotation.inverted()).to_matrix(), want["rotation_wxyz"])
    return c.report()


def allow_gltf_importer_on_numpy_124():
    # Debian's Blender 3.4 uses the system's NumPy 1.24, which removed the alias np.bool that
    # its glTF importer still uses (to guess flat faces, with the default shading option).
    import numpy
    if "bool" not in numpy.__dict__:
        numpy.bool = numpy.bool_


def check_glb(path, expected):
    empty_scene()
    allow_gltf_importer_on_numpy_124()
    bpy.context.scene.render.fps = int(round(expected["rate_hz"]))
    bpy.context.scene.render.fps_base = 1.0
    if abs(bpy.context.scene.render.fps - expected["rate_hz"]) > 1e-9:
        raise RuntimeError("the check needs an integer frame rate")
    result = bpy.ops.import_scene.gltf(filepath=path)
    if result != {'FINISHED'}:
        raise RuntimeError(f"{path}: glTF import failed: {result}")
    objects = bpy.data.objects
    c = Comparison("glb")
    first = expected["samples"][0]
    missing = [n for n in list(first["segments"]) + list(first["markers"]) if n not in objects]
    if missing:
        c.failures.append(f"objects missing: {missing}")
    for sample in expected["samples"]:
        frame = sample["frame"]
        bpy.context.scene.frame_set(frame)
        for name, want in sample["segments"].items():
            if name not in objects:
                continue
            world = objects[name].matrix_world
            where = f"frame {frame} {name}"
            c.position(where, world.translation, want["position"])
            c.rotation(where, world.to_3x3().normalized(), want["rotation_wxyz"])
        for name, want in sample["markers"].items():
            if name not in objects:
                continue
            world = objects[name].matrix_world
            where = f"frame {frame} marker {name}"
            if want is None:
                size = world.to_3x3().determinant()
                c.count += 1
                if abs(size) > 1e-12:
                    c.failures.append(f"{where}: hidden, yet shown (scale determinant {size})")
            else:
                c.position(where, world.translation, want)
    return c.report()


def main():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    if len(argv) != 3:
        print("usage: blender -b --factory-startup --python tests/blender/import_check.py -- "
              "FILE.bvh FILE.glb EXPECTED.json", file=sys.stderr)
        return 2
    bvh_path, glb_path, expected_path = argv
    with open(expected_path) as f:
        expected = json.load(f)
    print(f"Blender {bpy.app.version_string}: {len(expected['samples'])} frames of "
          f"{len(expected['samples'][0]['segments'])} segments from {expected_path}")
    ok = check_bvh(bvh_path, expected)
    ok = check_glb(glb_path, expected) and ok
    print("import check: " + ("PASSED" if ok else "FAILED"))
    return 0 if ok else 1


if __name__ == "__main__":
    try:
        status = main()
    except Exception:
        traceback.print_exc()
        status = 1
    sys.stdout.flush()
    sys.exit(status)
