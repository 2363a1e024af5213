/* scale.c - OpenSim 4.3 ScaleTool with manual factors (spec section 4). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "msk/kinematics.h"
#include "msk/path.h"
#include "msk/scale.h"
#include "msk/skeleton.h"
#include "msk/tsv.h"

static void scale_vec(double v[3], const double s[3])
{
    for (int i = 0; i < 3; i++) v[i] *= s[i];
}

/* A LinearFunction(1, 0) translation is a degree of freedom, not a length. */
static int is_identity_linear(const msk_model *m, const msk_function *f)
{
    const double *p = m->fdata + f->adr;
    return f->type == MSK_FN_LINEAR && !f->has_multiplier && p[0] == 1.0 && p[1] == 0.0;
}

int msk_scale_translation_scales(const msk_model *m, const msk_joint *jt, int axis)
{
    if (jt->type != MSK_JOINT_CUSTOM || jt->parent_body == 0 || axis < 3 || axis > 5) return 0;
    return !is_identity_linear(m, &m->functions[jt->axes[axis].fn]);
}

static void multiply_function(msk_function *f, double factor)
{
    f->scale *= factor;
    f->has_multiplier = 1;
}

/* Offsets scale with the body each frame sits on; a CustomJoint's
 * translation functions with the parent body's factors along their axis.
 * Ground has no factors, so joints on ground keep their functions. */
static void scale_joint(msk_model *m, msk_joint *jt, const double *factors)
{
    const double *sp = factors + 3 * jt->parent_body, *sc = factors + 3 * jt->child_body;
    if (jt->parent_body > 0) scale_vec(jt->parent_pos, sp);
    scale_vec(jt->child_pos, sc);
    for (int i = 3; i < 6; i++) {
        if (!msk_scale_translation_scales(m, jt, i)) continue;
        const double *a = jt->axes[i].axis;
        multiply_function(&m->functions[jt->axes[i].fn], a[0] * sp[0] + a[1] * sp[1] + a[2] * sp[2]);
    }
}

static void scale_point(msk_model *m, msk_path_point *pt, const double *factors)
{
    const double *s = factors + 3 * pt->body;
    if (pt->type != MSK_POINT_MOVING) {
        scale_vec(pt->loc, s);
        return;
    }
    for (int a = 0; a < 3; a++)
        if (pt->move_coord[a] >= 0) multiply_function(&m->functions[pt->move_fn[a]], s[a]);
}

/* Muscle::postScale: l_opt and l_ts follow the path length at the default pose. */
static int rescale_muscle_lengths(msk_model *scaled, const msk_model *generic, msk_error *err)
{
    msk_data *dg = msk_data_create(generic), *ds = msk_data_create(scaled);
    if (!dg || !ds) {
        msk_data_destroy(dg);
        msk_data_destroy(ds);
        return msk_error_set(err, "out of memory");
    }
    msk_geometry(generic, dg);
    msk_geometry(scaled, ds);
    for (int i = 0; i < scaled->nmuscle; i++) {
        if (!(dg->length[i] > 0.0)) continue;
        double ratio = ds->length[i] / dg->length[i];
        scaled->muscles[i].l_opt *= ratio;
        scaled->muscles[i].l_ts *= ratio;
    }
    msk_data_destroy(dg);
    msk_data_destroy(ds);
    return MSK_OK;
}

static int check_factors(const msk_model *m, const double *factors, double target_mass,
                         msk_error *err)
{
    for (int b = 1; b < m->nbody; b++)
        for (int i = 0; i < 3; i++)
            if (!isfinite(factors[3 * b + i]) || factors[3 * b + i] == 0.0)
                return msk_error_set(err, "scale factor %c of body '%s' is %g (must be finite, non-zero)",
                                     "xyz"[i], MSK_NAME(m, m->bodies[b].name), factors[3 * b + i]);
    if (!isfinite(target_mass))
        return msk_error_set(err, "target mass is not finite");
    return MSK_OK;
}

msk_model *msk_scale(const msk_model *model, const double *factors,
                     double target_mass, msk_error *err)
{
    if (check_factors(model, factors, target_mass, err)) return NULL;
    msk_model *m = msk_model_copy(model);
    if (!m) { msk_error_set(err, "out of memory"); return NULL; }
    /* Body::scaleInertialProperties: the skeleton's ScaleTool shape rule, so
       that the dynamics differentiates exactly this map. */
    for (int b = 1; b < m->nbody; b++) {
        msk_body *body = &m->bodies[b];
        msk_shape_body(model, MSK_SHAPE_SCALETOOL, b, factors + 3 * b, &body->mass, body->com,
                       body->inertia);
        scale_vec(body->scale, factors + 3 * b);
    }
    for (int j = 0; j < m->njoint; j++) scale_joint(m, &m->joints[j], factors);
    for (int p = 0; p < m->npoint; p++) scale_point(m, &m->points[p], factors);
    for (int k = 0; k < m->nmarker; k++)
        scale_vec(m->markers[k].loc, factors + 3 * m->markers[k].body);
    if (target_mass > 0.0) {
        double k = target_mass / msk_model_total_mass(m);
        for (int b = 1; b < m->nbody; b++) {
            m->bodies[b].mass *= k;
            for (int i = 0; i < 6; i++) m->bodies[b].inertia[i] = k * m->bodies[b].inertia[i];
        }
    }
    if (rescale_muscle_lengths(m, model, err)) {
        msk_model_destroy(m);
        return NULL;
    }
    return m;
}

static int parse_axis_row(const msk_tsv *t, int row, double *f, msk_error *err)
{
    for (int i = 0; i < 3; i++) {
        if (msk_tsv_number(t, row, i + 1, &f[i], err)) return MSK_FAIL;
        if (f[i] == 0.0)
            return msk_error_set(err, "%s:%d: column '%s': a scale factor must be non-zero", t->name,
                                 t->line[row], t->header[i + 1]);
    }
    return MSK_OK;
}

int msk_scale_read_tsv(const msk_model *model, const char *path, double *factors,
                       msk_error *err)
{
    for (int i = 0; i < 3 * model->nbody; i++) factors[i] = 1.0;
    msk_tsv *t = msk_tsv_read(path, err);
    if (!t) return MSK_FAIL;
    int status = MSK_OK;
    if (t->ncol != 4 || strcmp(t->header[0], "body") || strcmp(t->header[1], "x") ||
        strcmp(t->header[2], "y") || strcmp(t->header[3], "z"))
        status = msk_error_set(err, "%s:1: expected the header 'body<TAB>x<TAB>y<TAB>z'", path);
    for (int r = 0; r < t->nrow && status == MSK_OK; r++) {
        const char *name = t->cells[r * t->ncol];
        int b = msk_model_body(model, name);
        if (b <= 0)
            status = msk_error_set(err, "%s:%d: unknown body '%s'", path, t->line[r], name);
        else
            status = parse_axis_row(t, r, factors + 3 * b, err);
    }
    msk_tsv_destroy(t);
    return status;
}
