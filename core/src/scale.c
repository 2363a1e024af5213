/* scale.c - OpenSim 4.3 ScaleTool with manual factors (spec section 4). */
#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "msk/kinematics.h"
#include "msk/path.h"
#include "msk/scale.h"
#include "msk/tsv.h"

/* SimTK::isNumericallyEqual: relative to max(|a|, |b|, 1), tolerance
 * SignificantReal = eps^(7/8). */
static int numerically_equal(double a, double b)
{
    double scale = fmax(fmax(fabs(a), fabs(b)), 1.0);
    return fabs(a - b) <= scale * pow(DBL_EPSILON, 0.875);
}

/* Index of the smallest diagonal moment; ties go to x, then y. */
static int cylinder_axis(const double I[6])
{
    if (I[0] <= I[1]) return I[0] <= I[2] ? 0 : 2;
    return I[1] <= I[2] ? 1 : 2;
}

/* Body::scaleInertialProperties: mass scaled by |sx sy sz|; the inertia
 * exactly when the factors are equal, else as a cylinder along the axis of
 * least inertia. */
static void scale_mass_properties(msk_body *b, const double s[3])
{
    double m0 = b->mass, ms = fabs(s[0] * s[1] * s[2]);
    double *I = b->inertia;
    b->mass *= ms;
    if (b->mass <= DBL_EPSILON) {
        for (int i = 0; i < 6; i++) I[i] = 0.0;
        return;
    }
    if (numerically_equal(s[0], s[1]) && numerically_equal(s[1], s[2])) {
        for (int i = 0; i < 6; i++) I[i] = I[i] * ms * (s[0] * s[0]);
        return;
    }
    int axis = cylinder_axis(I);
    double term = 2.0 * I[axis] / m0;
    double radius = term < 0.0 ? 0.0 : sqrt(term);
    int oa = axis == 0 ? 1 : 0;
    term = 12.0 * (I[oa] - 0.25 * m0 * radius * radius) / m0;
    double length = term < 0.0 ? 0.0 : sqrt(term);
    length *= s[axis];
    int o1 = (axis + 1) % 3, o2 = (axis + 2) % 3;
    if (o1 > o2) { int t = o1; o1 = o2; o2 = t; }
    double rad_sqr = radius * s[o1] * radius * s[o2];
    double side = b->mass * ((length * length / 12.0) + 0.25 * rad_sqr);
    I[axis] = 0.5 * b->mass * rad_sqr;
    I[o1] = side;
    I[o2] = side;
    I[3] = I[3] * (s[0] * s[1]) * ms;
    I[4] = I[4] * (s[0] * s[2]) * ms;
    I[5] = I[5] * (s[1] * s[2]) * ms;
}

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
    if (jt->type != MSK_JOINT_CUSTOM || jt->parent_body == 0) return;
    for (int i = 3; i < 6; i++) {
        msk_function *f = &m->functions[jt->axes[i].fn];
        if (is_identity_linear(m, f)) continue;
        const double *a = jt->axes[i].axis;
        multiply_function(f, a[0] * sp[0] + a[1] * sp[1] + a[2] * sp[2]);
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
    for (int b = 1; b < m->nbody; b++) {
        msk_body *body = &m->bodies[b];
        scale_vec(body->com, factors + 3 * b);
        scale_mass_properties(body, factors + 3 * b);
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
