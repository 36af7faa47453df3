#include "hexavis/co_hb.h"

#include "hexavis/status.h"

#include <stddef.h>

#define NS_PER_MS UINT64_C(1000000)

hx_hb_config hx_hb_default_config(void)
{
    hx_hb_config cfg;
    cfg.never_seen_timeout_ms = 5000u;
    return cfg;
}

static void node_reset(hx_hb_node *n)
{
    n->mon = HX_HB_NODE_UNSEEN;
    n->nmt = HX_NMT_STATE_UNKNOWN;
    n->last_ns = 0;
    n->rx_bad = 0;
    n->rx_bad_ns = 0;
    n->rx_bootup = false;
    n->rx_bootup_ns = 0;
    n->rx_runs = 0;
}

int hx_hb_consumer_init(hx_hb_consumer *hb, const hx_hb_config *cfg,
                        const hx_hb_node_config *node_cfgs, hx_hb_node *nodes,
                        size_t n_nodes)
{
    if (hb == NULL || cfg == NULL || node_cfgs == NULL || nodes == NULL || n_nodes == 0)
        return HX_EINVAL;
    for (size_t i = 0; i < n_nodes; i++) {
        if (!hx_co_node_id_valid(node_cfgs[i].node_id))
            return HX_EINVAL;
        for (size_t j = 0; j < i; j++)
            if (node_cfgs[j].node_id == node_cfgs[i].node_id)
                return HX_EINVAL;
    }
    for (size_t i = 0; i < n_nodes; i++) {
        nodes[i].node_id = node_cfgs[i].node_id;
        nodes[i].timeout_ms = node_cfgs[i].timeout_ms;
        nodes[i].bad_total = 0;
        node_reset(&nodes[i]);
    }
    hb->cfg = *cfg;
    hb->nodes = nodes;
    hb->n_nodes = n_nodes;
    hb->start_ns = 0;
    hb->running = false;
    return HX_OK;
}

int hx_hb_consumer_start(hx_hb_consumer *hb, uint64_t now_ns)
{
    if (hb == NULL || hb->nodes == NULL)
        return HX_EINVAL;
    for (size_t i = 0; i < hb->n_nodes; i++)
        node_reset(&hb->nodes[i]);
    hb->start_ns = now_ns;
    hb->running = true;
    return HX_OK;
}

static hx_hb_node *find(const hx_hb_consumer *hb, uint8_t node_id, size_t *index)
{
    for (size_t i = 0; i < hb->n_nodes; i++) {
        if (hb->nodes[i].node_id == node_id) {
            if (index != NULL)
                *index = i;
            return &hb->nodes[i];
        }
    }
    return NULL;
}

/* Extends the newest run when the heartbeat continues it: the same state,
 * in time (a frame of unknown time counts as in time: it is handled at
 * process()'s now, as is the run it joins). */
static void store_heartbeat(hx_hb_node *n, hx_nmt_state state, uint64_t t_ns)
{
    hx_hb_run *last = n->rx_runs > 0 ? &n->rx_run[n->rx_runs - 1] : NULL;
    const bool in_time = last != NULL &&
                         (t_ns == 0 || last->last_ns == 0 || n->timeout_ms == 0 ||
                          t_ns <= last->last_ns ||
                          t_ns - last->last_ns < n->timeout_ms * NS_PER_MS);
    if (in_time && last->state == state) {
        if (t_ns == 0 || last->last_ns == 0 || t_ns > last->last_ns)
            last->last_ns = t_ns;
        return;
    }
    if (n->rx_runs == HX_HB_RUNS) {
        /* Full: the newest run takes the frame (see the header).  After a
         * gap the run starts again at the frame, so that the gap is still
         * seen, from the run before. */
        last->state = state;
        last->last_ns = t_ns;
        if (!in_time)
            last->first_ns = t_ns;
        return;
    }
    n->rx_run[n->rx_runs++] = (hx_hb_run){state, t_ns, t_ns};
}

bool hx_hb_consumer_rx(hx_hb_consumer *hb, const hx_can_frame *f)
{
    if (hb == NULL || f == NULL || hb->nodes == NULL || !hx_co_frame_is_sff_data(f) ||
        f->id <= HX_CO_FC_HEARTBEAT || f->id > HX_CO_FC_HEARTBEAT + HX_CO_NODE_ID_MAX)
        return false;
    hx_hb_node *n = find(hb, (uint8_t)(f->id - HX_CO_FC_HEARTBEAT), NULL);
    if (n == NULL)
        return false;
    hx_nmt_state state;
    if (f->dlc != 1 || hx_nmt_state_decode(f->data[0], &state) != HX_OK) {
        if (n->rx_bad == 0)
            n->rx_bad_ns = f->timestamp_ns;
        if (n->rx_bad < UINT32_MAX)
            n->rx_bad++;
        if (n->bad_total < UINT32_MAX)
            n->bad_total++;
    } else if (state == HX_NMT_STATE_BOOTUP) {
        /* A heartbeat still pending predates the reset: the boot-up
         * supersedes it. */
        n->rx_bootup = true;
        n->rx_bootup_ns = f->timestamp_ns;
        n->rx_runs = 0;
    } else {
        store_heartbeat(n, state, f->timestamp_ns);
    }
    return true;
}

static uint64_t frame_time(uint64_t stamp_ns, uint64_t now_ns)
{
    return stamp_ns != 0 ? stamp_ns : now_ns;
}

static void make_event(hx_hb_event *ev, hx_hb_event_kind kind, size_t index,
                       const hx_hb_node *n, hx_nmt_state prev, uint64_t t_ns)
{
    ev->kind = kind;
    ev->index = index;
    ev->node_id = n->node_id;
    ev->state = n->nmt;
    ev->prev_state = prev;
    ev->bad_frames = 0;
    ev->time_ns = t_ns;
}

/* At most one event from node i.  Deadlines are compared with the time of
 * the earliest stored frame, so a frame that came in after a deadline is
 * reported after the timeout it failed to prevent. */
static bool node_step(hx_hb_consumer *hb, size_t i, uint64_t now_ns, hx_hb_event *ev)
{
    hx_hb_node *n = &hb->nodes[i];
    hx_nmt_state prev = n->nmt;

    if (n->rx_bad > 0) {
        make_event(ev, HX_HB_EVENT_BAD_FRAME, i, n, prev, frame_time(n->rx_bad_ns, now_ns));
        ev->bad_frames = n->rx_bad;
        n->rx_bad = 0;
        return true;
    }

    for (;;) {
        uint64_t t_ref = now_ns;
        if (n->rx_bootup)
            t_ref = frame_time(n->rx_bootup_ns, now_ns);
        else if (n->rx_runs > 0)
            t_ref = frame_time(n->rx_run[0].first_ns, now_ns);

        if (n->mon == HX_HB_NODE_ACTIVE && n->timeout_ms != 0) {
            uint64_t deadline = n->last_ns + n->timeout_ms * NS_PER_MS;
            if (t_ref >= deadline) {
                n->mon = HX_HB_NODE_TIMEOUT;
                make_event(ev, HX_HB_EVENT_TIMEOUT, i, n, prev, deadline);
                return true;
            }
        }
        if (n->mon == HX_HB_NODE_UNSEEN && hb->cfg.never_seen_timeout_ms != 0) {
            uint64_t deadline = hb->start_ns + hb->cfg.never_seen_timeout_ms * NS_PER_MS;
            if (t_ref >= deadline) {
                n->mon = HX_HB_NODE_MISSING;
                make_event(ev, HX_HB_EVENT_NEVER_SEEN, i, n, prev, deadline);
                return true;
            }
        }

        bool unseen = n->mon == HX_HB_NODE_UNSEEN || n->mon == HX_HB_NODE_MISSING;
        if (n->rx_bootup) {
            uint64_t t = frame_time(n->rx_bootup_ns, now_ns);
            n->rx_bootup = false;
            n->nmt = HX_NMT_STATE_BOOTUP;
            n->mon = HX_HB_NODE_BOOTED;
            make_event(ev, unseen ? HX_HB_EVENT_FIRST_HEARD : HX_HB_EVENT_BOOTUP, i, n, prev, t);
            return true;
        }
        if (n->rx_runs > 0) {
            const hx_hb_run run = n->rx_run[0];
            uint64_t t = frame_time(run.first_ns, now_ns);
            hx_hb_node_state mon = n->mon;
            n->rx_runs--;
            for (uint8_t k = 0; k < n->rx_runs; k++)
                n->rx_run[k] = n->rx_run[k + 1];
            n->nmt = run.state;
            n->last_ns = frame_time(run.last_ns, now_ns);
            n->mon = HX_HB_NODE_ACTIVE;
            hx_hb_event_kind kind = HX_HB_EVENT_NONE;
            if (unseen)
                kind = HX_HB_EVENT_FIRST_HEARD;
            else if (mon == HX_HB_NODE_TIMEOUT)
                kind = HX_HB_EVENT_RECOVERED;
            else if (mon == HX_HB_NODE_BOOTED || n->nmt != prev)
                kind = HX_HB_EVENT_STATE_CHANGE;
            if (kind != HX_HB_EVENT_NONE) {
                make_event(ev, kind, i, n, prev, t);
                return true;
            }
            continue; /* the re-armed deadline may already have passed */
        }
        return false;
    }
}

bool hx_hb_consumer_process(hx_hb_consumer *hb, uint64_t now_ns, hx_hb_event *ev)
{
    if (hb == NULL || ev == NULL || !hb->running)
        return false;
    for (size_t i = 0; i < hb->n_nodes; i++)
        if (node_step(hb, i, now_ns, ev))
            return true;
    return false;
}

int hx_hb_consumer_set_timeout(hx_hb_consumer *hb, uint8_t node_id, uint16_t timeout_ms)
{
    hx_hb_node *n = hb != NULL && hb->nodes != NULL ? find(hb, node_id, NULL) : NULL;
    if (n == NULL)
        return HX_EINVAL;
    n->timeout_ms = timeout_ms;
    return HX_OK;
}

int hx_hb_consumer_node(const hx_hb_consumer *hb, uint8_t node_id,
                        hx_hb_node_state *mon, hx_nmt_state *nmt)
{
    const hx_hb_node *n = hb != NULL && hb->nodes != NULL ? find(hb, node_id, NULL) : NULL;
    if (n == NULL)
        return HX_EINVAL;
    if (mon != NULL)
        *mon = n->mon;
    if (nmt != NULL)
        *nmt = n->nmt;
    return HX_OK;
}

bool hx_hb_consumer_all_active(const hx_hb_consumer *hb)
{
    if (hb == NULL || hb->nodes == NULL)
        return false;
    for (size_t i = 0; i < hb->n_nodes; i++)
        if (hb->nodes[i].mon != HX_HB_NODE_ACTIVE)
            return false;
    return true;
}

const char *hx_hb_event_str(hx_hb_event_kind kind)
{
    switch (kind) {
    case HX_HB_EVENT_NONE: return "none";
    case HX_HB_EVENT_FIRST_HEARD: return "first heard";
    case HX_HB_EVENT_STATE_CHANGE: return "state change";
    case HX_HB_EVENT_TIMEOUT: return "heartbeat timeout";
    case HX_HB_EVENT_RECOVERED: return "recovered";
    case HX_HB_EVENT_BOOTUP: return "boot-up (node reset)";
    case HX_HB_EVENT_NEVER_SEEN: return "never seen";
    case HX_HB_EVENT_BAD_FRAME: return "bad heartbeat frame";
    }
    return "invalid";
}
