#!/usr/bin/env python3
"""Writes data/parts/blade.stl: a small twisted, tapered turbine-blade-like part.

The blade runs 60 mm along x from its root (x = 0, where it is clamped) to its tip. Each
cross-section is a lens-shaped (biconvex) aerofoil in the y-z plane whose chord shrinks from 20 mm
to 12 mm and thickness from 6 mm to 4 mm, twisted by 0 to 30 degrees about the span axis. The
sections are joined by triangle strips and closed by a fan around a centre point at each end, so
the surface is closed, manifold and outward oriented (normals by the right-hand rule).

Run: python3 scripts/make_blade.py [output.stl]
"""
import math
import sys

SPAN_MM = 60.0
SECTIONS = 25          # cross-sections along the span
POINTS = 48            # points around each aerofoil
CHORD_MM = (20.0, 12.0)
THICKNESS_MM = (6.0, 4.0)
TWIST_DEG = (0.0, 30.0)


def section(t):
    """Points of the cross-section at span fraction t, counter-clockwise seen from +x."""
    chord = CHORD_MM[0] + t * (CHORD_MM[1] - CHORD_MM[0])
    thick = THICKNESS_MM[0] + t * (THICKNESS_MM[1] - THICKNESS_MM[0])
    twist = math.radians(TWIST_DEG[0] + t * (TWIST_DEG[1] - TWIST_DEG[0]))
    points = []
    for k in range(POINTS):
        a = 2.0 * math.pi * k / POINTS
        # A lens: y along the chord, z across; the sharpened ends are the leading/trailing edges.
        y = 0.5 * chord * math.cos(a)
        z = 0.5 * thick * math.sin(a) * (0.35 + 0.65 * abs(math.sin(a)))
        yr = y * math.cos(twist) - z * math.sin(twist)
        zr = y * math.sin(twist) + z * math.cos(twist)
        points.append((SPAN_MM * t, yr, zr))
    return points


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else "data/parts/blade.stl"
    rings = [section(i / (SECTIONS - 1)) for i in range(SECTIONS)]
    triangles = []
    for i in range(SECTIONS - 1):
        a, b = rings[i], rings[i + 1]
        for k in range(POINTS):
            k1 = (k + 1) % POINTS
            # Outward normals: the rings run counter-clockwise about +x, the span goes +x.
            triangles.append((a[k], a[k1], b[k1]))
            triangles.append((a[k], b[k1], b[k]))
    root_centre = (0.0, 0.0, 0.0)
    tip_centre = (SPAN_MM, 0.0, 0.0)
    for k in range(POINTS):
        k1 = (k + 1) % POINTS
        triangles.append((root_centre, rings[0][k1], rings[0][k]))     # faces -x
        triangles.append((tip_centre, rings[-1][k], rings[-1][k1]))    # faces +x

    def fmt(p):
        return " ".join(f"{c:.9e}" for c in p)

    with open(out, "w") as f:
        f.write("solid blade\n")
        for p, q, r in triangles:
            u = [q[i] - p[i] for i in range(3)]
            v = [r[i] - p[i] for i in range(3)]
            n = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]
            length = math.sqrt(sum(c * c for c in n)) or 1.0
            f.write(f"  facet normal {fmt([c / length for c in n])}\n    outer loop\n")
            for point in (p, q, r):
                f.write(f"      vertex {fmt(point)}\n")
            f.write("    endloop\n  endfacet\n")
        f.write("endsolid blade\n")
    print(f"{out}: {len(triangles)} triangles")


if __name__ == "__main__":
    main()
