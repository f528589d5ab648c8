#!/usr/bin/env python3
"""Writes the meshes of the bulb task (thesis 4.2.5): scenes/meshes/bulb.obj and socket.obj.

Both are closed solids of revolution about z, in metres. The bulb is a glass globe, a neck and
a screw cap; the socket is a cup hanging open side down whose bore takes the cap with
1.5 mm of radial clearance, the narrow passage of the task. Run it again after changing a
dimension; the scene files name the meshes, not these numbers.
"""
import math
import pathlib

SEGMENTS = 48  # around the axis


def revolve(profile, segments=SEGMENTS):
    """Closed triangle mesh of the profile [(r, z), ...] turned about z.

    The profile starts and ends on the axis (r = 0); the triangles face outward when the
    profile runs from the bottom pole over the outside to the top pole.
    """
    assert profile[0][0] == 0.0 and profile[-1][0] == 0.0
    vertices, faces = [(0.0, 0.0, profile[0][1])], []
    rings = []
    for r, z in profile[1:-1]:
        ring = []
        for k in range(segments):
            a = 2.0 * math.pi * k / segments
            ring.append(len(vertices))
            vertices.append((r * math.cos(a), r * math.sin(a), z))
        rings.append(ring)
    top = len(vertices)
    vertices.append((0.0, 0.0, profile[-1][1]))
    n = segments
    for k in range(n):  # bottom cap fan, facing down
        faces.append((0, rings[0][(k + 1) % n], rings[0][k]))
    for lo, hi in zip(rings, rings[1:]):
        for k in range(n):
            a, b, c, d = lo[k], lo[(k + 1) % n], hi[(k + 1) % n], hi[k]
            faces.append((a, b, c))
            faces.append((a, c, d))
    for k in range(n):  # top cap fan, facing up
        faces.append((top, rings[-1][k], rings[-1][(k + 1) % n]))
    return vertices, faces


def bulb_profile():
    """Globe of radius 30 mm centred at the origin, a neck, a 12 mm cap up to z = 62 mm."""
    globe, neck_r = 0.030, 0.0125
    top_angle = math.asin(neck_r / globe)  # where the globe meets the neck, from the top pole
    points = [(0.0, -globe)]
    steps = 24
    for i in range(1, steps + 1):
        polar = math.pi - (math.pi - top_angle) * i / steps  # from the bottom pole upward
        points.append((globe * math.sin(polar), globe * math.cos(polar)))
    z_neck = globe * math.cos(top_angle)
    points += [(0.012, z_neck + 0.006), (0.012, 0.058), (0.009, 0.060), (0.004, 0.062), (0.0, 0.062)]
    return points


def socket_profile():
    """A cup of outer radius 22 mm hanging open side down: bore radius 13.5 mm, 30 mm deep."""
    r_out, r_bore, z_rim, z_ceiling, z_top = 0.022, 0.0135, 0.0, 0.030, 0.038
    # From the axis at the bore's ceiling, down the bore, out along the rim, up the outside.
    return [(0.0, z_ceiling), (r_bore, z_ceiling), (r_bore, z_rim), (r_out, z_rim), (r_out, z_top), (0.0, z_top)]


def write_obj(path, vertices, faces, comment):
    lines = [f"# {comment}", f"# {len(vertices)} vertices, {len(faces)} triangles, metres"]
    lines += [f"v {x:.7f} {y:.7f} {z:.7f}" for x, y, z in vertices]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in faces]
    path.write_text("\n".join(lines) + "\n")


def main():
    out = pathlib.Path(__file__).resolve().parent.parent / "scenes" / "meshes"
    out.mkdir(parents=True, exist_ok=True)
    write_obj(out / "bulb.obj", *revolve(bulb_profile()), "light bulb: glass globe r 30 mm, cap r 12 mm (scripts/make_bulb_meshes.py)")
    write_obj(out / "socket.obj", *revolve(socket_profile()), "socket: cup open downward, bore r 13.5 mm, 30 mm deep (scripts/make_bulb_meshes.py)")


if __name__ == "__main__":
    main()
