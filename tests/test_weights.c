/* test_weights.c - the network file (msk/weights.h): a random network saved
 * with full metadata and loaded back bit for bit; equal content gives equal
 * bytes; h5dump reads it; missing, damaged, foreign and inconsistent files
 * are refused with one line naming the file (and the object where there is
 * one), never a crash; bad arguments to save leave no file behind. */
#define _POSIX_C_SOURCE 200809L
#include <hdf5.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "msk/dataset.h"
#include "msk/weights.h"
#include "test_util.h"

#define NIN 7
#define NH1 12
#define NH2 9
#define NCOORD 3

static char dir[4096];

static void tmp_path(char *out, size_t size, const char *name)
{
    snprintf(out, size, "%s/%s", dir, name);
}

static int exists(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0;
}

static unsigned char *read_bytes(const char *path, size_t *n)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return NULL;
    fseek(f, 0, SEEK_END);
    long size = ftell(f);
    fseek(f, 0, SEEK_SET);
    unsigned char *buf = malloc(size > 0 ? (size_t)size : 1);
    *n = buf ? fread(buf, 1, (size_t)size, f) : 0;
    fclose(f);
    return buf;
}

static int write_bytes(const char *path, const void *buf, size_t n)
{
    FILE *f = fopen(path, "wb");
    if (!f)
        return 0;
    int ok = fwrite(buf, 1, n, f) == n;
    return fclose(f) == 0 && ok;
}

/* ---- the content -------------------------------------------------------- */

static msk_mlp *random_network(test_rng *rng, int nin, int nh1, int nh2, int ncoord)
{
    msk_error err;
    msk_mlp *n = msk_mlp_create(nin, nh1, nh2, ncoord, &err);
    if (!n) {
        fprintf(stderr, "FAIL: %s\n", err.message);
        exit(1);
    }
    int np = msk_mlp_nparam(n);
    double *theta = malloc(sizeof *theta * (size_t)np);
    for (int i = 0; i < np; i++)
        theta[i] = test_uniform(rng, -1.0, 1.0);
    theta[1] = -0.0;     /* the sign of zero survives */
    theta[2] = 1e-310;   /* and so do subnormals */
    msk_mlp_set_params(n, theta);
    free(theta);
    for (int i = 0; i < nin; i++) {
        n->in_mean[i] = test_uniform(rng, -0.5, 1.0);
        n->in_scale[i] = test_uniform(rng, 0.1, 0.7);
    }
    n->out_mean = 0.2 + test_uniform(rng, 0, 0.1);
    n->out_scale = 0.03 + test_uniform(rng, 0, 0.01);
    return n;
}

static void make_meta(msk_weights_meta *m, const msk_mlp *n, test_rng *rng)
{
    memset(m, 0, sizeof *m);
    snprintf(m->muscle, sizeof m->muscle, "vas_med_l");
    m->nin = n->nin;
    m->ncoord = n->ncoord;
    int nbody = n->nin - n->ncoord;
    for (int i = 0; i < nbody; i++)
        snprintf(m->in_names[i], MSK_WEIGHTS_NAME_MAX, "scale.body%d.%c", i / 3, "xyz"[i % 3]);
    for (int k = 0; k < n->ncoord; k++)
        snprintf(m->in_names[nbody + k], MSK_WEIGHTS_NAME_MAX, "coordinate_%d", k);
    snprintf(m->out_names[0], MSK_WEIGHTS_NAME_MAX, "vas_med_l.length");
    for (int k = 0; k < n->ncoord; k++)
        snprintf(m->out_names[1 + k], MSK_WEIGHTS_NAME_MAX, "vas_med_l.moment_arm.%s",
                 m->in_names[nbody + k]);
    /* A name of the largest allowed length. */
    if (n->ncoord > 0)
        memset(m->in_names[nbody], 'q', MSK_WEIGHTS_NAME_MAX - 1);
    snprintf(m->program_version, sizeof m->program_version, "0.1.0");
    memset(m->dataset_file, 'd', sizeof m->dataset_file - 1);  /* longest allowed */
    memcpy(m->dataset_file, "data_", 5);
    snprintf(m->model_file, sizeof m->model_file, "Hamner_modified.osim");
    for (int i = 0; i < 64; i++) {
        m->dataset_sha256[i] = "0123456789abcdef"[(i * 7) % 16];
        m->samples_sha256[i] = "0123456789abcdef"[(i * 11 + 1) % 16];
        m->model_sha256[i] = "0123456789abcdef"[(i * 5 + 3) % 16];
    }
    for (int i = 0; i < n->nin; i++) {
        m->domain_lo[i] = test_uniform(rng, -1, 0.5);
        m->domain_hi[i] = m->domain_lo[i] + test_uniform(rng, 0, 2);
        m->input_default[i] = test_uniform(rng, -1, 1);
    }
    m->seed = 0xfedcba9876543210ULL;  /* above 2^63 */
    m->epochs = 400;
    m->batch = 256;
    m->best_epoch = 377;
    m->learning_rate = 1e-3;
    m->moment_weight = 0.25;
    m->ntrain = (int64_t)1 << 40;
    m->nval = 123456789;
    m->nval_models = 5;
    m->val_rmse_length = test_uniform(rng, 0, 1e-4);
    m->val_max_length = test_uniform(rng, 0, 1e-3);
    m->train_rmse_length = test_uniform(rng, 0, 1e-4);
    for (int k = 0; k < n->ncoord; k++) {
        m->val_rmse_moment[k] = test_uniform(rng, 0, 1e-4);
        m->val_max_moment[k] = test_uniform(rng, 0, 1e-3);
        m->train_rmse_moment[k] = test_uniform(rng, 0, 1e-4);
    }
    m->train_seconds = 3.5;
}

#define SAME_BITS(a, b, count) (memcmp((a), (b), sizeof(double) * (size_t)(count)) == 0)

static void compare_networks(const msk_mlp *a, const msk_mlp *b, const char *what)
{
    TEST_CHECK(a->nin == b->nin && a->nh1 == b->nh1 && a->nh2 == b->nh2 &&
                   a->ncoord == b->ncoord,
               "%s: shape %d-%d-%d/%d, expected %d-%d-%d/%d", what, b->nin, b->nh1, b->nh2,
               b->ncoord, a->nin, a->nh1, a->nh2, a->ncoord);
    if (a->nin != b->nin || a->nh1 != b->nh1 || a->nh2 != b->nh2)
        return;
    TEST_CHECK(SAME_BITS(a->in_mean, b->in_mean, a->nin), "%s: in_mean", what);
    TEST_CHECK(SAME_BITS(a->in_scale, b->in_scale, a->nin), "%s: in_scale", what);
    TEST_CHECK(SAME_BITS(&a->out_mean, &b->out_mean, 1), "%s: out_mean", what);
    TEST_CHECK(SAME_BITS(&a->out_scale, &b->out_scale, 1), "%s: out_scale", what);
    TEST_CHECK(SAME_BITS(a->w1, b->w1, a->nh1 * a->nin), "%s: w1", what);
    TEST_CHECK(SAME_BITS(a->b1, b->b1, a->nh1), "%s: b1", what);
    TEST_CHECK(SAME_BITS(a->w2, b->w2, a->nh2 * a->nh1), "%s: w2", what);
    TEST_CHECK(SAME_BITS(a->b2, b->b2, a->nh2), "%s: b2", what);
    TEST_CHECK(SAME_BITS(a->w3, b->w3, a->nh2), "%s: w3", what);
    TEST_CHECK(SAME_BITS(&a->b3, &b->b3, 1), "%s: b3", what);
}

static void compare_meta(const msk_weights_meta *a, const msk_weights_meta *b, const char *what)
{
    TEST_CHECK(strcmp(a->muscle, b->muscle) == 0, "%s: muscle '%s'", what, b->muscle);
    TEST_CHECK(a->nin == b->nin && a->ncoord == b->ncoord, "%s: nin %d ncoord %d", what,
               b->nin, b->ncoord);
    for (int i = 0; i < a->nin && i < MSK_MLP_MAX_IN; i++)
        TEST_CHECK(strcmp(a->in_names[i], b->in_names[i]) == 0, "%s: input name %d '%s'",
                   what, i, b->in_names[i]);
    for (int i = 0; i < 1 + a->ncoord && i <= MSK_MLP_MAX_IN; i++)
        TEST_CHECK(strcmp(a->out_names[i], b->out_names[i]) == 0, "%s: output name %d '%s'",
                   what, i, b->out_names[i]);
    TEST_CHECK(strcmp(a->program_version, b->program_version) == 0, "%s: program_version",
               what);
    TEST_CHECK(strcmp(a->dataset_file, b->dataset_file) == 0, "%s: dataset_file", what);
    TEST_CHECK(strcmp(a->dataset_sha256, b->dataset_sha256) == 0, "%s: dataset_sha256", what);
    TEST_CHECK(strcmp(a->model_sha256, b->model_sha256) == 0, "%s: model_sha256", what);
    TEST_CHECK(strcmp(a->samples_sha256, b->samples_sha256) == 0, "%s: samples_sha256", what);
    TEST_CHECK(strcmp(a->model_file, b->model_file) == 0, "%s: model_file", what);
    TEST_CHECK(SAME_BITS(a->domain_lo, b->domain_lo, a->nin) && SAME_BITS(a->domain_hi, b->domain_hi, a->nin),
               "%s: domain", what);
    TEST_CHECK(SAME_BITS(a->input_default, b->input_default, a->nin), "%s: input defaults", what);
    TEST_CHECK(a->seed == b->seed, "%s: seed %llu", what, (unsigned long long)b->seed);
    TEST_CHECK(a->epochs == b->epochs && a->batch == b->batch &&
                   a->best_epoch == b->best_epoch && a->nval_models == b->nval_models,
               "%s: epochs %d batch %d best_epoch %d nval_models %d", what, b->epochs, b->batch,
               b->best_epoch, b->nval_models);
    TEST_CHECK(a->ntrain == b->ntrain && a->nval == b->nval, "%s: ntrain %lld nval %lld", what,
               (long long)b->ntrain, (long long)b->nval);
    TEST_CHECK(SAME_BITS(&a->learning_rate, &b->learning_rate, 1), "%s: learning_rate", what);
    TEST_CHECK(SAME_BITS(&a->moment_weight, &b->moment_weight, 1), "%s: moment_weight", what);
    TEST_CHECK(SAME_BITS(&a->train_seconds, &b->train_seconds, 1), "%s: train_seconds", what);
    TEST_CHECK(SAME_BITS(&a->val_rmse_length, &b->val_rmse_length, 1), "%s: val_rmse_length",
               what);
    TEST_CHECK(SAME_BITS(&a->val_max_length, &b->val_max_length, 1), "%s: val_max_length",
               what);
    TEST_CHECK(SAME_BITS(&a->train_rmse_length, &b->train_rmse_length, 1),
               "%s: train_rmse_length", what);
    TEST_CHECK(SAME_BITS(a->val_rmse_moment, b->val_rmse_moment, a->ncoord),
               "%s: val_rmse_moment", what);
    TEST_CHECK(SAME_BITS(a->val_max_moment, b->val_max_moment, a->ncoord),
               "%s: val_max_moment", what);
    TEST_CHECK(SAME_BITS(a->train_rmse_moment, b->train_rmse_moment, a->ncoord),
               "%s: train_rmse_moment", what);
}

/* ---- editing a valid file with the HDF5 API ----------------------------- */

/* A copy of `from` at `to` with dataset `name` replaced by a float64 array of
 * the given shape (rank 0..2) filled with `fill`, entry `nan_at` (if >= 0)
 * NaN. */
static int replace_dataset(const char *from, const char *to, const char *name, int rank,
                           const hsize_t *dims, double fill, long nan_at)
{
    size_t n = 0;
    unsigned char *bytes = read_bytes(from, &n);
    int ok = bytes && write_bytes(to, bytes, n);
    free(bytes);
    if (!ok)
        return 0;
    hid_t f = H5Fopen(to, H5F_ACC_RDWR, H5P_DEFAULT);
    if (f < 0)
        return 0;
    size_t count = 1;
    for (int i = 0; i < rank; i++)
        count *= (size_t)dims[i];
    double *v = malloc(sizeof *v * (count ? count : 1));
    for (size_t i = 0; i < count; i++)
        v[i] = fill;
    if (nan_at >= 0)
        v[nan_at] = NAN;
    hid_t space = rank ? H5Screate_simple(rank, dims, NULL) : H5Screate(H5S_SCALAR);
    hid_t d = -1;
    if (space >= 0 && H5Ldelete(f, name, H5P_DEFAULT) >= 0)
        d = H5Dcreate2(f, name, H5T_IEEE_F64LE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    ok = d >= 0 && H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v) >= 0;
    if (d >= 0)
        H5Dclose(d);
    if (space >= 0)
        H5Sclose(space);
    free(v);
    return H5Fclose(f) >= 0 && ok;
}

/* Overwrites the contents of an existing dataset in place (same shape). */
static int overwrite_dataset(const char *path, const char *name, const double *v)
{
    hid_t f = H5Fopen(path, H5F_ACC_RDWR, H5P_DEFAULT);
    if (f < 0)
        return 0;
    hid_t d = H5Dopen2(f, name, H5P_DEFAULT);
    int ok = d >= 0 && H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v) >= 0;
    if (d >= 0)
        H5Dclose(d);
    return H5Fclose(f) >= 0 && ok;
}

/* A copy of `from` at `to` with root attribute `name` replaced by a string
 * (value != NULL) or an int32 (value NULL), or deleted (remove set). */
static int replace_attribute(const char *from, const char *to, const char *name,
                             const char *value, int32_t number, int remove)
{
    size_t n = 0;
    unsigned char *bytes = read_bytes(from, &n);
    int ok = bytes && write_bytes(to, bytes, n);
    free(bytes);
    if (!ok)
        return 0;
    hid_t f = H5Fopen(to, H5F_ACC_RDWR, H5P_DEFAULT);
    if (f < 0)
        return 0;
    ok = H5Adelete(f, name) >= 0;
    if (ok && !remove) {
        hid_t type = value ? H5Tcopy(H5T_C_S1) : H5Tcopy(H5T_STD_I32LE);
        if (value)
            H5Tset_size(type, strlen(value) + 1);
        hid_t space = H5Screate(H5S_SCALAR);
        hid_t a = H5Acreate2(f, name, type, space, H5P_DEFAULT, H5P_DEFAULT);
        ok = a >= 0 && (value ? H5Awrite(a, type, value)
                              : H5Awrite(a, H5T_NATIVE_INT32, &number)) >= 0;
        if (a >= 0)
            H5Aclose(a);
        H5Sclose(space);
        H5Tclose(type);
    }
    return H5Fclose(f) >= 0 && ok;
}

/* A copy with /input_names rewritten as `count` strings, name 0 `first`. */
static int replace_input_names(const char *from, const char *to, int count, const char *first)
{
    size_t n = 0;
    unsigned char *bytes = read_bytes(from, &n);
    int ok = bytes && write_bytes(to, bytes, n);
    free(bytes);
    if (!ok)
        return 0;
    hid_t f = H5Fopen(to, H5F_ACC_RDWR, H5P_DEFAULT);
    if (f < 0)
        return 0;
    size_t width = strlen(first) + 1;
    char *buf = calloc((size_t)count, width);
    memcpy(buf, first, width - 1);
    for (int i = 1; i < count; i++)
        snprintf(buf + (size_t)i * width, width, "x%d", i);
    hid_t type = H5Tcopy(H5T_C_S1);
    H5Tset_size(type, width);
    hsize_t dims[1] = {(hsize_t)count};
    hid_t space = H5Screate_simple(1, dims, NULL);
    hid_t d = -1;
    if (H5Ldelete(f, "input_names", H5P_DEFAULT) >= 0)
        d = H5Dcreate2(f, "input_names", type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    ok = d >= 0 && H5Dwrite(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf) >= 0;
    if (d >= 0)
        H5Dclose(d);
    H5Sclose(space);
    H5Tclose(type);
    free(buf);
    return H5Fclose(f) >= 0 && ok;
}

/* An HDF5 file that is not a network: a root `format` attribute (NULL:
 * none) and one dataset. */
static int foreign_file(const char *path, const char *format)
{
    hid_t f = H5Fcreate(path, H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    if (f < 0)
        return 0;
    int ok = 1;
    hid_t space = H5Screate(H5S_SCALAR);
    if (format) {
        hid_t type = H5Tcopy(H5T_C_S1);
        H5Tset_size(type, strlen(format));
        hid_t a = H5Acreate2(f, "format", type, space, H5P_DEFAULT, H5P_DEFAULT);
        ok = a >= 0 && H5Awrite(a, type, format) >= 0;
        if (a >= 0)
            H5Aclose(a);
        H5Tclose(type);
    }
    double v = 1.0;
    hid_t d = H5Dcreate2(f, "w1", H5T_IEEE_F64LE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    ok = ok && d >= 0 && H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, &v) >= 0;
    if (d >= 0)
        H5Dclose(d);
    H5Sclose(space);
    return H5Fclose(f) >= 0 && ok;
}

/* ---- checks ------------------------------------------------------------- */

/* path must be refused by load with one line that names the file and holds
 * every word given (NULL-terminated list). */
static void expect_refused(const char *what, const char *path, const char *word1,
                           const char *word2)
{
    msk_error err;
    err.message[0] = '\0';
    msk_weights_meta *meta = malloc(sizeof *meta);
    msk_mlp *n = msk_weights_load(path, meta, &err);
    free(meta);
    TEST_CHECK(n == NULL, "%s: accepted", what);
    msk_mlp_destroy(n);
    if (n)
        return;
    const char *rel = strrchr(path, '/') ? strrchr(path, '/') + 1 : path;
    printf("  %-26s ...%s\n", what, strstr(err.message, rel) ? strstr(err.message, rel)
                                                             : err.message);
    TEST_CHECK(strstr(err.message, path) != NULL, "%s: message without the file: %s", what,
               err.message);
    TEST_CHECK(!strchr(err.message, '\n'), "%s: message of several lines: %s", what,
               err.message);
    TEST_CHECK(!word1 || strstr(err.message, word1), "%s: message without '%s': %s", what,
               word1, err.message);
    TEST_CHECK(!word2 || strstr(err.message, word2), "%s: message without '%s': %s", what,
               word2, err.message);
}

static void round_trip(const char *path, const msk_mlp *n, const msk_weights_meta *meta,
                       const char *what)
{
    msk_error err;
    int rc = msk_weights_save(path, n, meta, &err);
    TEST_CHECK(rc == MSK_OK, "%s: save: %s", what, err.message);
    if (rc)
        return;
    char tmp[4200];
    snprintf(tmp, sizeof tmp, "%s.tmp", path);
    TEST_CHECK(!exists(tmp), "%s: %s left behind", what, tmp);

    msk_weights_meta *back = malloc(sizeof *back);
    memset(back, 0xa5, sizeof *back);
    msk_mlp *m = msk_weights_load(path, back, &err);
    TEST_CHECK(m != NULL, "%s: load: %s", what, err.message);
    if (m) {
        compare_networks(n, m, what);
        compare_meta(meta, back, what);
        /* The same function, not just the same numbers. */
        double x[MSK_MLP_MAX_IN], ga[MSK_MLP_MAX_IN], gb[MSK_MLP_MAX_IN];
        for (int i = 0; i < n->nin; i++)
            x[i] = n->in_mean[i] + 0.3 * n->in_scale[i] * (i % 3 - 1);
        double la = msk_mlp_gradient(n, x, ga), lb = msk_mlp_gradient(m, x, gb);
        TEST_CHECK(la == lb && SAME_BITS(ga, gb, n->nin), "%s: evaluations differ", what);
    }
    msk_mlp_destroy(m);
    free(back);

    /* meta may be NULL. */
    m = msk_weights_load(path, NULL, &err);
    TEST_CHECK(m != NULL, "%s: load without meta: %s", what, err.message);
    if (m)
        compare_networks(n, m, what);
    msk_mlp_destroy(m);
}

static void save_refused(const char *what, const char *path, const msk_mlp *n,
                         const msk_weights_meta *meta, const char *word)
{
    msk_error err;
    err.message[0] = '\0';
    int rc = msk_weights_save(path, n, meta, &err);
    TEST_CHECK(rc == MSK_FAIL, "%s: saved", what);
    if (rc == MSK_OK)
        return;
    printf("  %-26s %s\n", what, err.message);
    char tmp[4200];
    snprintf(tmp, sizeof tmp, "%s.tmp", path);
    TEST_CHECK(!exists(path) && !exists(tmp), "%s: a file was left behind", what);
    TEST_CHECK(strstr(err.message, path) != NULL, "%s: message without the file: %s", what,
               err.message);
    TEST_CHECK(!word || strstr(err.message, word), "%s: message without '%s': %s", what, word,
               err.message);
}

/* ---- full disk ---------------------------------------------------------- */

/* Fills the filesystem of dir_path with one file, "filler", then gives
 * back `leave` bytes. */
static void fill_disk(const char *dir_path, long leave)
{
    char filler[4300];
    snprintf(filler, sizeof filler, "%s/filler", dir_path);
    FILE *f = fopen(filler, "wb");
    static const char zeros[4096];
    if (!f)
        return;
    while (fwrite(zeros, 1, sizeof zeros, f) == sizeof zeros) {
    }
    fclose(f);
    struct stat st;
    if (stat(filler, &st) == 0 &&
        truncate(filler, st.st_size > leave ? st.st_size - leave : 0) != 0)
        fprintf(stderr, "warning: cannot truncate %s\n", filler);
}

/* In a child (a crash or a garbled exit of HDF5 shows as its status): an
 * old file is saved, the disk filled (but for `leave` bytes), the save over
 * it refused naming the file and the cause, no temporary file left, the old
 * file intact. Writes "" or what went wrong to result. */
static void full_disk_child(const char *dir_path, long leave, const msk_mlp *n,
                            const msk_weights_meta *meta, char *result, size_t size)
{
    char path[4300], tmp[4400];
    snprintf(path, sizeof path, "%s/x.h5", dir_path);
    snprintf(tmp, sizeof tmp, "%s.tmp", path);
    msk_error err;
    if (msk_weights_save(path, n, meta, &err)) {
        snprintf(result, size, "save on an empty filesystem: %.1000s", err.message);
        return;
    }
    fill_disk(dir_path, leave);
    if (msk_weights_save(path, n, meta, &err) == MSK_OK) {
        snprintf(result, size, "save with %ld bytes free succeeded", leave);
        return;
    }
    char what[64];
    snprintf(what, sizeof what, "full disk, %ld bytes free", leave);
    printf("  %-26s %s\n", what, err.message);
    fflush(stdout);
    msk_mlp *old = msk_weights_load(path, NULL, NULL);
    if (!strstr(err.message, path) || !strstr(err.message, "No space left"))
        snprintf(result, size, "message: %.1000s", err.message);
    else if (exists(tmp))
        snprintf(result, size, "%.1000s left behind", tmp);
    else if (!old)
        snprintf(result, size, "the old file was damaged");
    msk_mlp_destroy(old);
}

/* full_disk_child in a child process, `leave` bytes left free on mnt. */
static void full_disk_case(const char *mnt, long leave, const msk_mlp *n,
                           const msk_weights_meta *meta)
{
    int fds[2];
    fflush(NULL);
    if (pipe(fds) != 0) {
        TEST_CHECK(0, "full disk: pipe");
        return;
    }
    pid_t pid = fork();
    if (pid == 0) {
        close(fds[0]);
        char result[1100] = "";
        full_disk_child(mnt, leave, n, meta, result, sizeof result);
        size_t len = strlen(result);
        if (write(fds[1], result, len) != (ssize_t)len)
            _exit(3);
        close(fds[1]);
        exit(0);  /* through HDF5's exit handler */
    }
    close(fds[1]);
    char msg[1100];
    size_t got = 0;
    ssize_t r;
    while (pid > 0 && got < sizeof msg - 1 &&
           (r = read(fds[0], msg + got, sizeof msg - 1 - got)) > 0)
        got += (size_t)r;
    msg[got] = '\0';
    close(fds[0]);
    int status = 0;
    if (pid > 0)
        waitpid(pid, &status, 0);
    TEST_CHECK(pid > 0 && WIFEXITED(status) && WEXITSTATUS(status) == 0,
               "full disk, %ld bytes free: child %s %d", leave,
               WIFSIGNALED(status) ? "killed by signal" : "exit",
               WIFSIGNALED(status) ? WTERMSIG(status) : WEXITSTATUS(status));
    TEST_CHECK(msg[0] == '\0', "full disk, %ld bytes free: %s", leave, msg);
    char cmd[8700];
    snprintf(cmd, sizeof cmd, "rm -f '%s/filler' '%s/x.h5'", mnt, mnt);
    if (system(cmd) != 0)
        fprintf(stderr, "warning: %s failed\n", cmd);
}

/* On MSK_TEST_SMALL_FS (a directory on a small filesystem, emptied by the
 * test) or, as root, on a 1 MiB tmpfs mounted for the test; else skipped.
 * Nothing free, or 8 KiB free (the superblock would fit, not the file):
 * both refused before HDF5 sees the file. */
static void full_disk_test(const msk_mlp *n, const msk_weights_meta *meta)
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
    full_disk_case(mnt, 0, n, meta);
    full_disk_case(mnt, 8192, n, meta);
    if (mounted) {
        snprintf(cmd, sizeof cmd, "umount '%s'", mnt);
        if (system(cmd) != 0)
            fprintf(stderr, "warning: %s failed\n", cmd);
    }
}

/* ---- main --------------------------------------------------------------- */

/* msk_weights_outside: the count of inputs outside and the worst one,
 * relative to its domain's width; bounds themselves are inside. */
static void domain_check(void)
{
    msk_weights_meta *m = calloc(1, sizeof *m);
    m->nin = 3;
    snprintf(m->in_names[0], MSK_WEIGHTS_NAME_MAX, "scale.femur_l.x");
    snprintf(m->in_names[1], MSK_WEIGHTS_NAME_MAX, "scale.femur_l.y");
    snprintf(m->in_names[2], MSK_WEIGHTS_NAME_MAX, "knee_angle_l");
    double lo[3] = {0.8, 0.8, -2.0}, hi[3] = {1.2, 1.2, 0.2};
    memcpy(m->domain_lo, lo, sizeof lo);
    memcpy(m->domain_hi, hi, sizeof hi);
    int worst = -1;
    double by = -1;
    double edge[3] = {0.8, 1.2, 0.2};
    TEST_CHECK(msk_weights_outside(m, edge, &worst, &by) == 0, "the domain's bounds are outside");
    double x[3] = {1.3, 0.7, 0.0};  /* 0.1 / 0.4 each: the first is the worst (first of equals) */
    TEST_CHECK(msk_weights_outside(m, x, &worst, &by) == 2 && worst == 0 && fabs(by - 0.1) < 1e-12,
               "two outside: count, worst %d, by %g", worst, by);
    x[2] = 0.2 + 0.9;  /* 0.9 / 2.2 of its width: now the worst */
    TEST_CHECK(msk_weights_outside(m, x, &worst, &by) == 3 && worst == 2 && fabs(by - 0.9) < 1e-12,
               "three outside: worst %d, by %g", worst, by);
    double nan_x[3] = {1.0, NAN, 0.0};
    TEST_CHECK(msk_weights_outside(m, nan_x, &worst, NULL) == 1 && worst == 1, "NaN counted inside");
    char text[256];
    double femur[3] = {3.0, 1.0, 0.0};
    msk_weights_outside(m, femur, &worst, NULL);
    msk_weights_describe_input(m, worst, femur[worst], text, sizeof text);
    TEST_CHECK(strcmp(text, "scale.femur_l.x = 3 outside its domain [0.8, 1.2]") == 0, "described as '%s'", text);
    printf("  domain check               %s\n", text);
    free(m);
}

int main(void)
{
    const char *tmpdir = getenv("TMPDIR");
    snprintf(dir, sizeof dir, "%s/test_weights.%ld", tmpdir && *tmpdir ? tmpdir : "/tmp",
             (long)getpid());
    if (mkdir(dir, 0700) != 0) {
        fprintf(stderr, "FAIL: cannot create %s\n", dir);
        return 1;
    }
    test_rng rng = {12345};
    msk_mlp *n = random_network(&rng, NIN, NH1, NH2, NCOORD);
    msk_weights_meta *meta = malloc(sizeof *meta);
    make_meta(meta, n, &rng);

    char a[4200], b[4200], bad[4200];
    tmp_path(a, sizeof a, "a.h5");
    tmp_path(b, sizeof b, "b.h5");
    round_trip(a, n, meta, "7-12-9, 3 coordinates");
    domain_check();

    /* Other shapes: the largest input count, no coordinates, one neuron. */
    {
        msk_mlp *big = random_network(&rng, MSK_MLP_MAX_IN, 5, 4, MSK_MLP_MAX_IN);
        msk_weights_meta *bm = malloc(sizeof *bm);
        make_meta(bm, big, &rng);
        tmp_path(bad, sizeof bad, "big.h5");
        round_trip(bad, big, bm, "64 inputs, all coordinates");
        msk_mlp_destroy(big);
        msk_mlp *none = random_network(&rng, 3, 1, 1, 0);
        make_meta(bm, none, &rng);
        tmp_path(bad, sizeof bad, "nocoord.h5");
        round_trip(bad, none, bm, "3-1-1, no coordinates");
        msk_mlp_destroy(none);
        free(bm);
    }

    /* Equal content, equal bytes, a second later; saving over a file. */
    struct timespec pause = {1, 100000000};
    nanosleep(&pause, NULL);
    msk_error err;
    TEST_CHECK(msk_weights_save(b, n, meta, &err) == MSK_OK, "save b: %s", err.message);
    size_t na = 0, nb = 0;
    unsigned char *ba = read_bytes(a, &na), *bb = read_bytes(b, &nb);
    int same = ba && bb && na == nb && memcmp(ba, bb, na) == 0;
    TEST_CHECK(same, "equal content, different bytes (%zu and %zu bytes)", na, nb);
    printf("  same content twice: %zu bytes, identical: %s\n", na, same ? "yes" : "no");
    TEST_CHECK(msk_weights_save(b, n, meta, &err) == MSK_OK, "save over b: %s", err.message);
    free(bb);
    bb = read_bytes(b, &nb);
    TEST_CHECK(bb && nb == na && memcmp(ba, bb, na) == 0, "saving over a file changed it");
    free(bb);

    { /* h5dump (hdf5-tools) comes with scripts/setup.sh: missing, the checks fail */
        char cmd[8600];
        snprintf(cmd, sizeof cmd, "h5dump '%s' >/dev/null", a);
        TEST_CHECK(system(cmd) == 0, "%s failed", cmd);
    }

    /* ---- refused files ---- */
    tmp_path(bad, sizeof bad, "missing.h5");
    expect_refused("missing file", bad, "No such file", NULL);
    tmp_path(bad, sizeof bad, "truncated.h5");
    write_bytes(bad, ba, na / 2);
    expect_refused("truncated copy", bad, NULL, NULL);
    write_bytes(bad, ba, 100);
    expect_refused("first 100 bytes", bad, NULL, NULL);
    tmp_path(bad, sizeof bad, "text.h5");
    write_bytes(bad, "not hdf5\n", 9);
    expect_refused("text file", bad, "not an HDF5 file", NULL);
    tmp_path(bad, sizeof bad, "empty.h5");
    write_bytes(bad, "", 0);
    expect_refused("empty file", bad, "not an HDF5 file", NULL);
    tmp_path(bad, sizeof bad, "dataset.h5");
    TEST_CHECK(foreign_file(bad, MSK_DATASET_FORMAT), "cannot write %s", bad);
    expect_refused("geometry-sample file", bad, MSK_DATASET_FORMAT,
                   "not a morphosim muscle-network");
    tmp_path(bad, sizeof bad, "plain.h5");
    TEST_CHECK(foreign_file(bad, NULL), "cannot write %s", bad);
    expect_refused("HDF5 without 'format'", bad, "no 'format' attribute", NULL);
    free(ba);

    tmp_path(bad, sizeof bad, "version1.h5");  /* before training domains were recorded */
    TEST_CHECK(replace_attribute(a, bad, "format_version", NULL, 1, 0), "cannot edit %s", bad);
    expect_refused("format_version 1", bad, "format_version 1", NULL);
    tmp_path(bad, sizeof bad, "relu.h5");
    TEST_CHECK(replace_attribute(a, bad, "activation", "relu", 0, 0), "cannot edit %s", bad);
    expect_refused("activation relu", bad, "activation", "relu");
    tmp_path(bad, sizeof bad, "no_seed.h5");
    TEST_CHECK(replace_attribute(a, bad, "seed", NULL, 0, 1), "cannot edit %s", bad);
    expect_refused("missing attribute", bad, "'seed'", NULL);
    tmp_path(bad, sizeof bad, "ncoord.h5");
    TEST_CHECK(replace_attribute(a, bad, "ncoord", NULL, 2, 0), "cannot edit %s", bad);
    expect_refused("ncoord 2 for 3 moments", bad, "/output_names", "expected 3 names");
    tmp_path(bad, sizeof bad, "ncoord_big.h5");
    TEST_CHECK(replace_attribute(a, bad, "ncoord", NULL, NIN + 1, 0), "cannot edit %s", bad);
    expect_refused("ncoord above nin", bad, "'ncoord'", "outside");

    /* NaN weight: a valid file whose /w2 is overwritten in place. */
    tmp_path(bad, sizeof bad, "nan.h5");
    TEST_CHECK(msk_weights_save(bad, n, meta, &err) == MSK_OK, "save nan.h5: %s", err.message);
    double *w2 = malloc(sizeof *w2 * NH2 * NH1);
    memcpy(w2, n->w2, sizeof *w2 * NH2 * NH1);
    w2[2 * NH1 + 5] = NAN;
    TEST_CHECK(overwrite_dataset(bad, "w2", w2), "cannot edit %s", bad);
    free(w2);
    expect_refused("NaN in /w2", bad, "/w2", "[2, 5] is not finite");

    hsize_t dims[2] = {NH1, NIN + 1};
    tmp_path(bad, sizeof bad, "w1_shape.h5");
    TEST_CHECK(replace_dataset(a, bad, "w1", 2, dims, 0.5, -1), "cannot edit %s", bad);
    expect_refused("/w1 of 12 x 8", bad, "/w1", "expected shape [12 x 7], found [12 x 8]");
    dims[0] = NH1 * NIN;
    tmp_path(bad, sizeof bad, "w1_flat.h5");
    TEST_CHECK(replace_dataset(a, bad, "w1", 1, dims, 0.5, -1), "cannot edit %s", bad);
    expect_refused("/w1 flattened", bad, "/w1", "shape");
    dims[0] = NH1 + 1;
    tmp_path(bad, sizeof bad, "b1_long.h5");
    TEST_CHECK(replace_dataset(a, bad, "b1", 1, dims, 0.5, -1), "cannot edit %s", bad);
    expect_refused("/b1 one longer", bad, "/w1", "[13 x 7]");
    dims[0] = MSK_MLP_MAX_HIDDEN + 1;
    tmp_path(bad, sizeof bad, "b2_huge.h5");
    TEST_CHECK(replace_dataset(a, bad, "b2", 1, dims, 0.5, -1), "cannot edit %s", bad);
    expect_refused("/b2 above the limit", bad, "/b2", "1 to 256");
    tmp_path(bad, sizeof bad, "b3_inf.h5");
    TEST_CHECK(replace_dataset(a, bad, "b3", 0, dims, INFINITY, -1), "cannot edit %s", bad);
    expect_refused("/b3 infinite", bad, "/b3", "not finite (inf)");
    dims[0] = NIN;
    tmp_path(bad, sizeof bad, "scale0.h5");
    TEST_CHECK(replace_dataset(a, bad, "in_scale", 1, dims, 0.0, -1), "cannot edit %s", bad);
    expect_refused("in_scale zero", bad, "/in_scale", "entry [0] is not positive");
    dims[0] = 1;
    tmp_path(bad, sizeof bad, "out_mean_1.h5");
    TEST_CHECK(replace_dataset(a, bad, "out_mean", 1, dims, n->out_mean, -1), "cannot edit %s",
               bad);
    {
        /* [1] for a scalar and [1 x nh2] for w3 are accepted. */
        msk_mlp *m = msk_weights_load(bad, NULL, &err);
        TEST_CHECK(m && m->out_mean == n->out_mean, "out_mean [1] refused: %s", err.message);
        msk_mlp_destroy(m);
        hsize_t d3[2] = {1, NH2};
        tmp_path(bad, sizeof bad, "w3_row.h5");
        TEST_CHECK(replace_dataset(a, bad, "w3", 2, d3, 0.25, -1), "cannot edit %s", bad);
        m = msk_weights_load(bad, NULL, &err);
        TEST_CHECK(m && m->w3[NH2 - 1] == 0.25, "w3 [1 x nh2] refused: %s", err.message);
        msk_mlp_destroy(m);
        d3[0] = 2;
        TEST_CHECK(replace_dataset(a, bad, "w3", 2, d3, 0.25, -1), "cannot edit %s", bad);
        expect_refused("/w3 of 2 x 9", bad, "/w3",
                       "expected shape [9] or [1 x 9], found [2 x 9]");
    }
    tmp_path(bad, sizeof bad, "long_name.h5");
    char long_name[MSK_WEIGHTS_NAME_MAX + 1];
    memset(long_name, 'n', MSK_WEIGHTS_NAME_MAX);
    long_name[MSK_WEIGHTS_NAME_MAX] = '\0';
    TEST_CHECK(replace_input_names(a, bad, NIN, long_name), "cannot edit %s", bad);
    expect_refused("input name of 128 chars", bad, "/input_names", "at most 127");
    tmp_path(bad, sizeof bad, "many_names.h5");
    TEST_CHECK(replace_input_names(a, bad, MSK_MLP_MAX_IN + 1, "a"), "cannot edit %s", bad);
    expect_refused("65 input names", bad, "/input_names", "65 names");
    tmp_path(bad, sizeof bad, "seven_names.h5");
    TEST_CHECK(replace_input_names(a, bad, NIN - 1, "a"), "cannot edit %s", bad);
    expect_refused("6 input names for 7", bad, "/domain_lo", "shape");

    /* ---- refused saves: nothing left behind ---- */
    tmp_path(bad, sizeof bad, "no_such_dir/x.h5");
    save_refused("missing directory", bad, n, meta, "No such file");
    tmp_path(bad, sizeof bad, "refused.h5");
    save_refused("no metadata", bad, n, NULL, "metadata");
    meta->nin = NIN - 1;
    save_refused("meta nin 6 for 7", bad, n, meta, "6 inputs");
    meta->nin = NIN;
    n->w1[3] = NAN;
    save_refused("NaN in w1", bad, n, meta, "w1");
    n->w1[3] = 0.5;
    memset(meta->muscle, 'm', sizeof meta->muscle);
    save_refused("muscle unterminated", bad, n, meta, "muscle");
    snprintf(meta->muscle, sizeof meta->muscle, "vas_med_l");
    memset(meta->out_names[NCOORD], 'o', MSK_WEIGHTS_NAME_MAX);
    save_refused("output name unterminated", bad, n, meta, "/output_names");
    snprintf(meta->out_names[NCOORD], MSK_WEIGHTS_NAME_MAX, "vas_med_l.moment_arm.c");
    full_disk_test(n, meta);
    TEST_CHECK(msk_weights_save(NULL, n, meta, &err) == MSK_FAIL, "NULL path saved");
    TEST_CHECK(msk_weights_load(NULL, NULL, &err) == NULL, "NULL path loaded");

    msk_mlp_destroy(n);
    free(meta);
    char cmd[4200 + 16];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    if (test_failures == 0 && system(cmd) != 0)
        fprintf(stderr, "warning: cannot remove %s\n", dir);
    return test_finish("test_weights");
}
