/* test_coupler.c - CoordinateCouplerConstraint (leg6dof9musc's patella):
 * after kinematics the dependent coordinate equals scale * f(independent);
 * it is no muscle's coordinate; every moment arm equals the central
 * difference of l_mt along the constraint (vary the independent coordinate,
 * the dependent follows), on the model as shipped and on a variant whose
 * coupler is nonlinear (polynomial, scale_factor 0.9) and whose added
 * muscles reach the patella (a fixed, a conditional point on the dependent
 * coordinate and a moving point driven by it); there the moment arms also
 * decompose as OpenSim's MomentArmSolver does: r_i = r_i,free + slope *
 * r_d,free and r_d = r_i / slope. */
#include "msk/function.h"
#include "msk/kinematics.h"
#include "msk/path.h"
#include "msk/scale.h"
#include "test_util.h"

#define STEP 1e-6
#define TOLERANCE 1e-7    /* m; the difference quotient's rounding is ~1e-10 */
#define DECOMPOSITION 1e-12
#define STATES 50

static const char *const MODEL = "models/opensim-models/leg6dof9musc.osim";

/* Muscles reaching the patella, inserted at the top of the ForceSet. */
static const char PATELLA_MUSCLES[] =
    "<Thelen2003Muscle name=\"pat_lig_r\"><max_isometric_force>1000</max_isometric_force>"
    "<optimal_fiber_length>0.05</optimal_fiber_length><tendon_slack_length>0.05</tendon_slack_length>"
    "<pennation_angle_at_optimal>0</pennation_angle_at_optimal><GeometryPath name=\"geometrypath\">"
    "<PathPointSet><objects>"
    "<PathPoint name=\"a\"><socket_parent_frame>/bodyset/tibia_r</socket_parent_frame>"
    "<location>0.04 -0.08 0.003</location></PathPoint>"
    "<ConditionalPathPoint name=\"b\"><socket_parent_frame>/bodyset/tibia_r</socket_parent_frame>"
    "<location>0.05 -0.02 0.01</location>"
    "<socket_coordinate>/jointset/tib_pat_r/knee_angle_pat_r</socket_coordinate><range>-5 5</range>"
    "</ConditionalPathPoint>"
    "<MovingPathPoint name=\"c\"><socket_parent_frame>/bodyset/patella_r</socket_parent_frame>"
    "<socket_x_coordinate>/jointset/tib_pat_r/knee_angle_pat_r</socket_x_coordinate>"
    "<x_location><SimmSpline><x>-2 -1 0 1</x><y>0.01 0.02 0.015 0.01</y></SimmSpline></x_location>"
    "<y_location><Constant><value>0.02</value></Constant></y_location>"
    "<z_location><Constant><value>0.001</value></Constant></z_location>"
    "</MovingPathPoint></objects></PathPointSet></GeometryPath></Thelen2003Muscle>"
    "<Thelen2003Muscle name=\"pat_long_r\"><max_isometric_force>1000</max_isometric_force>"
    "<optimal_fiber_length>0.1</optimal_fiber_length><tendon_slack_length>0.3</tendon_slack_length>"
    "<pennation_angle_at_optimal>0</pennation_angle_at_optimal><GeometryPath name=\"geometrypath\">"
    "<PathPointSet><objects>"
    "<PathPoint name=\"a\"><socket_parent_frame>/bodyset/pelvis</socket_parent_frame>"
    "<location>-0.03 -0.03 0.1</location></PathPoint>"
    "<PathPoint name=\"b\"><socket_parent_frame>/bodyset/femur_r</socket_parent_frame>"
    "<location>0.035 -0.4 0.002</location></PathPoint>"
    "<PathPoint name=\"c\"><socket_parent_frame>/bodyset/patella_r</socket_parent_frame>"
    "<location>0.01 0.02 0.0015</location></PathPoint>"
    "</objects></PathPointSet></GeometryPath></Thelen2003Muscle>";

static char *read_text(const char *path)
{
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *buf = malloc((size_t)n + 1);
    if (buf && fread(buf, 1, (size_t)n, f) != (size_t)n) { free(buf); buf = NULL; }
    if (buf) buf[n] = 0;
    fclose(f);
    return buf;
}

/* text with [from, to) replaced by `with` (a new string). */
static char *splice(const char *text, const char *from, const char *to, const char *with)
{
    size_t head = (size_t)(from - text), len = strlen(with), tail = strlen(to);
    char *out = malloc(head + len + tail + 1);
    memcpy(out, text, head);
    memcpy(out + head, with, len);
    memcpy(out + head + len, to, tail + 1);
    return out;
}

/* Replaces the content of the first <tag>...</tag> after `after`. */
static char *replace_content(char *text, const char *after, const char *tag, const char *with)
{
    char open[64], close[64];
    snprintf(open, sizeof open, "<%s>", tag);
    snprintf(close, sizeof close, "</%s>", tag);
    char *start = strstr(strstr(text, after), open), *end = strstr(start, close);
    char *out = splice(text, start + strlen(open), end, with);
    free(text);
    return out;
}

/* leg6dof9musc with a nonlinear coupler and the patella muscles. */
static msk_model *read_variant(const char *path)
{
    char *text = read_text(path);
    TEST_CHECK(text != NULL, "cannot read %s", path);
    if (!text) return NULL;
    text = replace_content(text, "<CoordinateCouplerConstraint", "coupled_coordinates_function",
                           "<PolynomialFunction><coefficients>0.2 1.1 0.05</coefficients></PolynomialFunction>");
    text = replace_content(text, "<CoordinateCouplerConstraint", "scale_factor", "0.9");
    char *objects = strstr(strstr(text, "<ForceSet"), "<objects>") + strlen("<objects>");
    char *with = splice(text, objects, objects, PATELLA_MUSCLES);
    msk_error err;
    msk_model *m = msk_osim_read_memory(with, strlen(with), "leg6dof9musc-variant.osim", &err);
    TEST_CHECK(m != NULL, "variant: %s", err.message);
    free(text);
    free(with);
    return m;
}

static int coordinate(const msk_model *m, const char *name)
{
    int k = msk_model_coordinate(m, name);
    TEST_CHECK(k >= 0, "no coordinate %s", name);
    return k;
}

/* Random pose: free coordinates uniformly in their ranges (the knee in the
 * running range), the dependent left at a value kinematics must replace. */
static void random_pose(const msk_model *m, test_rng *rng, double *q)
{
    for (int k = 0; k < m->ncoord; k++) {
        double lo = m->coords[k].range[0], hi = m->coords[k].range[1];
        test_running_range(MSK_NAME(m, m->coords[k].name), &lo, &hi);
        q[k] = msk_model_coupler_of(m, k) >= 0 ? 123.0 : test_uniform(rng, lo, hi);
    }
}

static void check_dependent_value(const msk_model *m, const msk_data *d)
{
    for (int c = 0; c < m->ncoupler; c++) {
        const msk_coupler *cp = &m->couplers[c];
        double slope, f = msk_function_eval(m, &m->functions[cp->fn], d->q[cp->independent], &slope);
        TEST_CHECK(d->q[cp->dependent] == cp->scale * f, "%s = %.17g, scale * f(%s) = %.17g",
                   MSK_NAME(m, m->coords[cp->dependent].name), d->q[cp->dependent],
                   MSK_NAME(m, m->coords[cp->independent].name), cp->scale * f);
        TEST_CHECK(d->coupler_slope[c] == cp->scale * slope, "coupler slope %.17g, expected %.17g",
                   d->coupler_slope[c], cp->scale * slope);
    }
}

static double length_at(const msk_model *m, msk_data *d, int mu, int k, double q, unsigned char *active)
{
    double q0 = d->q[k], dummy;
    d->q[k] = q;
    msk_kinematics(m, d);
    double l = msk_path_length(m, d, mu, 0, NULL, &dummy);
    memcpy(active, d->point_active + m->muscles[mu].point_adr, (size_t)m->muscles[mu].npoint);
    d->q[k] = q0;
    msk_kinematics(m, d);
    return l;
}

/* Every muscle coordinate's moment arm against -(l(q+h) - l(q-h)) / 2h with
 * the dependent coordinate following; returns the number compared. */
static int check_along_constraint(const msk_model *m, msk_data *d, double *worst)
{
    int compared = 0;
    unsigned char here[64], plus[64], minus[64];
    msk_kinematics(m, d);
    msk_path_all(m, d);
    for (int mu = 0; mu < m->nmuscle; mu++) {
        const msk_muscle *muscle = &m->muscles[mu];
        if (muscle->npoint > 64) continue;
        double dummy;
        msk_path_length(m, d, mu, 0, NULL, &dummy);
        memcpy(here, d->point_active + muscle->point_adr, (size_t)muscle->npoint);
        for (int c = 0; c < muscle->ncoord; c++) {
            int k = m->muscle_coords[muscle->coord_adr + c];
            double lp = length_at(m, d, mu, k, d->q[k] + STEP, plus);
            double lm = length_at(m, d, mu, k, d->q[k] - STEP, minus);
            if (memcmp(plus, here, (size_t)muscle->npoint) || memcmp(minus, here, (size_t)muscle->npoint))
                continue;
            double fd = -(lp - lm) / (2 * STEP), r = d->moment_arm[muscle->coord_adr + c];
            if (fabs(fd - r) > *worst) *worst = fabs(fd - r);
            TEST_CHECK(fabs(fd - r) <= TOLERANCE, "%s about %s: analytic %.12g, along the constraint %.12g",
                       MSK_NAME(m, muscle->name), MSK_NAME(m, m->coords[k].name), r, fd);
            compared++;
        }
    }
    return compared;
}

static void check_not_muscle_coordinate(const msk_model *m, int dep)
{
    for (int i = 0; i < m->nmuscle_coord; i++)
        TEST_CHECK(m->muscle_coords[i] != dep, "the dependent coordinate %s is a muscle coordinate",
                   MSK_NAME(m, m->coords[dep].name));
}

/* OpenSim's MomentArmSolver: r_i = C_i . f with the coupling vector C_i =
 * e_i + slope e_d; about the dependent, C_d = C_i / slope. The free moment
 * arms come from the same model without its coupler, at the same pose. */
static void check_decomposition(const msk_model *m, msk_data *d, int ind, int dep, double *worst)
{
    msk_model *free_model = msk_model_copy(m);
    free_model->ncoupler = 0;
    msk_data *fd = msk_data_create(free_model);
    msk_kinematics(m, d);
    memcpy(fd->q, d->q, sizeof *fd->q * (size_t)m->ncoord);
    msk_kinematics(free_model, fd);
    double slope = d->coupler_slope[0];
    int both[2] = {ind, dep};
    for (int mu = 0; mu < m->nmuscle; mu++) {
        double coupled[2], raw[2];
        double l = msk_path_length(m, d, mu, 2, both, coupled);
        double lf = msk_path_length(free_model, fd, mu, 2, both, raw);
        TEST_CHECK(l == lf, "%s: length %.17g with the coupler, %.17g without", MSK_NAME(m, m->muscles[mu].name), l, lf);
        double expect_i = raw[0] + slope * raw[1], expect_d = expect_i / slope;
        double e = fmax(fabs(coupled[0] - expect_i), fabs(coupled[1] - expect_d));
        if (e > *worst) *worst = e;
        TEST_CHECK(e <= DECOMPOSITION, "%s: r_i %.17g (expected %.17g), r_d %.17g (expected %.17g)",
                   MSK_NAME(m, m->muscles[mu].name), coupled[0], expect_i, coupled[1], expect_d);
    }
    msk_data_destroy(fd);
    free_model->ncoupler = m->ncoupler;
    msk_model_destroy(free_model);
}

/* A muscle's coordinates by name, comma-separated. */
static void muscle_coordinates(const msk_model *m, const char *muscle, char *out, size_t size)
{
    int mu = msk_model_muscle(m, muscle);
    out[0] = 0;
    if (mu < 0) return;
    for (int c = 0; c < m->muscles[mu].ncoord; c++) {
        size_t len = strlen(out);
        snprintf(out + len, size - len, "%s%s", c ? "," : "",
                 MSK_NAME(m, m->coords[m->muscle_coords[m->muscles[mu].coord_adr + c]].name));
    }
}

/* STATES random poses of m, scaled models for the odd ones. */
static void check_model(const msk_model *m, const char *label, int decompose)
{
    int ind = coordinate(m, "knee_angle_r"), dep = coordinate(m, "knee_angle_pat_r");
    TEST_CHECK(m->ncoupler == 1 && m->couplers[0].independent == ind && m->couplers[0].dependent == dep,
               "%s: expected one coupler knee_angle_r -> knee_angle_pat_r", label);
    check_not_muscle_coordinate(m, dep);
    test_rng rng = {7};
    double *q = malloc(sizeof *q * (size_t)m->ncoord), *factors = malloc(sizeof *factors * 3 * (size_t)m->nbody);
    double worst = 0, worst_split = 0;
    long compared = 0;
    for (int s = 0; s < STATES; s++) {
        for (int b = 0; b < 3 * m->nbody; b++) factors[b] = s % 2 ? test_uniform(&rng, 0.85, 1.15) : 1.0;
        msk_error err;
        msk_model *scaled = msk_scale(m, factors, 0.0, &err);
        TEST_CHECK(scaled != NULL, "%s: scale: %s", label, err.message);
        if (!scaled) continue;
        msk_data *d = msk_data_create(scaled);
        random_pose(scaled, &rng, q);
        memcpy(d->q, q, sizeof *q * (size_t)m->ncoord);
        msk_kinematics(scaled, d);
        check_dependent_value(scaled, d);
        compared += check_along_constraint(scaled, d, &worst);
        if (decompose) check_decomposition(scaled, d, ind, dep, &worst_split);
        msk_data_destroy(d);
        msk_model_destroy(scaled);
    }
    printf("%s: %ld moment arms along the constraint, max |analytic - central difference| = %.3g m",
           label, compared, worst);
    if (decompose) printf("; MomentArmSolver decomposition max difference %.3g m", worst_split);
    putchar('\n');
    TEST_CHECK(compared >= STATES * m->nmuscle_coord * 9 / 10, "%s: too many samples skipped (%ld)", label,
               compared);
    free(q);
    free(factors);
}

int main(void)
{
    char path[4096], coords[256];
    msk_error err;
    test_shared_path(path, sizeof path, MODEL);
    msk_model *m = msk_osim_read(path, &err);
    if (!m) {
        fprintf(stderr, "FAIL: %s\n", err.message);
        return 1;
    }
    check_model(m, "leg6dof9musc", 0);

    msk_model *v = read_variant(path);
    if (v) {
        check_model(v, "leg6dof9musc with a nonlinear coupler and patella muscles", 1);
        /* Through the coupler the knee angle moves the patella: it is the
           only coordinate of a muscle from the tibia to the patella. */
        muscle_coordinates(v, "pat_lig_r", coords, sizeof coords);
        TEST_CHECK(strcmp(coords, "knee_angle_r") == 0, "pat_lig_r coordinates '%s'", coords);
        muscle_coordinates(v, "pat_long_r", coords, sizeof coords);
        TEST_CHECK(strcmp(coords, "hip_flexion_r,knee_angle_r") == 0, "pat_long_r coordinates '%s'", coords);
        msk_model_destroy(v);
    }
    msk_model_destroy(m);
    return test_finish("test_coupler");
}
