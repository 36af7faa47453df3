/**
 * @file pid.h
 * @brief Fixed-step PID for one arm's inner loop: torque from angle error.
 *
 * The arm loop runs at a fixed rate, so dt is a setting, not an argument:
 * hx_pid_init() checks the settings once and precomputes the discrete
 * coefficients, and hx_pid_step() is then a handful of multiply-adds.
 *
 * Discrete form, step k (r setpoint, y measurement, f feed-forward, all
 * given to hx_pid_step(); e = r - y; h = dt_s, Kp = kp, Ki = ki_per_s,
 * Kd = kd_s, T = tau_s, Kt = kt_per_s):
 *
 *     e[k] = r[k] - y[k]
 *     P[k] = Kp e[k]
 *     D[k] = a D[k-1] - g (y[k] - y[k-1]),  a = T / (T + h),  g = Kd / (T + h)
 *     q[k] = P[k] + D[k] + f[k]
 *     I'   = clamp(I[k-1] + Ki h e[k], integral_min, integral_max)
 *     v'   = q[k] + I'
 *     I[k] = anti-windup(I', I[k-1], q[k])           (below)
 *     v[k] = q[k] + I[k]
 *     u[k] = clamp(v[k], output_min, output_max)      -> the output
 *
 * - D is the derivative of the MEASUREMENT (so a setpoint step gives no
 *   derivative kick) through the first-order low-pass Kd s / (T s + 1),
 *   discretised by backward Euler, s = (1 - z^-1) / h.  Its pole a lies in
 *   [0, 1) for every T >= 0, so it never rings; T = 0 is a plain backward
 *   difference.  A measurement step of size S gives
 *   D = -g S a^n, n = 0, 1, ..., and a ramp of slope m settles at -Kd m.
 * - The integrator is backward Euler too: I(z) = Ki h / (1 - z^-1) E(z), so
 *   the current error already acts in the step it is measured.  I is kept in
 *   OUTPUT units (the integral term's contribution), and so are its limits.
 * - Anti-windup, chosen by hx_pid_config::antiwindup:
 *   - NONE: I[k] = I'.  Only the integral clamp bounds windup.
 *   - CONDITIONAL (default): integrate only while that does not push the
 *     output further past a limit.  If v' > output_max and I' > I[k-1],
 *     I[k] = max(I[k-1], output_max - q[k]): the step that reaches the limit
 *     integrates just up to it, later ones not at all.  Mirror image below
 *     output_min.  Otherwise I[k] = I'.  So I never exceeds what holds the
 *     output at the limit, and the output leaves the limit on the first step
 *     in which P + D + f falls (with D and f steady: the error shrinks).
 *   - BACK_CALC: back-calculation (tracking), dI/dt = Ki e + Kt (u - v),
 *     backward Euler, solved exactly (it is implicit in I[k]): if
 *     v' > output_max, I[k] = (I' + c (output_max - q[k])) / (1 + c) with
 *     c = Kt h, so v[k] - output_max = (v' - output_max) / (1 + c); mirror
 *     image below output_min; then clamped to the integral limits.  Stable
 *     for every Kt > 0; a constant error against a limit settles with the
 *     unsaturated output Ki e / Kt beyond it.
 * - The first step after init, reset or bumpless transfer takes
 *   y[k-1] = y[k], so it has no derivative spike.  After init and reset
 *   I = clamp(0) and D = 0.
 * - Inputs are checked before anything is stored: a NaN or infinite
 *   setpoint, measurement or feed-forward (or an overflow inside the step)
 *   returns HX_ENONFINITE with the state unchanged.
 *
 * Gains are non-negative (a reverse-acting loop negates its error by swapping
 * setpoint and measurement), which the anti-windup logic relies on.
 */
#ifndef HEXAVIS_PID_H
#define HEXAVIS_PID_H

#include <stdbool.h>

#ifdef __cplusplus
extern "C" {
#endif

/** How the integrator is kept from winding up while the output is clamped. */
enum hx_pid_antiwindup {
    HX_PID_ANTIWINDUP_NONE = 0,        /**< integral clamp only */
    HX_PID_ANTIWINDUP_CONDITIONAL = 1, /**< stop integrating into a limit */
    HX_PID_ANTIWINDUP_BACK_CALC = 2    /**< back-calculation with kt_per_s */
};

/**
 * PID settings.  "input" is the unit of setpoint and measurement (rad for an
 * arm angle), "output" that of the result (N m for a torque).  Limits at
 * +-FLT_MAX mean "none"; infinities are rejected like every non-finite value.
 */
typedef struct hx_pid_config {
    float kp;           /**< proportional gain, output/input, >= 0; default 1 */
    float ki_per_s;     /**< integral gain, output/(input s), >= 0; default 0 */
    float kd_s;         /**< derivative gain, output s/input, >= 0; default 0 */
    float dt_s;         /**< fixed step, s, > 0; default 0.002 (the 500 Hz inner loop) */
    float tau_s;        /**< derivative low-pass time constant, s, >= 0 (0: no
                             filter); default 0.004 (two steps) */
    float output_min;   /**< output clamp, output units, < output_max;
                             default -FLT_MAX */
    float output_max;   /**< output clamp, output units; default FLT_MAX */
    float integral_min; /**< integral-term clamp, output units, <= 0;
                             default -FLT_MAX */
    float integral_max; /**< integral-term clamp, output units, >= 0;
                             default FLT_MAX */
    enum hx_pid_antiwindup antiwindup; /**< default CONDITIONAL */
    float kt_per_s;     /**< back-calculation tracking gain 1/Tt, 1/s; > 0 when
                             antiwindup is BACK_CALC, else >= 0 and unused.
                             Common choices lie between Ki/Kp and
                             sqrt(Ki/Kd); default 100 */
} hx_pid_config;

/**
 * One controller.  The caller owns it; its fields are set by hx_pid_init()
 * and hx_pid_step() and are readable, but only those calls may write them.
 */
typedef struct hx_pid {
    hx_pid_config cfg;
    float ki_h;         /**< Ki h, output/input */
    float d_pole;       /**< a = T / (T + h) */
    float d_gain;       /**< g = Kd / (T + h), output/input */
    float bc_gain;      /**< c = Kt h */
    float integral;     /**< I[k-1], output units */
    float derivative;   /**< D[k-1], output units */
    float last_measurement; /**< y[k-1], input units; valid when primed */
    bool primed;        /**< last_measurement holds a real sample */
} hx_pid;

/** @brief Settings with the defaults listed in hx_pid_config. */
hx_pid_config hx_pid_default_config(void);

/**
 * @brief Check the settings, precompute the coefficients and reset the state.
 * @param pid the caller's instance; untouched unless HX_OK is returned
 * @param cfg settings, copied into pid
 * @retval HX_OK         pid ready, state as after hx_pid_reset()
 * @retval HX_EINVAL     pid or cfg is NULL; a gain, tau_s or kt_per_s is
 *                       negative; dt_s is not positive; output_min is not
 *                       below output_max; integral_min > 0 or
 *                       integral_max < 0; antiwindup is not one of the enum's
 *                       values; kt_per_s is 0 with BACK_CALC; or a derived
 *                       coefficient overflows (e.g. kd_s / dt_s beyond FLT_MAX,
 *                       tau_s / dt_s beyond 2^24)
 * @retval HX_ENONFINITE a field is NaN or infinite
 */
int hx_pid_init(hx_pid *pid, const hx_pid_config *cfg);

/**
 * @brief Forget the history: I = clamp(0, integral limits), D = 0, and
 *        the next step takes no derivative from the previous measurement.
 * @param pid an instance that passed hx_pid_init()
 */
void hx_pid_reset(hx_pid *pid);

/**
 * @brief Bumpless transfer: set the state so that a step with these inputs
 *        outputs @p output.
 *
 * For handing the arm over from manual control or another controller: pass
 * the torque being applied now and the present setpoint, measurement and
 * feed-forward.  D is zeroed and y[k-1] set to @p measurement, and I[k-1] is
 * chosen so that the next hx_pid_step() with the same inputs returns
 * @p output (clamped to the output limits).  That is exact, up to rounding,
 * when the integral this needs lies within the integral limits; otherwise I
 * is clamped and the first output differs by the excess.
 * @param pid         an instance that passed hx_pid_init()
 * @param output      the output to continue from, output units
 * @param setpoint    input units
 * @param measurement input units
 * @param feedforward output units
 * @retval HX_OK         state set
 * @retval HX_EINVAL     pid is NULL
 * @retval HX_ENONFINITE an argument is NaN or infinite, or finite ones so
 *                       large that the integral they need overflows a
 *                       float; state unchanged
 */
int hx_pid_bumpless(hx_pid *pid, float output, float setpoint,
                    float measurement, float feedforward);

/**
 * @brief One control step (the discrete form above).
 * @param pid         an instance that passed hx_pid_init()
 * @param setpoint    r[k], input units
 * @param measurement y[k], input units
 * @param feedforward f[k], output units, added before the clamp (e.g. the
 *                    gravity or inertia torque of the arm); 0 for none
 * @param output      receives u[k], output units
 * @retval HX_OK         *output written, state advanced
 * @retval HX_EINVAL     pid or output is NULL
 * @retval HX_ENONFINITE an input is NaN or infinite, or the step overflowed;
 *                       state and *output unchanged
 */
int hx_pid_step(hx_pid *pid, float setpoint, float measurement,
                float feedforward, float *output);

#ifdef __cplusplus
}
#endif
#endif
