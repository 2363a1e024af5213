/* dataset.c - the HDF5 file of geometry samples (see msk/dataset.h; the schema
 * is written down in data/README.md).
 *
 * Determinism: equal content gives equal bytes. Every object is created with
 * time tracking off, the file format is pinned (libver bounds v1.8..v1.8),
 * strings are fixed-length NUL-padded ASCII (variable-length strings would put
 * heap addresses into the file), padding is zeroed, and the objects are created
 * in one fixed order. Big datasets are contiguous and allocated at creation
 * without fill values, so rows can be written as hyperslab blocks in any order.
 *
 * Errors: HDF5's automatic error printing is switched off for the duration of
 * every public call (and restored afterwards), and a failing HDF5 call becomes
 * one msk_error line "<file>: <object>: <what>: <innermost HDF5 message>".
 * The generic HDF5 helpers (strings, attributes, shapes, messages) live in
 * h5util.c, shared with weights.c.
 * The writer reserves disk blocks before it makes objects (see "disk space"),
 * so a full disk is reported when the file is created or a muscle is added,
 * and a file can always be closed. The reader checks every call and every
 * shape before it trusts a number, so a damaged or foreign file is refused
 * rather than crashing the caller (within what HDF5 1.10 itself survives:
 * its metadata checksums catch most damage; raw data have no checksums). */
#define _POSIX_C_SOURCE 200809L  /* posix_fallocate, ftruncate */
#include "msk/dataset.h"

#include "h5util.h"
#include "msk/sha256.h"

#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

/* Header strings, in the order they are written. */
static const char *const header_keys[] = {"program_version", "model_file",
                                          "model_sha256", "plan"};
enum { NHEADER = sizeof header_keys / sizeof header_keys[0] };

typedef struct ds_muscle {
    msk_dataset_muscle info;  /* points into the fields below */
    char *name;
    char *object;             /* "/muscles/<name>", for messages */
    char **in_names, **in_units, **out_names;
    double *default_length;
    double *domain;           /* nin lo, then nin hi, then nin defaults */
    hid_t group, inputs, outputs, model;
} ds_muscle;

struct msk_dataset {
    char *path;
    msk_h5_file io;                /* path (aliased) and dcpl, for the helpers */
    int writable;
    int failed;                    /* a write failed: the file is incomplete */
    int fd;                        /* writing: the file's descriptor, -1 if unknown */
    uint64_t reserved;             /* writing: bytes [0, reserved) have disk blocks */
    hid_t file, muscles_group;
    hid_t gcpl;                    /* creation list, writing only; io.dcpl too */
    char *header[NHEADER];         /* NULL when absent */
    uint64_t seed;
    int nmodel, ngroup, nbody;
    char **group_names, **body_names, **factor_columns;
    int *body_group;
    double *factors;               /* nmodel x 3 ngroup */
    int nmuscle, capacity;
    ds_muscle *muscles;
};

/* ---- small utilities ---------------------------------------------------- */

/* Input defaults: given, else 1 for a factor (unit "1") and 0 for a coordinate. */
static void default_inputs(int nin, const char *const *units, const double *given, double *out)
{
    for (int i = 0; i < nin; i++) out[i] = given ? given[i] : strcmp(units[i], "1") == 0 ? 1.0 : 0.0;
}


static char *dup_string(const char *s)
{
    size_t n = strlen(s) + 1;
    char *p = malloc(n);
    if (p)
        memcpy(p, s, n);
    return p;
}

static char **strlist_copy(size_t n, const char *const *s)
{
    size_t chars = 0;
    for (size_t i = 0; i < n; i++)
        chars += strlen(s[i]) + 1;
    char **list = msk_h5_strlist_alloc(n, chars);
    if (!list)
        return NULL;
    char *p = (char *)(list + n);
    for (size_t i = 0; i < n; i++) {
        size_t len = strlen(s[i]) + 1;
        memcpy(p, s[i], len);
        list[i] = p;
        p += len;
    }
    return list;
}

static int all_finite(const double *v, size_t n, size_t *bad)
{
    for (size_t i = 0; i < n; i++)
        if (!isfinite(v[i])) {
            *bad = i;
            return 0;
        }
    return 1;
}

/* `columns` and `units` attributes of a table; units NULL: `unit` for all. */
static int write_columns(msk_dataset *ds, hid_t loc, const char *object,
                         size_t n, const char *const *names,
                         const char *const *units, const char *unit,
                         msk_error *err)
{
    if (msk_h5_write_string_array_attribute(&ds->io, loc, object, "columns", n, names, err))
        return MSK_FAIL;
    if (units)
        return msk_h5_write_string_array_attribute(&ds->io, loc, object, "units", n,
                                                   units, err);
    const char **same = malloc((n ? n : 1) * sizeof *same);
    if (!same)
        return msk_h5_error(err, ds->path, object, "out of memory");
    for (size_t i = 0; i < n; i++)
        same[i] = unit;
    int rc = msk_h5_write_string_array_attribute(&ds->io, loc, object, "units", n, same, err);
    free(same);
    return rc;
}

/* A header string: *out NULL when the attribute is absent. */
static int read_optional_string(msk_dataset *ds, const char *name, char **out,
                                msk_error *err)
{
    *out = NULL;
    htri_t exists = H5Aexists(ds->file, name);
    if (exists < 0)
        return msk_h5_fail(err, ds->path, "/", "cannot look up attribute '%s'", name);
    if (!exists)
        return MSK_OK;
    char **list = NULL;
    if (msk_h5_read_string_attribute(&ds->io, ds->file, "/", name, 1, 1, &list, err))
        return MSK_FAIL;
    *out = dup_string(list[0]);
    free(list);
    if (!*out)
        return msk_h5_error(err, ds->path, "/", "out of memory");
    return MSK_OK;
}

/* ---- rows --------------------------------------------------------------- */

/* Rows [row0, row0 + nrow) of a table with ncol columns (ncol 0: a 1-D
 * dataset), written from or read into buf. */
static int transfer_rows(msk_dataset *ds, const ds_muscle *m, hid_t dset,
                         const char *name, hid_t memtype, int64_t row0,
                         int64_t nrow, int ncol, void *buf, int write,
                         msk_error *err)
{
    char label[512];
    msk_h5_label(label, sizeof label, m->object, name, 0);
    int rank = ncol ? 2 : 1;
    hsize_t start[2] = {(hsize_t)row0, 0}, count[2] = {(hsize_t)nrow, (hsize_t)ncol};
    hid_t file_space = H5Dget_space(dset), mem_space = H5I_INVALID_HID;
    int rc = MSK_FAIL;
    if (file_space < 0 ||
        H5Sselect_hyperslab(file_space, H5S_SELECT_SET, start, NULL, count, NULL) < 0 ||
        (mem_space = H5Screate_simple(rank, count, NULL)) < 0) {
        msk_h5_fail(err, ds->path, label, "cannot select rows %lld..%lld",
                    (long long)row0, (long long)(row0 + nrow - 1));
    } else if ((write ? H5Dwrite(dset, memtype, mem_space, file_space, H5P_DEFAULT, buf)
                      : H5Dread(dset, memtype, mem_space, file_space, H5P_DEFAULT, buf)) < 0) {
        msk_h5_fail(err, ds->path, label, "cannot %s rows %lld..%lld",
                    write ? "write" : "read", (long long)row0,
                    (long long)(row0 + nrow - 1));
    } else {
        rc = MSK_OK;
    }
    msk_h5_close_space(&mem_space);
    msk_h5_close_space(&file_space);
    return rc;
}

/* Common argument checks of write_rows and read_rows. */
static const ds_muscle *rows_muscle(const msk_dataset *ds, int muscle,
                                    int64_t row0, int64_t nrow, msk_error *err)
{
    if (!ds) {
        msk_error_set(err, "(no file): no dataset");
        return NULL;
    }
    if (muscle < 0 || muscle >= ds->nmuscle) {
        msk_h5_error(err, ds->path, "/muscles", "no muscle %d (the file has %d)", muscle,
                     ds->nmuscle);
        return NULL;
    }
    const ds_muscle *m = &ds->muscles[muscle];
    if (row0 < 0 || nrow < 0 || row0 > m->info.nsample - nrow) {
        msk_h5_error(err, ds->path, m->object,
                     "rows %lld..%lld outside 0..%lld", (long long)row0,
                     (long long)row0 + nrow - 1, (long long)m->info.nsample - 1);
        return NULL;
    }
    return m;
}

static int check_model_indices(const msk_dataset *ds, const ds_muscle *m,
                               int64_t row0, int64_t nrow, const int32_t *model,
                               msk_error *err)
{
    for (int64_t r = 0; r < nrow; r++)
        if (model[r] < 0 || model[r] >= ds->nmodel)
            return msk_h5_error(err, ds->path, m->object,
                                "model: row %lld: model index %d outside 0..%d",
                                (long long)(row0 + r), (int)model[r], ds->nmodel - 1);
    return MSK_OK;
}

static int check_finite_rows(const msk_dataset *ds, const ds_muscle *m,
                             const char *name, const char *const *columns,
                             int64_t row0, int64_t nrow, int ncol,
                             const double *v, msk_error *err)
{
    size_t bad;
    if (all_finite(v, (size_t)nrow * (size_t)ncol, &bad))
        return MSK_OK;
    return msk_h5_error(err, ds->path, m->object, "%s: row %lld column '%s' is not finite",
                        name, (long long)(row0 + (int64_t)(bad / (size_t)ncol)),
                        columns[bad % (size_t)ncol]);
}

/* ---- disk space --------------------------------------------------------- */

/* Raw data are allocated when a muscle is added but written much later, and
 * metadata stay in HDF5's cache until a flush. Without disk blocks behind
 * them a full disk would show late, and a metadata flush that fails leaves
 * HDF5 1.10 unable to close the file (a later close or the library's exit
 * handler crashes). So the blocks are taken up front: before the objects of
 * the header or of a muscle are made, posix_fallocate reserves everything
 * allocated so far plus an estimate for the new objects. A full disk is then
 * refused when the file is created or a muscle is added, and the file can
 * always be closed. The reservation is trimmed to the file's end at close. */

/* The descriptor behind the default (sec2) driver; -1 for any other. */
static int file_descriptor(hid_t file)
{
    hid_t fapl = H5Fget_access_plist(file);
    if (fapl < 0)
        return -1;
    hid_t driver = H5Pget_driver(fapl);
    H5Pclose(fapl);
    void *handle = NULL;
    if (driver < 0 || driver != H5FD_SEC2 ||
        H5Fget_vfd_handle(file, H5P_DEFAULT, &handle) < 0 || !handle)
        return -1;
    return *(int *)handle;
}

/* Disk blocks for [0, end of allocated space + extra). Filesystems without
 * fallocate support: no reservation (writes then report a full disk). */
static int reserve(msk_dataset *ds, const char *object, uint64_t extra,
                   msk_error *err)
{
    if (ds->fd < 0)
        return MSK_OK;
    haddr_t eoa;
    if (H5Fget_eoa(ds->file, &eoa) < 0)
        return msk_h5_fail(err, ds->path, object, "cannot read the allocated size");
    if (extra > (uint64_t)INT64_MAX - (uint64_t)eoa)
        return msk_h5_error(err, ds->path, object, "file too large");
    uint64_t target = (uint64_t)eoa + extra;
    if (target <= ds->reserved)
        return MSK_OK;
    int e = posix_fallocate(ds->fd, (off_t)ds->reserved, (off_t)(target - ds->reserved));
    if (e == 0) {
        ds->reserved = target;
        return MSK_OK;
    }
    if (e != ENOSPC && e != EFBIG && e != EIO
#ifdef EDQUOT
        && e != EDQUOT
#endif
    ) {
        ds->fd = -1;  /* not supported here (EINVAL, EOPNOTSUPP, ...) */
        return MSK_OK;
    }
    return msk_h5_error(err, ds->path, object, "cannot reserve %llu bytes of disk space: %s",
                        (unsigned long long)(target - ds->reserved), strerror(e));
}

/* After making objects: blocks for all of them (the estimate may have been
 * short), then the metadata written out so none waits in the cache. */
static int settle(msk_dataset *ds, const char *object, msk_error *err)
{
    if (reserve(ds, object, 0, err))
        return MSK_FAIL;
    if (H5Fflush(ds->file, H5F_SCOPE_LOCAL) < 0)
        return msk_h5_fail(err, ds->path, object, "cannot write the metadata");
    return MSK_OK;
}

/* Bytes of strings, each counted with a few bytes of overhead. */
static uint64_t strings_bytes(int n, const char *const *s)
{
    uint64_t total = 0;
    for (int i = 0; i < n; i++)
        total += strlen(s[i]) + 8;
    return total;
}

/* Room for metadata beyond what the estimates count: object headers, link
 * storage, the aggregators' blocks. */
#define METADATA_SLACK ((uint64_t)65536)

/* ---- teardown ----------------------------------------------------------- */

static void free_muscle(ds_muscle *m)
{
    free(m->name);
    free(m->object);
    free(m->in_names);
    free(m->in_units);
    free(m->out_names);
    free(m->default_length);
    free(m->domain);
}

/* Closes every HDF5 object (checking each, first failure into err) and frees
 * the struct. */
static int destroy(msk_dataset *ds, msk_error *err)
{
    int rc = MSK_OK;
    const char *path = ds->path;
    haddr_t eoa = HADDR_UNDEF;
    if (ds->file >= 0 && ds->writable) {
        /* The flush also returns unused aggregated space, so eoa is the end
           of the finished file. */
        if (H5Fflush(ds->file, H5F_SCOPE_LOCAL) < 0)
            rc = msk_h5_fail(err, path, NULL, "cannot complete the file (flush failed)");
        else if (H5Fget_eoa(ds->file, &eoa) < 0)
            eoa = HADDR_UNDEF;
    }
    for (int i = 0; i < ds->nmuscle; i++) {
        ds_muscle *m = &ds->muscles[i];
        hid_t *ids[] = {&m->inputs, &m->outputs, &m->model, &m->group};
        for (size_t k = 0; k < sizeof ids / sizeof ids[0]; k++) {
            if (*ids[k] >= 0 && H5Oclose(*ids[k]) < 0 && rc == MSK_OK)
                rc = msk_h5_fail(err, path, m->object, "cannot close");
            *ids[k] = H5I_INVALID_HID;
        }
        free_muscle(m);
    }
    if (ds->muscles_group >= 0 && H5Gclose(ds->muscles_group) < 0 && rc == MSK_OK)
        rc = msk_h5_fail(err, path, "/muscles", "cannot close");
    msk_h5_close_plist(&ds->gcpl);
    msk_h5_close_plist(&ds->io.dcpl);
    /* Reserved blocks past the end are given back: the bytes of the file do
       not depend on the reservation. */
    if (ds->fd >= 0 && eoa != HADDR_UNDEF && ftruncate(ds->fd, (off_t)eoa) != 0 &&
        rc == MSK_OK)
        rc = msk_h5_error(err, path, NULL, "cannot trim the file: %s", strerror(errno));
    if (ds->file >= 0 && H5Fclose(ds->file) < 0 && rc == MSK_OK)
        rc = msk_h5_fail(err, path, NULL, "cannot complete the file (close failed)");
    if (ds->writable && ds->failed && rc == MSK_OK)
        rc = msk_h5_error(err, path, NULL, "incomplete: an earlier write failed");
    for (int i = 0; i < NHEADER; i++)
        free(ds->header[i]);
    free(ds->muscles);
    free(ds->group_names);
    free(ds->body_names);
    free(ds->factor_columns);
    free(ds->body_group);
    free(ds->factors);
    free(ds->path);
    free(ds);
    return rc;
}

static msk_dataset *new_dataset(const char *path, int writable)
{
    msk_dataset *ds = calloc(1, sizeof *ds);
    if (!ds)
        return NULL;
    ds->path = dup_string(path);
    if (!ds->path) {
        free(ds);
        return NULL;
    }
    ds->io.path = ds->path;
    ds->writable = writable;
    ds->fd = -1;
    ds->file = ds->muscles_group = ds->gcpl = ds->io.dcpl = H5I_INVALID_HID;
    return ds;
}

/* "<group>.x|y|z" for every group. */
static int make_factor_columns(msk_dataset *ds, msk_error *err)
{
    static const char axes[3] = {'x', 'y', 'z'};
    size_t chars = 0;
    for (int g = 0; g < ds->ngroup; g++)
        chars += 3 * (strlen(ds->group_names[g]) + 3);
    ds->factor_columns = msk_h5_strlist_alloc(3 * (size_t)ds->ngroup, chars);
    if (!ds->factor_columns)
        return msk_h5_error(err, ds->path, "/factors", "out of memory");
    char *p = (char *)(ds->factor_columns + 3 * ds->ngroup);
    for (int g = 0; g < ds->ngroup; g++)
        for (int a = 0; a < 3; a++) {
            size_t len = strlen(ds->group_names[g]);
            memcpy(p, ds->group_names[g], len);
            p[len] = '.';
            p[len + 1] = axes[a];
            p[len + 2] = '\0';
            ds->factor_columns[3 * g + a] = p;
            p += len + 3;
        }
    return MSK_OK;
}

/* ---- writing ------------------------------------------------------------ */

static int check_names(const char *path, const char *object, const char *what,
                       int n, const char *const *names, msk_error *err)
{
    if (n > 0 && !names)
        return msk_h5_error(err, path, object, "no %s given", what);
    for (int i = 0; i < n; i++)
        if (!names[i])
            return msk_h5_error(err, path, object, "%s %d is NULL", what, i);
    return MSK_OK;
}

static int check_header(const char *path, const msk_dataset_header *h,
                        msk_error *err)
{
    if (!h)
        return msk_h5_error(err, path, NULL, "no header given");
    if (h->nmodel < 1)
        return msk_h5_error(err, path, "/", "nmodel %d: at least one model needed", h->nmodel);
    if (h->ngroup < 0 || h->ngroup > INT_MAX / 3)
        return msk_h5_error(err, path, "/groups", "invalid group count %d", h->ngroup);
    if (h->nbody < 0)
        return msk_h5_error(err, path, "/bodies", "invalid body count %d", h->nbody);
    if (check_names(path, "/groups", "group name", h->ngroup, h->group_names, err) ||
        check_names(path, "/bodies", "body name", h->nbody, h->body_names, err))
        return MSK_FAIL;
    if (h->nbody > 0 && !h->body_group)
        return msk_h5_error(err, path, "/body_group", "no body groups given");
    for (int b = 0; b < h->nbody; b++)
        if (h->body_group[b] < -1 || h->body_group[b] >= h->ngroup)
            return msk_h5_error(err, path, "/body_group",
                                "body '%s': group %d outside -1..%d", h->body_names[b],
                                h->body_group[b], h->ngroup - 1);
    size_t nfactor = (size_t)h->nmodel * 3 * (size_t)h->ngroup, bad;
    if (nfactor && !h->factors)
        return msk_h5_error(err, path, "/factors", "no factors given");
    if (nfactor && !all_finite(h->factors, nfactor, &bad))
        return msk_h5_error(err, path, "/factors", "model %zu column %zu is not finite",
                            bad / (3 * (size_t)h->ngroup), bad % (3 * (size_t)h->ngroup));
    return MSK_OK;
}

static int copy_header(msk_dataset *ds, const msk_dataset_header *h, msk_error *err)
{
    const char *values[NHEADER] = {h->program_version, h->model_file,
                                   h->model_sha256, h->plan};
    for (int i = 0; i < NHEADER; i++)
        if (values[i] && !(ds->header[i] = dup_string(values[i])))
            return msk_h5_error(err, ds->path, NULL, "out of memory");
    ds->seed = h->seed;
    ds->nmodel = h->nmodel;
    ds->ngroup = h->ngroup;
    ds->nbody = h->nbody;
    size_t nfactor = (size_t)h->nmodel * 3 * (size_t)h->ngroup;
    ds->group_names = strlist_copy((size_t)h->ngroup, h->group_names);
    ds->body_names = strlist_copy((size_t)h->nbody, h->body_names);
    ds->body_group = malloc((h->nbody ? (size_t)h->nbody : 1) * sizeof(int));
    ds->factors = malloc((nfactor ? nfactor : 1) * sizeof(double));
    if (!ds->group_names || !ds->body_names || !ds->body_group || !ds->factors)
        return msk_h5_error(err, ds->path, NULL, "out of memory");
    if (h->nbody)
        memcpy(ds->body_group, h->body_group, (size_t)h->nbody * sizeof(int));
    if (nfactor)
        memcpy(ds->factors, h->factors, nfactor * sizeof(double));
    return make_factor_columns(ds, err);
}

/* Property lists that make the bytes a function of the content alone
 * (msk_h5_write_plists). No sieve buffer: row blocks go straight to the
 * file, so a failing write is reported by the write_rows that made it. */
static int make_plists(msk_dataset *ds, hid_t *fcpl, hid_t *fapl, msk_error *err)
{
    if (msk_h5_write_plists(fcpl, fapl, &ds->gcpl, &ds->io.dcpl) < 0)
        return msk_h5_fail(err, ds->path, NULL, "cannot set up HDF5 property lists");
    return MSK_OK;
}

static int write_header(msk_dataset *ds, msk_error *err)
{
    hid_t f = ds->file;
    int32_t version = MSK_DATASET_FORMAT_VERSION, nmodel = ds->nmodel;
    if (msk_h5_write_string_attribute(&ds->io, f, "/", "format", MSK_DATASET_FORMAT, err) ||
        msk_h5_write_scalar_attribute(&ds->io, f, "/", "format_version", H5T_STD_I32LE,
                                      H5T_NATIVE_INT32, &version, err))
        return MSK_FAIL;
    for (int i = 0; i < NHEADER; i++)
        if (ds->header[i] &&
            msk_h5_write_string_attribute(&ds->io, f, "/", header_keys[i], ds->header[i], err))
            return MSK_FAIL;
    if (msk_h5_write_scalar_attribute(&ds->io, f, "/", "seed", H5T_STD_U64LE, H5T_NATIVE_UINT64,
                                      &ds->seed, err) ||
        msk_h5_write_scalar_attribute(&ds->io, f, "/", "nmodel", H5T_STD_I32LE,
                                      H5T_NATIVE_INT32, &nmodel, err))
        return MSK_FAIL;

    size_t ncol = 3 * (size_t)ds->ngroup;
    hsize_t fdims[2] = {(hsize_t)ds->nmodel, ncol};
    if (msk_h5_write_item(&ds->io, f, "/", "factors", 0, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, 2,
                          fdims, ds->factors, err))
        return MSK_FAIL;
    hid_t factors = H5Dopen2(f, "factors", H5P_DEFAULT);
    if (factors < 0)
        return msk_h5_fail(err, ds->path, "/factors", "cannot open");
    int rc = write_columns(ds, factors, "/factors", ncol,
                           (const char *const *)ds->factor_columns, NULL, "1", err);
    msk_h5_close_object(&factors);
    if (rc)
        return MSK_FAIL;

    hsize_t bdims[1] = {(hsize_t)ds->nbody};
    int32_t *body_group = malloc((ds->nbody ? (size_t)ds->nbody : 1) * sizeof *body_group);
    if (!body_group)
        return msk_h5_error(err, ds->path, "/body_group", "out of memory");
    for (int b = 0; b < ds->nbody; b++)
        body_group[b] = ds->body_group[b];
    rc = msk_h5_write_string_dataset(&ds->io, f, "/", "groups", (size_t)ds->ngroup,
                                     (const char *const *)ds->group_names, err) ||
         msk_h5_write_string_dataset(&ds->io, f, "/", "bodies", (size_t)ds->nbody,
                                     (const char *const *)ds->body_names, err) ||
         msk_h5_write_item(&ds->io, f, "/", "body_group", 0, H5T_STD_I32LE, H5T_NATIVE_INT32, 1,
                           bdims, body_group, err);
    free(body_group);
    if (rc)
        return MSK_FAIL;

    ds->muscles_group = H5Gcreate2(f, "muscles", H5P_DEFAULT, ds->gcpl, H5P_DEFAULT);
    if (ds->muscles_group < 0)
        return msk_h5_fail(err, ds->path, "/muscles", "cannot create");
    return MSK_OK;
}

static msk_dataset *create_impl(const char *path, const msk_dataset_header *h,
                                msk_error *err)
{
    if (!path)
        return msk_error_set(err, "(no file): no path given"), NULL;
    if (check_header(path, h, err))
        return NULL;
    msk_dataset *ds = new_dataset(path, 1);
    if (!ds)
        return msk_h5_error(err, path, NULL, "out of memory"), NULL;
    hid_t fcpl = H5I_INVALID_HID, fapl = H5I_INVALID_HID;
    uint64_t nfactor = (uint64_t)h->nmodel * 3 * (uint64_t)h->ngroup;
    uint64_t extra = METADATA_SLACK + 16 * nfactor + 8 * (uint64_t)h->nbody +
                     4 * (strings_bytes(h->ngroup, h->group_names) +
                          strings_bytes(h->nbody, h->body_names));
    const char *values[NHEADER] = {h->program_version, h->model_file,
                                   h->model_sha256, h->plan};
    for (int i = 0; i < NHEADER; i++)
        extra += values[i] ? strlen(values[i]) + 8 : 0;
    int rc = copy_header(ds, h, err);
    if (rc == MSK_OK)
        rc = msk_h5_probe_create(path, extra, err);
    if (rc == MSK_OK)
        rc = make_plists(ds, &fcpl, &fapl, err);
    if (rc == MSK_OK) {
        ds->file = H5Fcreate(path, H5F_ACC_TRUNC, fcpl, fapl);
        if (ds->file < 0)
            rc = msk_h5_fail(err, path, NULL, "cannot create");
    }
    msk_h5_close_plist(&fcpl);
    msk_h5_close_plist(&fapl);
    if (rc == MSK_OK) {
        ds->fd = file_descriptor(ds->file);
        rc = reserve(ds, NULL, extra, err);
    }
    if (rc == MSK_OK)
        rc = write_header(ds, err);
    if (rc == MSK_OK)
        rc = settle(ds, NULL, err);
    if (rc) {
        destroy(ds, NULL);
        return NULL;
    }
    return ds;
}

static int valid_link_name(const char *s)
{
    return s[0] && !strchr(s, '/') && strcmp(s, ".") != 0;
}

/* The HDF5 objects of muscle m (its description already copied). */
static int create_muscle_objects(msk_dataset *ds, ds_muscle *m, msk_error *err)
{
    const char *object = m->object;
    m->group = H5Gcreate2(ds->muscles_group, m->name, H5P_DEFAULT, ds->gcpl,
                          H5P_DEFAULT);
    if (m->group < 0)
        return msk_h5_fail(err, ds->path, object, "cannot create");
    int64_t nsample = m->info.nsample;
    if (msk_h5_write_scalar_attribute(&ds->io, m->group, object, "nsample", H5T_STD_I64LE,
                                      H5T_NATIVE_INT64, &nsample, err))
        return MSK_FAIL;

    char label[512];
    hsize_t in_dims[2] = {(hsize_t)nsample, (hsize_t)m->info.nin};
    hsize_t out_dims[2] = {(hsize_t)nsample, (hsize_t)m->info.nout};
    hsize_t model_dims[1] = {(hsize_t)nsample}, length_dims[1] = {(hsize_t)ds->nmodel};
    m->inputs = msk_h5_create_dataset(&ds->io, m->group, object, "inputs", H5T_IEEE_F64LE, 2,
                                      in_dims, err);
    if (m->inputs < 0 ||
        write_columns(ds, m->inputs, msk_h5_label(label, sizeof label, object, "inputs", 0),
                      (size_t)m->info.nin, m->info.in_names, m->info.in_units, NULL, err))
        return MSK_FAIL;
    hsize_t nin = (hsize_t)m->info.nin;
    if (msk_h5_write_item(&ds->io, m->inputs, label, "domain_lo", 1, H5T_IEEE_F64LE,
                          H5T_NATIVE_DOUBLE, 1, &nin, m->domain, err) ||
        msk_h5_write_item(&ds->io, m->inputs, label, "domain_hi", 1, H5T_IEEE_F64LE,
                          H5T_NATIVE_DOUBLE, 1, &nin, m->domain + nin, err) ||
        msk_h5_write_item(&ds->io, m->inputs, label, "default", 1, H5T_IEEE_F64LE,
                          H5T_NATIVE_DOUBLE, 1, &nin, m->domain + 2 * nin, err))
        return MSK_FAIL;
    m->outputs = msk_h5_create_dataset(&ds->io, m->group, object, "outputs", H5T_IEEE_F64LE, 2,
                                       out_dims, err);
    if (m->outputs < 0 ||
        write_columns(ds, m->outputs, msk_h5_label(label, sizeof label, object, "outputs", 0),
                      (size_t)m->info.nout, m->info.out_names, NULL, "m", err))
        return MSK_FAIL;
    m->model = msk_h5_create_dataset(&ds->io, m->group, object, "model", H5T_STD_I32LE, 1,
                                     model_dims, err);
    if (m->model < 0)
        return MSK_FAIL;
    if (msk_h5_write_item(&ds->io, m->group, object, "default_length", 0, H5T_IEEE_F64LE,
                          H5T_NATIVE_DOUBLE, 1, length_dims, m->default_length, err))
        return MSK_FAIL;
    return settle(ds, object, err);
}

static int add_muscle_impl(msk_dataset *ds, const msk_dataset_muscle *mu,
                           msk_error *err)
{
    if (!ds)
        return msk_error_set(err, "(no file): no dataset");
    if (!ds->writable)
        return msk_h5_error(err, ds->path, NULL, "opened for reading, cannot add muscles");
    if (!mu || !mu->name)
        return msk_h5_error(err, ds->path, "/muscles", "no muscle given");
    char object[512];
    snprintf(object, sizeof object, "/muscles/%s", mu->name);
    if (!valid_link_name(mu->name))
        return msk_h5_error(err, ds->path, object, "invalid muscle name");
    if (msk_dataset_find_muscle(ds, mu->name) >= 0)
        return msk_h5_error(err, ds->path, object, "muscle added twice");
    if (mu->nsample < 0 || mu->nin < 1 || mu->nout < 1)
        return msk_h5_error(err, ds->path, object,
                            "invalid sizes: nsample %lld, nin %d, nout %d",
                            (long long)mu->nsample, mu->nin, mu->nout);
    if (check_names(ds->path, object, "input name", mu->nin, mu->in_names, err) ||
        check_names(ds->path, object, "input unit", mu->nin, mu->in_units, err) ||
        check_names(ds->path, object, "output name", mu->nout, mu->out_names, err))
        return MSK_FAIL;
    size_t bad;
    if (!mu->default_length)
        return msk_h5_error(err, ds->path, object, "no default lengths given");
    if (!mu->domain_lo || !mu->domain_hi)
        return msk_h5_error(err, ds->path, object, "no input domain given");
    for (int i = 0; i < mu->nin; i++)
        if (!(isfinite(mu->domain_lo[i]) && isfinite(mu->domain_hi[i]) &&
              mu->domain_lo[i] <= mu->domain_hi[i]))
            return msk_h5_error(err, ds->path, object, "input '%s': invalid domain [%g, %g]",
                                mu->in_names[i], mu->domain_lo[i], mu->domain_hi[i]);
    if (!all_finite(mu->default_length, (size_t)ds->nmodel, &bad))
        return msk_h5_error(err, ds->path, object,
                            "default_length of model %zu is not finite", bad);
    uint64_t row_bytes = 8 * ((uint64_t)mu->nin + (uint64_t)mu->nout) + 4;
    if ((uint64_t)mu->nsample > (uint64_t)INT64_MAX / 2 / row_bytes)
        return msk_h5_error(err, ds->path, object, "too many samples (%lld)",
                            (long long)mu->nsample);
    uint64_t extra = (uint64_t)mu->nsample * row_bytes + 8 * (uint64_t)ds->nmodel +
                     METADATA_SLACK +
                     4 * (strings_bytes(mu->nin, mu->in_names) +
                          strings_bytes(mu->nin, mu->in_units) +
                          strings_bytes(mu->nout, mu->out_names));
    if (reserve(ds, object, extra, err)) {
        ds->failed = 1;
        return MSK_FAIL;
    }

    if (ds->nmuscle == ds->capacity) {
        int cap = ds->capacity ? 2 * ds->capacity : 16;
        ds_muscle *grown = realloc(ds->muscles, (size_t)cap * sizeof *grown);
        if (!grown)
            return msk_h5_error(err, ds->path, object, "out of memory");
        ds->muscles = grown;
        ds->capacity = cap;
    }
    ds_muscle *m = &ds->muscles[ds->nmuscle];
    memset(m, 0, sizeof *m);
    m->group = m->inputs = m->outputs = m->model = H5I_INVALID_HID;
    ds->nmuscle++;  /* from here on destroy() owns it */
    m->name = dup_string(mu->name);
    m->object = dup_string(object);
    m->in_names = strlist_copy((size_t)mu->nin, mu->in_names);
    m->in_units = strlist_copy((size_t)mu->nin, mu->in_units);
    m->out_names = strlist_copy((size_t)mu->nout, mu->out_names);
    m->default_length = malloc((size_t)ds->nmodel * sizeof(double));
    m->domain = malloc(3 * (size_t)mu->nin * sizeof(double));
    if (!m->name || !m->object || !m->in_names || !m->in_units || !m->out_names ||
        !m->default_length || !m->domain) {
        free_muscle(m);
        ds->nmuscle--;
        return msk_h5_error(err, ds->path, object, "out of memory");
    }
    memcpy(m->default_length, mu->default_length, (size_t)ds->nmodel * sizeof(double));
    memcpy(m->domain, mu->domain_lo, (size_t)mu->nin * sizeof(double));
    memcpy(m->domain + mu->nin, mu->domain_hi, (size_t)mu->nin * sizeof(double));
    default_inputs(mu->nin, mu->in_units, mu->input_default, m->domain + 2 * mu->nin);
    m->info = (msk_dataset_muscle){
        .name = m->name, .nsample = mu->nsample, .nin = mu->nin, .nout = mu->nout,
        .in_names = (const char *const *)m->in_names,
        .in_units = (const char *const *)m->in_units,
        .out_names = (const char *const *)m->out_names,
        .default_length = m->default_length,
        .domain_lo = m->domain, .domain_hi = m->domain + mu->nin,
        .input_default = m->domain + 2 * mu->nin};
    if (create_muscle_objects(ds, m, err)) {
        ds->failed = 1;
        return MSK_FAIL;
    }
    return ds->nmuscle - 1;
}


static int write_rows_impl(msk_dataset *ds, int muscle, int64_t row0, int64_t nrow,
                           const double *inputs, const double *outputs,
                           const int32_t *model, msk_error *err)
{
    const ds_muscle *m = rows_muscle(ds, muscle, row0, nrow, err);
    if (!m)
        return MSK_FAIL;
    if (!ds->writable)
        return msk_h5_error(err, ds->path, NULL, "opened for reading, cannot write rows");
    if (nrow == 0)
        return MSK_OK;
    if (!inputs || !outputs || !model)
        return msk_h5_error(err, ds->path, m->object, "rows without inputs, outputs or model");
    if (check_model_indices(ds, m, row0, nrow, model, err) ||
        check_finite_rows(ds, m, "inputs", m->info.in_names, row0, nrow, m->info.nin,
                          inputs, err) ||
        check_finite_rows(ds, m, "outputs", m->info.out_names, row0, nrow,
                          m->info.nout, outputs, err))
        return MSK_FAIL;
    if (transfer_rows(ds, m, m->inputs, "inputs", H5T_NATIVE_DOUBLE, row0, nrow,
                      m->info.nin, (void *)inputs, 1, err) ||
        transfer_rows(ds, m, m->outputs, "outputs", H5T_NATIVE_DOUBLE, row0, nrow,
                      m->info.nout, (void *)outputs, 1, err) ||
        transfer_rows(ds, m, m->model, "model", H5T_NATIVE_INT32, row0, nrow, 0,
                      (void *)model, 1, err)) {
        ds->failed = 1;
        return MSK_FAIL;
    }
    return MSK_OK;
}

/* ---- reading ------------------------------------------------------------ */

static int read_header(msk_dataset *ds, msk_error *err)
{
    hid_t f = ds->file;
    if (msk_h5_check_format(&ds->io, f, MSK_DATASET_FORMAT, MSK_DATASET_FORMAT_VERSION,
                            "geometry-sample", err))
        return MSK_FAIL;
    int64_t nmodel = 0;
    for (int i = 0; i < NHEADER; i++)
        if (read_optional_string(ds, header_keys[i], &ds->header[i], err))
            return MSK_FAIL;
    if (msk_h5_read_integer_attribute(&ds->io, f, "/", "seed", H5T_NATIVE_UINT64,
                                      &ds->seed, err) ||
        msk_h5_read_integer_attribute(&ds->io, f, "/", "nmodel", H5T_NATIVE_INT64,
                                      &nmodel, err))
        return MSK_FAIL;
    if (nmodel < 1 || nmodel > INT_MAX)
        return msk_h5_error(err, ds->path, "/ attribute 'nmodel'", "invalid model count %lld",
                            (long long)nmodel);
    ds->nmodel = (int)nmodel;

    /* Groups, then the factor table that has three columns per group. */
    size_t n = 0;
    msk_h5_item groups = {msk_h5_open_child(&ds->io, f, "/", "groups", 0, err), 0};
    if (groups.id < 0)
        return MSK_FAIL;
    int rc = msk_h5_read_strings(&ds->io, groups, "/groups", &n, &ds->group_names, err);
    msk_h5_item_close(&groups);
    if (rc)
        return MSK_FAIL;
    if (n > INT_MAX / 3)
        return msk_h5_error(err, ds->path, "/groups", "too many groups (%zu)", n);
    ds->ngroup = (int)n;
    size_t ncol = 3 * n;

    hsize_t dims[2];
    hid_t factors = msk_h5_open_array(&ds->io, f, "/", "factors", H5T_FLOAT, 2, dims, err);
    if (factors < 0)
        return MSK_FAIL;
    rc = msk_h5_expect_extent(&ds->io, "/factors", "rows (nmodel)", dims[0],
                              (hsize_t)nmodel, err) ||
         msk_h5_expect_extent(&ds->io, "/factors", "columns (3 per group)", dims[1],
                              ncol, err);
    char **columns = NULL, **units = NULL;
    if (rc == MSK_OK) {
        /* Recomputed from the groups; the file's names must agree. */
        rc = make_factor_columns(ds, err) ||
             msk_h5_read_string_attribute(&ds->io, factors, "/factors", "columns", 0, ncol,
                                          &columns, err) ||
             msk_h5_read_string_attribute(&ds->io, factors, "/factors", "units", 0, ncol,
                                          &units, err);
    }
    for (size_t c = 0; rc == MSK_OK && c < ncol; c++)
        if (strcmp(columns[c], ds->factor_columns[c]) != 0)
            rc = msk_h5_error(err, ds->path, "/factors attribute 'columns'",
                              "column %zu is '%.100s', expected '%s'", c, columns[c],
                              ds->factor_columns[c]);
    free(columns);
    free(units);
    if (rc == MSK_OK) {
        ds->factors = malloc((ncol ? (size_t)nmodel * ncol : 1) * sizeof(double));
        if (!ds->factors)
            rc = msk_h5_error(err, ds->path, "/factors", "out of memory");
        else if (ncol)
            rc = msk_h5_read_whole(&ds->io, factors, "/factors", H5T_NATIVE_DOUBLE,
                                   ds->factors, err);
    }
    msk_h5_close_object(&factors);
    if (rc)
        return MSK_FAIL;

    /* Bodies and the group of each. */
    msk_h5_item bodies = {msk_h5_open_child(&ds->io, f, "/", "bodies", 0, err), 0};
    if (bodies.id < 0)
        return MSK_FAIL;
    rc = msk_h5_read_strings(&ds->io, bodies, "/bodies", &n, &ds->body_names, err);
    msk_h5_item_close(&bodies);
    if (rc)
        return MSK_FAIL;
    if (n > INT_MAX)
        return msk_h5_error(err, ds->path, "/bodies", "too many bodies (%zu)", n);
    ds->nbody = (int)n;
    hid_t body_group = msk_h5_open_array(&ds->io, f, "/", "body_group", H5T_INTEGER, 1,
                                         dims, err);
    if (body_group < 0)
        return MSK_FAIL;
    rc = msk_h5_expect_extent(&ds->io, "/body_group", "entries (one per body)", dims[0],
                              n, err);
    if (rc == MSK_OK) {
        ds->body_group = malloc((n ? n : 1) * sizeof(int));
        if (!ds->body_group)
            rc = msk_h5_error(err, ds->path, "/body_group", "out of memory");
        else if (n)
            rc = msk_h5_read_whole(&ds->io, body_group, "/body_group", H5T_NATIVE_INT,
                                   ds->body_group, err);
    }
    msk_h5_close_object(&body_group);
    for (int b = 0; rc == MSK_OK && b < ds->nbody; b++)
        if (ds->body_group[b] < -1 || ds->body_group[b] >= ds->ngroup)
            rc = msk_h5_error(err, ds->path, "/body_group",
                              "body '%.100s': group %d outside -1..%d", ds->body_names[b],
                              ds->body_group[b], ds->ngroup - 1);
    return rc;
}

/* One muscle group: shapes of every dataset, names, units, default lengths.
 * The datasets stay open for read_rows. */
/* The inputs' domain_lo / domain_hi attributes: finite, lo <= hi; their
 * `default` attribute (optional: files written before it read as 1 and 0). */
static int read_domain(msk_dataset *ds, ds_muscle *m, msk_error *err)
{
    char label[512];
    msk_h5_label(label, sizeof label, m->object, "inputs", 0);
    size_t nin = (size_t)m->info.nin;
    if (!(m->domain = malloc(3 * nin * sizeof(double))))
        return msk_h5_error(err, ds->path, label, "out of memory");
    if (msk_h5_read_double_array_attribute(&ds->io, m->inputs, label, "domain_lo", nin, m->domain, err) ||
        msk_h5_read_double_array_attribute(&ds->io, m->inputs, label, "domain_hi", nin, m->domain + nin, err))
        return MSK_FAIL;
    htri_t has_default = H5Aexists(m->inputs, "default");
    if (has_default > 0) {
        if (msk_h5_read_double_array_attribute(&ds->io, m->inputs, label, "default", nin, m->domain + 2 * nin, err))
            return MSK_FAIL;
    } else {
        default_inputs((int)nin, (const char *const *)m->in_units, NULL, m->domain + 2 * nin);
    }
    for (size_t i = 0; i < nin; i++)
        if (!(isfinite(m->domain[i]) && isfinite(m->domain[nin + i]) && m->domain[i] <= m->domain[nin + i]))
            return msk_h5_error(err, ds->path, label, "input '%s': invalid domain [%g, %g]", m->in_names[i],
                                m->domain[i], m->domain[nin + i]);
    return MSK_OK;
}

static int read_muscle(msk_dataset *ds, ds_muscle *m, msk_error *err)
{
    const char *object = m->object;
    char label[512];
    m->group = msk_h5_open_child(&ds->io, ds->muscles_group, "/muscles", m->name, 1, err);
    if (m->group < 0)
        return MSK_FAIL;
    int64_t nsample = -1;
    if (msk_h5_read_integer_attribute(&ds->io, m->group, object, "nsample", H5T_NATIVE_INT64,
                                      &nsample, err))
        return MSK_FAIL;
    if (nsample < 0)
        return msk_h5_error(err, ds->path, object, "invalid nsample %lld", (long long)nsample);

    hsize_t dims[2];
    /* inputs and outputs: nsample rows, one column per name. */
    struct {
        const char *name;
        hid_t *id;
        char ***names, ***units;
        int *ncol;
    } tables[2] = {
        {"inputs", &m->inputs, &m->in_names, &m->in_units, &m->info.nin},
        {"outputs", &m->outputs, &m->out_names, NULL, &m->info.nout},
    };
    for (int t = 0; t < 2; t++) {
        msk_h5_label(label, sizeof label, object, tables[t].name, 0);
        *tables[t].id = msk_h5_open_array(&ds->io, m->group, object, tables[t].name,
                                          H5T_FLOAT, 2, dims, err);
        if (*tables[t].id < 0 ||
            msk_h5_expect_extent(&ds->io, label, "rows (nsample)", dims[0],
                                 (hsize_t)nsample, err))
            return MSK_FAIL;
        if (dims[1] < 1 || dims[1] > INT_MAX)
            return msk_h5_error(err, ds->path, label, "invalid column count %llu",
                                (unsigned long long)dims[1]);
        *tables[t].ncol = (int)dims[1];
        char **units = NULL;
        if (msk_h5_read_string_attribute(&ds->io, *tables[t].id, label, "columns", 0, dims[1],
                                         tables[t].names, err) ||
            msk_h5_read_string_attribute(&ds->io, *tables[t].id, label, "units", 0, dims[1],
                                         &units, err))
            return MSK_FAIL;
        if (tables[t].units)
            *tables[t].units = units;
        else
            free(units);
    }
    if (read_domain(ds, m, err))
        return MSK_FAIL;

    m->model = msk_h5_open_array(&ds->io, m->group, object, "model", H5T_INTEGER, 1, dims, err);
    if (m->model < 0 ||
        msk_h5_expect_extent(&ds->io, msk_h5_label(label, sizeof label, object, "model", 0),
                             "rows (nsample)", dims[0], (hsize_t)nsample, err))
        return MSK_FAIL;

    msk_h5_label(label, sizeof label, object, "default_length", 0);
    hid_t length = msk_h5_open_array(&ds->io, m->group, object, "default_length", H5T_FLOAT, 1,
                                     dims, err);
    if (length < 0)
        return MSK_FAIL;
    int rc = msk_h5_expect_extent(&ds->io, label, "entries (nmodel)", dims[0],
                                  (hsize_t)ds->nmodel, err);
    if (rc == MSK_OK) {
        m->default_length = malloc((size_t)ds->nmodel * sizeof(double));
        rc = m->default_length
                 ? msk_h5_read_whole(&ds->io, length, label, H5T_NATIVE_DOUBLE,
                                     m->default_length, err)
                 : msk_h5_error(err, ds->path, label, "out of memory");
    }
    msk_h5_close_object(&length);
    if (rc)
        return MSK_FAIL;

    m->info.name = m->name;
    m->info.nsample = nsample;
    m->info.in_names = (const char *const *)m->in_names;
    m->info.in_units = (const char *const *)m->in_units;
    m->info.out_names = (const char *const *)m->out_names;
    m->info.default_length = m->default_length;
    m->info.domain_lo = m->domain;
    m->info.domain_hi = m->domain + m->info.nin;
    m->info.input_default = m->domain + 2 * m->info.nin;
    return MSK_OK;
}

/* Every link of /muscles, in name order (HDF5's index without creation-order
 * tracking). */
static int read_muscles(msk_dataset *ds, msk_error *err)
{
    ds->muscles_group = msk_h5_open_child(&ds->io, ds->file, "/", "muscles", 1, err);
    if (ds->muscles_group < 0)
        return MSK_FAIL;
    H5G_info_t info;
    if (H5Gget_info(ds->muscles_group, &info) < 0)
        return msk_h5_fail(err, ds->path, "/muscles", "cannot list");
    if (info.nlinks > INT_MAX / 2)
        return msk_h5_error(err, ds->path, "/muscles", "too many muscles (%llu)",
                            (unsigned long long)info.nlinks);
    int count = (int)info.nlinks;
    ds->muscles = calloc(count ? (size_t)count : 1, sizeof *ds->muscles);
    if (!ds->muscles)
        return msk_h5_error(err, ds->path, "/muscles", "out of memory");
    ds->capacity = count;
    for (int i = 0; i < count; i++) {
        ds_muscle *m = &ds->muscles[i];
        m->group = m->inputs = m->outputs = m->model = H5I_INVALID_HID;
        ds->nmuscle++;  /* destroy() owns it from here */
        ssize_t len = H5Lget_name_by_idx(ds->muscles_group, ".", H5_INDEX_NAME,
                                         H5_ITER_INC, (hsize_t)i, NULL, 0, H5P_DEFAULT);
        if (len < 0 || len > 4096)
            return len < 0
                       ? msk_h5_fail(err, ds->path, "/muscles", "cannot list link %d", i)
                       : msk_h5_error(err, ds->path, "/muscles", "link %d: name too long", i);
        m->name = malloc((size_t)len + 1);
        m->object = malloc((size_t)len + sizeof "/muscles/");
        if (!m->name || !m->object)
            return msk_h5_error(err, ds->path, "/muscles", "out of memory");
        if (H5Lget_name_by_idx(ds->muscles_group, ".", H5_INDEX_NAME, H5_ITER_INC,
                               (hsize_t)i, m->name, (size_t)len + 1, H5P_DEFAULT) < 0)
            return msk_h5_fail(err, ds->path, "/muscles", "cannot list link %d", i);
        m->name[len] = '\0';
        snprintf(m->object, (size_t)len + sizeof "/muscles/", "/muscles/%s", m->name);
        if (read_muscle(ds, m, err))
            return MSK_FAIL;
    }
    return MSK_OK;
}

static msk_dataset *open_impl(const char *path, msk_error *err)
{
    if (!path)
        return msk_error_set(err, "(no file): no path given"), NULL;
    /* A missing or unreadable file gets the system's words, not HDF5's. */
    if (msk_h5_probe(path, err))
        return NULL;

    msk_dataset *ds = new_dataset(path, 0);
    if (!ds)
        return msk_h5_error(err, path, NULL, "out of memory"), NULL;
    ds->file = msk_h5_open_readonly(path, err);
    int rc = ds->file < 0 ? MSK_FAIL : MSK_OK;
    if (rc == MSK_OK)
        rc = read_header(ds, err);
    if (rc == MSK_OK)
        rc = read_muscles(ds, err);
    if (rc) {
        destroy(ds, NULL);
        return NULL;
    }
    return ds;
}

static int read_rows_impl(msk_dataset *ds, int muscle, int64_t row0, int64_t nrow,
                          double *inputs, double *outputs, int32_t *model,
                          msk_error *err)
{
    const ds_muscle *m = rows_muscle(ds, muscle, row0, nrow, err);
    if (!m)
        return MSK_FAIL;
    if (nrow == 0)
        return MSK_OK;
    if ((inputs && transfer_rows(ds, m, m->inputs, "inputs", H5T_NATIVE_DOUBLE, row0,
                                 nrow, m->info.nin, inputs, 0, err)) ||
        (outputs && transfer_rows(ds, m, m->outputs, "outputs", H5T_NATIVE_DOUBLE, row0,
                                  nrow, m->info.nout, outputs, 0, err)) ||
        (model && transfer_rows(ds, m, m->model, "model", H5T_NATIVE_INT32, row0, nrow,
                                0, model, 0, err)))
        return MSK_FAIL;
    /* Model indices are checked on every read: callers index factors and
       default lengths with them. */
    if (model && check_model_indices(ds, m, row0, nrow, model, err))
        return MSK_FAIL;
    return MSK_OK;
}

/* ---- public entry points ------------------------------------------------ */

msk_dataset *msk_dataset_create(const char *path, const msk_dataset_header *h,
                                msk_error *err)
{
    msk_h5_quiet q = msk_h5_quiet_begin();
    msk_dataset *ds = create_impl(path, h, err);
    msk_h5_quiet_end(q);
    return ds;
}

int msk_dataset_add_muscle(msk_dataset *ds, const msk_dataset_muscle *mu,
                           msk_error *err)
{
    msk_h5_quiet q = msk_h5_quiet_begin();
    int rc = add_muscle_impl(ds, mu, err);
    msk_h5_quiet_end(q);
    return rc;
}

int msk_dataset_write_rows(msk_dataset *ds, int muscle, int64_t row0,
                           int64_t nrow, const double *inputs,
                           const double *outputs, const int32_t *model,
                           msk_error *err)
{
    msk_h5_quiet q = msk_h5_quiet_begin();
    int rc = write_rows_impl(ds, muscle, row0, nrow, inputs, outputs, model, err);
    msk_h5_quiet_end(q);
    return rc;
}

int msk_dataset_close(msk_dataset *ds, msk_error *err)
{
    if (!ds)
        return MSK_OK;
    msk_h5_quiet q = msk_h5_quiet_begin();
    int rc = destroy(ds, err);
    msk_h5_quiet_end(q);
    return rc;
}

void msk_dataset_quiet_exit(void)
{
    H5dont_atexit();
}

msk_dataset *msk_dataset_open(const char *path, msk_error *err)
{
    msk_h5_quiet q = msk_h5_quiet_begin();
    msk_dataset *ds = open_impl(path, err);
    msk_h5_quiet_end(q);
    return ds;
}

int msk_dataset_nmuscle(const msk_dataset *ds)
{
    return ds ? ds->nmuscle : 0;
}

int msk_dataset_find_muscle(const msk_dataset *ds, const char *name)
{
    if (!ds || !name)
        return -1;
    for (int i = 0; i < ds->nmuscle; i++)
        if (strcmp(ds->muscles[i].name, name) == 0)
            return i;
    return -1;
}

int msk_dataset_nmodel(const msk_dataset *ds)
{
    return ds ? ds->nmodel : 0;
}

uint64_t msk_dataset_seed(const msk_dataset *ds)
{
    return ds ? ds->seed : 0;
}

const char *msk_dataset_attribute(const msk_dataset *ds, const char *name)
{
    if (!ds || !name)
        return NULL;
    for (int i = 0; i < NHEADER; i++)
        if (strcmp(name, header_keys[i]) == 0)
            return ds->header[i];
    return NULL;
}

const msk_dataset_muscle *msk_dataset_muscle_info(const msk_dataset *ds, int i)
{
    if (!ds || i < 0 || i >= ds->nmuscle)
        return NULL;
    return &ds->muscles[i].info;
}

const double *msk_dataset_factors(const msk_dataset *ds, int *ncol,
                                  const char *const **col_names)
{
    if (ncol)
        *ncol = ds ? 3 * ds->ngroup : 0;
    if (col_names)
        *col_names = ds ? (const char *const *)ds->factor_columns : NULL;
    return ds ? ds->factors : NULL;
}

int msk_dataset_read_rows(msk_dataset *ds, int muscle, int64_t row0,
                          int64_t nrow, double *inputs, double *outputs,
                          int32_t *model, msk_error *err)
{
    msk_h5_quiet q = msk_h5_quiet_begin();
    int rc = read_rows_impl(ds, muscle, row0, nrow, inputs, outputs, model, err);
    msk_h5_quiet_end(q);
    return rc;
}

/* ---- the identity of a muscle's samples --------------------------------- */
static void hash_u64(msk_sha256 *h, uint64_t v)
{
    uint8_t b[8];
    for (int i = 0; i < 8; i++) b[i] = (uint8_t)(v >> (8 * i));
    msk_sha256_update(h, b, 8);
}

static void hash_doubles(msk_sha256 *h, const double *v, size_t n)
{
    for (size_t i = 0; i < n; i++) {
        uint64_t u;
        memcpy(&u, &v[i], 8);
        hash_u64(h, u);
    }
}

/* Strings with their terminating NUL, so that names cannot run together. */
static void hash_strings(msk_sha256 *h, size_t n, const char *const *s)
{
    hash_u64(h, n);
    for (size_t i = 0; i < n; i++) msk_sha256_update(h, s[i], strlen(s[i]) + 1);
}

int msk_dataset_samples_sha256(msk_dataset *ds, int muscle, char hex[65], msk_error *err)
{
    const ds_muscle *m = rows_muscle(ds, muscle, 0, 0, err);
    if (!m) return MSK_FAIL;
    const msk_dataset_muscle *mu = &m->info;
    msk_sha256 h;
    msk_sha256_init(&h);
    msk_sha256_update(&h, "morphosim-samples-1", 20);
    hash_u64(&h, (uint64_t)ds->nmodel);
    hash_strings(&h, 1, &mu->name);
    hash_strings(&h, (size_t)mu->nin, mu->in_names);
    hash_strings(&h, (size_t)mu->nin, mu->in_units);
    hash_strings(&h, (size_t)mu->nout, mu->out_names);
    hash_doubles(&h, mu->domain_lo, (size_t)mu->nin);
    hash_doubles(&h, mu->domain_hi, (size_t)mu->nin);
    hash_u64(&h, (uint64_t)mu->nsample);
    enum { BLOCK = 8192 };
    double *in = malloc(sizeof *in * BLOCK * (size_t)mu->nin);
    double *out = malloc(sizeof *out * BLOCK * (size_t)mu->nout);
    int32_t *model = malloc(sizeof *model * BLOCK);
    int rc = in && out && model ? MSK_OK : msk_h5_error(err, ds->path, m->object, "out of memory");
    for (int64_t r = 0; rc == MSK_OK && r < mu->nsample; r += BLOCK) {
        int64_t n = mu->nsample - r < BLOCK ? mu->nsample - r : BLOCK;
        rc = msk_dataset_read_rows(ds, muscle, r, n, in, out, model, err);
        if (rc) break;
        hash_doubles(&h, in, (size_t)n * (size_t)mu->nin);
        hash_doubles(&h, out, (size_t)n * (size_t)mu->nout);
        for (int64_t i = 0; i < n; i++) hash_u64(&h, (uint64_t)(uint32_t)model[i]);
    }
    free(in);
    free(out);
    free(model);
    if (rc == MSK_OK) msk_sha256_final(&h, hex);
    return rc;
}

void msk_dataset_close_read(msk_dataset *ds)
{
    if (!ds)
        return;
    msk_h5_quiet q = msk_h5_quiet_begin();
    destroy(ds, NULL);
    msk_h5_quiet_end(q);
}
