/* fuzz_osim - libFuzzer target for the .osim reader (MSK_FUZZ=ON, clang):
 * any bytes must give a model or one error message, never a crash. */
#include <stddef.h>
#include <stdint.h>

#include "msk/osim.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    msk_error err;
    msk_model *m = msk_osim_read_memory((const char *)data, size, "fuzz", &err);
    if (m)
        msk_model_destroy(m);
    return 0;
}
