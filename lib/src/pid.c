#include "hexavis/pid.h"

#include "hexavis/status.h"

#include <float.h>
#include <math.h>
#include <stddef.h>

static float clampf(float x, float lo, float hi)
{
    return x < lo ? lo : (x > hi ? hi : x);
}

hx_pid_config hx_pid_default_config(void)
{
    hx_pid_config cfg;
    cfg.kp = 1.0f;
    cfg.ki_per_s = 0.0f;
    cfg.kd_s = 0.0f;
    cfg.dt_s = 0.002f;
    cfg.tau_s = 0.004f;
    cfg.output_min = -FLT_MAX;
    cfg.output_max = FLT_MAX;
    cfg.integral_min = -FLT_MAX;
    cfg.integral_max = FLT_MAX;
    cfg.antiwindup = HX_PID_ANTIWINDUP_CONDITIONAL;
    cfg.kt_per_s = 100.0f;
    return cfg;
}

static int check_config(const hx_pid_config *cfg)
{
    const float fields[] = {cfg->kp,           cfg->ki_per_s,     cfg->kd_s,
                            cfg->dt_s,         cfg->tau_s,        cfg->output_min,
                            cfg->output_max,   cfg->integral_min, cfg->integral_max,
                            cfg->kt_per_s};
    for (size_t i = 0; i < sizeof fields / sizeof fields[0]; i++)
        if (!isfinite(fields[i]))
            return HX_ENONFINITE;

    if (cfg->kp < 0.0f || cfg->ki_per_s < 0.0f || cfg->kd_s < 0.0f ||
        cfg->tau_s < 0.0f || cfg->kt_per_s < 0.0f || !(cfg->dt_s > 0.0f))
        return HX_EINVAL;
    if (!(cfg->output_min < cfg->output_max))
        return HX_EINVAL;
    if (cfg->integral_min > 0.0f || cfg->integral_max < 0.0f)
        return HX_EINVAL;
    switch (cfg->antiwindup) {
    case HX_PID_ANTIWINDUP_NONE:
    case HX_PID_ANTIWINDUP_CONDITIONAL:
        break;
    case HX_PID_ANTIWINDUP_BACK_CALC:
        if (!(cfg->kt_per_s > 0.0f))
            return HX_EINVAL;
        break;
    default:
        return HX_EINVAL;
    }
    return HX_OK;
}

int hx_pid_init(hx_pid *pid, const hx_pid_config *cfg)
{
    if (pid == NULL || cfg == NULL)
        return HX_EINVAL;
    int rc = check_config(cfg);
    if (rc != HX_OK)
        return rc;

    float t_plus_h = cfg->tau_s + cfg->dt_s;
    float ki_h = cfg->ki_per_s * cfg->dt_s;
    float d_pole = cfg->tau_s / t_plus_h;
    float d_gain = cfg->kd_s / t_plus_h;
    float bc_gain = cfg->kt_per_s * cfg->dt_s;
    /* A pole that rounds to 1 would turn the filter into an integrator of
     * measurement steps that never forgets them. */
    if (!isfinite(t_plus_h) || !isfinite(ki_h) || !isfinite(d_gain) ||
        !isfinite(bc_gain) || !(d_pole < 1.0f))
        return HX_EINVAL;

    pid->cfg = *cfg;
    pid->ki_h = ki_h;
    pid->d_pole = d_pole;
    pid->d_gain = d_gain;
    pid->bc_gain = bc_gain;
    hx_pid_reset(pid);
    return HX_OK;
}

void hx_pid_reset(hx_pid *pid)
{
    pid->integral = clampf(0.0f, pid->cfg.integral_min, pid->cfg.integral_max);
    pid->derivative = 0.0f;
    pid->last_measurement = 0.0f;
    pid->primed = false;
}

int hx_pid_bumpless(hx_pid *pid, float output, float setpoint,
                    float measurement, float feedforward)
{
    if (pid == NULL)
        return HX_EINVAL;
    if (!isfinite(output) || !isfinite(setpoint) || !isfinite(measurement) ||
        !isfinite(feedforward))
        return HX_ENONFINITE;

    const hx_pid_config *c = &pid->cfg;
    float u = clampf(output, c->output_min, c->output_max);
    float e = setpoint - measurement;
    /* The next step adds Ki h e to I[k-1] and has D = 0, so solve
     * u = Kp e + (I[k-1] + Ki h e) + f for I[k-1]. */
    float i_prev = u - feedforward - c->kp * e - pid->ki_h * e;
    if (!isfinite(i_prev))
        return HX_ENONFINITE;

    pid->integral = clampf(i_prev, c->integral_min, c->integral_max);
    pid->derivative = 0.0f;
    pid->last_measurement = measurement;
    pid->primed = true;
    return HX_OK;
}

/* I[k] from the candidate I' (already within the integral limits), I[k-1]
 * and q = P + D + f; see the header for the three rules. */
static float antiwindup(const hx_pid *pid, float i_cand, float i_prev, float q)
{
    const hx_pid_config *c = &pid->cfg;
    float v = q + i_cand;

    switch (c->antiwindup) {
    case HX_PID_ANTIWINDUP_CONDITIONAL:
        /* Plain comparisons: fmaxf/fminf are library calls on a Cortex-M4. */
        if (v > c->output_max && i_cand > i_prev) {
            float at_limit = c->output_max - q;
            return at_limit > i_prev ? at_limit : i_prev;
        }
        if (v < c->output_min && i_cand < i_prev) {
            float at_limit = c->output_min - q;
            return at_limit < i_prev ? at_limit : i_prev;
        }
        return i_cand;
    case HX_PID_ANTIWINDUP_BACK_CALC: {
        float limit;
        if (v > c->output_max)
            limit = c->output_max;
        else if (v < c->output_min)
            limit = c->output_min;
        else
            return i_cand;
        float i = (i_cand + pid->bc_gain * (limit - q)) / (1.0f + pid->bc_gain);
        return clampf(i, c->integral_min, c->integral_max);
    }
    case HX_PID_ANTIWINDUP_NONE:
    default:
        return i_cand;
    }
}

int hx_pid_step(hx_pid *pid, float setpoint, float measurement,
                float feedforward, float *output)
{
    if (pid == NULL || output == NULL)
        return HX_EINVAL;
    if (!isfinite(setpoint) || !isfinite(measurement) || !isfinite(feedforward))
        return HX_ENONFINITE;

    const hx_pid_config *c = &pid->cfg;
    float e = setpoint - measurement;
    float p = c->kp * e;
    float dy = pid->primed ? measurement - pid->last_measurement : 0.0f;
    float d = pid->d_pole * pid->derivative - pid->d_gain * dy;
    float q = p + d + feedforward;
    float i_raw = pid->integral + pid->ki_h * e;
    float i_cand = clampf(i_raw, c->integral_min, c->integral_max);
    float i = antiwindup(pid, i_cand, pid->integral, q);
    float v = q + i;
    /* Finite inputs can still overflow (a huge error times a gain); commit
     * nothing rather than store an infinity, nor one the integral clamp
     * would turn into its limit. */
    if (!isfinite(v) || !isfinite(i_raw) || !isfinite(d))
        return HX_ENONFINITE;

    pid->integral = i;
    pid->derivative = d;
    pid->last_measurement = measurement;
    pid->primed = true;
    *output = clampf(v, c->output_min, c->output_max);
    return HX_OK;
}
