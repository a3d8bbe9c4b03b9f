# Makes a glTF source with a node transform and UVs out of a `motex demo X -o x.glb` (whose node
# has neither), for tests/blender_mesh_cache.sh: the case of issue 16 without shared data.
#   python3 transform_glb.py IN.glb OUT.glb
# Node 0 gets a translation, a rotation (60 degrees about (1, 1, 0)) and a non-uniform scale;
# the morph primitive gets TEXCOORD_0, a planar map of its base positions' x and y into [0, 1].
import json
import math
import struct
import sys

src, dst = sys.argv[1:3]
data = open(src, "rb").read()
magic, version, total = struct.unpack_from("<III", data, 0)
assert magic == 0x46546C67 and version == 2, f"{src}: not a GLB 2"
json_len, json_type = struct.unpack_from("<II", data, 12)
doc = json.loads(data[20:20 + json_len])
bin_at = 20 + json_len
bin_len, bin_type = struct.unpack_from("<II", data, bin_at)
blob = bytearray(data[bin_at + 8:bin_at + 8 + bin_len])

prim = doc["meshes"][0]["primitives"][0]
pos = doc["accessors"][prim["attributes"]["POSITION"]]
view = doc["bufferViews"][pos["bufferView"]]
count = pos["count"]
start = view.get("byteOffset", 0) + pos.get("byteOffset", 0)
xyz = struct.unpack_from(f"<{3 * count}f", blob, start)
lo = [min(xyz[a::3]) for a in range(3)]
hi = [max(xyz[a::3]) for a in range(3)]
uv = []
for i in range(count):
    uv += [(xyz[3 * i] - lo[0]) / max(hi[0] - lo[0], 1e-9), (xyz[3 * i + 1] - lo[1]) / max(hi[1] - lo[1], 1e-9)]
while len(blob) % 4:
    blob.append(0)
doc["bufferViews"].append({"buffer": 0, "byteOffset": len(blob), "byteLength": 8 * count})
blob += struct.pack(f"<{2 * count}f", *uv)
doc["accessors"].append({"bufferView": len(doc["bufferViews"]) - 1, "componentType": 5126, "count": count,
                         "type": "VEC2"})
prim["attributes"]["TEXCOORD_0"] = len(doc["accessors"]) - 1
doc["buffers"][0]["byteLength"] = len(blob)

half = math.radians(60) / 2
axis = [1 / math.sqrt(2), 1 / math.sqrt(2), 0]
node = doc["nodes"][0]
node["translation"] = [0.5, -2.0, 1.25]
node["rotation"] = [axis[0] * math.sin(half), axis[1] * math.sin(half), 0.0, math.cos(half)]
node["scale"] = [3.0, 2.0, 0.5]

text = json.dumps(doc).encode()
text += b" " * (-len(text) % 4)
blob += b"\0" * (-len(blob) % 4)
out = struct.pack("<III", 0x46546C67, 2, 12 + 8 + len(text) + 8 + len(blob))
out += struct.pack("<II", len(text), 0x4E4F534A) + text + struct.pack("<II", len(blob), 0x004E4942) + bytes(blob)
open(dst, "wb").write(out)
