/*
 * Heartbeat consumer.  Heartbeats are COB-ID 0x700 + node-ID with one state
 * byte (CiA 301 7.2.8.3.2.2); the consumer time of object 0x1016 is in ms and
 * a node times out when no heartbeat came within it.  Times below are worked
 * by hand from the frame timestamps.
 */
#include "hx_test.h"

#include "hexavis/co_hb.h"
#include "hexavis/status.h"

#include <string.h>

#define MS 1000000ull
#define T0 (10000 * MS)

typedef struct fix {
    hx_hb_consumer hb;
    hx_hb_node nodes[3];
} fix;

/* node 1: 100 ms, node 2: 200 ms, node 3: no supervision; never-seen 1 s */
static void fix_init(fix *x, uint32_t never_seen_ms)
{
    const hx_hb_node_config nc[3] = {{1, 100}, {2, 200}, {3, 0}};
    hx_hb_config cfg = hx_hb_default_config();
    cfg.never_seen_timeout_ms = never_seen_ms;
    assert_int_equal(hx_hb_consumer_init(&x->hb, &cfg, nc, x->nodes, 3), HX_OK);
    assert_int_equal(hx_hb_consumer_start(&x->hb, T0), HX_OK);
}

static bool rx(fix *x, uint8_t node, uint8_t dlc, uint8_t byte, uint64_t t_ns)
{
    hx_can_frame f;
    memset(&f, 0, sizeof f);
    f.id = 0x700u + node;
    f.dlc = dlc;
    f.data[0] = byte;
    f.timestamp_ns = t_ns;
    return hx_hb_consumer_rx(&x->hb, &f);
}

static void hb(fix *x, uint8_t node, uint8_t byte, uint64_t t_ns)
{
    assert_true(rx(x, node, 1, byte, t_ns));
}

static void expect_event(fix *x, uint64_t now, hx_hb_event_kind kind, uint8_t node,
                         hx_nmt_state st, hx_nmt_state prev, uint64_t t_ns)
{
    hx_hb_event ev;
    memset(&ev, 0, sizeof ev);
    assert_true(hx_hb_consumer_process(&x->hb, now, &ev));
    assert_string_equal(hx_hb_event_str(ev.kind), hx_hb_event_str(kind));
    assert_int_equal(ev.node_id, node);
    assert_int_equal(ev.index, node - 1u);
    assert_int_equal(ev.state, st);
    assert_int_equal(ev.prev_state, prev);
    assert_int_equal(ev.time_ns, t_ns);
}

static void expect_none(fix *x, uint64_t now)
{
    hx_hb_event ev;
    assert_false(hx_hb_consumer_process(&x->hb, now, &ev));
}

static hx_hb_node_state mon(const fix *x, uint8_t node)
{
    hx_hb_node_state m;
    assert_int_equal(hx_hb_consumer_node(&x->hb, node, &m, NULL), HX_OK);
    return m;
}

#define OP HX_NMT_STATE_OPERATIONAL
#define PRE HX_NMT_STATE_PREOPERATIONAL
#define STOP HX_NMT_STATE_STOPPED
#define BOOT HX_NMT_STATE_BOOTUP
#define UNK HX_NMT_STATE_UNKNOWN

static void test_init_rejects(void **state)
{
    (void)state;
    hx_hb_consumer hb;
    hx_hb_node nodes[2];
    hx_hb_config cfg = hx_hb_default_config();
    assert_int_equal(cfg.never_seen_timeout_ms, 5000);
    hx_hb_node_config dup[2] = {{4, 100}, {4, 200}};
    assert_int_equal(hx_hb_consumer_init(&hb, &cfg, dup, nodes, 2), HX_EINVAL);
    hx_hb_node_config zero[1] = {{0, 100}};
    assert_int_equal(hx_hb_consumer_init(&hb, &cfg, zero, nodes, 1), HX_EINVAL);
    hx_hb_node_config big[1] = {{128, 100}};
    assert_int_equal(hx_hb_consumer_init(&hb, &cfg, big, nodes, 1), HX_EINVAL);
    hx_hb_node_config ok[1] = {{127, 100}};
    assert_int_equal(hx_hb_consumer_init(&hb, &cfg, ok, nodes, 0), HX_EINVAL);
    assert_int_equal(hx_hb_consumer_init(&hb, NULL, ok, nodes, 1), HX_EINVAL);
    assert_int_equal(hx_hb_consumer_init(&hb, &cfg, NULL, nodes, 1), HX_EINVAL);
    assert_int_equal(hx_hb_consumer_init(&hb, &cfg, ok, NULL, 1), HX_EINVAL);
    assert_int_equal(hx_hb_consumer_init(NULL, &cfg, ok, nodes, 1), HX_EINVAL);
    assert_int_equal(hx_hb_consumer_init(&hb, &cfg, ok, nodes, 1), HX_OK);
    /* not started: no events, even with a stored heartbeat */
    hx_can_frame f;
    memset(&f, 0, sizeof f);
    f.id = 0x77F;
    f.dlc = 1;
    f.data[0] = 0x05;
    assert_true(hx_hb_consumer_rx(&hb, &f));
    hx_hb_event ev;
    assert_false(hx_hb_consumer_process(&hb, 0, &ev));
    assert_int_equal(hx_hb_consumer_start(NULL, 0), HX_EINVAL);
}

static void test_first_heard_and_state_change(void **state)
{
    (void)state;
    fix x;
    fix_init(&x, 1000);
    expect_none(&x, T0);
    assert_int_equal(mon(&x, 1), HX_HB_NODE_UNSEEN);
    hb(&x, 1, 0x7F, T0 + 10 * MS);
    expect_event(&x, T0 + 11 * MS, HX_HB_EVENT_FIRST_HEARD, 1, PRE, UNK, T0 + 10 * MS);
    expect_none(&x, T0 + 11 * MS);
    assert_int_equal(mon(&x, 1), HX_HB_NODE_ACTIVE);
    hb(&x, 1, 0x7F, T0 + 60 * MS); /* same state: nothing to report */
    expect_none(&x, T0 + 61 * MS);
    hb(&x, 1, 0x05, T0 + 110 * MS);
    expect_event(&x, T0 + 111 * MS, HX_HB_EVENT_STATE_CHANGE, 1, OP, PRE, T0 + 110 * MS);
    hb(&x, 1, 0x04, T0 + 160 * MS);
    expect_event(&x, T0 + 161 * MS, HX_HB_EVENT_STATE_CHANGE, 1, STOP, OP, T0 + 160 * MS);
    hx_nmt_state nmt;
    assert_int_equal(hx_hb_consumer_node(&x.hb, 1, NULL, &nmt), HX_OK);
    assert_int_equal(nmt, STOP);
}

static void test_timeout_edge_and_recovery(void **state)
{
    (void)state;
    fix x;
    fix_init(&x, 0);
    const uint64_t t1 = T0 + 5 * MS;
    hb(&x, 1, 0x05, t1);
    expect_event(&x, t1, HX_HB_EVENT_FIRST_HEARD, 1, OP, UNK, t1);
    expect_none(&x, t1 + 100 * MS - 1);
    assert_int_equal(mon(&x, 1), HX_HB_NODE_ACTIVE);
    expect_event(&x, t1 + 100 * MS, HX_HB_EVENT_TIMEOUT, 1, OP, OP, t1 + 100 * MS);
    assert_int_equal(mon(&x, 1), HX_HB_NODE_TIMEOUT);
    expect_none(&x, t1 + 100 * MS); /* reported once */
    expect_none(&x, t1 + 900 * MS);
    hb(&x, 1, 0x7F, t1 + 1000 * MS);
    expect_event(&x, t1 + 1000 * MS, HX_HB_EVENT_RECOVERED, 1, PRE, OP, t1 + 1000 * MS);
    assert_int_equal(mon(&x, 1), HX_HB_NODE_ACTIVE);
    /* re-armed from the recovery heartbeat */
    expect_none(&x, t1 + 1100 * MS - 1);
    expect_event(&x, t1 + 1100 * MS, HX_HB_EVENT_TIMEOUT, 1, PRE, PRE, t1 + 1100 * MS);
}

static void test_heartbeat_rearms(void **state)
{
    (void)state;
    fix x;
    fix_init(&x, 0);
    const uint64_t t1 = T0 + 1 * MS;
    hb(&x, 2, 0x05, t1);
    expect_event(&x, t1, HX_HB_EVENT_FIRST_HEARD, 2, OP, UNK, t1);
    hb(&x, 2, 0x05, t1 + 190 * MS);
    expect_none(&x, t1 + 190 * MS);
    expect_none(&x, t1 + 389 * MS); /* the first deadline (t1 + 200) is gone */
    expect_event(&x, t1 + 390 * MS, HX_HB_EVENT_TIMEOUT, 2, OP, OP, t1 + 390 * MS);
}

/* The frame's own timestamp decides, not when process() gets to it. */
static void test_stamped_frames_processed_late(void **state)
{
    (void)state;
    fix x;
    fix_init(&x, 0);
    const uint64_t t1 = T0 + 1 * MS;
    hb(&x, 1, 0x05, t1);
    expect_event(&x, t1, HX_HB_EVENT_FIRST_HEARD, 1, OP, UNK, t1);
    /* in time (t1 + 99 ms) though handled after the deadline */
    hb(&x, 1, 0x05, t1 + 99 * MS);
    expect_none(&x, t1 + 120 * MS);
    /* next deadline t1 + 199 ms; a heartbeat at t1 + 250 ms came too late */
    hb(&x, 1, 0x05, t1 + 250 * MS);
    expect_event(&x, t1 + 260 * MS, HX_HB_EVENT_TIMEOUT, 1, OP, OP, t1 + 199 * MS);
    expect_event(&x, t1 + 260 * MS, HX_HB_EVENT_RECOVERED, 1, OP, OP, t1 + 250 * MS);
    expect_none(&x, t1 + 260 * MS);
    /* in time (t1 + 300 ms), but its own deadline (t1 + 400 ms) has passed
     * when process() runs at t1 + 420 ms: the same call reports it */
    hb(&x, 1, 0x05, t1 + 300 * MS);
    expect_event(&x, t1 + 420 * MS, HX_HB_EVENT_TIMEOUT, 1, OP, OP, t1 + 400 * MS);
}

/* Several heartbeats stored before one process(): each counts from the one
 * before it, as if process() had run after every frame (node 1, 100 ms). */
static void test_many_frames_before_one_process(void **state)
{
    (void)state;
    fix x;
    fix_init(&x, 0);
    const uint64_t t1 = T0 + 1 * MS;
    hb(&x, 1, 0x05, t1);
    expect_event(&x, t1, HX_HB_EVENT_FIRST_HEARD, 1, OP, UNK, t1);
    /* every 90 ms: never late, though t1 + 180 is 180 ms after the last
     * heartbeat process() saw */
    hb(&x, 1, 0x05, t1 + 90 * MS);
    hb(&x, 1, 0x05, t1 + 180 * MS);
    expect_none(&x, t1 + 185 * MS);
    expect_none(&x, t1 + 280 * MS - 1);
    /* a gap inside the batch: t1 + 270, then t1 + 380 (deadline t1 + 370),
     * then t1 + 470 and a change to pre-operational at t1 + 560 */
    hb(&x, 1, 0x05, t1 + 270 * MS);
    hb(&x, 1, 0x05, t1 + 380 * MS);
    hb(&x, 1, 0x05, t1 + 470 * MS);
    hb(&x, 1, 0x7F, t1 + 560 * MS);
    hb(&x, 1, 0x7F, t1 + 650 * MS);
    expect_event(&x, t1 + 655 * MS, HX_HB_EVENT_TIMEOUT, 1, OP, OP, t1 + 370 * MS);
    expect_event(&x, t1 + 655 * MS, HX_HB_EVENT_RECOVERED, 1, OP, OP, t1 + 380 * MS);
    expect_event(&x, t1 + 655 * MS, HX_HB_EVENT_STATE_CHANGE, 1, PRE, OP, t1 + 560 * MS);
    expect_none(&x, t1 + 655 * MS);
    /* armed from the last of them */
    expect_none(&x, t1 + 750 * MS - 1);
    expect_event(&x, t1 + 750 * MS, HX_HB_EVENT_TIMEOUT, 1, PRE, PRE, t1 + 750 * MS);
}

/* More runs than a record holds: the newest takes the further frames.  A
 * state change among them is lost, and a gap among them is still seen:
 * from the run before, so the timeout is reported at that run's deadline. */
static void test_runs_overflow_reports_not_hides(void **state)
{
    (void)state;
    fix x;
    fix_init(&x, 0);
    const uint64_t t1 = T0 + 1 * MS;
    hb(&x, 1, 0x05, t1);
    expect_event(&x, t1, HX_HB_EVENT_FIRST_HEARD, 1, OP, UNK, t1);
    /* states alternate every 50 ms: one run each, the fourth run is the
     * last the record holds */
    hb(&x, 1, 0x7F, t1 + 50 * MS);
    hb(&x, 1, 0x05, t1 + 100 * MS);
    hb(&x, 1, 0x7F, t1 + 150 * MS);
    hb(&x, 1, 0x05, t1 + 200 * MS);
    hb(&x, 1, 0x7F, t1 + 250 * MS); /* in time: the change to OP is lost */
    hb(&x, 1, 0x05, t1 + 400 * MS); /* 150 ms after the last: a gap */
    const uint64_t now = t1 + 410 * MS;
    expect_event(&x, now, HX_HB_EVENT_STATE_CHANGE, 1, PRE, OP, t1 + 50 * MS);
    expect_event(&x, now, HX_HB_EVENT_STATE_CHANGE, 1, OP, PRE, t1 + 100 * MS);
    expect_event(&x, now, HX_HB_EVENT_STATE_CHANGE, 1, PRE, OP, t1 + 150 * MS);
    expect_event(&x, now, HX_HB_EVENT_TIMEOUT, 1, PRE, PRE, t1 + 250 * MS);
    expect_event(&x, now, HX_HB_EVENT_RECOVERED, 1, OP, PRE, t1 + 400 * MS);
    expect_none(&x, now);
}

static void test_unstamped_frame_uses_process_time(void **state)
{
    (void)state;
    fix x;
    fix_init(&x, 0);
    hb(&x, 1, 0x05, 0);
    expect_event(&x, T0 + 30 * MS, HX_HB_EVENT_FIRST_HEARD, 1, OP, UNK, T0 + 30 * MS);
    expect_none(&x, T0 + 130 * MS - 1);
    expect_event(&x, T0 + 130 * MS, HX_HB_EVENT_TIMEOUT, 1, OP, OP, T0 + 130 * MS);
}

static void test_never_seen_edge(void **state)
{
    (void)state;
    fix x;
    fix_init(&x, 1000);
    expect_none(&x, T0 + 1000 * MS - 1);
    const uint64_t dl = T0 + 1000 * MS;
    expect_event(&x, dl, HX_HB_EVENT_NEVER_SEEN, 1, UNK, UNK, dl);
    expect_event(&x, dl, HX_HB_EVENT_NEVER_SEEN, 2, UNK, UNK, dl);
    expect_event(&x, dl, HX_HB_EVENT_NEVER_SEEN, 3, UNK, UNK, dl);
    expect_none(&x, dl + 5000 * MS); /* once */
    assert_int_equal(mon(&x, 2), HX_HB_NODE_MISSING);
    hb(&x, 2, 0x7F, dl + 6000 * MS);
    expect_event(&x, dl + 6000 * MS, HX_HB_EVENT_FIRST_HEARD, 2, PRE, UNK, dl + 6000 * MS);
    assert_int_equal(mon(&x, 2), HX_HB_NODE_ACTIVE);
}

/* The never-seen timeout is separate from the heartbeat time: node 1 has a
 * 100 ms consumer time but gets the whole second to appear. */
static void test_never_seen_separate_from_timeout(void **state)
{
    (void)state;
    fix x;
    fix_init(&x, 1000);
    expect_none(&x, T0 + 500 * MS);
    hb(&x, 1, 0x05, T0 + 999 * MS);
    expect_event(&x, T0 + 999 * MS, HX_HB_EVENT_FIRST_HEARD, 1, OP, UNK, T0 + 999 * MS);
    hx_hb_event ev;
    /* nodes 2 and 3 miss it; node 1 is now on its 100 ms heartbeat time */
    assert_true(hx_hb_consumer_process(&x.hb, T0 + 1000 * MS, &ev));
    assert_int_equal(ev.kind, HX_HB_EVENT_NEVER_SEEN);
    assert_int_equal(ev.node_id, 2);
    assert_true(hx_hb_consumer_process(&x.hb, T0 + 1000 * MS, &ev));
    assert_int_equal(ev.node_id, 3);
    expect_none(&x, T0 + 1099 * MS - 1);
    expect_event(&x, T0 + 1099 * MS, HX_HB_EVENT_TIMEOUT, 1, OP, OP, T0 + 1099 * MS);
}

/* A frame stamped after the never-seen deadline: the miss comes first. */
static void test_never_seen_then_late_frame(void **state)
{
    (void)state;
    fix x;
    fix_init(&x, 1000);
    hb(&x, 3, 0x05, T0 + 1200 * MS);
    expect_event(&x, T0 + 1300 * MS, HX_HB_EVENT_NEVER_SEEN, 1, UNK, UNK, T0 + 1000 * MS);
    expect_event(&x, T0 + 1300 * MS, HX_HB_EVENT_NEVER_SEEN, 2, UNK, UNK, T0 + 1000 * MS);
    expect_event(&x, T0 + 1300 * MS, HX_HB_EVENT_NEVER_SEEN, 3, UNK, UNK, T0 + 1000 * MS);
    expect_event(&x, T0 + 1300 * MS, HX_HB_EVENT_FIRST_HEARD, 3, OP, UNK, T0 + 1200 * MS);
    expect_none(&x, T0 + 1300 * MS);
}

static void test_bootup(void **state)
{
    (void)state;
    fix x;
    fix_init(&x, 0);
    /* power-on: boot-up is the first thing heard */
    hb(&x, 1, 0x00, T0 + 1 * MS);
    expect_event(&x, T0 + 1 * MS, HX_HB_EVENT_FIRST_HEARD, 1, BOOT, UNK, T0 + 1 * MS);
    assert_int_equal(mon(&x, 1), HX_HB_NODE_BOOTED);
    /* no heartbeat yet (0x1017 not configured): no timeout */
    expect_none(&x, T0 + 10000 * MS);
    hb(&x, 1, 0x7F, T0 + 10001 * MS);
    expect_event(&x, T0 + 10001 * MS, HX_HB_EVENT_STATE_CHANGE, 1, PRE, BOOT, T0 + 10001 * MS);
    assert_int_equal(mon(&x, 1), HX_HB_NODE_ACTIVE);
    hb(&x, 1, 0x05, T0 + 10050 * MS);
    expect_event(&x, T0 + 10050 * MS, HX_HB_EVENT_STATE_CHANGE, 1, OP, PRE, T0 + 10050 * MS);
    /* unexpected reset of a running node */
    hb(&x, 1, 0x00, T0 + 10080 * MS);
    expect_event(&x, T0 + 10080 * MS, HX_HB_EVENT_BOOTUP, 1, BOOT, OP, T0 + 10080 * MS);
    assert_int_equal(mon(&x, 1), HX_HB_NODE_BOOTED);
    expect_none(&x, T0 + 20000 * MS);
    /* a reset after a timeout is still a boot-up */
    hb(&x, 1, 0x05, T0 + 20000 * MS);
    expect_event(&x, T0 + 20000 * MS, HX_HB_EVENT_STATE_CHANGE, 1, OP, BOOT, T0 + 20000 * MS);
    expect_event(&x, T0 + 20100 * MS, HX_HB_EVENT_TIMEOUT, 1, OP, OP, T0 + 20100 * MS);
    hb(&x, 1, 0x00, T0 + 20500 * MS);
    expect_event(&x, T0 + 20500 * MS, HX_HB_EVENT_BOOTUP, 1, BOOT, OP, T0 + 20500 * MS);
}

static void test_bootup_and_heartbeat_in_one_batch(void **state)
{
    (void)state;
    fix x;
    fix_init(&x, 0);
    /* boot-up then its first heartbeat, both before process() */
    hb(&x, 2, 0x00, T0 + 1 * MS);
    hb(&x, 2, 0x7F, T0 + 2 * MS);
    expect_event(&x, T0 + 3 * MS, HX_HB_EVENT_FIRST_HEARD, 2, BOOT, UNK, T0 + 1 * MS);
    expect_event(&x, T0 + 3 * MS, HX_HB_EVENT_STATE_CHANGE, 2, PRE, BOOT, T0 + 2 * MS);
    expect_none(&x, T0 + 3 * MS);
    /* a heartbeat then a reset: the boot-up supersedes the older heartbeat */
    hb(&x, 2, 0x05, T0 + 10 * MS);
    hb(&x, 2, 0x00, T0 + 11 * MS);
    expect_event(&x, T0 + 12 * MS, HX_HB_EVENT_BOOTUP, 2, BOOT, PRE, T0 + 11 * MS);
    expect_none(&x, T0 + 12 * MS);
}

static void test_bad_frames(void **state)
{
    (void)state;
    fix x;
    fix_init(&x, 0);
    const uint64_t t1 = T0 + 1 * MS;
    hb(&x, 1, 0x05, t1);
    expect_event(&x, t1, HX_HB_EVENT_FIRST_HEARD, 1, OP, UNK, t1);
    assert_true(rx(&x, 1, 2, 0x05, t1 + 50 * MS));  /* DLC 2 */
    assert_true(rx(&x, 1, 0, 0x00, t1 + 60 * MS));  /* DLC 0 */
    assert_true(rx(&x, 1, 1, 0x85, t1 + 70 * MS));  /* toggle bit set */
    assert_true(rx(&x, 1, 1, 0x06, t1 + 80 * MS));  /* not a state */
    hx_hb_event ev;
    assert_true(hx_hb_consumer_process(&x.hb, t1 + 90 * MS, &ev));
    assert_int_equal(ev.kind, HX_HB_EVENT_BAD_FRAME);
    assert_int_equal(ev.node_id, 1);
    assert_int_equal(ev.bad_frames, 4);
    assert_int_equal(ev.time_ns, t1 + 50 * MS);
    assert_int_equal(ev.state, OP);
    expect_none(&x, t1 + 90 * MS);
    /* none of them re-armed the timeout nor changed the state */
    expect_event(&x, t1 + 100 * MS, HX_HB_EVENT_TIMEOUT, 1, OP, OP, t1 + 100 * MS);
    assert_int_equal(x.nodes[0].bad_total, 4);
    /* a bad frame from a never-seen node does not count as heard */
    assert_true(rx(&x, 2, 8, 0x05, t1));
    assert_true(hx_hb_consumer_process(&x.hb, t1 + 100 * MS, &ev));
    assert_int_equal(ev.kind, HX_HB_EVENT_BAD_FRAME);
    assert_int_equal(ev.node_id, 2);
    assert_int_equal(ev.bad_frames, 1);
    assert_int_equal(mon(&x, 2), HX_HB_NODE_UNSEEN);
}

static void test_no_supervision_node(void **state)
{
    (void)state;
    fix x;
    fix_init(&x, 0);
    hb(&x, 3, 0x7F, T0 + 1 * MS);
    expect_event(&x, T0 + 1 * MS, HX_HB_EVENT_FIRST_HEARD, 3, PRE, UNK, T0 + 1 * MS);
    expect_none(&x, T0 + 100000 * MS);
    hb(&x, 3, 0x05, T0 + 100001 * MS);
    expect_event(&x, T0 + 100001 * MS, HX_HB_EVENT_STATE_CHANGE, 3, OP, PRE, T0 + 100001 * MS);
}

static void test_set_timeout(void **state)
{
    (void)state;
    fix x;
    fix_init(&x, 0);
    const uint64_t t1 = T0 + 1 * MS;
    hb(&x, 1, 0x05, t1);
    expect_event(&x, t1, HX_HB_EVENT_FIRST_HEARD, 1, OP, UNK, t1);
    assert_int_equal(hx_hb_consumer_set_timeout(&x.hb, 1, 500), HX_OK);
    expect_none(&x, t1 + 500 * MS - 1);
    expect_event(&x, t1 + 500 * MS, HX_HB_EVENT_TIMEOUT, 1, OP, OP, t1 + 500 * MS);
    assert_int_equal(hx_hb_consumer_set_timeout(&x.hb, 9, 500), HX_EINVAL);
    assert_int_equal(hx_hb_consumer_set_timeout(NULL, 1, 500), HX_EINVAL);
    /* enabling supervision on node 3 */
    assert_int_equal(hx_hb_consumer_set_timeout(&x.hb, 3, 20), HX_OK);
    hb(&x, 3, 0x05, t1 + 600 * MS);
    expect_event(&x, t1 + 600 * MS, HX_HB_EVENT_FIRST_HEARD, 3, OP, UNK, t1 + 600 * MS);
    expect_event(&x, t1 + 620 * MS, HX_HB_EVENT_TIMEOUT, 3, OP, OP, t1 + 620 * MS);
}

static void test_foreign_frames(void **state)
{
    (void)state;
    fix x;
    fix_init(&x, 0);
    assert_false(rx(&x, 4, 1, 0x05, T0)); /* not monitored */
    hx_can_frame f;
    memset(&f, 0, sizeof f);
    f.id = 0x701;
    f.flags = HX_CAN_FLAG_RTR; /* a guarding request */
    assert_false(hx_hb_consumer_rx(&x.hb, &f));
    f.flags = HX_CAN_FLAG_EFF;
    f.dlc = 1;
    f.data[0] = 0x05;
    assert_false(hx_hb_consumer_rx(&x.hb, &f));
    f.flags = 0;
    f.id = 0x700;
    assert_false(hx_hb_consumer_rx(&x.hb, &f));
    f.id = 0x581;
    assert_false(hx_hb_consumer_rx(&x.hb, &f));
    assert_false(hx_hb_consumer_rx(&x.hb, NULL));
    assert_false(hx_hb_consumer_rx(NULL, &f));
    expect_none(&x, T0 + 1 * MS);
}

static void test_restart_and_queries(void **state)
{
    (void)state;
    fix x;
    fix_init(&x, 1000);
    assert_false(hx_hb_consumer_all_active(&x.hb));
    hb(&x, 1, 0x05, T0 + 1 * MS);
    hb(&x, 2, 0x05, T0 + 1 * MS);
    hb(&x, 3, 0x05, T0 + 1 * MS);
    expect_event(&x, T0 + 1 * MS, HX_HB_EVENT_FIRST_HEARD, 1, OP, UNK, T0 + 1 * MS);
    expect_event(&x, T0 + 1 * MS, HX_HB_EVENT_FIRST_HEARD, 2, OP, UNK, T0 + 1 * MS);
    assert_false(hx_hb_consumer_all_active(&x.hb));
    expect_event(&x, T0 + 1 * MS, HX_HB_EVENT_FIRST_HEARD, 3, OP, UNK, T0 + 1 * MS);
    assert_true(hx_hb_consumer_all_active(&x.hb));
    /* a stored frame is dropped by the restart */
    hb(&x, 1, 0x7F, T0 + 2 * MS);
    const uint64_t t2 = T0 + 5000 * MS;
    assert_int_equal(hx_hb_consumer_start(&x.hb, t2), HX_OK);
    assert_false(hx_hb_consumer_all_active(&x.hb));
    hx_hb_node_state m;
    hx_nmt_state nmt;
    assert_int_equal(hx_hb_consumer_node(&x.hb, 1, &m, &nmt), HX_OK);
    assert_int_equal(m, HX_HB_NODE_UNSEEN);
    assert_int_equal(nmt, UNK);
    assert_int_equal(hx_hb_consumer_node(&x.hb, 77, &m, &nmt), HX_EINVAL);
    assert_int_equal(hx_hb_consumer_node(NULL, 1, &m, &nmt), HX_EINVAL);
    expect_none(&x, t2 + 1000 * MS - 1);
    expect_event(&x, t2 + 1000 * MS, HX_HB_EVENT_NEVER_SEEN, 1, UNK, UNK, t2 + 1000 * MS);
    assert_false(hx_hb_consumer_all_active(NULL));
    assert_string_equal(hx_hb_event_str(HX_HB_EVENT_BOOTUP), "boot-up (node reset)");
}

static const struct CMUnitTest tests[] = {
    cmocka_unit_test(test_init_rejects),
    cmocka_unit_test(test_first_heard_and_state_change),
    cmocka_unit_test(test_timeout_edge_and_recovery),
    cmocka_unit_test(test_heartbeat_rearms),
    cmocka_unit_test(test_stamped_frames_processed_late),
    cmocka_unit_test(test_many_frames_before_one_process),
    cmocka_unit_test(test_runs_overflow_reports_not_hides),
    cmocka_unit_test(test_unstamped_frame_uses_process_time),
    cmocka_unit_test(test_never_seen_edge),
    cmocka_unit_test(test_never_seen_separate_from_timeout),
    cmocka_unit_test(test_never_seen_then_late_frame),
    cmocka_unit_test(test_bootup),
    cmocka_unit_test(test_bootup_and_heartbeat_in_one_batch),
    cmocka_unit_test(test_bad_frames),
    cmocka_unit_test(test_no_supervision_node),
    cmocka_unit_test(test_set_timeout),
    cmocka_unit_test(test_foreign_frames),
    cmocka_unit_test(test_restart_and_queries),
};

HX_TEST_MAIN("co_hb", tests)
