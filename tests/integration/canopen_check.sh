#!/usr/bin/env bash
# The hexavis CANopen master against an independent CANopen implementation.
#
#   tests/integration/canopen_check.sh BUILD_DIR [IFACE]     (inside vcan0:
#   tools/with-vcan -- tests/integration/canopen_check.sh build/release)
#
# 1. sim/hexavis-drive.eds loads in the PyPI canopen package, and what the
#    package makes of it agrees with a plain configparser reading (the
#    values the master is then checked against come from that reading).
# 2. tests/integration/canopen_peer.py serves the EDS as nodes 5 and 6 in
#    the background; once it prints its readiness line, co_master_check runs
#    against it (node 9 is served by nobody); then the peer is stopped and
#    must exit cleanly without having logged an error.
# Last line "canopen_check: N passed, M failed"; status 1 on any failure.
set -uo pipefail
cd "$(dirname "$0")/../.."
B=${1:?usage: tests/integration/canopen_check.sh BUILD_DIR [IFACE]}
IFACE=${2:-vcan0}
. tests/support/check.sh
EDS=sim/hexavis-drive.eds
NODE=5 OTHER=6 UNSERVED=9
finish() { summary canopen_check; exit; }

need canopen_check "$PY" "$B/tests/integration/co_master_check"

# 1. The EDS: configparser gives the expectations (one per line), canopen
#    must read the same.
eds_out=$("$PY" - "$EDS" "$NODE" <<'EOF'
import configparser, sys
import canopen
eds_path, node = sys.argv[1], int(sys.argv[2])
cp = configparser.RawConfigParser(inline_comment_prefixes=(";",))
cp.optionxform = str
cp.read(eds_path)
passed = failed = 0
def check(ok, what):
    global passed, failed
    print(("PASS " if ok else "FAIL ") + what)
    passed += ok; failed += not ok

def default(section):
    return cp.get(section, "DefaultValue")

expect = []
for sec, idx, sub in (("1000", 0x1000, 0), ("1018sub1", 0x1018, 1), ("1018sub2", 0x1018, 2),
                      ("1018sub3", 0x1018, 3), ("1018sub4", 0x1018, 4), ("1017", 0x1017, 0)):
    expect.append(f"u32:{idx:04X}:{sub:02X}={int(default(sec), 0):#010x}")
expect.append(f"str:1008:00={default('1008')}")

try:
    od = canopen.import_od(eds_path, node)
    local = canopen.LocalNode(node, eds_path)
    check(True, f"canopen {canopen.__version__} loads {eds_path} ({len(od)} objects)")
except Exception as e:
    check(False, f"canopen cannot load {eds_path}: {e!r}")
    print(f"eds: {passed} passed, {failed} failed")
    sys.exit(1)

required = [0x1000, 0x1001, 0x1008, 0x1009, 0x100A, 0x1017, 0x1018,
            *range(0x1400, 0x1404), *range(0x1600, 0x1604), *range(0x1800, 0x1804),
            *range(0x1A00, 0x1A04), 0x6040, 0x6041, 0x6060, 0x6061, 0x6064, 0x606C,
            0x6071, 0x6072, 0x6077, 0x607A, 0x607D, 0x2000]
missing = [f"{i:04X}" for i in required if i not in od]
check(not missing, f"all required objects present (missing: {missing or 'none'})")
dev = local.get_data(0x1000, 0)
check(int.from_bytes(dev, "little") == int(default("1000"), 0) and (dev[0] | dev[1] << 8) == 0x0192,
      f"0x1000 device type {int.from_bytes(dev, 'little'):#010x}: CiA 402 profile")
name = local.get_data(0x1008, 0)
check(name == default("1008").encode() and len(name) > 4,
      f"0x1008 \"{name.decode()}\" ({len(name)} bytes: segmented upload)")
ident = [od[0x1018][s].default for s in range(1, 5)]
check(ident == [int(default(f"1018sub{s}"), 0) for s in range(1, 5)],
      "0x1018:01..04 as configparser reads them: " + " ".join(f"{v:#010x}" for v in ident))
# $NODEID in the COB-IDs, bit 31 on the PDOs co_boot leaves disabled.
cobs = {i: od[i][1].default for i in (*range(0x1400, 0x1404), *range(0x1800, 0x1804))}
want = {0x1400: 0x200 + node, 0x1401: 0x300 + node, 0x1402: 0x80000400 + node,
        0x1403: 0x80000500 + node, 0x1800: 0x180 + node, 0x1801: 0x80000280 + node,
        0x1802: 0x80000380 + node, 0x1803: 0x80000480 + node}
check(cobs == want, f"PDO COB-IDs for node {node}: " + " ".join(f"{i:04X}={v:#x}" for i, v in cobs.items()))
check(od[0x2000].data_type == canopen.objectdictionary.DOMAIN and od[0x2000].writable,
      "0x2000 test buffer is a writable DOMAIN")
for e in expect:
    print("EXPECT " + e)
print(f"eds: {passed} passed, {failed} failed")
EOF
)
eds_rc=$?
printf '%s\n' "$eds_out" | grep -v '^EXPECT '
absorb "the EDS reading" "$eds_rc" "$eds_out"
mapfile -t expects <<<"$(sed -n "s/^EXPECT //p" <<<"$eds_out")"
if [ "${#expects[@]}" -ne 7 ]; then
    fail "the EDS gave ${#expects[@]} of 7 expected values"
    finish
fi

# 2. The peer, then the master against it.
peer_log=$(mktemp "${TMPDIR:-/tmp}/canopen_peer.XXXXXX")
peer_pid=
trap 'if [ -n "$peer_pid" ]; then kill "$peer_pid" 2>/dev/null; fi; rm -f "$peer_log"' EXIT
coproc PEER { exec "$PY" -u tests/integration/canopen_peer.py --iface "$IFACE" --eds "$EDS" \
                  "$NODE" "$OTHER" 2>"$peer_log"; }
peer_pid=$PEER_PID
ready=
# Python starts slowly in the emulated guest; 60 s only bounds a failure.
# Python and the canopen package take tens of seconds to start in an
# emulated guest (more on a loaded machine): a generous bound, not a pause.
while read -r -t 240 -u "${PEER[0]}" line; do
    case $line in "canopen_peer: ready"*) ready=$line; break ;; esac
done
if [ -z "$ready" ]; then
    fail "canopen_peer printed no readiness line; its log:"
    sed 's/^/    /' "$peer_log"
    kill "$peer_pid" 2>/dev/null; wait "$peer_pid" 2>/dev/null; peer_pid=
    finish
fi
pass "$ready"

master_out=$("$B/tests/integration/co_master_check" "$IFACE" "$NODE" "$OTHER" "$UNSERVED" "${expects[@]}" 2>&1)
master_rc=$?
printf '%s\n' "$master_out"
absorb co_master_check "$master_rc" "$master_out"

kill -TERM "$peer_pid"
wait "$peer_pid"; peer_rc=$?
peer_pid=
if [ "$peer_rc" -eq 0 ] && ! grep -q . "$peer_log"; then
    pass "canopen_peer stopped cleanly, nothing logged"
else
    fail "canopen_peer exited with $peer_rc; its log:"
    sed 's/^/    /' "$peer_log"
fi
finish
