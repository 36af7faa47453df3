/* hexa-ctl's trajectory sequencer: see sequencer.h. */
#include "sequencer.h"

#include "hexavis/status.h"

#include <string.h>

#define HELIX_SAMPLES 200

static hx_traj_config traj_config(const ctl_config *cfg)
{
    hx_traj_config t = hx_traj_default_config(&cfg->geom.home);
    t.sweep_half_mm = cfg->sweep_half_mm;
    t.sweep_count = cfg->sweep_count;
    t.helix_radius_mm = cfg->helix_radius_mm;
    t.helix_height_mm = cfg->helix_height_mm;
    t.helix_turns = cfg->helix_turns;
    return t;
}

int ctl_seq_targets(const ctl_config *cfg, const hx_traj_config *traj, int k, hx_pose *out)
{
    switch (cfg->mode) {
    case CTL_MODE_HOLD:
        return HX_EINVAL;
    case CTL_MODE_P2P:
        if (k != 0)
            return HX_EINVAL;
        *out = cfg->target;
        return HX_OK;
    case CTL_MODE_SWEEP:
        return hx_traj_sweep(traj, k, out);
    case CTL_MODE_HELIX:
        if (k < 0 || k > HELIX_SAMPLES)
            return HX_EINVAL;
        return hx_traj_helix(traj, (float)k / (float)HELIX_SAMPLES, out);
    }
    return HX_EINVAL;
}

static void move_to(ctl_seq *s, double t_s, const hx_pose *target, double move_s)
{
    s->from = s->to;
    s->to = *target;
    s->move_s = move_s;
    s->state = CTL_SEQ_MOVE;
    s->t0_s = t_s;
    s->iteration = 0;
    hx_outer_target(&s->outer);
}

int ctl_seq_init(ctl_seq *s, const ctl_config *cfg, const hx_pose *start, bool vision, double t_s)
{
    memset(s, 0, sizeof *s);
    s->cfg = cfg;
    s->traj = traj_config(cfg);
    s->vision = vision;
    int rc = hx_outer_init(&s->outer, &cfg->outer);
    if (rc != HX_OK)
        return rc;
    s->to = *start;
    s->point = -1;
    hx_pose first = *start;
    switch (cfg->mode) {
    case CTL_MODE_HOLD:
        break;
    case CTL_MODE_P2P:
        first = cfg->target;
        break;
    case CTL_MODE_SWEEP:
        s->point = 0;
        rc = hx_traj_sweep(&s->traj, 0, &first);
        break;
    case CTL_MODE_HELIX:
        s->on_helix_start = true;
        rc = hx_traj_helix(&s->traj, 0.0f, &first);
        break;
    }
    move_to(s, t_s, &first, cfg->duration_s);
    return rc;
}

/* The offset c at t: the last update blended in by a quintic. */
static hx_pose offset_at(const ctl_seq *s, double t_s)
{
    hx_pose c = s->off_to;
    hx_traj_p2p(&s->off_from, &s->off_to, s->cfg->outer_correction_s, (float)(t_s - s->off_t0_s), &c);
    return c;
}

static void blend_in(ctl_seq *s, double t_s)
{
    s->off_from = offset_at(s, t_s);
    s->off_to = s->outer.offset;
    s->off_t0_s = t_s;
}

static void target_finished(ctl_seq *s, double t_s)
{
    const ctl_config *c = s->cfg;
    hx_pose next;
    /* The settings were checked when read, so the sweep cannot refuse a
     * point; if it ever did, holding is the safe way to end. */
    if (c->mode == CTL_MODE_SWEEP && s->point + 1 < c->sweep_count &&
        hx_traj_sweep(&s->traj, s->point + 1, &next) == HX_OK) {
        s->point++;
        move_to(s, t_s, &next, c->sweep_move_s);
    } else if (s->on_helix_start) {
        s->on_helix_start = false;
        s->state = CTL_SEQ_HELIX;
        s->t0_s = t_s;
    } else {
        s->state = CTL_SEQ_HOLD;
        s->t0_s = t_s;
    }
}

static double dwell_s(const ctl_seq *s)
{
    if (s->cfg->mode == CTL_MODE_SWEEP)
        return s->cfg->sweep_dwell_s;
    return s->vision ? s->cfg->outer_settle_s : 0.0;
}

void ctl_seq_advance(ctl_seq *s, double t_s, ctl_seq_out *out)
{
    const ctl_config *c = s->cfg;
    double dt = t_s - s->t0_s;
    out->want_measurement = false;
    out->done = false;
    out->desired = s->to;
    switch (s->state) {
    case CTL_SEQ_MOVE:
        if (dt < s->move_s) {
            hx_traj_p2p(&s->from, &s->to, (float)s->move_s, (float)dt, &out->desired);
            break;
        }
        s->state = CTL_SEQ_DWELL;
        s->t0_s = t_s;
        /* fall through */
    case CTL_SEQ_DWELL:
        if (t_s - s->t0_s < dwell_s(s))
            break;
        if (s->vision) {
            s->state = CTL_SEQ_MEASURE;
            out->want_measurement = true;
        } else {
            target_finished(s, t_s);
        }
        break;
    case CTL_SEQ_MEASURE:
        out->want_measurement = true;
        break;
    case CTL_SEQ_WAIT:
        break;
    case CTL_SEQ_CORRECT:
        if (dt >= c->outer_correction_s + c->outer_settle_s) {
            s->state = CTL_SEQ_MEASURE;
            out->want_measurement = true;
        }
        break;
    case CTL_SEQ_HELIX: {
        double u = dt / c->helix_s;
        if (u >= 1.0) {
            hx_traj_helix(&s->traj, 1.0f, &s->to);
            out->desired = s->to;
            s->state = CTL_SEQ_HOLD;
            s->t0_s = t_s;
            break;
        }
        hx_traj_helix(&s->traj, (float)u, &out->desired);
        out->want_measurement = s->vision && !s->helix_pending && !s->helix_blind;
        break;
    }
    case CTL_SEQ_HOLD:
        if (dt >= c->settle_s) {
            s->state = CTL_SEQ_DONE;
            out->done = true;
        }
        break;
    case CTL_SEQ_DONE:
        out->done = true;
        break;
    }
    hx_pose off = offset_at(s, t_s);
    hx_outer_reference_with(&off, &out->desired, &out->reference);
    out->point = s->point;
}

const char *ctl_seq_state_str(ctl_seq_state state)
{
    switch (state) {
    case CTL_SEQ_MOVE: return "move";
    case CTL_SEQ_DWELL: return "dwell";
    case CTL_SEQ_MEASURE: return "measure";
    case CTL_SEQ_WAIT: return "wait";
    case CTL_SEQ_CORRECT: return "correct";
    case CTL_SEQ_HELIX: return "helix";
    case CTL_SEQ_HOLD: return "hold";
    case CTL_SEQ_DONE: return "done";
    }
    return "?";
}

void ctl_seq_submitted(ctl_seq *s)
{
    if (s->state == CTL_SEQ_MEASURE)
        s->state = CTL_SEQ_WAIT;
    else if (s->state == CTL_SEQ_HELIX)
        s->helix_pending = true;
}

bool ctl_seq_measured(ctl_seq *s, double t_s, bool ok, const hx_pose *desired,
                      const hx_pose *measured, ctl_seq_update *up)
{
    memset(up, 0, sizeof *up);
    bool on_helix = s->state == CTL_SEQ_HELIX && s->helix_pending;
    s->helix_pending = false;
    if (!on_helix && s->state != CTL_SEQ_WAIT) {
        hx_outer_reference(&s->outer, desired, &up->reference_after);
        return false;
    }
    if (ok && hx_outer_update(&s->outer, desired, measured, &up->step) == HX_OK)
        blend_in(s, t_s);
    else
        ok = false;
    hx_outer_reference(&s->outer, desired, &up->reference_after);
    if (on_helix)
        return true;
    s->iteration++;
    if (!ok || up->step.converged || up->step.exhausted) {
        target_finished(s, t_s);
    } else {
        s->state = CTL_SEQ_CORRECT;
        s->t0_s = t_s;
    }
    return true;
}

void ctl_seq_no_camera(ctl_seq *s, double t_s)
{
    if (s->state == CTL_SEQ_HELIX)
        s->helix_blind = true;
    else if (s->state == CTL_SEQ_MEASURE)
        target_finished(s, t_s);
}
