"""The candump -L trace of a hexa-ctl run, decoded with the DBC by cantools
(an independent decoder), against hexa-ctl's own CSV log of the same run.

    trace_vs_log.py DBC CANDUMP_LOG CTL_CSV RATED_TORQUE_NM

Checks, one PASS/FAIL line each:
  - every frame but the recorder's 0x7FE/0x7FF markers and the boot's SDO
    transfers (0x580+n, 0x600+n: a request/response protocol, which a DBC
    does not describe) is a message of the DBC and decodes;
  - the SYNCs on the bus number the controller's cycles (cycle k's row of
    the CSV follows the k-th SYNC);
  - after SYNC k, each drive's TPDO1 PositionActual (deg) is the act_i_deg
    the controller logged for cycle k, and its RPDO1 TargetTorque (% of
    rated) is the tau_i_nm it logged, to the DBC's resolution.
Prints "trace: N passed, M failed".
"""
import csv
import re
import sys

import cantools

dbc_path, log_path, csv_path, rated = sys.argv[1], sys.argv[2], sys.argv[3], float(sys.argv[4])
db = cantools.database.load_file(dbc_path)
line_re = re.compile(r"^\(\d+\.\d+\) \S+ ([0-9A-F]{3})#([0-9A-F]*)$")
passed = failed = 0


def verdict(ok, text):
    global passed, failed
    if ok:
        passed += 1
    else:
        failed += 1
    print(("PASS " if ok else "FAIL ") + text)


frames, unknown, undecodable, sdo = [], [], [], 0
for n, line in enumerate(open(log_path), 1):
    m = line_re.match(line.strip())
    if not m:
        undecodable.append(n)
        continue
    cob, data = int(m.group(1), 16), bytes.fromhex(m.group(2))
    if cob in (0x7FE, 0x7FF):
        continue
    if 0x581 <= cob <= 0x5FF or 0x601 <= cob <= 0x67F:
        sdo += 1
        continue
    try:
        msg = db.get_message_by_frame_id(cob)
    except KeyError:
        unknown.append("0x%03X" % cob)
        continue
    try:
        frames.append((msg.name, msg.decode(data)))
    except Exception as e:  # noqa: BLE001 - any decode failure is the finding
        undecodable.append("%d (%s: %s)" % (n, msg.name, e))
verdict(not unknown and not undecodable and frames,
        "%d frames decode with the DBC, besides %d SDO frames (unknown ids %s, undecodable %s)"
        % (len(frames), sdo, sorted(set(unknown))[:5] or "none", undecodable[:5] or "none"))

rows = {int(r["cycle"]): r for r in csv.DictReader(open(csv_path))}
cycle = -1
pos_bad = tq_bad = pos_n = tq_n = 0
worst_pos = worst_tq = 0.0
for name, sig in frames:
    if name == "SYNC":
        cycle += 1
        continue
    row = rows.get(cycle)
    if row is None:
        continue
    m = re.match(r"(TPDO1|RPDO1)_Drive(\d)$", name)
    if not m:
        continue
    i = m.group(2)
    if m.group(1) == "TPDO1":
        d = abs(sig["PositionActual"] - float(row["act%s_deg" % i]))
        worst_pos, pos_n = max(worst_pos, d), pos_n + 1
        pos_bad += d > 1e-4
    else:
        want = float(row["tau%s_nm" % i]) / rated * 100.0
        d = abs(sig["TargetTorque"] - want)
        worst_tq, tq_n = max(worst_tq, d), tq_n + 1
        tq_bad += d > 0.051  # 0.1 % steps, the controller rounds to the nearest
verdict(cycle + 1 == len(rows), "%d SYNCs on the bus, %d cycles in the log" % (cycle + 1, len(rows)))
verdict(pos_n >= 6 * (len(rows) - 1) and pos_bad == 0,
        "%d TPDO1 positions equal the logged act_i_deg (worst %.2g deg, %d off)" % (pos_n, worst_pos, pos_bad))
verdict(tq_n >= 6 * (len(rows) - 1) and tq_bad == 0,
        "%d RPDO1 torques equal the logged tau_i_nm (worst %.3f %%, %d off)" % (tq_n, worst_tq, tq_bad))
print("trace: %d passed, %d failed" % (passed, failed))
sys.exit(1 if failed else 0)
