#include "hexavis/co_drive.h"

#include <string.h>

#include "hexavis/co_common.h"
#include "hexavis/co_emcy.h"
#include "hexavis/co_sdo.h"
#include "hexavis/status.h"

/* CiA 301 table 21 codes of the PDO errors. */
#define EMCY_RPDO_SHORT 0x8210u
#define EMCY_RPDO_LONG 0x8220u
#define EMCY_RPDO_TIMEOUT 0x8250u
#define EMCY_RESET 0x0000u
#define COBID_SYNC_RESERVED 0x7FFFF800ul /* bit 30 (this node generates SYNC) and 11..29 */
#define COBID_EMCY_RESERVED 0x7FFFF800ul /* bit 30 reserved, 11..29: 29-bit ids */

hx_drive_config hx_drive_default_config(uint8_t node_id)
{
    hx_drive_config c;
    memset(&c, 0, sizeof c);
    c.node_id = node_id;
    c.vendor_id = 0x48455841ul;
    c.product_code = 0x00010402ul;
    c.revision = 0x00010000ul;
    c.serial = 0x20250001ul;
    c.sdo_timeout_ms = 1000u;
    c.axis = hx_402_drive_default_config();
    c.pdo = hx_pdo_slave_default_config(node_id);
    return c;
}

/*
 * 0x1005 and 0x1014 (CiA 301 §7.5.2.5, §7.5.2.17): reserved bits clear,
 * and a restricted CAN-ID (hx_co_id_restricted()) refused; the EMCY's
 * CAN-ID changes as a PDO's does (hx_co_cob_id_change_ok()).
 */
static uint32_t cob_hook(void *ctx, const hx_od_entry *e, const uint8_t *data, size_t size)
{
    int64_t old = 0;
    uint32_t v = hx_co_get_u32(data), id = v & HX_CAN_SFF_MASK;
    (void)ctx;
    (void)size;
    if (e->index == 0x1005)
        return (v & COBID_SYNC_RESERVED) || hx_co_id_restricted(id) ? HX_SDO_ABORT_INVALID_VALUE
                                                                      : 0;
    hx_od_entry_get_int(e, &old); /* the value in force: the hook runs before the store */
    return (v & COBID_EMCY_RESERVED) || !hx_co_cob_id_change_ok((uint32_t)old, v)
               ? HX_SDO_ABORT_INVALID_VALUE
               : 0;
}

static uint32_t sim_error_hook(void *ctx, const hx_od_entry *e, const uint8_t *data, size_t size)
{
    hx_drive *d = ctx;
    uint16_t code = hx_co_get_u16(data);
    (void)e;
    (void)size;
    if (code != 0)
        hx_402_drive_fault(&d->axis, code);
    return 0;
}

/* The communication and manufacturer variables at their defaults. */
static void comm_defaults(hx_drive *d)
{
    d->cob_id_sync = HX_CO_FC_SYNC;
    d->cob_id_emcy = hx_co_cob_id(HX_CO_FC_EMCY, d->cfg.node_id);
}

static void app_defaults(hx_drive *d)
{
    d->error_register = 0;
    d->emcy_reg_extra = 0;
    d->test_len = 0;
    memset(d->test_buf, 0, sizeof d->test_buf);
    d->sim_error = 0;
}

static size_t build(hx_drive *d)
{
    hx_od_entry *o = d->entries;
    size_t n = 0, k;
    o[n++] = hx_od_var(0x1000, 0, HX_OD_UNSIGNED32, HX_OD_RO, &d->device_type, 0);
    o[n] = hx_od_var(0x1001, 0, HX_OD_UNSIGNED8, HX_OD_RO, &d->error_register, 0);
    o[n++].flags = HX_OD_FLAG_PDO;
    o[n] = hx_od_var(0x1005, 0, HX_OD_UNSIGNED32, HX_OD_RW, &d->cob_id_sync, 0);
    o[n++].hook = cob_hook;
    o[n++] = hx_od_var(0x1008, 0, HX_OD_VISIBLE_STRING, HX_OD_CONST, d->name, sizeof d->name);
    o[n++] = hx_od_var(0x1009, 0, HX_OD_VISIBLE_STRING, HX_OD_CONST, d->hw_version,
                       sizeof d->hw_version);
    o[n++] = hx_od_var(0x100A, 0, HX_OD_VISIBLE_STRING, HX_OD_CONST, d->sw_version,
                       sizeof d->sw_version);
    o[n] = hx_od_var(0x1014, 0, HX_OD_UNSIGNED32, HX_OD_RW, &d->cob_id_emcy, 0);
    o[n++].hook = cob_hook;
    o[n++] = hx_od_var(0x1017, 0, HX_OD_UNSIGNED16, HX_OD_RW, &d->nmt.heartbeat_ms, 0);
    o[n++] = hx_od_var(0x1018, 0, HX_OD_UNSIGNED8, HX_OD_CONST, &d->identity_sub0, 0);
    for (uint8_t s = 0; s < 4u; s++)
        o[n++] = hx_od_var(0x1018, (uint8_t)(s + 1u), HX_OD_UNSIGNED32, HX_OD_RO, &d->identity[s],
                           0);
    k = hx_pdo_slave_od_entries(&d->pdo, &o[n], HX_DRIVE_OD_ENTRIES - n);
    if (k == 0)
        return 0;
    n += k;
    o[n] = hx_od_var(0x2000, 0, HX_OD_DOMAIN, HX_OD_RW, d->test_buf, sizeof d->test_buf);
    o[n++].used = &d->test_len;
    o[n] = hx_od_var(0x2001, 0, HX_OD_UNSIGNED16, HX_OD_RW, &d->sim_error, 0);
    o[n].hook = sim_error_hook;
    o[n++].hook_ctx = d;
    k = hx_402_drive_od_entries(&d->axis, &o[n], HX_DRIVE_OD_ENTRIES - n);
    if (k == 0)
        return 0;
    return n + k;
}

int hx_drive_init(hx_drive *d, const hx_drive_config *cfg)
{
    hx_sdo_server_config sc;
    hx_nmt_slave_config nc;
    size_t n;
    if (d == NULL || cfg == NULL || !hx_co_node_id_valid(cfg->node_id) ||
        cfg->pdo.node_id != cfg->node_id)
        return HX_EINVAL;
    memset(d, 0, sizeof *d);
    d->cfg = *cfg;
    nc = hx_nmt_slave_default_config(cfg->node_id);
    sc = hx_sdo_server_default_config(cfg->node_id);
    sc.timeout_ms = cfg->sdo_timeout_ms;
    if (hx_nmt_slave_init(&d->nmt, &nc) != HX_OK || hx_pdo_slave_init(&d->pdo, &cfg->pdo) != HX_OK ||
        hx_402_drive_init(&d->axis, &cfg->axis) != HX_OK)
        return HX_EINVAL;
    d->device_type = HX_DRIVE_DEVICE_TYPE;
    memcpy(d->name, "hexavis virtual drive", sizeof "hexavis virtual drive");
    memcpy(d->hw_version, "1.0", sizeof "1.0");
    memcpy(d->sw_version, "hexavis 0.1", sizeof "hexavis 0.1");
    d->identity_sub0 = 4;
    d->identity[0] = cfg->vendor_id;
    d->identity[1] = cfg->product_code;
    d->identity[2] = cfg->revision;
    d->identity[3] = cfg->serial;
    comm_defaults(d);
    app_defaults(d);
    n = build(d);
    if (n != HX_DRIVE_OD_ENTRIES || hx_od_init(&d->od, d->entries, n) != HX_OK ||
        hx_sdo_server_init(&d->sdo, &sc, &d->od, d->sdo_buf, sizeof d->sdo_buf) != HX_OK ||
        hx_pdo_slave_reset(&d->pdo, &d->od) != HX_OK)
        return HX_EINVAL;
    return HX_OK;
}

bool hx_drive_rx(hx_drive *d, const hx_can_frame *f)
{
    if (d == NULL || f == NULL || !hx_co_frame_is_sff_data(f))
        return false;
    if (f->id == (d->cob_id_sync & HX_CAN_SFF_MASK) && f->dlc <= 1u) {
        if (!hx_nmt_slave_pdo_allowed(&d->nmt))
            return true;
        hx_pdo_slave_sync(&d->pdo, f->dlc == 1u, f->data[0]);
        return true;
    }
    return hx_nmt_slave_rx(&d->nmt, f) || hx_sdo_server_rx(&d->sdo, f) ||
           hx_pdo_slave_rx(&d->pdo, f);
}

static uint8_t class_bit(uint16_t code)
{
    switch (hx_emcy_code_class(code)) {
    case HX_EMCY_CLASS_CURRENT: return HX_EMCY_REG_CURRENT;
    case HX_EMCY_CLASS_VOLTAGE: return HX_EMCY_REG_VOLTAGE;
    case HX_EMCY_CLASS_TEMPERATURE: return HX_EMCY_REG_TEMPERATURE;
    case HX_EMCY_CLASS_MONITORING:
        return (code & 0xFF00u) == 0x8100u || (code & 0xFF00u) == 0x8200u
                   ? HX_EMCY_REG_COMMUNICATION
                   : 0u;
    default: return 0u;
    }
}

static void update_register(hx_drive *d)
{
    uint16_t code = hx_402_drive_error_code(&d->axis);
    uint8_t r = d->emcy_reg_extra;
    if (code != 0)
        r |= (uint8_t)(HX_EMCY_REG_GENERIC | class_bit(code));
    if (r != 0)
        r |= HX_EMCY_REG_GENERIC;
    d->error_register = r;
}

static void emcy(hx_drive *d, uint16_t code, hx_can_frame *tx, size_t *n)
{
    if (!hx_nmt_slave_emcy_allowed(&d->nmt) || (d->cob_id_emcy & HX_CO_COBID_INVALID))
        return;
    hx_emcy_encode(d->cfg.node_id, code, d->error_register, NULL, &tx[*n]);
    tx[*n].id = d->cob_id_emcy & HX_CAN_SFF_MASK;
    (*n)++;
}

static void on_reset(hx_drive *d, uint32_t ev)
{
    hx_sdo_server_reset(&d->sdo);
    comm_defaults(d);
    if (ev & HX_NMT_SLAVE_EV_RESET_NODE) {
        hx_402_drive_init(&d->axis, &d->cfg.axis);
        app_defaults(d);
    }
    hx_pdo_slave_reset(&d->pdo, &d->od);
}

int hx_drive_process(hx_drive *d, uint64_t now_ns, hx_can_frame *tx, size_t cap, size_t *n)
{
    hx_can_frame f;
    bool ready;
    uint32_t ev;
    size_t k;
    bool op;
    if (d == NULL || tx == NULL || n == NULL)
        return HX_EINVAL;
    *n = 0;
    if (cap < HX_DRIVE_TX_MAX)
        return HX_ENOSPC;

    hx_nmt_slave_process(&d->nmt, now_ns, &f, &ready, &ev);
    if (ev & HX_NMT_SLAVE_EV_RESET_COMM)
        on_reset(d, ev);
    if (ready)
        tx[(*n)++] = f;

    if (hx_nmt_slave_sdo_allowed(&d->nmt)) {
        hx_sdo_server_process(&d->sdo, now_ns, &f, &ready);
        if (ready)
            tx[(*n)++] = f;
    } else {
        hx_sdo_server_reset(&d->sdo);
    }

    op = hx_nmt_slave_pdo_allowed(&d->nmt);
    hx_pdo_slave_process_rx(&d->pdo, now_ns, op, &ev);
    /* Of a right and a wrong frame handled in one call the order is not
     * known: the error stands until a right one comes alone. */
    if (ev & (HX_PDO_SLAVE_EV_RPDO_SHORT | HX_PDO_SLAVE_EV_RPDO_LONG))
        d->rpdo_length_error = true;
    else if ((ev & HX_PDO_SLAVE_EV_RPDO_OK) || !op)
        d->rpdo_length_error = false;
    const uint8_t comm_before = d->emcy_reg_extra;
    d->emcy_reg_extra = d->rpdo_length_error ? HX_EMCY_REG_COMMUNICATION : 0u;
    for (k = 0; k < HX_PDO_SLAVE_N; k++)
        if (d->pdo.rpdo[k].timed_out)
            d->emcy_reg_extra = HX_EMCY_REG_COMMUNICATION;
    const bool comm_cleared = comm_before != 0 && d->emcy_reg_extra == 0;
    update_register(d);
    if (ev & HX_PDO_SLAVE_EV_RPDO_SHORT)
        emcy(d, EMCY_RPDO_SHORT, tx, n);
    if (ev & HX_PDO_SLAVE_EV_RPDO_LONG)
        emcy(d, EMCY_RPDO_LONG, tx, n);
    if (ev & HX_PDO_SLAVE_EV_RPDO_TIMEOUT)
        emcy(d, EMCY_RPDO_TIMEOUT, tx, n);

    hx_402_drive_process(&d->axis, now_ns, &ev);
    if (ev & HX_402_DRIVE_EV_FAULT_RESET)
        d->sim_error = 0;
    update_register(d);
    if (ev & HX_402_DRIVE_EV_FAULT)
        emcy(d, hx_402_drive_error_code(&d->axis), tx, n);
    if (ev & HX_402_DRIVE_EV_FAULT_RESET)
        emcy(d, EMCY_RESET, tx, n);
    else if (comm_cleared && d->error_register == 0)
        emcy(d, EMCY_RESET, tx, n);

    hx_pdo_slave_process_tx(&d->pdo, now_ns, op, &tx[*n], cap - *n, &k);
    *n += k;
    return HX_OK;
}

const hx_od *hx_drive_od(const hx_drive *d)
{
    return d != NULL ? &d->od : NULL;
}

hx_402_drive *hx_drive_axis(hx_drive *d)
{
    return d != NULL ? &d->axis : NULL;
}

hx_nmt_state hx_drive_nmt_state(const hx_drive *d)
{
    return d != NULL ? hx_nmt_slave_state(&d->nmt) : HX_NMT_STATE_UNKNOWN;
}
