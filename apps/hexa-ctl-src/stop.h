/*
 * How hexa-ctl ends a run on the drives, decided without a bus: which stop
 * (disable operation after a trajectory done, quick stop otherwise), when
 * the stop is over, which drives did not confirm it; and the errors that a
 * bus-off repeats every cycle, reported once per cause.
 *
 * The stop is kept up (every cycle's RPDO1 carries it) until every drive
 * confirms it or [loop] stop_timeout_ms passes.  A drive confirms it by a
 * TPDO1 showing a state the stop leads to.  While the bus is off nothing is
 * confirmed: the RPDOs cannot reach the drives, which are still running on
 * the last controlword they got, and the stop goes out once the controller
 * is back (restart-ms).  A drive whose TPDO1s stopped (more than two
 * cycles) is not waited for once its stop has gone out in two cycles: it
 * had a SYNC to answer and did not; it is reported as unconfirmed.
 */
#ifndef HEXA_CTL_STOP_H
#define HEXA_CTL_STOP_H

#include "hexavis/co_402.h"

#include <stdbool.h>

typedef enum ctl_stop {
    CTL_STOP_DISABLE = 1, /* disable operation (transition 5): the end of a trajectory */
    CTL_STOP_QUICK        /* quick stop (11): a fault, a signal */
} ctl_stop;

/* The stop for the run's end so far: disable operation only for a
 * trajectory done with no fault and no signal.  Called again while a
 * disable is under way, a fault or signal since turns it into a quick stop;
 * a quick stop stays one. */
ctl_stop ctl_stop_choose(bool done, bool fault, bool signal);

/* Whether a drive in s has taken the stop (Fault counts: it is off). */
bool ctl_stop_confirms(ctl_stop stop, hx_402_state s);

/* One drive as the stop sees it at the end of a cycle. */
typedef struct ctl_stop_drive {
    hx_402_state seen; /* decoded from its last TPDO1 */
    bool gone;         /* no TPDO1 for more than two cycles */
    unsigned sent;     /* cycles in which its RPDO1 with the stop went out */
} ctl_stop_drive;

/*
 * Whether the stop is over (header).  *unconfirmed gets bit i for each
 * drive i not seen in a state that confirms the stop, waited for or not.
 */
bool ctl_stop_settled(ctl_stop stop, bool bus_off, const ctl_stop_drive *drives, int n,
                      unsigned *unconfirmed);

/* Repeated errors, counted by cause (an errno): the first of each is
 * reported, the rest only counted; past CTL_CAUSES_MAX causes, new ones
 * are only counted, in others. */
#define CTL_CAUSES_MAX 8
typedef struct ctl_causes {
    int n;
    int code[CTL_CAUSES_MAX];
    unsigned long count[CTL_CAUSES_MAX];
    unsigned long others; /* of causes beyond CTL_CAUSES_MAX */
} ctl_causes;

/* Count one error; true the first time its cause is met (report it). */
bool ctl_causes_add(ctl_causes *c, int code);

#endif
