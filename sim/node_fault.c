/* Injected faults on a node's frames; see node_fault.h. */
#include "node_fault.h"

#include "hexavis/co_common.h"

bool hx_sim_is_heartbeat(const hx_can_frame *f, int node_id)
{
    return hx_co_frame_is_sff_data(f) && f->id == HX_CO_FC_HEARTBEAT + (uint32_t)node_id &&
           f->dlc >= 1u && f->data[0] != HX_NMT_STATE_BOOTUP;
}

bool hx_sim_sdo_abort_reply(const hx_can_frame *req, int node_id, hx_nmt_state state,
                            uint32_t code, hx_can_frame *reply)
{
    if (state != HX_NMT_STATE_PREOPERATIONAL && state != HX_NMT_STATE_OPERATIONAL)
        return false;
    if (req->dlc < 4u || (req->data[0] & 0xE0u) == 0x80u)
        return false;
    hx_co_frame_init(reply, HX_CO_FC_SDO_S2C + (uint32_t)node_id, 8);
    reply->data[0] = 0x80;
    reply->data[1] = req->data[1];
    reply->data[2] = req->data[2];
    reply->data[3] = req->data[3];
    hx_co_put_u32(&reply->data[4], code);
    return true;
}
