# Runs inside Blender (3.4, Debian's package): imports the base mesh `motex export-base` wrote,
# applies a `motex synth` PC2 with the Mesh Cache modifier set up as README "Blender" says, and
# compares the evaluated vertices with the PC2's samples at several scene frames.
#   blender -b --factory-startup --python-exit-code 1 --python mesh_cache_check.py -- BASE.obj OUT.pc2 FPS
# Exits 1 (an exception) on any mismatch. Scene frame f shows PC2 sample f - 1: the PC2 starts
# at frame 0 (header start 0, sample rate 1) and the modifier's Frame Start is set to 1.
import math
import struct
import sys

import bpy

base, pc2, fps = sys.argv[sys.argv.index("--") + 1:][:3]
fps = float(fps)

with open(pc2, "rb") as f:
    data = f.read()
magic, version, points, start, rate, samples = struct.unpack_from("<12siiffi", data, 0)
assert magic == b"POINTCACHE2\0" and version == 1, "not a PC2"
assert start == 0.0 and rate == 1.0, f"PC2 start {start}, sample rate {rate}: expected 0 and 1"
assert len(data) == 32 + samples * points * 12, "PC2 size does not match its header"


def sample(k, i):
    return struct.unpack_from("<3f", data, 32 + (k * points + i) * 12)


bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.wm.obj_import(filepath=base)   # Blender >= 3.2 (the C++ OBJ importer)
objects = [o for o in bpy.context.scene.objects if o.type == "MESH"]
assert len(objects) == 1, f"expected one mesh object, got {len(objects)}"
obj = objects[0]
assert len(obj.data.vertices) == points, f"base has {len(obj.data.vertices)} vertices, PC2 {points}"

mod = obj.modifiers.new("motex", "MESH_CACHE")
mod.cache_format = "PC2"
mod.filepath = pc2
mod.frame_start = 1.0   # scene frame 1 shows sample 0
scene = bpy.context.scene
scene.render.fps = round(fps)
scene.render.fps_base = round(fps) / fps
scene.frame_start = 1
scene.frame_end = samples

lo = [min(sample(0, i)[a] for i in range(points)) for a in range(3)]
hi = [max(sample(0, i)[a] for i in range(points)) for a in range(3)]
tolerance = 1e-6 * max(1e-9, math.dist(lo, hi))
for frame in sorted({1, 2, samples // 2 + 1, samples}):
    scene.frame_set(frame)
    evaluated = obj.evaluated_get(bpy.context.evaluated_depsgraph_get())
    mesh = evaluated.to_mesh()
    worst = max(max(abs(a - b) for a, b in zip(v.co, sample(frame - 1, i))) for i, v in enumerate(mesh.vertices))
    evaluated.to_mesh_clear()
    print(f"scene frame {frame}: PC2 sample {frame - 1}, largest vertex difference {worst:.3g}")
    assert worst <= tolerance, f"scene frame {frame} differs from PC2 sample {frame - 1} by {worst}"
print(f"mesh cache check: ok ({points} vertices, {samples} samples, {scene.render.fps} fps)")
