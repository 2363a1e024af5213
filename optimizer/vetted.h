/* vetted.h - reads weights/NAME/vetted.json (validator run's list of the
 * networks later stages may use) with a scanner for exactly that format:
 * top-level "model_sha256", "muscles": [{"muscle", "file", "sha256", ...}],
 * "failed": [{"muscle", "reason"}]; every other member is skipped. */
#ifndef MSK_OPTIMIZER_VETTED_H
#define MSK_OPTIMIZER_VETTED_H

#include "msk/error.h"

typedef struct vetted_entry {
    char muscle[128];
    char file[256];
    char sha256[65];
    char reason[256];            /* failed entries                          */
} vetted_entry;

typedef struct vetted {
    char model_sha256[65];
    int n, nfailed;
    vetted_entry *muscles, *failed;
} vetted;

/* Reads path; a missing file or one not in the format is an error naming
 * the file (and the byte offset). */
int vetted_read(const char *path, vetted *v, msk_error *err);
void vetted_free(vetted *v);

/* The passed entry of a muscle, or NULL. */
const vetted_entry *vetted_find(const vetted *v, const char *muscle);
/* The failed entry of a muscle, or NULL. */
const vetted_entry *vetted_find_failed(const vetted *v, const char *muscle);

#endif
