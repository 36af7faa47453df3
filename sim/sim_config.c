/* hexa-sim settings; see sim_config.h and sim/hexa-sim.ini. */
#include "sim_config.h"

#include "truth.h"

#include "hexavis/ini.h"
#include "hexavis/status.h"

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

void hx_sim_default_config(hx_sim_config *c)
{
    memset(c, 0, sizeof *c);
    snprintf(c->iface, sizeof c->iface, "vcan0");
    for (int i = 0; i < HX_SIM_NODES; i++)
        c->node_ids[i] = i + 1;
    c->mode = HX_SIM_REALTIME;
    c->step_us = 1000;
    c->steps_per_sync = 1;
    c->rated_torque_nm = 0.32f;
    c->csp_kp_nm_per_rad = 0.05f;
    c->csp_kd_nms = 0.0005f;
    c->seed = 1;
    snprintf(c->truth_name, sizeof c->truth_name, "%s", HX_TRUTH_DEFAULT_NAME);
    c->truth = true;
    c->truth_every = 1;
    c->dyn = hx_dyn_default_config();
}

static void msg(char *err, size_t size, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(err, size, fmt, ap);
    va_end(ap);
}

int hx_sim_parse_nodes(const char *s, int ids[HX_SIM_NODES])
{
    int tmp[HX_SIM_NODES];
    const char *p = s;
    for (int i = 0; i < HX_SIM_NODES; i++) {
        char *end;
        long v = strtol(p, &end, 0);
        if (end == p || v < 1 || v > 127)
            return -1;
        for (int j = 0; j < i; j++)
            if (tmp[j] == v)
                return -1;
        tmp[i] = (int)v;
        while (*end == ' ' || *end == '\t')
            end++;
        if (i < HX_SIM_NODES - 1) {
            if (*end != ',')
                return -1;
            p = end + 1;
        } else if (*end != '\0') {
            return -1;
        }
    }
    memcpy(ids, tmp, sizeof tmp);
    return 0;
}

static int parse_kind(const char *s, hx_sim_fault_kind *k)
{
    static const struct { const char *name; hx_sim_fault_kind kind; } kinds[] = {
        {"emcy", HX_SIM_FAULT_EMCY},           {"fault", HX_SIM_FAULT_EMCY},
        {"no-heartbeat", HX_SIM_FAULT_NO_HEARTBEAT},
        {"sdo-abort", HX_SIM_FAULT_SDO_ABORT}, {"silent", HX_SIM_FAULT_SILENT},
    };
    for (size_t i = 0; i < sizeof kinds / sizeof kinds[0]; i++)
        if (strcasecmp(s, kinds[i].name) == 0) {
            *k = kinds[i].kind;
            return 0;
        }
    return -1;
}

static int parse_trigger(const char *s, hx_sim_trigger *t, uint64_t *at_ms)
{
    if (strcasecmp(s, "usr1") == 0 || strcasecmp(s, "sigusr1") == 0) {
        *t = HX_SIM_ON_USR1;
        return 0;
    }
    if (strcasecmp(s, "usr2") == 0 || strcasecmp(s, "sigusr2") == 0) {
        *t = HX_SIM_ON_USR2;
        return 0;
    }
    char *end;
    unsigned long long v = strtoull(s, &end, 10);
    if (end == s || *end != '\0' || s[0] == '-')
        return -1;
    *t = HX_SIM_AT_TIME;
    *at_ms = v;
    return 0;
}

static int parse_u32(const char *s, uint32_t *out)
{
    char *end;
    if (s[0] == '-' || s[0] == '\0')
        return -1;
    unsigned long long v = strtoull(s, &end, 0);
    if (*end != '\0' || v > 0xFFFFFFFFull)
        return -1;
    *out = (uint32_t)v;
    return 0;
}

int hx_sim_parse_fault(const char *spec, hx_sim_fault *f, char *err, size_t err_size)
{
    char buf[96];
    if (strlen(spec) >= sizeof buf) {
        msg(err, err_size, "fault spec '%s' too long", spec);
        return -1;
    }
    snprintf(buf, sizeof buf, "%s", spec);
    memset(f, 0, sizeof *f);
    char *node = buf, *kind = strchr(buf, ':');
    if (kind == NULL)
        goto bad;
    *kind++ = '\0';
    char *code = strchr(kind, ':');
    if (code != NULL)
        *code++ = '\0';
    char *when = strchr(kind, '@');
    if (when != NULL)
        *when++ = '\0';
    char *end;
    long id = strtol(node, &end, 0);
    if (end == node || *end != '\0' || id < 1 || id > 127)
        goto bad;
    f->node_id = (int)id;
    if (parse_kind(kind, &f->kind) != 0)
        goto bad;
    if (when != NULL && parse_trigger(when, &f->trigger, &f->at_ms) != 0)
        goto bad;
    if (code != NULL && parse_u32(code, &f->code) != 0)
        goto bad;
    return 0;
bad:
    msg(err, err_size,
        "bad fault '%s' (want NODE:KIND[@MS|@usr1|@usr2][:CODE], KIND emcy, no-heartbeat, "
        "sdo-abort or silent)",
        spec);
    return -1;
}

/* ---- the INI keys ---- */

typedef enum {
    K_FLOAT, K_INT, K_U32, K_U64, K_BOOL, K_STR16, K_STR64, K_PATH, K_NODES, K_MODE
} key_type;

typedef struct key_def {
    const char *section, *key;
    key_type type;
    size_t offset;
} key_def;

#define C(f) offsetof(hx_sim_config, f)
#define D(f) (offsetof(hx_sim_config, dyn) + offsetof(hx_dyn_config, f))
static const key_def keys[] = {
    {"bus", "iface", K_STR16, C(iface)},
    {"bus", "nodes", K_NODES, C(node_ids)},
    {"sim", "mode", K_MODE, C(mode)},
    {"sim", "step_us", K_U32, C(step_us)},
    {"sim", "steps_per_sync", K_U32, C(steps_per_sync)},
    {"sim", "seed", K_U64, C(seed)},
    {"sim", "die_after_ms", K_U64, C(die_after_ms)},
    {"sim", "verbose", K_BOOL, C(verbose)},
    {"drive", "rated_torque_nm", K_FLOAT, C(rated_torque_nm)},
    {"drive", "csp_kp_nm_per_rad", K_FLOAT, C(csp_kp_nm_per_rad)},
    {"drive", "csp_kd_nms", K_FLOAT, C(csp_kd_nms)},
    {"truth", "enabled", K_BOOL, C(truth)},
    {"truth", "name", K_STR64, C(truth_name)},
    {"truth", "every", K_U32, C(truth_every)},
    {"truth", "csv", K_PATH, C(truth_csv)},
    {"dynamics", "max_substep_s", K_FLOAT, D(max_substep_s)},
    {"dynamics", "velocity_iterations", K_INT, D(velocity_iterations)},
    {"dynamics", "position_iterations", K_INT, D(position_iterations)},
    {"dynamics", "gravity_mps2", K_FLOAT, D(gravity_mps2)},
    {"dynamics", "plate_coupling", K_BOOL, D(plate_coupling)},
    {"dynamics", "max_torque_nm", K_FLOAT, D(max_torque_nm)},
    {"dynamics", "encoder_counts_per_rev", K_U32, D(encoder_counts_per_rev)},
    {"dynamics", "gear_ratio", K_FLOAT, D(gear_ratio)},
    {"dynamics", "rotor_inertia_kgm2", K_FLOAT, D(rotor_inertia_kgm2)},
    {"dynamics", "arm_mass_kg", K_FLOAT, D(arm_mass_kg)},
    {"dynamics", "rod_mass_kg", K_FLOAT, D(rod_mass_kg)},
    {"dynamics", "plate_mass_kg", K_FLOAT, D(plate_mass_kg)},
    {"dynamics", "plate_inertia_x_kgm2", K_FLOAT, D(plate_inertia_kgm2[0])},
    {"dynamics", "plate_inertia_y_kgm2", K_FLOAT, D(plate_inertia_kgm2[1])},
    {"dynamics", "plate_inertia_z_kgm2", K_FLOAT, D(plate_inertia_kgm2[2])},
    {"dynamics", "motor_coulomb_nm", K_FLOAT, D(motor_coulomb_nm)},
    {"dynamics", "motor_viscous_nms", K_FLOAT, D(motor_viscous_nms)},
    {"dynamics", "arm_coulomb_nm", K_FLOAT, D(arm_coulomb_nm)},
    {"dynamics", "arm_viscous_nms", K_FLOAT, D(arm_viscous_nms)},
    {"dynamics", "backlash_rad", K_FLOAT, D(backlash_rad)},
    {"dynamics", "gear_stiffness_nm_per_rad", K_FLOAT, D(gear_stiffness_nm_per_rad)},
    {"dynamics", "gear_damping_nms", K_FLOAT, D(gear_damping_nms)},
    {"disturbances", "mesh_error_rad", K_FLOAT, D(mesh_error_rad)},
    {"disturbances", "mesh_periods_per_rev", K_FLOAT, D(mesh_periods_per_rev)},
    {"disturbances", "vib_torque_nm", K_FLOAT, D(vib_torque_nm)},
    {"disturbances", "vib_corr_s", K_FLOAT, D(vib_corr_s)},
};
#undef C
#undef D

typedef struct ini_ctx {
    hx_sim_config *c;
    unsigned fault_seen; /* bit i: [fault<i+1>] seen */
    bool geometry_seen;  /* the socket axes must follow a changed geometry */
    char why[200];
} ini_ctx;

static int set_key(hx_sim_config *c, const key_def *k, const char *v, char *why, size_t n)
{
    char *p = (char *)c + k->offset;
    switch (k->type) {
    case K_FLOAT: {
        float f;
        if (hx_ini_parse_float(v, &f) != HX_OK) {
            msg(why, n, "'%s' is not a finite number", v);
            return -1;
        }
        memcpy(p, &f, sizeof f);
        return 0;
    }
    case K_INT: {
        int32_t i;
        if (hx_ini_parse_int(v, &i) != HX_OK) {
            msg(why, n, "'%s' is not a whole number", v);
            return -1;
        }
        int iv = (int)i;
        memcpy(p, &iv, sizeof iv);
        return 0;
    }
    case K_U32: {
        uint32_t u;
        if (parse_u32(v, &u) != 0) {
            msg(why, n, "'%s' is not a whole number 0..4294967295", v);
            return -1;
        }
        memcpy(p, &u, sizeof u);
        return 0;
    }
    case K_U64: {
        char *end;
        unsigned long long u = strtoull(v, &end, 0);
        if (v[0] == '\0' || v[0] == '-' || *end != '\0') {
            msg(why, n, "'%s' is not a whole number >= 0", v);
            return -1;
        }
        uint64_t u64 = u;
        memcpy(p, &u64, sizeof u64);
        return 0;
    }
    case K_BOOL: {
        bool b;
        if (hx_ini_parse_bool(v, &b) != HX_OK) {
            msg(why, n, "'%s' is not true/false", v);
            return -1;
        }
        memcpy(p, &b, sizeof b);
        return 0;
    }
    case K_STR16:
    case K_STR64: {
        size_t cap = k->type == K_STR16 ? 16u : 64u;
        if (strlen(v) >= cap || v[0] == '\0') {
            msg(why, n, "'%s' is empty or longer than %zu characters", v, cap - 1u);
            return -1;
        }
        memcpy(p, v, strlen(v) + 1u);
        return 0;
    }
    case K_PATH: /* may be empty: none */
        if (strlen(v) >= HX_SIM_PATH_MAX) {
            msg(why, n, "'%s' is longer than %d characters", v, HX_SIM_PATH_MAX - 1);
            return -1;
        }
        memcpy(p, v, strlen(v) + 1u);
        return 0;
    case K_NODES:
        if (hx_sim_parse_nodes(v, c->node_ids) != 0) {
            msg(why, n, "'%s' is not six distinct node-IDs 1..127 separated by commas", v);
            return -1;
        }
        return 0;
    case K_MODE:
        if (strcmp(v, "realtime") == 0)
            c->mode = HX_SIM_REALTIME;
        else if (strcmp(v, "lockstep") == 0)
            c->mode = HX_SIM_LOCKSTEP;
        else {
            msg(why, n, "mode '%s' is neither realtime nor lockstep", v);
            return -1;
        }
        return 0;
    }
    return -1;
}

static int fault_key(ini_ctx *x, const char *section, const char *key, const char *v)
{
    char *end;
    long i = strtol(section + 5, &end, 10);
    if (section[5] < '1' || section[5] > '9' || *end != '\0' || i < 1 || i > HX_SIM_FAULTS_MAX) {
        msg(x->why, sizeof x->why, "unknown section [%s] (faults are [fault1]..[fault%d])",
            section, HX_SIM_FAULTS_MAX);
        return -1;
    }
    hx_sim_fault *f = &x->c->faults[i - 1];
    if (!(x->fault_seen & (1u << (i - 1)))) {
        memset(f, 0, sizeof *f);
        x->fault_seen |= 1u << (i - 1);
        if (x->c->n_faults < i)
            x->c->n_faults = (int)i;
    }
    if (strcmp(key, "node") == 0) {
        int32_t id;
        if (hx_ini_parse_int(v, &id) != HX_OK || id < 1 || id > 127) {
            msg(x->why, sizeof x->why, "node '%s' is not a node-ID 1..127", v);
            return -1;
        }
        f->node_id = (int)id;
    } else if (strcmp(key, "kind") == 0) {
        if (parse_kind(v, &f->kind) != 0) {
            msg(x->why, sizeof x->why,
                "kind '%s' is not emcy, no-heartbeat, sdo-abort or silent", v);
            return -1;
        }
    } else if (strcmp(key, "at") == 0) {
        if (parse_trigger(v, &f->trigger, &f->at_ms) != 0) {
            msg(x->why, sizeof x->why, "at '%s' is not a time in ms, usr1 or usr2", v);
            return -1;
        }
    } else if (strcmp(key, "code") == 0) {
        if (parse_u32(v, &f->code) != 0) {
            msg(x->why, sizeof x->why, "code '%s' is not a whole number", v);
            return -1;
        }
    } else {
        msg(x->why, sizeof x->why, "unknown key '%s' in [%s] (node, kind, at, code)", key,
            section);
        return -1;
    }
    return 0;
}

static int on_key(void *ctx, const char *section, const char *key, const char *value,
                  unsigned line)
{
    ini_ctx *x = ctx;
    (void)line;
    if (strncmp(section, "fault", 5) == 0)
        return fault_key(x, section, key, value) == 0 ? HX_OK : HX_EINVAL;
    if (strcmp(section, "geometry") == 0) {
        if (hx_kin_geometry_set(&x->c->dyn.geometry, key, value) == HX_OK) {
            x->geometry_seen = true;
            return HX_OK;
        }
        msg(x->why, sizeof x->why,
            "'%s = %s': not a geometry key of kinematics.h with a number "
            "(see sim/hexa-sim.ini)", key, value);
        return HX_EINVAL;
    }
    bool section_known = false;
    for (size_t i = 0; i < sizeof keys / sizeof keys[0]; i++) {
        if (strcmp(keys[i].section, section) != 0)
            continue;
        section_known = true;
        if (strcmp(keys[i].key, key) == 0)
            return set_key(x->c, &keys[i], value, x->why, sizeof x->why) == 0 ? HX_OK
                                                                              : HX_EINVAL;
    }
    if (section_known)
        msg(x->why, sizeof x->why, "unknown key '%s' in [%s]", key, section);
    else
        msg(x->why, sizeof x->why, "unknown section [%s] (key '%s')", section, key);
    return HX_EINVAL;
}

int hx_sim_config_ini(hx_sim_config *c, const char *file, const char *text, size_t len,
                      char *err, size_t err_size)
{
    ini_ctx x = {.c = c};
    char scratch[1024];
    hx_ini_error ie = {0, NULL};
    int rc = hx_ini_parse(text, len, scratch, sizeof scratch, on_key, &x, &ie);
    if (rc == HX_OK) {
        for (int i = 0; i < c->n_faults; i++)
            if (!(x.fault_seen & (1u << i))) {
                msg(err, err_size, "%s: [fault%d] missing (faults are numbered from 1 up)",
                    file, i + 1);
                return -1;
            }
        if (x.geometry_seen && (hx_kin_center_sockets(&c->dyn.geometry) != HX_OK ||
                                hx_kin_check_geometry(&c->dyn.geometry) != HX_OK)) {
            msg(err, err_size, "%s: [geometry] does not describe a Hexa that can reach "
                "its home pose", file);
            return -1;
        }
        return 0;
    }
    const char *why = x.why[0] != '\0' ? x.why : (ie.what != NULL ? ie.what : hx_status_str(rc));
    if (ie.line != 0)
        msg(err, err_size, "%s:%u: %s", file, ie.line, why);
    else
        msg(err, err_size, "%s: %s", file, why);
    return -1;
}

int hx_sim_config_check(const hx_sim_config *c, char *err, size_t err_size)
{
    if (c->step_us == 0 || c->step_us > 1000000u) {
        msg(err, err_size, "step_us %u is not 1..1000000", (unsigned)c->step_us);
        return -1;
    }
    if (c->steps_per_sync == 0 || c->steps_per_sync > 100000u) {
        msg(err, err_size, "steps_per_sync %u is not 1..100000", (unsigned)c->steps_per_sync);
        return -1;
    }
    if (c->truth_every == 0) {
        msg(err, err_size, "truth every must be >= 1");
        return -1;
    }
    if (!(c->rated_torque_nm > 0.0f)) {
        msg(err, err_size, "rated_torque_nm must be > 0");
        return -1;
    }
    if (c->truth_name[0] != '/') {
        msg(err, err_size, "truth name '%s' must start with '/'", c->truth_name);
        return -1;
    }
    for (int i = 0; i < c->n_faults; i++) {
        const hx_sim_fault *f = &c->faults[i];
        bool known = false;
        for (int j = 0; j < HX_SIM_NODES; j++)
            known |= c->node_ids[j] == f->node_id;
        if (!known) {
            msg(err, err_size, "fault %d: node %d is not one of the simulated nodes", i + 1,
                f->node_id);
            return -1;
        }
        if (f->kind == HX_SIM_FAULT_EMCY && f->code > 0xFFFFu) {
            msg(err, err_size, "fault %d: EMCY code 0x%X is not 16-bit", i + 1,
                (unsigned)f->code);
            return -1;
        }
    }
    return 0;
}
