/* test_path_forces.c - forces with a GeometryPath that are not muscles
 * (PathActuator, PathSpring, other classes) are path forces: a separate list
 * with the same geometry code as muscles. Checked on a model with one muscle,
 * one PathActuator and one PathSpring on the same path points (fixed,
 * conditional and moving): equal lengths, moment arms and topology, moment
 * arms against central differences, the muscle count without path forces,
 * and their parameters as read. */
#include "msk/kinematics.h"
#include "msk/path.h"
#include "test_util.h"

#define STEP 1e-6
#define TOLERANCE 1e-8   /* m; the difference quotient's rounding is ~1e-10 */

/* The one path every force of the model takes. */
#define PATH                                                                               \
    "<GeometryPath><PathPointSet><objects>"                                                \
    "<PathPoint><socket_parent_frame>/ground</socket_parent_frame><location>0.05 0.02 0.01</location></PathPoint>" \
    "<ConditionalPathPoint><socket_parent_frame>/bodyset/thigh</socket_parent_frame>"      \
    "<location>0.04 -0.3 0.02</location><socket_coordinate>/jointset/knee/knee_angle</socket_coordinate>" \
    "<range>-2 -0.5</range></ConditionalPathPoint>"                                        \
    "<MovingPathPoint><socket_parent_frame>/bodyset/shank</socket_parent_frame>"           \
    "<socket_x_coordinate>/jointset/knee/knee_angle</socket_x_coordinate>"                 \
    "<x_location><LinearFunction><coefficients>0.01 0.03</coefficients></LinearFunction></x_location>" \
    "<y_location><Constant><value>-0.05</value></Constant></y_location>"                   \
    "<z_location><Constant><value>0.01</value></Constant></z_location></MovingPathPoint>"  \
    "</objects></PathPointSet></GeometryPath>"

#define BODY(name) \
    "<Body name=\"" name "\"><mass>1</mass><mass_center>0 0 0</mass_center><inertia>1 1 1 0 0 0</inertia></Body>"

static const char DOCUMENT[] =
    "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
    "<OpenSimDocument Version=\"40000\"><Model name=\"path_forces\">\n"
    "<BodySet><objects>" BODY("thigh") BODY("shank") "</objects></BodySet>\n"
    "<JointSet><objects>\n"
    "<PinJoint name=\"hip\"><socket_parent_frame>ground</socket_parent_frame>"
    "<socket_child_frame>thigh</socket_child_frame><coordinates><Coordinate name=\"hip_angle\"/></coordinates></PinJoint>\n"
    "<PinJoint name=\"knee\"><socket_parent_frame>thigh_offset</socket_parent_frame>"
    "<socket_child_frame>shank</socket_child_frame>"
    "<coordinates><Coordinate name=\"knee_angle\"><default_value>-1</default_value>"
    "<range>-2 0</range></Coordinate></coordinates>"
    "<frames><PhysicalOffsetFrame name=\"thigh_offset\"><socket_parent>/bodyset/thigh</socket_parent>"
    "<translation>0 -0.4 0</translation><orientation>0 0 0</orientation></PhysicalOffsetFrame></frames></PinJoint>\n"
    "</objects></JointSet>\n"
    "<ForceSet><objects>\n"
    "<Thelen2003Muscle name=\"muscle\"><max_isometric_force>100</max_isometric_force>"
    "<optimal_fiber_length>0.1</optimal_fiber_length><tendon_slack_length>0.2</tendon_slack_length>"
    "<pennation_angle_at_optimal>0</pennation_angle_at_optimal>" PATH "</Thelen2003Muscle>\n"
    "<PathActuator name=\"actuator\"><optimal_force>250</optimal_force>" PATH "</PathActuator>\n"
    "<PathSpring name=\"spring\"><resting_length>0.3</resting_length><stiffness>1000</stiffness>"
    "<dissipation>0.1</dissipation>" PATH "</PathSpring>\n"
    "</objects></ForceSet>\n"
    "</Model></OpenSimDocument>\n";

/* Length of path force i with q[k] moved to q. */
static double length_at(const msk_model *m, msk_data *d, int i, int k, double q)
{
    double q0 = d->q[k], unused;
    d->q[k] = q;
    msk_kinematics(m, d);
    double l = msk_path_force_length(m, d, i, 0, NULL, &unused);
    d->q[k] = q0;
    msk_kinematics(m, d);
    return l;
}

static void check_read(const msk_model *m, int actuator, int spring)
{
    TEST_CHECK(m->nmuscle == 1, "%d muscles, expected 1 (path forces are not muscles)", m->nmuscle);
    TEST_CHECK(m->npath_force == 2, "%d path forces, expected 2", m->npath_force);
    TEST_CHECK(m->npoint == 9, "%d path points, expected 3 per force", m->npoint);
    TEST_CHECK(actuator >= 0 && spring >= 0, "path forces not found by name");
    TEST_CHECK(msk_model_muscle(m, "actuator") < 0, "the PathActuator is listed as a muscle");
    if (actuator < 0 || spring < 0) return;
    const msk_path_force *a = &m->path_forces[actuator], *s = &m->path_forces[spring];
    TEST_CHECK(a->type == MSK_PATH_ACTUATOR && strcmp(MSK_NAME(m, a->class_name), "PathActuator") == 0,
               "actuator: type %d class '%s'", (int)a->type, MSK_NAME(m, a->class_name));
    TEST_CHECK(s->type == MSK_PATH_SPRING && strcmp(MSK_NAME(m, s->class_name), "PathSpring") == 0,
               "spring: type %d class '%s'", (int)s->type, MSK_NAME(m, s->class_name));
    TEST_CHECK(a->optimal_force == 250, "actuator optimal_force %g", a->optimal_force);
    TEST_CHECK(s->resting_length == 0.3 && s->stiffness == 1000 && s->dissipation == 0.1,
               "spring: resting_length %g stiffness %g dissipation %g", s->resting_length, s->stiffness,
               s->dissipation);
}

/* Same bodies and coordinates (spec 3b) as the muscle: the same rule ran. */
static void check_topology(const msk_model *m, int i)
{
    const msk_muscle *mu = &m->muscles[0];
    const msk_path *p = &m->path_forces[i].path;
    TEST_CHECK(mu->ncoord == 2, "muscle has %d coordinates, expected hip_angle, knee_angle", mu->ncoord);
    TEST_CHECK(p->ncoord == mu->ncoord && p->nbody == mu->nbody, "path force %d: %d coordinates, %d bodies", i,
               p->ncoord, p->nbody);
    for (int c = 0; c < p->ncoord && c < mu->ncoord; c++)
        TEST_CHECK(m->path_force_coords[p->coord_adr + c] == m->muscle_coords[mu->coord_adr + c],
                   "path force %d: coordinate %d differs from the muscle's", i, c);
    for (int b = 0; b < p->nbody && b < mu->nbody; b++)
        TEST_CHECK(m->path_force_bodies[p->body_adr + b] == m->muscle_bodies[mu->body_adr + b],
                   "path force %d: body %d differs from the muscle's", i, b);
}

int main(void)
{
    msk_error err;
    msk_model *m = msk_osim_read_memory(DOCUMENT, strlen(DOCUMENT), "path_forces.osim", &err);
    if (!m) {
        fprintf(stderr, "FAIL: %s\n", err.message);
        return 1;
    }
    int actuator = msk_model_path_force(m, "actuator"), spring = msk_model_path_force(m, "spring");
    check_read(m, actuator, spring);
    if (m->npath_force != 2 || actuator < 0 || spring < 0) return test_finish("test_path_forces");
    check_topology(m, actuator);
    check_topology(m, spring);

    msk_data *d = msk_data_create(m);
    test_rng rng = {7};
    int coords[2] = {0, 1};
    double worst_equal = 0, worst_fd = 0;
    for (int s = 0; s < 200; s++) {
        d->q[0] = test_uniform(&rng, -1.5, 1.5);
        d->q[1] = test_uniform(&rng, -2, 0);   /* the conditional point switches at -0.5 */
        msk_kinematics(m, d);
        double rm[2], rf[2];
        double lm = msk_path_length(m, d, 0, 2, coords, rm);
        for (int i = 0; i < m->npath_force; i++) {
            double lf = msk_path_force_length(m, d, i, 2, coords, rf);
            worst_equal = fmax(worst_equal, fabs(lf - lm));
            for (int k = 0; k < 2; k++) {
                worst_equal = fmax(worst_equal, fabs(rf[k] - rm[k]));
                /* Central differences across the switch measure the jump. */
                if (k == 1 && fabs(d->q[1] + 0.5) < 1e-4) continue;
                double fd = -(length_at(m, d, i, k, d->q[k] + STEP) - length_at(m, d, i, k, d->q[k] - STEP)) /
                            (2 * STEP);
                worst_fd = fmax(worst_fd, fabs(fd - rf[k]));
            }
        }
    }
    printf("path forces: length and moment arms vs the muscle's %.3g m, moment arms vs central "
           "differences %.3g m\n", worst_equal, worst_fd);
    TEST_CHECK(worst_equal == 0, "path forces differ from the muscle on the same points by %.3g", worst_equal);
    TEST_CHECK(worst_fd <= TOLERANCE, "moment arms differ from central differences by %.3g", worst_fd);

    /* A copy and a generic model's topology keep the path forces. */
    msk_model *copy = msk_model_copy(m);
    TEST_CHECK(copy && copy->npath_force == 2, "copy lost the path forces");
    TEST_CHECK(copy && msk_path_topology_copy(copy, m, &err) == MSK_OK, "topology copy: %s", err.message);
    if (copy) check_topology(copy, actuator);
    msk_model_destroy(copy);

    /* A PathActuator without a GeometryPath is refused. */
    static const char NO_PATH[] =
        "<?xml version=\"1.0\"?>\n<OpenSimDocument Version=\"40000\"><Model name=\"m\">\n"
        "<ForceSet><objects>\n<PathActuator name=\"bare\"><optimal_force>1</optimal_force></PathActuator>\n"
        "</objects></ForceSet></Model></OpenSimDocument>\n";
    msk_model *bad = msk_osim_read_memory(NO_PATH, strlen(NO_PATH), "no_path.osim", &err);
    TEST_CHECK(!bad, "a PathActuator without a GeometryPath was read");
    TEST_CHECK(bad || strstr(err.message, "no_path.osim:4: PathActuator 'bare' has no GeometryPath"),
               "message: %s", err.message);
    msk_model_destroy(bad);

    msk_data_destroy(d);
    msk_model_destroy(m);
    return test_finish("test_path_forces");
}
