/* Detection settings: defaults, names and the INI reader (detect.h). */
#include "detect.h"

#include "hexavis/status.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

static const char *const marker_names[HX_MARKER_COUNT] = {"blue", "red", "yellow", "green"};

const char *hx_marker_name(int id)
{
    return id >= 0 && id < HX_MARKER_COUNT ? marker_names[id] : "?";
}

const char *hx_detect_status_str(hx_detect_status status)
{
    switch (status) {
    case HX_DETECT_OK: return "ok";
    case HX_DETECT_MISSING: return "missing";
    case HX_DETECT_DUPLICATE: return "duplicate";
    case HX_DETECT_AMBIGUOUS: return "ambiguous";
    }
    return "?";
}

hx_detect_config hx_detect_default_config(void)
{
    hx_detect_config c;
    memset(&c, 0, sizeof c);
    c.kind = HX_DETECT_COLOUR;
    const hx_hsv_range blue = {100, 130, 100, 255, 60, 255};
    const hx_hsv_range red = {170, 10, 100, 255, 60, 255};
    const hx_hsv_range yellow = {20, 35, 100, 255, 60, 255};
    const hx_hsv_range green = {45, 85, 100, 255, 60, 255};
    c.hsv[HX_MARKER_BLUE] = blue;
    c.hsv[HX_MARKER_RED] = red;
    c.hsv[HX_MARKER_YELLOW] = yellow;
    c.hsv[HX_MARKER_GREEN] = green;
    c.min_area_px = 20.0f;
    c.max_area_px = 40000.0f;
    c.min_circularity = 0.6f;
    c.min_axis_ratio = 0.3f;
    c.max_fill_error = 0.2f;
    c.max_colour_overlap = 0.3f;
    c.border_margin_px = 1.0f;
    c.open_kernel_px = 3;
    for (int i = 0; i < HX_MARKER_COUNT; i++)
        c.tag_id[i] = i;
    c.max_hamming = 1;
    c.min_decision_margin = 30.0f;
    c.quad_decimate = 1.0f;
    c.threads = 1;
    return c;
}

static int set_u8(uint8_t *dst, const char *value, int max, const char **why)
{
    int32_t v;
    if (hx_ini_parse_int(value, &v) != HX_OK || v < 0 || v > max) {
        *why = max == 179 ? "expected a whole number 0..179 (OpenCV hue)"
                          : "expected a whole number 0..255";
        return HX_EINVAL;
    }
    *dst = (uint8_t)v;
    return HX_OK;
}

/* expected: what the key takes, as the message says it ("expected ...") */
static int set_float(float *dst, const char *value, float lo, float hi, const char *expected,
                     const char **why)
{
    float v;
    if (hx_ini_parse_float(value, &v) != HX_OK || !(v >= lo && v <= hi)) {
        *why = expected;
        return HX_EINVAL;
    }
    *dst = v;
    return HX_OK;
}

static int set_int(int *dst, const char *value, int lo, int hi, const char *expected,
                   const char **why)
{
    int32_t v;
    if (hx_ini_parse_int(value, &v) != HX_OK || v < lo || v > hi) {
        *why = expected;
        return HX_EINVAL;
    }
    *dst = (int)v;
    return HX_OK;
}

/* The hx_marker_id of "marker.<colour>", or -1. */
static int marker_of_section(const char *section)
{
    if (strncmp(section, "marker.", 7) != 0)
        return -1;
    for (int i = 0; i < HX_MARKER_COUNT; i++)
        if (strcmp(section + 7, marker_names[i]) == 0)
            return i;
    return -1;
}

int hx_detect_config_set(hx_detect_config *cfg, const char *section, const char *key,
                         const char *value, const char **why)
{
    const char *dummy;
    if (why == NULL)
        why = &dummy;
    *why = NULL;
    if (cfg == NULL || section == NULL || key == NULL || value == NULL) {
        *why = "internal: NULL argument";
        return HX_EINVAL;
    }
    if (strncmp(section, "marker.", 7) == 0) {
        int id = marker_of_section(section);
        if (id < 0) {
            *why = "unknown marker: expected marker.blue, .red, .yellow or .green";
            return HX_EINVAL;
        }
        hx_hsv_range *r = &cfg->hsv[id];
        if (strcmp(key, "h_min") == 0) return set_u8(&r->h_min, value, 179, why);
        if (strcmp(key, "h_max") == 0) return set_u8(&r->h_max, value, 179, why);
        if (strcmp(key, "s_min") == 0) return set_u8(&r->s_min, value, 255, why);
        if (strcmp(key, "s_max") == 0) return set_u8(&r->s_max, value, 255, why);
        if (strcmp(key, "v_min") == 0) return set_u8(&r->v_min, value, 255, why);
        if (strcmp(key, "v_max") == 0) return set_u8(&r->v_max, value, 255, why);
        if (strcmp(key, "tag_id") == 0) return set_int(&cfg->tag_id[id], value, 0, 586, "expected a tag36h11 ID, 0..586", why);
        *why = "unknown key: expected h_min, h_max, s_min, s_max, v_min, v_max or tag_id";
        return HX_EINVAL;
    }
    if (strcmp(section, "detect") != 0)
        return 1;
    if (strcmp(key, "kind") == 0) {
        if (strcmp(value, "colour") == 0 || strcmp(value, "color") == 0)
            cfg->kind = HX_DETECT_COLOUR;
        else if (strcmp(value, "apriltag") == 0)
            cfg->kind = HX_DETECT_APRILTAG;
        else {
            *why = "expected colour or apriltag";
            return HX_EINVAL;
        }
        return HX_OK;
    }
    const struct {
        const char *key;
        float *dst;
        float lo, hi;
        const char *expected;
    } floats[] = {
        {"min_area_px", &cfg->min_area_px, 0.0f, 1e8f, "expected a number of px^2, 0..1e8"},
        {"max_area_px", &cfg->max_area_px, 0.0f, 1e8f, "expected a number of px^2, 0..1e8"},
        {"min_circularity", &cfg->min_circularity, 0.0f, 1.0f, "expected a number 0..1"},
        {"min_axis_ratio", &cfg->min_axis_ratio, 0.0f, 1.0f, "expected a number 0..1"},
        {"max_fill_error", &cfg->max_fill_error, 0.0f, 1.0f, "expected a number 0..1"},
        {"max_colour_overlap", &cfg->max_colour_overlap, 0.0f, 1.0f, "expected a number 0..1"},
        {"border_margin_px", &cfg->border_margin_px, 0.0f, 1000.0f,
         "expected a number of px, 0..1000"},
        {"min_decision_margin", &cfg->min_decision_margin, 0.0f, 1e6f, "expected a number 0..1e6"},
        {"quad_decimate", &cfg->quad_decimate, 1.0f, 16.0f, "expected a number 1..16"},
    };
    const struct {
        const char *key;
        int *dst;
        int lo, hi;
        const char *expected;
    } ints[] = {
        {"open_kernel_px", &cfg->open_kernel_px, 0, 31, "expected a whole number of px, 0..31"},
        {"max_hamming", &cfg->max_hamming, 0, 2, "expected a whole number 0..2"},
        {"threads", &cfg->threads, 1, 64, "expected a whole number 1..64"},
    };
    for (size_t k = 0; k < sizeof floats / sizeof floats[0]; k++)
        if (strcmp(key, floats[k].key) == 0)
            return set_float(floats[k].dst, value, floats[k].lo, floats[k].hi, floats[k].expected,
                             why);
    for (size_t k = 0; k < sizeof ints / sizeof ints[0]; k++)
        if (strcmp(key, ints[k].key) == 0)
            return set_int(ints[k].dst, value, ints[k].lo, ints[k].hi, ints[k].expected, why);
    *why = "unknown key in [detect]";
    return HX_EINVAL;
}

/* hx_detect_config_check(), with the line each marker's tag_id was read
 * from (0: not read, its default) when the settings came from a file. */
static int check(const hx_detect_config *d, const char *name,
                 const unsigned tag_line[HX_MARKER_COUNT], char *msg, size_t msg_size)
{
    if (name == NULL)
        name = "<text>";
    if (d->min_area_px > d->max_area_px) {
        snprintf(msg, msg_size, "%s: [detect] min_area_px (%g) is above max_area_px (%g): no "
                                "blob area can pass; min_area_px must be <= max_area_px",
                 name, (double)d->min_area_px, (double)d->max_area_px);
        return HX_EINVAL;
    }
    if (d->open_kernel_px > 0 && d->open_kernel_px % 2 == 0) {
        snprintf(msg, msg_size, "%s: [detect] open_kernel_px = %d: must be 0 (off) or odd", name,
                 d->open_kernel_px);
        return HX_EINVAL;
    }
    for (int i = 0; i < HX_MARKER_COUNT; i++) {
        const hx_hsv_range *r = &d->hsv[i];
        const char *ch = r->s_min > r->s_max ? "s" : r->v_min > r->v_max ? "v" : NULL;
        if (ch != NULL) {
            snprintf(msg, msg_size, "%s: [marker.%s] %s_min (%d) is above %s_max (%d): the "
                                    "range is empty; %s_min must be <= %s_max",
                     name, hx_marker_name(i), ch, ch[0] == 's' ? r->s_min : r->v_min, ch,
                     ch[0] == 's' ? r->s_max : r->v_max, ch, ch);
            return HX_EINVAL;
        }
    }
    /* A tag found is given to one marker only: the other would be "missing". */
    for (int i = 0; i < HX_MARKER_COUNT; i++)
        for (int j = i + 1; j < HX_MARKER_COUNT; j++) {
            if (d->tag_id[i] != d->tag_id[j])
                continue;
            /* the line that made the clash: the later of the two */
            const int late = tag_line[j] >= tag_line[i] ? j : i, early = late == j ? i : j;
            if (tag_line[late] == 0u)
                snprintf(msg, msg_size, "%s: [marker.%s] and [marker.%s] have the same tag_id "
                                        "%d: each marker needs a tag of its own",
                         name, hx_marker_name(i), hx_marker_name(j), d->tag_id[i]);
            else
                snprintf(msg, msg_size, "%s:%u: [marker.%s] tag_id = %d is [marker.%s]'s too%s: "
                                        "each marker needs a tag of its own",
                         name, tag_line[late], hx_marker_name(late), d->tag_id[i],
                         hx_marker_name(early), tag_line[early] == 0u ? " (its default)" : "");
            return HX_EINVAL;
        }
    return HX_OK;
}

int hx_detect_config_check(const hx_detect_config *d, const char *name, char *msg,
                           size_t msg_size)
{
    static const unsigned no_lines[HX_MARKER_COUNT];
    return check(d, name, no_lines, msg, msg_size);
}

typedef struct load_ctx {
    hx_vision_ini_setter set;
    void *cfg;
    const char *unknown_section;
    const char *why;
    char what[160]; /* "[section] key = value" of the line refused */
    unsigned tag_line[HX_MARKER_COUNT];
} load_ctx;

static int load_key(void *vctx, const char *section, const char *key, const char *value,
                    unsigned line)
{
    load_ctx *ctx = vctx;
    int rc = ctx->set(ctx->cfg, section, key, value, &ctx->why);
    if (rc != HX_OK)
        snprintf(ctx->what, sizeof ctx->what, "[%.40s] %.40s = %.60s: ", section, key, value);
    if (rc == 1) {
        ctx->why = ctx->unknown_section;
        return HX_EINVAL;
    }
    int id;
    if (rc == HX_OK && strcmp(key, "tag_id") == 0 && (id = marker_of_section(section)) >= 0)
        ctx->tag_line[id] = line;
    return rc;
}

int hx_vision_ini_load(hx_vision_ini_setter set, void *cfg, const hx_detect_config *detect,
                       const char *unknown_section, const char *text, size_t len,
                       const char *name, char *msg, size_t msg_size)
{
    char scratch[1100];
    load_ctx ctx = {set, cfg, unknown_section, NULL, "", {0}};
    hx_ini_error err = {0, NULL};
    if (set == NULL || cfg == NULL || detect == NULL || text == NULL)
        return HX_EINVAL;
    int rc = hx_ini_parse(text, len, scratch, sizeof scratch, load_key, &ctx, &err);
    if (rc != HX_OK) {
        if (msg != NULL && msg_size > 0u)
            snprintf(msg, msg_size, "%s:%u: %s%s", name != NULL ? name : "<text>", err.line,
                     ctx.why != NULL ? ctx.what : "",
                     ctx.why != NULL ? ctx.why
                                     : (err.what != NULL ? err.what : hx_status_str(rc)));
        return rc;
    }
    return check(detect, name, ctx.tag_line, msg, msg_size);
}

static int set_detect(void *cfg, const char *section, const char *key, const char *value,
                      const char **why)
{
    return hx_detect_config_set(cfg, section, key, value, why);
}

int hx_detect_config_load(hx_detect_config *cfg, const char *text, size_t len,
                          const char *name, char *msg, size_t msg_size)
{
    return hx_vision_ini_load(set_detect, cfg, cfg,
                              "unknown section: expected [detect] or [marker.<colour>]", text,
                              len, name, msg, msg_size);
}
