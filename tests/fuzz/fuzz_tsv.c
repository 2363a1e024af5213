/* fuzz_tsv - libFuzzer target for the TSV reader (MSK_FUZZ=ON, clang). */
#include <stddef.h>
#include <stdint.h>

#include "msk/tsv.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    msk_error err;
    msk_tsv *t = msk_tsv_read_memory((const char *)data, size, "fuzz", &err);
    if (!t)
        return 0;
    for (int r = 0; r < t->nrow; r++)
        for (int c = 0; c < t->ncol; c++) {
            double v;
            msk_tsv_number(t, r, c, &v, &err);
        }
    msk_tsv_destroy(t);
    return 0;
}
