#!/usr/bin/env bash
# pose_e2e_check: the whole pose pipeline end to end, through the real
# undistortion and rectification, against ground truth.  hx-render draws the
# plate at 12 poses through its default cameras (lens distortion, 2 deg
# toe-in each, so R1 is not the identity); hx-pose measures each pair with
# the TRUE calibration (hx-render --calib-true) and a [pose] config holding
# the true left-rectified-camera -> {O} transform, worked out here from
# truth.json's left camera pose and the YAML's R1 (x_rect = R1 x_cam, so
# R_O_rect = R_O_cam R1^T, t = the left optical centre), not taken from the
# code.  The robot-frame pose is compared with the rendered one: position
# error |p - p_true| and the rotation angle of R R_true^T, raw triangulation
# and the rigid fit, and each marker taken to {O} with our transform.  Then
# the same with the deliberately wrong calibration (hx-render --calib,
# default error: baseline 0.5 mm, focal 3 px, principal point 2 px, 1 mrad),
# the AprilTag path on 5 poses, and two frames with a marker out of view;
# then how hx-pose takes its settings and fails (below).
# Last line "pose-e2e: N passed, M failed".
#
#   tests/vision/pose_e2e_check.sh [BUILD_DIR]      (default build/release)
#
# Bounds, true calibration, coloured discs.  Measured worst over the 12 poses
# x seeds 1-4 (default noise, as here): raw position 0.093 mm, raw angle
# 0.128 deg, rigid position 0.049 mm, rigid angle 0.100 deg, worst single
# marker 0.093 mm raw, 0.072 mm rigid.  At 3x the sensor noise (--noise 4.5,
# 2 seeds): 0.143 mm, 0.281 deg, 0.069 mm, 0.210 deg, marker 0.211 / 0.146
# mm.  The errors are mostly depth: at Z 430-530 mm a disparity error of
# 1 px is Z/d = 2.3-2.8 mm, so these are centroid errors of a few hundredths
# of a pixel (perspective bias and noise, sim/render.h).  Bounds: position
# 0.25 mm raw (a 0.1 px disparity error) and 0.15 mm rigid, angle 0.4 deg
# raw and 0.3 deg rigid, marker 0.3 mm: 2.5-3x the worst at this noise and
# still above the worst at 3x the noise.  A transform mistake fails them by
# far (R1 not transposed: 4 deg and 30-38 mm, checked; R1 ignored: 2 deg,
# ~17 mm), and so does the wrong calibration below (1.8-2.7 mm).
#
# Wrong calibration: the config is again the true transform of the
# rectified frame that calibration defines (its own R1), so what remains is
# the measurement error it causes.  Measured raw position error 1.80-2.66 mm
# (each term alone, measured on 3 poses: baseline 1.9-2.2 mm and focal
# 1.4-1.5 mm, a 0.4 % depth scale each; principal points 2.1-2.7 mm, at
# most 2 px of ~180 px disparity; rotation 0.45-0.8 mm),
# raw angle 0.17-0.30 deg.  Asserted: every pose's raw position error is
# above 0.5 mm and 5x the worst true-calibration one, and below 12 mm (the
# four error terms added in the worst case); the rigid fit does not hide the
# error (position still above 0.5 mm everywhere; measured 1.12-2.17 mm).
# Its angle error is reported, not bounded: it grows to 0.34-1.86 deg, above
# raw on every pose (the fixed-size layout cannot match a scaled
# triangulation, and the fit turns part of that into tilt).
#
# AprilTags (true calibration), tag36h11 20 mm, libapriltag's quad corners:
# measured worst over 12 poses x seeds 1-3: raw position 0.51 mm, raw angle
# 0.75 deg, rigid position 0.22 mm, rigid angle 0.71 deg, marker 0.58 mm
# (0.76 mm at --noise 4.5, angles 0.96 deg), 5-6x the discs', again mostly
# depth (tag-centre disparity errors of ~0.2 px).  Bounds, about 2x: position
# 1.0 mm raw and 0.5 mm rigid, angle 1.5 deg, marker 1.2 mm.
#
# Failure: a marker whose centre truth.json puts outside an image must make
# hx-pose exit 1 (not 2, a usage error), print no pose, and name the marker,
# the image and the pair's files.
#
# Settings and messages: [pose] values out of their range or not three
# numbers are refused at load (file:line and key); without [pose] the pose is
# the truth in the left rectified camera frame, as --help says; --help to a
# full stdout fails (exit 1); messages after a 170-character directory end
# with their known final words, and one longer than hx-pose holds says it
# was cut.
#
# Units: a calibration in board squares (length_unit: squares) is refused by
# hx-pose and hexa-ctl, naming the file and --square-mm; a file from before
# length_unit with square_mm 25 is still mm.
set -uo pipefail
cd "$(dirname "$0")/../.." || exit 1
B=${1:-build/release}
REN=$B/tools/hx-render
POSE=$B/apps/hx-pose
. tests/support/check.sh
CTL=$B/apps/hexa-ctl
need pose-e2e "$REN" "$POSE" "$CTL" python3
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT

cat >"$TMP/pe.py" <<'PY'
import json, math, re, sys

sys.path.insert(0, "tools/demo-lib")  # the checkout, where the script runs
from calib import rot_zyx  # noqa: E402

def zyx_of(R):
    """The Z-Y-X angles (deg) of R = Rz(a) Ry(b) Rx(g), b in [-90, 90]."""
    b = math.asin(max(-1.0, min(1.0, -R[2][0])))
    return (math.degrees(math.atan2(R[1][0], R[0][0])), math.degrees(b),
            math.degrees(math.atan2(R[2][1], R[2][2])))

def mul(A, B):
    return [[sum(A[i][k]*B[k][j] for k in range(3)) for j in range(3)] for i in range(3)]

def tr(A):
    return [list(r) for r in zip(*A)]

def ang(A, B):
    """Angle of A Bᵀ, deg."""
    # |A - B|_F = 2 sqrt(2) sin(theta / 2): exact near 0, where acos of the trace is not
    f = math.sqrt(sum((A[i][j] - B[i][j])**2 for i in range(3) for j in range(3)))
    return math.degrees(2.0 * math.asin(min(1.0, f / (2.0 * math.sqrt(2.0)))))

def read_r1(path):
    m = re.search(r'^R1:\s*!!opencv-matrix\s+rows:\s*3\s+cols:\s*3\s+dt:\s*\w+\s+data:\s*\[([^\]]*)\]',
                  open(path).read(), re.M)
    if not m:
        sys.exit("%s: no R1" % path)
    v = [float(x) for x in m.group(1).replace(',', ' ').split()]
    if len(v) != 9:
        sys.exit("%s: R1 has %d values" % (path, len(v)))
    return [v[0:3], v[3:6], v[6:9]]

def robot_from_rect(truth, yaml):
    """p_O = R p_rect + t: x_rect = R1 x_cam (OpenCV), p_O = R_o_cam x_cam + centre."""
    cam = json.load(open(truth))["cameras"][0]
    if cam["name"] != "left":
        sys.exit("%s: camera 0 is not the left one" % truth)
    Rc = [cam["R_o_cam"][0:3], cam["R_o_cam"][3:6], cam["R_o_cam"][6:9]]
    return mul(Rc, tr(read_r1(yaml))), list(cam["t_o_cam_mm"])

def ini(truth, yaml):
    """The [pose] section hx-pose takes, and the angle of R1 (deg, to show it is not I)."""
    R, t = robot_from_rect(truth, yaml)
    a = zyx_of(R)
    if ang(rot_zyx(*a), R) > 1e-6:   # the config takes angles: they must give R back
        sys.exit("zyx round trip failed")
    print("[pose]\nrobot_from_cam_zyx_deg = %.9f %.9f %.9f\nrobot_from_cam_t_mm = %.6f %.6f %.6f"
          % (a + tuple(t)))
    sys.stderr.write("%.4f\n" % ang(read_r1(yaml), [[1, 0, 0], [0, 1, 0], [0, 0, 1]]))

def geometry(truth):
    """tilt (deg), least margin of the marker centres inside both images (px),
    names of the markers out of view as side:name (or -)."""
    j = json.load(open(truth))
    p = j["pose"]
    R = rot_zyx(p["alpha_deg"], p["beta_deg"], p["gamma_deg"])
    w, h = j["cameras"][0]["width"], j["cameras"][0]["height"]
    m, out = math.inf, []
    for mk in j["markers"]:
        for s in ("left", "right"):
            u, v = mk[s + "_px"]
            if mk[s + "_visible"]:
                m = min(m, u, v, w - 1 - u, h - 1 - v)
            else:
                out.append("%s:%s" % (s, mk["name"]))
    print("%.2f %.1f %s" % (math.degrees(math.acos(max(-1.0, min(1.0, R[2][2])))), m,
                            ",".join(out) or "-"))

def errors(truth, yaml, out):
    """hx-pose's answer against truth.json: pose position (mm) and rotation
    angle (deg), raw and adjusted, and the worst marker (mm) after taking
    hx-pose's rectified-frame markers to {O} with our own transform."""
    j = json.load(open(truth))
    p = j["pose"]
    Rt = rot_zyx(p["alpha_deg"], p["beta_deg"], p["gamma_deg"])
    Pt = (p["x_mm"], p["y_mm"], p["z_mm"])
    lines = open(out).read().strip().splitlines()
    if len(lines) != 1:
        sys.exit("%s: %d lines, expected one JSON object" % (out, len(lines)))
    o = json.loads(lines[0])
    R, t = robot_from_rect(truth, yaml)
    truth_mk = {m["name"]: m["o_mm"] for m in j["markers"]}
    for key, pk, mk in (("raw", "pose_raw", "raw_mm"), ("rigid", "pose", "adjusted_mm")):
        q = o[pk]
        pos = math.dist((q["X_mm"], q["Y_mm"], q["Z_mm"]), Pt)
        an = ang(rot_zyx(q["alpha_deg"], q["beta_deg"], q["gamma_deg"]), Rt)
        worst = 0.0
        if sorted(o[mk]) != sorted(truth_mk):
            sys.exit("%s: markers %s" % (out, sorted(o[mk])))
        for name, pc in o[mk].items():
            po = [sum(R[i][k]*pc[k] for k in range(3)) + t[i] for i in range(3)]
            worst = max(worst, math.dist(po, truth_mk[name]))
        print("%s_pos %.4f\n%s_ang %.4f\n%s_mk %.4f" % (key, pos, key, an, key, worst))

def camframe(truth, yaml, out):
    """hx-pose's rigid pose without a [pose] transform against the truth taken
    to the left rectified camera frame: position (mm) and rotation angle (deg)."""
    j = json.load(open(truth))
    p = j["pose"]
    R, t = robot_from_rect(truth, yaml)
    Rt = tr(R)   # p_rect = Rᵀ (p_O - t)
    d = [p["x_mm"] - t[0], p["y_mm"] - t[1], p["z_mm"] - t[2]]
    want_p = [sum(Rt[i][k] * d[k] for k in range(3)) for i in range(3)]
    want_R = mul(Rt, rot_zyx(p["alpha_deg"], p["beta_deg"], p["gamma_deg"]))
    q = json.loads(open(out).read())["pose"]
    print("%.4f %.4f" % (math.dist((q["X_mm"], q["Y_mm"], q["Z_mm"]), want_p),
                         ang(rot_zyx(q["alpha_deg"], q["beta_deg"], q["gamma_deg"]), want_R)))

def flip_p2(src, dst):
    """src with P2[0][3] = -fx * baseline negated: a rig with a negative baseline."""
    text = open(src).read()
    m = re.search(r'^P2:\s*!!opencv-matrix\s+rows:\s*3\s+cols:\s*4\s+dt:\s*\w+\s+data:\s*\[([^\]]*)\]',
                  text, re.M)
    if not m:
        sys.exit("%s: no P2" % src)
    v = [float(x) for x in m.group(1).replace(',', ' ').split()]
    v[3] = -v[3]
    open(dst, "w").write(text[:m.start(1)] + " " + ", ".join(repr(x) for x in v) + " "
                         + text[m.end(1):])

cmd = sys.argv[1]
if cmd == "camframe":
    camframe(sys.argv[2], sys.argv[3], sys.argv[4])
elif cmd == "flip_p2":
    flip_p2(sys.argv[2], sys.argv[3])
elif cmd == "ini":
    ini(sys.argv[2], sys.argv[3])
elif cmd == "geometry":
    geometry(sys.argv[2])
elif cmd == "errors":
    errors(sys.argv[2], sys.argv[3], sys.argv[4])
PY

# Plate pose in {O}: X Y Z (mm), alpha beta gamma (deg, Z-Y-X).  Z 170-270,
# X, Y within +-40, tilts 0-10 deg, alpha over the whole turn.  The tag
# poses are every third row or so (TAGS).
cat >"$TMP/poses.txt" <<'POSES'
  0    0  220    0    0    0
 40    0  170   30    5    0
-40    0  170  -45    0    8
  0   40  190   90   -6    4
  0  -40  190  150    7   -7
 30   30  210  -90   10    0
-30  -30  230  180    0  -10
 30  -30  240   60   -7   -7
-30   30  250 -120    6    6
 20  -10  260   15   -3    9
-20   20  270  -30    8   -4
 40   40  270  120   -5   -8
POSES
TAGS=" 1 4 7 10 12 "
n=$(grep -c . "$TMP/poses.txt")
check "$n poses (>= 10): Z 170-270 mm, |X|, |Y| <= 40 mm, |beta|, |gamma| <= 10 deg, alpha spread >= 180 deg" \
    awk -v n="$n" '{ if ($3 < 170 || $3 > 270 || $1 < -40 || $1 > 40 || $2 < -40 || $2 > 40 ||
                         $5 < -10 || $5 > 10 || $6 < -10 || $6 > 10) exit 1
                     lo = NR == 1 || $4 < lo ? $4 : lo; hi = NR == 1 || $4 > hi ? $4 : hi }
                   END { exit !(n >= 10 && hi - lo >= 180) }' "$TMP/poses.txt"

# Render and measure.  E[kind,k,metric] = error; kind true, wrong, tag.
declare -A E=()
rfail=0 pfail=0 gfail=() tilt_hi=0 margin_lo=1e9
k=0
while read -r x y z a b g; do
    k=$((k + 1))
    for kind in disc tag; do
        [ $kind = tag ] && [[ $TAGS != *" $k "* ]] && continue
        d=$(printf '%s/%s%02d' "$TMP" $kind "$k")
        mkdir -p "$d"
        extra=()
        [ $kind = tag ] && extra=(--tags)
        [ $k -eq 1 ] && [ $kind = disc ] && extra=(--calib-true "$TMP/true.yaml" --calib "$TMP/wrong.yaml")
        "$REN" --pose "$x,$y,$z,$a,$b,$g" --frame "$k" --out "$d" "${extra[@]}" >/dev/null || { rfail=$((rfail + 1)); continue; }
        read -r tilt margin outside < <(python3 "$TMP/pe.py" geometry "$d/truth.json")
        # the centres at least 40 px inside: a disc (radius <= 10 px) or a
        # tag with its white border (half-diagonal <= 28 px) whole in view
        awk -v m="${margin:-0}" 'BEGIN { exit !(m >= 40) }' && [ "$outside" = - ] || gfail+=("$kind$k")
        tilt_hi=$(awk -v a="$tilt_hi" -v b="${tilt:-99}" 'BEGIN { print (b > a ? b : a) }')
        margin_lo=$(awk -v a="$margin_lo" -v b="${margin:-0}" 'BEGIN { print (b < a ? b : a) }')
        cals=(true wrong)
        markers=colour
        [ $kind = tag ] && cals=(true) && markers=apriltag
        for cal in "${cals[@]}"; do
            python3 "$TMP/pe.py" ini "$d/truth.json" "$TMP/$cal.yaml" >"$d/$cal.ini" 2>"$d/$cal.r1" || { pfail=$((pfail + 1)); continue; }
            if ! "$POSE" --left "$d/left.png" --right "$d/right.png" --calib "$TMP/$cal.yaml" \
                 --config "$d/$cal.ini" --markers $markers --method rigid --format json \
                 >"$d/$cal.json" 2>"$d/$cal.err"; then
                pfail=$((pfail + 1))
                echo "     $kind $k $cal: $(cat "$d/$cal.err")"
                continue
            fi
            key=$cal
            [ $kind = tag ] && key=tag
            while read -r m v; do E[$key,$k,$m]=$v; done < <(python3 "$TMP/pe.py" errors "$d/truth.json" "$TMP/$cal.yaml" "$d/$cal.json")
        done
    done
done <"$TMP/poses.txt"
check "hx-render: every pair, the true and the wrong calibration written" \
    test "$rfail" -eq 0 -a -s "$TMP/true.yaml" -a -s "$TMP/wrong.yaml"
check "every marker centre >= 40 px inside both images (least $margin_lo px), tilts <= 10 deg (most $tilt_hi)${gfail[*]:+: not ${gfail[*]}}" \
    awk -v g="${#gfail[@]}" -v t="$tilt_hi" 'BEGIN { exit !(g == 0 && t <= 10.01) }'
r1=$(cat "$TMP/disc01/true.r1" 2>/dev/null)
check "the true R1 turns the left camera (${r1:-?} deg, not the identity)" \
    awk -v a="${r1:-0}" 'BEGIN { exit !(a > 1) }'
check "hx-pose: exit 0 and one JSON pose on all $n disc pairs x 2 calibrations and the tag pairs" test "$pfail" -eq 0

# worst KIND METRIC: the largest value over the poses, "value pose"
worst() {
    local kk best="" at=""
    for ((kk = 1; kk <= n; kk++)); do
        local v=${E[$1,$kk,$2]:-}
        [ -z "$v" ] && continue
        if [ -z "$best" ] || awk -v a="$v" -v b="$best" 'BEGIN { exit !(a > b) }'; then best=$v at=$kk; fi
    done
    echo "${best:-nan} ${at:-?}"
}
least() {
    local kk best="" at=""
    for ((kk = 1; kk <= n; kk++)); do
        local v=${E[$1,$kk,$2]:-}
        [ -z "$v" ] && continue
        if [ -z "$best" ] || awk -v a="$v" -v b="$best" 'BEGIN { exit !(a < b) }'; then best=$v at=$kk; fi
    done
    echo "${best:-nan} ${at:-?}"
}
bound() {   # bound KIND METRIC LABEL BOUND
    local v at
    read -r v at < <(worst "$1" "$2")
    below "$3 (worst, pose $at)" "$v" "$4"
}

# True calibration, coloured discs.
bound true raw_pos   "true calib, raw: |position error|, mm" 0.25
bound true raw_ang   "true calib, raw: angle error, deg" 0.4
bound true raw_mk    "true calib, raw: worst marker in {O}, mm" 0.3
bound true rigid_pos "true calib, rigid: |position error|, mm" 0.15
bound true rigid_ang "true calib, rigid: angle error, deg" 0.3
bound true rigid_mk  "true calib, rigid: worst marker in {O}, mm" 0.3

# Wrong calibration: the error grows, and rigid does not hide it.
read -r tw _ < <(worst true raw_pos)
read -r wl wla < <(least wrong raw_pos)
read -r wh wha < <(worst wrong raw_pos)
holds "wrong calib, raw: every position error ($wl at pose $wla to $wh at pose $wha mm) > 0.5 mm and > 5x the true calib's worst ($tw)" \
    'a > 0.5 && a > 5 * t' a="$wl" t="$tw"
below "wrong calib, raw: |position error| (worst, pose $wha), mm" "$wh" 12
read -r rl rla < <(least wrong rigid_pos)
holds "wrong calib, rigid: every position error still > 0.5 mm (least $rl at pose $rla)" 'a > 0.5' a="$rl"
read -r wa _ < <(worst wrong raw_ang)
read -r ra rat < <(worst wrong rigid_ang)
read -r ral _ < <(least wrong rigid_ang)
echo "note wrong calib: raw angle error up to $wa deg; rigid angle error $ral to $ra deg (worst pose $rat)"

# AprilTags, true calibration.
bound tag raw_pos   "tags, raw: |position error|, mm" 1.0
bound tag raw_ang   "tags, raw: angle error, deg" 1.5
bound tag raw_mk    "tags, raw: worst marker in {O}, mm" 1.2
bound tag rigid_pos "tags, rigid: |position error|, mm" 0.5
bound tag rigid_ang "tags, rigid: angle error, deg" 1.5
ntag=0
for kk in $TAGS; do [ -n "${E[tag,$kk,raw_pos]:-}" ] && ntag=$((ntag + 1)); done
check "tags: measured on $ntag poses (>= 3)" test "$ntag" -ge 3

# Failure: a marker out of view.  Plate at X = 160: red (X_P + 40) is past the
# left image's right edge; at Y = 140: yellow (Y_P + 34.6) is above both.
for fc in "disc 160,0,220,0,0,0 red" "disc 0,140,220,0,0,0 yellow" "tag 160,0,220,0,0,0 red"; do
    read -r kind pose name <<<"$fc"
    d="$TMP/fail-$kind-$name"
    mkdir -p "$d"
    extra=() markers=colour
    [ $kind = tag ] && extra=(--tags) markers=apriltag
    "$REN" --pose "$pose" --out "$d" "${extra[@]}" >/dev/null || { fail "$kind $name: hx-render failed"; continue; }
    read -r _ _ outside < <(python3 "$TMP/pe.py" geometry "$d/truth.json")
    # the truth, not the pose arithmetic, says what is out of view: $name only
    names=$(tr ',' '\n' <<<"$outside" | cut -d: -f2 | sort -u)
    if [ "$names" != "$name" ]; then
        fail "$kind $name: truth.json has out of view '$outside', expected $name only"
        continue
    fi
    "$POSE" --left "$d/left.png" --right "$d/right.png" --calib "$TMP/true.yaml" --markers $markers \
        --format json >"$d/out" 2>"$d/err"; rc=$?
    msg=$(head -c 300 "$d/err")
    sideok=0   # the message names an image the marker is out of
    for s in left right; do
        [[ ,$outside, == *",$s:$name,"* ]] && grep -q "$s image" "$d/err" && sideok=1
    done
    check "$kind, $name out of view ($outside): exit 1 ($rc), no pose printed, message names '$name', its image and the files: $msg" \
        test $rc -eq 1 -a ! -s "$d/out" -a $sideok -eq 1 -a "$(grep -c "$name" "$d/err")" -ge 1 \
        -a -n "$(grep -F "frame 0 ($d/left.png, $d/right.png): " "$d/err")"
done

# --config's [pipeline] method and [detect] kind hold unless --method and
# --markers are given.  Method none: the adjusted markers are the raw ones.
D1=$TMP/disc01 T1=$TMP/tag01
printf '[pipeline]\nmethod = none\n' >"$TMP/m-none.ini"
printf '[detect]\nkind = apriltag\n' >"$TMP/k-tag.ini"
cat >"$TMP/jm.py" <<'PY'
import json, sys
o = [json.loads(l) for l in open(sys.argv[1]) if l.strip()]
if len(o) != 1:
    sys.exit("%d results" % len(o))
o = o[0]
same = o["raw_mm"] == o["adjusted_mm"] and len(o["raw_mm"]) == 4
print(o["method"], "same" if same else "adjusted")
PY
"$POSE" --left "$D1/left.png" --right "$D1/right.png" --calib "$TMP/true.yaml" --config "$TMP/m-none.ini" \
    --format json >"$TMP/m1.json" 2>"$TMP/m1.err"; rc=$?
got=$(python3 "$TMP/jm.py" "$TMP/m1.json" 2>&1)
check "[pipeline] method = none from --config: exit 0 ($rc), method none, adjusted = raw ($got)" \
    test $rc -eq 0 -a "$got" = "none same"
"$POSE" --left "$D1/left.png" --right "$D1/right.png" --calib "$TMP/true.yaml" --config "$TMP/m-none.ini" \
    --method rigid --format json >"$TMP/m2.json" 2>"$TMP/m2.err"; rc=$?
got=$(python3 "$TMP/jm.py" "$TMP/m2.json" 2>&1)
check "--method rigid overrides the file's none: exit 0 ($rc), method rigid ($got)" \
    test $rc -eq 0 -a "${got%% *}" = rigid
"$POSE" --left "$T1/left.png" --right "$T1/right.png" --calib "$TMP/true.yaml" --config "$TMP/k-tag.ini" \
    --format json >"$TMP/k1.json" 2>"$TMP/k1.err"; rc=$?
got=$(python3 "$TMP/jm.py" "$TMP/k1.json" 2>&1)
check "[detect] kind = apriltag from --config finds the tags: exit 0 ($rc), one pose ($got): $(head -c 200 "$TMP/k1.err")" \
    test $rc -eq 0 -a "${got%% *}" = rigid
"$POSE" --left "$T1/left.png" --right "$T1/right.png" --calib "$TMP/true.yaml" --config "$TMP/k-tag.ini" \
    --markers colour --format json >"$TMP/k2.json" 2>"$TMP/k2.err"; rc=$?
check "--markers colour overrides the file's apriltag: no coloured disc in a tag image, exit 1 ($rc)" \
    test $rc -eq 1 -a ! -s "$TMP/k2.json"

# Settings each in range but impossible together: both keys named.
printf '[detect]\nmin_area_px = 5000\nmax_area_px = 10\n' >"$TMP/area.ini"
err=$("$POSE" --left "$D1/left.png" --right "$D1/right.png" --config "$TMP/area.ini" 2>&1 >/dev/null); rc=$?
check "min_area_px 5000 > max_area_px 10: exit 1 ($rc), the file and both keys named: $err" \
    test $rc -eq 1 -a -n "$(grep -F "area.ini" <<<"$err" | grep -F min_area_px | grep -F max_area_px)"

# The [pose] transform's values: out of range (1e38 mm loaded, then failed
# every frame as degenerate) or one long number with a second (a split token
# made it three) are refused at load, naming the file:line and the key.
printf '[pose]\nrobot_from_cam_t_mm = 1e38 1e38 1e38\n' >"$TMP/t-big.ini"
printf '[pose]\nrobot_from_cam_t_mm = 1.0000000000000000000000000000000000000000000000001 2\n' >"$TMP/t-two.ini"
for f in t-big t-two; do
    "$POSE" --left "$D1/left.png" --right "$D1/right.png" --calib "$TMP/true.yaml" \
        --config "$TMP/$f.ini" >"$TMP/$f.out" 2>"$TMP/$f.err"; rc=$?
    check "[pose] $(sed -n 2p "$TMP/$f.ini"): exit 1 ($rc), no pose, the file:line and key named: $(head -c 300 "$TMP/$f.err")" \
        test $rc -eq 1 -a ! -s "$TMP/$f.out" -a -n "$(grep -F "hx-pose: $TMP/$f.ini:2: [pose] robot_from_cam_t_mm = " "$TMP/$f.err")"
done

# Without a [pose] transform the pose is in the left rectified camera frame,
# as --help says, which also names the keys that change it and their source.
"$POSE" --left "$D1/left.png" --right "$D1/right.png" --calib "$TMP/true.yaml" --method rigid \
    --format json >"$TMP/cam.json" 2>"$TMP/cam.err"; rc=$?
read -r cpos cang < <(python3 "$TMP/pe.py" camframe "$D1/truth.json" "$TMP/true.yaml" "$TMP/cam.json")
holds "no --config: exit 0 ($rc), the pose is the truth in the left rectified camera frame (rigid: $cpos mm, $cang deg; bounds as above 0.15 mm, 0.3 deg)" \
    'r == 0 && p < 0.15 && a < 0.3' r="$rc" p="${cpos:-}" a="${cang:-}"
help=$("$POSE" --help 2>&1); rc=$?
# the help's lines joined, so that a phrase may break across them
flat=$(tr -s ' \n' ' ' <<<"$help")
okh=1
for want in "robot_from_cam_zyx_deg" "robot_from_cam_t_mm" "hx-calib robot" \
    "the pose is in the left rectified camera frame"; do
    [[ $flat == *"$want"* ]] || { okh=0; echo "     --help lacks '$want'"; }
done
check "--help: exit 0 ($rc), says which frame the pose is in without the [pose] keys, names both keys and hx-calib robot" \
    test $rc -eq 0 -a $okh -eq 1
err=$("$POSE" --help 2>&1 >/dev/full); rc=$?
check "--help > /dev/full: exit 1 ($rc) and says so: $err" \
    test $rc -eq 1 -a -n "$(grep -F "hx-pose: standard output: " <<<"$err")"

# One file as both images (by any name), or one folder as both sequences,
# is refused: the same image twice holds no stereo (it gave a pose ~650 mm
# off, exit 0).  Without --calib only the paper rig's 640x480 images are
# taken: its principal point is their centre.
ln -s "$D1/left.png" "$TMP/alias.png"
for spec in "--left|$D1/left.png|--right|$D1/left.png|file" "--left|$D1/left.png|--right|$TMP/alias.png|file" \
            "--left-dir|$D1|--right-dir|$D1/.|folder"; do
    IFS='|' read -r o1 v1 o2 v2 what <<<"$spec"
    err=$("$POSE" "$o1" "$v1" "$o2" "$v2" 2>&1 >/dev/null); rc=$?
    check "$o1 $v1 $o2 $v2: exit 2 ($rc), the same $what named: $err" \
        test $rc -eq 2 -a "$err" = "hx-pose: $v1 and $v2 are the same $what: a stereo pair needs two images"
done
python3 - "$TMP/small-l.png" "$TMP/small-r.png" <<'PY'
import struct, sys, zlib
w, h = 320, 240  # a plain grey PNG, written by hand
def chunk(kind, data):
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)
raw = b"".join(b"\0" + b"\x80" * (3 * w) for _ in range(h))
png = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)) + \
      chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b"")
for name in sys.argv[1:]:
    open(name, "wb").write(png)
PY
err=$("$POSE" --left "$TMP/small-l.png" --right "$TMP/small-r.png" 2>&1 >/dev/null); rc=$?
check "a 320x240 pair without --calib: exit 1 ($rc), both sizes named: $err" \
    test $rc -eq 1 -a "$err" = "hx-pose: without --calib the images are taken as the paper's rig's, 640x480; $TMP/small-l.png has 320x240 (give its --calib)"

# Messages are whole after a long directory name (170 characters: a reason
# cut at 255 characters ended mid-word), with their known final words; and a
# message longer than hx-pose holds says it was cut.
LD=$TMP/$(printf 'd%.0s' {1..170})
mkdir -p "$LD"
python3 "$TMP/pe.py" flip_p2 "$TMP/true.yaml" "$LD/c.yaml"
err=$("$POSE" --left "$D1/left.png" --right "$D1/right.png" --calib "$LD/c.yaml" 2>&1 >/dev/null); rc=$?
check "--calib DIR/c.yaml with a negative baseline, DIR 170 characters: exit 1 ($rc), the whole message: ...${err: -120}" \
    test $rc -eq 1 -a -n "$(grep -F "hx-pose: $LD/c.yaml: P1/P2 are not a horizontal rectified rig" <<<"$err" |
                             grep -F "(P2[0][3] = -fx * baseline, P2[1][3] = 0, same fy and cy): ")"
printf '[detect]\nmin_area_px = 50000\n' >"$LD/v.ini"
err=$("$POSE" --left "$D1/left.png" --right "$D1/right.png" --config "$LD/v.ini" 2>&1 >/dev/null); rc=$?
check "--config DIR/v.ini, min_area_px 50000 above the default max_area_px 40000, DIR 170 characters: exit 1 ($rc), the whole message: ...${err: -120}" \
    test $rc -eq 1 -a -n "$(grep -F "hx-pose: $LD/v.ini: [detect] min_area_px (50000) is above max_area_px (40000)" <<<"$err" |
                             grep -F "; min_area_px must be <= max_area_px")"
far=$TMP/$(printf './%.0s' {1..5000})left.png
err=$("$POSE" --left "$far" --right "$D1/right.png" 2>&1 >/dev/null); rc=$?
check "--left of 10000 characters: exit 1 ($rc), the message says it was cut: ...${err: -120}" \
    test $rc -eq 1 -a -n "$(grep -F "hx-pose: $TMP/././" <<<"$err" | grep "message cut")"

# A calibration in board squares measures nothing in mm: refused, naming the
# file and the fix.  hexa-ctl reads it before the camera and the bus (exit 2).
sed 's/^length_unit: .*/length_unit: squares/' "$TMP/true.yaml" >"$TMP/squares.yaml"
err=$("$POSE" --left "$D1/left.png" --right "$D1/right.png" --calib "$TMP/squares.yaml" 2>&1 >/dev/null); rc=$?
check "hx-pose --calib in squares: exit 1 ($rc), the file and --square-mm named: $err" \
    test $rc -eq 1 -a -n "$(grep -F "$TMP/squares.yaml: lengths are in board squares" <<<"$err" | grep -F -e --square-mm)"
printf '[vision]\nleft = /hexavis-truth-pose-e2e-none\nright = /hexavis-truth-pose-e2e-none\n' >"$TMP/nocam.ini"
err=$("$CTL" -c "$TMP/nocam.ini" --control hybrid-rigid -i hxnosuch0 --calib "$TMP/squares.yaml" 2>&1 >/dev/null); rc=$?
check "hexa-ctl --calib in squares: exit 2 ($rc), the file and --square-mm named: $(head -c 300 <<<"$err")" \
    test $rc -eq 2 -a -n "$(grep -F "$TMP/squares.yaml: lengths are in board squares" <<<"$err" | grep -F -e --square-mm)"
# written before length_unit: square_mm 25 stays mm, and measures as before
grep -v '^length_unit:' "$TMP/true.yaml" >"$TMP/old.yaml"
"$POSE" --left "$D1/left.png" --right "$D1/right.png" --calib "$TMP/old.yaml" --format json \
    >"$TMP/old.json" 2>"$TMP/old.err"; rc=$?
"$POSE" --left "$D1/left.png" --right "$D1/right.png" --calib "$TMP/true.yaml" --format json >"$TMP/new.json" 2>/dev/null
check "a calibration without length_unit, square_mm 25: mm, the same pose (exit $rc): $(head -c 200 "$TMP/old.err")" \
    test $rc -eq 0 -a -s "$TMP/old.json" -a "$(cmp -s "$TMP/old.json" "$TMP/new.json" && echo same)" = same

# Results that cannot be written are an error, in both formats.
for fmt in csv json; do
    err=$("$POSE" --left "$D1/left.png" --right "$D1/right.png" --calib "$TMP/true.yaml" \
          --format $fmt 2>&1 >/dev/full); rc=$?
    check "--format $fmt > /dev/full: exit 1 ($rc) and says so: $err" \
        test $rc -eq 1 -a -n "$(grep "standard output" <<<"$err")"
done
# a full disk under stdout: a 0-block file size limit (SIGXFSZ ignored: EFBIG)
err=$( (trap '' XFSZ; ulimit -f 0; exec "$POSE" --left "$D1/left.png" --right "$D1/right.png" \
        --calib "$TMP/true.yaml" --format json >"$TMP/full.json") 2>&1); rc=$?
check "--format json > a file that cannot grow: exit 1 ($rc) and says so: $err" \
    test $rc -eq 1 -a -n "$(grep "standard output" <<<"$err")"

summary pose-e2e
