#!/usr/bin/env bash
# render_calib_check: the stereo calibration path end to end with ground truth.
# hx-render draws 16 checkerboard pairs (its 9x6 board) at varied poses,
# hx-calib calibrates from them with the renderer's square size, and the
# result is compared with the renderer's TRUE calibration (hx-render
# --calib-true): focal lengths, principal points, k1, the rotation R, the
# baseline |T| and T's direction, and the RMS and epipolar errors hx-calib
# reports.  Last line "render-calib: N passed, M failed".
#
#   tests/vision/render_calib_check.sh [BUILD_DIR]      (default build/release)
#
# Poses: board centre 465-580 mm from the cameras (Z_O 120-235 mm, cameras
# at Z_O = 700), tilts of 10-35 degrees about different axes, in-plane turns
# of up to 90 degrees; each keeps the whole board, white margin included,
# inside both images (checked below from truth.json, not assumed).
#
# Bounds.  Measured on these renders (default noise, 6 seeds): RMS 0.073 px,
# epipolar 0.057 px; worst errors f 0.015 %, principal point 0.49 px, k1
# 0.0058, R 0.035 deg, |T| 0.024 mm (0.02 %), T direction 0.037 deg.  Those
# are mostly a fixed bias of the corner detector on this renderer (they
# hardly move with the seed, and the RMS falls to 0.052 px at 8x8
# supersampling), far below what real findChessboardCorners corners
# (0.1-0.3 px) allow.  The RMS bound, 0.15 px, is twice the measured RMS:
# it is the corner accuracy the test accepts.  The parameter bounds are what
# that accuracy does to the calibration, with about 2x margin: at --noise 30
# the RMS is 0.143-0.151 px and the worst errors over 4 seeds were f
# 0.146 %, principal point 1.78 px, k1 0.011, R 0.19 deg, |T| 0.054 mm
# (0.045 %), T direction 0.18 deg, epipolar 0.121 px.  So: f 0.3 %, (cx, cy)
# 3 px each, k1 0.02 (a third of the true -0.06: a lost or sign-flipped
# distortion fails), R 0.35 deg (R transposed would be 8 deg off), |T| 0.2 %
# and 0.25 mm (a wrong square size scales it), T direction 0.35 deg (left and
# right swapped is 180 deg), epipolar 0.15 px.
set -uo pipefail
cd "$(dirname "$0")/../.."
B=${1:-build/release}
REN=$B/tools/hx-render
CAL=$B/tools/hx-calib
. tests/support/check.sh
need render-calib "$REN" "$CAL" python3
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT

cat >"$TMP/rc.py" <<'PY'
import json, math, re, sys

# hx-render's board: 9x6 inner corners, 25 mm squares, 20 mm margin; inner
# corner 0 is the pose's origin (sim/render.h).
BOARD_CENTRE = (100.0, 62.5)          # of the inner corners, board frame, mm
PAPER = (-45.0, 245.0, -45.0, 170.0)  # outer edge of the white margin, mm
CAMERA_Z_MM = 700.0                   # height of both optical centres in {O}

sys.path.insert(0, "tools/demo-lib")  # the checkout, where the script runs
from calib import rot_zyx  # noqa: E402

def poses():
    """Board centre (mm) and Z-Y-X angles (deg) -> hx-render --pose, tilt, distance."""
    for ln in sys.stdin:
        f = ln.split('#')[0].split()
        if not f:
            continue
        cx, cy, cz, a, b, g = map(float, f)
        R = rot_zyx(a, b, g)
        p = [c - (R[i][0]*BOARD_CENTRE[0] + R[i][1]*BOARD_CENTRE[1]) for i, c in enumerate((cx, cy, cz))]
        print("%.3f,%.3f,%.3f,%g,%g,%g %.1f %.0f" % (p[0], p[1], p[2], a, b, g,
              math.degrees(math.acos(R[2][2])), CAMERA_Z_MM - cz))

def project(cam, p):
    """OpenCV's model (sim/render.h), from the camera as truth.json gives it."""
    R, t = cam["R_o_cam"], cam["t_o_cam_mm"]
    d = [p[i] - t[i] for i in range(3)]
    X = [sum(R[3*r + c] * d[r] for r in range(3)) for c in range(3)]
    if X[2] <= 0:
        return None
    x, y = X[0]/X[2], X[1]/X[2]
    k1, k2, p1, p2, k3 = cam["dist_k1_k2_p1_p2_k3"]
    r2 = x*x + y*y
    rad = 1 + k1*r2 + k2*r2*r2 + k3*r2**3
    xd = x*rad + 2*p1*x*y + p2*(r2 + 2*x*x)
    yd = y*rad + p1*(r2 + 2*y*y) + 2*p2*x*y
    return cam["fx_px"]*xd + cam["cx_px"], cam["fy_px"]*yd + cam["cy_px"]

def inview(path):
    """Least distance, px, of the board's paper edge inside the image border, both images."""
    j = json.load(open(path))
    ps = j["pose"]
    R = rot_zyx(ps["alpha_deg"], ps["beta_deg"], ps["gamma_deg"])
    P = (ps["x_mm"], ps["y_mm"], ps["z_mm"])
    x0, x1, y0, y1 = PAPER
    pts = []
    for k in range(41):
        s = k / 40.0
        pts += [(x0 + s*(x1 - x0), y0), (x0 + s*(x1 - x0), y1), (x0, y0 + s*(y1 - y0)), (x1, y0 + s*(y1 - y0))]
    worst = math.inf
    for cam in j["cameras"]:
        for bx, by in pts:
            uv = project(cam, [P[i] + R[i][0]*bx + R[i][1]*by for i in range(3)])
            if uv is None:
                return -math.inf
            worst = min(worst, uv[0], uv[1], cam["width"] - 1 - uv[0], cam["height"] - 1 - uv[1])
    return worst

def read_fs(path):
    """The matrices and scalars of an OpenCV FileStorage YAML file."""
    txt = open(path).read()
    out = {}
    for m in re.finditer(r'^(\w+):\s*!!opencv-matrix\s+rows:\s*(\d+)\s+cols:\s*(\d+)\s+'
                         r'dt:\s*\w+\s+data:\s*\[([^\]]*)\]', txt, re.M):
        v = [float(x) for x in m.group(4).replace(',', ' ').split()]
        if len(v) != int(m.group(2)) * int(m.group(3)):
            sys.exit("%s: %s has %d values" % (path, m.group(1), len(v)))
        out[m.group(1)] = v
    for m in re.finditer(r'^(\w+):\s*([-+0-9.eE]+)\s*$', txt, re.M):
        out[m.group(1)] = float(m.group(2))
    for k in ("K1", "D1", "K2", "D2", "R", "T"):
        if k not in out:
            sys.exit("%s: no matrix %s" % (path, k))
    return out

def compare(true_path, cal_path):
    t, c = read_fs(true_path), read_fs(cal_path)
    e = {}
    for s, (K, D) in enumerate((("K1", "D1"), ("K2", "D2"))):
        for name, i in (("fx", 0), ("fy", 4)):
            e["%s%d_pct" % (name, s + 1)] = 100.0 * abs(c[K][i] - t[K][i]) / t[K][i]
        for name, i in (("cx", 2), ("cy", 5)):
            e["%s%d_px" % (name, s + 1)] = abs(c[K][i] - t[K][i])
        e["k1_%d" % (s + 1)] = abs(c[D][0] - t[D][0])
    Rc, Rt = c["R"], t["R"]   # angle of R_cal R_trueᵀ: trace = sum of the elementwise products
    tr = sum(a*b for a, b in zip(Rc, Rt))
    e["R_deg"] = math.degrees(math.acos(max(-1.0, min(1.0, (tr - 1.0) / 2.0))))
    nt, nc = math.hypot(*t["T"]), math.hypot(*c["T"])
    e["T_mm"] = abs(nc - nt)
    e["T_pct"] = 100.0 * abs(nc - nt) / nt
    cosd = sum(a*b for a, b in zip(t["T"], c["T"])) / (nt * nc)
    e["Tdir_deg"] = math.degrees(math.acos(max(-1.0, min(1.0, cosd))))
    e["true_T_mm"] = nt
    for k, v in e.items():
        print(k, "%.6g" % v)

cmd = sys.argv[1]
if cmd == "poses":
    poses()
elif cmd == "inview":
    for f in sys.argv[2:]:
        print("%.1f" % inview(f))
elif cmd == "square":
    print("%g" % json.load(open(sys.argv[2]))["board"]["square_mm"])
elif cmd == "compare":
    compare(sys.argv[2], sys.argv[3])
PY

# Board centre in {O} (mm) and Z-Y-X Euler angles alpha beta gamma (deg).
cat >"$TMP/poses.txt" <<'POSES'
  0    0   220    0   20    0
  0    0   220    0  -20    0
  0    0   220    0    0   20
  0    0   220    0    0  -20
  0    0   160    0   12   10
  0    0   190    0  -30   10
  0    0   170    0   25  -25
 20   20   200   90   15    0
-20  -20   200   90  -15   10
  0    0   120   15   10    0
  0    0   130  -20    0   35
  0    0   130   30  -35    0
  0    0   180  -15  -18  -18
  0    0   180   10   18   18
  0    0   235    5   12    0
  0    0   235   -5    0  -12
POSES
python3 "$TMP/rc.py" poses <"$TMP/poses.txt" >"$TMP/poses.out" || { fail "pose table"; }
n=$(wc -l <"$TMP/poses.out")
tilts=$(awk '{ print $2 }' "$TMP/poses.out" | sort -n | sed -n '1p;$p' | paste -sd-)
dists=$(awk '{ print $3 }' "$TMP/poses.out" | sort -n | sed -n '1p;$p' | paste -sd-)
check "$n poses (>= 12), tilts 10-35 deg ($tilts), distances $dists mm" \
    awk -v n="$n" 'BEGIN { lo = 90; hi = 0 } { lo = $2 < lo ? $2 : lo; hi = $2 > hi ? $2 : hi }
                  END { exit !(n >= 12 && lo >= 10 && hi <= 35) }' "$TMP/poses.out"

# Render: each pair in its own folder, its own frame (lighting and noise).
k=0 rfail=0
while read -r pose _; do
    k=$((k + 1))
    d=$(printf '%s/p%02d' "$TMP" "$k")
    mkdir -p "$d"
    extra=()
    [ "$k" -eq 1 ] && extra=(--calib-true "$TMP/true.yaml")
    "$REN" --board --pose "$pose" --frame "$k" --out "$d" "${extra[@]}" || rfail=$((rfail + 1))
done <"$TMP/poses.out"
check "hx-render: $n pairs and the true calibration written" \
    test "$rfail" -eq 0 -a -s "$TMP/true.yaml" -a "$(ls "$TMP"/p*/left.png "$TMP"/p*/right.png 2>/dev/null | wc -l)" -eq $((2 * n))

margins=$(python3 "$TMP/rc.py" inview "$TMP"/p*/truth.json | tr '\n' ' ')
least=$(tr ' ' '\n' <<<"$margins" | sed '/^$/d' | sort -g | head -1)
check "whole board (white margin too) >= 2 px inside both images in every pair (least $least px)" \
    awk -v m="$margins" -v n="$n" 'BEGIN { c = split(m, v, " "); for (i = 1; i <= c; i++) if (!(v[i] >= 2)) exit 1; exit c != n }'

SQ=$(python3 "$TMP/rc.py" square "$TMP/p01/truth.json")

# Calibrate with the renderer's square size.
out=$("$CAL" --board 9x6 --square-mm "$SQ" --left "$TMP/p*/left.png" --right "$TMP/p*/right.png" \
      --out "$TMP/calib.yaml" --quiet 2>&1); rc=$?
check "hx-calib (square $SQ mm): exit 0, calibration written" test $rc -eq 0 -a -s "$TMP/calib.yaml"
if [ $rc -ne 0 ] || [ ! -s "$TMP/calib.yaml" ]; then
    sed 's/^/     /' <<<"$out"
    echo "render-calib: $passed passed, $failed failed"
    exit 1
fi
check "hx-calib: all $n pairs used" grep -q "^pairs used: $n\$" <<<"$out"
rms=$(sed -n 's/^RMS reprojection error: \([0-9.]*\) px$/\1/p' <<<"$out")
epi=$(sed -n 's/^mean epipolar error: \([0-9.]*\) px.*/\1/p' <<<"$out")
below "RMS reprojection error, px" "$rms" 0.15
below "mean epipolar error, px" "$epi" 0.15

# Against the truth.
declare -A E=()
while read -r key val; do E[$key]=$val; done < <(python3 "$TMP/rc.py" compare "$TMP/true.yaml" "$TMP/calib.yaml")
check "compare: both calibrations parsed" test -n "${E[Tdir_deg]:-}"
for s in 1 2; do
    below "camera $s: |fx - fx_true|, %" "${E[fx${s}_pct]:-}" 0.3
    below "camera $s: |fy - fy_true|, %" "${E[fy${s}_pct]:-}" 0.3
    below "camera $s: |cx - cx_true|, px" "${E[cx${s}_px]:-}" 3
    below "camera $s: |cy - cy_true|, px" "${E[cy${s}_px]:-}" 3
    below "camera $s: |k1 - k1_true|" "${E[k1_${s}]:-}" 0.02
done
below "R: angle of R R_true^T, deg" "${E[R_deg]:-}" 0.35
below "baseline: ||T| - |T_true|| (|T_true| ${E[true_T_mm]:-?} mm), %" "${E[T_pct]:-}" 0.2
below "baseline: ||T| - |T_true||, mm" "${E[T_mm]:-}" 0.25
below "T direction: angle to T_true, deg" "${E[Tdir_deg]:-}" 0.35

# hx_vision_calib_load on both files: the rectified baselines agree.
bt=$("$CAL" show "$TMP/true.yaml" | sed -n 's/.*baseline \([0-9.]*\) .*/\1/p')
bc=$("$CAL" show "$TMP/calib.yaml" | sed -n 's/.*baseline \([0-9.]*\) .*/\1/p')
check "show: rectified baseline $bc mm vs true $bt mm, within 0.25 mm" \
    awk -v a="$bc" -v b="$bt" 'BEGIN { d = a - b; exit !(b > 100 && d < 0.25 && d > -0.25) }'
# Nothing was fitted for the true set: its errors read back as unknown, the
# fitted set's as numbers.
check "show: the true set's RMS and epipolar errors unknown, the fitted set's numbers" \
    bash -c '"$1" show "$2" | grep -q "RMS unknown, epipolar unknown" &&
             "$1" show "$3" | grep -Eq "RMS [0-9.]+ px, epipolar [0-9.]+ px"' _ "$CAL" "$TMP/true.yaml" "$TMP/calib.yaml"

# hx-render's command line: a bad number is refused (exit 2) with the option
# and what it takes, before anything is written.
mkdir -p "$TMP/bad"
for spec in "--noise -1|>= 0" "--marker-mm 0|> 0" "--tag-mm 0|> 0" "--supersample 0|1..16" \
            "--supersample 2.7|1..16" "--supersample 17|1..16" "--pose 0,0,220,0,0,x|six numbers"; do
    IFS='|' read -r args want <<<"$spec"
    read -r opt val <<<"$args"
    err=$("$REN" "$opt" "$val" --out "$TMP/bad" 2>&1 >/dev/null); rc=$?
    check "hx-render $opt $val: exit 2 ($rc), names $opt and '$want', writes nothing: $err" \
        test $rc -eq 2 -a -n "$(grep -F -e "$opt" <<<"$err" | grep -F -e "$want")" -a -z "$(ls -A "$TMP/bad")"
done

# hx-render's outputs are all or nothing: files of a known content stand for
# an earlier run, and a failed run must leave them (and nothing else) there.
ao=$TMP/aon
mkdir -p "$ao"
seed_old() {
    local f
    for f in left.png right.png truth.json; do echo "old $f" >"$ao/$f"; done
    echo "old calib" >"$TMP/aon-true.yaml"
}
old_kept() {  # old_kept RC: exit 1 and every old file as it was, no temporaries
    local f
    [ "$1" -eq 1 ] || return 1
    for f in left.png right.png truth.json; do [ "$(cat "$ao/$f")" = "old $f" ] || return 1; done
    [ "$(cat "$TMP/aon-true.yaml")" = "old calib" ] &&
        [ "$(ls -A "$ao" | tr '\n' ' ')" = "left.png right.png truth.json " ] &&
        [ -z "$(ls -A "$TMP" | grep '^\.')" ]
}
# A full disk: a 64 KiB file size limit (SIGXFSZ ignored, so writes fail with
# EFBIG), far below a 640x480 noisy image.
seed_old
err=$( (trap '' XFSZ; ulimit -f 64; exec "$REN" --out "$ao" --calib-true "$TMP/aon-true.yaml") 2>&1); rc=$?
check "hx-render, images cannot be written: exit 1 ($rc), old files untouched, no temporaries: $(tr '\n' ' ' <<<"$err")" \
    old_kept $rc
# The last file of the set fails (its folder is missing): nothing replaced either.
seed_old
err=$("$REN" --out "$ao" --calib-true "$TMP/aon-true.yaml" --calib "$TMP/no-such-folder/c.yaml" 2>&1); rc=$?
check "hx-render, --calib into a missing folder: exit 1 ($rc), old files untouched: $(tr '\n' ' ' <<<"$err")" \
    old_kept $rc
# And a run that succeeds replaces all of them, leaving no temporary.
seed_old
"$REN" --out "$ao" --calib-true "$TMP/aon-true.yaml"; rc=$?
check "hx-render: exit 0 ($rc), left.png right.png truth.json and the calibration replaced, no temporaries" \
    bash -c '[ $1 -eq 0 ] && [ "$(ls -A "$2" | tr "\n" " ")" = "left.png right.png truth.json " ] &&
             for f in left.png right.png; do [ "$(head -c 8 "$2/$f" | od -An -tx1 | tr -d " \n")" = 89504e470d0a1a0a ] || exit 1; done &&
             python3 -c "import json, sys; json.load(open(sys.argv[1]))" "$2/truth.json" &&
             "$3" show "$4" >/dev/null && [ -z "$(ls -A "$5" | grep "^\.")" ]' _ $rc "$ao" "$CAL" "$TMP/aon-true.yaml" "$TMP"

summary render-calib
