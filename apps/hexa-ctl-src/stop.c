/* hexa-ctl's stop of the drives: see stop.h. */
#include "stop.h"

ctl_stop ctl_stop_choose(bool done, bool fault, bool signal)
{
    return done && !fault && !signal ? CTL_STOP_DISABLE : CTL_STOP_QUICK;
}

bool ctl_stop_confirms(ctl_stop stop, hx_402_state s)
{
    switch (s) {
    case HX_402_SWITCH_ON_DISABLED:
    case HX_402_READY_TO_SWITCH_ON:
    case HX_402_FAULT:
        return true;
    case HX_402_SWITCHED_ON:
        return stop == CTL_STOP_DISABLE;
    case HX_402_QUICK_STOP_ACTIVE:
        return stop == CTL_STOP_QUICK;
    default:
        return false;
    }
}

bool ctl_stop_settled(ctl_stop stop, bool bus_off, const ctl_stop_drive *drives, int n,
                      unsigned *unconfirmed)
{
    bool settled = !bus_off;
    *unconfirmed = 0;
    for (int i = 0; i < n; i++) {
        if (ctl_stop_confirms(stop, drives[i].seen))
            continue;
        *unconfirmed |= 1u << i;
        if (!(drives[i].gone && drives[i].sent >= 2))
            settled = false;
    }
    return settled;
}

bool ctl_causes_add(ctl_causes *c, int code)
{
    for (int k = 0; k < c->n; k++)
        if (c->code[k] == code) {
            c->count[k]++;
            return false;
        }
    if (c->n == CTL_CAUSES_MAX) {
        c->others++;
        return false;
    }
    c->code[c->n] = code;
    c->count[c->n++] = 1;
    return true;
}
