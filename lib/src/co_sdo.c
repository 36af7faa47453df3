#include "hexavis/co_sdo.h"

#include "hexavis/status.h"

#include <stddef.h>

#include "co_sdo_proto.h"

enum phase { PH_IDLE = 0, PH_DL_INIT, PH_DL_SEG, PH_UL_INIT, PH_UL_SEG, PH_ABORT };

typedef struct abort_name {
    uint32_t code;
    const char *text;
} abort_name;

static const abort_name abort_names[] = {
    {HX_SDO_ABORT_TOGGLE, "toggle bit not alternated"},
    {HX_SDO_ABORT_TIMEOUT, "SDO protocol timed out"},
    {HX_SDO_ABORT_CMD, "client/server command specifier not valid or unknown"},
    {HX_SDO_ABORT_BLOCK_SIZE, "invalid block size (block mode only)"},
    {HX_SDO_ABORT_SEQ_NUM, "invalid sequence number (block mode only)"},
    {HX_SDO_ABORT_CRC, "CRC error (block mode only)"},
    {HX_SDO_ABORT_OUT_OF_MEMORY, "out of memory"},
    {HX_SDO_ABORT_UNSUPPORTED_ACCESS, "unsupported access to an object"},
    {HX_SDO_ABORT_WRITE_ONLY, "attempt to read a write only object"},
    {HX_SDO_ABORT_READ_ONLY, "attempt to write a read only object"},
    {HX_SDO_ABORT_NO_OBJECT, "object does not exist in the object dictionary"},
    {HX_SDO_ABORT_NO_MAP, "object cannot be mapped to the PDO"},
    {HX_SDO_ABORT_MAP_LEN,
     "the number and length of the objects to be mapped would exceed PDO length"},
    {HX_SDO_ABORT_PARAM_INCOMPAT, "general parameter incompatibility reason"},
    {HX_SDO_ABORT_DEVICE_INCOMPAT, "general internal incompatibility in the device"},
    {HX_SDO_ABORT_HARDWARE, "access failed due to a hardware error"},
    {HX_SDO_ABORT_TYPE_MISMATCH,
     "data type does not match, length of service parameter does not match"},
    {HX_SDO_ABORT_DATA_LONG,
     "data type does not match, length of service parameter too high"},
    {HX_SDO_ABORT_DATA_SHORT,
     "data type does not match, length of service parameter too low"},
    {HX_SDO_ABORT_NO_SUBINDEX, "sub-index does not exist"},
    {HX_SDO_ABORT_INVALID_VALUE, "invalid value for parameter (download only)"},
    {HX_SDO_ABORT_VALUE_HIGH, "value of parameter written too high (download only)"},
    {HX_SDO_ABORT_VALUE_LOW, "value of parameter written too low (download only)"},
    {HX_SDO_ABORT_MAX_LESS_MIN, "maximum value is less than minimum value"},
    {HX_SDO_ABORT_NO_RESOURCE, "resource not available: SDO connection"},
    {HX_SDO_ABORT_GENERAL, "general error"},
    {HX_SDO_ABORT_DATA_TRANSFER, "data cannot be transferred or stored to the application"},
    {HX_SDO_ABORT_DATA_LOCAL_CTRL,
     "data cannot be transferred or stored to the application because of local control"},
    {HX_SDO_ABORT_DATA_DEVICE_STATE,
     "data cannot be transferred or stored to the application because of the present "
     "device state"},
    {HX_SDO_ABORT_DATA_OD,
     "object dictionary dynamic generation fails or no object dictionary is present"},
    {HX_SDO_ABORT_NO_DATA, "no data available"},
};

const char *hx_sdo_abort_str(uint32_t abort_code)
{
    for (size_t i = 0; i < sizeof abort_names / sizeof abort_names[0]; i++)
        if (abort_names[i].code == abort_code)
            return abort_names[i].text;
    return "unknown abort code";
}

hx_sdo_client_config hx_sdo_client_default_config(uint8_t node_id)
{
    hx_sdo_client_config cfg;
    cfg.node_id = node_id;
    cfg.cob_id_c2s = hx_co_cob_id(HX_CO_FC_SDO_C2S, node_id);
    cfg.cob_id_s2c = hx_co_cob_id(HX_CO_FC_SDO_S2C, node_id);
    cfg.timeout_ms = 500u;
    return cfg;
}

static void result_clear(hx_sdo_client_result *r, int status, uint16_t index, uint8_t subindex)
{
    memset(r, 0, sizeof *r);
    r->status = status;
    r->index = index;
    r->subindex = subindex;
}

int hx_sdo_client_init(hx_sdo_client *c, const hx_sdo_client_config *cfg)
{
    if (c == NULL || cfg == NULL || !hx_co_node_id_valid(cfg->node_id) ||
        cfg->cob_id_c2s > HX_CAN_SFF_MASK || cfg->cob_id_s2c > HX_CAN_SFF_MASK ||
        cfg->timeout_ms == 0)
        return HX_EINVAL;
    memset(c, 0, sizeof *c);
    c->cfg = *cfg;
    c->phase = PH_IDLE;
    result_clear(&c->res, HX_OK, 0, 0);
    return HX_OK;
}

static void start(hx_sdo_client *c, int phase, uint16_t index, uint8_t subindex)
{
    c->phase = phase;
    c->send = true;
    c->toggle = 0;
    c->offset = 0;
    c->seg_len = 0;
    c->rx_pending = false;
    result_clear(&c->res, HX_EBUSY, index, subindex);
}

int hx_sdo_client_download(hx_sdo_client *c, uint16_t index, uint8_t subindex,
                           const void *data, size_t size)
{
    /* The round trip rejects sizes the 32-bit size field cannot carry. */
    if (c == NULL || data == NULL || size == 0 || (size_t)(uint32_t)size != size)
        return HX_EINVAL;
    if (c->phase != PH_IDLE)
        return HX_EBUSY;
    if (size <= EXP_DATA) {
        memcpy(c->value, data, size);
        c->dl_data = c->value;
    } else {
        c->dl_data = data;
    }
    c->upload = false;
    c->ul_buf = NULL;
    c->len = size;
    start(c, PH_DL_INIT, index, subindex);
    return HX_OK;
}

int hx_sdo_client_upload(hx_sdo_client *c, uint16_t index, uint8_t subindex,
                         void *buf, size_t buf_size)
{
    if (c == NULL || (buf == NULL && buf_size > 0))
        return HX_EINVAL;
    if (c->phase != PH_IDLE)
        return HX_EBUSY;
    c->upload = true;
    c->dl_data = NULL;
    c->ul_buf = buf;
    c->len = buf_size;
    start(c, PH_UL_INIT, index, subindex);
    return HX_OK;
}

bool hx_sdo_client_rx(hx_sdo_client *c, const hx_can_frame *f)
{
    if (c == NULL || f == NULL || !hx_co_frame_is_sff_data(f) || f->id != c->cfg.cob_id_s2c)
        return false;
    if (c->phase == PH_IDLE)
        return true; /* late or unsolicited: nothing waits for it */
    if (c->rx_pending) {
        if (c->rx_dropped < UINT32_MAX)
            c->rx_dropped++;
        return true;
    }
    c->rx = *f;
    c->rx_pending = true;
    return true;
}

static void put_mux(hx_can_frame *f, uint8_t cmd, uint16_t index, uint8_t subindex)
{
    f->data[0] = cmd;
    hx_co_put_u16(&f->data[1], index);
    f->data[3] = subindex;
}

/* End the transfer; with send_abort, hand the abort to the server. */
static int finish(hx_sdo_client *c, int status, uint32_t abort_code, hx_sdo_abort_origin origin,
                  bool send_abort, hx_can_frame *tx, bool *tx_ready)
{
    c->phase = PH_IDLE;
    c->send = false;
    c->rx_pending = false;
    c->res.status = status;
    c->res.abort_code = abort_code;
    c->res.origin = origin;
    if (send_abort) {
        hx_co_frame_init(tx, c->cfg.cob_id_c2s, 8);
        put_mux(tx, CS_ABORT, c->res.index, c->res.subindex);
        hx_co_put_u32(&tx->data[4], abort_code);
        *tx_ready = true;
    }
    return status;
}

static int client_abort(hx_sdo_client *c, int status, uint32_t code, hx_can_frame *tx,
                        bool *tx_ready)
{
    return finish(c, status, code, HX_SDO_ORIGIN_CLIENT, true, tx, tx_ready);
}

static int success(hx_sdo_client *c)
{
    c->phase = PH_IDLE;
    c->res.status = HX_OK;
    return HX_OK;
}

static bool mux_matches(const hx_sdo_client *c, const hx_can_frame *f)
{
    return hx_co_get_u16(&f->data[1]) == c->res.index && f->data[3] == c->res.subindex;
}

static int on_upload_init(hx_sdo_client *c, const hx_can_frame *f, hx_can_frame *tx,
                          bool *tx_ready)
{
    uint8_t b0 = f->data[0];
    hx_sdo_client_result *r = &c->res;
    r->size_indicated = (b0 & FLAG_S) != 0;
    if (b0 & FLAG_E) {
        size_t size = r->size_indicated ? EXP_DATA - ((b0 >> 2) & 3u) : EXP_DATA;
        if (r->size_indicated)
            r->indicated_size = (uint32_t)size;
        if (size > c->len) /* the server is done already: nothing to abort */
            return finish(c, HX_ENOSPC, HX_SDO_ABORT_OUT_OF_MEMORY, HX_SDO_ORIGIN_NONE,
                          false, tx, tx_ready);
        memcpy(c->ul_buf, &f->data[4], size);
        r->size = size;
        return success(c);
    }
    if (r->size_indicated) {
        r->indicated_size = hx_co_get_u32(&f->data[4]);
        if ((uint64_t)r->indicated_size > (uint64_t)c->len)
            return client_abort(c, HX_ENOSPC, HX_SDO_ABORT_OUT_OF_MEMORY, tx, tx_ready);
    }
    c->phase = PH_UL_SEG;
    c->send = true;
    return HX_EBUSY;
}

static int on_upload_seg(hx_sdo_client *c, const hx_can_frame *f, hx_can_frame *tx,
                         bool *tx_ready)
{
    uint8_t b0 = f->data[0];
    hx_sdo_client_result *r = &c->res;
    size_t count = SEG_DATA - ((b0 >> 1) & 7u);
    if (r->size_indicated && (uint64_t)(c->offset + count) > r->indicated_size)
        return client_abort(c, HX_EPROTO, HX_SDO_ABORT_DATA_LONG, tx, tx_ready);
    if (c->offset + count > c->len)
        return client_abort(c, HX_ENOSPC, HX_SDO_ABORT_OUT_OF_MEMORY, tx, tx_ready);
    /* A size query of an empty value ends on an empty segment with no
     * buffer at all: memcpy must not see the NULL even for 0 bytes. */
    if (count > 0)
        memcpy(c->ul_buf + c->offset, &f->data[1], count);
    c->offset += count;
    r->size = c->offset;
    c->toggle ^= TOGGLE;
    if ((b0 & FLAG_C) == 0) {
        c->send = true;
        return HX_EBUSY;
    }
    if (r->size_indicated && c->offset != r->indicated_size)
        return client_abort(c, HX_EPROTO, HX_SDO_ABORT_DATA_SHORT, tx, tx_ready);
    return success(c);
}

static int on_response(hx_sdo_client *c, const hx_can_frame *f, hx_can_frame *tx,
                       bool *tx_ready)
{
    /* Every SDO frame is 8 bytes; a short one cannot be trusted even for
     * its command byte. */
    if (f->dlc != 8)
        return client_abort(c, HX_EPROTO, HX_SDO_ABORT_GENERAL, tx, tx_ready);
    uint8_t b0 = f->data[0];
    if ((b0 & 0xE0u) == CS_ABORT)
        return finish(c, HX_EPROTO, hx_co_get_u32(&f->data[4]), HX_SDO_ORIGIN_SERVER, false,
                      tx, tx_ready);
    switch (c->phase) {
    case PH_DL_INIT:
        if (b0 != SCS_DL_INIT)
            break;
        if (!mux_matches(c, f))
            return client_abort(c, HX_EPROTO, HX_SDO_ABORT_PARAM_INCOMPAT, tx, tx_ready);
        if (c->len <= EXP_DATA) {
            c->res.size = c->len;
            return success(c);
        }
        c->phase = PH_DL_SEG;
        c->send = true;
        return HX_EBUSY;
    case PH_DL_SEG:
        if ((b0 & (uint8_t)~TOGGLE) != SCS_DL_SEG)
            break;
        if ((b0 & TOGGLE) != c->toggle)
            return client_abort(c, HX_EPROTO, HX_SDO_ABORT_TOGGLE, tx, tx_ready);
        c->offset += c->seg_len;
        c->res.size = c->offset;
        c->toggle ^= TOGGLE;
        if (c->offset == c->len)
            return success(c);
        c->send = true;
        return HX_EBUSY;
    case PH_UL_INIT:
        if ((b0 & 0xF0u) != SCS_UL_INIT)
            break;
        if (!mux_matches(c, f))
            return client_abort(c, HX_EPROTO, HX_SDO_ABORT_PARAM_INCOMPAT, tx, tx_ready);
        return on_upload_init(c, f, tx, tx_ready);
    case PH_UL_SEG:
        if ((b0 & 0xE0u) != SCS_UL_SEG)
            break;
        if ((b0 & TOGGLE) != c->toggle)
            return client_abort(c, HX_EPROTO, HX_SDO_ABORT_TOGGLE, tx, tx_ready);
        return on_upload_seg(c, f, tx, tx_ready);
    default:
        break;
    }
    return client_abort(c, HX_EPROTO, HX_SDO_ABORT_CMD, tx, tx_ready);
}

static void build_request(hx_sdo_client *c, hx_can_frame *tx)
{
    hx_co_frame_init(tx, c->cfg.cob_id_c2s, 8);
    switch (c->phase) {
    case PH_DL_INIT:
        if (c->len <= EXP_DATA) {
            put_mux(tx, (uint8_t)(CCS_DL_INIT | ((EXP_DATA - c->len) << 2) | FLAG_E | FLAG_S),
                    c->res.index, c->res.subindex);
            memcpy(&tx->data[4], c->dl_data, c->len);
        } else {
            put_mux(tx, CCS_DL_INIT | FLAG_S, c->res.index, c->res.subindex);
            hx_co_put_u32(&tx->data[4], (uint32_t)c->len);
        }
        break;
    case PH_DL_SEG: {
        size_t left = c->len - c->offset;
        size_t count = left < SEG_DATA ? left : SEG_DATA;
        c->seg_len = count;
        tx->data[0] = (uint8_t)(CCS_DL_SEG | c->toggle | ((SEG_DATA - count) << 1) |
                                (count == left ? FLAG_C : 0u));
        memcpy(&tx->data[1], c->dl_data + c->offset, count);
        break;
    }
    case PH_UL_INIT:
        put_mux(tx, CCS_UL_INIT, c->res.index, c->res.subindex);
        break;
    default: /* PH_UL_SEG */
        tx->data[0] = (uint8_t)(CCS_UL_SEG | c->toggle);
        break;
    }
}

int hx_sdo_client_process(hx_sdo_client *c, uint64_t now_ns, hx_can_frame *tx, bool *tx_ready)
{
    if (c == NULL || tx == NULL || tx_ready == NULL)
        return HX_EINVAL;
    *tx_ready = false;
    if (c->phase == PH_IDLE)
        return c->res.status;
    if (c->phase == PH_ABORT)
        return client_abort(c, HX_EPROTO, c->res.abort_code, tx, tx_ready);
    if (c->rx_pending) {
        c->rx_pending = false;
        /* A frame before the request went out answers nothing of ours. */
        if (!c->send) {
            int rc = on_response(c, &c->rx, tx, tx_ready);
            if (rc != HX_EBUSY)
                return rc;
        }
    }
    if (c->send) {
        build_request(c, tx);
        *tx_ready = true;
        c->send = false;
        c->deadline_ns = now_ns + (uint64_t)c->cfg.timeout_ms * UINT64_C(1000000);
        return HX_EBUSY;
    }
    if (now_ns >= c->deadline_ns)
        return client_abort(c, HX_ETIMEOUT, HX_SDO_ABORT_TIMEOUT, tx, tx_ready);
    return HX_EBUSY;
}

int hx_sdo_client_abort(hx_sdo_client *c, uint32_t abort_code)
{
    if (c == NULL)
        return HX_EINVAL;
    if (c->phase == PH_IDLE)
        return HX_ESTATE;
    c->phase = PH_ABORT;
    c->res.abort_code = abort_code;
    return HX_OK;
}

bool hx_sdo_client_busy(const hx_sdo_client *c)
{
    return c != NULL && c->phase != PH_IDLE;
}

int hx_sdo_client_result_get(const hx_sdo_client *c, hx_sdo_client_result *out)
{
    if (c == NULL || out == NULL)
        return HX_EINVAL;
    *out = c->res;
    return HX_OK;
}

/* Typed accesses. */

#define TYPED_DOWNLOAD(name, type, width, put)                                            \
    int hx_sdo_client_download_##name(hx_sdo_client *c, uint16_t index, uint8_t subindex, \
                                      type v)                                             \
    {                                                                                     \
        uint8_t b[width];                                                                 \
        put(b, v);                                                                        \
        return hx_sdo_client_download(c, index, subindex, b, sizeof b);                   \
    }

TYPED_DOWNLOAD(u8, uint8_t, 1u, hx_co_put_u8)
TYPED_DOWNLOAD(u16, uint16_t, 2u, hx_co_put_u16)
TYPED_DOWNLOAD(u32, uint32_t, 4u, hx_co_put_u32)
TYPED_DOWNLOAD(i8, int8_t, 1u, hx_co_put_i8)
TYPED_DOWNLOAD(i16, int16_t, 2u, hx_co_put_i16)
TYPED_DOWNLOAD(i32, int32_t, 4u, hx_co_put_i32)

int hx_sdo_client_upload_value(hx_sdo_client *c, uint16_t index, uint8_t subindex)
{
    if (c == NULL)
        return HX_EINVAL;
    return hx_sdo_client_upload(c, index, subindex, c->value, sizeof c->value);
}

/* The bytes of a finished value upload of the given width. */
static int value_bytes(const hx_sdo_client *c, size_t width, const uint8_t **p)
{
    if (c->phase != PH_IDLE || c->res.status != HX_OK || !c->upload || c->ul_buf != c->value)
        return HX_ESTATE;
    bool loose = !c->res.size_indicated && c->res.size == EXP_DATA && width < EXP_DATA;
    if (c->res.size != width && !loose)
        return HX_EPROTO;
    *p = c->value;
    return HX_OK;
}

#define VALUE_GETTER(name, type, width, get)                                       \
    int hx_sdo_client_value_##name(const hx_sdo_client *c, type *v)               \
    {                                                                              \
        const uint8_t *p;                                                          \
        if (c == NULL || v == NULL)                                                \
            return HX_EINVAL;                                                      \
        int rc = value_bytes(c, width, &p);                                        \
        if (rc == HX_OK)                                                           \
            *v = get(p);                                                           \
        return rc;                                                                 \
    }

VALUE_GETTER(u8, uint8_t, 1u, hx_co_get_u8)
VALUE_GETTER(u16, uint16_t, 2u, hx_co_get_u16)
VALUE_GETTER(u32, uint32_t, 4u, hx_co_get_u32)
VALUE_GETTER(i8, int8_t, 1u, hx_co_get_i8)
VALUE_GETTER(i16, int16_t, 2u, hx_co_get_i16)
VALUE_GETTER(i32, int32_t, 4u, hx_co_get_i32)
