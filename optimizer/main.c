/* optimizer - uses the vetted networks for optimisation problems (issue 6).
 *
 *   optimizer capacity --model M.osim --weights weights/NAME/ [--scales S.tsv]
 *                      [--volumes V.tsv] [--paper] [--poses 20] [--protocol paper]
 *                      [--muscle-parameters F.tsv] --out reports/NAME/capacity/
 *
 * Joint torque capacity (capacity.h, capacity_cmd.h) of hip, knee and ankle
 * (right side) in both directions at --poses poses across each coordinate's
 * sampling range, and with --protocol paper also the paper's protocol (left
 * side, the authors' poses), for the generic model and the models asked
 * for, from the networks (Ipopt), from the reference geometry (Ipopt) and in
 * closed form; normalised by the generic model. Exit 0 on success, 1 on
 * error (including an Ipopt solve that did not converge), 2 bad usage. */
#include <malloc.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "capacity.h"
#include "capacity_cmd.h"
#include "dynamics_cmd.h"
#include "muscles_cmd.h"
#include "predict_run.h"
#include "table1.h"
#include "msk/cli.h"
#include "msk/osim.h"
#include "msk/scale.h"

enum {
    OPT_MODEL, OPT_WEIGHTS, OPT_SCALES, OPT_VOLUMES, OPT_OUT, OPT_POSES, OPT_MUSCLE_PARAMETERS,
    OPT_INPUT, OPT_CONTACT, OPT_SHAPE, OPT_JACOBIAN, OPT_SPHERES, OPT_GAIT, OPT_JOINT_LIMITS,
    OPT_TASK, OPT_MESH, OPT_GUESS, OPT_THREADS, OPT_MAX_ITER, OPT_JOBS, OPT_RESUME, OPT_ALSO_PUBLISHED, OPT_EVALUATE,
    OPT_PROTOCOL, OPT_GEOMETRY, OPT_KKT_REPORT, OPT_FORWARD_SECONDS, OPT_CASES,
    OPT_PAPER, OPT_ALLOW_EXTRAPOLATION, OPT_ONE_PHASE, /* flags */
    NOPT
};
#define BIT(o) MSK_CLI_BIT(o)

static const char *const option_names[NOPT] = {
    "--model", "--weights", "--scales", "--volumes", "--out", "--poses", "--muscle-parameters",
    "--input", "--contact", "--shape", "--jacobian", "--spheres", "--gait", "--joint-limits",
    "--task", "--mesh", "--guess", "--threads", "--max-iter", "--jobs", "--resume", "--also-published-factors",
    "--evaluate", "--protocol", "--geometry", "--kkt-report", "--forward-seconds", "--cases",
    "--paper", "--allow-extrapolation", "--one-phase",
};

static const char *shared_dir(void)
{
    const char *s = getenv("MSK_SHARED");
    return s && *s ? s : "../shared";
}

static int run_capacity(const char *const *opt, msk_error *err)
{
    char params[4096];
    snprintf(params, sizeof params, "%s/reference/muscle_parameters.tsv", shared_dir());
    capacity_command_args a = {opt[OPT_MODEL], opt[OPT_WEIGHTS], opt[OPT_OUT], opt[OPT_SCALES], opt[OPT_VOLUMES],
                               opt[OPT_MUSCLE_PARAMETERS] ? opt[OPT_MUSCLE_PARAMETERS] : params, shared_dir(), 20,
                               opt[OPT_PAPER] != NULL, 0, opt[OPT_ALLOW_EXTRAPOLATION] != NULL, NULL, 0, 0, NULL};
    double v;
    if (opt[OPT_POSES]) {
        if (msk_cli_count("optimizer", "--poses", opt[OPT_POSES], 2, 1000, &v)) return MSK_EXIT_USAGE;
        a.npose = (int)v;
    }
    const char *protocol = opt[OPT_PROTOCOL] ? opt[OPT_PROTOCOL] : "default";
    if (strcmp(protocol, "paper") && strcmp(protocol, "default")) {
        fprintf(stderr, "optimizer capacity: --protocol: '%s' is not default or paper\n", protocol);
        return MSK_EXIT_USAGE;
    }
    a.paper_protocol = !strcmp(protocol, "paper");
    return capacity_command(&a, err) ? MSK_EXIT_ERROR : 0;
}

static int run_dynamics(const char *const *opt, msk_error *err)
{
    char spheres[4096];
    snprintf(spheres, sizeof spheres, "%s/reference/contact_spheres.tsv", shared_dir());
    dynamics_command_args a = {opt[OPT_MODEL], opt[OPT_INPUT], opt[OPT_CONTACT], opt[OPT_SHAPE],
                               opt[OPT_JACOBIAN], opt[OPT_SPHERES] ? opt[OPT_SPHERES] : spheres};
    return dynamics_command(&a, stdout, err) ? MSK_EXIT_ERROR : 0;
}

static int run_muscles(const char *const *opt, msk_error *err)
{
    char params[4096], limits[4096];
    snprintf(params, sizeof params, "%s/reference/muscle_parameters.tsv", shared_dir());
    snprintf(limits, sizeof limits, "%s/reference/joint_limit_torques.tsv", shared_dir());
    muscles_command_args a = {opt[OPT_MODEL], opt[OPT_WEIGHTS], opt[OPT_INPUT], opt[OPT_GAIT], opt[OPT_JACOBIAN],
                              opt[OPT_MUSCLE_PARAMETERS] ? opt[OPT_MUSCLE_PARAMETERS] : params,
                              opt[OPT_JOINT_LIMITS] ? opt[OPT_JOINT_LIMITS] : limits,
                              opt[OPT_ALLOW_EXTRAPOLATION] != NULL};
    return muscles_command(&a, stdout, err) ? MSK_EXIT_ERROR : 0;
}

static int run_predict(const char *const *opt, msk_error *err)
{
    msk_model *g = msk_osim_read(opt[OPT_MODEL], err);
    if (!g) return MSK_EXIT_ERROR;
    predict_run_args a = {{PREDICT_SPRINT, 50, opt[OPT_MODEL], opt[OPT_WEIGHTS], shared_dir(), opt[OPT_GUESS], NULL,
                           NULL, 0, 0, 0.0, 0, 0},
                          opt[OPT_OUT], 0, opt[OPT_RESUME] != NULL, opt[OPT_EVALUATE] != NULL,
                          opt[OPT_ONE_PHASE] != NULL, opt[OPT_KKT_REPORT], 0.0};
    double *factors = NULL, *c_m = NULL, v;
    int status = MSK_EXIT_ERROR;
    if (!strcmp(opt[OPT_TASK], "marathon")) a.cfg.task = PREDICT_MARATHON;
    else if (strcmp(opt[OPT_TASK], "sprint")) {
        msk_error_set(err, "--task: '%s' is not sprint or marathon", opt[OPT_TASK]);
        goto done;
    }
    if (opt[OPT_SHAPE] && strcmp(opt[OPT_SHAPE], "free")) {
        msk_error_set(err, "--shape: '%s' is not free (the body's factors as variables, spec 6.6)", opt[OPT_SHAPE]);
        goto done;
    }
    a.cfg.shape_free = opt[OPT_SHAPE] != NULL;
    if (opt[OPT_GEOMETRY] && strcmp(opt[OPT_GEOMETRY], "networks") && strcmp(opt[OPT_GEOMETRY], "native")) {
        msk_error_set(err, "--geometry: '%s' is not networks or native", opt[OPT_GEOMETRY]);
        goto done;
    }
    a.cfg.native_geometry = opt[OPT_GEOMETRY] && !strcmp(opt[OPT_GEOMETRY], "native");
    if (opt[OPT_MESH] && (status = msk_cli_count("optimizer predict", "--mesh", opt[OPT_MESH], 1, 1000, &v))) goto done;
    if (opt[OPT_MESH]) a.cfg.mesh = (int)v;
    if (opt[OPT_THREADS] && (status = msk_cli_count("optimizer predict", "--threads", opt[OPT_THREADS], 1, 1024, &v)))
        goto done;
    if (opt[OPT_THREADS]) a.cfg.threads = (int)v;
    if (opt[OPT_MAX_ITER] && (status = msk_cli_count("optimizer predict", "--max-iter", opt[OPT_MAX_ITER], 1, 1e7, &v)))
        goto done;
    if (opt[OPT_MAX_ITER]) a.max_iter = (int)v;
    if (opt[OPT_FORWARD_SECONDS] && (status = msk_cli_count("optimizer predict", "--forward-seconds",
                                                            opt[OPT_FORWARD_SECONDS], 1, 1e6, &v)))
        goto done;
    if (opt[OPT_FORWARD_SECONDS]) a.forward_seconds = v;
    status = MSK_EXIT_ERROR;
    if (opt[OPT_SCALES]) {
        if (!(factors = malloc(sizeof *factors * 3 * (size_t)g->nbody)) ||
            msk_scale_read_tsv(g, opt[OPT_SCALES], factors, err))
            goto done;
        a.cfg.factors = factors;
    }
    a.cfg.volume_free = opt[OPT_VOLUMES] && !strcmp(opt[OPT_VOLUMES], "free");
    if (opt[OPT_VOLUMES] && !a.cfg.volume_free) {
        if (!(c_m = malloc(sizeof *c_m * (size_t)g->nmuscle)) || cap_read_volumes(g, opt[OPT_VOLUMES], c_m, err))
            goto done;
        a.cfg.c_m = c_m;
    }
    status = predict_run(&a, err) ? MSK_EXIT_ERROR : 0;
done:
    free(factors);
    free(c_m);
    msk_model_destroy(g);
    return status;
}

static int run_table1(const char *const *opt, msk_error *err)
{
    table1_args a = {opt[OPT_MODEL], opt[OPT_WEIGHTS], shared_dir(), opt[OPT_OUT], 50, 2, 0,
                     opt[OPT_ALSO_PUBLISHED] != NULL, 0, opt[OPT_CASES]};
    double v;
    int st;
    if (opt[OPT_MESH] && (st = msk_cli_count("optimizer table1", "--mesh", opt[OPT_MESH], 1, 1000, &v))) return st;
    if (opt[OPT_MESH]) a.mesh = (int)v;
    if (opt[OPT_JOBS] && (st = msk_cli_count("optimizer table1", "--jobs", opt[OPT_JOBS], 1, 64, &v))) return st;
    if (opt[OPT_JOBS]) a.jobs = (int)v;
    if (opt[OPT_MAX_ITER] && (st = msk_cli_count("optimizer table1", "--max-iter", opt[OPT_MAX_ITER], 1, 1e7, &v)))
        return st;
    if (opt[OPT_MAX_ITER]) a.max_iter = (int)v;
    a.report_only = opt[OPT_EVALUATE] != NULL;
    return table1_run(&a, err) ? MSK_EXIT_ERROR : 0;
}

static const msk_cli_command commands[] = {
    {"capacity",
     "--model M.osim --weights weights/NAME/ [--scales S.tsv] [--volumes V.tsv] [--paper] [--poses 20] "
     "[--protocol default|paper] [--muscle-parameters F.tsv] [--allow-extrapolation] --out reports/NAME/capacity/",
     BIT(OPT_MODEL) | BIT(OPT_WEIGHTS) | BIT(OPT_SCALES) | BIT(OPT_VOLUMES) | BIT(OPT_OUT) | BIT(OPT_POSES) |
         BIT(OPT_PROTOCOL) | BIT(OPT_MUSCLE_PARAMETERS) | BIT(OPT_PAPER) | BIT(OPT_ALLOW_EXTRAPOLATION),
     BIT(OPT_MODEL) | BIT(OPT_WEIGHTS) | BIT(OPT_OUT), run_capacity},
    {"dynamics",
     "--model M.osim --input IN.tsv [--contact none|sprint|running] [--shape scaletool|paper] "
     "[--jacobian J.tsv] [--spheres S.tsv]",
     BIT(OPT_MODEL) | BIT(OPT_INPUT) | BIT(OPT_CONTACT) | BIT(OPT_SHAPE) | BIT(OPT_JACOBIAN) | BIT(OPT_SPHERES),
     BIT(OPT_MODEL) | BIT(OPT_INPUT), run_dynamics},
    {"muscles",
     "--model M.osim --weights weights/NAME/ --input IN.tsv [--gait sprint|running] [--jacobian J.tsv] "
     "[--muscle-parameters F.tsv] [--joint-limits F.tsv] [--allow-extrapolation]",
     BIT(OPT_MODEL) | BIT(OPT_WEIGHTS) | BIT(OPT_INPUT) | BIT(OPT_GAIT) | BIT(OPT_JACOBIAN) |
         BIT(OPT_MUSCLE_PARAMETERS) | BIT(OPT_JOINT_LIMITS) | BIT(OPT_ALLOW_EXTRAPOLATION),
     BIT(OPT_MODEL) | BIT(OPT_WEIGHTS) | BIT(OPT_INPUT), run_muscles},
    {"predict",
     "--task sprint|marathon --model M.osim --weights weights/NAME/ [--scales S.tsv] [--volumes V.tsv|free] "
     "[--shape free] [--mesh 50] [--guess MOTION.mot|SOLUTION] [--threads N] [--max-iter K] [--resume] [--evaluate] "
     "[--geometry networks|native] [--one-phase] [--kkt-report K.tsv] [--forward-seconds 120] "
     "--out reports/NAME/predict/CASE/",
     BIT(OPT_TASK) | BIT(OPT_MODEL) | BIT(OPT_WEIGHTS) | BIT(OPT_SCALES) | BIT(OPT_VOLUMES) | BIT(OPT_SHAPE) | BIT(OPT_MESH) |
         BIT(OPT_GUESS) | BIT(OPT_THREADS) | BIT(OPT_MAX_ITER) | BIT(OPT_RESUME) | BIT(OPT_EVALUATE) | BIT(OPT_GEOMETRY) |
         BIT(OPT_ONE_PHASE) | BIT(OPT_KKT_REPORT) | BIT(OPT_FORWARD_SECONDS) | BIT(OPT_OUT),
     BIT(OPT_TASK) | BIT(OPT_MODEL) | BIT(OPT_WEIGHTS) | BIT(OPT_OUT), run_predict},
    {"table1",
     "--model M.osim --weights weights/NAME/ [--mesh 50] [--jobs 2] [--max-iter K] [--also-published-factors] "
     "[--cases sim3_native,sim4_native] [--evaluate] --out reports/NAME/table1/",
     BIT(OPT_MODEL) | BIT(OPT_WEIGHTS) | BIT(OPT_MESH) | BIT(OPT_JOBS) | BIT(OPT_MAX_ITER) | BIT(OPT_ALSO_PUBLISHED) |
         BIT(OPT_CASES) | BIT(OPT_EVALUATE) | BIT(OPT_OUT),
     BIT(OPT_MODEL) | BIT(OPT_WEIGHTS) | BIT(OPT_OUT), run_table1},
};

int main(int argc, char **argv)
{
    static const msk_cli cli = {
        "optimizer", NOPT, option_names, BIT(OPT_PAPER) | BIT(OPT_ALLOW_EXTRAPOLATION) | BIT(OPT_RESUME) |
                                                BIT(OPT_ALSO_PUBLISHED) | BIT(OPT_EVALUATE) | BIT(OPT_ONE_PHASE), commands, 5,
        "capacity: maximal isometric hip, knee and ankle moments (both directions, --poses poses across the "
        "sampling range) from the vetted networks (Ipopt), the reference geometry (Ipopt) and in closed form; "
        "--paper adds uniform 0.85 / 1.15 and the paper's sprint- and marathon-optimised segment factors "
        "(from $MSK_SHARED/reference/paper-models). --protocol paper adds the paper's protocol: left hip, knee "
        "and ankle at the authors' poses (the hip's -45..90 deg reach beyond the networks' -30..70: give "
        "--allow-extrapolation), the predictive simulations' muscle, 1e-4 sum a^2; its rows are marked 'paper'. "
        "A model or pose outside a network's training domain is refused, naming it, unless "
        "--allow-extrapolation.\n"
        "dynamics: the skeleton's inverse dynamics with foot-ground contact (msk/skeleton.h) on every row of "
        "IN.tsv: generalised forces, ground reaction forces and moments per foot, body origins, body mass and "
        "height, %.17g, on stdout; --jacobian writes every non-zero derivative (row output input value). "
        "Spheres from $MSK_SHARED/reference/contact_spheres.tsv unless --spheres.\n"
        "muscles: the predictive simulations' muscles on every row of IN.tsv with the vetted networks as "
        "geometry: per muscle fibre length and velocity, tendon force, equilibrium residual and metabolic rate "
        "(De Groote 2016 implicit, smoothed Bhargava 2004), per coordinate muscle, passive and total torques; "
        "--jacobian writes every non-zero derivative. --gait picks the mtp spring-damper.\n"
        "predict: the paper's predictive sprint or marathon (half gait cycle, Radau collocation, Ipopt) on the "
        "vetted networks; OUT gets summary.json, motion.mot, grf.mot, states.sto and iterate.bin (saved every "
        "10 iterations; --resume continues from it). Ipopt runs with MUMPS's pivot tolerance at 1e-3 until the "
        "objective stalls, then on at 1e-6 from there (--one-phase: 1e-6 throughout). --kkt-report: the "
        "gradient of the Lagrangian per variable at the end, with Ipopt's multipliers (TSV).\n"
        "table1: the paper's ten simulations in dependency order, two processes at a time, each resumable; "
        "table1.tsv, table1.md and table1.html (with figures) beside the authors' values (--evaluate: only "
        "the tables of what is on disk, no solve).\n"};
    /* MUMPS allocates its factorisation workspace (~200 MB on mesh 50) anew
       for every factorisation; glibc serves such blocks by mmap and returns
       them on free, so every factorisation faulted in and zeroed fresh
       pages: 15 % of a sprint's time was the kernel's. Kept in the heap
       instead, the same 100 iterations took 262 s instead of 332 (README). */
    mallopt(M_MMAP_MAX, 0);
    mallopt(M_TRIM_THRESHOLD, 1 << 30);
    return msk_cli_main(&cli, argc, argv);
}
