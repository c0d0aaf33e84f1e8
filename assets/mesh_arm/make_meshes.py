"""Writes the mesh arm's meshes (deterministic; run from anywhere):

    python3 assets/mesh_arm/make_meshes.py

shoulder.stl (binary STL, a tapered hexagonal column), upper_arm.obj (OBJ, an
octagonal beam along x), forearm.stl (ASCII STL, a beam along x narrowing to
the wrist). Units: metres. Triangles wind counter-clockwise seen from outside.
"""

import math
import pathlib
import struct

HERE = pathlib.Path(__file__).resolve().parent / "meshes"


def prism(sides, r0, r1, length, axis):
    """A closed prism of `sides` sides, radius r0 at 0 and r1 at `length` along `axis` ("x" or "z")."""
    def at(k, r, h):
        a = 2 * math.pi * k / sides + math.pi / sides
        u, v = r * math.cos(a), r * math.sin(a)
        return (h, u, v) if axis == "x" else (u, v, h)

    bottom = [at(k, r0, 0.0) for k in range(sides)]
    top = [at(k, r1, length) for k in range(sides)]
    tris = []
    for k in range(sides):
        n = (k + 1) % sides
        tris.append((bottom[k], bottom[n], top[n]))
        tris.append((bottom[k], top[n], top[k]))
        c0 = (0.0, 0.0, 0.0)
        c1 = (length, 0.0, 0.0) if axis == "x" else (0.0, 0.0, length)
        tris.append((c0, bottom[n], bottom[k]))
        tris.append((c1, top[k], top[n]))
    # (h, u, v) for axis x is a cyclic relabelling of (u, v, h), a rotation: windings stay outward.
    return tris


def normal(t):
    (ax, ay, az), (bx, by, bz), (cx, cy, cz) = t
    u = (bx - ax, by - ay, bz - az)
    v = (cx - ax, cy - ay, cz - az)
    n = (u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0])
    m = math.sqrt(sum(c * c for c in n)) or 1.0
    return tuple(c / m for c in n)


def binary_stl(path, tris):
    with open(path, "wb") as f:
        f.write(b"rprkin mesh arm".ljust(80, b" "))
        f.write(struct.pack("<I", len(tris)))
        for t in tris:
            f.write(struct.pack("<3f", *normal(t)))
            for p in t:
                f.write(struct.pack("<3f", *p))
            f.write(b"\0\0")


def ascii_stl(path, tris):
    lines = ["solid forearm"]
    for t in tris:
        lines.append("  facet normal %.6f %.6f %.6f" % normal(t))
        lines.append("    outer loop")
        for p in t:
            lines.append("      vertex %.6f %.6f %.6f" % p)
        lines.append("    endloop")
        lines.append("  endfacet")
    lines.append("endsolid forearm")
    path.write_text("\n".join(lines) + "\n")


def obj(path, tris):
    verts, index, faces = [], {}, []
    for t in tris:
        face = []
        for p in t:
            key = tuple(round(c, 6) for c in p)
            if key not in index:
                index[key] = len(verts) + 1
                verts.append(key)
            face.append(index[key])
        faces.append(face)
    out = ["# rprkin mesh arm: upper arm"]
    out += ["v %.6f %.6f %.6f" % v for v in verts]
    out += ["f %d %d %d" % tuple(f) for f in faces]
    path.write_text("\n".join(out) + "\n")


def main():
    HERE.mkdir(exist_ok=True)
    binary_stl(HERE / "shoulder.stl", prism(6, 0.09, 0.06, 0.30, "z"))
    obj(HERE / "upper_arm.obj", prism(8, 0.055, 0.045, 0.50, "x"))
    ascii_stl(HERE / "forearm.stl", prism(12, 0.045, 0.03, 0.40, "x"))


if __name__ == "__main__":
    main()
