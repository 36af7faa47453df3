#!/usr/bin/env python3
"""tools/demo-calib's arithmetic (python3 standard library only).

  calib.py boards                     hx-render --board poses, one per line
  calib.py pairs TRUTH.json POSE.json hx-calib robot --pairs lines: each
                                      marker's centre in {O} (from truth.json:
                                      where the commanded pose puts it) and in
                                      the camera frame (hx-pose's raw
                                      triangulation, no [pose] transform)
  calib.py error TRUTH.json POSE.json the measured pose (hx-pose with the
                                      demo's vision.ini) against the rendered
                                      one: |position error| mm, angle deg
"""
import json
import math
import sys

# hx-render's board (hx-render --help): 9x6 inner corners of 25 mm squares,
# inner corner 0 at the pose's origin; its centre in the board frame, mm.
BOARD_CENTRE_MM = (4 * 25.0, 2.5 * 25.0)

# Board centre in {O} (mm) and Z-Y-X angles (deg): the height range of the
# plate's workspace and beyond (the cameras are at Z = 700), tilts of 10 to
# 30 deg about both axes, turned in plane; every board whole in both images.
BOARD_POSES = [
    (0, 0, 220, 0, 20, 0), (0, 0, 220, 0, 0, -20), (0, 0, 150, 0, -15, 10),
    (0, 0, 180, 0, 25, -20), (15, 15, 200, 90, 15, 0), (-15, -15, 200, 90, 0, -15),
    (0, 0, 130, 20, 10, 5), (0, 0, 130, -25, -10, 25), (0, 0, 170, 10, -25, -10),
    (0, 0, 240, -10, 12, 12), (0, 0, 250, 5, -12, 0), (0, 0, 190, -15, 18, 18),
]


def rot_zyx(a, b, g):
    """R = Rz(a) Ry(b) Rx(g), degrees (lib/pose's convention)."""
    a, b, g = (math.radians(x) for x in (a, b, g))
    ca, sa, cb, sb, cg, sg = math.cos(a), math.sin(a), math.cos(b), math.sin(b), math.cos(g), math.sin(g)
    return [[ca * cb, ca * sb * sg - sa * cg, ca * sb * cg + sa * sg],
            [sa * cb, sa * sb * sg + ca * cg, sa * sb * cg - ca * sg],
            [-sb, cb * sg, cb * cg]]


def boards():
    for cx, cy, cz, a, b, g in BOARD_POSES:
        R = rot_zyx(a, b, g)
        o = [c - (R[i][0] * BOARD_CENTRE_MM[0] + R[i][1] * BOARD_CENTRE_MM[1])
             for i, c in enumerate((cx, cy, cz))]
        print("%.3f,%.3f,%.3f,%g,%g,%g" % (o[0], o[1], o[2], a, b, g))


def load(truth, pose):
    t = json.load(open(truth))
    lines = open(pose).read().split("\n")
    p = json.loads(lines[0])
    return t, p


def pairs(truth, pose):
    t, p = load(truth, pose)
    for m in t["markers"]:
        c = p["raw_mm"][m["name"]]
        print("%.6f,%.6f,%.6f,%.6f,%.6f,%.6f" % (tuple(m["o_mm"]) + tuple(c)))


def error(truth, pose):
    t, p = load(truth, pose)
    tp, q = t["pose"], p["pose"]
    pos = math.dist((q["X_mm"], q["Y_mm"], q["Z_mm"]), (tp["x_mm"], tp["y_mm"], tp["z_mm"]))
    A = rot_zyx(q["alpha_deg"], q["beta_deg"], q["gamma_deg"])
    B = rot_zyx(tp["alpha_deg"], tp["beta_deg"], tp["gamma_deg"])
    # angle of A B^T from the Frobenius distance: exact near 0
    f = math.sqrt(sum((A[i][j] - B[i][j]) ** 2 for i in range(3) for j in range(3)))
    ang = math.degrees(2.0 * math.asin(min(1.0, f / (2.0 * math.sqrt(2.0)))))
    print("%.4f %.4f" % (pos, ang))


if __name__ == "__main__":
    cmd = sys.argv[1] if len(sys.argv) > 1 else "--help"
    if cmd == "boards" and len(sys.argv) == 2:
        boards()
    elif cmd in ("pairs", "error") and len(sys.argv) == 4:
        (pairs if cmd == "pairs" else error)(sys.argv[2], sys.argv[3])
    else:
        sys.stdout.write(__doc__)
        sys.exit(0 if cmd in ("-h", "--help") else 2)
