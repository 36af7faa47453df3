#include "hexavis/co_pdo_slave.h"

#include <string.h>

#include "hexavis/co_common.h"
#include "hexavis/co_sdo.h"
#include "hexavis/status.h"

#define RPDO_COMM 0x1400u
#define RPDO_MAP 0x1600u
#define TPDO_COMM 0x1800u
#define TPDO_MAP 0x1A00u
#define TYPE_SYNC_MAX 240u
#define TYPE_EVENT_MFR 254u
#define TYPE_EVENT_PROFILE 255u
#define COBID_RESERVED_BITS 0x3FFFF800ul /* bits 11..29: 29-bit ids are not supported */
#define MS_NS UINT64_C(1000000)

static hx_pdo_param param(hx_pdo_dir dir, uint16_t num, uint32_t cob_id, bool enabled)
{
    hx_pdo_param p;
    memset(&p, 0, sizeof p);
    p.dir = dir;
    p.num = num;
    p.cob_id = cob_id;
    p.transmission_type = enabled ? HX_PDO_TRANS_SYNC_EVERY : TYPE_EVENT_PROFILE;
    p.enabled = enabled;
    return p;
}

static void add(hx_pdo_param *p, uint16_t index, uint8_t bits, bool is_signed)
{
    p->map.entry[p->map.count++] = (hx_pdo_entry){index, 0, bits, is_signed};
}

hx_pdo_slave_config hx_pdo_slave_default_config(uint8_t node_id)
{
    static const uint16_t rpdo_fc[HX_PDO_SLAVE_N] = {HX_CO_FC_RPDO1, HX_CO_FC_RPDO2,
                                                     HX_CO_FC_RPDO3, HX_CO_FC_RPDO4};
    static const uint16_t tpdo_fc[HX_PDO_SLAVE_N] = {HX_CO_FC_TPDO1, HX_CO_FC_TPDO2,
                                                     HX_CO_FC_TPDO3, HX_CO_FC_TPDO4};
    hx_pdo_slave_config c;
    memset(&c, 0, sizeof c);
    c.node_id = node_id;
    for (unsigned i = 0; i < HX_PDO_SLAVE_N; i++) {
        bool r_on = i < 2u, t_on = i == 0u;
        c.rpdo[i] = param(HX_PDO_RPDO, (uint16_t)(i + 1u), rpdo_fc[i] + node_id, r_on);
        c.tpdo[i] = param(HX_PDO_TPDO, (uint16_t)(i + 1u), tpdo_fc[i] + node_id, t_on);
    }
    add(&c.rpdo[0], 0x6040, 16, false);
    add(&c.rpdo[0], 0x6071, 16, true);
    add(&c.rpdo[1], 0x607A, 32, true);
    add(&c.tpdo[0], 0x6041, 16, false);
    add(&c.tpdo[0], 0x6064, 32, true);
    add(&c.tpdo[0], 0x6077, 16, true);
    return c;
}

static bool param_ok(const hx_pdo_param *pp, hx_pdo_dir dir, unsigned num)
{
    return pp->dir == dir && pp->num == num && hx_pdo_map_check(&pp->map) == HX_OK &&
           !(pp->enabled && pp->map.count == 0) && (pp->cob_id & COBID_RESERVED_BITS) == 0;
}

static void load(hx_pdo_slave_pdo *d, const hx_pdo_param *pp, bool tpdo)
{
    memset(d, 0, sizeof *d);
    d->comm_sub0 = tpdo ? 6u : 5u;
    d->cob_id = (pp->cob_id & ~HX_CO_COBID_INVALID) | (pp->enabled ? 0u : HX_CO_COBID_INVALID);
    d->trans_type = pp->transmission_type;
    d->map_count = pp->map.count;
    for (unsigned i = 0; i < pp->map.count; i++)
        d->map[i] = hx_pdo_entry_word(&pp->map.entry[i]);
}

int hx_pdo_slave_init(hx_pdo_slave *p, const hx_pdo_slave_config *cfg)
{
    if (p == NULL || cfg == NULL || !hx_co_node_id_valid(cfg->node_id))
        return HX_EINVAL;
    for (unsigned i = 0; i < HX_PDO_SLAVE_N; i++)
        if (!param_ok(&cfg->rpdo[i], HX_PDO_RPDO, i + 1u) ||
            !param_ok(&cfg->tpdo[i], HX_PDO_TPDO, i + 1u))
            return HX_EINVAL;
    memset(p, 0, sizeof *p);
    p->cfg = *cfg;
    for (unsigned i = 0; i < HX_PDO_SLAVE_N; i++) {
        load(&p->rpdo[i], &cfg->rpdo[i], false);
        load(&p->tpdo[i], &cfg->tpdo[i], true);
    }
    return HX_OK;
}

static bool is_valid(const hx_pdo_slave_pdo *d)
{
    return (d->cob_id & HX_CO_COBID_INVALID) == 0;
}

/* Check one mapping word against the dictionary. */
static uint32_t resolve(const hx_od *od, uint32_t word, bool tpdo, const hx_od_entry **out)
{
    uint32_t code;
    uint16_t index = (uint16_t)(word >> 16);
    uint8_t sub = (uint8_t)(word >> 8), bits = (uint8_t)word;
    const hx_od_entry *e;
    size_t ts;
    bool readable, writable;
    if (word == 0)
        return HX_SDO_ABORT_NO_MAP;
    e = hx_od_find(od, index, sub, &code);
    if (e == NULL)
        return code;
    ts = hx_od_type_size((hx_od_type)e->type);
    readable = e->access != HX_OD_WO;
    writable = e->access == HX_OD_RW || e->access == HX_OD_WO;
    if (!(e->flags & HX_OD_FLAG_PDO) || ts == 0 || e->type == HX_OD_BOOLEAN ||
        bits != ts * 8u || (tpdo ? !readable : !writable))
        return HX_SDO_ABORT_NO_MAP;
    *out = e;
    return 0;
}

/* Resolve entries 1..count into the active mapping, or refuse. */
static uint32_t activate(const hx_od *od, hx_pdo_slave_pdo *d, uint8_t count, bool tpdo)
{
    hx_pdo_map m;
    const hx_od_entry *ent[HX_PDO_MAX_ENTRIES];
    unsigned bits = 0;
    if (count > HX_PDO_MAX_ENTRIES)
        return HX_SDO_ABORT_MAP_LEN;
    memset(&m, 0, sizeof m);
    for (unsigned i = 0; i < count; i++) {
        if (resolve(od, d->map[i], tpdo, &ent[i]) != 0)
            return HX_SDO_ABORT_NO_MAP;
        m.entry[i].index = (uint16_t)(d->map[i] >> 16);
        m.entry[i].sub = (uint8_t)(d->map[i] >> 8);
        m.entry[i].bits = (uint8_t)d->map[i];
        m.entry[i].is_signed = hx_od_type_signed((hx_od_type)ent[i]->type);
        bits += m.entry[i].bits;
    }
    if (bits > 64u)
        return HX_SDO_ABORT_MAP_LEN;
    m.count = count;
    d->desc = m;
    memcpy(d->ent, ent, count * sizeof ent[0]);
    return 0;
}

/* A PDO (re)becomes valid or invalid: forget what ran before. */
static void restart(hx_pdo_slave_pdo *d)
{
    d->sync_count = 0;
    d->started = false;
    d->sent_once = false;
    d->rx_new = false;
    d->due = false;
    d->rx_seen = false;
    d->monitoring = false;
    d->timed_out = false;
}

static uint32_t write_comm(hx_pdo_slave_pdo *d, uint8_t sub, const uint8_t *data, bool tpdo)
{
    switch (sub) {
    case 1: {
        uint32_t v = hx_co_get_u32(data);
        bool valid = (v & HX_CO_COBID_INVALID) == 0;
        if ((v & COBID_RESERVED_BITS) != 0 || !hx_co_cob_id_change_ok(d->cob_id, v) ||
            (valid && d->map_count == 0))
            return HX_SDO_ABORT_INVALID_VALUE;
        if (valid != is_valid(d))
            restart(d);
        return 0;
    }
    case 2: {
        uint8_t t = data[0];
        if (t > TYPE_SYNC_MAX && t != TYPE_EVENT_MFR && t != TYPE_EVENT_PROFILE)
            return HX_SDO_ABORT_INVALID_VALUE;
        d->sync_count = 0;
        return 0;
    }
    case 3:
    case 6:
        return (tpdo && is_valid(d)) ? HX_SDO_ABORT_INVALID_VALUE : 0;
    default: /* 5: event timer, any time */
        d->monitoring = false;
        d->timed_out = false;
        return 0;
    }
}

static uint32_t write_map(const hx_od *od, hx_pdo_slave_pdo *d, uint8_t sub, const uint8_t *data,
                          bool tpdo)
{
    const hx_od_entry *e;
    if (is_valid(d))
        return HX_SDO_ABORT_UNSUPPORTED_ACCESS;
    if (sub == 0)
        return activate(od, d, data[0], tpdo);
    if (d->map_count != 0)
        return HX_SDO_ABORT_UNSUPPORTED_ACCESS;
    if (hx_co_get_u32(data) == 0)
        return 0;
    return resolve(od, hx_co_get_u32(data), tpdo, &e);
}

static uint32_t hook(void *ctx, const hx_od_entry *e, const uint8_t *data, size_t size)
{
    hx_pdo_slave *p = ctx;
    unsigned k = e->index & 0x1FFu;
    uint16_t base = (uint16_t)(e->index & ~0x1FFu);
    (void)size; /* the dictionary checked it against the entry's type */
    if (k >= HX_PDO_SLAVE_N || p->od == NULL)
        return HX_SDO_ABORT_DEVICE_INCOMPAT;
    switch (base) {
    case RPDO_COMM: return write_comm(&p->rpdo[k], e->sub, data, false);
    case RPDO_MAP: return write_map(p->od, &p->rpdo[k], e->sub, data, false);
    case TPDO_COMM: return write_comm(&p->tpdo[k], e->sub, data, true);
    default: return write_map(p->od, &p->tpdo[k], e->sub, data, true);
    }
}

static hx_od_entry var(uint16_t index, uint8_t sub, hx_od_type type, hx_od_access access,
                       void *data, hx_pdo_slave *p)
{
    hx_od_entry e = hx_od_var(index, sub, type, access, data, 0);
    if (access == HX_OD_RW) {
        e.hook = hook;
        e.hook_ctx = p;
    }
    return e;
}

size_t hx_pdo_slave_od_entries(hx_pdo_slave *p, hx_od_entry *out, size_t cap)
{
    size_t n = 0;
    if (p == NULL || out == NULL || cap < HX_PDO_SLAVE_OD_ENTRIES)
        return 0;
    for (unsigned k = 0; k < HX_PDO_SLAVE_N; k++) {
        hx_pdo_slave_pdo *d = &p->rpdo[k];
        uint16_t i = (uint16_t)(RPDO_COMM + k);
        out[n++] = var(i, 0, HX_OD_UNSIGNED8, HX_OD_CONST, &d->comm_sub0, p);
        out[n++] = var(i, 1, HX_OD_UNSIGNED32, HX_OD_RW, &d->cob_id, p);
        out[n++] = var(i, 2, HX_OD_UNSIGNED8, HX_OD_RW, &d->trans_type, p);
        out[n++] = var(i, 5, HX_OD_UNSIGNED16, HX_OD_RW, &d->event_ms, p);
    }
    for (unsigned k = 0; k < HX_PDO_SLAVE_N; k++) {
        hx_pdo_slave_pdo *d = &p->rpdo[k];
        uint16_t i = (uint16_t)(RPDO_MAP + k);
        out[n++] = var(i, 0, HX_OD_UNSIGNED8, HX_OD_RW, &d->map_count, p);
        for (unsigned s = 0; s < HX_PDO_MAX_ENTRIES; s++)
            out[n++] = var(i, (uint8_t)(s + 1u), HX_OD_UNSIGNED32, HX_OD_RW, &d->map[s], p);
    }
    for (unsigned k = 0; k < HX_PDO_SLAVE_N; k++) {
        hx_pdo_slave_pdo *d = &p->tpdo[k];
        uint16_t i = (uint16_t)(TPDO_COMM + k);
        out[n++] = var(i, 0, HX_OD_UNSIGNED8, HX_OD_CONST, &d->comm_sub0, p);
        out[n++] = var(i, 1, HX_OD_UNSIGNED32, HX_OD_RW, &d->cob_id, p);
        out[n++] = var(i, 2, HX_OD_UNSIGNED8, HX_OD_RW, &d->trans_type, p);
        out[n++] = var(i, 3, HX_OD_UNSIGNED16, HX_OD_RW, &d->inhibit_100us, p);
        out[n++] = var(i, 5, HX_OD_UNSIGNED16, HX_OD_RW, &d->event_ms, p);
        out[n++] = var(i, 6, HX_OD_UNSIGNED8, HX_OD_RW, &d->sync_start, p);
    }
    for (unsigned k = 0; k < HX_PDO_SLAVE_N; k++) {
        hx_pdo_slave_pdo *d = &p->tpdo[k];
        uint16_t i = (uint16_t)(TPDO_MAP + k);
        out[n++] = var(i, 0, HX_OD_UNSIGNED8, HX_OD_RW, &d->map_count, p);
        for (unsigned s = 0; s < HX_PDO_MAX_ENTRIES; s++)
            out[n++] = var(i, (uint8_t)(s + 1u), HX_OD_UNSIGNED32, HX_OD_RW, &d->map[s], p);
    }
    return n;
}

int hx_pdo_slave_reset(hx_pdo_slave *p, const hx_od *od)
{
    int rc = HX_OK;
    if (p == NULL || od == NULL)
        return HX_EINVAL;
    p->od = od;
    p->sync_pending = false;
    p->pending_events = 0;
    for (unsigned i = 0; i < 2u * HX_PDO_SLAVE_N; i++) {
        bool tpdo = i >= HX_PDO_SLAVE_N;
        unsigned k = i % HX_PDO_SLAVE_N;
        hx_pdo_slave_pdo *d = tpdo ? &p->tpdo[k] : &p->rpdo[k];
        load(d, tpdo ? &p->cfg.tpdo[k] : &p->cfg.rpdo[k], tpdo);
        if (activate(od, d, d->map_count, tpdo) != 0) {
            d->map_count = 0;
            d->cob_id |= HX_CO_COBID_INVALID;
            rc = HX_EINVAL;
        }
    }
    return rc;
}

bool hx_pdo_slave_rx(hx_pdo_slave *p, const hx_can_frame *f)
{
    if (p == NULL || f == NULL || !hx_co_frame_is_sff_data(f))
        return false;
    for (unsigned k = 0; k < HX_PDO_SLAVE_N; k++) {
        hx_pdo_slave_pdo *d = &p->rpdo[k];
        uint8_t len;
        if (!is_valid(d) || (d->cob_id & HX_CAN_SFF_MASK) != f->id)
            continue;
        len = hx_pdo_map_bytes(&d->desc);
        if (f->dlc < len) {
            p->rx_short++;
            p->pending_events |= HX_PDO_SLAVE_EV_RPDO_SHORT;
            return true;
        }
        if (f->dlc > len) {
            p->rx_long++;
            p->pending_events |= HX_PDO_SLAVE_EV_RPDO_LONG;
        } else {
            p->pending_events |= HX_PDO_SLAVE_EV_RPDO_OK;
        }
        memcpy(d->rx_data, f->data, HX_CAN_MAX_DLC);
        d->rx_dlc = len;
        d->rx_seen = true;
        d->rx_new = true;
        return true;
    }
    return false;
}

void hx_pdo_slave_sync(hx_pdo_slave *p, bool has_counter, uint8_t counter)
{
    if (p == NULL)
        return;
    p->sync_pending = true;
    p->sync_has_counter = has_counter;
    p->sync_counter = counter;
    /* Frames received before this SYNC are the ones it applies. */
    for (unsigned k = 0; k < HX_PDO_SLAVE_N; k++) {
        hx_pdo_slave_pdo *d = &p->rpdo[k];
        if (d->rx_new && d->trans_type <= TYPE_SYNC_MAX) {
            memcpy(d->due_data, d->rx_data, HX_CAN_MAX_DLC);
            d->due_dlc = d->rx_dlc;
            d->due = true;
            d->rx_new = false;
        }
    }
}

static void apply(hx_pdo_slave_pdo *d, const uint8_t *data, uint8_t dlc)
{
    int64_t v[HX_PDO_MAX_ENTRIES];
    if (hx_pdo_unpack(&d->desc, data, dlc, v) != HX_OK)
        return;
    for (unsigned i = 0; i < d->desc.count; i++)
        hx_od_entry_set_int(d->ent[i], v[i]);
}

int hx_pdo_slave_process_rx(hx_pdo_slave *p, uint64_t now_ns, bool operational,
                            uint32_t *events)
{
    if (p == NULL || events == NULL || p->od == NULL)
        return HX_EINVAL;
    *events = operational ? p->pending_events : 0u;
    p->pending_events = 0;
    for (unsigned k = 0; k < HX_PDO_SLAVE_N; k++) {
        hx_pdo_slave_pdo *d = &p->rpdo[k];
        bool got = d->rx_seen;
        d->rx_seen = false;
        if (!operational || !is_valid(d)) {
            restart(d);
            continue;
        }
        if (d->due) {
            apply(d, d->due_data, d->due_dlc);
            d->due = false;
        }
        if (d->rx_new && d->trans_type > TYPE_SYNC_MAX) {
            apply(d, d->rx_data, d->rx_dlc);
            d->rx_new = false;
        }
        if (got) {
            d->last_ns = now_ns;
            d->monitoring = true;
            d->timed_out = false;
        } else if (d->event_ms != 0 && d->monitoring && !d->timed_out &&
                   now_ns - d->last_ns > (uint64_t)d->event_ms * MS_NS) {
            d->timed_out = true;
            p->rx_timeouts++;
            *events |= HX_PDO_SLAVE_EV_RPDO_TIMEOUT;
        }
    }
    return HX_OK;
}

/* Pack a TPDO's current values; false if a value does not fit its entry. */
static bool pack(const hx_pdo_slave_pdo *d, hx_can_frame *f)
{
    int64_t v[HX_PDO_MAX_ENTRIES];
    for (unsigned i = 0; i < d->desc.count; i++)
        if (!hx_od_entry_get_int(d->ent[i], &v[i]))
            return false;
    return hx_pdo_frame_pack(d->cob_id & HX_CAN_SFF_MASK, &d->desc, v, f) == HX_OK;
}

static bool tpdo_due(hx_pdo_slave *p, hx_pdo_slave_pdo *d, const hx_can_frame *f,
                     uint64_t now_ns)
{
    bool changed = !d->sent_once || memcmp(d->last_data, f->data, f->dlc) != 0;
    if (d->trans_type <= TYPE_SYNC_MAX) {
        if (!p->sync_pending)
            return false;
        if (!d->started) {
            if (d->sync_start != 0 && p->sync_has_counter && p->sync_counter != d->sync_start)
                return false;
            d->started = true;
            d->sync_count = 0;
        }
        if (d->trans_type == 0)
            return changed;
        if (++d->sync_count < d->trans_type)
            return false;
        d->sync_count = 0;
        return true;
    }
    if (d->sent_once && d->inhibit_100us != 0 &&
        now_ns - d->last_ns < (uint64_t)d->inhibit_100us * UINT64_C(100000))
        return false;
    if (changed)
        return true;
    return d->event_ms != 0 && now_ns - d->last_ns >= (uint64_t)d->event_ms * MS_NS;
}

int hx_pdo_slave_process_tx(hx_pdo_slave *p, uint64_t now_ns, bool operational,
                            hx_can_frame *tx, size_t cap, size_t *n)
{
    if (p == NULL || tx == NULL || n == NULL || p->od == NULL)
        return HX_EINVAL;
    *n = 0;
    if (cap < HX_PDO_SLAVE_N)
        return HX_ENOSPC;
    for (unsigned k = 0; k < HX_PDO_SLAVE_N; k++) {
        hx_pdo_slave_pdo *d = &p->tpdo[k];
        hx_can_frame f;
        if (!operational || !is_valid(d)) {
            restart(d);
            continue;
        }
        if (!pack(d, &f) || !tpdo_due(p, d, &f, now_ns))
            continue;
        memcpy(d->last_data, f.data, HX_CAN_MAX_DLC);
        d->sent_once = true;
        d->last_ns = now_ns;
        tx[(*n)++] = f;
    }
    p->sync_pending = false;
    return HX_OK;
}

int hx_pdo_slave_map(const hx_pdo_slave *p, hx_pdo_dir dir, unsigned num, hx_pdo_map *map)
{
    if (p == NULL || map == NULL || num < 1u || num > HX_PDO_SLAVE_N)
        return HX_EINVAL;
    *map = (dir == HX_PDO_TPDO ? p->tpdo : p->rpdo)[num - 1u].desc;
    return HX_OK;
}

bool hx_pdo_slave_valid(const hx_pdo_slave *p, hx_pdo_dir dir, unsigned num)
{
    if (p == NULL || num < 1u || num > HX_PDO_SLAVE_N)
        return false;
    return is_valid(&(dir == HX_PDO_TPDO ? p->tpdo : p->rpdo)[num - 1u]);
}
