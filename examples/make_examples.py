#!/usr/bin/python3
"""Writes the bundled example models: solids built from voxels, so they are exact closed 2-manifolds.

jack.obj: three orthogonal 10 mm square bars, 50 mm long, crossing at their centres. Whichever way it
lies, two bars overhang horizontally, so it cannot print without support in one piece.
"""
import itertools
import os


def voxel_mesh(cells, size):
    """Boundary quads of a set of unit cells (no diagonal-only contacts), as vertices and triangles."""
    verts, index, tris = [], {}, []

    def v(p):
        if p not in index:
            index[p] = len(verts)
            verts.append(p)
        return index[p]

    for c in sorted(cells):
        for axis, sign in itertools.product(range(3), (-1, 1)):
            n = list(c)
            n[axis] += sign
            if tuple(n) in cells:
                continue
            # The face of cell c on side `sign` of `axis`, its corners counter-clockwise from outside.
            u, w = [a for a in range(3) if a != axis]
            base = list(c)
            if sign > 0:
                base[axis] += 1
            corners = []
            for du, dw in ((0, 0), (1, 0), (1, 1), (0, 1)):
                p = list(base)
                p[u] += du
                p[w] += dw
                corners.append(tuple(p))
            # (u, w, axis) is right-handed when (axis - u) % 3 == 2; flip otherwise and for -side.
            right_handed = (w - u) % 3 == 1
            if right_handed != (sign > 0):
                corners.reverse()
            a, b, cc, d = (v(p) for p in corners)
            tris += [(a, b, cc), (a, cc, d)]
    return [tuple(size * x for x in p) for p in verts], tris


def write_obj(path, verts, tris, comment):
    with open(path, "w") as f:
        f.write(f"# {comment}\n")
        for p in verts:
            f.write("v %g %g %g\n" % p)
        for t in tris:
            f.write("f %d %d %d\n" % tuple(i + 1 for i in t))


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    jack = {c for c in itertools.product(range(5), repeat=3) if sum(1 for x in c if x == 2) >= 2}
    verts, tris = voxel_mesh(jack, 10.0)
    write_obj(os.path.join(here, "jack.obj"), verts, tris,
              "splitprint example: three crossing 10 mm bars, 50 mm long (examples/make_examples.py)")


if __name__ == "__main__":
    main()
