/* test_mirror.c - every _r muscle equals its _l twin at the mirrored state
 * (spec 3b): names swapped, leg and arm angles unchanged, pelvis_list,
 * pelvis_rotation, pelvis_tz, lumbar_bending, lumbar_rotation negated, and
 * moment arms about those negated. Also the twins' coordinate and body lists
 * mirror each other. */
#include "msk/kinematics.h"
#include "msk/path.h"
#include "msk/scale.h"
#include "test_util.h"

#define TOLERANCE 1e-12

/* Index of the name with _r and _l swapped (itself when it has no side). */
static int twin_index(const msk_model *m, const char *name,
                      int (*lookup)(const msk_model *, const char *))
{
    char buf[256];
    size_t n = strlen(name);
    if (n >= sizeof buf) return -1;
    memcpy(buf, name, n + 1);
    if (n > 2 && buf[n - 2] == '_' && (buf[n - 1] == 'r' || buf[n - 1] == 'l'))
        buf[n - 1] = buf[n - 1] == 'r' ? 'l' : 'r';
    return lookup(m, buf);
}

static double mirror_sign(const char *coord)
{
    static const char *negated[] = {"pelvis_list", "pelvis_rotation", "pelvis_tz",
                                    "lumbar_bending", "lumbar_rotation"};
    for (size_t i = 0; i < sizeof negated / sizeof negated[0]; i++)
        if (strcmp(coord, negated[i]) == 0) return -1.0;
    return 1.0;
}

typedef struct mirror_map { int *body, *coord, *muscle; double *sign; } mirror_map;

static mirror_map build_map(const msk_model *m)
{
    mirror_map map = {malloc(sizeof(int) * (size_t)m->nbody), malloc(sizeof(int) * (size_t)m->ncoord),
                      malloc(sizeof(int) * (size_t)m->nmuscle), malloc(sizeof(double) * (size_t)m->ncoord)};
    for (int b = 0; b < m->nbody; b++) map.body[b] = twin_index(m, MSK_NAME(m, m->bodies[b].name), msk_model_body);
    map.body[0] = 0;
    for (int k = 0; k < m->ncoord; k++) {
        const char *name = MSK_NAME(m, m->coords[k].name);
        map.coord[k] = twin_index(m, name, msk_model_coordinate);
        map.sign[k] = mirror_sign(name);
    }
    for (int i = 0; i < m->nmuscle; i++) map.muscle[i] = twin_index(m, MSK_NAME(m, m->muscles[i].name), msk_model_muscle);
    return map;
}

static void check_topology(const msk_model *m, const mirror_map *map, int r, int l)
{
    const msk_muscle *a = &m->muscles[r], *b = &m->muscles[l];
    TEST_CHECK(a->ncoord == b->ncoord && a->nbody == b->nbody, "%s and %s: different topology",
               MSK_NAME(m, a->name), MSK_NAME(m, b->name));
    if (a->ncoord != b->ncoord || a->nbody != b->nbody) return;
    for (int c = 0; c < a->ncoord; c++)
        TEST_CHECK(map->coord[m->muscle_coords[a->coord_adr + c]] == m->muscle_coords[b->coord_adr + c],
                   "%s coordinate %d does not mirror", MSK_NAME(m, a->name), c);
    for (int c = 0; c < a->nbody; c++)
        TEST_CHECK(map->body[m->muscle_bodies[a->body_adr + c]] == m->muscle_bodies[b->body_adr + c],
                   "%s body %d does not mirror", MSK_NAME(m, a->name), c);
}

/* Geometry of model `g` scaled by `factors` at pose q. */
static msk_data *evaluate(const msk_model *g, const double *factors, const double *q,
                          msk_model **scaled)
{
    msk_error err;
    *scaled = msk_scale(g, factors, 0.0, &err);
    if (!*scaled) { fprintf(stderr, "FAIL: %s\n", err.message); exit(1); }
    msk_data *d = msk_data_create(*scaled);
    memcpy(d->q, q, sizeof *q * (size_t)g->ncoord);
    msk_geometry(*scaled, d);
    return d;
}

static double compare_twins(const msk_model *m, const mirror_map *map, const msk_data *d,
                            const msk_data *dm, int r)
{
    int l = map->muscle[r];
    const msk_muscle *a = &m->muscles[r], *b = &m->muscles[l];
    double worst = fabs(d->length[r] - dm->length[l]);
    TEST_CHECK(worst <= TOLERANCE, "%s length %.17g vs twin %.17g", MSK_NAME(m, a->name),
               d->length[r], dm->length[l]);
    for (int c = 0; c < a->ncoord && c < b->ncoord; c++) {
        int k = m->muscle_coords[a->coord_adr + c];
        double diff = fabs(d->moment_arm[a->coord_adr + c] - map->sign[k] * dm->moment_arm[b->coord_adr + c]);
        if (diff > worst) worst = diff;
        TEST_CHECK(diff <= TOLERANCE, "%s moment arm %s: %.17g vs twin %.17g", MSK_NAME(m, a->name),
                   MSK_NAME(m, m->coords[k].name), d->moment_arm[a->coord_adr + c],
                   dm->moment_arm[b->coord_adr + c]);
    }
    return worst;
}

int main(void)
{
    msk_model *g = test_read_generic();
    mirror_map map = build_map(g);
    int pairs = 0;
    for (int i = 0; i < g->nmuscle; i++) {
        const char *name = MSK_NAME(g, g->muscles[i].name);
        size_t n = strlen(name);
        if (n < 2 || strcmp(name + n - 2, "_r")) continue;
        TEST_CHECK(map.muscle[i] >= 0, "%s has no twin", name);
        if (map.muscle[i] >= 0) { check_topology(g, &map, i, map.muscle[i]); pairs++; }
    }
    TEST_CHECK(pairs == 46, "expected 46 twin pairs, found %d", pairs);

    test_rng rng = {7};
    double *f = malloc(sizeof *f * 3 * (size_t)g->nbody), *fm = malloc(sizeof *fm * 3 * (size_t)g->nbody);
    double *q = malloc(sizeof *q * (size_t)g->ncoord), *qm = malloc(sizeof *qm * (size_t)g->ncoord);
    double worst = 0.0;
    for (int sample = 0; sample < 50; sample++) {
        for (int b = 0; b < 3 * g->nbody; b++) f[b] = test_uniform(&rng, 0.8, 1.2);
        for (int k = 0; k < g->ncoord; k++) q[k] = test_uniform(&rng, -0.6, 0.6);
        for (int b = 0; b < g->nbody; b++) memcpy(fm + 3 * map.body[b], f + 3 * b, 3 * sizeof *f);
        for (int k = 0; k < g->ncoord; k++) qm[map.coord[k]] = map.sign[k] * q[k];
        msk_model *s, *sm;
        msk_data *d = evaluate(g, f, q, &s), *dm = evaluate(g, fm, qm, &sm);
        for (int i = 0; i < g->nmuscle; i++) {
            const char *name = MSK_NAME(g, g->muscles[i].name);
            size_t n = strlen(name);
            if (map.muscle[i] < 0 || n < 2 || strcmp(name + n - 2, "_r")) continue;
            double w = compare_twins(s, &map, d, dm, i);
            if (w > worst) worst = w;
        }
        msk_data_destroy(d);
        msk_data_destroy(dm);
        msk_model_destroy(s);
        msk_model_destroy(sm);
    }
    printf("46 twin pairs x 50 random mirrored states: max |difference| = %.3g m\n", worst);
    free(f); free(fm); free(q); free(qm);
    free(map.body); free(map.coord); free(map.muscle); free(map.sign);
    msk_model_destroy(g);
    return test_finish("test_mirror");
}
