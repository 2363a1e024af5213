/* test_osim_roundtrip.c - a scaled model written as .osim and read back has
 * the same geometry (every muscle's l_mt and moment arms at random poses) and
 * the same muscle parameters as the scaled model in memory. The read-back
 * model takes its muscle topology from the generic model (spec 3b defines it
 * there; recomputed on the scaled file the 1e-4 m threshold can flip). */
#define _POSIX_C_SOURCE 200809L
#include <unistd.h>

#include "msk/kinematics.h"
#include "msk/path.h"
#include "msk/scale.h"
#include "test_util.h"

static double max_geometry_difference(const msk_model *a, const msk_model *b, test_rng *rng)
{
    msk_data *da = msk_data_create(a), *db = msk_data_create(b);
    double worst = 0.0;
    TEST_CHECK(a->nmuscle_coord == b->nmuscle_coord, "topology changed: %d vs %d pairs",
               a->nmuscle_coord, b->nmuscle_coord);
    for (int pose = 0; pose < 100 && a->nmuscle_coord == b->nmuscle_coord; pose++) {
        for (int k = 0; k < a->ncoord; k++) da->q[k] = db->q[k] = test_uniform(rng, -0.8, 0.8);
        msk_geometry(a, da);
        msk_geometry(b, db);
        for (int i = 0; i < a->nmuscle; i++) worst = fmax(worst, fabs(da->length[i] - db->length[i]));
        for (int i = 0; i < a->nmuscle_coord; i++)
            worst = fmax(worst, fabs(da->moment_arm[i] - db->moment_arm[i]));
    }
    msk_data_destroy(da);
    msk_data_destroy(db);
    return worst;
}

int main(void)
{
    msk_model *g = test_read_generic();
    test_rng rng = {99};
    char out[64];
    snprintf(out, sizeof out, "/tmp/msk_roundtrip_%ld.osim", (long)getpid());
    double worst = 0.0, worst_param = 0.0;
    for (int trial = 0; trial < 3; trial++) {
        double *f = malloc(sizeof *f * 3 * (size_t)g->nbody);
        for (int i = 0; i < 3 * g->nbody; i++) f[i] = test_uniform(&rng, 0.8, 1.2);
        msk_error err;
        msk_model *s = msk_scale(g, f, trial == 0 ? 0.0 : 70.0 + trial, &err);
        TEST_CHECK(s != NULL, "scale: %s", s ? "" : err.message);
        int written = s && msk_osim_write(s, out, &err) == MSK_OK;
        TEST_CHECK(written, "write: %s", err.message);
        msk_model *r = written ? msk_osim_read(out, &err) : NULL;
        TEST_CHECK(!written || r, "read back: %s", err.message);
        if (r && msk_path_topology_copy(r, g, &err)) {
            TEST_CHECK(0, "topology copy: %s", err.message);
            msk_model_destroy(r);
            r = NULL;
        }
        if (r) {
            worst = fmax(worst, max_geometry_difference(s, r, &rng));
            for (int i = 0; i < s->nmuscle; i++) {
                worst_param = fmax(worst_param, fabs(s->muscles[i].l_opt - r->muscles[i].l_opt));
                worst_param = fmax(worst_param, fabs(s->muscles[i].l_ts - r->muscles[i].l_ts));
            }
            for (int b = 1; b < s->nbody; b++)
                worst_param = fmax(worst_param, fabs(s->bodies[b].mass - r->bodies[b].mass));
        }
        msk_model_destroy(r);
        msk_model_destroy(s);
        free(f);
    }
    remove(out);
    printf("3 scaled models written and read back: max geometry difference %.3g m, max parameter difference %.3g\n",
           worst, worst_param);
    TEST_CHECK(worst == 0.0, "geometry differs after the round trip by %.3g m", worst);
    TEST_CHECK(worst_param == 0.0, "parameters differ after the round trip by %.3g", worst_param);
    msk_model_destroy(g);
    return test_finish("test_osim_roundtrip");
}
