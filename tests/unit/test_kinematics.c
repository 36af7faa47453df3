/* Hexa kinematics against an independent reference written here in double
 * precision: the geometry is rebuilt from its documented definition, and
 * each arm is solved as the intersection of two circles in the arm's plane
 * (the crank circle about A_i and the section of the rod sphere about C_i)
 * rather than by lib's e cos θ + f sin θ = g. */
#include "hx_test.h"

#include "hexavis/kinematics.h"
#include "hexavis/trajectory.h"
#include "hexavis/prng.h"
#include "hexavis/status.h"

#include <math.h>
#include <string.h>

#define NA HX_KIN_ARMS
#define DEG (M_PI / 180.0)

typedef struct { double v[3]; } dvec;
typedef struct { double m[3][3]; } dmat;

static dvec dv(double x, double y, double z)
{
    dvec r = {{x, y, z}};
    return r;
}
static dvec dadd(dvec a, dvec b) { return dv(a.v[0] + b.v[0], a.v[1] + b.v[1], a.v[2] + b.v[2]); }
static dvec dsub(dvec a, dvec b) { return dv(a.v[0] - b.v[0], a.v[1] - b.v[1], a.v[2] - b.v[2]); }
static dvec dscale(dvec a, double s) { return dv(a.v[0] * s, a.v[1] * s, a.v[2] * s); }
static double ddot(dvec a, dvec b) { return a.v[0] * b.v[0] + a.v[1] * b.v[1] + a.v[2] * b.v[2]; }
static double dnorm(dvec a) { return sqrt(ddot(a, a)); }
static dvec dcross(dvec a, dvec b)
{
    return dv(a.v[1] * b.v[2] - a.v[2] * b.v[1], a.v[2] * b.v[0] - a.v[0] * b.v[2],
              a.v[0] * b.v[1] - a.v[1] * b.v[0]);
}
static dvec dmatvec(dmat R, dvec p)
{
    dvec r;
    for (int i = 0; i < 3; i++)
        r.v[i] = R.m[i][0] * p.v[0] + R.m[i][1] * p.v[1] + R.m[i][2] * p.v[2];
    return r;
}
static dmat dmul(dmat a, dmat b)
{
    dmat r;
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            r.m[i][j] = a.m[i][0] * b.m[0][j] + a.m[i][1] * b.m[1][j] + a.m[i][2] * b.m[2][j];
    return r;
}
/* Rotation by |w| about w (Rodrigues). */
static dmat drotvec(dvec w)
{
    double t = dnorm(w);
    dmat r = {{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}};
    if (t == 0.0)
        return r;
    dvec k = dscale(w, 1.0 / t);
    double c = cos(t), s = sin(t), v = 1.0 - c;
    double x = k.v[0], y = k.v[1], z = k.v[2];
    dmat m = {{{c + x * x * v, x * y * v - z * s, x * z * v + y * s},
               {y * x * v + z * s, c + y * y * v, y * z * v - x * s},
               {z * x * v - y * s, z * y * v + x * s, c + z * z * v}}};
    return m;
}
/* Rz(a) Ry(b) Rx(g) from three elementary rotations. */
static dmat dzyx(double a, double b, double g)
{
    return dmul(dmul(drotvec(dv(0, 0, a)), drotvec(dv(0, b, 0))), drotvec(dv(g, 0, 0)));
}

/* The reference solution of one pose. */
typedef struct ref_arm {
    int solved;      /* the two circles meet */
    double gap;      /* mm from the nearest tangency of the circles, < 0 apart */
    double theta;    /* rad */
    dvec b, c, rod;  /* B_i, C_i, unit rod C - B */
    dvec tip_vel;    /* dB/dθ */
    double cone_plate, cone_arm;
} ref_arm;

typedef struct ref_geom {
    dvec a[NA], w[NA], u[NA], c[NA];
} ref_geom;

static ref_geom ref_setup(const hx_kin_geometry *g)
{
    ref_geom r;
    double hb = asin(g->base_pair_spacing_mm / (2.0 * g->base_radius_mm));
    double hp = M_PI / 3.0 - asin(g->plate_pair_spacing_mm / (2.0 * g->plate_radius_mm));
    for (int i = 0; i < NA; i++) {
        double centre = (2.0 * M_PI / 3.0) * (i / 2), sgn = (i & 1) ? 1.0 : -1.0;
        double ab = centre + sgn * hb, ap = centre + sgn * hp, aw = g->arm_azimuth_rad[i];
        r.a[i] = dv(g->base_radius_mm * cos(ab), g->base_radius_mm * sin(ab), 0);
        r.c[i] = dv(g->plate_radius_mm * cos(ap), g->plate_radius_mm * sin(ap), 0);
        r.w[i] = dv(cos(aw), sin(aw), 0);
        r.u[i] = dcross(r.w[i], dv(0, 0, 1));
    }
    return r;
}

static double dangle(dvec a, dvec b)
{
    return atan2(dnorm(dcross(a, b)), ddot(a, b)) ;
}

static void ref_solve(const hx_kin_geometry *g, const ref_geom *rg, dmat R, dvec p, ref_arm out[NA])
{
    double L = g->arm_mm, l = g->rod_mm;
    dvec z = dv(0, 0, 1);
    for (int i = 0; i < NA; i++) {
        ref_arm *o = &out[i];
        memset(o, 0, sizeof *o);
        o->c = dadd(p, dmatvec(R, rg->c[i]));
        dvec d = dsub(o->c, rg->a[i]);
        double off = ddot(d, rg->u[i]), h = ddot(d, rg->w[i]), v = d.v[2];
        double rho2 = l * l - off * off, D = sqrt(h * h + v * v);
        o->gap = -INFINITY;
        if (rho2 <= 0.0)
            continue;
        double rho = sqrt(rho2);
        o->gap = fmin(L + rho - D, D - fabs(L - rho));
        if (o->gap < 0.0)
            continue;
        double along = (L * L - rho2 + D * D) / (2.0 * D);
        double up = sqrt(fmax(L * L - along * along, 0.0));
        /* The elbow on the right of the way from A to C (below it). */
        double bh = along * h / D + up * v / D, bv = along * v / D - up * h / D;
        o->solved = 1;
        o->theta = atan2(bv, bh);
        dvec ad = dadd(dscale(rg->w[i], cos(o->theta)), dscale(z, sin(o->theta)));
        dvec an = dadd(dscale(rg->w[i], -sin(o->theta)), dscale(z, cos(o->theta)));
        o->b = dadd(rg->a[i], dscale(ad, L));
        dvec r = dsub(o->c, o->b);
        o->rod = dscale(r, 1.0 / dnorm(r));
        o->tip_vel = dscale(an, L);
        hx_vec3 sp = g->plate_socket_dir[i], sa = g->arm_socket_dir[i];
        dvec spo = dmatvec(R, dv(sp.x, sp.y, sp.z));
        dvec sao = dadd(dadd(dscale(ad, sa.x), dscale(an, sa.y)), dscale(rg->u[i], sa.z));
        o->cone_plate = dangle(o->rod, spo);
        o->cone_arm = dangle(o->rod, sao);
    }
}

/* The reason the reference gives an arm, or -1 when a check is within eps
 * of its limit (the float solver may then decide either way). */
static int ref_reason(const hx_kin_geometry *g, const ref_arm *a, int i, double eps)
{
    if (fabs(a->gap) < eps)
        return -1;
    if (!a->solved)
        return HX_KIN_NO_SOLUTION;
    double lim = fmin(a->theta - g->theta_min_rad[i], g->theta_max_rad[i] - a->theta);
    double cone = g->rod_cone_max_rad - fmax(a->cone_plate, a->cone_arm);
    if (fabs(lim) < eps || fabs(cone) < eps)
        return -1;
    if (lim < 0.0)
        return HX_KIN_JOINT_LIMIT;
    if (cone < 0.0)
        return HX_KIN_ROD_CONE;
    return HX_KIN_OK;
}

static hx_pose mkpose(double x, double y, double z, double a, double b, double c)
{
    hx_pose p = {(float)x, (float)y, (float)z, (float)a, (float)b, (float)c};
    return p;
}

static void pose_to_ref(const hx_pose *p, dmat *R, dvec *t)
{
    *R = dzyx(p->alpha_rad, p->beta_rad, p->gamma_rad);
    *t = dv(p->x_mm, p->y_mm, p->z_mm);
}

/* A random pose in a box around home that the float solver accepts. */
static hx_pose random_pose(hx_prng *rng, const hx_kin_geometry *g, double xy, double dz,
                           double ang)
{
    return mkpose(hx_prng_range(rng, (float)-xy, (float)xy),
                  hx_prng_range(rng, (float)-xy, (float)xy),
                  g->home.z_mm + hx_prng_range(rng, (float)-dz, (float)dz),
                  hx_prng_range(rng, (float)-ang, (float)ang),
                  hx_prng_range(rng, (float)-ang, (float)ang),
                  hx_prng_range(rng, (float)-ang, (float)ang));
}

/* The next pose of the ±80 mm, ±50 mm, ±12° box that IK reaches, and its
 * angles.  Most of the box is reachable: a broken solver fails the bound on
 * tries rather than spinning. */
static hx_pose reachable_pose(hx_prng *rng, const hx_kin_geometry *g, int *tries, float th[NA])
{
    for (;;) {
        assert_true(++*tries < 2000);
        hx_pose p = random_pose(rng, g, 80.0, 50.0, 12.0 * DEG);
        if (hx_kin_inverse(g, &p, th, NULL) == HX_OK)
            return p;
    }
}

static void default_geometry_is_valid(void **state)
{
    (void)state;
    hx_kin_geometry g = hx_kin_default_geometry();
    assert_int_equal(hx_kin_check_geometry(&g), HX_OK);
    /* The sockets point along the home rods (angle 0 at home). */
    ref_geom rg = ref_setup(&g);
    ref_arm ra[NA];
    dmat R;
    dvec p;
    pose_to_ref(&g.home, &R, &p);
    ref_solve(&g, &rg, R, p, ra);
    for (int i = 0; i < NA; i++) {
        assert_true(ra[i].solved);
        hx_assert_near(ra[i].cone_plate, 0.0, 1e-5);
        hx_assert_near(ra[i].cone_arm, 0.0, 1e-5);
    }
    /* Moving home and re-centring points the sockets along the new home
     * rods; an unreachable home leaves the geometry as it was. */
    hx_kin_geometry moved = g;
    moved.home.z_mm += 30.0f;
    moved.home.alpha_rad = 0.2f;
    assert_int_equal(hx_kin_center_sockets(&moved), HX_OK);
    pose_to_ref(&moved.home, &R, &p);
    ref_solve(&moved, &rg, R, p, ra);
    for (int i = 0; i < NA; i++) {
        hx_assert_near(ra[i].cone_plate, 0.0, 1e-5);
        hx_assert_near(ra[i].cone_arm, 0.0, 1e-5);
    }
    hx_kin_geometry far = moved, before = moved;
    far.home.z_mm = 1000.0f;
    before.home.z_mm = 1000.0f;
    assert_int_equal(hx_kin_center_sockets(&far), HX_EUNREACHABLE);
    assert_memory_equal(&far, &before, sizeof far);
    assert_int_equal(hx_kin_center_sockets(NULL), HX_EINVAL);

    hx_kin_geometry bad = g;
    bad.rod_mm = -1.0f;
    assert_int_equal(hx_kin_check_geometry(&bad), HX_EINVAL);
    bad = g;
    bad.base_pair_spacing_mm = 2.0f * g.base_radius_mm;
    assert_int_equal(hx_kin_check_geometry(&bad), HX_EINVAL);
    bad = g;
    bad.theta_max_rad[3] = bad.theta_min_rad[3];
    assert_int_equal(hx_kin_check_geometry(&bad), HX_EINVAL);
    bad = g;
    bad.plate_socket_dir[2].x += 0.1f;
    assert_int_equal(hx_kin_check_geometry(&bad), HX_EINVAL);
    bad = g;
    bad.rod_cone_max_rad = 3.2f; /* (0, π] */
    assert_int_equal(hx_kin_check_geometry(&bad), HX_EINVAL);
    bad.rod_cone_max_rad = 3.14159f;
    assert_int_equal(hx_kin_check_geometry(&bad), HX_OK);
    bad = g;
    bad.arm_mm = NAN;
    assert_int_equal(hx_kin_check_geometry(&bad), HX_ENONFINITE);
    assert_int_equal(hx_kin_check_geometry(NULL), HX_EINVAL);
}

/* At the level centred pose the six arms are alike, so θ is that of arm 1
 * in its own plane (y = -R_b sin δ_b): B = (x_A + L cos θ, y_A, L sin θ)
 * must be l from C = (R_p cos δ_p, -R_p sin δ_p, z).  Worked in closed
 * form here: with the in-plane offset (h, v) = (x_C - x_A, z) and the
 * out-of-plane one y_C - y_A, 2 L (h cos θ + v sin θ) = h² + v² + L² - l²
 * + (y_C - y_A)², solved by the tangent half-angle substitution. */
static void home_pose_by_hand(void **state)
{
    (void)state;
    hx_kin_geometry g = hx_kin_default_geometry();
    double L = g.arm_mm, l = g.rod_mm;
    double db = asin(g.base_pair_spacing_mm / (2.0 * g.base_radius_mm));
    double dp = M_PI / 3.0 - asin(g.plate_pair_spacing_mm / (2.0 * g.plate_radius_mm));
    double xa = g.base_radius_mm * cos(db), ya = -g.base_radius_mm * sin(db);
    double xc = g.plate_radius_mm * cos(dp), yc = -g.plate_radius_mm * sin(dp);
    double h = xc - xa, v = g.home.z_mm, oy = yc - ya;
    double k = (h * h + v * v + L * L - l * l + oy * oy) / (2.0 * L);
    /* h cos θ + v sin θ = k; t = tan(θ/2): (k + h) t² - 2 v t + (k - h) = 0,
     * the root that puts the elbow outwards is the smaller one. */
    double qa = k + h, qb = -2.0 * v, qc = k - h;
    double t = (-qb - sqrt(qb * qb - 4.0 * qa * qc)) / (2.0 * qa);
    double expect = 2.0 * atan(t);

    float th[NA];
    hx_kin_diag d;
    assert_int_equal(hx_kin_inverse(&g, &g.home, th, &d), HX_OK);
    for (int i = 0; i < NA; i++)
        hx_assert_near(th[i], expect, 2e-6);
    assert_int_equal(d.first_arm, -1);
    assert_int_equal(d.failed_arms, 0);
    assert_true(d.inv_cond > 0.05f && d.inv_cond <= 1.0f);

    /* Horizontal arms: the home height for θ = 0 is where the rod spans
     * from B = (x_A + L, y_A, 0) to C, z = sqrt(l² - (x_C - x_A - L)² - oy²). */
    hx_pose flat = mkpose(0, 0, sqrt(l * l - (h - L) * (h - L) - oy * oy), 0, 0, 0);
    hx_kin_geometry wide = g;
    for (int i = 0; i < NA; i++)
        wide.theta_min_rad[i] = -3.0f;
    wide.rod_cone_max_rad = 3.0f;
    assert_int_equal(hx_kin_inverse(&wide, &flat, th, NULL), HX_OK);
    for (int i = 0; i < NA; i++)
        hx_assert_near(th[i], 0.0, 2e-6);
}

/* lib's θ against the reference over random poses, reachable or not, and
 * the reasons as well.  Float θ: the pose is known to about 1e-5 mm (a
 * float ulp at 200 mm), which moves θ by that over the ~50 mm lever of an
 * arm, well under 2e-6 rad except near the serial singularity. */
static void inverse_matches_reference(void **state)
{
    (void)state;
    hx_kin_geometry g = hx_kin_default_geometry();
    ref_geom rg = ref_setup(&g);
    hx_prng rng;
    hx_prng_seed(&rng, 11);
    int seen[4] = {0, 0, 0, 0};
    for (int n = 0; n < 4000; n++) {
        hx_pose p = random_pose(&rng, &g, 150.0, 110.0, 40.0 * DEG);
        dmat R;
        dvec t;
        pose_to_ref(&p, &R, &t);
        ref_arm ra[NA];
        ref_solve(&g, &rg, R, t, ra);
        float th[NA];
        hx_kin_diag d;
        int rc = hx_kin_inverse(&g, &p, th, &d);
        int first = -1, ambiguous = 0;
        unsigned mask = 0;
        for (int i = 0; i < NA; i++) {
            int why = ref_reason(&g, &ra[i], i, 1e-4);
            if (why < 0) {
                ambiguous = 1;
                continue;
            }
            if (why != HX_KIN_NO_SOLUTION && ra[i].solved &&
                fabs(ddot(ra[i].rod, dscale(ra[i].tip_vel, 1.0 / g.arm_mm))) > 0.05) {
                hx_assert_near(d.arm[i].theta_rad, ra[i].theta, 1e-5);
                hx_assert_near(d.arm[i].cone_plate_rad, ra[i].cone_plate, 1e-4);
                hx_assert_near(d.arm[i].cone_arm_rad, ra[i].cone_arm, 1e-4);
            }
            if (why != HX_KIN_OK) {
                mask |= 1u << i;
                if (first < 0)
                    first = i;
            }
            assert_int_equal(d.arm[i].reason, why);
            seen[why]++;
        }
        if (ambiguous)
            continue;
        assert_int_equal(d.failed_arms, mask);
        assert_int_equal(d.first_arm, first);
        assert_int_equal(rc, mask ? HX_EUNREACHABLE : HX_OK);
        if (rc == HX_OK)
            for (int i = 0; i < NA; i++)
                hx_assert_near(th[i], ra[i].theta, 1e-5);
    }
    /* The box is wide enough to meet every kind of limit. */
    for (int k = 0; k < 4; k++)
        assert_true(seen[k] > 100);
}

static void unreachable_poses_say_why(void **state)
{
    (void)state;
    hx_kin_geometry g = hx_kin_default_geometry();
    float th[NA] = {7, 7, 7, 7, 7, 7};
    hx_kin_diag d;

    /* Too high: every |C_i - A_i| exceeds L + l, no arm can reach. */
    hx_pose high = mkpose(0, 0, g.arm_mm + g.rod_mm + 1.0, 0, 0, 0);
    assert_int_equal(hx_kin_inverse(&g, &high, th, &d), HX_EUNREACHABLE);
    assert_int_equal(d.first_arm, 0);
    assert_int_equal(d.reason, HX_KIN_NO_SOLUTION);
    assert_int_equal(d.failed_arms, 0x3f);
    for (int i = 0; i < NA; i++) {
        assert_true(isnan(d.arm[i].theta_rad));
        assert_true(d.arm[i].reach_margin < 0.0f);
        hx_assert_near(th[i], 7.0, 0.0); /* untouched */
    }
    assert_true(d.inv_cond == 0.0f);

    /* Too far sideways along +X at the home height: C1, C2 are over the
     * arms of pair 1, but the far arms (pairs 2 and 3, A at x < 0) are more
     * than L + l = 350 mm from C once X > 350 + 62.5 - 60 cos(48.5°). */
    hx_pose side = mkpose(400.0, 0, g.home.z_mm, 0, 0, 0);
    assert_int_equal(hx_kin_inverse(&g, &side, th, &d), HX_EUNREACHABLE);
    for (int i = 2; i < NA; i++)
        assert_int_equal(d.arm[i].reason, HX_KIN_NO_SOLUTION);
    assert_true(d.failed_arms & 0x3c);

    /* Too tilted: 45° about X_O at home turns the plate's sockets by 45°
     * while the rods, hinged on the arms, follow by less, so a rod leaves a
     * 35° cone before any arm is out of reach or past a limit (checked by
     * the reference). */
    hx_pose tilt = g.home;
    tilt.gamma_rad = (float)(45.0 * DEG);
    ref_geom rg = ref_setup(&g);
    ref_arm ra[NA];
    dmat R;
    dvec t;
    pose_to_ref(&tilt, &R, &t);
    ref_solve(&g, &rg, R, t, ra);
    assert_int_equal(hx_kin_inverse(&g, &tilt, th, &d), HX_EUNREACHABLE);
    assert_int_equal(d.reason, HX_KIN_ROD_CONE);
    for (int i = 0; i < NA; i++) {
        assert_true(ra[i].solved);
        assert_int_equal(d.arm[i].reason, ref_reason(&g, &ra[i], i, 1e-4));
        if (d.arm[i].reason == HX_KIN_ROD_CONE)
            assert_true(d.arm[i].cone_margin_rad < 0.0f);
    }

    /* A joint limit below the home angle: every arm fails on it. */
    hx_kin_geometry low = g;
    float home_th[NA];
    assert_int_equal(hx_kin_inverse(&g, &g.home, home_th, NULL), HX_OK);
    for (int i = 0; i < NA; i++)
        low.theta_max_rad[i] = home_th[i] - 0.01f;
    assert_int_equal(hx_kin_inverse(&low, &g.home, th, &d), HX_EUNREACHABLE);
    assert_int_equal(d.first_arm, 0);
    assert_int_equal(d.reason, HX_KIN_JOINT_LIMIT);
    assert_int_equal(d.failed_arms, 0x3f);
    hx_assert_near(d.arm[4].limit_margin_rad, -0.01, 1e-6);

    /* Bad input. */
    hx_pose nan_pose = g.home;
    nan_pose.beta_rad = NAN;
    assert_int_equal(hx_kin_inverse(&g, &nan_pose, th, NULL), HX_ENONFINITE);
    assert_int_equal(hx_kin_inverse(&g, NULL, th, NULL), HX_EINVAL);
    assert_int_equal(hx_kin_inverse(NULL, &g.home, th, NULL), HX_EINVAL);
    assert_int_equal(hx_kin_inverse(&g, &g.home, NULL, NULL), HX_EINVAL);
}

/* Serial singularity: approaching the stretched-arm height z* with the
 * limits opened, the arms line up with their rods, so the transmission
 * goes to 0; above z* there is no solution.  By hand: C_i - A_i has the
 * horizontal part (h, o) along (w_i, u_i), fixed for a level centred
 * plate; the arm plane holds A_i, B_i and the foot of C_i, at
 * sqrt(l² - o²) from B_i when the rod is in line with the arm, so
 * z*² = (L + sqrt(l² - o²))² - h². */
static void transmission_falls_at_serial_singularity(void **state)
{
    (void)state;
    hx_kin_geometry g = hx_kin_default_geometry();
    for (int i = 0; i < NA; i++) {
        g.theta_min_rad[i] = -3.1f;
        g.theta_max_rad[i] = 3.1f;
    }
    g.rod_cone_max_rad = 3.1f;
    ref_geom rg = ref_setup(&g);
    dvec dxy = dsub(rg.c[0], rg.a[0]);
    double h = ddot(dxy, rg.w[0]), o = ddot(dxy, rg.u[0]);
    double reach = g.arm_mm + sqrt(g.rod_mm * g.rod_mm - o * o);
    double zs = sqrt(reach * reach - h * h);
    float th[NA];
    hx_kin_diag d;
    float prev = 2.0f;
    for (int k = 0; k < 4; k++) {
        static const double below[4] = {60.0, 10.0, 1.0, 0.02};
        hx_pose p = mkpose(0, 0, zs - below[k], 0, 0, 0);
        assert_int_equal(hx_kin_inverse(&g, &p, th, &d), HX_OK);
        assert_true(d.min_transmission < prev);
        prev = d.min_transmission;
    }
    assert_true(d.min_transmission < 0.03f);
    for (int i = 0; i < NA; i++)
        assert_true(d.arm[i].reach_margin < 1e-3f);
    hx_pose over = mkpose(0, 0, zs + 0.02, 0, 0, 0);
    assert_int_equal(hx_kin_inverse(&g, &over, th, &d), HX_EUNREACHABLE);
    assert_int_equal(d.reason, HX_KIN_NO_SOLUTION);
    assert_int_equal(d.failed_arms, 0x3f);
    /* kinematics.h: both measures are 0 when an arm has no solution */
    hx_assert_near(d.min_transmission, 0.0, 0.0);
    hx_assert_near(d.inv_cond, 0.0, 0.0);
}

/* Determinant, in double, of the reference rod line matrix
 * [r̂ᵀ, (ρ × r̂)ᵀ] at a pose (Gaussian elimination with pivoting). */
static double ref_line_det(const hx_kin_geometry *g, const ref_geom *rg, const hx_pose *p)
{
    dmat R;
    dvec t;
    pose_to_ref(p, &R, &t);
    ref_arm ra[NA];
    ref_solve(g, rg, R, t, ra);
    double m[NA][NA], det = 1.0;
    for (int i = 0; i < NA; i++) {
        assert_true(ra[i].solved);
        dvec lev = dsub(ra[i].c, t), mo = dcross(lev, ra[i].rod);
        for (int k = 0; k < 3; k++) {
            m[i][k] = ra[i].rod.v[k];
            m[i][k + 3] = mo.v[k] / g->plate_radius_mm;
        }
    }
    for (int k = 0; k < NA; k++) {
        int piv = k;
        for (int r = k + 1; r < NA; r++)
            if (fabs(m[r][k]) > fabs(m[piv][k]))
                piv = r;
        if (piv != k) {
            for (int c = 0; c < NA; c++) {
                double x = m[k][c];
                m[k][c] = m[piv][c];
                m[piv][c] = x;
            }
            det = -det;
        }
        det *= m[k][k];
        for (int r = k + 1; r < NA; r++) {
            double f = m[r][k] / m[k][k];
            for (int c = k; c < NA; c++)
                m[r][c] -= f * m[k][c];
        }
    }
    return det;
}

/* Parallel singularity: turning the plate about Z at home, the rods'
 * lines become linearly dependent near α = 90° (as for the Gough-Stewart
 * platform's yaw singularity).  Located here by bisection on the sign of
 * the reference determinant; lib's 1/cond must vanish there and only
 * there, while the transmissions stay high. */
static void conditioning_falls_at_parallel_singularity(void **state)
{
    (void)state;
    hx_kin_geometry g = hx_kin_default_geometry();
    for (int i = 0; i < NA; i++) {
        g.theta_min_rad[i] = -3.1f;
        g.theta_max_rad[i] = 3.1f;
    }
    g.rod_cone_max_rad = 3.1f;
    ref_geom rg = ref_setup(&g);
    hx_pose p = g.home;
    double lo = 60.0 * DEG, hi = 120.0 * DEG;
    p.alpha_rad = (float)lo;
    double dlo = ref_line_det(&g, &rg, &p);
    p.alpha_rad = (float)hi;
    assert_true(dlo * ref_line_det(&g, &rg, &p) < 0.0);
    for (int k = 0; k < 40; k++) {
        double mid = 0.5 * (lo + hi);
        p.alpha_rad = (float)mid;
        if (ref_line_det(&g, &rg, &p) * dlo > 0.0)
            lo = mid;
        else
            hi = mid;
    }
    float th[NA];
    hx_kin_diag d;
    p.alpha_rad = (float)(0.5 * (lo + hi));
    assert_int_equal(hx_kin_inverse(&g, &p, th, &d), HX_OK);
    assert_true(d.inv_cond < 1e-3f);
    assert_true(d.min_transmission > 0.5f);
    /* the pose is the singular one to float precision (the bisection's
     * last step): the rod line matrix is singular to float, so J does not
     * exist there, while J⁻¹ does */
    float ji[NA][NA], j[NA][NA], ic;
    assert_int_equal(hx_kin_jacobian(&g, &p, ji, j), HX_EDEGENERATE);
    assert_int_equal(hx_kin_jacobian(&g, &p, ji, NULL), HX_OK);
    assert_int_equal(hx_kin_inverse_jacobian(&g, &p, th, &ic, NULL, NULL), HX_OK);
    assert_true(ic < 1e-3f);
    assert_int_equal(hx_kin_inverse_jacobian(&g, &p, th, &ic, NULL, j), HX_EDEGENERATE);
    p.alpha_rad = (float)(0.5 * (lo + hi) - 20.0 * DEG);
    assert_int_equal(hx_kin_inverse(&g, &p, th, &d), HX_OK);
    assert_true(d.inv_cond > 0.03f);
    assert_int_equal(hx_kin_inverse_jacobian(&g, &p, th, &ic, NULL, j), HX_OK);
    assert_true(ic > 0.03f);
    assert_int_equal(hx_kin_inverse(&g, &g.home, th, &d), HX_OK);
    assert_true(d.inv_cond > 0.05f);
}

/* A machine built so that at one pose every rod is vertical, a parallel
 * singularity by construction.  By hand: the level centred plate has
 * ρ_i = c_i and r̂_i = Z_O, so row i of the rod line matrix is
 * [0, 0, 1, c_iy / R_p, -c_ix / R_p, 0]: columns 0, 1 and 5 vanish (no rod
 * resists a sideways push or a turn about Z), rank 3.  J⁻¹ and the forward
 * solve's Jacobian in (X, Y, Z, α, β, γ) have the same rows, rescaled and
 * (at a level pose ω = (γ̇, β̇, α̇)) with the last three columns reordered,
 * so the same zero columns.  The arms stay far from a serial
 * singularity: n_i = L (u_i × a) and (u_i × a)·Z_O = cos θ, so the
 * transmission is cos θ* = 0.5.
 * The dimensions: A_1 = (R_b cos δ_b, -R_b sin δ_b, 0) with the default
 * base; at θ* = 60° the elbow is B_1 = A_1 + L (cos θ*, 0, sin θ*), and
 * C_1 must lie straight above it: R_p = hypot(x_B, y_B), δ_p =
 * atan2(-y_B, x_B), and δ_p = 60° - asin(s_p / 2 R_p) gives s_p.  The
 * 120° symmetry of the layout does the same for the other pairs.  In float
 * the rods lean by ~1e-7, well inside lu_factor's 1e-6 pivot threshold:
 * every call that needs J or solves with J⁻¹ must report HX_EDEGENERATE,
 * not a huge answer. */
static void vertical_rods_are_singular(void **state)
{
    (void)state;
    hx_kin_geometry g = hx_kin_default_geometry();
    const double theta = 60.0 * DEG, L = g.arm_mm, Rb = g.base_radius_mm;
    const double db = asin(g.base_pair_spacing_mm / (2.0 * Rb));
    const double xb = Rb * cos(db) + L * cos(theta), yb = -Rb * sin(db);
    const double rp = hypot(xb, yb), dp = atan2(-yb, xb);
    g.plate_radius_mm = (float)rp;
    g.plate_pair_spacing_mm = (float)(2.0 * rp * sin(60.0 * DEG - dp));
    g.home = mkpose(0, 0, L * sin(theta) + g.rod_mm, 0, 0, 0);
    assert_int_equal(hx_kin_center_sockets(&g), HX_OK);
    assert_int_equal(hx_kin_check_geometry(&g), HX_OK);

    float th[NA];
    hx_kin_diag d;
    assert_int_equal(hx_kin_inverse(&g, &g.home, th, &d), HX_OK);
    for (int i = 0; i < NA; i++) {
        hx_assert_near(th[i], theta, 1e-5);
        hx_assert_near(d.arm[i].transmission, 0.5, 1e-5);
    }
    hx_assert_near(d.inv_cond, 0.0, 0.0);

    float ji[NA][NA], j[NA][NA], ic = 7.0f;
    assert_int_equal(hx_kin_jacobian(&g, &g.home, NULL, j), HX_EDEGENERATE);
    assert_int_equal(hx_kin_jacobian(&g, &g.home, ji, j), HX_EDEGENERATE);
    assert_int_equal(hx_kin_inverse_jacobian(&g, &g.home, th, &ic, NULL, j), HX_EDEGENERATE);
    assert_int_equal(hx_kin_inverse_jacobian(&g, &g.home, th, &ic, NULL, NULL), HX_OK);
    hx_assert_near(ic, 0.0, 0.0);
    /* J⁻¹ exists at a parallel singularity (only J does not): its rows are
     * the rod lines over r̂·n, so with every rod along z the x, y and γ
     * columns are 0 (ρ × ẑ has no z component). */
    assert_int_equal(hx_kin_jacobian(&g, &g.home, ji, NULL), HX_OK);
    for (int i = 0; i < NA; i++) {
        hx_assert_near(ji[i][0], 0.0, 1e-6);
        hx_assert_near(ji[i][1], 0.0, 1e-6);
        hx_assert_near(ji[i][5], 0.0, 1e-4);
        assert_true(fabsf(ji[i][2]) > 0.0f);
    }
    /* No torques hold a sideways force with every rod vertical. */
    const float w[6] = {10.0f, 0, 0, 0, 0, 0};
    float tau[NA];
    assert_int_equal(hx_kin_torques(&g, &g.home, w, tau), HX_EDEGENERATE);
    /* Newton's first step needs the same singular matrix. */
    hx_kin_config cfg = hx_kin_default_config();
    hx_pose q;
    hx_kin_fk_result res;
    assert_int_equal(hx_kin_forward(&g, &cfg, th, NULL, &q, &res), HX_EDEGENERATE);
    assert_false(res.converged);

    /* 10 mm lower the rods lean off the vertical and nothing is singular:
     * the failures above are the pose's, not the machine's. */
    hx_pose lower = g.home;
    lower.z_mm -= 10.0f;
    assert_int_equal(hx_kin_inverse_jacobian(&g, &lower, th, &ic, ji, j), HX_OK);
    assert_true(ic > 0.0f);
    assert_int_equal(hx_kin_torques(&g, &lower, w, tau), HX_OK);
}

/* FK(IK(x)) = x over thousands of reachable random poses, starting from
 * home.  Tolerance: Newton stops at a θ residual of 1e-5 rad at worst but
 * is quadratic, so it lands on the float noise floor: C_i and B_i carry
 * about 2e-5 mm of rounding (ulps at 200-300 mm), about 4e-7 rad of θ;
 * through |J| of up to ~300 mm/rad (1/transmission over the lever) that is
 * ~1e-4 mm and, over the 60 mm plate radius, ~2e-6 rad.  1 µm and 1e-5 rad
 * (0.0006°) allow for the sampled worst case (6.5e-5 mm, 1.4e-6 rad) with
 * a margin and are far below what the cameras resolve. */
static void round_trip_random(void **state)
{
    (void)state;
    hx_kin_geometry g = hx_kin_default_geometry();
    hx_kin_config cfg = hx_kin_default_config();
    hx_prng rng;
    hx_prng_seed(&rng, 5);
    int done = 0, tries = 0;
    double worst_p = 0.0, worst_a = 0.0;
    while (done < 3000) {
        assert_true(++tries < 20000);
        hx_pose p = random_pose(&rng, &g, 100.0, 60.0, 15.0 * DEG);
        float th[NA];
        hx_kin_diag d;
        if (hx_kin_inverse(&g, &p, th, &d) != HX_OK || d.inv_cond < 0.02f)
            continue;
        hx_pose q;
        hx_kin_fk_result res;
        assert_int_equal(hx_kin_forward(&g, &cfg, th, NULL, &q, &res), HX_OK);
        assert_true(res.converged);
        assert_true(res.iterations <= 8);
        assert_true(res.residual_rad <= cfg.theta_tol_rad);
        double ep = fmax(fmax(fabs(q.x_mm - p.x_mm), fabs(q.y_mm - p.y_mm)), fabs(q.z_mm - p.z_mm));
        double ea = fmax(fmax(fabs(q.alpha_rad - p.alpha_rad), fabs(q.beta_rad - p.beta_rad)),
                         fabs(q.gamma_rad - p.gamma_rad));
        worst_p = fmax(worst_p, ep);
        worst_a = fmax(worst_a, ea);
        hx_assert_near(q.x_mm, p.x_mm, 1e-3);
        hx_assert_near(q.y_mm, p.y_mm, 1e-3);
        hx_assert_near(q.z_mm, p.z_mm, 1e-3);
        hx_assert_near(q.alpha_rad, p.alpha_rad, 1e-5);
        hx_assert_near(q.beta_rad, p.beta_rad, 1e-5);
        hx_assert_near(q.gamma_rad, p.gamma_rad, 1e-5);
        done++;
    }
    print_message("round trip: %d poses, worst %.2g mm, %.2g rad\n", done, worst_p, worst_a);
}

/* The step and iteration checks of the solver. */
static void forward_convergence_and_errors(void **state)
{
    (void)state;
    hx_kin_geometry g = hx_kin_default_geometry();
    hx_kin_config cfg = hx_kin_default_config();
    hx_pose p = mkpose(30.0, -20.0, g.home.z_mm + 25.0, 0.1, -0.08, 0.12);
    float th[NA];
    assert_int_equal(hx_kin_inverse(&g, &p, th, NULL), HX_OK);

    /* From the pose itself Newton's first step is already below the step
     * tolerance. */
    hx_pose q;
    hx_kin_fk_result r;
    assert_int_equal(hx_kin_forward(&g, &cfg, th, &p, &q, &r), HX_OK);
    assert_int_equal(r.iterations, 1);
    assert_true(r.step_mm <= cfg.step_tol_mm && r.step_rad <= cfg.step_tol_rad);

    /* One iteration from home cannot make it: ENOCONVERGE, the pose moved
     * towards the answer. */
    hx_kin_config one = cfg;
    one.max_iterations = 1;
    assert_int_equal(hx_kin_forward(&g, &one, th, NULL, &q, &r), HX_ENOCONVERGE);
    assert_false(r.converged);
    assert_int_equal(r.iterations, 1);
    assert_true(fabsf(q.x_mm - p.x_mm) < fabsf(g.home.x_mm - p.x_mm));

    /* Quadratic convergence: from home the step sizes fall fast, so a
     * handful of iterations suffice. */
    assert_int_equal(hx_kin_forward(&g, &cfg, th, NULL, &q, &r), HX_OK);
    assert_true(r.iterations >= 2 && r.iterations <= 6);

    float bad[NA];
    memcpy(bad, th, sizeof bad);
    bad[2] = INFINITY;
    assert_int_equal(hx_kin_forward(&g, &cfg, bad, NULL, &q, NULL), HX_ENONFINITE);
    hx_pose nan_guess = p;
    nan_guess.z_mm = NAN;
    assert_int_equal(hx_kin_forward(&g, &cfg, th, &nan_guess, &q, NULL), HX_ENONFINITE);
    hx_kin_config c2 = cfg;
    c2.max_iterations = 0;
    assert_int_equal(hx_kin_forward(&g, &c2, th, NULL, &q, NULL), HX_EINVAL);
    c2 = cfg;
    c2.theta_tol_rad = NAN;
    assert_int_equal(hx_kin_forward(&g, &c2, th, NULL, &q, NULL), HX_ENONFINITE);
    c2 = cfg;
    c2.step_tol_mm = 0.0f;
    assert_int_equal(hx_kin_forward(&g, &c2, th, NULL, &q, NULL), HX_EINVAL);
    assert_int_equal(hx_kin_forward(&g, NULL, th, NULL, &q, NULL), HX_EINVAL);
    assert_int_equal(hx_kin_forward(&g, &cfg, th, NULL, NULL, NULL), HX_EINVAL);
}

/* Newton with the exact Jacobian squares the error each step: from a
 * start 10 mm and 5° off, at a pose turned 29° about Z (where every
 * column of the Euler-rate map matters), the θ residual after two steps
 * is below twice the square of that after one (the constant is about 0.35
 * rad⁻¹ here); an approximate Jacobian only shrinks it by a factor. */
static void forward_converges_quadratically(void **state)
{
    (void)state;
    hx_kin_geometry g = hx_kin_default_geometry();
    hx_kin_config cfg = hx_kin_default_config();
    hx_pose p = mkpose(20.0, -15.0, g.home.z_mm + 10.0, 0.5, 0.08, -0.1);
    float th[NA];
    assert_int_equal(hx_kin_inverse(&g, &p, th, NULL), HX_OK);
    hx_pose guess = p, q;
    guess.x_mm += 8.0f;
    guess.z_mm -= 6.0f;
    guess.alpha_rad -= 0.08f;
    guess.gamma_rad += 0.05f;
    hx_kin_fk_result r1, r2;
    cfg.max_iterations = 1;
    assert_int_equal(hx_kin_forward(&g, &cfg, th, &guess, &q, &r1), HX_ENOCONVERGE);
    cfg.max_iterations = 2;
    assert_int_equal(hx_kin_forward(&g, &cfg, th, &guess, &q, &r2), HX_ENOCONVERGE);
    assert_true(r1.residual_rad > 1e-3f);
    assert_true(r2.residual_rad < 2.0f * r1.residual_rad * r1.residual_rad);
}

/* Reference θ of a pose moved by a small twist (dp, dphi) in {O}. */
static void ref_theta_moved(const hx_kin_geometry *g, const ref_geom *rg, const hx_pose *p,
                            const double dx[6], double th[NA])
{
    dmat R;
    dvec t;
    pose_to_ref(p, &R, &t);
    R = dmul(drotvec(dv(dx[3], dx[4], dx[5])), R);
    t = dadd(t, dv(dx[0], dx[1], dx[2]));
    ref_arm ra[NA];
    ref_solve(g, rg, R, t, ra);
    for (int i = 0; i < NA; i++) {
        assert_true(ra[i].solved);
        th[i] = ra[i].theta;
    }
}

/* The reference J⁻¹ at a pose: central differences of the reference IK
 * along each twist component, in double (step 1e-3 mm / 1e-5 rad:
 * truncation ~1e-9 relative). */
static void ref_inverse_jacobian(const hx_kin_geometry *g, const ref_geom *rg,
                                 const hx_pose *p, double fd[NA][NA])
{
    for (int c = 0; c < 6; c++) {
        double h = c < 3 ? 1e-3 : 1e-5, dx[6] = {0, 0, 0, 0, 0, 0};
        double tp[NA], tm[NA];
        dx[c] = h;
        ref_theta_moved(g, rg, p, dx, tp);
        dx[c] = -h;
        ref_theta_moved(g, rg, p, dx, tm);
        for (int r = 0; r < NA; r++)
            fd[r][c] = (tp[r] - tm[r]) / (2.0 * h);
    }
}

/* lib's J⁻¹ against the reference, row by row relative to the row's
 * translation and rotation halves. */
static void assert_inverse_jacobian_near(float ji[NA][NA], double fd[NA][NA])
{
    for (int r = 0; r < NA; r++) {
        double scale_t = 0.0, scale_r = 0.0;
        for (int c = 0; c < 3; c++) {
            scale_t = fmax(scale_t, fabs(fd[r][c]));
            scale_r = fmax(scale_r, fabs(fd[r][c + 3]));
        }
        for (int c = 0; c < 6; c++)
            hx_assert_near(ji[r][c], fd[r][c], 2e-5 * (c < 3 ? scale_t : scale_r));
    }
}

/* J times an inverse Jacobian is the identity (mixed units: scaled by the
 * plate radius between the translation and rotation halves). */
static void assert_inverts(const hx_kin_geometry *g, float j[NA][NA], double inv[NA][NA])
{
    for (int r = 0; r < NA; r++)
        for (int c = 0; c < NA; c++) {
            double s = 0.0;
            for (int k = 0; k < NA; k++)
                s += (double)j[r][k] * inv[k][c];
            double unit = (r < 3) == (c < 3) ? 1.0 : (r < 3 ? g->plate_radius_mm
                                                              : 1.0 / g->plate_radius_mm);
            hx_assert_near(s, r == c ? 1.0 : 0.0, 1e-4 * unit);
        }
}

/* J⁻¹ against the reference, and J J⁻¹ = I. */
static void jacobian_matches_finite_differences(void **state)
{
    (void)state;
    hx_kin_geometry g = hx_kin_default_geometry();
    ref_geom rg = ref_setup(&g);
    hx_prng rng;
    hx_prng_seed(&rng, 9);
    int done = 0, tries = 0;
    while (done < 200) {
        float th[NA], ji[NA][NA], j[NA][NA];
        hx_pose p = reachable_pose(&rng, &g, &tries, th);
        assert_int_equal(hx_kin_jacobian(&g, &p, ji, j), HX_OK);
        double fd[NA][NA];
        ref_inverse_jacobian(&g, &rg, &p, fd);
        assert_inverse_jacobian_near(ji, fd);
        double jid[NA][NA];
        for (int r = 0; r < NA; r++)
            for (int c = 0; c < NA; c++)
                jid[r][c] = ji[r][c];
        assert_inverts(&g, j, jid);
        done++;
    }
    float ji[NA][NA];
    hx_pose high = mkpose(0, 0, 1000.0, 0, 0, 0);
    assert_int_equal(hx_kin_jacobian(&g, &high, ji, NULL), HX_EUNREACHABLE);
    assert_int_equal(hx_kin_jacobian(&g, &g.home, NULL, NULL), HX_EINVAL);
}

/* The reference 1/κ₁ of the rod line matrix [r̂ᵀ, (ρ × r̂)ᵀ / R_p], in
 * double: its inverse by Gauss-Jordan elimination with partial pivoting. */
static double ref_inv_cond(const hx_kin_geometry *g, const ref_arm ra[NA], dvec t)
{
    double m[NA][2 * NA];
    for (int i = 0; i < NA; i++) {
        dvec mo = dcross(dsub(ra[i].c, t), ra[i].rod);
        for (int k = 0; k < 3; k++) {
            m[i][k] = ra[i].rod.v[k];
            m[i][k + 3] = mo.v[k] / g->plate_radius_mm;
        }
        for (int k = 0; k < NA; k++)
            m[i][NA + k] = i == k ? 1.0 : 0.0;
    }
    double norm[2] = {0.0, 0.0};
    for (int c = 0; c < NA; c++) {
        double s = 0.0;
        for (int r = 0; r < NA; r++)
            s += fabs(m[r][c]);
        norm[0] = fmax(norm[0], s);
    }
    for (int p = 0; p < NA; p++) {
        int piv = p;
        for (int r = p + 1; r < NA; r++)
            if (fabs(m[r][p]) > fabs(m[piv][p]))
                piv = r;
        for (int c = 0; c < 2 * NA; c++) {
            double x = m[p][c];
            m[p][c] = m[piv][c];
            m[piv][c] = x;
        }
        double d = m[p][p];
        for (int c = 0; c < 2 * NA; c++)
            m[p][c] /= d;
        for (int r = 0; r < NA; r++) {
            if (r == p)
                continue;
            double f = m[r][p];
            for (int c = 0; c < 2 * NA; c++)
                m[r][c] -= f * m[p][c];
        }
    }
    for (int c = 0; c < NA; c++) {
        double s = 0.0;
        for (int r = 0; r < NA; r++)
            s += fabs(m[r][NA + c]);
        norm[1] = fmax(norm[1], s);
    }
    return 1.0 / (norm[0] * norm[1]);
}

/* hx_kin_inverse_jacobian() against the references: θ against the
 * reference IK, inv_cond against the reference 1/κ₁, J⁻¹ against central
 * differences and J against their inverse (lib takes J from the rod line
 * matrix and J⁻¹ from the rows, so the two are checked apart). */
static void inverse_jacobian_in_one_pass(void **state)
{
    (void)state;
    hx_kin_geometry g = hx_kin_default_geometry();
    ref_geom rg = ref_setup(&g);
    hx_prng rng;
    hx_prng_seed(&rng, 13);
    int done = 0, tries = 0;
    while (done < 200) {
        float th[NA], ic, ji[NA][NA], j[NA][NA];
        hx_pose p = reachable_pose(&rng, &g, &tries, th);
        memset(th, 0, sizeof th);
        assert_int_equal(hx_kin_inverse_jacobian(&g, &p, th, &ic, ji, j), HX_OK);
        dmat R;
        dvec t;
        pose_to_ref(&p, &R, &t);
        ref_arm ra[NA];
        ref_solve(&g, &rg, R, t, ra);
        for (int i = 0; i < NA; i++)
            hx_assert_near(th[i], ra[i].theta, 1e-5);
        double ref_ic = ref_inv_cond(&g, ra, t);
        hx_assert_near(ic, ref_ic, 1e-4 * ref_ic);
        double fd[NA][NA];
        ref_inverse_jacobian(&g, &rg, &p, fd);
        assert_inverse_jacobian_near(ji, fd);
        assert_inverts(&g, j, fd);
        done++;
    }

    /* Nothing written unless HX_OK; every output optional. */
    float th[NA] = {7, 7, 7, 7, 7, 7}, ic = 7.0f, j[NA][NA];
    hx_pose high = mkpose(0, 0, 1000.0, 0, 0, 0);
    assert_int_equal(hx_kin_inverse_jacobian(&g, &high, th, &ic, NULL, j), HX_EUNREACHABLE);
    for (int i = 0; i < NA; i++)
        hx_assert_near(th[i], 7.0, 0.0);
    hx_assert_near(ic, 7.0, 0.0);
    assert_int_equal(hx_kin_inverse_jacobian(&g, &g.home, NULL, NULL, NULL, NULL), HX_OK);
    hx_pose nan_pose = g.home;
    nan_pose.x_mm = NAN;
    assert_int_equal(hx_kin_inverse_jacobian(&g, &nan_pose, th, &ic, NULL, NULL), HX_ENONFINITE);
    assert_int_equal(hx_kin_inverse_jacobian(NULL, &g.home, th, &ic, NULL, NULL), HX_EINVAL);
    assert_int_equal(hx_kin_inverse_jacobian(&g, NULL, th, &ic, NULL, NULL), HX_EINVAL);
}

/* τ = Jᵀ w by virtual work: for a small twist δx, the reference IK gives
 * δθ, and δθᵀ τ must equal δxᵀ w = f·δp + m·δφ. */
static void torques_by_virtual_work(void **state)
{
    (void)state;
    hx_kin_geometry g = hx_kin_default_geometry();
    ref_geom rg = ref_setup(&g);
    hx_prng rng;
    hx_prng_seed(&rng, 21);
    int done = 0, tries = 0;
    while (done < 200) {
        float th[NA];
        hx_pose p = reachable_pose(&rng, &g, &tries, th);
        float w[6];
        for (int k = 0; k < 3; k++)
            w[k] = hx_prng_range(&rng, -20.0f, 20.0f);     /* N */
        for (int k = 3; k < 6; k++)
            w[k] = hx_prng_range(&rng, -1500.0f, 1500.0f); /* N·mm */
        float tau[NA];
        assert_int_equal(hx_kin_torques(&g, &p, w, tau), HX_OK);
        for (int trial = 0; trial < 3; trial++) {
            double dx[6], neg[6], tp[NA], tm[NA];
            for (int k = 0; k < 6; k++) {
                dx[k] = (k < 3 ? 1e-3 : 1e-5) * hx_prng_range(&rng, -1.0f, 1.0f);
                neg[k] = -dx[k];
            }
            ref_theta_moved(&g, &rg, &p, dx, tp);
            ref_theta_moved(&g, &rg, &p, neg, tm);
            double work_out = 0.0, work_in = 0.0, mag = 0.0;
            for (int k = 0; k < 6; k++) {
                work_out += w[k] * dx[k];
                mag += fabs(w[k] * dx[k]);
            }
            for (int i = 0; i < NA; i++) {
                double dth = 0.5 * (tp[i] - tm[i]);
                work_in += tau[i] * dth;
                mag += fabs(tau[i] * dth);
            }
            hx_assert_near(work_in, work_out, 1e-4 * mag);
        }
        done++;
    }

    /* A payload of G = 10 N at home: by symmetry the six torques are equal,
     * and lifting the plate by δz turns every arm by the same δθ, so
     * 6 τ δθ = G δz. */
    double dx[6] = {0, 0, 1e-3, 0, 0, 0}, neg[6] = {0, 0, -1e-3, 0, 0, 0}, tp[NA], tm[NA];
    ref_theta_moved(&g, &rg, &g.home, dx, tp);
    ref_theta_moved(&g, &rg, &g.home, neg, tm);
    double dth = 0.5 * (tp[0] - tm[0]);
    float w[6] = {0, 0, 10.0f, 0, 0, 0}, tau[NA];
    assert_int_equal(hx_kin_torques(&g, &g.home, w, tau), HX_OK);
    for (int i = 0; i < NA; i++)
        hx_assert_near(tau[i], 10.0 * 1e-3 / (6.0 * dth), 1e-3 * fabs(tau[0]));
    assert_true(tau[0] > 0.0f); /* the motors push the arms up */
    w[4] = NAN;
    assert_int_equal(hx_kin_torques(&g, &g.home, w, tau), HX_ENONFINITE);
}

/* The paper's experiments, as the project plans them (docs/kinematics.md):
 * 60 level poses over the centre, home z ± 45 mm, and a level helix of
 * radius 40 mm over 60 mm of height.  Each pose must stay reachable when
 * moved 5 mm along any axis or tilted 5° about X or Y, keep 5° from every
 * limit and stay well conditioned; FK along the path from the previous
 * pose converges in a few steps. */
static void paper_trajectories_have_margin(void **state)
{
    (void)state;
    hx_kin_geometry g = hx_kin_default_geometry();
    hx_kin_config cfg = hx_kin_default_config();
    hx_traj_config traj = hx_traj_default_config(&g.home);
    hx_pose prev = g.home;
    for (int k = 0; k < 60 + 240; k++) {
        hx_pose p;
        if (k < 60)
            assert_int_equal(hx_traj_sweep(&traj, k, &p), HX_OK);
        else
            assert_int_equal(hx_traj_helix(&traj, (float)(k - 60) / 239.0f, &p), HX_OK);
        float th[NA];
        hx_kin_diag d;
        assert_int_equal(hx_kin_inverse(&g, &p, th, &d), HX_OK);
        assert_true(d.inv_cond > 0.05f);
        assert_true(d.min_transmission > 0.5f);
        for (int i = 0; i < NA; i++) {
            assert_true(d.arm[i].limit_margin_rad > 5.0 * DEG);
            assert_true(d.arm[i].cone_margin_rad > 5.0 * DEG);
        }
        for (int m = 0; m < 10; m++) {
            hx_pose q = p;
            float s = (m & 1) ? -1.0f : 1.0f;
            switch (m / 2) {
            case 0: q.x_mm += 5.0f * s; break;
            case 1: q.y_mm += 5.0f * s; break;
            case 2: q.z_mm += 5.0f * s; break;
            case 3: q.beta_rad += (float)(5.0 * DEG) * s; break;
            default: q.gamma_rad += (float)(5.0 * DEG) * s; break;
            }
            assert_int_equal(hx_kin_inverse(&g, &q, th, NULL), HX_OK);
        }
        assert_int_equal(hx_kin_inverse(&g, &p, th, NULL), HX_OK);
        hx_pose q;
        hx_kin_fk_result r;
        assert_int_equal(hx_kin_forward(&g, &cfg, th, &prev, &q, &r), HX_OK);
        assert_true(r.iterations <= 4);
        hx_assert_near(q.x_mm, p.x_mm, 1e-3);
        hx_assert_near(q.z_mm, p.z_mm, 1e-3);
        prev = q;
    }
}

/* Whether the straight move a -> b (hx_traj_p2p()'s path) stays
 * reachable, looked at every 1/steps of the way. */
static bool move_reachable(const hx_kin_geometry *g, const hx_pose *a, const hx_pose *b,
                           int steps)
{
    for (int j = 1; j < steps; j++) {
        hx_pose p;
        float th[NA];
        assert_int_equal(hx_traj_p2p(a, b, 1.0f, (float)j / (float)steps, &p), HX_OK);
        if (hx_kin_inverse(g, &p, th, NULL) != HX_OK)
            return false;
    }
    return true;
}

/*
 * hexa-ctl checks every pose its trajectory aims at before it touches the
 * bus, not the moves between them: those start at home or run along the
 * vertical through it (the sweep), so the check relies on the workspace
 * being star-shaped about home.  It is not convex: the level pair below
 * (the workspace narrows to 32 mm at z 170) leaves it about a quarter of
 * the way, which shows that the sampling sees a move that leaves.
 */
static void moves_from_home_stay_reachable(void **state)
{
    (void)state;
    hx_kin_geometry g = hx_kin_default_geometry();
    float th[NA];
    const hx_pose a = mkpose(-122.8, -38.4, 176.1, 0.0, 0.0, 0.0);
    const hx_pose b = mkpose(54.6, -84.3, 173.9, 0.0, 0.0, 0.0);
    assert_int_equal(hx_kin_inverse(&g, &a, th, NULL), HX_OK);
    assert_int_equal(hx_kin_inverse(&g, &b, th, NULL), HX_OK);
    assert_false(move_reachable(&g, &a, &b, 200));

    hx_prng rng;
    hx_prng_seed(&rng, 23);
    int reached = 0;
    for (int tries = 0; reached < 2000; tries++) {
        assert_true(tries < 100000);
        /* half of them level, the rest tilted and turned up to 40 deg */
        hx_pose t = random_pose(&rng, &g, 150.0, 150.0, (tries & 1) * 40.0 * DEG);
        if (hx_kin_inverse(&g, &t, th, NULL) != HX_OK)
            continue;
        reached++;
        assert_true(move_reachable(&g, &g.home, &t, 200));
    }
}

/* The names config files use, with degrees converted at this edge. */
static void geometry_set_by_name(void **state)
{
    (void)state;
    hx_kin_geometry g = hx_kin_default_geometry();
    assert_int_equal(hx_kin_geometry_set(&g, "rod_mm", "260"), HX_OK);
    hx_assert_near(g.rod_mm, 260.0, 0.0);
    assert_int_equal(hx_kin_geometry_set(&g, "home_z_mm", "230.5"), HX_OK);
    hx_assert_near(g.home.z_mm, 230.5, 0.0);
    assert_int_equal(hx_kin_geometry_set(&g, "rod_cone_deg", "45"), HX_OK);
    hx_assert_near(g.rod_cone_max_rad, M_PI / 4.0, 1e-6);
    assert_int_equal(hx_kin_geometry_set(&g, "theta_min_deg", "-30"), HX_OK);
    for (int i = 0; i < NA; i++)
        hx_assert_near(g.theta_min_rad[i], -M_PI / 6.0, 1e-6);
    assert_int_equal(hx_kin_geometry_set(&g, "rod_length", "250"), HX_EINVAL);
    assert_int_equal(hx_kin_geometry_set(&g, "arm_mm", "ten"), HX_EINVAL);
    hx_assert_near(g.arm_mm, 100.0, 0.0); /* untouched by the refused value */
    assert_int_equal(hx_kin_center_sockets(&g), HX_OK);
    assert_int_equal(hx_kin_check_geometry(&g), HX_OK);
}

static const struct CMUnitTest tests[] = {
    cmocka_unit_test(default_geometry_is_valid),
    cmocka_unit_test(geometry_set_by_name),
    cmocka_unit_test(home_pose_by_hand),
    cmocka_unit_test(inverse_matches_reference),
    cmocka_unit_test(unreachable_poses_say_why),
    cmocka_unit_test(transmission_falls_at_serial_singularity),
    cmocka_unit_test(conditioning_falls_at_parallel_singularity),
    cmocka_unit_test(vertical_rods_are_singular),
    cmocka_unit_test(round_trip_random),
    cmocka_unit_test(forward_convergence_and_errors),
    cmocka_unit_test(forward_converges_quadratically),
    cmocka_unit_test(jacobian_matches_finite_differences),
    cmocka_unit_test(inverse_jacobian_in_one_pass),
    cmocka_unit_test(torques_by_virtual_work),
    cmocka_unit_test(paper_trajectories_have_margin),
    cmocka_unit_test(moves_from_home_stay_reachable),
};

HX_TEST_MAIN("kinematics", tests)
