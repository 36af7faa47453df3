/*
 * hexa-sim's truth CSV (--truth-csv, hexa-sim --help): an output file of
 * hexavis/drivers/host_out.h, written under a temporary beside NAME
 * (.NAME.part-XXXXXX, unique to the run, beside the file a link NAME
 * names) and renamed over NAME when the run ends, so that NAME is never a
 * run cut short and no run touches what another left; a NAME that is not
 * a regular file (/dev/null, a FIFO) is written directly.  The header line
 * is written here, the rows by the simulator on out.f.  Host code, part of
 * the hexa-sim program.
 */
#ifndef HX_SIM_TRUTH_CSV_H
#define HX_SIM_TRUTH_CSV_H

#include "hexavis/drivers/host_out.h"

#include <stdbool.h>
#include <stddef.h>

/* Room for the messages: the name, the temporary's and a reason. */
#define HX_TRUTH_CSV_MSG_MAX (2 * HX_HOST_OUT_PATH_MAX + 200)

typedef struct hx_truth_csv {
    hx_host_out out;    /* out.f NULL: not open */
    char buf[1 << 20];  /* out.f's buffer: rows go out in large writes */
} hx_truth_csv;

/* Create the temporary (or open NAME itself, when direct) and write the
 * header line through to it, so that a file that takes no write
 * (/dev/full) is found now.  0, or -1 with msg ("truth CSV NAME: reason")
 * and nothing left behind. */
int hx_truth_csv_open(hx_truth_csv *c, const char *name, char *msg, size_t msg_size);

/* Close out.f; keep: rename the temporary over NAME, else remove it.  A
 * write that failed removes it too, leaving NAME as it was, but when the
 * rename fails it is left with the run's data in it.  0 (also when c is
 * not open), or -1 with msg naming what is left. */
int hx_truth_csv_close(hx_truth_csv *c, bool keep, char *msg, size_t msg_size);

#endif
