/* test_dataset.c - the HDF5 sample file (msk/dataset.h): a small file written
 * in row blocks and read back value by value; equal content gives equal
 * bytes; h5dump reads it; damaged and foreign files are refused with a
 * message naming the file, never a crash. */
#define _POSIX_C_SOURCE 200809L
#include <hdf5.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "msk/dataset.h"
#include "test_util.h"

#define NMODEL 3
#define NGROUP 2
#define NBODY 4

static char dir[4096];

static void tmp_path(char *out, size_t size, const char *name)
{
    snprintf(out, size, "%s/%s", dir, name);
}

/* ---- the content -------------------------------------------------------- */

static const char *const group_names[NGROUP] = {"pelvis", "femur_l"};
static const char *const body_names[NBODY] = {"ground", "pelvis", "femur_l", "tibia_l"};
static const int body_group[NBODY] = {-1, 0, 1, 1};
static const char *const plan_text = "models 3\nfactor pelvis U(0.8,1.2)\n";
static const uint64_t seed = 0xfedcba9876543210ULL;  /* above 2^63 */

/* Muscle 0: 7 samples, 4 inputs, 2 outputs; muscle 1: 5, 3, 3. Written in
 * this order, read back in name order (glut_max1_l first). */
static const char *const vas_in[] = {"scale.femur_l.x", "scale.femur_l.y",
                                     "scale.femur_l.z", "knee_angle_l"};
static const char *const vas_units[] = {"1", "1", "1", "rad"};
static const char *const vas_out[] = {"vas_med_l.length",
                                      "vas_med_l.moment_arm.knee_angle_l"};
static const char *const glut_in[] = {"scale.pelvis.x", "hip_flexion_l", "pelvis_tx"};
static const char *const glut_units[] = {"1", "rad", "m"};
static const double vas_lo[] = {0.8, 0.8, 0.8, -2.0}, vas_hi[] = {1.2, 1.2, 1.2, 0.2};
static const double glut_lo[] = {0.8, -0.5, -1.0}, glut_hi[] = {1.2, 1.2, 1.0};
static const double vas_default[] = {1.0, 1.0, 1.0, -0.25}; /* glut_max1_l: none given (1 and 0) */
static const char *const glut_out[] = {"glut_max1_l.length",
                                       "glut_max1_l.moment_arm.hip_flexion_l",
                                       "glut_max1_l.moment_arm.hip_adduction_l"};

typedef struct content {
    double factors[NMODEL * 3 * NGROUP];
    double length[2][NMODEL];
    msk_dataset_muscle mu[2];
    double *inputs[2], *outputs[2];
    int32_t *model[2];
} content;

static double value(int muscle, int table, int64_t row, int col)
{
    return (muscle + 1) * 1000.0 + table * 100.0 + (double)row + col / 16.0 - 0.3;
}

static void make_content(content *c)
{
    for (int i = 0; i < NMODEL * 3 * NGROUP; i++)
        c->factors[i] = 0.8 + 0.4 * i / (NMODEL * 3.0 * NGROUP);
    c->mu[0] = (msk_dataset_muscle){"vas_med_l", 7, 4, 2, vas_in, vas_units, vas_out,
                                    c->length[0], vas_lo, vas_hi, vas_default};
    c->mu[1] = (msk_dataset_muscle){"glut_max1_l", 5, 3, 3, glut_in, glut_units,
                                    glut_out, c->length[1], glut_lo, glut_hi, NULL};
    for (int m = 0; m < 2; m++) {
        const msk_dataset_muscle *mu = &c->mu[m];
        for (int k = 0; k < NMODEL; k++)
            c->length[m][k] = 0.1 * (m + 1) + 0.01 * k;
        c->inputs[m] = malloc((size_t)(mu->nsample * mu->nin) * sizeof(double));
        c->outputs[m] = malloc((size_t)(mu->nsample * mu->nout) * sizeof(double));
        c->model[m] = malloc((size_t)mu->nsample * sizeof(int32_t));
        for (int64_t r = 0; r < mu->nsample; r++) {
            for (int j = 0; j < mu->nin; j++)
                c->inputs[m][r * mu->nin + j] = value(m, 0, r, j);
            for (int j = 0; j < mu->nout; j++)
                c->outputs[m][r * mu->nout + j] = value(m, 1, r, j);
            c->model[m][r] = (int32_t)(r * NMODEL / mu->nsample);
        }
    }
}

static void free_content(content *c)
{
    for (int m = 0; m < 2; m++) {
        free(c->inputs[m]);
        free(c->outputs[m]);
        free(c->model[m]);
    }
}

static msk_dataset_header make_header(const content *c)
{
    return (msk_dataset_header){
        .program_version = "0.1.0-test", .model_file = "models/Hamner_modified.osim",
        .model_sha256 = "0123456789abcdef0123456789abcdef0123456789abcdef0123456789abcdef",
        .plan = plan_text, .seed = seed, .nmodel = NMODEL, .ngroup = NGROUP,
        .group_names = group_names, .nbody = NBODY, .body_names = body_names,
        .body_group = body_group, .factors = c->factors};
}

/* Writes the content; every muscle in two row blocks, the later block first. */
static int write_file_as(const char *path, const content *c, const char *model_file)
{
    msk_error err;
    msk_dataset_header h = make_header(c);
    if (model_file) h.model_file = model_file;
    msk_dataset *ds = msk_dataset_create(path, &h, &err);
    if (!ds) {
        fprintf(stderr, "FAIL create: %s\n", err.message);
        return 0;
    }
    for (int m = 0; m < 2; m++) {
        int index = msk_dataset_add_muscle(ds, &c->mu[m], &err);
        TEST_CHECK(index == m, "add_muscle %d returned %d: %s", m, index,
                   index < 0 ? err.message : "");
    }
    for (int m = 0; m < 2; m++) {
        const msk_dataset_muscle *mu = &c->mu[m];
        int64_t split = mu->nsample / 2;
        int64_t row0[2] = {split, 0}, nrow[2] = {mu->nsample - split, split};
        for (int b = 0; b < 2; b++) {
            int rc = msk_dataset_write_rows(ds, m, row0[b], nrow[b],
                                            c->inputs[m] + row0[b] * mu->nin,
                                            c->outputs[m] + row0[b] * mu->nout,
                                            c->model[m] + row0[b], &err);
            TEST_CHECK(rc == MSK_OK, "write_rows: %s", err.message);
        }
    }
    /* Argument errors leave the file intact. */
    int32_t bad_model = NMODEL;
    double x[8] = {0}, nan_row[8] = {NAN};
    TEST_CHECK(msk_dataset_write_rows(ds, 0, 6, 2, c->inputs[0], c->outputs[0],
                                      c->model[0], &err) == MSK_FAIL &&
                   strstr(err.message, "outside"),
               "rows past the end accepted: %s", err.message);
    TEST_CHECK(msk_dataset_write_rows(ds, 0, 0, 1, x, x, &bad_model, &err) == MSK_FAIL &&
                   strstr(err.message, "model index"),
               "model index %d accepted: %s", bad_model, err.message);
    int32_t good_model = 0;
    TEST_CHECK(msk_dataset_write_rows(ds, 0, 0, 1, nan_row, x, &good_model, &err) ==
                       MSK_FAIL &&
                   strstr(err.message, "scale.femur_l.x") && strstr(err.message, "finite"),
               "NaN input accepted: %s", err.message);
    TEST_CHECK(msk_dataset_write_rows(ds, 2, 0, 1, x, x, &good_model, &err) == MSK_FAIL,
               "muscle 2 accepted");
    TEST_CHECK(msk_dataset_add_muscle(ds, &c->mu[0], &err) == MSK_FAIL &&
                   strstr(err.message, "/muscles/vas_med_l"),
               "muscle added twice: %s", err.message);
    int rc = msk_dataset_close(ds, &err);
    TEST_CHECK(rc == MSK_OK, "close: %s", err.message);
    return rc == MSK_OK;
}

static int write_file(const char *path, const content *c)
{
    return write_file_as(path, c, NULL);
}

/* ---- reading back ------------------------------------------------------- */

static void check_strings(const char *what, int n, const char *const *got,
                          const char *const *expected)
{
    for (int i = 0; i < n; i++)
        TEST_CHECK(got && got[i] && strcmp(got[i], expected[i]) == 0,
                   "%s %d: '%s', expected '%s'", what, i, got && got[i] ? got[i] : "(null)",
                   expected[i]);
}

static void check_file(const char *path, const content *c)
{
    msk_error err;
    msk_dataset *ds = msk_dataset_open(path, &err);
    if (!ds) {
        TEST_CHECK(0, "open %s: %s", path, err.message);
        return;
    }
    TEST_CHECK(msk_dataset_nmodel(ds) == NMODEL, "nmodel %d", msk_dataset_nmodel(ds));
    TEST_CHECK(msk_dataset_seed(ds) == seed, "seed %llu",
               (unsigned long long)msk_dataset_seed(ds));
    msk_dataset_header h = make_header(c);
    const char *keys[] = {"program_version", "model_file", "model_sha256", "plan"};
    const char *values[] = {h.program_version, h.model_file, h.model_sha256, h.plan};
    for (int i = 0; i < 4; i++) {
        const char *got = msk_dataset_attribute(ds, keys[i]);
        TEST_CHECK(got && strcmp(got, values[i]) == 0, "attribute %s: '%s'", keys[i],
                   got ? got : "(null)");
    }
    TEST_CHECK(msk_dataset_attribute(ds, "format") == NULL, "unknown key answered");

    int ncol = 0;
    const char *const *cols = NULL;
    const double *f = msk_dataset_factors(ds, &ncol, &cols);
    const char *const expected_cols[] = {"pelvis.x", "pelvis.y", "pelvis.z",
                                         "femur_l.x", "femur_l.y", "femur_l.z"};
    TEST_CHECK(ncol == 3 * NGROUP, "factor columns %d", ncol);
    if (ncol == 3 * NGROUP) {
        check_strings("factor column", ncol, cols, expected_cols);
        for (int i = 0; i < NMODEL * ncol; i++)
            TEST_CHECK(f[i] == c->factors[i], "factor %d: %.17g", i, f[i]);
    }

    TEST_CHECK(msk_dataset_nmuscle(ds) == 2, "nmuscle %d", msk_dataset_nmuscle(ds));
    TEST_CHECK(msk_dataset_find_muscle(ds, "nonesuch") == -1, "found nonesuch");
    /* No creation-order index: muscles come back in name order. */
    const msk_dataset_muscle *first = msk_dataset_muscle_info(ds, 0);
    TEST_CHECK(first && strcmp(first->name, "glut_max1_l") == 0, "muscle 0 is %s",
               first ? first->name : "(null)");
    TEST_CHECK(msk_dataset_muscle_info(ds, 2) == NULL, "muscle 2 exists");
    for (int m = 0; m < 2; m++) {
        const msk_dataset_muscle *want = &c->mu[m];
        int i = msk_dataset_find_muscle(ds, want->name);
        const msk_dataset_muscle *mu = msk_dataset_muscle_info(ds, i);
        TEST_CHECK(mu != NULL, "muscle %s missing", want->name);
        if (!mu)
            continue;
        TEST_CHECK(strcmp(mu->name, want->name) == 0, "name %s", mu->name);
        TEST_CHECK(mu->nsample == want->nsample && mu->nin == want->nin &&
                       mu->nout == want->nout,
                   "%s: shape %lld x %d / %d", mu->name, (long long)mu->nsample, mu->nin,
                   mu->nout);
        if (mu->nin != want->nin || mu->nout != want->nout || mu->nsample != want->nsample)
            continue;
        check_strings("input name", mu->nin, mu->in_names, want->in_names);
        check_strings("input unit", mu->nin, mu->in_units, want->in_units);
        check_strings("output name", mu->nout, mu->out_names, want->out_names);
        for (int k = 0; k < NMODEL; k++)
            TEST_CHECK(mu->default_length[k] == want->default_length[k],
                       "%s default_length %d: %.17g", mu->name, k, mu->default_length[k]);
        for (int k = 0; k < mu->nin; k++) {
            TEST_CHECK(mu->domain_lo[k] == want->domain_lo[k] && mu->domain_hi[k] == want->domain_hi[k],
                       "%s domain %d: [%.17g, %.17g]", mu->name, k, mu->domain_lo[k], mu->domain_hi[k]);
            double d = want->input_default ? want->input_default[k] : strcmp(want->in_units[k], "1") == 0 ? 1.0 : 0.0;
            TEST_CHECK(mu->input_default[k] == d, "%s default %d: %.17g, expected %.17g", mu->name, k,
                       mu->input_default[k], d);
        }

        /* Whole table in one read, then a middle block with one buffer. */
        size_t nin = (size_t)(mu->nsample * mu->nin), nout = (size_t)(mu->nsample * mu->nout);
        double *in = malloc(nin * sizeof *in), *out = malloc(nout * sizeof *out);
        int32_t *model = malloc((size_t)mu->nsample * sizeof *model);
        int rc = msk_dataset_read_rows(ds, i, 0, mu->nsample, in, out, model, &err);
        TEST_CHECK(rc == MSK_OK, "read_rows: %s", err.message);
        for (size_t k = 0; rc == MSK_OK && k < nin; k++)
            TEST_CHECK(in[k] == c->inputs[m][k], "%s input %zu: %.17g", mu->name, k, in[k]);
        for (size_t k = 0; rc == MSK_OK && k < nout; k++)
            TEST_CHECK(out[k] == c->outputs[m][k], "%s output %zu: %.17g", mu->name, k,
                       out[k]);
        for (int64_t r = 0; rc == MSK_OK && r < mu->nsample; r++)
            TEST_CHECK(model[r] == c->model[m][r], "%s model %lld: %d", mu->name,
                       (long long)r, model[r]);
        memset(out, 0, nout * sizeof *out);
        rc = msk_dataset_read_rows(ds, i, 1, 2, NULL, out, NULL, &err);
        TEST_CHECK(rc == MSK_OK, "read_rows 1..2: %s", err.message);
        for (int k = 0; rc == MSK_OK && k < 2 * mu->nout; k++)
            TEST_CHECK(out[k] == c->outputs[m][mu->nout + k], "%s block output %d",
                       mu->name, k);
        rc = msk_dataset_read_rows(ds, i, mu->nsample - 1, 2, in, NULL, NULL, &err);
        TEST_CHECK(rc == MSK_FAIL && strstr(err.message, path) &&
                       strstr(err.message, "outside"),
                   "read past the end: %s", rc ? err.message : "accepted");
        free(in);
        free(out);
        free(model);
    }
    msk_dataset_close_read(ds);
}

/* ---- the identity of samples ------------------------------------------- */
static void samples_digests(const char *path, char hex[2][65])
{
    msk_error err;
    msk_dataset *ds = msk_dataset_open(path, &err);
    TEST_CHECK(ds != NULL, "open %s: %s", path, err.message);
    for (int i = 0; i < 2; i++) {
        hex[i][0] = '\0';
        if (ds) TEST_CHECK(msk_dataset_samples_sha256(ds, i, hex[i], &err) == MSK_OK, "samples_sha256: %s", err.message);
    }
    if (ds) msk_dataset_close_read(ds);
}

/* The same samples under another header give the same digests; one changed
 * output or domain bound another. */
static void samples_identity(content *c)
{
    char a[4200], b[4200], ha[2][65], hb[2][65];
    tmp_path(a, sizeof a, "id_a.h5");
    tmp_path(b, sizeof b, "id_b.h5");
    if (!write_file_as(a, c, "Hamner_modified.osim") || !write_file_as(b, c, "another_name.osim")) return;
    samples_digests(a, ha);
    samples_digests(b, hb);
    for (int i = 0; i < 2; i++) TEST_CHECK(strcmp(ha[i], hb[i]) == 0, "muscle %d: digest depends on the header", i);
    TEST_CHECK(strcmp(ha[0], ha[1]) != 0, "two muscles, one digest");
    c->outputs[0][3] = nextafter(c->outputs[0][3], INFINITY); /* vas_med_l: index 1 in name order */
    if (write_file_as(b, c, "Hamner_modified.osim")) {
        samples_digests(b, hb);
        TEST_CHECK(strcmp(ha[0], hb[0]) == 0, "glut_max1_l changed with vas_med_l's rows");
        TEST_CHECK(strcmp(ha[1], hb[1]) != 0, "one ulp in an output left the digest unchanged");
    }
    c->outputs[0][3] = nextafter(c->outputs[0][3], -INFINITY);
    double lo = c->mu[1].domain_lo[0];
    double changed[3] = {lo - 0.1, glut_lo[1], glut_lo[2]};
    c->mu[1].domain_lo = changed;
    if (write_file_as(b, c, "Hamner_modified.osim")) {
        samples_digests(b, hb);
        TEST_CHECK(strcmp(ha[0], hb[0]) != 0, "a domain bound left the digest unchanged");
    }
    c->mu[1].domain_lo = glut_lo;
    printf("  samples digest: same under another model_file, changed by one ulp of one output\n");
}

/* ---- files -------------------------------------------------------------- */

static unsigned char *read_bytes(const char *path, size_t *size)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return NULL;
    unsigned char *buf = NULL;
    size_t n = 0, cap = 0;
    for (;;) {
        if (n == cap) {
            cap = cap ? 2 * cap : 65536;
            unsigned char *grown = realloc(buf, cap);
            if (!grown)
                break;
            buf = grown;
        }
        size_t got = fread(buf + n, 1, cap - n, f);
        n += got;
        if (got == 0)
            break;
    }
    fclose(f);
    *size = n;
    return buf;
}

static void write_bytes(const char *path, const unsigned char *buf, size_t size)
{
    FILE *f = fopen(path, "wb");
    if (!f || fwrite(buf, 1, size, f) != size) {
        fprintf(stderr, "FAIL: cannot write %s\n", path);
        exit(1);
    }
    fclose(f);
}

/* Runs fn in a child process; fn writes its result line into buf. Returns 0
 * and the line in msg, or -1 if the child crashed. With exec_out the child
 * ends by exec of /bin/true, so that neither HDF5's exit handler nor
 * valgrind's leak check runs in it; otherwise it exits normally, and a crash
 * in HDF5's exit handler shows here as a signal. */
static int in_child(void (*fn)(const char *, char *, size_t), const char *arg,
                    int exec_out, char *msg, size_t size)
{
    int fds[2];
    fflush(NULL);
    if (pipe(fds) != 0) {
        fprintf(stderr, "FAIL: pipe\n");
        exit(1);
    }
    pid_t pid = fork();
    if (pid < 0) {
        fprintf(stderr, "FAIL: fork\n");
        exit(1);
    }
    if (pid == 0) {
        close(fds[0]);
        char result[1100] = "";
        fn(arg, result, sizeof result);
        size_t n = strlen(result);
        if (write(fds[1], result, n) != (ssize_t)n)
            _exit(3);
        close(fds[1]);
        if (exec_out) {
            execl("/bin/true", "true", (char *)NULL);
            _exit(0);
        }
        exit(0);
    }
    close(fds[1]);
    size_t n = 0;
    ssize_t got;
    while (n < size - 1 && (got = read(fds[0], msg + n, size - 1 - n)) > 0)
        n += (size_t)got;
    msg[n] = '\0';
    close(fds[0]);
    int status = 0;
    waitpid(pid, &status, 0);
    if (WIFSIGNALED(status) || !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
        snprintf(msg, size, "child %s %d", WIFSIGNALED(status) ? "killed by signal" : "exit",
                 WIFSIGNALED(status) ? WTERMSIG(status) : WEXITSTATUS(status));
        return -1;
    }
    return 0;
}

/* Child: opens path and reads every row of every muscle. Result "0" accepted,
 * "1<message>" refused by open, "2<message>" refused by a read. */
static void open_and_read(const char *path, char *result, size_t size)
{
    msk_error err;
    msk_dataset *ds = msk_dataset_open(path, &err);
    if (!ds) {
        snprintf(result, size, "1%s", err.message);
        return;
    }
    snprintf(result, size, "0");
    for (int i = 0; i < msk_dataset_nmuscle(ds); i++) {
        const msk_dataset_muscle *mu = msk_dataset_muscle_info(ds, i);
        double *in = malloc((size_t)(mu->nsample * mu->nin + 1) * sizeof *in);
        double *out = malloc((size_t)(mu->nsample * mu->nout + 1) * sizeof *out);
        int32_t *model = malloc((size_t)(mu->nsample + 1) * sizeof *model);
        if (msk_dataset_read_rows(ds, i, 0, mu->nsample, in, out, model, &err))
            snprintf(result, size, "2%s", err.message);
        free(in);
        free(out);
        free(model);
    }
    msk_dataset_close_read(ds);
}

/* Opens a file in a child and reads it all. Returns 0 accepted, 1 refused by
 * open, 2 refused by a read, -1 crashed; msg receives the error line.
 *
 * A child, because HDF5 1.10.8 leaks an object header when a metadata
 * checksum fails (HDFGroup/hdf5#3790, fixed in 1.14.5) and then prints
 * "infinite loop closing library" at exit: that leak must not count against
 * this test's own valgrind run, and a crash inside HDF5 on a damaged file is
 * reported as a failure naming the damage. */
static int probe(const char *path, char *msg, size_t size)
{
    char result[1100];
    if (in_child(open_and_read, path, 1, result, sizeof result) || !result[0]) {
        snprintf(msg, size, "crashed: %.1000s", result);
        return -1;
    }
    snprintf(msg, size, "%s", result + 1);
    return result[0] - '0';
}

/* The file must be refused, with its name (and `word`, if any) in the one
 * message line. */
static void expect_refused(const char *path, const char *word, const char *what)
{
    char msg[1100];
    int rc = probe(path, msg, sizeof msg);
    TEST_CHECK(rc == 1, "%s: %s", what, rc == 0 ? "accepted" : msg);
    if (rc != 1)
        return;
    TEST_CHECK(strstr(msg, path) != NULL, "%s: message without the file: %s", what, msg);
    TEST_CHECK(!word || strstr(msg, word) != NULL, "%s: message without '%s': %s", what,
               word, msg);
    TEST_CHECK(strchr(msg, '\n') == NULL, "%s: message of several lines", what);
    printf("  %-28s %s\n", what, msg);
}

/* Copies `from` to `to` and applies an edit with the HDF5 API. */
static hid_t reopen_copy(const char *from, const char *to)
{
    size_t n;
    unsigned char *buf = read_bytes(from, &n);
    write_bytes(to, buf, n);
    free(buf);
    hid_t f = H5Fopen(to, H5F_ACC_RDWR, H5P_DEFAULT);
    if (f < 0) {
        fprintf(stderr, "FAIL: cannot reopen %s\n", to);
        exit(1);
    }
    return f;
}

static void set_string_attribute(hid_t loc, const char *name, const char *value,
                                 int variable)
{
    if (H5Aexists(loc, name) > 0)
        H5Adelete(loc, name);
    hid_t type = H5Tcopy(H5T_C_S1);
    H5Tset_size(type, variable ? H5T_VARIABLE : strlen(value));
    hid_t space = H5Screate(H5S_SCALAR);
    hid_t a = H5Acreate2(loc, name, type, space, H5P_DEFAULT, H5P_DEFAULT);
    if (variable)
        H5Awrite(a, type, &value);
    else
        H5Awrite(a, type, value);
    H5Aclose(a);
    H5Sclose(space);
    H5Tclose(type);
}

static void damaged_files(const char *good)
{
    char path[4200];
    size_t size;
    unsigned char *bytes = read_bytes(good, &size);
    TEST_CHECK(bytes && size > 1000, "cannot read %s back", good);
    if (!bytes)
        return;

    tmp_path(path, sizeof path, "missing.h5");
    expect_refused(path, "No such file", "missing file");

    tmp_path(path, sizeof path, "truncated.h5");
    write_bytes(path, bytes, size / 2);
    expect_refused(path, NULL, "truncated copy");
    write_bytes(path, bytes, 100);
    expect_refused(path, NULL, "first 100 bytes");

    /* The middle third: raw data, and metadata that carries checksums in
       this file format (raw data has none: damage there cannot be seen). */
    tmp_path(path, sizeof path, "flipped.h5");
    unsigned char *copy = malloc(size);
    memcpy(copy, bytes, size);
    for (size_t k = size / 3; k < 2 * size / 3; k++)
        copy[k] ^= 0xff;
    write_bytes(path, copy, size);
    expect_refused(path, NULL, "middle third flipped");

    tmp_path(path, sizeof path, "text.h5");
    const char *text = "muscle\tlength\nvas_med_l\t0.1\n";
    write_bytes(path, (const unsigned char *)text, strlen(text));
    expect_refused(path, "not an HDF5 file", "text file");

    tmp_path(path, sizeof path, "empty.h5");
    write_bytes(path, (const unsigned char *)"", 0);
    expect_refused(path, "not an HDF5 file", "empty file");

    /* Every 61st byte flipped on its own (and the first 64 one by one: the
       superblock): refused or read, never a crash. */
    int tried = 0, refused = 0;
    for (size_t k = 0; k < size; k += k < 64 ? 1 : 61) {
        memcpy(copy, bytes, size);
        copy[k] ^= 0x5a;
        write_bytes(path, copy, size);
        char msg[1100];
        int rc = probe(path, msg, sizeof msg);
        TEST_CHECK(rc >= 0, "byte %zu flipped: %s", k, msg);
        TEST_CHECK(rc <= 0 || strstr(msg, path), "byte %zu flipped: message without the file: %s",
                   k, msg);
        refused += rc > 0;
        tried++;
    }
    printf("  single-byte damage: %d of %d copies refused (the rest hit raw data or"
           " unused bytes)\n", refused, tried);
    free(copy);
    free(bytes);

    /* Valid HDF5, but not ours or not this version. */
    tmp_path(path, sizeof path, "plain.h5");
    hid_t f = H5Fcreate(path, H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    hsize_t dims[1] = {3};
    hid_t space = H5Screate_simple(1, dims, NULL);
    hid_t d = H5Dcreate2(f, "x", H5T_IEEE_F64LE, space, H5P_DEFAULT, H5P_DEFAULT,
                         H5P_DEFAULT);
    H5Dclose(d);
    H5Sclose(space);
    H5Fclose(f);
    expect_refused(path, "format", "HDF5 without 'format'");

    tmp_path(path, sizeof path, "foreign.h5");
    f = reopen_copy(good, path);
    set_string_attribute(f, "format", "someone-elses-format", 1);  /* h5py style */
    H5Fclose(f);
    expect_refused(path, "format", "foreign format (vlen)");

    /* version 1 files (no input domains) are refused */
    tmp_path(path, sizeof path, "version1.h5");
    f = reopen_copy(good, path);
    H5Adelete(f, "format_version");
    int32_t two = MSK_DATASET_FORMAT_VERSION - 1;
    space = H5Screate(H5S_SCALAR);
    hid_t a = H5Acreate2(f, "format_version", H5T_STD_I32LE, space, H5P_DEFAULT,
                         H5P_DEFAULT);
    H5Awrite(a, H5T_NATIVE_INT32, &two);
    H5Aclose(a);
    H5Sclose(space);
    H5Fclose(f);
    expect_refused(path, "format_version 1 not supported", "format_version 1");

    tmp_path(path, sizeof path, "no_model.h5");
    f = reopen_copy(good, path);
    H5Ldelete(f, "/muscles/vas_med_l/model", H5P_DEFAULT);
    H5Fclose(f);
    expect_refused(path, "/muscles/vas_med_l/model", "missing dataset");

    tmp_path(path, sizeof path, "short_length.h5");
    f = reopen_copy(good, path);
    H5Ldelete(f, "/muscles/glut_max1_l/default_length", H5P_DEFAULT);
    dims[0] = NMODEL - 1;
    space = H5Screate_simple(1, dims, NULL);
    d = H5Dcreate2(f, "/muscles/glut_max1_l/default_length", H5T_IEEE_F64LE, space,
                   H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    H5Dclose(d);
    H5Sclose(space);
    H5Fclose(f);
    expect_refused(path, "/muscles/glut_max1_l/default_length: expected 3", "short default_length");

    tmp_path(path, sizeof path, "columns.h5");
    f = reopen_copy(good, path);
    d = H5Dopen2(f, "/muscles/vas_med_l/outputs", H5P_DEFAULT);
    H5Adelete(d, "columns");
    hid_t type = H5Tcopy(H5T_C_S1);
    H5Tset_size(type, 4);
    dims[0] = 3;
    space = H5Screate_simple(1, dims, NULL);
    a = H5Acreate2(d, "columns", type, space, H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(a, type, "abcdefghijkl");
    H5Aclose(a);
    H5Sclose(space);
    H5Tclose(type);
    H5Dclose(d);
    H5Fclose(f);
    expect_refused(path, "/muscles/vas_med_l/outputs attribute 'columns': expected 2 strings, found 3",
                   "3 column names for 2");
}

/* ---- a full disk -------------------------------------------------------- */

/* Fills the filesystem of dir, then frees `leave` bytes. */
static void fill_disk(const char *dir_path, long leave)
{
    char filler[4200];
    snprintf(filler, sizeof filler, "%s/filler", dir_path);
    FILE *f = fopen(filler, "wb");
    static const char zeros[4096];
    if (!f)
        return;
    while (fwrite(zeros, 1, sizeof zeros, f) == sizeof zeros) {
    }
    fclose(f);
    struct stat st;
    if (stat(filler, &st) == 0)
        if (truncate(filler, st.st_size > leave ? st.st_size - leave : 0) != 0) {
        }
}

/* Child, on a filesystem with about 160 KiB free: the header fits, a muscle
 * of 5 MB does not and is refused when it is added, the file still closes
 * (with an error: it is incomplete); then, the disk full, create is refused. */
static void full_disk(const char *dir_path, char *result, size_t size)
{
    char path[4200];
    snprintf(path, sizeof path, "%s/x.h5", dir_path);
    fill_disk(dir_path, 160 * 1024);
    content c;
    make_content(&c);
    msk_dataset_header h = make_header(&c);
    msk_error err;
    msk_dataset *ds = msk_dataset_create(path, &h, &err);
    if (!ds) {
        snprintf(result, size, "create with 160 KiB free: %s", err.message);
        free_content(&c);
        return;
    }
    msk_dataset_muscle big = c.mu[0];
    big.nsample = 100000;
    if (msk_dataset_add_muscle(ds, &big, &err) >= 0) {
        snprintf(result, size, "a 5 MB muscle was accepted with 160 KiB free");
    } else if (!strstr(err.message, path) || !strstr(err.message, "No space left")) {
        snprintf(result, size, "message: %s", err.message);
    } else {
        printf("  %-28s %s\n", "full disk, add_muscle", err.message);
        if (msk_dataset_add_muscle(ds, &c.mu[1], &err) < 0)
            snprintf(result, size, "a small muscle refused after a big one: %s", err.message);
    }
    if (msk_dataset_close(ds, &err) == MSK_OK)
        snprintf(result, size, "close of an incomplete file succeeded");
    else
        printf("  %-28s %s\n", "full disk, close", err.message);
    remove(path);
    fill_disk(dir_path, 0);
    if ((ds = msk_dataset_create(path, &h, &err)) != NULL) {
        snprintf(result, size, "create on a full disk succeeded");
        msk_dataset_close(ds, NULL);
    } else if (!strstr(err.message, path) || !strstr(err.message, "No space left")) {
        snprintf(result, size, "full disk, create: message: %s", err.message);
    } else {
        printf("  %-28s %s\n", "full disk, create", err.message);
    }
    free_content(&c);
    fflush(stdout);
}

/* On MSK_TEST_SMALL_FS (a directory on a small filesystem, emptied by the
 * test) or, as root, on a 1 MiB tmpfs mounted for the test; else skipped. */
static void full_disk_test(void)
{
    const char *small = getenv("MSK_TEST_SMALL_FS");
    char mnt[4200], cmd[8600];
    int mounted = 0;
    if (small && *small) {
        snprintf(mnt, sizeof mnt, "%s", small);
    } else if (geteuid() == 0) {
        tmp_path(mnt, sizeof mnt, "small_fs");
        snprintf(cmd, sizeof cmd, "mount -t tmpfs -o size=1m tmpfs '%s' 2>/dev/null", mnt);
        if (mkdir(mnt, 0700) != 0 || system(cmd) != 0) {
            printf("  full disk: cannot mount a tmpfs: skipped\n");
            return;
        }
        mounted = 1;
    } else {
        printf("  full disk: not root and MSK_TEST_SMALL_FS unset: skipped\n");
        return;
    }
    char result[1100];
    int rc = in_child(full_disk, mnt, 0, result, sizeof result);
    TEST_CHECK(rc == 0 && result[0] == '\0', "full disk: %s", result);
    snprintf(cmd, sizeof cmd, "rm -f '%s/filler' '%s/x.h5'", mnt, mnt);
    if (system(cmd) != 0)
        fprintf(stderr, "warning: %s failed\n", cmd);
    if (mounted) {
        snprintf(cmd, sizeof cmd, "umount '%s'", mnt);
        if (system(cmd) != 0)
            fprintf(stderr, "warning: %s failed\n", cmd);
    }
}

/* ---- edge sizes --------------------------------------------------------- */

/* No factor groups (an unscaled run), one body, a muscle without samples:
 * empty datasets and attributes round-trip. */
static void edge_sizes(void)
{
    char path[4200];
    tmp_path(path, sizeof path, "edge.h5");
    const char *bodies[] = {"ground"};
    int groups_of_bodies[] = {-1};
    msk_dataset_header h = {.program_version = "", .plan = "", .seed = 0, .nmodel = 1,
                            .ngroup = 0, .nbody = 1, .body_names = bodies,
                            .body_group = groups_of_bodies};
    double length = 0.25;
    const char *in[] = {"knee_angle_l"}, *units[] = {"rad"}, *out[] = {"x.length"};
    double lo = -1.0, hi = 1.0;
    msk_dataset_muscle mu = {"x", 0, 1, 1, in, units, out, &length, &lo, &hi, NULL};
    msk_error err;
    msk_dataset *ds = msk_dataset_create(path, &h, &err);
    TEST_CHECK(ds != NULL, "edge create: %s", err.message);
    if (!ds)
        return;
    TEST_CHECK(msk_dataset_add_muscle(ds, &mu, &err) == 0, "edge add: %s", err.message);
    TEST_CHECK(msk_dataset_write_rows(ds, 0, 0, 0, NULL, NULL, NULL, &err) == MSK_OK,
               "edge: empty write: %s", err.message);
    TEST_CHECK(msk_dataset_close(ds, &err) == MSK_OK, "edge close: %s", err.message);
    ds = msk_dataset_open(path, &err);
    TEST_CHECK(ds != NULL, "edge open: %s", err.message);
    if (!ds)
        return;
    int ncol = -1;
    msk_dataset_factors(ds, &ncol, NULL);
    const msk_dataset_muscle *m = msk_dataset_muscle_info(ds, 0);
    TEST_CHECK(ncol == 0, "edge: %d factor columns", ncol);
    TEST_CHECK(msk_dataset_attribute(ds, "model_file") == NULL, "edge: model_file present");
    TEST_CHECK(msk_dataset_attribute(ds, "plan") && !*msk_dataset_attribute(ds, "plan"),
               "edge: plan not empty");
    TEST_CHECK(m && m->nsample == 0 && m->nin == 1 && m->default_length[0] == 0.25,
               "edge: muscle read back wrong");
    msk_dataset_close_read(ds);
}

/* ---- main --------------------------------------------------------------- */

int main(void)
{
    const char *tmp = getenv("TMPDIR");
    snprintf(dir, sizeof dir, "%s/test_dataset.%ld", tmp && *tmp ? tmp : "/tmp",
             (long)getpid());
    if (mkdir(dir, 0700) != 0) {
        fprintf(stderr, "FAIL: cannot create %s\n", dir);
        return 1;
    }
    content c;
    make_content(&c);
    char a[4200], b[4200];
    tmp_path(a, sizeof a, "a.h5");
    tmp_path(b, sizeof b, "b.h5");

    if (write_file(a, &c)) {
        check_file(a, &c);

        /* A second second on the clock: any timestamp would now differ. */
        struct timespec pause = {1, 100000000};
        nanosleep(&pause, NULL);
        if (write_file(b, &c)) {
            size_t na, nb;
            unsigned char *ba = read_bytes(a, &na), *bb = read_bytes(b, &nb);
            TEST_CHECK(ba && bb && na == nb && memcmp(ba, bb, na) == 0,
                       "equal content, different bytes (%zu and %zu bytes)", na, nb);
            printf("  same content twice: %zu bytes, identical: %s\n", na,
                   ba && bb && na == nb && memcmp(ba, bb, na) == 0 ? "yes" : "no");
            free(ba);
            free(bb);
        }

        { /* h5dump (hdf5-tools) comes with scripts/setup.sh: missing, the checks fail */
            char cmd[8600];
            snprintf(cmd, sizeof cmd, "h5dump -H '%s' >/dev/null", a);
            TEST_CHECK(system(cmd) == 0, "%s failed", cmd);
            snprintf(cmd, sizeof cmd, "h5dump '%s' >/dev/null", a);
            TEST_CHECK(system(cmd) == 0, "%s failed", cmd);
        }
        damaged_files(a);
    }

    /* Bad headers are refused before any file is made. */
    msk_error err;
    msk_dataset_header h = make_header(&c);
    int bad_group[NBODY] = {-1, 0, 2, 1};
    h.body_group = bad_group;
    tmp_path(b, sizeof b, "bad_header.h5");
    TEST_CHECK(msk_dataset_create(b, &h, &err) == NULL && strstr(err.message, "femur_l"),
               "body group 2 of 2 accepted");
    h = make_header(&c);
    h.nmodel = 0;
    TEST_CHECK(msk_dataset_create(b, &h, &err) == NULL, "nmodel 0 accepted");
    tmp_path(b, sizeof b, "no_such_dir/x.h5");
    h = make_header(&c);
    TEST_CHECK(msk_dataset_create(b, &h, &err) == NULL && strstr(err.message, b),
               "create in a missing directory: %s", err.message);
    printf("  %-28s %s\n", "missing directory", err.message);

    edge_sizes();
    samples_identity(&c);
    full_disk_test();

    free_content(&c);
    char cmd[4300];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    if (system(cmd) != 0)
        fprintf(stderr, "warning: could not remove %s\n", dir);
    return test_finish("test_dataset");
}
