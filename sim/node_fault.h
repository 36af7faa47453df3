/*
 * What hexa-sim's injected faults (sim_config.h) do to a node's frames
 * beside its drive (co_drive.h), which runs unchanged.  Host code, part of
 * the hexa-sim program.
 */
#ifndef HX_SIM_NODE_FAULT_H
#define HX_SIM_NODE_FAULT_H

#include "hexavis/can_frame.h"
#include "hexavis/co_nmt.h"

#include <stdbool.h>
#include <stdint.h>

/* Whether f, from node node_id, is one of its heartbeats (COB-ID 0x700 +
 * node-ID, a state byte), which the no-heartbeat fault drops.  Its boot-up
 * message has the same COB-ID and state byte 0 and is not one: after a
 * reset the node still says it is there. */
bool hx_sim_is_heartbeat(const hx_can_frame *f, int node_id);

/* The sdo-abort fault's answer to req, an SDO request to node node_id whose
 * NMT state is state: an abort transfer with code and req's multiplexer,
 * from node_id's SDO server COB-ID.  None (false) where the node's SDO
 * server would not answer either: outside pre-operational and operational
 * (CiA 301), to a request shorter than its multiplexer, or to the client's
 * own abort.  true with *reply written, or false. */
bool hx_sim_sdo_abort_reply(const hx_can_frame *req, int node_id, hx_nmt_state state,
                            uint32_t code, hx_can_frame *reply);

#endif
