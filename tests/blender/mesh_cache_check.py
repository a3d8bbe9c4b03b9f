# Runs inside Blender (3.4, Debian's package): imports a base mesh, applies a `motex synth` PC2
# with the Mesh Cache modifier set up as README "Blender" says, and compares the evaluated
# vertices with the PC2's samples at several scene frames.
#   blender -b --factory-startup --python-exit-code 1 --python mesh_cache_check.py -- \
#       BASE.obj|BASE.glb|BASE.gltf OUT.pc2 FPS [WORLD.pc2]
# OBJ (`motex export-base -o base.obj`): Blender's OBJ importer keeps the file's coordinates in
# the mesh and puts its Y-up -> Z-up rotation on the object, so the PC2 applies as is.
# glTF (`motex export-base -o base.glb`, or the glTF source itself): the importer converts the
# mesh data to Z-up, (x, y, z) -> (x, -z, y), and the node matrix to the object; the modifier is
# given the axes that convert the PC2 the same way: Forward +Z, Up -Y (found by trying all 36
# pairs on Blender 3.4.1: the only one giving (x, -z, y); an importer's "Y up" pair, Forward -Z
# Up +Y, gives (x, -z, -y)). Its mesh keeps the
# glTF's vertex order (checked: every compared vertex is the PC2's, index by index) and count
# when every vertex is in a face (the importer keeps the indexed ones: np.unique of the indices).
# WORLD.pc2 (`motex synth --space world`, same seed and length): the evaluated vertices through
# the object's matrix_world must be its samples, converted to Z-up.
# Exits 1 (an exception) on any mismatch. Scene frame f shows PC2 sample f - 1: the PC2 starts
# at frame 0 (header start 0, sample rate 1) and the modifier's Frame Start is set to 1.
import math
import struct
import sys

import bpy
from mathutils import Vector

args = sys.argv[sys.argv.index("--") + 1:]
base, pc2, fps = args[:3]
world_pc2 = args[3] if len(args) > 3 else None
fps = float(fps)
gltf = base.lower().endswith((".glb", ".gltf"))


def read_pc2(path):
    with open(path, "rb") as f:
        data = f.read()
    magic, version, points, start, rate, samples = struct.unpack_from("<12siiffi", data, 0)
    assert magic == b"POINTCACHE2\0" and version == 1, f"{path}: not a PC2"
    assert start == 0.0 and rate == 1.0, f"{path}: PC2 start {start}, sample rate {rate}: expected 0 and 1"
    assert len(data) == 32 + samples * points * 12, f"{path}: PC2 size does not match its header"
    return data, points, samples


def sample(data, points, k, i):
    x, y, z = struct.unpack_from("<3f", data, 32 + (k * points + i) * 12)
    return (x, -z, y) if gltf else (x, y, z)   # glTF is Y-up: what the importer did to the mesh


def extent(data, points):
    lo = [min(sample(data, points, 0, i)[a] for i in range(points)) for a in range(3)]
    hi = [max(sample(data, points, 0, i)[a] for i in range(points)) for a in range(3)]
    return max(1e-30, math.dist(lo, hi))


data, points, samples = read_pc2(pc2)
bpy.ops.wm.read_factory_settings(use_empty=True)
if gltf:
    # Shading "Smooth": Blender 3.4.1's default ("Use Normal Data") calls numpy's np.bool, which
    # numpy 1.24 (Debian 12) no longer has, and the import fails. It changes no vertex.
    bpy.ops.import_scene.gltf(filepath=base, import_shading="SMOOTH")
else:
    bpy.ops.wm.obj_import(filepath=base)   # Blender >= 3.2 (the C++ OBJ importer)
objects = [o for o in bpy.context.scene.objects if o.type == "MESH"]
assert len(objects) == 1, f"expected one mesh object, got {len(objects)}"
obj = objects[0]
assert len(obj.data.vertices) == points, f"base has {len(obj.data.vertices)} vertices, PC2 {points}"
print(f"uv layers: {len(obj.data.uv_layers)}")

mod = obj.modifiers.new("motex", "MESH_CACHE")
mod.cache_format = "PC2"
mod.filepath = pc2
mod.frame_start = 1.0   # scene frame 1 shows sample 0
if gltf:   # the PC2 is in glTF's Y-up axes, as the mesh was before the importer converted it
    mod.forward_axis = "POS_Z"
    mod.up_axis = "NEG_Y"
scene = bpy.context.scene
scene.render.fps = round(fps)
scene.render.fps_base = round(fps) / fps
scene.frame_start = 1
scene.frame_end = samples

world = read_pc2(world_pc2) if world_pc2 else None
if world:
    assert world[1:] == (points, samples), "the world-space PC2 differs in vertices or samples"
tolerance = 1e-6 * extent(data, points)
world_tolerance = 1e-5 * extent(world[0], points) if world else 0
for frame in sorted({1, 2, samples // 2 + 1, samples}):
    scene.frame_set(frame)
    evaluated = obj.evaluated_get(bpy.context.evaluated_depsgraph_get())
    mesh = evaluated.to_mesh()
    worst = max(max(abs(a - b) for a, b in zip(v.co, sample(data, points, frame - 1, i)))
                for i, v in enumerate(mesh.vertices))
    line = f"scene frame {frame}: PC2 sample {frame - 1}, largest vertex difference {worst:.3g}"
    worst_world = 0
    if world:
        to_world = evaluated.matrix_world
        worst_world = max(max(abs(a - b) for a, b in zip(to_world @ Vector(v.co), sample(world[0], points, frame - 1, i)))
                          for i, v in enumerate(mesh.vertices))
        line += f", through matrix_world vs the world PC2 {worst_world:.3g}"
    evaluated.to_mesh_clear()
    print(line)
    assert worst <= tolerance, f"scene frame {frame} differs from PC2 sample {frame - 1} by {worst}"
    assert worst_world <= world_tolerance, \
        f"scene frame {frame}: matrix_world @ vertex differs from the world PC2 by {worst_world}"
print(f"mesh cache check: ok ({base}: {points} vertices, {samples} samples, {scene.render.fps} fps"
      f"{', world space checked' if world else ''})")
