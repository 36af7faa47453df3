/*
 * The Box2D half of the arm dynamics (sim/dyn.c), behind a C API so that
 * only sim/dyn_box2d.cpp is C++.  Internal to sim/: sim/dyn.h is the
 * public interface.
 *
 * Each arm lives in its own vertical plane: x along w_i, y along Z_O, so
 * Box2D's counter-clockwise angle is the right-handed angle about
 * u_i = w_i x Z_O, i.e. θ_i itself.  Two bodies per arm are pivoted at the
 * origin on revolute joints to a static ground: the motor rotor (centre of
 * mass on its axis, no gravity) and the arm (centre of mass on the arm,
 * under gravity, end stops as joint limits).  Nothing collides, so the six
 * planes are laid over each other: one world holds the six rotors, another
 * the six arms (the rotors need fewer solver iterations, see
 * dyn_box2d.cpp).  Coulomb friction is each joint's motor held at zero
 * speed with the friction torque as its maximum: Box2D then sticks and
 * slips exactly as dry friction does.  SI units: m, kg, s, rad, N m.
 */
#ifndef HX_SIM_DYN_BOX2D_H
#define HX_SIM_DYN_BOX2D_H

#ifdef __cplusplus
extern "C" {
#endif

typedef struct hx_b2_arm_def {
    float rotor_inertia_kgm2;  /**< about the motor axis, > 0 */
    float arm_mass_kg;         /**< the mass gravity acts on, > 0 */
    float arm_com_m;           /**< its centre of mass along the arm from the pivot */
    /** about the pivot, > arm_mass_kg * arm_com_m^2 */
    float arm_inertia_kgm2;
    float theta_min_rad;       /**< end stops of the arm */
    float theta_max_rad;
    float rotor_coulomb_nm;    /**< dry friction of the motor bearing, >= 0 */
    float arm_coulomb_nm;      /**< dry friction of the arm joint, >= 0 */
} hx_b2_arm_def;

typedef struct hx_b2_arms hx_b2_arms;

/** @return NULL when out of memory */
hx_b2_arms *hx_b2_arms_create(const hx_b2_arm_def *defs, int n_arms, float gravity_mps2,
                              int velocity_iterations, int position_iterations);
void hx_b2_arms_destroy(hx_b2_arms *arms);

/** Put arm i's bodies at these angles (rad) and rates (rad/s). */
void hx_b2_arms_place(hx_b2_arms *arms, int i, float rotor_rad, float rotor_rad_s,
                      float arm_rad, float arm_rad_s);

/** Put arm i at this angle (rad), at rest; its rotor runs on. */
void hx_b2_arms_stop(hx_b2_arms *arms, int i, float arm_rad);

/** Torques (N m) on arm i's rotor and arm for the next step only. */
void hx_b2_arms_torque(hx_b2_arms *arms, int i, float rotor_nm, float arm_nm);

/** Advance every world by h_s seconds. */
void hx_b2_arms_step(hx_b2_arms *arms, float h_s);

void hx_b2_arms_read(const hx_b2_arms *arms, int i, float *rotor_rad, float *rotor_rad_s,
                     float *arm_rad, float *arm_rad_s);

#ifdef __cplusplus
}
#endif
#endif
