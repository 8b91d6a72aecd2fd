#!/usr/bin/env python3
"""Writes assets/examples/textured.gltf: the default scene (assets/default.gltf) with the same
geometry, lights and camera, plus texture coordinates and textures — a checker base colour on the
ground (REPEAT, trilinear), a striped base colour on the sphere, a bump normal map (MikkTSpace
tangents: the file has no TANGENT) on the torus, an emissive texture on the icosahedron. Used by the
textured-vs-untextured profile (docs/materials.md) and as an example. Deterministic; standard
library only: python3 tools/make_textured_example.py"""
import base64, json, math, struct, zlib
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
doc = json.loads((ROOT / "assets/default.gltf").read_text())
blob = bytearray(base64.b64decode(doc["buffers"][0]["uri"].split(",", 1)[1]))


def png(w, h, texel):
    rows = b"".join(b"\0" + b"".join(bytes(texel(x, y)) for x in range(w)) for y in range(h))
    chunk = lambda t, d: struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d) & 0xFFFFFFFF)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 6, 0, 0, 0)) + chunk(b"IDAT", zlib.compress(rows, 9)) + chunk(b"IEND", b"")


def accessor_data(i):
    a = doc["accessors"][i]
    v = doc["bufferViews"][a["bufferView"]]
    start = v.get("byteOffset", 0) + a.get("byteOffset", 0)
    n = a["count"]
    return [struct.unpack_from("<3f", blob, start + 12 * k) for k in range(n)]


def add_vec2(values):
    while len(blob) % 4:
        blob.append(0)
    offset = len(blob)
    for u, v in values:
        blob.extend(struct.pack("<2f", u, v))
    doc["bufferViews"].append({"buffer": 0, "byteOffset": offset, "byteLength": 8 * len(values), "target": 34962})
    doc["accessors"].append({"bufferView": len(doc["bufferViews"]) - 1, "componentType": 5126, "count": len(values), "type": "VEC2"})
    return len(doc["accessors"]) - 1


def spherical(p, center):
    d = [p[i] - center[i] for i in range(3)]
    r = math.sqrt(sum(c * c for c in d)) or 1.0
    return (0.5 + math.atan2(d[2], d[0]) / (2 * math.pi), 0.5 - math.asin(max(-1, min(1, d[1] / r))) / math.pi)


images = {
    "checker": png(64, 64, lambda x, y: (235, 230, 220, 255) if (x // 8 + y // 8) % 2 == 0 else (60, 70, 90, 255)),
    "stripes": png(64, 64, lambda x, y: (255, 255, 255, 255) if (x // 4) % 2 == 0 else (255, 190, 120, 255)),
    # Bumps: a height field h = sin·sin, its normal (−∂h/∂x, −∂h/∂y, 1) encoded as (n + 1) / 2.
    "bumps": png(64, 64, lambda x, y: (lambda nx, ny: tuple(int(round((c / math.sqrt(nx * nx + ny * ny + 1) + 1) * 127.5)) for c in (nx, ny, 1.0)) + (255,))(
        -0.8 * math.cos(x / 64 * 8 * math.pi) * math.sin(y / 64 * 8 * math.pi), -0.8 * math.sin(x / 64 * 8 * math.pi) * math.cos(y / 64 * 8 * math.pi))),
    "glow": png(32, 32, lambda x, y: (255, 200, 80, 255) if (x // 4 + y // 4) % 3 == 0 else (0, 0, 0, 255)),
}
doc["images"] = [{"name": k, "uri": "data:image/png;base64," + base64.b64encode(v).decode()} for k, v in images.items()]
doc["samplers"] = [{"magFilter": 9729, "minFilter": 9987, "wrapS": 10497, "wrapT": 10497}]
doc["textures"] = [{"sampler": 0, "source": i, "name": k} for i, k in enumerate(images)]

for m, mesh in enumerate(doc["meshes"]):
    for prim in mesh["primitives"]:
        positions = accessor_data(prim["attributes"]["POSITION"])
        lo = [min(p[i] for p in positions) for i in range(3)]
        hi = [max(p[i] for p in positions) for i in range(3)]
        center = [(lo[i] + hi[i]) / 2 for i in range(3)]
        if mesh["name"] == "Ground":
            uv = [(p[0] / 2.0, p[2] / 2.0) for p in positions]
        else:
            uv = [spherical(p, center) for p in positions]
        prim["attributes"]["TEXCOORD_0"] = add_vec2(uv)
materials = {mat["name"]: mat for mat in doc["materials"]}
materials["Ground"].setdefault("pbrMetallicRoughness", {})["baseColorTexture"] = {"index": 0}
materials["GlossyRed"].setdefault("pbrMetallicRoughness", {})["baseColorTexture"] = {"index": 1}
materials["MatteOchre"]["normalTexture"] = {"index": 2, "scale": 1.0}
materials["BluePbr"]["emissiveTexture"] = {"index": 3}
materials["BluePbr"]["emissiveFactor"] = [0.6, 0.6, 0.6]
doc["buffers"][0]["byteLength"] = len(blob)
doc["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64.b64encode(bytes(blob)).decode()
doc.setdefault("asset", {})["generator"] = "illume tools/make_textured_example.py"
out = ROOT / "assets/examples/textured.gltf"
out.write_text(json.dumps(doc, indent=1) + "\n")
print(f"wrote {out} ({out.stat().st_size} bytes)")
