/* read_model.c - reading the model a subcommand works on. */
#include "msk/osim.h"
#include "msk/path.h"
#include "msk/plan.h"
#include "sampler.h"

/* The topology of `m` by the plan's rule and ranges. */
static int apply_plan(msk_model *m, const char *plan_path, msk_error *err)
{
    msk_plan plan;
    int status = msk_plan_load(&plan, plan_path, m, err);
    if (!status) status = msk_plan_topology(&plan, m, err);
    msk_plan_free(&plan);
    return status;
}

msk_model *sampler_read_model(const char *model_path, const char *generic_path, const char *plan_path,
                              msk_error *err)
{
    msk_model *m = msk_osim_read(model_path, err);
    if (!m || (!generic_path && !plan_path)) return m;
    msk_model *generic = generic_path ? msk_osim_read(generic_path, err) : NULL;
    int status = generic_path && !generic ? MSK_FAIL : MSK_OK;
    if (!status && plan_path) status = apply_plan(generic ? generic : m, plan_path, err);
    if (!status && generic) {
        status = msk_path_topology_copy(m, generic, err);
        if (status) msk_error_prefix(err, "%s: ", generic_path);
    }
    msk_model_destroy(generic);
    if (status) {
        msk_model_destroy(m);
        return NULL;
    }
    return m;
}
