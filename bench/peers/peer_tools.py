#!/usr/bin/env python3
"""Small helpers of bench/dem_vs_peers.sh (standard library only).

  peer_tools.py stl RADIUS_M OUT.stl [EDGE_M]
      the turning shell for LIGGGHTS: an ASCII STL geodesic sphere (an icosahedron, edge
      1.05 R, whose faces are split in four until that nominal edge / 2^k is at most EDGE_M,
      default 1.4 mm ~ 0.7 d), vertices on the sphere, facet normals pointing out.
  peer_tools.py lmpdata DUMP OUT.data HALF_BOX_M
      the last frame of a LIGGGHTS text dump (id type x y z vx vy vz omegax omegay omegaz
      radius mass) as a LAMMPS data file for atom_style sphere (box [-HALF, HALF]^3, 2 types).
"""
import math
import sys


def unit(p):
    n = math.sqrt(sum(c * c for c in p))
    return tuple(c / n for c in p)


def geodesic_sphere(max_edge_over_r):
    splits = 0
    while 1.05 / 2 ** splits > max_edge_over_r:
        splits += 1
    g = (1.0 + math.sqrt(5.0)) / 2.0
    pts = [unit(p) for p in ((-1, g, 0), (1, g, 0), (-1, -g, 0), (1, -g, 0), (0, -1, g), (0, 1, g),
                             (0, -1, -g), (0, 1, -g), (g, 0, -1), (g, 0, 1), (-g, 0, -1), (-g, 0, 1))]
    tris = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4),
            (11, 10, 2), (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8),
            (3, 8, 9), (4, 9, 5), (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)]

    for _ in range(splits):
        midpoint = {}

        def mid(a, b):
            key = (a, b) if a < b else (b, a)
            if key not in midpoint:
                pts.append(unit(tuple((pa + pb) / 2 for pa, pb in zip(pts[a], pts[b]))))
                midpoint[key] = len(pts) - 1
            return midpoint[key]

        split = []
        for a, b, c in tris:
            ab, bc, ca = mid(a, b), mid(b, c), mid(c, a)
            split += [(a, ab, ca), (ab, b, bc), (ca, bc, c), (ab, bc, ca)]
        tris = split
    return pts, tris


def write_stl(radius, out, edge):
    pts, tris = geodesic_sphere(edge / radius)
    with open(out, "w") as f:
        f.write("solid shell\n")
        for t in tris:
            n = unit(tuple(sum(pts[i][k] for i in t) for k in range(3)))
            f.write(" facet normal %.6e %.6e %.6e\n  outer loop\n" % n)
            for i in t:
                f.write("   vertex %.9e %.9e %.9e\n" % tuple(radius * c for c in pts[i]))
            f.write("  endloop\n endfacet\n")
        f.write("endsolid shell\n")
    print("%s: %d facets, R = %g m" % (out, len(tris), radius), file=sys.stderr)


def last_frame(path):
    lines = open(path).read().splitlines()
    head = max(i for i, l in enumerate(lines) if l.startswith("ITEM: ATOMS"))
    count = int(lines[max(i for i, l in enumerate(lines) if l.startswith("ITEM: NUMBER OF ATOMS")) + 1])
    names = lines[head].split()[2:]
    col = {name: j for j, name in enumerate(names)}
    return col, [lines[head + 1 + k].split() for k in range(count)]


def write_lammps_data(dump, out, half):
    col, rows = last_frame(dump)
    with open(out, "w") as f:
        f.write("tumbler bench: LIGGGHTS bed from %s\n\n%d atoms\n2 atom types\n\n" % (dump, len(rows)))
        for axis in "xyz":
            f.write("%.9g %.9g %slo %shi\n" % (-half, half, axis, axis))
        f.write("\nAtoms # sphere\n\n")
        for r in rows:
            radius = float(r[col["radius"]])
            density = float(r[col["mass"]]) / (4.0 / 3.0 * math.pi * radius ** 3)
            f.write("%s %s %.9g %.6g %s %s %s\n" % (r[col["id"]], r[col["type"]], 2 * radius, density,
                                                 r[col["x"]], r[col["y"]], r[col["z"]]))
        f.write("\nVelocities\n\n")
        for r in rows:
            f.write(" ".join(r[col[k]] for k in ("id", "vx", "vy", "vz", "omegax", "omegay", "omegaz")) + "\n")
    print("%s: %d atoms" % (out, len(rows)), file=sys.stderr)


if __name__ == "__main__":
    if len(sys.argv) >= 4 and sys.argv[1] == "stl":
        write_stl(float(sys.argv[2]), sys.argv[3], float(sys.argv[4]) if len(sys.argv) > 4 else 0.0014)
    elif len(sys.argv) == 5 and sys.argv[1] == "lmpdata":
        write_lammps_data(sys.argv[2], sys.argv[3], float(sys.argv[4]))
    else:
        sys.exit(__doc__)
