#!/usr/bin/env python3
"""Generates the glTF assets shipped with illume (python3 standard library only).

    python3 tools/make_assets.py          # writes assets/default.gltf, assets/examples/conventions.gltf

Both files are single .gltf files with the binary buffer embedded as a base64 data URI. Their extras
follow docs/scene-conventions.md: materials carry ka/kd/ks/shininess, scenes carry ambient and
background, lights carry attenuation and spotExponent.
"""

import base64
import json
import math
import os
import re
import struct

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# --- small vector helpers ---------------------------------------------------------------------


def sub(a, b):
    return [a[0] - b[0], a[1] - b[1], a[2] - b[2]]


def cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def normalize(v):
    n = math.sqrt(sum(x * x for x in v))
    return [x / n for x in v]


def quat_from_matrix(x, y, z):
    """Unit quaternion [x, y, z, w] of the rotation whose matrix has columns x, y, z."""
    m00, m11, m22 = x[0], y[1], z[2]
    t = m00 + m11 + m22
    if t > 0:
        s = 2 * math.sqrt(t + 1)
        q = [(y[2] - z[1]) / s, (z[0] - x[2]) / s, (x[1] - y[0]) / s, s / 4]
    elif m00 > m11 and m00 > m22:
        s = 2 * math.sqrt(1 + m00 - m11 - m22)
        q = [s / 4, (y[0] + x[1]) / s, (z[0] + x[2]) / s, (y[2] - z[1]) / s]
    elif m11 > m22:
        s = 2 * math.sqrt(1 + m11 - m00 - m22)
        q = [(y[0] + x[1]) / s, s / 4, (z[1] + y[2]) / s, (z[0] - x[2]) / s]
    else:
        s = 2 * math.sqrt(1 + m22 - m00 - m11)
        q = [(z[0] + x[2]) / s, (z[1] + y[2]) / s, s / 4, (x[1] - y[0]) / s]
    return [round(c, 6) + 0.0 for c in normalize(q)]  # + 0.0 turns -0.0 into 0.0


def look_along(direction, up=(0.0, 1.0, 0.0)):
    """Rotation taking the node's -Z to `direction` (and +Y towards `up`), as glTF cameras/lights use."""
    z = normalize([-c for c in direction])
    if abs(sum(a * b for a, b in zip(z, up))) > 0.999:
        up = (0.0, 0.0, -1.0)
    x = normalize(cross(list(up), z))
    return quat_from_matrix(x, cross(z, x), z)


def look_at(eye, target):
    return look_along(sub(target, eye))


# --- geometry ---------------------------------------------------------------------------------


def uv_sphere(radius, segments, rings):
    pos, nrm, idx = [], [], []
    for r in range(rings + 1):
        phi = math.pi * r / rings
        for s in range(segments + 1):
            theta = 2 * math.pi * s / segments
            n = [math.sin(phi) * math.cos(theta), math.cos(phi), -math.sin(phi) * math.sin(theta)]
            nrm.append(n)
            pos.append([radius * c for c in n])
    for r in range(rings):
        for s in range(segments):
            a, b = r * (segments + 1) + s, (r + 1) * (segments + 1) + s
            if r != 0:
                idx += [a, b, a + 1]
            if r != rings - 1:
                idx += [a + 1, b, b + 1]
    return pos, nrm, idx


def torus(major, minor, segments, sides):
    pos, nrm, idx = [], [], []
    for i in range(segments + 1):
        u = 2 * math.pi * i / segments
        for j in range(sides + 1):
            v = 2 * math.pi * j / sides
            n = [math.cos(v) * math.cos(u), math.sin(v), -math.cos(v) * math.sin(u)]
            nrm.append(n)
            pos.append([(major + minor * math.cos(v)) * math.cos(u), minor * math.sin(v),
                        -(major + minor * math.cos(v)) * math.sin(u)])
    for i in range(segments):
        for j in range(sides):
            a, b = i * (sides + 1) + j, (i + 1) * (sides + 1) + j
            idx += [a, b, b + 1, a, b + 1, a + 1]
    return pos, nrm, idx


def grid_plane(size, cells):
    """A square in the XZ plane facing +Y, subdivided so Gouraud shading can follow spotlights."""
    pos, nrm, idx = [], [], []
    for i in range(cells + 1):
        for j in range(cells + 1):
            pos.append([size * (j / cells - 0.5), 0.0, size * (0.5 - i / cells)])
            nrm.append([0.0, 1.0, 0.0])
    for i in range(cells):
        for j in range(cells):
            a, b = i * (cells + 1) + j, (i + 1) * (cells + 1) + j
            idx += [a, a + 1, b + 1, a, b + 1, b]
    return pos, nrm, idx


def icosahedron_flat(radius):
    """Flat-shaded: three unshared vertices per face, each with the face normal."""
    t = (1 + math.sqrt(5)) / 2
    v = [normalize(p) for p in [[-1, t, 0], [1, t, 0], [-1, -t, 0], [1, -t, 0], [0, -1, t], [0, 1, t],
                                [0, -1, -t], [0, 1, -t], [t, 0, -1], [t, 0, 1], [-t, 0, -1], [-t, 0, 1]]]
    faces = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4), (11, 10, 2),
             (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8), (3, 8, 9), (4, 9, 5),
             (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    pos, nrm = [], []
    for f in faces:
        corners = [[radius * c for c in v[k]] for k in f]
        n = normalize(cross(sub(corners[1], corners[0]), sub(corners[2], corners[0])))
        pos += corners
        nrm += [n, n, n]
    return pos, nrm, list(range(len(pos)))


def cube_shared(half):
    """8 shared corners, no normals: the loader derives flat face normals (see the conventions)."""
    pos = [[x * half, y * half, z * half] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    idx = []
    for a, b, c, d in quads:
        idx += [a, b, c, a, c, d]
    return pos, None, idx


# --- glTF writing -----------------------------------------------------------------------------


class Gltf:
    def __init__(self):
        self.bin = bytearray()
        self.doc = {"asset": {"version": "2.0", "generator": "illume tools/make_assets.py"},
                    "scene": 0, "scenes": [], "nodes": [], "meshes": [], "materials": [],
                    "accessors": [], "bufferViews": []}

    def _accessor(self, data, fmt, component, type_, target, with_bounds=False):
        while len(self.bin) % 4:
            self.bin.append(0)
        flat = [x for item in data for x in (item if isinstance(item, list) else [item])]
        raw = struct.pack("<%d%s" % (len(flat), fmt), *flat)
        self.doc["bufferViews"].append({"buffer": 0, "byteOffset": len(self.bin), "byteLength": len(raw), "target": target})
        self.bin += raw
        acc = {"bufferView": len(self.doc["bufferViews"]) - 1, "componentType": component, "count": len(data), "type": type_}
        if with_bounds:
            acc["min"] = [round(min(p[k] for p in data), 6) for k in range(3)]
            acc["max"] = [round(max(p[k] for p in data), 6) for k in range(3)]
        self.doc["accessors"].append(acc)
        return len(self.doc["accessors"]) - 1

    def mesh(self, name, geometry, material=None):
        pos, nrm, idx = geometry
        attributes = {"POSITION": self._accessor(pos, "f", 5126, "VEC3", 34962, True)}
        if nrm is not None:
            attributes["NORMAL"] = self._accessor(nrm, "f", 5126, "VEC3", 34962)
        fmt, component = ("B", 5121) if len(pos) <= 256 else ("H", 5123) if len(pos) <= 65536 else ("I", 5125)
        primitive = {"attributes": attributes, "indices": self._accessor(idx, fmt, component, "SCALAR", 34963)}
        if material is not None:
            primitive["material"] = material
        self.doc["meshes"].append({"name": name, "primitives": [primitive]})
        return len(self.doc["meshes"]) - 1

    def add(self, key, value):
        self.doc.setdefault(key, []).append(value)
        return len(self.doc[key]) - 1

    def light(self, light):
        self.doc.setdefault("extensionsUsed", ["KHR_lights_punctual"])
        lights = self.doc.setdefault("extensions", {}).setdefault("KHR_lights_punctual", {"lights": []})["lights"]
        lights.append(light)
        return len(lights) - 1

    def write(self, path):
        self.doc["buffers"] = [{"byteLength": len(self.bin),
                                "uri": "data:application/octet-stream;base64," + base64.b64encode(bytes(self.bin)).decode()}]
        text = json.dumps(self.doc, indent=2)
        # Keep short numeric arrays on one line so the JSON reads like a scene description.
        text = re.sub(r"\[\s+([-0-9.eE,\s]+?)\s+\]", lambda m: "[" + re.sub(r"\s+", " ", m.group(1)) + "]", text)
        os.makedirs(os.path.dirname(path), exist_ok=True)
        with open(path, "w") as f:
            f.write(text + "\n")
        print("wrote", os.path.relpath(path, ROOT), "(%d bytes)" % len(text))


def light_node(g, name, light, position, target=None):
    node = {"name": name, "translation": position, "extensions": {"KHR_lights_punctual": {"light": g.light(light)}}}
    if target is not None:
        node["rotation"] = look_at(position, target)
    return g.add("nodes", node)


def default_scene():
    g = Gltf()
    glossy = g.add("materials", {"name": "GlossyRed", "extras": {"kd": [0.70, 0.10, 0.08], "ks": [0.6, 0.6, 0.6], "shininess": 150}})
    matte = g.add("materials", {"name": "MatteOchre", "extras": {"kd": [0.80, 0.62, 0.25], "ks": [0, 0, 0], "shininess": 1}})
    pbr = g.add("materials", {"name": "BluePbr", "pbrMetallicRoughness": {"baseColorFactor": [0.12, 0.30, 0.75, 1], "roughnessFactor": 0.4}})
    ground = g.add("materials", {"name": "Ground", "extras": {"kd": [0.45, 0.46, 0.48], "ks": [0.08, 0.08, 0.08], "shininess": 12}})
    nodes = [
        g.add("nodes", {"name": "Sphere", "mesh": g.mesh("Sphere", uv_sphere(1.0, 48, 24), glossy), "translation": [-1.5, 1.0, 0.2]}),
        g.add("nodes", {"name": "Torus", "mesh": g.mesh("Torus", torus(0.75, 0.3, 48, 24), pbr), "translation": [1.7, 0.3, 0.9]}),
        g.add("nodes", {"name": "Icosahedron", "mesh": g.mesh("Icosahedron", icosahedron_flat(0.85), matte),
                        "translation": [0.4, 0.85, -1.6], "rotation": look_along([0.3, -0.2, -1.0])}),
        g.add("nodes", {"name": "Ground", "mesh": g.mesh("Ground", grid_plane(24.0, 64), ground)}),
    ]
    eye = [0.0, 3.4, 7.6]
    cam = g.add("cameras", {"name": "Main", "type": "perspective", "perspective": {"yfov": 0.8, "znear": 0.1, "zfar": 100}})
    nodes.append(g.add("nodes", {"name": "Camera", "camera": cam, "translation": eye, "rotation": look_at(eye, [0.0, 0.6, 0.0])}))
    sun_dir = [-0.45, -1.0, -0.35]
    nodes.append(g.add("nodes", {"name": "Sun", "rotation": look_along(sun_dir),
                                 "extensions": {"KHR_lights_punctual": {"light": g.light(
                                     {"name": "Sun", "type": "directional", "color": [1.0, 0.96, 0.9], "intensity": 0.18})}}}))
    nodes.append(light_node(g, "Fill", {"name": "Fill", "type": "point", "color": [1.0, 0.85, 0.7], "intensity": 0.4,
                                        "extras": {"attenuation": [1, 0, 0.02]}}, [2.8, 3.0, 3.0]))
    nodes.append(light_node(g, "KeySpot", {"name": "KeySpot", "type": "spot", "color": [0.75, 0.85, 1.0], "intensity": 9.0, "range": 20,
                                           "spot": {"innerConeAngle": 0.22, "outerConeAngle": 0.42}}, [-3.5, 4.5, 2.5], [-1.3, 0.6, 0.0]))
    nodes.append(light_node(g, "TorusSpot", {"name": "TorusSpot", "type": "spot", "color": [1.0, 0.9, 0.75], "intensity": 10.0,
                                             "spot": {"outerConeAngle": 0.5}, "extras": {"spotExponent": 20}},
                            [3.0, 4.2, -1.2], [1.6, 0.2, 0.8]))
    g.doc["scenes"].append({"name": "Default", "nodes": nodes,
                            "extras": {"ambient": [0.05, 0.05, 0.06], "background": [0.05, 0.06, 0.08]}})
    return g


def conventions_example():
    g = Gltf()
    g.doc["extensionsUsed"] = ["KHR_materials_specular"]
    classic = g.add("materials", {"name": "ClassicExtras", "extras": {"ka": [0.2, 0.05, 0.05], "kd": [0.8, 0.2, 0.2], "ks": [0.5, 0.5, 0.5], "shininess": 64}})
    pbr_only = g.add("materials", {"name": "PbrOnly", "doubleSided": True,
                                   "pbrMetallicRoughness": {"baseColorFactor": [0.6, 0.6, 0.6, 1], "roughnessFactor": 0.5}})
    specular = g.add("materials", {"name": "PbrSpecularPlusShininess",
                        "pbrMetallicRoughness": {"baseColorFactor": [0.2, 0.6, 0.3, 1], "roughnessFactor": 0.33},
                        "extensions": {"KHR_materials_specular": {"specularFactor": 0.5, "specularColorFactor": [1.0, 0.9, 0.8]}},
                        "extras": {"shininess": 200}})
    nodes = [
        g.add("nodes", {"name": "Plane", "mesh": g.mesh("Plane", grid_plane(6.0, 8), pbr_only)}),
        g.add("nodes", {"name": "Cube", "mesh": g.mesh("Cube", cube_shared(0.5), classic), "translation": [0, 0.5, 0]}),
        # No material: the loader appends glTF's default material for it.
        g.add("nodes", {"name": "CubeDefault", "mesh": g.mesh("CubeDefault", cube_shared(0.25)), "translation": [1.5, 0.25, 0.5]}),
        g.add("nodes", {"name": "CubeSpecular", "mesh": g.mesh("CubeSpecular", cube_shared(0.3), specular),
                        "translation": [-1.4, 0.3, 0.9], "rotation": look_along([1, 0, -1])}),
    ]
    eye = [3.0, 3.0, 4.0]
    cam = g.add("cameras", {"name": "View", "type": "perspective", "perspective": {"yfov": 0.7, "znear": 0.05}})
    nodes.append(g.add("nodes", {"name": "View", "camera": cam, "translation": eye, "rotation": look_at(eye, [0, 0.3, 0])}))
    top = g.add("cameras", {"name": "Top", "type": "orthographic", "orthographic": {"xmag": 3, "ymag": 3, "znear": 0, "zfar": 20}})
    nodes.append(g.add("nodes", {"name": "Top", "camera": top, "translation": [0, 10, 0], "rotation": look_along([0, -1, 0])}))
    nodes.append(g.add("nodes", {"name": "Sun", "rotation": look_along([-0.3, -1, -0.5]), "extensions": {"KHR_lights_punctual": {
        "light": g.light({"name": "Sun", "type": "directional", "intensity": 0.3})}}}))
    nodes.append(light_node(g, "PolyPoint", {"name": "PolyPoint", "type": "point", "color": [1, 0.8, 0.6], "intensity": 0.5,
                                             "extras": {"attenuation": [1, 0.1, 0.05]}}, [2, 2, 1]))
    nodes.append(light_node(g, "KhrPoint", {"name": "KhrPoint", "type": "point", "intensity": 1, "range": 6}, [-2, 1.5, 1.5]))
    nodes.append(light_node(g, "SmoothSpot", {"name": "SmoothSpot", "type": "spot", "intensity": 3, "range": 12,
                                              "spot": {"innerConeAngle": 0.2, "outerConeAngle": 0.4}}, [-1.5, 3, -1.5], [0, 0, 0]))
    nodes.append(light_node(g, "ExponentSpot", {"name": "ExponentSpot", "type": "spot", "intensity": 0.45, "spot": {"outerConeAngle": 0.5},
                                                "extras": {"spotExponent": 10, "attenuation": [1, 0, 0]}}, [1.5, 3, -1.5], [0.5, 0, 0]))
    g.doc["scenes"].append({"name": "Conventions", "nodes": nodes,
                            "extras": {"ambient": [0.04, 0.04, 0.05], "background": [0.1, 0.1, 0.12]}})
    return g


if __name__ == "__main__":
    default_scene().write(os.path.join(ROOT, "assets", "default.gltf"))
    conventions_example().write(os.path.join(ROOT, "assets", "examples", "conventions.gltf"))
