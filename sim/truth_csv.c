/* The truth CSV; see truth_csv.h. */
#include "truth_csv.h"

#include "dyn.h"

#include <stdio.h>
#include <string.h>

int hx_truth_csv_open(hx_truth_csv *c, const char *name, char *msg, size_t msg_size)
{
    char why[HX_TRUTH_CSV_MSG_MAX];
    if (hx_host_out_open(&c->out, name, NULL, why, sizeof why) != 0) {
        snprintf(msg, msg_size, "truth CSV %s", why);
        return -1;
    }
    hx_host_out *o = &c->out;
    setvbuf(o->f, c->buf, _IOFBF, sizeof c->buf);
    hx_host_out_printf(o, "sync,sim_t_s,x_mm,y_mm,z_mm,alpha_deg,beta_deg,gamma_deg");
    for (int i = 1; i <= HX_DYN_ARMS; i++)
        hx_host_out_printf(o, ",arm%d_deg", i);
    for (int i = 1; i <= HX_DYN_ARMS; i++)
        hx_host_out_printf(o, ",motor%d_deg", i);
    hx_host_out_printf(o, ",pose_valid\n");
    if (hx_host_out_flush(o) != 0) {
        hx_host_out_error(o, why, sizeof why);
        snprintf(msg, msg_size, "truth CSV %s", why);
        hx_host_out_discard(o);
        return -1;
    }
    return 0;
}

int hx_truth_csv_close(hx_truth_csv *c, bool keep, char *msg, size_t msg_size)
{
    hx_host_out *o = &c->out;
    if (!keep || o->file[0] == '\0') {
        hx_host_out_discard(o);
        return 0;
    }
    char why[HX_TRUTH_CSV_MSG_MAX];
    if (hx_host_out_close(o, why, sizeof why) != 0) {
        hx_host_out_discard(o);
        snprintf(msg, msg_size, "truth CSV %s%s", why,
                 o->direct ? "" : " (the file is as it was, the rows written are removed)");
        return -1;
    }
    if (hx_host_out_commit(o, why, sizeof why) == 0)
        return 0;
    /* a rename that failed leaves the temporary pending; a directory sync
     * that failed, nothing: the CSV is in place */
    snprintf(msg, msg_size, "truth CSV %s%s", why,
             o->file[0] != '\0' ? ": the run's data is left there" : "");
    return -1;
}
