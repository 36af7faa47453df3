/**
 * @file co_hb.h
 * @brief CANopen heartbeat consumer (CiA 301 7.2.8.3.2.2, object 0x1016)
 *        for the N drives a master watches.
 *
 * The caller owns an array of hx_hb_node, one per monitored node.  rx() only
 * stores what arrived; process(now_ns) turns it, and the passing of time,
 * into events, one per call: call it until it returns false.
 *
 * Per node, monitoring follows 0x1016: the heartbeat timeout (timeout_ms) is
 * armed by the first heartbeat and re-armed by each one; it fires when
 * now_ns >= last heartbeat + timeout_ms.  A boot-up message is not a
 * heartbeat: it reports the node as (re)started and disarms the timeout
 * until the node's producer (0x1017) starts sending, as a freshly reset
 * drive does not produce heartbeats until it is configured.  Before a node is
 * first heard a separate never-seen timeout (config, counted from start())
 * reports it missing, once.
 *
 * The time of a frame is its timestamp_ns, or the now_ns of the process()
 * call that handles it when the timestamp is 0 (unknown).  Stored frames are
 * handled before the deadlines are checked, so a heartbeat received before a
 * deadline counts even when process() runs after it, however many arrived
 * in between: rx() keeps them as runs (a run is heartbeats in one NMT state,
 * each within timeout_ms of the one before), and process() reports the runs
 * in order, as it would have had it run after every frame.  Up to
 * HX_HB_RUNS runs are kept between two process() calls; past that the
 * newest run takes the further frames: a state change among them can go
 * unreported and two timeouts can be reported as one, at the earlier
 * deadline, but a timeout is never hidden.
 */
#ifndef HEXAVIS_CO_HB_H
#define HEXAVIS_CO_HB_H

#include "hexavis/can_frame.h"
#include "hexavis/co_nmt.h"

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/** What the consumer knows about one node. */
typedef enum hx_hb_node_state {
    HX_HB_NODE_UNSEEN = 0, /**< nothing heard since start, never-seen timeout running */
    HX_HB_NODE_MISSING,    /**< nothing heard and the never-seen timeout passed */
    HX_HB_NODE_BOOTED,     /**< boot-up heard, no heartbeat since: timeout not armed */
    HX_HB_NODE_ACTIVE,     /**< heartbeats arriving in time */
    HX_HB_NODE_TIMEOUT     /**< the heartbeat timeout passed */
} hx_hb_node_state;

typedef enum hx_hb_event_kind {
    HX_HB_EVENT_NONE = 0,
    HX_HB_EVENT_FIRST_HEARD,  /**< first heartbeat or boot-up since start (UNSEEN/MISSING -> ...) */
    HX_HB_EVENT_STATE_CHANGE, /**< a heartbeat carries a new NMT state (ACTIVE -> ACTIVE),
                                   or the first heartbeat after a boot-up (BOOTED -> ACTIVE) */
    HX_HB_EVENT_TIMEOUT,      /**< ACTIVE -> TIMEOUT: no heartbeat within timeout_ms */
    HX_HB_EVENT_RECOVERED,    /**< TIMEOUT -> ACTIVE: heartbeats again (the state may
                                   differ from the one before the timeout) */
    HX_HB_EVENT_BOOTUP,       /**< a boot-up from a node already heard (BOOTED, ACTIVE
                                   or TIMEOUT -> BOOTED): it was reset */
    HX_HB_EVENT_NEVER_SEEN,   /**< UNSEEN -> MISSING: the never-seen timeout passed */
    HX_HB_EVENT_BAD_FRAME     /**< frames with a wrong DLC or a bad state byte
                                   were rejected (count in the event) */
} hx_hb_event_kind;

typedef struct hx_hb_event {
    hx_hb_event_kind kind;
    size_t index;            /**< the node's position in the caller's array */
    uint8_t node_id;
    hx_nmt_state state;      /**< the NMT state after the event */
    hx_nmt_state prev_state; /**< the NMT state before it (HX_NMT_STATE_UNKNOWN if none) */
    uint32_t bad_frames;     /**< BAD_FRAME: frames rejected since the last such event */
    uint64_t time_ns;        /**< when it happened: frame time, or the deadline passed */
} hx_hb_event;

/** One 0x1016 entry. */
typedef struct hx_hb_node_config {
    uint8_t node_id;     /**< 1..127 */
    uint16_t timeout_ms; /**< heartbeat consumer time, ms; 0 = no timeout
                              supervision (state and boot-up still reported) */
} hx_hb_node_config;

/** Runs of heartbeats a node record holds between two process() calls. */
#define HX_HB_RUNS 4

/** Heartbeats in one NMT state, each within timeout_ms of the one before. */
typedef struct hx_hb_run {
    hx_nmt_state state;
    uint64_t first_ns; /* frame times; 0 = unknown, process()'s now_ns */
    uint64_t last_ns;
} hx_hb_run;

/** Caller-owned per-node record; read it through the accessors. */
typedef struct hx_hb_node {
    uint8_t node_id;
    uint16_t timeout_ms;
    hx_hb_node_state mon;
    hx_nmt_state nmt;
    uint64_t last_ns;      /* time of the last heartbeat (ACTIVE) */
    uint32_t bad_total;    /* rejected frames since init */
    /* stored by rx(), consumed by process() */
    uint32_t rx_bad;       /* rejected frames not reported yet */
    uint64_t rx_bad_ns;
    bool rx_bootup;        /* a boot-up arrived */
    uint64_t rx_bootup_ns;
    uint8_t rx_runs;       /* heartbeat runs stored, oldest first */
    hx_hb_run rx_run[HX_HB_RUNS];
} hx_hb_node;

typedef struct hx_hb_config {
    uint32_t never_seen_timeout_ms; /**< time after start() a node must be heard
                                         within, ms; 0 = no never-seen check;
                                         default 5000 */
} hx_hb_config;

/** Caller-owned consumer; fields are private. */
typedef struct hx_hb_consumer {
    hx_hb_config cfg;
    hx_hb_node *nodes;
    size_t n_nodes;
    uint64_t start_ns;
    bool running;
} hx_hb_consumer;

/** never_seen_timeout_ms 5000. */
hx_hb_config hx_hb_default_config(void);

/**
 * @brief Set up a stopped consumer over the caller's node array.
 * @param node_cfgs n_nodes 0x1016 entries
 * @param nodes     n_nodes records, owned by the caller for the consumer's life
 * @retval HX_OK     ready; call hx_hb_consumer_start()
 * @retval HX_EINVAL a pointer is NULL, n_nodes is 0, a node-ID is not 1..127
 *                   or appears twice (0x1016 forbids duplicates)
 */
int hx_hb_consumer_init(hx_hb_consumer *hb, const hx_hb_config *cfg,
                        const hx_hb_node_config *node_cfgs, hx_hb_node *nodes,
                        size_t n_nodes);

/**
 * @brief (Re)start monitoring at now_ns: every node goes back to UNSEEN, its
 *        NMT state to unknown, stored frames are dropped, the never-seen
 *        timeouts run from now_ns.  Use it after an NMT reset of all nodes.
 * @retval HX_OK     started
 * @retval HX_EINVAL hb is NULL or not initialised
 */
int hx_hb_consumer_start(hx_hb_consumer *hb, uint64_t now_ns);

/**
 * @brief Store a received frame if it is a heartbeat or boot-up of a
 *        monitored node.  Frames with the node's COB-ID but a DLC other than
 *        1 or a bad state byte (see hx_nmt_state_decode) are counted as
 *        errors, reported by process() and not accepted.
 * @return true when the frame was for this consumer (stored or counted);
 *         false for foreign frames (other COB-IDs, RTR, 29-bit), NULL
 *         pointers
 */
bool hx_hb_consumer_rx(hx_hb_consumer *hb, const hx_can_frame *f);

/**
 * @brief Handle stored frames and deadlines; report the next event.
 * @param ev written when the function returns true
 * @return true when ev holds an event; false when nothing more is to be
 *         reported at now_ns (or hb is not started or a pointer is NULL)
 */
bool hx_hb_consumer_process(hx_hb_consumer *hb, uint64_t now_ns, hx_hb_event *ev);

/**
 * @brief Change one node's heartbeat consumer time (e.g. after configuring
 *        its producer).  An ACTIVE node's deadline moves with it at once.
 * @retval HX_OK     changed
 * @retval HX_EINVAL hb is NULL or node_id is not monitored
 */
int hx_hb_consumer_set_timeout(hx_hb_consumer *hb, uint8_t node_id, uint16_t timeout_ms);

/**
 * @brief Read what is known about a node.
 * @param mon monitoring state; may be NULL
 * @param nmt last NMT state heard (HX_NMT_STATE_UNKNOWN if none); may be NULL
 * @retval HX_OK     written
 * @retval HX_EINVAL hb is NULL or node_id is not monitored
 */
int hx_hb_consumer_node(const hx_hb_consumer *hb, uint8_t node_id,
                        hx_hb_node_state *mon, hx_nmt_state *nmt);

/** @return true when every monitored node is ACTIVE (false for NULL). */
bool hx_hb_consumer_all_active(const hx_hb_consumer *hb);

/** @return a static English name of an event kind. */
const char *hx_hb_event_str(hx_hb_event_kind kind);

#ifdef __cplusplus
}
#endif
#endif
