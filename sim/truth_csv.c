/* The truth CSV; see truth_csv.h. */
#include "truth_csv.h"

#include <errno.h>
#include <string.h>

int hx_truth_csv_open(hx_truth_csv *c, const char *name, char *msg, size_t msg_size)
{
    snprintf(c->name, sizeof c->name, "%s", name);
    snprintf(c->part, sizeof c->part, "%s.part", name);
    c->f = fopen(c->part, "w");
    if (c->f == NULL) {
        snprintf(msg, msg_size, "cannot create the truth CSV %s (as %s): %s", c->name, c->part,
                 strerror(errno));
        return -1;
    }
    setvbuf(c->f, c->buf, _IOFBF, sizeof c->buf);
    fputs("sync,sim_t_s,x_mm,y_mm,z_mm,alpha_deg,beta_deg,gamma_deg", c->f);
    for (int i = 1; i <= HX_DYN_ARMS; i++)
        fprintf(c->f, ",arm%d_deg", i);
    for (int i = 1; i <= HX_DYN_ARMS; i++)
        fprintf(c->f, ",motor%d_deg", i);
    fputs(",pose_valid\n", c->f);
    return 0;
}

int hx_truth_csv_close(hx_truth_csv *c, bool keep, char *msg, size_t msg_size)
{
    if (c->f == NULL)
        return 0;
    bool bad = ferror(c->f) != 0;
    bad |= fclose(c->f) != 0;
    c->f = NULL;
    if (keep && !bad) {
        if (rename(c->part, c->name) == 0)
            return 0;
        snprintf(msg, msg_size, "truth CSV %s: cannot rename %s to it (%s): the data is left "
                 "there", c->name, c->part, strerror(errno));
        return -1;
    }
    remove(c->part);
    if (!keep)
        return 0;
    snprintf(msg, msg_size, "truth CSV %s: write failed (%s removed)", c->name, c->part);
    return -1;
}
