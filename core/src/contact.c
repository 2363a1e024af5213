/* contact.c - contact spheres and gait parameters (contact.h); the force law
 * itself is written once, in skeleton_pass.h. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "msk/contact.h"
#include "msk/tsv.h"
#include "skeleton_internal.h"

static const char *const gait_names[] = {"none", "sprint", "running"};

int msk_contact_gait_parse(const char *name, msk_contact_gait *gait, msk_error *err)
{
    for (int g = 0; g < 3; g++)
        if (!strcmp(name, gait_names[g])) {
            *gait = (msk_contact_gait)g;
            return MSK_OK;
        }
    return msk_error_set(err, "unknown contact '%s' (none, sprint or running)", name);
}

const char *msk_contact_gait_name(msk_contact_gait gait)
{
    return gait >= MSK_CONTACT_NONE && gait <= MSK_CONTACT_RUNNING ? gait_names[gait] : "?";
}

/* predictive-simulation.md section 2: the authors' two external functions
 * differ only in stiffness; cf, bd, bv are OpenSim's defaults. */
void msk_contact_gait_params(msk_contact_gait gait, msk_contact_params *p)
{
    p->stiffness = gait == MSK_CONTACT_SPRINT ? 1.6e6 : 1.0e6;
    p->dissipation = 2.0;
    p->static_friction = 0.8;
    p->dynamic_friction = 0.8;
    p->viscous_friction = 0.5;
    p->transition_velocity = 0.2;
    p->constant_contact_force = 1e-5;
    p->hertz_smoothing = 300.0;
    p->hunt_crossley_smoothing = 50.0;
}

static int foot_of(const char *body)
{
    size_t n = strlen(body);
    if (n >= 2 && !strcmp(body + n - 2, "_r")) return 0;
    if (n >= 2 && !strcmp(body + n - 2, "_l")) return 1;
    return -1;
}

static int read_sphere(const msk_model *m, const msk_tsv *t, int r, const int col[6],
                       msk_contact_sphere *s, msk_error *err)
{
    const char *name = t->cells[r * t->ncol + col[0]], *body = t->cells[r * t->ncol + col[1]];
    if (strlen(name) >= sizeof s->name)
        return msk_error_set(err, "%s:%d: column 'name': '%s' is longer than %zu characters", t->name,
                             t->line[r], name, sizeof s->name - 1);
    strcpy(s->name, name);
    s->body = msk_model_body(m, body);
    if (s->body <= 0)
        return msk_error_set(err, "%s:%d: column 'body': the model has no body '%s'", t->name, t->line[r], body);
    s->foot = foot_of(body);
    if (s->foot < 0)
        return msk_error_set(err, "%s:%d: column 'body': '%s' is on no side (name must end in _r or _l)",
                             t->name, t->line[r], body);
    for (int e = 0; e < 3; e++)
        if (msk_tsv_number(t, r, col[2 + e], &s->loc[e], err)) return MSK_FAIL;
    if (msk_tsv_number(t, r, col[5], &s->radius, err)) return MSK_FAIL;
    if (!(s->radius > 0.0))
        return msk_error_set(err, "%s:%d: column 'radius': %g is not positive", t->name, t->line[r], s->radius);
    return MSK_OK;
}

msk_contact_set *msk_contact_read(const msk_model *m, const char *path, msk_contact_gait gait,
                                  msk_error *err)
{
    static const char *const names[6] = {"name", "body", "x", "y", "z", "radius"};
    msk_tsv *t = msk_tsv_read(path, err);
    if (!t) return NULL;
    int col[6];
    for (int i = 0; i < 6; i++)
        if ((col[i] = msk_tsv_column(t, names[i])) < 0) {
            msk_error_set(err, "%s: no column '%s' (expected name body x y z radius)", path, names[i]);
            msk_tsv_destroy(t);
            return NULL;
        }
    msk_contact_set *c = calloc(1, sizeof *c);
    if (c) c->spheres = calloc((size_t)t->nrow + 1, sizeof *c->spheres);
    if (!c || !c->spheres) {
        msk_contact_destroy(c);
        msk_tsv_destroy(t);
        msk_error_set(err, "out of memory");
        return NULL;
    }
    msk_contact_gait_params(gait, &c->params);
    for (int r = 0; r < t->nrow; r++)
        if (read_sphere(m, t, r, col, &c->spheres[c->nsphere++], err)) {
            msk_contact_destroy(c);
            msk_tsv_destroy(t);
            return NULL;
        }
    msk_tsv_destroy(t);
    return c;
}

void msk_contact_destroy(msk_contact_set *c)
{
    if (!c) return;
    free(c->spheres);
    free(c);
}

void msk_contact_sphere_force(const msk_contact_params *p, double radius, const double c[3],
                              const double w[3], const double v0[3], double point[3],
                              double force[3])
{
    skeleton_contact_force_value(p, radius, c, w, v0, point, force);
}
