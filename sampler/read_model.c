/* read_model.c - reading the model a subcommand works on. */
#include "msk/osim.h"
#include "msk/path.h"
#include "sampler.h"

msk_model *sampler_read_model(const char *model_path, const char *generic_path,
                              msk_error *err)
{
    msk_model *m = msk_osim_read(model_path, err);
    if (!m || !generic_path) return m;
    msk_model *generic = msk_osim_read(generic_path, err);
    int status = generic ? msk_path_topology_copy(m, generic, err) : MSK_FAIL;
    if (generic && status) msk_error_prefix(err, "%s: ", generic_path);
    msk_model_destroy(generic);
    if (status) {
        msk_model_destroy(m);
        return NULL;
    }
    return m;
}
