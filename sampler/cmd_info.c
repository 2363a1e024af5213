/* cmd_info.c - `sampler info`: what a model contains, as tab-separated
 * sections (a title line "<section>\t<count>", a header, rows), so that both a
 * person and a script can read it. */
#include <stdio.h>

#include "msk/model.h"
#include "msk/osim.h"
#include "sampler.h"

static const char *muscle_type_name(msk_muscle_type t)
{
    switch (t) {
    case MSK_MUSCLE_THELEN2003: return "Thelen2003Muscle";
    case MSK_MUSCLE_MILLARD2012: return "Millard2012EquilibriumMuscle";
    case MSK_MUSCLE_DEGROOTE2016: return "DeGrooteFregly2016Muscle";
    }
    return "?";
}

static const char *body_name(const msk_model *m, int b)
{
    return b >= 0 && b < m->nbody ? MSK_NAME(m, m->bodies[b].name) : "-";
}

static const char *joint_name(const msk_model *m, int j)
{
    return j >= 0 && j < m->njoint ? MSK_NAME(m, m->joints[j].name) : "-";
}

/* Comma-separated names from an index list. */
static void print_list(FILE *out, const msk_model *m, const int *idx, int n,
                       int is_body)
{
    if (n == 0)
        fputc('-', out);
    for (int i = 0; i < n; i++) {
        const char *name = is_body ? body_name(m, idx[i])
                           : idx[i] >= 0 && idx[i] < m->ncoord
                               ? MSK_NAME(m, m->coords[idx[i]].name)
                               : "?";
        fprintf(out, "%s%s", i ? "," : "", name);
    }
}

static void print_bodies(FILE *out, const msk_model *m)
{
    fprintf(out, "bodies\t%d\nbody\tmass\tparent\tjoint\n", m->nbody);
    for (int b = 0; b < m->nbody; b++) {
        const msk_body *body = &m->bodies[b];
        fprintf(out, "%s\t%.10g\t%s\t%s\n", MSK_NAME(m, body->name), body->mass,
                body_name(m, body->parent), joint_name(m, body->joint));
    }
}

static void print_coordinates(FILE *out, const msk_model *m)
{
    fprintf(out, "coordinates\t%d\n"
                 "coordinate\tjoint\tunit\tmin\tmax\tdefault\tclamped\tlocked\n",
            m->ncoord);
    for (int k = 0; k < m->ncoord; k++) {
        const msk_coordinate *c = &m->coords[k];
        fprintf(out, "%s\t%s\t%s\t%.10g\t%.10g\t%.10g\t%s\t%s\n",
                MSK_NAME(m, c->name), joint_name(m, c->joint),
                msk_coordinate_unit(m, k), c->range[0], c->range[1],
                c->default_value, c->clamped ? "yes" : "no",
                c->locked ? "yes" : "no");
    }
}

static void print_muscles(FILE *out, const msk_model *m)
{
    fprintf(out, "muscles\t%d\nmuscle\ttype\tmax_isometric_force\t"
                 "optimal_fiber_length\ttendon_slack_length\tpoints\t"
                 "coordinates\tbodies\n",
            m->nmuscle);
    for (int i = 0; i < m->nmuscle; i++) {
        const msk_muscle *mu = &m->muscles[i];
        fprintf(out, "%s\t%s\t%.10g\t%.10g\t%.10g\t%d\t", MSK_NAME(m, mu->name),
                muscle_type_name(mu->type), mu->f_iso, mu->l_opt, mu->l_ts,
                mu->npoint);
        print_list(out, m, m->muscle_coords + mu->coord_adr, mu->ncoord, 0);
        fputc('\t', out);
        print_list(out, m, m->muscle_bodies + mu->body_adr, mu->nbody, 1);
        fputc('\n', out);
    }
}

/* Path forces (PathActuator, PathSpring, other classes): geometry only, so
 * their own section; the muscle stages never see them. */
static void print_path_forces(FILE *out, const msk_model *m)
{
    fprintf(out, "path_forces\t%d\npath_force\tclass\tpoints\tcoordinates\tbodies\n",
            m->npath_force);
    for (int i = 0; i < m->npath_force; i++) {
        const msk_path_force *pf = &m->path_forces[i];
        fprintf(out, "%s\t%s\t%d\t", MSK_NAME(m, pf->name), MSK_NAME(m, pf->class_name),
                pf->path.npoint);
        print_list(out, m, m->path_force_coords + pf->path.coord_adr, pf->path.ncoord, 0);
        fputc('\t', out);
        print_list(out, m, m->path_force_bodies + pf->path.body_adr, pf->path.nbody, 1);
        fputc('\n', out);
    }
}

int sampler_info(const char *model_path, const char *generic_path, const char *plan_path, FILE *out,
                 msk_error *err)
{
    msk_model *m = sampler_read_model(model_path, generic_path, plan_path, err);
    if (!m)
        return MSK_FAIL;
    fprintf(out, "model\t%s\t%s\n", MSK_NAME(m, m->model_name), model_path);
    fprintf(out, "counts\tbodies\t%d\tjoints\t%d\tcoordinates\t%d\tmuscles\t%d\t"
                 "muscle_coordinates\t%d\tmuscle_bodies\t%d\tpath_points\t%d\t"
                 "markers\t%d\tcontact_geometry\t%d\tcontact_forces\t%d\t"
                 "path_forces\t%d\ttotal_mass\t%.10g\n",
            m->nbody, m->njoint, m->ncoord, m->nmuscle, m->nmuscle_coord,
            m->nmuscle_body, m->npoint, m->nmarker, m->ngeometry, m->ncontact,
            m->npath_force, msk_model_total_mass(m));
    fputc('\n', out);
    print_bodies(out, m);
    fputc('\n', out);
    print_coordinates(out, m);
    fputc('\n', out);
    print_muscles(out, m);
    fputc('\n', out);
    print_path_forces(out, m);
    msk_model_destroy(m);
    return MSK_OK;
}
