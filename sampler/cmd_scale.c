/* cmd_scale.c - `sampler scale`: manual scale factors (and optionally the
 * subject's mass) applied like OpenSim's ScaleTool, written back as .osim. */
#include <stdio.h>
#include <stdlib.h>

#include "msk/model.h"
#include "msk/osim.h"
#include "msk/scale.h"
#include "sampler.h"

int sampler_scale(const char *model_path, const char *scales_path,
                  double target_mass, const char *out_path, FILE *out,
                  msk_error *err)
{
    int status = MSK_FAIL;
    double *factors = NULL;
    msk_model *scaled = NULL;
    msk_model *m = msk_osim_read(model_path, err);
    if (!m)
        return MSK_FAIL;
    factors = malloc((size_t)m->nbody * 3 * sizeof *factors);
    if (!factors) {
        msk_error_set(err, "out of memory");
        goto done;
    }
    if (msk_scale_read_tsv(m, scales_path, factors, err))
        goto done;
    scaled = msk_scale(m, factors, target_mass, err);
    if (!scaled)
        goto done;
    if (msk_osim_write(scaled, out_path, err))
        goto done;
    fprintf(out, "%s: %d bodies, total mass %.10g kg\n", out_path,
            scaled->nbody, msk_model_total_mass(scaled));
    status = MSK_OK;
done:
    if (scaled)
        msk_model_destroy(scaled);
    free(factors);
    msk_model_destroy(m);
    return status;
}
