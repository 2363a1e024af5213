/* weights.c - one trained surrogate network per HDF5 file (msk/weights.h;
 * the format is written down in weights/README.md).
 *
 * Determinism: the conventions of dataset.c (h5util.h): time tracking off,
 * libver bounds v1.8..v1.8, fixed-length NUL-padded strings with zeroed
 * padding, objects created in one fixed order. Equal content gives equal
 * bytes.
 *
 * Writing: to "<path>.tmp", then synced and renamed over path, so path is
 * either the old file or the complete new one; on any failure the temporary
 * file is removed. The file is small (a few MB at most), so HDF5's core
 * driver builds it in memory and writes it out in one piece when it is
 * closed: HDF5's own metadata flushes cannot fail half-way. Before that,
 * the temporary file is made and an upper bound of its size reserved with
 * posix_fallocate (msk_h5_probe_create), so a full disk is refused with the
 * system's words before HDF5 sees the file; should the disk fill up in
 * between, the create or the close fails instead (and HDF5 1.10 leaks a
 * little memory).
 * (H5Fget_file_image would avoid HDF5 writing at all, but in HDF5 1.10 it
 * returns images whose superblock checksum is wrong for the v1.8 format:
 * HDF5 issue #1915, fixed upstream in 2025.)
 *
 * Reading: every call and every shape is checked before a number is trusted
 * (format, version, every object present with the expected class and
 * shape, names within MSK_WEIGHTS_NAME_MAX, finite values), and a problem
 * becomes one line "<file>: <object>: <what>". */
#define _POSIX_C_SOURCE 200809L  /* fsync, O_CLOEXEC */
#include "msk/weights.h"

#include "h5util.h"

#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#define ACTIVATION "tanh"

/* ---- the objects of a file ---------------------------------------------- */

/* Fixed-size string fields of the metadata, in the order they are written
 * (after format and format_version). */
typedef struct string_field {
    const char *name;
    size_t offset, size;
} string_field;

#define STRING_FIELD(f) {#f, offsetof(msk_weights_meta, f), sizeof(((msk_weights_meta *)0)->f)}
static const string_field string_fields[] = {
    STRING_FIELD(muscle),         STRING_FIELD(program_version),
    STRING_FIELD(dataset_file),   STRING_FIELD(dataset_sha256),
    STRING_FIELD(samples_sha256), STRING_FIELD(model_file),
    STRING_FIELD(model_sha256),
};
enum { NSTRING = sizeof string_fields / sizeof string_fields[0] };

/* Number fields of the metadata, by type: int (int32 in the file), int64_t,
 * double, and double [ncoord]. */
typedef struct meta_field {
    const char *name;
    size_t offset;
} meta_field;

#define META_FIELD(f) {#f, offsetof(msk_weights_meta, f)}
static const meta_field int_fields[] = {
    META_FIELD(epochs), META_FIELD(batch), META_FIELD(best_epoch), META_FIELD(nval_models),
};
enum { NINT = sizeof int_fields / sizeof int_fields[0] };

static const meta_field int64_fields[] = {META_FIELD(ntrain), META_FIELD(nval)};
enum { NINT64 = sizeof int64_fields / sizeof int64_fields[0] };

static const meta_field double_fields[] = {
    META_FIELD(learning_rate),   META_FIELD(moment_weight),  META_FIELD(train_seconds),
    META_FIELD(val_rmse_length), META_FIELD(val_max_length), META_FIELD(train_rmse_length),
};
enum { NDOUBLE = sizeof double_fields / sizeof double_fields[0] };

static const meta_field moment_fields[] = {
    META_FIELD(val_rmse_moment), META_FIELD(val_max_moment), META_FIELD(train_rmse_moment),
};
enum { NMOMENT = sizeof moment_fields / sizeof moment_fields[0] };

#define FIELD(meta, type, offset) ((type *)((char *)(meta) + (offset)))

/* The network's arrays, in the order they are written. rows == 0: a vector
 * of cols entries; rows == cols == 0: a scalar. positive: every entry must
 * be > 0 (the normalisation scales). */
typedef struct array_field {
    const char *name;
    double *data;
    hsize_t rows, cols;
    int positive;
} array_field;

enum { NARRAY = 10 };

static void network_arrays(msk_mlp *n, array_field a[NARRAY])
{
    hsize_t nin = (hsize_t)n->nin, nh1 = (hsize_t)n->nh1, nh2 = (hsize_t)n->nh2;
    a[0] = (array_field){"in_mean", n->in_mean, 0, nin, 0};
    a[1] = (array_field){"in_scale", n->in_scale, 0, nin, 1};
    a[2] = (array_field){"out_mean", &n->out_mean, 0, 0, 0};
    a[3] = (array_field){"out_scale", &n->out_scale, 0, 0, 1};
    a[4] = (array_field){"w1", n->w1, nh1, nin, 0};
    a[5] = (array_field){"b1", n->b1, 0, nh1, 0};
    a[6] = (array_field){"w2", n->w2, nh2, nh1, 0};
    a[7] = (array_field){"b2", n->b2, 0, nh2, 0};
    a[8] = (array_field){"w3", n->w3, 0, nh2, 0};
    a[9] = (array_field){"b3", &n->b3, 0, 0, 0};
}

/* A string field of meta must end within its buffer. */
static int string_fits(const char *s, size_t size)
{
    return memchr(s, '\0', size) != NULL;
}

/* ---- writing ------------------------------------------------------------ */

static int check_save_arguments(const char *path, const msk_mlp *n,
                                const msk_weights_meta *meta, msk_error *err)
{
    if (!n)
        return msk_h5_error(err, path, NULL, "no network given");
    if (!meta)
        return msk_h5_error(err, path, NULL, "no metadata given");
    if (n->nin < 1 || n->nin > MSK_MLP_MAX_IN || n->nh1 < 1 || n->nh1 > MSK_MLP_MAX_HIDDEN ||
        n->nh2 < 1 || n->nh2 > MSK_MLP_MAX_HIDDEN || n->ncoord < 0 || n->ncoord > n->nin)
        return msk_h5_error(err, path, NULL,
                            "network shape %d-%d-%d-1 with %d coordinates is outside the "
                            "limits", n->nin, n->nh1, n->nh2, n->ncoord);
    if (meta->nin != n->nin || meta->ncoord != n->ncoord)
        return msk_h5_error(err, path, NULL,
                            "metadata describe %d inputs and %d coordinates, the network "
                            "has %d and %d", meta->nin, meta->ncoord, n->nin, n->ncoord);
    msk_error check;
    if (msk_mlp_check(n, &check))
        return msk_h5_error(err, path, NULL, "%s", check.message);
    for (int i = 0; i < n->nin; i++)
        if (!isfinite(meta->input_default[i]))
            return msk_h5_error(err, path, NULL, "input %d: default is not finite", i);
    for (int i = 0; i < n->nin; i++)
        if (!(isfinite(meta->domain_lo[i]) && isfinite(meta->domain_hi[i]) &&
              meta->domain_lo[i] <= meta->domain_hi[i]))
            return msk_h5_error(err, path, NULL, "input %d: invalid domain [%g, %g]", i, meta->domain_lo[i],
                                meta->domain_hi[i]);
    for (int i = 0; i < NSTRING; i++)
        if (!string_fits(FIELD(meta, const char, string_fields[i].offset),
                         string_fields[i].size))
            return msk_h5_error(err, path, NULL, "metadata '%s' is not terminated within %zu "
                                "bytes", string_fields[i].name, string_fields[i].size);
    for (int i = 0; i < n->nin; i++)
        if (!string_fits(meta->in_names[i], MSK_WEIGHTS_NAME_MAX))
            return msk_h5_error(err, path, "/input_names",
                                "name %d is not terminated within %d bytes", i,
                                MSK_WEIGHTS_NAME_MAX);
    for (int i = 0; i < 1 + n->ncoord; i++)
        if (!string_fits(meta->out_names[i], MSK_WEIGHTS_NAME_MAX))
            return msk_h5_error(err, path, "/output_names",
                                "name %d is not terminated within %d bytes", i,
                                MSK_WEIGHTS_NAME_MAX);
    return MSK_OK;
}

/* Root attributes, in their fixed order. */
static int write_attributes(const msk_h5_file *f, hid_t file, const msk_mlp *n,
                            const msk_weights_meta *meta, msk_error *err)
{
    int32_t version = MSK_WEIGHTS_FORMAT_VERSION;
    if (msk_h5_write_string_attribute(f, file, "/", "format", MSK_WEIGHTS_FORMAT, err) ||
        msk_h5_write_scalar_attribute(f, file, "/", "format_version", H5T_STD_I32LE,
                                      H5T_NATIVE_INT32, &version, err))
        return MSK_FAIL;
    for (int i = 0; i < NSTRING; i++)
        if (msk_h5_write_string_attribute(f, file, "/", string_fields[i].name,
                                          FIELD(meta, const char, string_fields[i].offset),
                                          err))
            return MSK_FAIL;
    if (msk_h5_write_scalar_attribute(f, file, "/", "seed", H5T_STD_U64LE, H5T_NATIVE_UINT64,
                                      &meta->seed, err))
        return MSK_FAIL;
    for (int i = 0; i < NINT; i++) {
        int32_t v = *FIELD(meta, const int, int_fields[i].offset);
        if (msk_h5_write_scalar_attribute(f, file, "/", int_fields[i].name, H5T_STD_I32LE,
                                          H5T_NATIVE_INT32, &v, err))
            return MSK_FAIL;
    }
    for (int i = 0; i < NINT64; i++)
        if (msk_h5_write_scalar_attribute(f, file, "/", int64_fields[i].name, H5T_STD_I64LE,
                                          H5T_NATIVE_INT64,
                                          FIELD(meta, const int64_t, int64_fields[i].offset),
                                          err))
            return MSK_FAIL;
    for (int i = 0; i < NDOUBLE; i++)
        if (msk_h5_write_scalar_attribute(f, file, "/", double_fields[i].name,
                                          H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE,
                                          FIELD(meta, const double, double_fields[i].offset),
                                          err))
            return MSK_FAIL;
    hsize_t dims[1] = {(hsize_t)n->ncoord};
    for (int i = 0; i < NMOMENT; i++)
        if (msk_h5_write_item(f, file, "/", moment_fields[i].name, 1, H5T_IEEE_F64LE,
                              H5T_NATIVE_DOUBLE, 1, dims,
                              FIELD(meta, const double, moment_fields[i].offset), err))
            return MSK_FAIL;
    int32_t ncoord = n->ncoord;
    if (msk_h5_write_scalar_attribute(f, file, "/", "ncoord", H5T_STD_I32LE, H5T_NATIVE_INT32,
                                      &ncoord, err) ||
        msk_h5_write_string_attribute(f, file, "/", "activation", ACTIVATION, err))
        return MSK_FAIL;
    return MSK_OK;
}

/* Names and network arrays, in their fixed order. */
static int write_datasets(const msk_h5_file *f, hid_t file, msk_mlp *n,
                          const msk_weights_meta *meta, msk_error *err)
{
    const char *names[MSK_MLP_MAX_IN + 1];
    for (int i = 0; i < n->nin; i++)
        names[i] = meta->in_names[i];
    if (msk_h5_write_string_dataset(f, file, "/", "input_names", (size_t)n->nin, names, err))
        return MSK_FAIL;
    for (int i = 0; i < 1 + n->ncoord; i++)
        names[i] = meta->out_names[i];
    if (msk_h5_write_string_dataset(f, file, "/", "output_names", 1 + (size_t)n->ncoord,
                                    names, err))
        return MSK_FAIL;
    hsize_t nin = (hsize_t)n->nin;
    if (msk_h5_write_item(f, file, "/", "domain_lo", 0, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, 1, &nin,
                          meta->domain_lo, err) ||
        msk_h5_write_item(f, file, "/", "domain_hi", 0, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, 1, &nin,
                          meta->domain_hi, err) ||
        msk_h5_write_item(f, file, "/", "input_defaults", 0, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, 1, &nin,
                          meta->input_default, err))
        return MSK_FAIL;
    array_field a[NARRAY];
    network_arrays(n, a);
    for (int i = 0; i < NARRAY; i++) {
        hsize_t dims[2] = {a[i].rows, a[i].cols};
        int rank = a[i].rows ? 2 : a[i].cols ? 1 : 0;
        if (rank == 1)
            dims[0] = a[i].cols;
        if (msk_h5_write_item(f, file, "/", a[i].name, 0, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE,
                              rank, dims, a[i].data, err))
            return MSK_FAIL;
    }
    return MSK_OK;
}

/* An upper bound of the file's size (rounded up to 4 KiB): reserved before
 * HDF5 sees the file, and the core driver's growth step, so the driver's
 * first write (when the file is created) covers the whole file. (The bytes
 * of the file do not depend on it: the image is cut to its end at close.) */
static size_t size_bound(const msk_mlp *n, const msk_weights_meta *meta)
{
    size_t doubles = (size_t)msk_mlp_nparam(n) + 5 * (size_t)n->nin + 2 +
                     NMOMENT * (size_t)n->ncoord + NDOUBLE;
    size_t in_width = 1, out_width = 1, strings = 0;
    for (int i = 0; i < n->nin; i++)
        if (strlen(meta->in_names[i]) > in_width)
            in_width = strlen(meta->in_names[i]);
    for (int i = 0; i < 1 + n->ncoord; i++)
        if (strlen(meta->out_names[i]) > out_width)
            out_width = strlen(meta->out_names[i]);
    for (int i = 0; i < NSTRING; i++)
        strings += strlen(FIELD(meta, const char, string_fields[i].offset));
    /* Object headers, the attribute heap and B-tree, the superblock: about
       12 KiB in practice. */
    size_t bytes = 8 * doubles + (size_t)n->nin * in_width +
                   (1 + (size_t)n->ncoord) * out_width + strings + 32768;
    return (bytes + 4095) / 4096 * 4096;
}

/* Writes the whole file to tmp. The core driver keeps it in memory and
 * writes it out in one piece when the file is closed. */
static int write_tmp(const char *path, const char *tmp, msk_mlp *n,
                     const msk_weights_meta *meta, msk_error *err)
{
    /* The system's words for a directory that is missing or not writable,
       or a full disk; and HDF5 is not asked to create a file it cannot
       write (when it fails, HDF5 1.10 leaks the file's buffers). */
    size_t bound = size_bound(n, meta);
    if (msk_h5_probe_create(tmp, bound, err))
        return MSK_FAIL;
    hid_t fcpl = H5I_INVALID_HID, fapl = H5I_INVALID_HID, file = H5I_INVALID_HID;
    msk_h5_file f = {path, H5I_INVALID_HID};
    int rc = MSK_OK;
    if (msk_h5_write_plists(&fcpl, &fapl, NULL, &f.dcpl) < 0 ||
        H5Pset_fapl_core(fapl, bound, 1) < 0)
        rc = msk_h5_fail(err, path, NULL, "cannot set up HDF5 property lists");
    if (rc == MSK_OK && (file = H5Fcreate(tmp, H5F_ACC_TRUNC, fcpl, fapl)) < 0)
        rc = msk_h5_fail(err, path, NULL, "cannot create %s", tmp);
    if (rc == MSK_OK)
        rc = write_attributes(&f, file, n, meta, err);
    if (rc == MSK_OK)
        rc = write_datasets(&f, file, n, meta, err);
    if (file >= 0 && H5Fclose(file) < 0 && rc == MSK_OK)
        rc = msk_h5_fail(err, path, NULL, "cannot write %s", tmp);
    msk_h5_close_plist(&f.dcpl);
    msk_h5_close_plist(&fapl);
    msk_h5_close_plist(&fcpl);
    return rc;
}

/* tmp synced to disk, then renamed to path. */
static int commit(const char *path, const char *tmp, msk_error *err)
{
    int fd = open(tmp, O_RDONLY | O_CLOEXEC);
    if (fd < 0)
        return msk_error_set(err, "%s: cannot reopen %s: %s", path, tmp, strerror(errno));
    int e = fsync(fd) == 0 || errno == EINVAL || errno == EROFS ? 0 : errno;
    close(fd);
    if (e)
        return msk_error_set(err, "%s: cannot write %s: %s", path, tmp, strerror(e));
    if (rename(tmp, path) != 0)
        return msk_error_set(err, "%s: cannot rename %s to it: %s", path, tmp,
                             strerror(errno));
    return MSK_OK;
}

static int save_impl(const char *path, const msk_mlp *n, const msk_weights_meta *meta,
                     msk_error *err)
{
    if (!path || !*path)
        return msk_error_set(err, "(no file): no path given");
    if (check_save_arguments(path, n, meta, err))
        return MSK_FAIL;
    size_t len = strlen(path);
    char *tmp = malloc(len + sizeof ".tmp");
    if (!tmp)
        return msk_h5_error(err, path, NULL, "out of memory");
    memcpy(tmp, path, len);
    memcpy(tmp + len, ".tmp", sizeof ".tmp");
    /* The arrays are only read; network_arrays() hands out non-const
       pointers because the loader fills the same table. */
    int rc = write_tmp(path, tmp, (msk_mlp *)n, meta, err);
    if (rc == MSK_OK)
        rc = commit(path, tmp, err);
    if (rc)
        unlink(tmp);
    free(tmp);
    return rc;
}

/* ---- reading ------------------------------------------------------------ */

/* A scalar string attribute of the root into out (size bytes with the NUL). */
static int read_string(const msk_h5_file *f, hid_t file, const char *name, char *out,
                       size_t size, msk_error *err)
{
    char **list = NULL;
    if (msk_h5_read_string_attribute(f, file, "/", name, 1, 1, &list, err))
        return MSK_FAIL;
    size_t len = strlen(list[0]);
    int rc = MSK_OK;
    if (len >= size) {
        char label[512];
        rc = msk_h5_error(err, f->path, msk_h5_label(label, sizeof label, "/", name, 1),
                          "%zu characters, at most %zu allowed", len, size - 1);
    } else {
        memcpy(out, list[0], len + 1);
    }
    free(list);
    return rc;
}

/* An integer attribute of the root within [lo, hi]. */
static int read_int(const msk_h5_file *f, hid_t file, const char *name, int64_t lo,
                    int64_t hi, int64_t *out, msk_error *err)
{
    if (msk_h5_read_integer_attribute(f, file, "/", name, H5T_NATIVE_INT64, out, err))
        return MSK_FAIL;
    if (*out < lo || *out > hi) {
        char label[512];
        return msk_h5_error(err, f->path, msk_h5_label(label, sizeof label, "/", name, 1),
                            "%lld outside %lld..%lld", (long long)*out, (long long)lo,
                            (long long)hi);
    }
    return MSK_OK;
}

/* String dataset `name` of the root: exactly `expected` names (0: any count
 * from 1 to max, returned in *count) into out[i] (MSK_WEIGHTS_NAME_MAX). */
static int read_names(const msk_h5_file *f, hid_t file, const char *name, size_t expected,
                      size_t max, const char *what, size_t *count,
                      char (*out)[MSK_WEIGHTS_NAME_MAX], msk_error *err)
{
    char label[512];
    msk_h5_label(label, sizeof label, "/", name, 0);
    msk_h5_item it = {msk_h5_open_child(f, file, "/", name, 0, err), 0};
    if (it.id < 0)
        return MSK_FAIL;
    size_t n = 0;
    char **list = NULL;
    int rc = msk_h5_read_strings(f, it, label, &n, &list, err);
    msk_h5_item_close(&it);
    if (rc)
        return MSK_FAIL;
    if (expected && n != expected)
        rc = msk_h5_error(err, f->path, label, "expected %zu names (%s), found %zu",
                          expected, what, n);
    else if (!expected && (n < 1 || n > max))
        rc = msk_h5_error(err, f->path, label, "%zu names, expected 1 to %zu (%s)", n, max,
                          what);
    for (size_t i = 0; rc == MSK_OK && i < n; i++) {
        size_t len = strlen(list[i]);
        if (len >= MSK_WEIGHTS_NAME_MAX)
            rc = msk_h5_error(err, f->path, label,
                              "name %zu has %zu characters, at most %d allowed", i, len,
                              MSK_WEIGHTS_NAME_MAX - 1);
        else
            memcpy(out[i], list[i], len + 1);
    }
    free(list);
    *count = n;
    return rc;
}

/* "[3 x 4]", "[4]" or "a scalar". */
static const char *shape_text(char *buf, size_t size, int rank, const hsize_t *dims)
{
    if (rank == 0)
        snprintf(buf, size, "a scalar");
    else if (rank == 1)
        snprintf(buf, size, "[%llu]", (unsigned long long)dims[0]);
    else
        snprintf(buf, size, "[%llu x %llu]", (unsigned long long)dims[0],
                 (unsigned long long)dims[1]);
    return buf;
}

/* Opens floating-point dataset `name` of the root: *rank and dims (rank at
 * most 2). */
static hid_t open_floats(const msk_h5_file *f, hid_t file, const char *name, int *rank,
                         hsize_t dims[2], msk_error *err)
{
    char label[512];
    msk_h5_label(label, sizeof label, "/", name, 0);
    msk_h5_item it = {msk_h5_open_child(f, file, "/", name, 0, err), 0};
    if (it.id < 0)
        return H5I_INVALID_HID;
    if (msk_h5_item_extent(f, it, label, H5T_FLOAT, 2, rank, dims, err)) {
        msk_h5_item_close(&it);
        return H5I_INVALID_HID;
    }
    return it.id;
}

/* The length of vector `name` (the size of a hidden layer): 1..max. */
static int read_layer_size(const msk_h5_file *f, hid_t file, const char *name, int max,
                           int *size, msk_error *err)
{
    int rank = 0;
    hsize_t dims[2];
    hid_t d = open_floats(f, file, name, &rank, dims, err);
    if (d < 0)
        return MSK_FAIL;
    msk_h5_close_object(&d);
    char label[512], shape[64];
    msk_h5_label(label, sizeof label, "/", name, 0);
    if (rank != 1 || dims[0] < 1 || dims[0] > (hsize_t)max)
        return msk_h5_error(err, f->path, label,
                            "expected a vector of 1 to %d entries (a hidden layer), found %s",
                            max, shape_text(shape, sizeof shape, rank, dims));
    *size = (int)dims[0];
    return MSK_OK;
}

/* Reads network array a after checking its shape: a matrix must be
 * [rows x cols]; a vector [cols] (w3 also [1 x cols]); a scalar a scalar or
 * [1]. Then every entry must be finite. */
static int read_array(const msk_h5_file *f, hid_t file, const array_field *a,
                      msk_error *err)
{
    int rank = 0;
    hsize_t dims[2];
    hid_t d = open_floats(f, file, a->name, &rank, dims, err);
    if (d < 0)
        return MSK_FAIL;
    char label[512], found[64], expected[64];
    msk_h5_label(label, sizeof label, "/", a->name, 0);
    int ok, row = strcmp(a->name, "w3") == 0;  /* w3 may also be a 1-row matrix */
    if (a->rows) {
        ok = rank == 2 && dims[0] == a->rows && dims[1] == a->cols;
        hsize_t e[2] = {a->rows, a->cols};
        shape_text(expected, sizeof expected, 2, e);
    } else if (a->cols) {
        ok = (rank == 1 && dims[0] == a->cols) ||
             (row && rank == 2 && dims[0] == 1 && dims[1] == a->cols);
        if (row)
            snprintf(expected, sizeof expected, "[%llu] or [1 x %llu]",
                     (unsigned long long)a->cols, (unsigned long long)a->cols);
        else
            shape_text(expected, sizeof expected, 1, &a->cols);
    } else {
        ok = rank == 0 || (rank == 1 && dims[0] == 1);
        snprintf(expected, sizeof expected, "a scalar or [1]");
    }
    int rc = MSK_OK;
    if (!ok)
        rc = msk_h5_error(err, f->path, label, "expected shape %s, found %s", expected,
                          shape_text(found, sizeof found, rank, dims));
    if (rc == MSK_OK)
        rc = msk_h5_read_whole(f, d, label, H5T_NATIVE_DOUBLE, a->data, err);
    msk_h5_close_object(&d);
    if (rc)
        return MSK_FAIL;
    size_t count = a->rows ? (size_t)(a->rows * a->cols) : a->cols ? (size_t)a->cols : 1;
    for (size_t i = 0; i < count; i++) {
        double v = a->data[i];
        const char *what = !isfinite(v)                 ? "finite"
                           : a->positive && !(v > 0.0) ? "positive"
                                                       : NULL;
        if (!what)
            continue;
        if (a->rows)
            return msk_h5_error(err, f->path, label, "entry [%zu, %zu] is not %s (%g)",
                                i / (size_t)a->cols, i % (size_t)a->cols, what, v);
        if (a->cols)
            return msk_h5_error(err, f->path, label, "entry [%zu] is not %s (%g)", i, what, v);
        return msk_h5_error(err, f->path, label, "value is not %s (%g)", what, v);
    }
    return MSK_OK;
}

/* The root attributes other than format and format_version into m. */
static int read_attributes(const msk_h5_file *f, hid_t file, msk_weights_meta *m,
                           msk_error *err)
{
    for (int i = 0; i < NSTRING; i++)
        if (read_string(f, file, string_fields[i].name,
                        FIELD(m, char, string_fields[i].offset), string_fields[i].size, err))
            return MSK_FAIL;
    char activation[MSK_WEIGHTS_NAME_MAX];
    if (read_string(f, file, "activation", activation, sizeof activation, err))
        return MSK_FAIL;
    if (strcmp(activation, ACTIVATION) != 0)
        return msk_h5_error(err, f->path, "/ attribute 'activation'",
                            "'%s' not supported (this program evaluates '" ACTIVATION "')",
                            activation);
    if (msk_h5_read_integer_attribute(f, file, "/", "seed", H5T_NATIVE_UINT64, &m->seed, err))
        return MSK_FAIL;
    for (int i = 0; i < NINT; i++) {
        int64_t v;
        if (read_int(f, file, int_fields[i].name, INT_MIN, INT_MAX, &v, err))
            return MSK_FAIL;
        *FIELD(m, int, int_fields[i].offset) = (int)v;
    }
    for (int i = 0; i < NINT64; i++)
        if (read_int(f, file, int64_fields[i].name, INT64_MIN, INT64_MAX,
                     FIELD(m, int64_t, int64_fields[i].offset), err))
            return MSK_FAIL;
    for (int i = 0; i < NDOUBLE; i++)
        if (msk_h5_read_double_attribute(f, file, "/", double_fields[i].name,
                                         FIELD(m, double, double_fields[i].offset), err))
            return MSK_FAIL;
    return MSK_OK;
}

/* /domain_lo and /domain_hi: [nin], finite, lo <= hi. */
static int read_domain(const msk_h5_file *f, hid_t file, msk_weights_meta *m, msk_error *err)
{
    double *v[2] = {m->domain_lo, m->domain_hi};
    const char *names[2] = {"domain_lo", "domain_hi"};
    for (int k = 0; k < 2; k++) {
        array_field a = {names[k], v[k], 0, (hsize_t)m->nin, 0};
        if (read_array(f, file, &a, err))
            return MSK_FAIL;
    }
    for (int i = 0; i < m->nin; i++)
        if (!(m->domain_lo[i] <= m->domain_hi[i]))
            return msk_h5_error(err, f->path, "/domain_lo", "entry [%d] (%g) above /domain_hi (%g)", i,
                                m->domain_lo[i], m->domain_hi[i]);
    /* /input_defaults is optional: files written before it hold networks
       of models whose defaults are 1 (factors) and 0 (coordinates). */
    if (H5Lexists(file, "input_defaults", H5P_DEFAULT) > 0) {
        array_field a = {"input_defaults", m->input_default, 0, (hsize_t)m->nin, 0};
        return read_array(f, file, &a, err);
    }
    for (int i = 0; i < m->nin; i++) m->input_default[i] = i < m->nin - m->ncoord ? 1.0 : 0.0;
    return MSK_OK;
}

/* Everything after the format check: names, sizes, metrics, the network. */
static msk_mlp *read_network(const msk_h5_file *f, hid_t file, msk_weights_meta *m,
                             msk_error *err)
{
    if (read_attributes(f, file, m, err))
        return NULL;
    size_t nin = 0, nout = 0;
    if (read_names(f, file, "input_names", 0, MSK_MLP_MAX_IN, "one per network input", &nin,
                   m->in_names, err))
        return NULL;
    m->nin = (int)nin;
    int64_t ncoord = 0;
    if (read_int(f, file, "ncoord", 0, m->nin, &ncoord, err))
        return NULL;
    m->ncoord = (int)ncoord;
    if (read_names(f, file, "output_names", 1 + (size_t)ncoord, 0,
                   "the length, then one moment arm per coordinate", &nout, m->out_names,
                   err))
        return NULL;
    if (read_domain(f, file, m, err))
        return NULL;
    for (int i = 0; i < NMOMENT; i++)
        if (msk_h5_read_double_array_attribute(f, file, "/", moment_fields[i].name,
                                               (size_t)ncoord,
                                               FIELD(m, double, moment_fields[i].offset),
                                               err))
            return NULL;
    int nh1 = 0, nh2 = 0;
    if (read_layer_size(f, file, "b1", MSK_MLP_MAX_HIDDEN, &nh1, err) ||
        read_layer_size(f, file, "b2", MSK_MLP_MAX_HIDDEN, &nh2, err))
        return NULL;
    msk_error shape;
    msk_mlp *n = msk_mlp_create(m->nin, nh1, nh2, m->ncoord, &shape);
    if (!n) {
        msk_h5_error(err, f->path, NULL, "%s", shape.message);
        return NULL;
    }
    array_field a[NARRAY];
    network_arrays(n, a);
    for (int i = 0; i < NARRAY; i++)
        if (read_array(f, file, &a[i], err)) {
            msk_mlp_destroy(n);
            return NULL;
        }
    msk_error check;
    if (msk_mlp_check(n, &check)) {  /* already checked above; kept as the contract */
        msk_h5_error(err, f->path, NULL, "%s", check.message);
        msk_mlp_destroy(n);
        return NULL;
    }
    msk_mlp_prepare(n); /* the arrays were read in place */
    return n;
}

static msk_mlp *load_impl(const char *path, msk_weights_meta *meta, msk_error *err)
{
    if (!path)
        return msk_error_set(err, "(no file): no path given"), NULL;
    if (msk_h5_probe(path, err))
        return NULL;
    msk_weights_meta *m = calloc(1, sizeof *m);
    if (!m)
        return msk_h5_error(err, path, NULL, "out of memory"), NULL;
    msk_h5_file f = {path, H5I_INVALID_HID};
    msk_mlp *n = NULL;
    hid_t file = msk_h5_open_readonly(path, err);
    if (file >= 0 &&
        msk_h5_check_format(&f, file, MSK_WEIGHTS_FORMAT, MSK_WEIGHTS_FORMAT_VERSION,
                            "muscle-network", err) == MSK_OK)
        n = read_network(&f, file, m, err);
    if (file >= 0 && H5Fclose(file) < 0 && n) {
        msk_h5_fail(err, path, NULL, "cannot close");
        msk_mlp_destroy(n);
        n = NULL;
    }
    if (n && meta)
        *meta = *m;
    free(m);
    return n;
}

/* ---- public entry points ------------------------------------------------ */

int msk_weights_save(const char *path, const msk_mlp *n, const msk_weights_meta *meta,
                     msk_error *err)
{
    msk_h5_quiet q = msk_h5_quiet_begin();
    int rc = save_impl(path, n, meta, err);
    msk_h5_quiet_end(q);
    return rc;
}

msk_mlp *msk_weights_load(const char *path, msk_weights_meta *meta, msk_error *err)
{
    msk_h5_quiet q = msk_h5_quiet_begin();
    msk_mlp *n = load_impl(path, meta, err);
    msk_h5_quiet_end(q);
    return n;
}

/* ---- the training domain ------------------------------------------------ */
int msk_weights_outside(const msk_weights_meta *meta, const double *x, int *worst, double *by)
{
    int n = 0;
    double worst_rel = 0.0;
    for (int i = 0; i < meta->nin; i++) {
        double lo = meta->domain_lo[i], hi = meta->domain_hi[i];
        double out = x[i] < lo ? lo - x[i] : x[i] > hi ? x[i] - hi : 0.0;
        if (!(out > 0.0) && !isnan(x[i])) continue;
        double width = hi - lo > 0.0 ? hi - lo : 1.0, rel = isnan(x[i]) ? INFINITY : out / width;
        if (n == 0 || rel > worst_rel) {
            worst_rel = rel;
            if (worst) *worst = i;
            if (by) *by = out;
        }
        n++;
    }
    return n;
}

void msk_weights_describe_input(const msk_weights_meta *meta, int i, double v, char *buf, size_t size)
{
    snprintf(buf, size, "%s = %.6g outside its domain [%.6g, %.6g]", meta->in_names[i], v, meta->domain_lo[i],
             meta->domain_hi[i]);
}

/* ---- network inputs of a muscle ---------------------------------------- */
int msk_weights_inputs(const msk_model *m, int muscle, char (*names)[MSK_WEIGHTS_NAME_MAX], int *source)
{
    const msk_muscle *mu = &m->muscles[muscle];
    int n = 0;
    for (int b = 0; b < mu->nbody; b++)
        for (int e = 0; e < 3; e++, n++) {
            int body = m->muscle_bodies[mu->body_adr + b];
            if (names) snprintf(names[n], MSK_WEIGHTS_NAME_MAX, "scale.%s.%c", MSK_NAME(m, m->bodies[body].name), "xyz"[e]);
            if (source) source[n] = body * 3 + e;
        }
    for (int k = 0; k < mu->ncoord; k++, n++) {
        int c = m->muscle_coords[mu->coord_adr + k];
        if (names) snprintf(names[n], MSK_WEIGHTS_NAME_MAX, "%s", MSK_NAME(m, m->coords[c].name));
        if (source) source[n] = -1 - c;
    }
    return n;
}

int msk_weights_match(const msk_model *m, int muscle, const msk_weights_meta *meta, int *source)
{
    const msk_muscle *mu = &m->muscles[muscle];
    if (3 * mu->nbody + mu->ncoord != meta->nin || meta->nin > MSK_MLP_MAX_IN || meta->ncoord != mu->ncoord ||
        strcmp(meta->muscle, MSK_NAME(m, mu->name)) != 0)
        return 0;
    static _Thread_local char names[MSK_MLP_MAX_IN][MSK_WEIGHTS_NAME_MAX];
    msk_weights_inputs(m, muscle, names, source);
    for (int i = 0; i < meta->nin; i++)
        if (strcmp(names[i], meta->in_names[i]) != 0) return 0;
    return 1;
}

void msk_weights_gather(const int *source, int n, const double *factors, const double *q, double *x)
{
    for (int i = 0; i < n; i++) x[i] = source[i] >= 0 ? factors[source[i]] : q[-1 - source[i]];
}
