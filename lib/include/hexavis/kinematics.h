/**
 * @file kinematics.h
 * @brief Geometry, inverse and forward kinematics, Jacobian and statics of
 *        the Hexa robot (paper Section 2, eq. 1; Pierrot 1991, Uchiyama
 *        1994).  docs/kinematics.md has the derivation and the workspace.
 *
 * The machine, seen from above (looking down -Z_O):
 *
 *  - {O}: origin at the centre of the base, on the plane of the motor axes;
 *    Z_O up; X_O towards the middle of the edge A1A2; Y_O = Z_O × X_O.
 *  - Six motors in three pairs on a circle of radius base_radius_mm.  Pair 1
 *    (arms 1, 2) straddles +X_O, pair 2 (arms 3, 4) is centred on azimuth
 *    120°, pair 3 (arms 5, 6) on 240°; numbering runs counter-clockwise,
 *    so A1 is at -δ_b and A2 at +δ_b, with 2 R_b sin δ_b = |A1A2| =
 *    base_pair_spacing_mm.  The two motors of a pair share one axis line,
 *    the edge A1A2: every rotation axis is tangential (horizontal and
 *    perpendicular to its pair's radius).
 *  - Arm i is a crank of length arm_mm from A_i (on the motor axis) to the
 *    elbow B_i.  At θ_i = 0 it is horizontal and points along w_i, the
 *    outward radius of its pair (azimuth arm_azimuth_rad[i]); θ_i > 0
 *    raises it: B_i = A_i + L (cos θ_i w_i + sin θ_i Z_O).  The rotation
 *    axis is u_i = w_i × Z_O, so θ_i is a right-handed angle about u_i.
 *  - A rod of length rod_mm with a ball joint at each end joins B_i to C_i
 *    on the plate.
 *  - {P}: origin at the centre of the plate, on the plane of the C_i; Z_P
 *    up (away from the base); X_P towards the middle of the edge C1C2.
 *    The C_i lie on a circle of radius plate_radius_mm in three close pairs
 *    centred between the base pairs, on azimuths 60°, 180° and 300° of
 *    {P}: (C2, C3), (C4, C5), (C6, C1), each pair plate_pair_spacing_mm
 *    apart.  So the two rods of one motor pair splay apart to two plate
 *    pairs, C1 at -δ_p and C2 at +δ_p with δ_p = 60° - asin(s_p / 2 R_p).
 *    Azimuths with the default geometry (δ_b = 13.9°, δ_p = 45.5°), in
 *    degrees, {O} for A_i and w_i, {P} for C_i:
 *
 *        arm i      1       2       3       4       5       6
 *        A_i     -13.9   +13.9   106.1   133.9   226.1   253.9
 *        w_i        0       0     120     120     240     240
 *        C_i     -45.5   +45.5    74.5   165.5   194.5   285.5
 *
 *    Plate pairs: (C2, C3) about 60°, (C4, C5) about 180°, (C6, C1) about
 *    300°.  Arms 1 and 2 point out along +X_O, parallel, 60 mm apart; their
 *    rods lean apart to C1 and C2 on the ±45.5° rim of the plate.
 *  - The pose x = (X, Y, Z, α, β, γ) (hx_pose) places {P} in {O}:
 *    p_O = R p_P + (X, Y, Z) with R = Rz(α) Ry(β) Rx(γ).  The home pose
 *    (hx_kin_geometry::home) is level and centred, all θ_i equal.
 *
 * Inverse kinematics (eq. 1, θ = H(x)), per arm, with d = C_i - A_i in {O}:
 *
 *     |d - L a(θ)|² = l²,  a(θ) = cos θ w_i + sin θ Z_O
 *  => e cos θ + f sin θ = g,  e = 2 L d·w_i,  f = 2 L d·Z_O,
 *                             g = |d|² + L² - l²
 *  => θ = atan2(f, e) - acos(g / sqrt(e² + f²))
 *
 * The minus sign picks the elbow below the line A_i C_i (tip out, as in a
 * Delta).  |g| > sqrt(e² + f²) means the rod cannot reach the arm's circle
 * (HX_KIN_NO_SOLUTION).
 *
 * Jacobian and statics.  The twist of the plate is t = (v, ω): v the
 * velocity of the plate origin P and ω the angular velocity, both in {O},
 * mm/s and rad/s.  With r̂_i the unit rod vector (C_i - B_i)/l, ρ_i = R c_i
 * (the lever from P to C_i, in {O}) and n_i = dB_i/dθ_i = L (u_i × a(θ_i)),
 * differentiating |C_i - B_i|² = l² gives the inverse Jacobian
 *
 *     θ̇ = J⁻¹ t,   row i of J⁻¹ = [ r̂_iᵀ , (ρ_i × r̂_i)ᵀ ] / (r̂_i · n_i)
 *
 * (units: rad/mm in columns 0-2, rad/rad in columns 3-5), and the Jacobian
 * J = (J⁻¹)⁻¹ maps arm rates to the twist, t = J θ̇.  Statics by virtual
 * work: let w = (f, m) be the wrench the plate exerts ON its surroundings,
 * f in N applied at the plate origin P, m in N·mm about P, both in {O}
 * (to hold a payload of weight G, w = (0, 0, +G, ...)).  The motor torques
 * that produce it (massless, frictionless links), τ_i in N·mm about u_i
 * (positive in the sense of increasing θ_i), satisfy τᵀ δθ = wᵀ (δp, δφ)
 * for every small motion, so
 *
 *     τ = Jᵀ w.
 *
 * Closeness to singularity, in hx_kin_diag.  A serial (inverse)
 * singularity is an arm in line with its rod, r̂_i · n_i = 0: the arm's
 * "transmission" |r̂_i · n̂_i| falls to 0 (and reach_margin with it).  A
 * parallel singularity makes the rod line matrix, rows [r̂_iᵀ,
 * (ρ_i × r̂_i)ᵀ / R_p], singular; inv_cond is its reciprocal 1-norm
 * condition number (R_p = plate_radius_mm makes both halves unitless).
 * The two are kept apart because J⁻¹ is that matrix with row i divided by
 * r̂_i · n_i: when the six arms stretch together every row grows alike and
 * the condition number of J⁻¹ does not notice.  The default machine has
 * inv_cond 0.106 and transmission 0.93 at home; it has a parallel
 * singularity near α = 92° (yaw), far outside its rod cones.
 *
 * The default dimensions (HX_KIN_DEFAULT_*) are a desk-size machine sized
 * for the paper's experiments, since neither the paper nor [15] gives its
 * dimensions: plate radius 60 mm to hold the marker layout of markers.h
 * (40 mm circle) inside the ball joints; arm 100 mm and rod 250 mm, the
 * rod/arm ratio of 2.5 usual for Delta and Hexa designs; base radius
 * 125 mm with the two arms of a pair 60 mm apart; joint stops at -50° (arm
 * on the base frame) and +80°; ball joints of ±35° centred on the home rod
 * direction.  That gives a level-plate z range of 157-280 mm over the
 * centre, home at 220 mm with all θ = 22.7°, ±31.7° of tilt at home, and
 * keeps the 60-pose height sweep (home ± 45 mm) and a 40 mm helix over
 * 60 mm at least 15 mm and 14° inside the limits.  docs/kinematics.md has
 * the figures (tools/hx-workspace prints them).
 */
#ifndef HEXAVIS_KINEMATICS_H
#define HEXAVIS_KINEMATICS_H

#include "hexavis/pose.h"
#include "hexavis/vec.h"

#include <stdbool.h>

#ifdef __cplusplus
extern "C" {
#endif

#define HX_KIN_ARMS 6

/* The default desk-size machine (see above and docs/kinematics.md). */
#define HX_KIN_DEFAULT_BASE_RADIUS_MM 125.0f
#define HX_KIN_DEFAULT_BASE_PAIR_SPACING_MM 60.0f
#define HX_KIN_DEFAULT_PLATE_RADIUS_MM 60.0f
#define HX_KIN_DEFAULT_PLATE_PAIR_SPACING_MM 30.0f
#define HX_KIN_DEFAULT_ARM_MM 100.0f
#define HX_KIN_DEFAULT_ROD_MM 250.0f
#define HX_KIN_DEFAULT_THETA_MIN_DEG -50.0f
#define HX_KIN_DEFAULT_THETA_MAX_DEG 80.0f
#define HX_KIN_DEFAULT_ROD_CONE_DEG 35.0f
#define HX_KIN_DEFAULT_HOME_Z_MM 220.0f

/** The dimensions of one machine.  Lengths in mm, angles in rad. */
typedef struct hx_kin_geometry {
    float base_radius_mm;        /**< R_b = |O A_i|, > 0; default 125 */
    float base_pair_spacing_mm;  /**< |A1A2| = |A3A4| = |A5A6|, [0, 2 R_b); default 60 */
    float plate_radius_mm;       /**< R_p = |P C_i|, > 0; default 60 */
    float plate_pair_spacing_mm; /**< |C2C3| = |C4C5| = |C6C1|, [0, 2 R_p); default 30 */
    float arm_mm;                /**< L = |A_i B_i|, > 0; default 100 */
    float rod_mm;                /**< l = |B_i C_i|, > 0; default 250 */
    /** azimuth of w_i, arm i's direction at θ_i = 0, from X_O about Z_O;
     *  default 0, 0, 120°, 120°, 240°, 240° (tangential axes) */
    float arm_azimuth_rad[HX_KIN_ARMS];
    float theta_min_rad[HX_KIN_ARMS]; /**< lowest θ_i, >= -π; default -50° */
    float theta_max_rad[HX_KIN_ARMS]; /**< highest θ_i, > theta_min, <= π; default 80° */
    /** largest angle between a rod and the axis of either of its ball
     *  sockets, in (0, π]; default 35° */
    float rod_cone_max_rad;
    /** unit axis of the socket at C_i, in {P}; hx_kin_center_sockets() */
    hx_vec3 plate_socket_dir[HX_KIN_ARMS];
    /** unit axis of the socket at B_i in arm i's frame: components along
     *  a(θ_i), n̂(θ_i) = u_i × a(θ_i) and u_i; hx_kin_center_sockets() */
    hx_vec3 arm_socket_dir[HX_KIN_ARMS];
    /** level, centred reference pose; default (0, 0, 220 mm, 0, 0, 0) */
    hx_pose home;
} hx_kin_geometry;

/** Why an arm cannot reach a pose, in the order the checks are made. */
typedef enum hx_kin_reason {
    HX_KIN_OK = 0,
    HX_KIN_NO_SOLUTION = 1, /**< |g| > sqrt(e² + f²): C_i out of the rod's reach */
    HX_KIN_JOINT_LIMIT = 2, /**< θ_i outside [theta_min_rad, theta_max_rad] */
    HX_KIN_ROD_CONE = 3     /**< the rod leaves the cone of one of its sockets */
} hx_kin_reason;

/** One arm's solution and margins. */
typedef struct hx_kin_arm_diag {
    hx_kin_reason reason;
    /** θ_i (rad) before the limit checks; NaN with HX_KIN_NO_SOLUTION */
    float theta_rad;
    /** 1 - |g| / sqrt(e² + f²): 0 with arm and rod in line, < 0 out of reach */
    float reach_margin;
    /** |r̂_i · n̂_i| in [0, 1]: 1 with the rod at right angles to the arm's
     *  motion, 0 at a serial singularity.  The remaining fields are 0 with
     *  HX_KIN_NO_SOLUTION. */
    float transmission;
    /** min(θ - θ_min, θ_max - θ), rad; < 0 past a limit */
    float limit_margin_rad;
    float cone_plate_rad;  /**< angle between the rod and the socket at C_i */
    float cone_arm_rad;    /**< angle between the rod and the socket at B_i */
    /** rod_cone_max_rad - max(cone_plate_rad, cone_arm_rad); < 0 past it */
    float cone_margin_rad;
} hx_kin_arm_diag;

/** What hx_kin_inverse() found, arm by arm. */
typedef struct hx_kin_diag {
    int first_arm;          /**< 0-based index of the first arm that fails, -1 if none */
    hx_kin_reason reason;   /**< that arm's reason, HX_KIN_OK if none */
    unsigned failed_arms;   /**< bit i set when arm i fails */
    hx_kin_arm_diag arm[HX_KIN_ARMS];
    /** 1/κ₁ of the rod line matrix (see above), in [0, 1]: 0 at a parallel
     *  singularity, and when some arm has no solution */
    float inv_cond;
    /** smallest arm transmission: 0 at a serial singularity, and when some
     *  arm has no solution */
    float min_transmission;
} hx_kin_diag;

/** Settings of the forward kinematics (Newton-Raphson). */
typedef struct hx_kin_config {
    int max_iterations;  /**< Newton steps at most, >= 1; default 30 */
    /** every arm's θ residual (the rod-length error divided by r̂·n, i.e.
     *  the arm-angle error it corresponds to) at most this, rad, > 0;
     *  default 1e-5 */
    float theta_tol_rad;
    float step_tol_mm;   /**< and the last translation step at most, mm, > 0; default 1e-3 */
    float step_tol_rad;  /**< and the last Euler-angle steps at most, rad, > 0; default 1e-5 */
} hx_kin_config;

/** What a forward solve did. */
typedef struct hx_kin_fk_result {
    int iterations;      /**< Newton steps taken */
    float residual_rad;  /**< largest θ residual at the returned pose, rad */
    float step_mm;       /**< length of the last translation step, mm */
    float step_rad;      /**< largest last Euler-angle step, rad */
    bool converged;
} hx_kin_fk_result;

/** @brief The default desk-size Hexa (HX_KIN_DEFAULT_*), sockets centred at home. */
hx_kin_geometry hx_kin_default_geometry(void);

/** @brief Settings of hx_kin_forward(): 30 iterations, 1e-5 rad, 1e-3 mm, 1e-5 rad. */
hx_kin_config hx_kin_default_config(void);

/**
 * @brief Validate a geometry.
 * @retval HX_OK         usable
 * @retval HX_EINVAL     g is NULL, or a field is outside the domain stated
 *                       for it (socket axes must be unit to 1e-3)
 * @retval HX_ENONFINITE a field is NaN or infinite
 */
int hx_kin_check_geometry(const hx_kin_geometry *g);

/**
 * @brief Set one geometry setting by the name config files and command lines
 *        use: base_radius_mm, base_pair_spacing_mm, plate_radius_mm,
 *        plate_pair_spacing_mm, arm_mm, rod_mm, rod_cone_deg, theta_min_deg
 *        and theta_max_deg (all six arms), home_z_mm.  Degrees at this edge,
 *        radians inside.  After the last one, call hx_kin_center_sockets()
 *        and hx_kin_check_geometry().
 * @retval HX_OK          the field is set
 * @retval HX_EINVAL      g, key or value is NULL, the key is unknown, or the
 *                        value is not a number
 * @retval HX_ENONFINITE  the value is out of float range, or nan/inf
 */
int hx_kin_geometry_set(hx_kin_geometry *g, const char *key, const char *value);

/**
 * @brief Point every ball socket along its rod at g->home, so that the cone
 *        limit is centred on the home pose.  Call it after changing a
 *        dimension or the home pose (hx_kin_default_geometry() does).
 * @retval HX_OK           socket axes written
 * @retval HX_EINVAL       g is NULL or invalid (sockets aside)
 * @retval HX_ENONFINITE   a field is NaN or infinite
 * @retval HX_EUNREACHABLE some arm has no solution at home
 * On every error g is left unchanged.
 */
int hx_kin_center_sockets(hx_kin_geometry *g);

/**
 * @brief Inverse kinematics, eq. (1): the six arm angles of a plate pose.
 * @param g         a valid geometry
 * @param pose      the plate pose in {O}
 * @param theta_rad receives θ_1..θ_6 in (-π, π] (index 0..5) on HX_OK only
 * @param diag      NULL, or receives every arm's solution and margins,
 *                  the failing arms and the conditioning, whatever the
 *                  return value (HX_OK and HX_EUNREACHABLE)
 * @retval HX_OK           theta_rad written; the pose is within every limit
 * @retval HX_EINVAL       a pointer is NULL or g is invalid
 * @retval HX_ENONFINITE   the pose or g holds a NaN or infinite value
 * @retval HX_EUNREACHABLE some arm has no solution, or its θ or its rod
 *                         angle is past a limit; diag says which and why
 */
int hx_kin_inverse(const hx_kin_geometry *g, const hx_pose *pose,
                   float theta_rad[HX_KIN_ARMS], hx_kin_diag *diag);

/**
 * @brief Forward kinematics: the plate pose of six arm angles, by Newton's
 *        method on the six rod-length equations with their analytic
 *        Jacobian, in the pose coordinates (X, Y, Z, α, β, γ).
 *
 * Converges (quadratically) to the assembly nearest guess; from the
 * previous pose of a trajectory or from home it is the working one.  Arm
 * limits are not checked: θ are measurements here.  A step that would
 * raise the rod-length error is halved, up to 12 times.
 *
 * @param cfg       settings, hx_kin_default_config()
 * @param theta_rad θ_1..θ_6, rad
 * @param guess     starting pose; NULL means g->home
 * @param out       the pose (Euler angles from hx_rot_to_zyx())
 * @param result    NULL, or receives iterations, residual and last step
 * @retval HX_OK          out written; converged: the θ residual at out is
 *                        within theta_tol_rad and the Newton step that
 *                        produced it within both step tolerances
 * @retval HX_EINVAL      a pointer is NULL, g is invalid or a cfg field
 *                        is out of its domain
 * @retval HX_ENONFINITE  θ, guess, g or cfg holds a NaN or infinite value
 * @retval HX_ENOCONVERGE max_iterations passed, or no step reduced the
 *                        error; out holds the last pose accepted
 * @retval HX_EDEGENERATE the constraint Jacobian became singular (a
 *                        parallel singularity); out holds the last pose
 */
int hx_kin_forward(const hx_kin_geometry *g, const hx_kin_config *cfg,
                   const float theta_rad[HX_KIN_ARMS], const hx_pose *guess,
                   hx_pose *out, hx_kin_fk_result *result);

/**
 * @brief The Jacobian at a reachable pose (definitions above).
 * @param jac_inv NULL, or receives J⁻¹ (θ̇ = J⁻¹ (v, ω)), row-major
 * @param jac     NULL, or receives J ((v, ω) = J θ̇), row-major
 * @retval HX_OK           the requested matrices written
 * @retval HX_EINVAL       g, pose or both outputs are NULL, or g is invalid
 * @retval HX_ENONFINITE   the pose or g holds a NaN or infinite value
 * @retval HX_EUNREACHABLE the pose fails hx_kin_inverse()
 * @retval HX_EDEGENERATE  a wanted matrix does not exist there, to float
 *                         precision: J⁻¹ at a serial singularity (an arm in
 *                         line with its rod, r̂_i · n_i = 0), J at a parallel
 *                         one (the rod line matrix singular)
 */
int hx_kin_jacobian(const hx_kin_geometry *g, const hx_pose *pose,
                    float jac_inv[HX_KIN_ARMS][HX_KIN_ARMS],
                    float jac[HX_KIN_ARMS][HX_KIN_ARMS]);

/**
 * @brief hx_kin_inverse(), hx_kin_diag::inv_cond and hx_kin_jacobian() of
 *        one pose in one pass: the arms are solved once, and J comes from
 *        the factorisation that gives inv_cond (for a loop that needs them
 *        every step, such as the simulator's assembly check and plate
 *        load).  Every output may be NULL and is written on HX_OK only.
 * @param theta_rad receives θ_1..θ_6 as from hx_kin_inverse()
 * @param inv_cond  receives hx_kin_diag::inv_cond
 * @param jac_inv   receives J⁻¹ as from hx_kin_jacobian()
 * @param jac       receives J as from hx_kin_jacobian()
 * @retval HX_OK           the requested outputs written
 * @retval HX_EINVAL       g or pose is NULL, or g is invalid
 * @retval HX_ENONFINITE   the pose or g holds a NaN or infinite value
 * @retval HX_EUNREACHABLE the pose fails hx_kin_inverse()
 * @retval HX_EDEGENERATE  as hx_kin_jacobian(): jac_inv wanted at a serial
 *                         singularity, or jac at a parallel one
 */
int hx_kin_inverse_jacobian(const hx_kin_geometry *g, const hx_pose *pose,
                            float theta_rad[HX_KIN_ARMS], float *inv_cond,
                            float jac_inv[HX_KIN_ARMS][HX_KIN_ARMS],
                            float jac[HX_KIN_ARMS][HX_KIN_ARMS]);

/**
 * @brief Motor torques that make the plate exert a wrench: τ = Jᵀ w.
 * @param wrench  (f_x, f_y, f_z) in N at the plate origin, then
 *                (m_x, m_y, m_z) in N·mm about it, in {O}: the wrench the
 *                plate applies to its surroundings
 * @param tau_nmm τ_1..τ_6, N·mm, positive in the sense of increasing θ_i
 * @return as hx_kin_jacobian(), and HX_ENONFINITE for a NaN or infinite
 *         wrench component
 */
int hx_kin_torques(const hx_kin_geometry *g, const hx_pose *pose,
                   const float wrench[HX_KIN_ARMS], float tau_nmm[HX_KIN_ARMS]);

#ifdef __cplusplus
}
#endif
#endif
