/*
 * hx-workspace: sample the reachable workspace of the Hexa (lib/ kinematics)
 * and report it: the z range over the centre, the reachable radius per z
 * slice, the tilt limits, and the margins of the paper's two trajectories
 * (the 60-position height sweep of Section 6.2 and the helix of Section
 * 6.3).  Writes the samples, a gnuplot script and, when gnuplot is found,
 * a PNG into --out DIR: each under a temporary name in DIR, renamed into
 * place only once every file of the set is complete.
 */
#include "hexavis/drivers/host_file.h"
#include "hexavis/drivers/host_out.h"
#include "hexavis/kinematics.h"
#include "hexavis/pose.h"
#include "hexavis/status.h"
#include "hexavis/trajectory.h"

#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#define DEG (M_PI / 180.0)
#define N_AZ 72            /* ray directions per slice */
#define R_MAX_MM 300.0     /* rays stop here */
#define TILT_MAX_DEG 60.0  /* tilt searches stop here */
#define MARGIN_CAP_MM 100.0

#define HELIX_N 240 /* samples along the helix (lib/ trajectory.h) */

static const char *reason_name(hx_kin_reason r)
{
    switch (r) {
    case HX_KIN_OK: return "ok";
    case HX_KIN_NO_SOLUTION: return "no solution (rod too short)";
    case HX_KIN_JOINT_LIMIT: return "joint limit";
    case HX_KIN_ROD_CONE: return "rod cone";
    }
    return "?";
}

static hx_pose mkpose(double x, double y, double z, double a, double b, double g)
{
    hx_pose p = {(float)x, (float)y, (float)z, (float)a, (float)b, (float)g};
    return p;
}

static int reachable(const hx_kin_geometry *g, const hx_pose *p, hx_kin_diag *d)
{
    float th[HX_KIN_ARMS];
    return hx_kin_inverse(g, p, th, d) == HX_OK;
}

/* Largest s in [0, s_max] with f(s) reachable, knowing f(0) is: scan in
 * steps of ds, then bisect the first failing step.  *why gets the reason
 * just past the boundary (HX_KIN_OK if s_max is reachable). */
typedef hx_pose (*ray_fn)(double s, const void *ctx);

static double ray_limit(const hx_kin_geometry *g, ray_fn f, const void *ctx, double s_max,
                        double ds, hx_kin_reason *why)
{
    hx_kin_diag d;
    double lo = 0.0, hi = -1.0;
    for (double s = ds; s <= s_max + 1e-9; s += ds) {
        hx_pose p = f(s, ctx);
        if (!reachable(g, &p, &d)) {
            hi = s;
            break;
        }
        lo = s;
    }
    if (hi < 0.0) {
        if (why)
            *why = HX_KIN_OK;
        return s_max;
    }
    for (int k = 0; k < 30; k++) {
        double m = 0.5 * (lo + hi);
        hx_pose p = f(m, ctx);
        if (reachable(g, &p, &d))
            lo = m;
        else
            hi = m;
    }
    if (why) {
        hx_pose p = f(hi, ctx);
        reachable(g, &p, &d);
        *why = d.reason;
    }
    return lo;
}

/* Rays: a translation from a base pose along a unit direction, or a tilt
 * about a horizontal axis through the plate centre. */
typedef struct ray_ctx {
    hx_pose base;
    double dir[3];   /* translation direction */
    double axis_az;  /* tilt axis azimuth, rad */
} ray_ctx;

static hx_pose ray_translate(double s, const void *ctx)
{
    const ray_ctx *c = ctx;
    hx_pose p = c->base;
    p.x_mm += (float)(s * c->dir[0]);
    p.y_mm += (float)(s * c->dir[1]);
    p.z_mm += (float)(s * c->dir[2]);
    return p;
}

/* Rotation by s degrees about (cos az, sin az, 0) after the base
 * orientation (assumed level), as Z-Y-X angles. */
static hx_pose ray_tilt(double s, const void *ctx)
{
    const ray_ctx *c = ctx;
    double t = s * DEG, kx = cos(c->axis_az), ky = sin(c->axis_az);
    double ct = cos(t), st = sin(t), v = 1.0 - ct;
    hx_mat3 R = {{{(float)(ct + kx * kx * v), (float)(kx * ky * v), (float)(ky * st)},
                  {(float)(kx * ky * v), (float)(ct + ky * ky * v), (float)(-kx * st)},
                  {(float)(-ky * st), (float)(kx * st), (float)ct}}};
    hx_pose p = c->base;
    hx_rot_to_zyx(&R, &p.alpha_rad, &p.beta_rad, &p.gamma_rad);
    return p;
}

/* Rotation about one Euler angle (0 α, 1 β, 2 γ) by s degrees, sign dir[0]. */
static hx_pose ray_euler(double s, const void *ctx)
{
    const ray_ctx *c = ctx;
    hx_pose p = c->base;
    float a = (float)(c->dir[0] * s * DEG);
    if (c->dir[1] == 0.0)
        p.alpha_rad += a;
    else if (c->dir[1] == 1.0)
        p.beta_rad += a;
    else
        p.gamma_rad += a;
    return p;
}

/* Smallest tilt limit over 36 horizontal axes at a pose. */
static double min_tilt_deg(const hx_kin_geometry *g, hx_pose base)
{
    double best = TILT_MAX_DEG;
    for (int k = 0; k < 36; k++) {
        ray_ctx c = {base, {0, 0, 0}, k * 10.0 * DEG};
        double t = ray_limit(g, ray_tilt, &c, TILT_MAX_DEG, 1.0, NULL);
        if (t < best)
            best = t;
    }
    return best;
}

/* Smallest distance to the boundary along ±X, ±Y, ±Z from a pose, mm. */
static double position_margin_mm(const hx_kin_geometry *g, hx_pose base)
{
    static const double dirs[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0},
                                      {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    double best = MARGIN_CAP_MM;
    for (int k = 0; k < 6; k++) {
        ray_ctx c = {base, {dirs[k][0], dirs[k][1], dirs[k][2]}, 0.0};
        double m = ray_limit(g, ray_translate, &c, MARGIN_CAP_MM, 1.0, NULL);
        if (m < best)
            best = m;
    }
    return best;
}

typedef struct traj_stats {
    int n, n_ok;
    double min_pos_mm, min_tilt_deg, min_limit_deg, min_cone_deg, min_reach, min_trans,
        min_inv_cond;
    double theta_lo_deg[HX_KIN_ARMS], theta_hi_deg[HX_KIN_ARMS];
} traj_stats;

static void traj_init(traj_stats *s)
{
    memset(s, 0, sizeof *s);
    s->min_pos_mm = s->min_tilt_deg = s->min_limit_deg = s->min_cone_deg = 1e9;
    s->min_reach = s->min_trans = s->min_inv_cond = 1e9;
    for (int i = 0; i < HX_KIN_ARMS; i++) {
        s->theta_lo_deg[i] = 1e9;
        s->theta_hi_deg[i] = -1e9;
    }
}

static void traj_add(traj_stats *s, const hx_kin_geometry *g, hx_pose p, int full)
{
    hx_kin_diag d;
    float th[HX_KIN_ARMS];
    s->n++;
    if (hx_kin_inverse(g, &p, th, &d) != HX_OK)
        return;
    s->n_ok++;
    for (int i = 0; i < HX_KIN_ARMS; i++) {
        const hx_kin_arm_diag *a = &d.arm[i];
        s->min_limit_deg = fmin(s->min_limit_deg, a->limit_margin_rad / DEG);
        s->min_cone_deg = fmin(s->min_cone_deg, a->cone_margin_rad / DEG);
        s->min_reach = fmin(s->min_reach, a->reach_margin);
        s->theta_lo_deg[i] = fmin(s->theta_lo_deg[i], th[i] / DEG);
        s->theta_hi_deg[i] = fmax(s->theta_hi_deg[i], th[i] / DEG);
    }
    s->min_trans = fmin(s->min_trans, d.min_transmission);
    s->min_inv_cond = fmin(s->min_inv_cond, d.inv_cond);
    if (full) {
        s->min_pos_mm = fmin(s->min_pos_mm, position_margin_mm(g, p));
        s->min_tilt_deg = fmin(s->min_tilt_deg, min_tilt_deg(g, p));
    }
}

static void traj_print(const char *name, const traj_stats *s)
{
    printf("%s: %d/%d poses reachable\n", name, s->n_ok, s->n);
    if (s->n_ok == 0)
        return;
    printf("  margins: position %.1f mm (along ±X/±Y/±Z), tilt %.1f deg (any axis),\n"
           "           joint %.1f deg, rod cone %.1f deg, reach %.3f, transmission %.3f,"
           " 1/cond %.4f\n",
           s->min_pos_mm, s->min_tilt_deg, s->min_limit_deg, s->min_cone_deg, s->min_reach,
           s->min_trans, s->min_inv_cond);
    printf("  theta range (deg):");
    for (int i = 0; i < HX_KIN_ARMS; i++)
        printf(" %d:[%.1f,%.1f]", i + 1, s->theta_lo_deg[i], s->theta_hi_deg[i]);
    printf("\n");
}

/* The keys of --set (hx_kin_geometry_set()'s) and what each takes: the
 * domain hx_kin_check_geometry() holds the field to, for --help and for
 * the message that names the key at fault. */
static const struct set_key {
    const char *key, *takes;
} set_keys[] = {
    {"base_radius_mm", "mm, > 0 and > base_pair_spacing_mm / 2"},
    {"base_pair_spacing_mm", "mm, >= 0 and < 2 base_radius_mm"},
    {"plate_radius_mm", "mm, > 0 and > plate_pair_spacing_mm / 2"},
    {"plate_pair_spacing_mm", "mm, >= 0 and < 2 plate_radius_mm"},
    {"arm_mm", "mm, > 0"},
    {"rod_mm", "mm, > 0"},
    {"rod_cone_deg", "deg, > 0 and <= 180"},
    {"theta_min_deg", "deg, >= -180 and < theta_max_deg"},
    {"theta_max_deg", "deg, > theta_min_deg and <= 180"},
    {"home_z_mm", "mm (the arms must reach the home pose)"},
};
#define N_SET_KEYS (int)(sizeof set_keys / sizeof set_keys[0])

/* The set_keys entry of KEY=VALUE's key; NULL when there is none. */
static const struct set_key *set_key_of(const char *kv)
{
    const char *eq = strchr(kv, '=');
    for (int i = 0; eq != NULL && i < N_SET_KEYS; i++)
        if (strlen(set_keys[i].key) == (size_t)(eq - kv) &&
            strncmp(kv, set_keys[i].key, (size_t)(eq - kv)) == 0)
            return &set_keys[i];
    return NULL;
}

/* --set KEY=VALUE into g; a usage error (a message, -1) when there is no
 * '=', the key is unknown or the value is not a finite number. */
static int set_param(hx_kin_geometry *g, const char *kv)
{
    const char *eq = strchr(kv, '=');
    const struct set_key *k = set_key_of(kv);
    if (eq == NULL) {
        fprintf(stderr, "hx-workspace: --set '%s': expected KEY=VALUE (see --help)\n", kv);
        return -1;
    }
    if (k == NULL) {
        fprintf(stderr, "hx-workspace: --set '%s': unknown key '%.*s'; the keys are", kv,
                (int)(eq - kv), kv);
        for (int i = 0; i < N_SET_KEYS; i++)
            fprintf(stderr, " %s", set_keys[i].key);
        fputs(" (see --help)\n", stderr);
        return -1;
    }
    if (hx_kin_geometry_set(g, k->key, eq + 1) != HX_OK) {
        fprintf(stderr, "hx-workspace: --set '%s': bad value for %s: expected a finite number "
                        "(%s)\n", kv, k->key, k->takes);
        return -1;
    }
    return 0;
}

/* Whether g, re-centred, is a robot to sample: HX_OK; a field outside its
 * domain (HX_EINVAL, HX_ENONFINITE); or HX_EUNREACHABLE when an arm cannot
 * reach the home pose, d then saying which and why. */
static int geometry_usable(hx_kin_geometry *g, hx_kin_diag *d)
{
    int rc = hx_kin_center_sockets(g);
    if (rc != HX_OK && rc != HX_EUNREACHABLE)
        return rc;
    float th[HX_KIN_ARMS];
    int reach = hx_kin_inverse(g, &g->home, th, d); /* d, also when there was no solution */
    return rc != HX_OK ? rc : reach;
}

/* hx_kin_default_geometry() with the n --set values (all accepted by
 * set_param() already) but sets[skip] (-1: none), through geometry_usable(). */
static int geometry_of(const char *const *sets, int n, int skip, hx_kin_geometry *g,
                       hx_kin_diag *d)
{
    *g = hx_kin_default_geometry();
    for (int i = 0; i < n; i++)
        if (i != skip) {
            const struct set_key *k = set_key_of(sets[i]);
            hx_kin_geometry_set(g, k->key, strchr(sets[i], '=') + 1);
        }
    return geometry_usable(g, d);
}

/* Why the geometry of the --set values is not usable (rc, d from
 * geometry_of()), naming the --set values at fault: each one without which
 * the others are usable, or else all of them. */
static void report_geometry(const char *const *sets, int n, int rc, const hx_kin_diag *d)
{
    char why[128];
    if (rc == HX_EUNREACHABLE)
        snprintf(why, sizeof why, "an arm cannot reach the home pose (arm %d: %s)",
                 d->first_arm + 1, reason_name(d->reason));
    else
        snprintf(why, sizeof why, "%s", hx_status_str(rc));
    int named = 0;
    for (int i = 0; i < n; i++) {
        hx_kin_geometry g;
        hx_kin_diag di;
        if (geometry_of(sets, n, i, &g, &di) != HX_OK)
            continue;
        const struct set_key *k = set_key_of(sets[i]);
        if (rc == HX_EUNREACHABLE)
            fprintf(stderr, "hx-workspace: --set '%s': %s\n", sets[i], why);
        else
            fprintf(stderr, "hx-workspace: --set '%s': bad value for %s: it takes %s\n",
                    sets[i], k->key, k->takes);
        named++;
    }
    if (named > 0)
        return;
    fputs("hx-workspace: the geometry of", stderr);
    for (int i = 0; i < n; i++)
        fprintf(stderr, " --set '%s'", sets[i]);
    fprintf(stderr, "%s is not usable: %s (see --help for what each key takes)\n",
            n == 0 ? " the defaults" : "", why);
}

static void usage(FILE *f)
{
    hx_kin_geometry g = hx_kin_default_geometry();
    hx_traj_config t = hx_traj_default_config(&g.home);
    fprintf(f,
            "usage: hx-workspace [--out DIR] [--step MM] [--no-plot] [--set KEY=VALUE]...\n"
            "\n"
            "Samples the reachable workspace of the default Hexa geometry (lib/ kinematics):\n"
            "z range over the centre, reachable radius per z slice (level plate), tilt\n"
            "limits, and the margins of the paper's height sweep (%d level poses, home\n"
            "z +- %.0f mm) and helix (radius %.0f mm, %.0f mm high, %.0f turns, level).\n"
            "\n"
            "  --out DIR      write workspace_slices.dat, workspace_rays.dat,\n"
            "                 workspace_traj.dat, workspace.gp and workspace.png\n"
            "                 into DIR (created if missing, with any missing folders\n"
            "                 above it, as by mkdir -p; default .).  Each file is\n"
            "                 written under a temporary name in DIR and renamed when\n"
            "                 all four data and script files are complete and the\n"
            "                 summary has reached standard output: a failed write\n"
            "                 (full disk) leaves the old files as they were\n"
            "  --step MM      z step between slices, a number in [0.1, 50] (default 2)\n"
            "  --no-plot      do not run gnuplot (the script is still written)\n"
            "  --set K=V      change the geometry before sampling (sockets are\n"
            "                 re-centred at the home pose; the theta limits are every\n"
            "                 arm's); K, and what V takes:\n",
            t.sweep_count, (double)t.sweep_half_mm, (double)t.helix_radius_mm,
            (double)t.helix_height_mm, (double)t.helix_turns);
    for (int i = 0; i < N_SET_KEYS; i++)
        fprintf(f, "                 %-22s %s\n", set_keys[i].key, set_keys[i].takes);
    fputs("  -h, --help     this text\n"
          "\n"
          "gnuplot is run directly (no shell) in DIR; when it is not installed there is\n"
          "no PNG and the exit status is still 0.  Exit status: 0 done, 1 an error (a\n"
          "file or standard output that cannot be written, gnuplot failing, a geometry\n"
          "whose arms cannot reach the home pose), 2 a command-line error (a --set key\n"
          "or value outside what it takes included).\n",
          f);
}

/* DIR/NAME, opened by hx_host_out_open() (a temporary beside it, renamed
 * into place only when the whole set is complete). */
static int out_open(hx_host_out *o, const char *dir, const char *name)
{
    char path[HX_HOST_OUT_PATH_MAX], msg[2 * HX_HOST_OUT_PATH_MAX];
    if ((size_t)snprintf(path, sizeof path, "%s/%s", dir, name) >= sizeof path) {
        fprintf(stderr, "hx-workspace: --out '%s': path too long\n", dir);
        return -1;
    }
    if (hx_host_out_open(o, path, NULL, msg, sizeof msg) != 0) {
        fprintf(stderr, "hx-workspace: %s\n", msg);
        return -1;
    }
    return 0;
}

/* dir and every missing folder above it, as mkdir -p makes them (0777 less
 * the umask); 0, or -1 with a message naming the folder that failed. */
static int make_dirs(const char *dir)
{
    char p[HX_HOST_OUT_PATH_MAX];
    size_t n = strlen(dir);
    if (n >= sizeof p) {
        fprintf(stderr, "hx-workspace: --out '%s': path too long\n", dir);
        return -1;
    }
    memcpy(p, dir, n + 1);
    /* each prefix ending before a '/' (the root aside), then dir itself */
    for (size_t i = 1; i <= n; i++) {
        if (p[i] != '/' && p[i] != '\0')
            continue;
        p[i] = '\0';
        if (mkdir(p, 0777) != 0) {
            int e = errno;
            /* an existing folder may answer EACCES or EROFS rather than EEXIST */
            struct stat st;
            if (stat(p, &st) != 0 || !S_ISDIR(st.st_mode)) {
                fprintf(stderr, "hx-workspace: --out '%s': cannot create %s: %s\n", dir, p,
                        strerror(e == EEXIST ? ENOTDIR : e));
                return -1;
            }
        }
        p[i] = dir[i];
    }
    return 0;
}

/* gnuplot's single-quoted string of s: only a quote is special (doubled). */
static int gnuplot_quote(char *dst, size_t size, const char *s)
{
    size_t n = 0;
    for (; *s != '\0'; s++) {
        if (n + 3 >= size)
            return -1;
        if (*s == '\'')
            dst[n++] = '\'';
        dst[n++] = *s;
    }
    dst[n] = '\0';
    return 0;
}

/* Runs gnuplot on workspace.gp in dir, without a shell, the PNG going to
 * *png, a temporary name there.  0: gnuplot succeeded and the file is whole,
 * left pending for the caller to commit as workspace.png; 1 gnuplot not
 * installed (no PNG), -1 failed (nothing pending). */
static int run_gnuplot(const char *dir, hx_host_out *png)
{
    if (out_open(png, dir, "workspace.png") != 0)
        return -1;
    /* gnuplot writes the temporary by its name, absolute: gnuplot runs in dir */
    char quoted[2 * HX_HOST_OUT_PATH_MAX], var[2 * HX_HOST_OUT_PATH_MAX + 16];
    if (gnuplot_quote(quoted, sizeof quoted, png->file) != 0) {
        fprintf(stderr, "hx-workspace: %s: path too long\n", png->file);
        hx_host_out_discard(png);
        return -1;
    }
    snprintf(var, sizeof var, "hx_png='%s'", quoted);
    fflush(stdout);
    fflush(stderr);
    pid_t pid = fork();
    if (pid < 0) {
        fprintf(stderr, "hx-workspace: cannot run gnuplot: %s\n", strerror(errno));
        hx_host_out_discard(png);
        return -1;
    }
    if (pid == 0) {
        char *const args[] = {"gnuplot", "-e", var, "workspace.gp", NULL};
        if (chdir(dir) != 0) {
            fprintf(stderr, "hx-workspace: %s: %s\n", dir, strerror(errno));
            _exit(126);
        }
        execvp(args[0], args);
        _exit(errno == ENOENT ? 127 : 126);
    }
    int st;
    while (waitpid(pid, &st, 0) < 0)
        if (errno != EINTR) {
            fprintf(stderr, "hx-workspace: waiting for gnuplot: %s\n", strerror(errno));
            hx_host_out_discard(png);
            return -1;
        }
    if (WIFEXITED(st) && WEXITSTATUS(st) == 127) {
        fprintf(stderr, "hx-workspace: gnuplot is not installed: no %s (the data and the script "
                        "are written)\n", png->name);
        hx_host_out_discard(png);
        return 1;
    }
    if (!WIFEXITED(st) || WEXITSTATUS(st) != 0) {
        fprintf(stderr, "hx-workspace: gnuplot failed on %s/workspace.gp (%s %d): no %s "
                        "written; the data and the script are kept\n", dir,
                WIFEXITED(st) ? "exit status" : "signal",
                WIFEXITED(st) ? WEXITSTATUS(st) : WTERMSIG(st), png->name);
        hx_host_out_discard(png);
        return -1;
    }
    /* a device (direct) cannot be read back */
    if (!png->direct && hx_host_png_complete(png->file) != 0) {
        fprintf(stderr, "hx-workspace: gnuplot wrote an incomplete PNG (disk full?): %s not "
                        "replaced\n", png->name);
        hx_host_out_discard(png);
        return -1;
    }
    return 0;
}

int main(int argc, char **argv)
{
    const char *out = ".";
    double dz = 2.0;
    int plot = 1;
    hx_kin_geometry g = hx_kin_default_geometry();
    const char *sets[argc / 2 + 1]; /* the --set values in order: every other argument at most */
    int n_sets = 0;
    for (int k = 1; k < argc; k++) {
        if (strcmp(argv[k], "--help") == 0 || strcmp(argv[k], "-h") == 0) {
            usage(stdout);
            /* a help that did not reach its reader (a full disk) is a failure */
            return hx_host_stdout_report("hx-workspace", "the help", true) != 0 ? 1 : 0;
        } else if ((strcmp(argv[k], "--out") == 0 || strcmp(argv[k], "--step") == 0 ||
                    strcmp(argv[k], "--set") == 0) && k + 1 == argc) {
            fprintf(stderr, "hx-workspace: %s needs a value (see --help)\n", argv[k]);
            return 2;
        } else if (strcmp(argv[k], "--out") == 0) {
            out = argv[++k];
            if (out[0] == '\0') {
                fprintf(stderr, "hx-workspace: --out: empty folder name\n");
                return 2;
            }
        } else if (strcmp(argv[k], "--step") == 0) {
            const char *v = argv[++k];
            char *end = NULL;
            errno = 0;
            dz = strtod(v, &end);
            if (end == v || *end != '\0' || errno != 0 || !(dz >= 0.1 && dz <= 50.0)) {
                fprintf(stderr, "hx-workspace: --step '%s': expected a number of mm in [0.1, 50]\n",
                        v);
                return 2;
            }
        } else if (strcmp(argv[k], "--no-plot") == 0) {
            plot = 0;
        } else if (strcmp(argv[k], "--set") == 0) {
            if (set_param(&g, argv[++k]) != 0)
                return 2;
            sets[n_sets++] = argv[k];
        } else {
            fprintf(stderr, "hx-workspace: unknown argument '%s'\n", argv[k]);
            usage(stderr);
            return 2;
        }
    }
    hx_kin_diag d;
    int rc = geometry_usable(&g, &d);
    if (rc != HX_OK) {
        report_geometry(sets, n_sets, rc, &d);
        /* out of reach is the robot's limit; anything else a value outside its domain */
        return rc == HX_EUNREACHABLE ? 1 : 2;
    }
    /* A closed standard output would make the first output file descriptor
     * 1, and the summary would be written into it. */
    if (fcntl(STDOUT_FILENO, F_GETFD) < 0) {
        fprintf(stderr, "hx-workspace: standard output: %s\n", strerror(errno));
        return 1;
    }
    if (make_dirs(out) != 0)
        return 1;

    printf("geometry: base R %.1f mm pair %.1f mm, plate R %.1f mm pair %.1f mm,\n"
           "          arm %.1f mm, rod %.1f mm, theta [%.1f, %.1f] deg, rod cone %.1f deg,"
           " home z %.1f mm\n",
           g.base_radius_mm, g.base_pair_spacing_mm, g.plate_radius_mm,
           g.plate_pair_spacing_mm, g.arm_mm, g.rod_mm, g.theta_min_rad[0] / DEG,
           g.theta_max_rad[0] / DEG, g.rod_cone_max_rad / DEG, g.home.z_mm);
    printf("home: theta %.2f deg, transmission %.3f, 1/cond %.4f\n", d.arm[0].theta_rad / DEG,
           d.min_transmission, d.inv_cond);

    /* z range over the centre, level plate. */
    hx_kin_reason why_top, why_bot;
    ray_ctx up = {g.home, {0, 0, 1}, 0}, down = {g.home, {0, 0, -1}, 0};
    double z_hi = g.home.z_mm + ray_limit(&g, ray_translate, &up, 400.0, 0.5, &why_top);
    double z_lo = g.home.z_mm - ray_limit(&g, ray_translate, &down, g.home.z_mm, 0.5, &why_bot);
    printf("z range at the centre (level): %.1f .. %.1f mm (%.1f mm; top: %s, bottom: %s)\n",
           z_lo, z_hi, z_hi - z_lo, reason_name(why_top), reason_name(why_bot));

    /* Tilt limits at home. */
    static const char *names[3] = {"alpha", "beta", "gamma"};
    printf("tilt limits at home (deg):");
    for (int e = 0; e < 3; e++) {
        ray_ctx cp = {g.home, {1.0, (double)e, 0}, 0}, cm = {g.home, {-1.0, (double)e, 0}, 0};
        hx_kin_reason wp, wm;
        double tp = ray_limit(&g, ray_euler, &cp, TILT_MAX_DEG, 0.5, &wp);
        double tm = ray_limit(&g, ray_euler, &cm, TILT_MAX_DEG, 0.5, &wm);
        printf(" %s -%.1f/+%.1f", names[e], tm, tp);
    }
    printf("; any horizontal axis >= %.1f\n", min_tilt_deg(&g, g.home));

    /* Slices. */
    /* The four files of the set; renamed into place together at the end. */
    enum { F_SLICES, F_RAYS, F_TRAJ, F_GP, F_COUNT };
    static const char *const fnames[F_COUNT] = {"workspace_slices.dat", "workspace_rays.dat",
                                                "workspace_traj.dat", "workspace.gp"};
    static hx_host_out of[F_COUNT];
    for (int i = 0; i < F_COUNT; i++)
        if (out_open(&of[i], out, fnames[i]) != 0) {
            hx_host_out_discard_set(of, F_COUNT);
            return 1;
        }
    hx_host_out *fs = &of[F_SLICES], *fr = &of[F_RAYS], *ft = &of[F_TRAJ], *fg = &of[F_GP];
    hx_host_out_printf(fs, "# z_mm r_in_mm r_out_mm min_tilt_deg  (level plate; r_in: a full "
                           "circle about the axis is reachable)\n");
    hx_host_out_printf(fr, "# boundary of the level-plate workspace, one block per z: "
                           "x_mm y_mm z_mm\n");
    int counts[4] = {0, 0, 0, 0}, nslices = 0;
    double best_r = 0.0, best_r_z = 0.0, vol_mm3 = 0.0;
    printf("\n   z mm   r_in mm  r_out mm  tilt deg\n");
    int first = 1;
    for (double z = ceil(z_lo / dz) * dz; z <= z_hi; z += dz) {
        hx_pose c = mkpose(0, 0, z, 0, 0, 0);
        if (!reachable(&g, &c, &d))
            continue;
        double rin = R_MAX_MM, rout = 0.0, area = 0.0, rprev = 0.0, r0 = 0.0;
        if (!first)
            hx_host_out_printf(fr, "\n\n");
        first = 0;
        for (int k = 0; k <= N_AZ; k++) {
            double az = 2.0 * M_PI * k / N_AZ;
            ray_ctx rc2 = {c, {cos(az), sin(az), 0}, 0};
            hx_kin_reason why;
            double r = k < N_AZ ? ray_limit(&g, ray_translate, &rc2, R_MAX_MM, 1.0, &why) : r0;
            if (k == 0)
                r0 = r;
            if (k < N_AZ) {
                counts[why]++;
                rin = fmin(rin, r);
                rout = fmax(rout, r);
            }
            if (k > 0)
                area += 0.5 * r * rprev * sin(2.0 * M_PI / N_AZ);
            rprev = r;
            hx_host_out_printf(fr, "%.2f %.2f %.2f\n", r * cos(az), r * sin(az), z);
        }
        vol_mm3 += area * dz;
        nslices++;
        double tilt = min_tilt_deg(&g, c);
        hx_host_out_printf(fs, "%.2f %.2f %.2f %.2f\n", z, rin, rout, tilt);
        if (fmod(z + 1e-6, 10.0) < dz - 1e-6 || dz >= 10.0)
            printf("  %6.1f  %7.1f  %7.1f  %7.1f\n", z, rin, rout, tilt);
        if (rin > best_r) {
            best_r = rin;
            best_r_z = z;
        }
    }
    printf("widest full circle: r %.1f mm at z %.1f mm; level-plate volume %.2f L\n", best_r,
           best_r_z, vol_mm3 * 1e-6);
    printf("boundary reasons (level slices, %d rays): no solution %d, joint limit %d, rod cone %d,"
           " open %d\n",
           counts[0] + counts[1] + counts[2] + counts[3], counts[1], counts[2], counts[3],
           counts[0]);

    /* The paper's trajectories. */
    traj_stats sw, hx;
    traj_init(&sw);
    traj_init(&hx);
    hx_host_out_printf(ft, "# x_mm y_mm z_mm  (block 0: height sweep, block 1: helix)\n");
    hx_traj_config traj = hx_traj_default_config(&g.home);
    for (int k = 0; k < traj.sweep_count; k++) {
        hx_pose p;
        hx_traj_sweep(&traj, k, &p);
        traj_add(&sw, &g, p, 1);
        hx_host_out_printf(ft, "%.2f %.2f %.2f\n", p.x_mm, p.y_mm, p.z_mm);
    }
    hx_host_out_printf(ft, "\n\n");
    for (int k = 0; k < HELIX_N; k++) {
        hx_pose p;
        hx_traj_helix(&traj, (float)k / (HELIX_N - 1), &p);
        traj_add(&hx, &g, p, k % 4 == 0);
        hx_host_out_printf(ft, "%.2f %.2f %.2f\n", p.x_mm, p.y_mm, p.z_mm);
    }
    printf("\n");
    traj_print("height sweep (60 poses)", &sw);
    traj_print("helix", &hx);

    hx_host_out_printf(fg,
            "# gnuplot script written by hx-workspace; run it in the output directory.\n"
            "set terminal pngcairo size 1400,1000 font ',10'\n"
            "# hx-workspace sets hx_png to a temporary name, renamed when complete\n"
            "set output (exists('hx_png') ? hx_png : 'workspace.png')\n"
            "set multiplot layout 2,2 title 'Hexa workspace (level plate): base R %.0f, "
            "plate R %.0f, arm %.0f, rod %.0f mm; theta [%.0f, %.0f] deg, cone %.0f deg'\n"
            "set grid\n"
            "set title 'Reachable radius per z slice'\n"
            "set xlabel 'z (mm)'; set ylabel 'radius (mm)'\n"
            "plot 'workspace_slices.dat' u 1:2 w l lw 2 t 'r_{in} (full circle)', \\\n"
            "     '' u 1:3 w l lw 2 t 'r_{out}', \\\n"
            "     'workspace_traj.dat' i 1 u 3:(sqrt($1**2+$2**2)) w l lw 3 t 'helix', \\\n"
            "     'workspace_traj.dat' i 0 u 3:(sqrt($1**2+$2**2)) w p pt 7 ps 0.6 t 'height sweep'\n"
            "set title 'Top view: boundary every 20 mm of z (colour: z), helix'\n"
            "set xlabel 'x (mm)'; set ylabel 'y (mm)'; set size ratio -1\n"
            "unset colorbox\n"
            "plot 'workspace_rays.dat' i 0:%d:%d u 1:2:3 w l lw 1.5 lc palette notitle, \\\n"
            "     'workspace_traj.dat' i 1 u 1:2 w l lw 3 lc rgb 'black' t 'helix'\n"
            "set size noratio\n"
            "set title 'Smallest tilt limit (any horizontal axis) at the slice centre'\n"
            "set xlabel 'z (mm)'; set ylabel 'tilt (deg)'\n"
            "plot 'workspace_slices.dat' u 1:4 w l lw 2 notitle\n"
            "set title 'Section y = 0 (x of the boundary) with the trajectories'\n"
            "set key outside right top\n"
            "set xlabel 'x (mm)'; set ylabel 'z (mm)'; set size ratio -1\n"
            "plot 'workspace_rays.dat' u ($0 == 0 ? $1 : 1/0):3 w p pt 7 ps 0.4 lc rgb 'blue' "
            "t 'boundary +x', \\\n"
            "     '' u ($0 == %d ? $1 : 1/0):3 w p pt 7 ps 0.4 lc rgb 'red' t 'boundary -x', \\\n"
            "     'workspace_traj.dat' i 1 u 1:3 w l lw 2 lc rgb 'black' t 'helix', \\\n"
            "     'workspace_traj.dat' i 0 u 1:3 w p pt 7 ps 0.6 lc rgb 'dark-green' "
            "t 'height sweep'\n"
            "unset multiplot\n",
            g.base_radius_mm, g.plate_radius_mm, g.arm_mm, g.rod_mm, g.theta_min_rad[0] / DEG,
            g.theta_max_rad[0] / DEG, g.rod_cone_max_rad / DEG, nslices - 1,
            (int)fmax(1.0, floor(20.0 / dz + 0.5)), N_AZ / 2);
    /* Every file of the set whole, and the summary delivered, before any
     * is renamed: a failure of either leaves the old files as they were. */
    char msg[2 * HX_HOST_OUT_PATH_MAX];
    for (int i = 0; i < F_COUNT; i++)
        if (hx_host_out_close(&of[i], msg, sizeof msg) != 0) {
            fprintf(stderr, "hx-workspace: %s; no file of the set was replaced\n", msg);
            hx_host_out_discard_set(of, F_COUNT);
            return 1;
        }
    printf("\nwrote %s/workspace_{slices,rays,traj}.dat and %s/workspace.gp\n", out, out);
    /* before the renames: a summary that cannot be delivered leaves the old
     * files in place */
    if (hx_host_stdout_report("hx-workspace", "the summary", false) != 0) {
        hx_host_out_discard_set(of, F_COUNT);
        return 1;
    }
    if (hx_host_out_commit_set(of, F_COUNT, msg, sizeof msg) != 0) {
        fprintf(stderr, "hx-workspace: %s\n", msg);
        hx_host_out_discard_set(of, F_COUNT);
        return 1;
    }
    if (!plot)
        return 0;
    /* the same for the PNG, which gnuplot makes from the files now in place */
    static hx_host_out png;
    int plotted = run_gnuplot(out, &png);
    if (plotted != 0)
        return plotted < 0 ? 1 : 0;
    printf("wrote %s/workspace.png\n", out);
    if (hx_host_stdout_report("hx-workspace", "the summary", false) != 0) {
        hx_host_out_discard(&png);
        return 1;
    }
    if (hx_host_out_commit(&png, msg, sizeof msg) != 0) {
        fprintf(stderr, "hx-workspace: %s\n", msg);
        hx_host_out_discard(&png);
        return 1;
    }
    return 0;
}
