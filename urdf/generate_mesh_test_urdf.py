#!/usr/bin/env python3
"""Writes the mesh variants of the ROS-Industrial-layout test URDFs of generate_ur_urdf.py:
crates/carina-kinematics/tests/data/ur{10e,5}_meshes.urdf, whose <collision> cylinders are
replaced by small prism meshes written here (12-sided, circumscribing the cylinder, so that the
mesh's convex hull holds the primitive it stands for), in this project's own test package
tests/data/meshes/carina_ur_test_description/meshes/<model>/.

The formats rotate through binary STL, ASCII STL (in millimetres, with <mesh scale="0.001 ...">
as vendor files are), OBJ and COLLADA. The UR10e references them as package:// URLs (found
through a mesh search path naming tests/data/meshes), the UR5 by paths relative to the URDF.
Run: python3 urdf/generate_mesh_test_urdf.py
"""
import math
import os
import re
import struct

from generate_ur_urdf import ARMS, generate

PACKAGE = "carina_ur_test_description"
SIDES = 12
FORMATS = ["stl", "stl_mm", "obj", "dae"]


def prism(radius, length):
    """Vertices and outward triangles of a SIDES-gon prism along z around the cylinder."""
    r = radius / math.cos(math.pi / SIDES)
    h = length / 2.0
    ring = [(r * math.cos(2 * math.pi * i / SIDES), r * math.sin(2 * math.pi * i / SIDES)) for i in range(SIDES)]
    verts = [(x, y, -h) for x, y in ring] + [(x, y, h) for x, y in ring] + [(0, 0, -h), (0, 0, h)]
    bot, top = 2 * SIDES, 2 * SIDES + 1
    tris = []
    for i in range(SIDES):
        j = (i + 1) % SIDES
        tris += [(i, j, SIDES + j), (i, SIDES + j, SIDES + i), (bot, j, i), (top, SIDES + i, SIDES + j)]
    return verts, tris


def normal(a, b, c):
    u = [b[k] - a[k] for k in range(3)]
    v = [c[k] - a[k] for k in range(3)]
    n = (u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0])
    s = math.sqrt(sum(x * x for x in n)) or 1.0
    return tuple(x / s for x in n)


def write_stl_binary(path, verts, tris):
    with open(path, "wb") as fh:
        fh.write(b"carina test mesh".ljust(80, b"\0"))
        fh.write(struct.pack("<I", len(tris)))
        for t in tris:
            p = [verts[i] for i in t]
            fh.write(struct.pack("<3f", *normal(*p)))
            for v in p:
                fh.write(struct.pack("<3f", *v))
            fh.write(b"\0\0")


def write_stl_ascii(path, verts, tris, unit):
    out = ["solid carina"]
    for t in tris:
        p = [verts[i] for i in t]
        out.append(" facet normal %.6g %.6g %.6g" % normal(*p))
        out.append("  outer loop")
        out += ["   vertex %.6f %.6f %.6f" % tuple(c / unit for c in v) for v in p]
        out += ["  endloop", " endfacet"]
    with open(path, "w") as fh:
        fh.write("\n".join(out + ["endsolid carina", ""]))


def write_obj(path, verts, tris):
    out = ["# carina test mesh"] + ["v %.9g %.9g %.9g" % v for v in verts]
    out += ["f %d %d %d" % tuple(i + 1 for i in t) for t in tris]
    with open(path, "w") as fh:
        fh.write("\n".join(out) + "\n")


def write_dae(path, verts, tris):
    pos = " ".join("%.9g" % c for v in verts for c in v)
    idx = " ".join(str(i) for t in tris for i in t)
    with open(path, "w") as fh:
        fh.write(f"""<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit name="meter" meter="1"/><up_axis>Z_UP</up_axis></asset>
  <library_geometries>
    <geometry id="m" name="m"><mesh>
      <source id="m-pos"><float_array id="m-pos-a" count="{3 * len(verts)}">{pos}</float_array>
        <technique_common><accessor source="#m-pos-a" count="{len(verts)}" stride="3">
          <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/>
        </accessor></technique_common>
      </source>
      <vertices id="m-v"><input semantic="POSITION" source="#m-pos"/></vertices>
      <triangles count="{len(tris)}"><input semantic="VERTEX" source="#m-v" offset="0"/><p>{idx}</p></triangles>
    </mesh></geometry>
  </library_geometries>
  <library_visual_scenes><visual_scene id="s"><node id="n" name="n"><instance_geometry url="#m"/></node></visual_scene></library_visual_scenes>
  <scene><instance_visual_scene url="#s"/></scene>
</COLLADA>
""")


COLLISION = re.compile(
    r'(<collision name="[^"]*">\s*<origin [^>]*/>\s*<geometry>)<cylinder radius="([^"]+)" length="([^"]+)"/>(</geometry>)'
)


def mesh_variant(model, text, data_dir, package_url):
    mesh_dir = os.path.join(data_dir, "meshes", PACKAGE, "meshes", model)
    os.makedirs(mesh_dir, exist_ok=True)
    counter = [0]

    def link_block(m):
        name = m.group(1)
        k = [0]

        def one(c):
            fmt = FORMATS[counter[0] % len(FORMATS)]
            counter[0] += 1
            verts, tris = prism(float(c.group(2)), float(c.group(3)))
            ext = "stl" if fmt.startswith("stl") else fmt
            file = f"{name}_{k[0]}.{ext}"
            k[0] += 1
            path = os.path.join(mesh_dir, file)
            scale = ""
            if fmt == "stl":
                write_stl_binary(path, verts, tris)
            elif fmt == "stl_mm":
                write_stl_ascii(path, verts, tris, 0.001)
                scale = ' scale="0.001 0.001 0.001"'
            elif fmt == "obj":
                write_obj(path, verts, tris)
            else:
                write_dae(path, verts, tris)
            if package_url:
                ref = f"package://{PACKAGE}/meshes/{model}/{file}"
            else:
                ref = f"meshes/{PACKAGE}/meshes/{model}/{file}"
            return f'{c.group(1)}<mesh filename="{ref}"{scale}/>{c.group(4)}'

        return COLLISION.sub(one, m.group(0))

    text = re.sub(r'<link name="([^"]+)">.*?</link>', link_block, text, flags=re.S)
    how = "package:// URLs" if package_url else "paths relative to this file"
    return text.replace(
        "Written for Carina's tests, not copied. -->",
        f"Written for Carina's tests, not copied.\n     Collision: prism meshes by\n"
        f"     urdf/generate_mesh_test_urdf.py, referenced by {how}. -->",
        1,
    )


if __name__ == "__main__":
    here = os.path.dirname(os.path.abspath(__file__))
    data = os.path.join(here, "..", "crates", "carina-kinematics", "tests", "data")
    for model, params in ARMS.items():
        text = generate(model, params, ros_industrial=True)
        out = mesh_variant(model, text, data, package_url=(model == "ur10e"))
        with open(os.path.join(data, f"{model}_meshes.urdf"), "w") as fh:
            fh.write(out)
