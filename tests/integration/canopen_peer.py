#!/usr/bin/env python3
"""canopen_peer: CANopen slaves served by the PyPI canopen package, an
implementation independent of hexavis, for the master's integration checks.

usage: canopen_peer.py [--iface vcan0] [--eds sim/hexavis-drive.eds] [-v] NODE_ID...

One canopen.LocalNode per node-ID, all serving the same EDS on one
python-can socketcan bus.  Once the bus is open and every node has sent its
power-on boot-up, one line goes to stdout:

    canopen_peer: ready, nodes 5,6 on vcan0

and nothing else does (the log goes to stderr).  SIGTERM or SIGINT stops it
with status 0.

The SDO server (expedited and segmented transfers, aborts such as
0x06020000 for a missing object), the heartbeat producer driven by 0x1017,
the NMT state machine and the EMCY producer are the package's own.  Two
things are added here:

- Boot-up after NMT reset node / reset communication.  The package's
  NmtSlave only sets its state to initialising on a reset (and keeps a
  running heartbeat going with that state, 0x00, which reads as a boot-up
  every period); it sends no boot-up message and never reaches
  pre-operational.  So this script also subscribes to COB-ID 0: before the
  package's handler it stops the heartbeat, after it it restores the
  default values the reset covers (0x1000-0x1FFF for reset communication,
  everything for reset node), sends the boot-up 0x700 + id {0x00} and
  enters pre-operational, which starts the heartbeat from 0x1017.
- 0x2001 "Simulated error code" (see the EDS): writing a non-zero error code
  sends that EMCY with error register bit 0 (generic) set, and sets 0x1001;
  writing 0 sends the error reset EMCY and clears 0x1001.  Manufacturer
  bytes of the EMCY: 'H', 'X', node-ID, 0, 0.
"""
import argparse
import logging
import signal
import struct
import sys
import threading

import canopen

NMT_RESET_NODE = 0x81
NMT_RESET_COMM = 0x82
NMT_ENTER_PREOP = 0x80
SIMULATED_ERROR = 0x2001
ERROR_REGISTER = 0x1001


class Peer:
    def __init__(self, network, node_id, eds):
        self.node = canopen.LocalNode(node_id, eds)
        # Subscribed before add_node so that it runs before the package's
        # own NMT handler, and after_nmt after it (callbacks run in order).
        network.subscribe(0, self.before_nmt)
        network.add_node(self.node)
        network.subscribe(0, self.after_nmt)
        self.node.add_write_callback(self.on_write)

    def _reset_for_me(self, data):
        return (len(data) == 2 and data[0] in (NMT_RESET_NODE, NMT_RESET_COMM)
                and data[1] in (0, self.node.id))

    def before_nmt(self, can_id, data, timestamp):
        if self._reset_for_me(data):
            self.node.nmt.stop_heartbeat()

    def after_nmt(self, can_id, data, timestamp):
        if not self._reset_for_me(data):
            return
        self.reset(data[0])

    def reset(self, cmd):
        store = self.node.data_store
        for index in list(store):
            if cmd == NMT_RESET_NODE or 0x1000 <= index <= 0x1FFF:
                del store[index]
        # In state initialising NmtSlave.send_command() sends the boot-up;
        # initialising -> pre-operational starts the heartbeat from 0x1017.
        self.node.nmt.send_command(cmd)
        self.node.nmt.send_command(NMT_ENTER_PREOP)

    def on_write(self, index, subindex, od, data, **kwargs):
        if index != SIMULATED_ERROR:
            return
        (code,) = struct.unpack_from("<H", data)
        register = 0x01 if code else 0x00
        self.node.set_data(ERROR_REGISTER, 0, bytes([register]))
        self.node.emcy.send(code, register, bytes([ord("H"), ord("X"), self.node.id, 0, 0]))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--iface", default="vcan0")
    ap.add_argument("--eds", default="sim/hexavis-drive.eds")
    ap.add_argument("-v", "--verbose", action="store_true")
    ap.add_argument("nodes", nargs="+", type=int)
    args = ap.parse_args()
    logging.basicConfig(stream=sys.stderr, level=logging.INFO if args.verbose else logging.WARNING,
                        format="canopen_peer: %(levelname)s %(name)s: %(message)s")
    if any(not 1 <= n <= 127 for n in args.nodes) or len(set(args.nodes)) != len(args.nodes):
        ap.error("node-IDs must be distinct and 1..127")

    stop = threading.Event()
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    signal.signal(signal.SIGINT, lambda *_: stop.set())

    network = canopen.Network()
    peers = [Peer(network, n, args.eds) for n in args.nodes]
    # Only what the nodes subscribed to (NMT, their SDO requests, LSS) reaches
    # this process: in an emulated guest it reads a few hundred frames a
    # second, and the rest of the bus (a 64 KiB transfer with another node, a
    # scan's 127 requests and aborts) would queue ahead of its own requests.
    network.connect(interface="socketcan", channel=args.iface,
                    can_filters=[{"can_id": c, "can_mask": 0x7FF} for c in sorted(network.subscribers)])
    try:
        for p in peers:  # power-on: boot-up, then pre-operational
            p.reset(NMT_RESET_NODE)
        print(f"canopen_peer: ready, nodes {','.join(map(str, args.nodes))} on {args.iface}",
              flush=True)
        while not stop.wait(0.5):
            network.check()  # re-raises a failure of the receive thread
    finally:
        network.disconnect()
    return 0


if __name__ == "__main__":
    sys.exit(main())
