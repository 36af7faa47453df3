/*
 * hexa-sim's truth CSV (--truth-csv, hexa-sim --help): written as
 * NAME.part and renamed to NAME when the run ends, so that NAME is never
 * a run cut short.  The header line is written here, the rows by the
 * simulator on f.  Host code, part of the hexa-sim program.
 */
#ifndef HX_SIM_TRUTH_CSV_H
#define HX_SIM_TRUTH_CSV_H

#include "sim_config.h"

#include <stdbool.h>
#include <stddef.h>
#include <stdio.h>

/* Room for the messages: the two names and a reason. */
#define HX_TRUTH_CSV_MSG_MAX (2 * HX_SIM_PATH_MAX + 160)

typedef struct hx_truth_csv {
    FILE *f;                        /* on part; NULL when not open */
    char name[HX_SIM_PATH_MAX];     /* the final name */
    char part[HX_SIM_PATH_MAX + 8]; /* NAME.part, what is written */
    char buf[1 << 20];              /* f's buffer: rows go out in large writes */
} hx_truth_csv;

/* Create NAME.part and write the header line.  0, or -1 with msg
 * ("cannot create the truth CSV NAME (as NAME.part): reason"). */
int hx_truth_csv_open(hx_truth_csv *c, const char *name, char *msg, size_t msg_size);

/* Close f; keep: rename NAME.part to NAME, else remove it.  A write that
 * failed removes NAME.part too, but when the rename fails NAME.part is left
 * with the run's data in it.  0 (also when c is not open), or -1 with msg
 * naming what is left. */
int hx_truth_csv_close(hx_truth_csv *c, bool keep, char *msg, size_t msg_size);

#endif
