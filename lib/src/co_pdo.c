#include "hexavis/co_pdo.h"

#include <string.h>

#include "hexavis/co_common.h"
#include "hexavis/status.h"

static bool entry_bits_ok(uint8_t bits)
{
    return bits == 8u || bits == 16u || bits == 32u;
}

int hx_pdo_map_check(const hx_pdo_map *map)
{
    unsigned total = 0;
    if (map == NULL || map->count > HX_PDO_MAX_ENTRIES)
        return HX_EINVAL;
    for (unsigned i = 0; i < map->count; i++) {
        if (!entry_bits_ok(map->entry[i].bits))
            return HX_EINVAL;
        total += map->entry[i].bits;
    }
    return total <= 64u ? HX_OK : HX_EINVAL;
}

uint8_t hx_pdo_map_bytes(const hx_pdo_map *map)
{
    unsigned total = 0;
    for (unsigned i = 0; i < map->count && i < HX_PDO_MAX_ENTRIES; i++)
        total += map->entry[i].bits;
    return (uint8_t)(total / 8u);
}

uint32_t hx_pdo_entry_word(const hx_pdo_entry *entry)
{
    return (uint32_t)entry->index << 16 | (uint32_t)entry->sub << 8 | entry->bits;
}

static bool value_fits(const hx_pdo_entry *e, int64_t v)
{
    if (e->is_signed) {
        int64_t lim = (int64_t)1 << (e->bits - 1u);
        return v >= -lim && v < lim;
    }
    return v >= 0 && v < ((int64_t)1 << e->bits);
}

int hx_pdo_pack(const hx_pdo_map *map, const int64_t *values, uint8_t data[HX_CAN_MAX_DLC],
                uint8_t *dlc)
{
    unsigned pos = 0;
    if (values == NULL || data == NULL || hx_pdo_map_check(map) != HX_OK)
        return HX_EINVAL;
    for (unsigned i = 0; i < map->count; i++)
        if (!value_fits(&map->entry[i], values[i]))
            return HX_EINVAL;
    for (unsigned i = 0; i < map->count; i++) {
        /* The wire carries the two's complement low bits for both signed and
         * unsigned entries; the range check above makes the cast exact. */
        uint32_t raw = (uint32_t)((uint64_t)values[i] & 0xFFFFFFFFu);
        switch (map->entry[i].bits) {
        case 8: hx_co_put_u8(&data[pos], (uint8_t)raw); break;
        case 16: hx_co_put_u16(&data[pos], (uint16_t)raw); break;
        default: hx_co_put_u32(&data[pos], raw); break;
        }
        pos += map->entry[i].bits / 8u;
    }
    if (dlc != NULL)
        *dlc = (uint8_t)pos;
    return HX_OK;
}

int hx_pdo_unpack(const hx_pdo_map *map, const uint8_t *data, uint8_t dlc, int64_t *values)
{
    unsigned pos = 0;
    if (data == NULL || values == NULL || hx_pdo_map_check(map) != HX_OK)
        return HX_EINVAL;
    if (dlc != hx_pdo_map_bytes(map))
        return HX_EPROTO;
    for (unsigned i = 0; i < map->count; i++) {
        const hx_pdo_entry *e = &map->entry[i];
        const uint8_t *p = &data[pos];
        switch (e->bits) {
        case 8: values[i] = e->is_signed ? hx_co_get_i8(p) : hx_co_get_u8(p); break;
        case 16: values[i] = e->is_signed ? hx_co_get_i16(p) : hx_co_get_u16(p); break;
        default: values[i] = e->is_signed ? hx_co_get_i32(p) : (int64_t)hx_co_get_u32(p); break;
        }
        pos += e->bits / 8u;
    }
    return HX_OK;
}

int hx_pdo_frame_pack(uint32_t cob_id, const hx_pdo_map *map, const int64_t *values,
                      hx_can_frame *frame)
{
    hx_can_frame f;
    int rc;
    if (frame == NULL || cob_id > HX_CAN_SFF_MASK)
        return HX_EINVAL;
    hx_co_frame_init(&f, cob_id, 0);
    rc = hx_pdo_pack(map, values, f.data, &f.dlc);
    if (rc != HX_OK)
        return rc;
    *frame = f;
    return HX_OK;
}

/* ---- receive monitor ---------------------------------------------------- */

hx_pdo_rx_config hx_pdo_rx_default_config(void)
{
    hx_pdo_rx_config c;
    memset(&c, 0, sizeof c);
    c.deadline_us = 1500u;
    return c;
}

int hx_pdo_rx_init(hx_pdo_rx *rx, const hx_pdo_rx_config *cfg)
{
    if (rx == NULL || cfg == NULL || cfg->cob_id > HX_CAN_SFF_MASK ||
        hx_pdo_map_check(&cfg->map) != HX_OK)
        return HX_EINVAL;
    memset(rx, 0, sizeof *rx);
    rx->cfg = *cfg;
    return HX_OK;
}

bool hx_pdo_rx_receive(hx_pdo_rx *rx, const hx_can_frame *frame)
{
    if (rx == NULL || frame == NULL || !hx_co_frame_is_sff_data(frame) ||
        frame->id != rx->cfg.cob_id)
        return false;
    memcpy(rx->frame_data, frame->data, HX_CAN_MAX_DLC);
    rx->frame_dlc = frame->dlc;
    rx->frame_ns = frame->timestamp_ns;
    rx->frame_window = rx->window;
    rx->frame_pending = true;
    return true;
}

void hx_pdo_rx_sync(hx_pdo_rx *rx, uint64_t sync_ns)
{
    if (rx == NULL || rx->cfg.deadline_us == 0)
        return;
    /* A frame stored in the closing window but not yet processed still
     * counts for it: process() will settle it, against that window's
     * deadline. */
    rx->settles_closed = false;
    if (rx->armed && !rx->met && !rx->miss_reported) {
        if (rx->frame_pending && rx->frame_window == rx->window) {
            rx->settles_closed = true;
            rx->closed_due_ns = rx->due_ns;
        } else {
            rx->carry_miss = true;
            rx->carry_late_ns = sync_ns > rx->due_ns ? sync_ns - rx->due_ns : 0;
        }
    }
    rx->window++;
    rx->armed = true;
    rx->met = false;
    rx->miss_reported = false;
    rx->due_ns = sync_ns + (uint64_t)rx->cfg.deadline_us * 1000u;
}

int hx_pdo_rx_process(hx_pdo_rx *rx, uint64_t now_ns, hx_pdo_rx_report *report)
{
    int rc = HX_OK;
    if (rx == NULL || report == NULL)
        return HX_EINVAL;
    memset(report, 0, sizeof *report);
    report->cob_id = rx->cfg.cob_id;

    if (rx->carry_miss) {
        rx->carry_miss = false;
        rx->missed_count++;
        report->events |= HX_PDO_RX_MISSED;
        report->late_ns = rx->carry_late_ns;
        rc = HX_ETIMEOUT;
    }

    if (rx->frame_pending) {
        uint64_t t = rx->frame_ns != 0 ? rx->frame_ns : now_ns;
        rx->frame_pending = false;
        if (hx_pdo_unpack(&rx->cfg.map, rx->frame_data, rx->frame_dlc, rx->values) != HX_OK) {
            rx->bad_length_count++;
            report->events |= HX_PDO_RX_BAD_LENGTH;
            report->dlc = rx->frame_dlc;
            rc = HX_EPROTO;
        } else {
            report->events |= HX_PDO_RX_NEW_DATA;
            uint64_t due_ns = rx->due_ns;
            bool judged = false;
            if (rx->armed && rx->frame_window == rx->window && !rx->met) {
                rx->met = true;
                judged = true;
            } else if (rx->settles_closed && rx->frame_window + 1u == rx->window) {
                due_ns = rx->closed_due_ns;
                judged = true;
            }
            if (judged && t > due_ns) {
                report->events |= HX_PDO_RX_LATE;
                report->late_ns = t - due_ns;
            }
        }
    }

    if (rx->armed && !rx->met && !rx->miss_reported && now_ns > rx->due_ns) {
        rx->miss_reported = true;
        rx->missed_count++;
        report->events |= HX_PDO_RX_MISSED;
        report->late_ns = now_ns - rx->due_ns;
        if (rc == HX_OK)
            rc = HX_ETIMEOUT;
    }
    return rc;
}

/* ---- configuration steps -------------------------------------------------- */

int hx_pdo_config_steps(const hx_pdo_param *pdo, hx_pdo_step *steps, size_t cap, size_t *n)
{
    hx_pdo_step list[HX_PDO_MAX_STEPS];
    size_t k = 0;
    uint16_t comm, map;
    uint32_t cob;
    if (pdo == NULL || steps == NULL || n == NULL || pdo->num < 1u || pdo->num > 512u ||
        (pdo->cob_id & 0x1FFFF800u) != 0 || /* 11-bit ids only */
        hx_pdo_map_check(&pdo->map) != HX_OK || (pdo->enabled && pdo->map.count == 0))
        return HX_EINVAL;
    comm = (uint16_t)((pdo->dir == HX_PDO_RPDO ? 0x1400u : 0x1800u) + pdo->num - 1u);
    map = (uint16_t)(comm + 0x200u);
    cob = pdo->cob_id & (uint32_t)~HX_CO_COBID_INVALID;

    list[k++] = (hx_pdo_step){HX_PDO_STEP_DISABLE, comm, 1, 4, cob | (uint32_t)HX_CO_COBID_INVALID};
    if (pdo->enabled) {
        list[k++] = (hx_pdo_step){HX_PDO_STEP_TRANS_TYPE, comm, 2, 1, pdo->transmission_type};
        list[k++] = (hx_pdo_step){HX_PDO_STEP_MAP_CLEAR, map, 0, 1, 0};
        for (unsigned i = 0; i < pdo->map.count; i++)
            list[k++] = (hx_pdo_step){HX_PDO_STEP_MAP_ENTRY, map, (uint8_t)(i + 1u), 4,
                                      hx_pdo_entry_word(&pdo->map.entry[i])};
        list[k++] = (hx_pdo_step){HX_PDO_STEP_MAP_COUNT, map, 0, 1, pdo->map.count};
        list[k++] = (hx_pdo_step){HX_PDO_STEP_ENABLE, comm, 1, 4, cob};
    }
    if (cap < k)
        return HX_ENOSPC;
    memcpy(steps, list, k * sizeof list[0]);
    *n = k;
    return HX_OK;
}

const char *hx_pdo_step_kind_str(hx_pdo_step_kind kind)
{
    switch (kind) {
    case HX_PDO_STEP_DISABLE: return "disable (COB-ID bit 31 set)";
    case HX_PDO_STEP_TRANS_TYPE: return "transmission type";
    case HX_PDO_STEP_MAP_CLEAR: return "mapping count = 0";
    case HX_PDO_STEP_MAP_ENTRY: return "mapping entry";
    case HX_PDO_STEP_MAP_COUNT: return "mapping count";
    case HX_PDO_STEP_ENABLE: return "enable (COB-ID bit 31 clear)";
    }
    return "unknown step";
}

/* ---- configurator ---------------------------------------------------------- */

int hx_pdo_configurator_start(hx_pdo_configurator *pc, hx_sdo_client *sdo,
                              const hx_pdo_param *pdo)
{
    hx_pdo_configurator fresh;
    int rc;
    if (pc == NULL || sdo == NULL || pdo == NULL)
        return HX_EINVAL;
    if (hx_sdo_client_busy(sdo))
        return HX_EBUSY;
    memset(&fresh, 0, sizeof fresh);
    rc = hx_pdo_config_steps(pdo, fresh.steps, HX_PDO_MAX_STEPS, &fresh.n);
    if (rc != HX_OK)
        return rc;
    fresh.sdo = sdo;
    fresh.res.status = HX_EBUSY;
    *pc = fresh;
    return HX_OK;
}

static int start_download(hx_pdo_configurator *pc)
{
    const hx_pdo_step *st = &pc->steps[pc->next];
    pc->running = true;
    if (st->size == 1)
        return hx_sdo_client_download_u8(pc->sdo, st->index, st->sub, (uint8_t)st->value);
    return hx_sdo_client_download_u32(pc->sdo, st->index, st->sub, st->value);
}

int hx_pdo_configurator_process(hx_pdo_configurator *pc, uint64_t now_ns, hx_can_frame *tx,
                                bool *tx_ready)
{
    int rc;
    if (pc == NULL || tx == NULL || tx_ready == NULL || pc->sdo == NULL)
        return HX_EINVAL;
    *tx_ready = false;
    if (pc->res.status != HX_EBUSY)
        return pc->res.status;
    for (;;) {
        if (!pc->running) {
            if (pc->next == pc->n) {
                pc->res.status = HX_OK;
                pc->res.step = pc->n;
                return HX_OK;
            }
            rc = start_download(pc);
            if (rc != HX_OK) {
                /* Only a client the caller started a transfer on gets here. */
                pc->res.status = rc;
                pc->res.step = pc->next;
                pc->res.what = pc->steps[pc->next];
                return rc;
            }
        }
        rc = hx_sdo_client_process(pc->sdo, now_ns, tx, tx_ready);
        if (rc == HX_EBUSY)
            return HX_EBUSY;
        pc->running = false;
        if (rc != HX_OK) {
            hx_sdo_client_result r;
            hx_sdo_client_result_get(pc->sdo, &r);
            pc->res.status = rc;
            pc->res.step = pc->next;
            pc->res.what = pc->steps[pc->next];
            pc->res.abort_code = r.abort_code;
            pc->res.origin = r.origin;
            return rc;
        }
        /* Confirmed: the next request can go out in this same call, since
         * a confirmation hands out no frame. */
        pc->next++;
        if (*tx_ready)
            return HX_EBUSY;
    }
}

hx_pdo_config_result hx_pdo_configurator_result(const hx_pdo_configurator *pc)
{
    hx_pdo_config_result r;
    if (pc == NULL) {
        memset(&r, 0, sizeof r);
        r.status = HX_EINVAL;
        return r;
    }
    return pc->res;
}
