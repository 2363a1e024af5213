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
 * The writer reserves disk blocks before it makes objects (see "disk space"),
 * so a full disk is reported when the file is created or a muscle is added,
 * and a file can always be closed. The reader checks every call and every
 * shape before it trusts a number, so a damaged or foreign file is refused
 * rather than crashing the caller (within what HDF5 1.10 itself survives:
 * its metadata checksums catch most damage; raw data have no checksums). */
#define _POSIX_C_SOURCE 200809L  /* posix_fallocate, ftruncate */
#include "msk/dataset.h"

#include <hdf5.h>

#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

/* Header strings, in the order they are written. */
static const char *const header_keys[] = {"program_version", "model_file",
                                          "model_sha256", "plan"};
enum { NHEADER = sizeof header_keys / sizeof header_keys[0] };

/* Largest fixed-length string element the reader accepts; a bigger size in a
 * file is damage, not data (a plan is a few kilobytes). */
#define MAX_STRING_SIZE ((size_t)1 << 24)

typedef struct ds_muscle {
    msk_dataset_muscle info;  /* points into the fields below */
    char *name;
    char *object;             /* "/muscles/<name>", for messages */
    char **in_names, **in_units, **out_names;
    double *default_length;
    hid_t group, inputs, outputs, model;
} ds_muscle;

struct msk_dataset {
    char *path;
    int writable;
    int failed;                    /* a write failed: the file is incomplete */
    int fd;                        /* writing: the file's descriptor, -1 if unknown */
    uint64_t reserved;             /* writing: bytes [0, reserved) have disk blocks */
    hid_t file, muscles_group;
    hid_t gcpl, dcpl;              /* creation lists, writing only */
    char *header[NHEADER];         /* NULL when absent */
    uint64_t seed;
    int nmodel, ngroup, nbody;
    char **group_names, **body_names, **factor_columns;
    int *body_group;
    double *factors;               /* nmodel x 3 ngroup */
    int nmuscle, capacity;
    ds_muscle *muscles;
};

/* ---- errors ------------------------------------------------------------- */

typedef struct quiet_state {
    H5E_auto2_t func;
    void *data;
} quiet_state;

/* Silences HDF5's own printing for one public call; restored by quiet_end so
 * other users of HDF5 in the process keep their setting. */
static quiet_state quiet_begin(void)
{
    quiet_state q = {NULL, NULL};
    if (H5Eget_auto2(H5E_DEFAULT, &q.func, &q.data) < 0)
        q.func = NULL;
    H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
    return q;
}

static void quiet_end(quiet_state q)
{
    H5Eset_auto2(H5E_DEFAULT, q.func, q.data);
}

typedef struct h5_message {
    char text[512];
} h5_message;

/* The innermost entry is where HDF5 detected the problem; its description is
 * the most specific. System errors are reduced to "<what>: <strerror>" because
 * the full text carries timestamps, descriptors and buffer addresses. */
static herr_t innermost_error(unsigned n, const H5E_error2_t *e, void *data)
{
    h5_message *m = data;
    if (n != 0 || !e->desc)
        return 0;
    const char *desc = e->desc;
    const char *sys = strstr(desc, "error message = '");
    const char *colon = strchr(desc, ':');
    if (sys && colon && colon < sys) {
        sys += strlen("error message = '");
        const char *end = strchr(sys, '\'');
        int nsys = end ? (int)(end - sys) : (int)strlen(sys);
        snprintf(m->text, sizeof m->text, "%.*s: %.*s", (int)(colon - desc), desc,
                 nsys, sys);
    } else {
        snprintf(m->text, sizeof m->text, "%s", desc);
    }
    return 0;
}

/* "<path>: <object>: <message>[: <HDF5 message>]"; object may be NULL. */
static int vfail(msk_error *err, int with_hdf5, const char *path,
                 const char *object, const char *fmt, va_list ap)
{
    h5_message h5 = {""};
    if (with_hdf5)  /* first: any further HDF5 call would clear the stack */
        H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, innermost_error, &h5);
    char what[640];
    vsnprintf(what, sizeof what, fmt, ap);
    msk_error_set(err, "%s: %s%s%s%s%s", path ? path : "(no file)",
                  object ? object : "", object ? ": " : "", what,
                  h5.text[0] ? ": " : "", h5.text);
    /* One line, whatever names a damaged file holds. */
    for (char *c = err ? err->message : NULL; c && *c; c++)
        if ((unsigned char)*c < 0x20 || *c == 0x7f)
            *c = ' ';
    return MSK_FAIL;
}

/* A failed HDF5 call: appends HDF5's own innermost message. */
__attribute__((format(printf, 4, 5)))
static int h5_fail(msk_error *err, const char *path, const char *object,
                   const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    int rc = vfail(err, 1, path, object, fmt, ap);
    va_end(ap);
    return rc;
}

/* A problem found by this module (wrong shape, bad argument). */
__attribute__((format(printf, 4, 5)))
static int ds_fail(msk_error *err, const char *path, const char *object,
                   const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    int rc = vfail(err, 0, path, object, fmt, ap);
    va_end(ap);
    return rc;
}

/* ---- small utilities ---------------------------------------------------- */

static char *dup_string(const char *s)
{
    size_t n = strlen(s) + 1;
    char *p = malloc(n);
    if (p)
        memcpy(p, s, n);
    return p;
}

/* A list of n strings in one allocation: the pointer array, then `chars`
 * bytes for the text. One free() releases it. */
static char **strlist_alloc(size_t n, size_t chars)
{
    if (n > (SIZE_MAX - chars) / sizeof(char *))
        return NULL;
    size_t bytes = n * sizeof(char *) + chars;
    return malloc(bytes ? bytes : 1);
}

static char **strlist_copy(size_t n, const char *const *s)
{
    size_t chars = 0;
    for (size_t i = 0; i < n; i++)
        chars += strlen(s[i]) + 1;
    char **list = strlist_alloc(n, chars);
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

static void close_object(hid_t *id)
{
    if (*id >= 0)
        H5Oclose(*id);
    *id = H5I_INVALID_HID;
}

static void close_attribute(hid_t *id)
{
    if (*id >= 0)
        H5Aclose(*id);
    *id = H5I_INVALID_HID;
}

static void close_space(hid_t *id)
{
    if (*id >= 0)
        H5Sclose(*id);
    *id = H5I_INVALID_HID;
}

static void close_type(hid_t *id)
{
    if (*id >= 0)
        H5Tclose(*id);
    *id = H5I_INVALID_HID;
}

static void close_plist(hid_t *id)
{
    if (*id >= 0)
        H5Pclose(*id);
    *id = H5I_INVALID_HID;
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

/* Fixed-length, NUL-padded string type of `size` bytes (at least 1). */
static hid_t string_type(size_t size, H5T_cset_t cset, H5T_str_t pad)
{
    hid_t t = H5Tcopy(H5T_C_S1);
    if (t < 0)
        return H5I_INVALID_HID;
    if (H5Tset_size(t, size ? size : 1) < 0 || H5Tset_strpad(t, pad) < 0 ||
        H5Tset_cset(t, cset) < 0) {
        H5Tclose(t);
        return H5I_INVALID_HID;
    }
    return t;
}

/* ---- one dataset or attribute, whichever -------------------------------- */

/* Attributes and datasets are read and written the same way; this pairs an
 * id with its kind so the string and number helpers serve both. */
typedef struct h5_item {
    hid_t id;
    int is_attribute;
} h5_item;

static hid_t item_type(h5_item it)
{
    return it.is_attribute ? H5Aget_type(it.id) : H5Dget_type(it.id);
}

static hid_t item_space(h5_item it)
{
    return it.is_attribute ? H5Aget_space(it.id) : H5Dget_space(it.id);
}

static herr_t item_read(h5_item it, hid_t memtype, void *buf)
{
    return it.is_attribute ? H5Aread(it.id, memtype, buf)
                           : H5Dread(it.id, memtype, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf);
}

static herr_t item_write(h5_item it, hid_t memtype, const void *buf)
{
    return it.is_attribute ? H5Awrite(it.id, memtype, buf)
                           : H5Dwrite(it.id, memtype, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf);
}

static void item_close(h5_item *it)
{
    if (it->is_attribute)
        close_attribute(&it->id);
    else
        close_object(&it->id);
}

/* Describes an item in messages: "/a/b" for a dataset, "/a/b attribute 'c'"
 * for an attribute of /a/b. */
static const char *item_label(char *buf, size_t size, const char *object,
                              const char *name, int is_attribute)
{
    if (is_attribute)
        snprintf(buf, size, "%s attribute '%s'", object, name);
    else if (strcmp(object, "/") == 0)
        snprintf(buf, size, "/%s", name);
    else
        snprintf(buf, size, "%s/%s", object, name);
    return buf;
}

/* ---- writing helpers ---------------------------------------------------- */

/* Creates attribute or dataset `name` of loc with the given file type and
 * shape (rank 0: scalar) and writes buf, which holds the whole content in
 * memtype. */
static int write_item(msk_dataset *ds, hid_t loc, const char *object,
                      const char *name, int is_attribute, hid_t filetype,
                      hid_t memtype, int rank, const hsize_t *dims,
                      const void *buf, msk_error *err)
{
    char label[512];
    item_label(label, sizeof label, object, name, is_attribute);
    hid_t space = rank ? H5Screate_simple(rank, dims, NULL) : H5Screate(H5S_SCALAR);
    if (space < 0)
        return h5_fail(err, ds->path, label, "cannot create the dataspace");
    h5_item it = {H5I_INVALID_HID, is_attribute};
    it.id = is_attribute
                ? H5Acreate2(loc, name, filetype, space, H5P_DEFAULT, H5P_DEFAULT)
                : H5Dcreate2(loc, name, filetype, space, H5P_DEFAULT, ds->dcpl,
                             H5P_DEFAULT);
    int rc = MSK_OK;
    if (it.id < 0)
        rc = h5_fail(err, ds->path, label, "cannot create");
    else if (item_write(it, memtype, buf) < 0)
        rc = h5_fail(err, ds->path, label, "cannot write");
    item_close(&it);
    close_space(&space);
    return rc;
}

/* n strings (n == 0 with scalar: one string s[0] as a scalar) as one
 * fixed-length NUL-padded string item, sized to the longest. */
static int write_strings(msk_dataset *ds, hid_t loc, const char *object,
                         const char *name, int is_attribute, int scalar,
                         size_t n, const char *const *s, msk_error *err)
{
    size_t count = scalar ? 1 : n, width = 1;
    for (size_t i = 0; i < count; i++) {
        size_t len = strlen(s[i]);
        if (len > width)
            width = len;
    }
    if (count && width > SIZE_MAX / count)
        return ds_fail(err, ds->path, object, "'%s': strings too long", name);
    /* calloc: the padding after each string is part of the file's bytes. */
    char *buf = calloc(count ? count * width : 1, 1);
    if (!buf)
        return ds_fail(err, ds->path, object, "'%s': out of memory", name);
    for (size_t i = 0; i < count; i++)
        memcpy(buf + i * width, s[i], strlen(s[i]));
    int rc = MSK_FAIL;
    hid_t type = string_type(width, H5T_CSET_ASCII, H5T_STR_NULLPAD);
    if (type < 0) {
        h5_fail(err, ds->path, object, "'%s': cannot make a string type", name);
    } else {
        hsize_t dims[1] = {count};
        rc = write_item(ds, loc, object, name, is_attribute, type, type,
                        scalar ? 0 : 1, dims, buf, err);
    }
    close_type(&type);
    free(buf);
    return rc;
}

static int write_string_attribute(msk_dataset *ds, hid_t loc, const char *object,
                                  const char *name, const char *value,
                                  msk_error *err)
{
    return write_strings(ds, loc, object, name, 1, 1, 1, &value, err);
}

static int write_string_array_attribute(msk_dataset *ds, hid_t loc,
                                        const char *object, const char *name,
                                        size_t n, const char *const *s,
                                        msk_error *err)
{
    return write_strings(ds, loc, object, name, 1, 0, n, s, err);
}

static int write_string_dataset(msk_dataset *ds, hid_t loc, const char *object,
                                const char *name, size_t n,
                                const char *const *s, msk_error *err)
{
    return write_strings(ds, loc, object, name, 0, 0, n, s, err);
}

/* `columns` and `units` attributes of a table; units NULL: `unit` for all. */
static int write_columns(msk_dataset *ds, hid_t loc, const char *object,
                         size_t n, const char *const *names,
                         const char *const *units, const char *unit,
                         msk_error *err)
{
    if (write_string_array_attribute(ds, loc, object, "columns", n, names, err))
        return MSK_FAIL;
    if (units)
        return write_string_array_attribute(ds, loc, object, "units", n, units, err);
    const char **same = malloc((n ? n : 1) * sizeof *same);
    if (!same)
        return ds_fail(err, ds->path, object, "out of memory");
    for (size_t i = 0; i < n; i++)
        same[i] = unit;
    int rc = write_string_array_attribute(ds, loc, object, "units", n, same, err);
    free(same);
    return rc;
}

static int write_scalar_attribute(msk_dataset *ds, hid_t loc, const char *object,
                                  const char *name, hid_t filetype,
                                  hid_t memtype, const void *value,
                                  msk_error *err)
{
    return write_item(ds, loc, object, name, 1, filetype, memtype, 0, NULL,
                      value, err);
}

/* A dataset of the given shape, allocated now, written later in blocks. */
static hid_t create_dataset(msk_dataset *ds, hid_t loc, const char *object,
                            const char *name, hid_t filetype, int rank,
                            const hsize_t *dims, msk_error *err)
{
    char label[512];
    item_label(label, sizeof label, object, name, 0);
    hid_t space = H5Screate_simple(rank, dims, NULL);
    if (space < 0) {
        h5_fail(err, ds->path, label, "cannot create the dataspace");
        return H5I_INVALID_HID;
    }
    hid_t d = H5Dcreate2(loc, name, filetype, space, H5P_DEFAULT, ds->dcpl,
                         H5P_DEFAULT);
    if (d < 0)
        h5_fail(err, ds->path, label, "cannot create");
    close_space(&space);
    return d;
}

/* ---- reading helpers ---------------------------------------------------- */

/* Opens child `name` of loc (a group or dataset) after checking that it exists
 * as a hard link: external or soft links would lead out of the file. */
static hid_t open_child(msk_dataset *ds, hid_t loc, const char *object,
                        const char *name, int is_group, msk_error *err)
{
    char label[512];
    item_label(label, sizeof label, object, name, 0);
    htri_t exists = H5Lexists(loc, name, H5P_DEFAULT);
    if (exists < 0) {
        h5_fail(err, ds->path, label, "cannot look up");
        return H5I_INVALID_HID;
    }
    if (!exists) {
        ds_fail(err, ds->path, label, "missing %s", is_group ? "group" : "dataset");
        return H5I_INVALID_HID;
    }
    H5L_info_t info;
    if (H5Lget_info(loc, name, &info, H5P_DEFAULT) < 0) {
        h5_fail(err, ds->path, label, "cannot look up");
        return H5I_INVALID_HID;
    }
    if (info.type != H5L_TYPE_HARD) {
        ds_fail(err, ds->path, label, "is a soft or external link, expected a %s",
                is_group ? "group" : "dataset");
        return H5I_INVALID_HID;
    }
    hid_t id = is_group ? H5Gopen2(loc, name, H5P_DEFAULT)
                        : H5Dopen2(loc, name, H5P_DEFAULT);
    if (id < 0)
        h5_fail(err, ds->path, label, "cannot open as a %s",
                is_group ? "group" : "dataset");
    return id;
}

static h5_item open_attribute(msk_dataset *ds, hid_t loc, const char *object,
                              const char *name, msk_error *err)
{
    char label[512];
    item_label(label, sizeof label, object, name, 1);
    h5_item it = {H5I_INVALID_HID, 1};
    htri_t exists = H5Aexists(loc, name);
    if (exists < 0)
        h5_fail(err, ds->path, label, "cannot look up");
    else if (!exists)
        ds_fail(err, ds->path, object, "missing attribute '%s'", name);
    else if ((it.id = H5Aopen(loc, name, H5P_DEFAULT)) < 0)
        h5_fail(err, ds->path, label, "cannot open");
    return it;
}

/* Type class and shape of an item: rank must be `rank` (a scalar counts as
 * rank 1 with one element when rank is 1); dims[0..rank) receive the extents. */
static int item_shape(msk_dataset *ds, h5_item it, const char *label,
                      H5T_class_t expected, int rank, hsize_t *dims,
                      msk_error *err)
{
    static const char *const class_names[] = {
        [H5T_INTEGER] = "integers", [H5T_FLOAT] = "floating-point numbers",
        [H5T_STRING] = "strings"};
    int rc = MSK_FAIL;
    hid_t type = item_type(it), space = H5I_INVALID_HID;
    if (type < 0) {
        h5_fail(err, ds->path, label, "cannot read the datatype");
        goto done;
    }
    H5T_class_t cls = H5Tget_class(type);
    if (cls != expected) {
        ds_fail(err, ds->path, label, "expected %s", class_names[expected]);
        goto done;
    }
    if ((space = item_space(it)) < 0) {
        h5_fail(err, ds->path, label, "cannot read the dataspace");
        goto done;
    }
    int found = H5Sget_simple_extent_ndims(space);
    if (found < 0) {
        h5_fail(err, ds->path, label, "cannot read the dataspace");
        goto done;
    }
    if (found == 0 && rank == 1 && H5Sget_simple_extent_type(space) == H5S_SCALAR) {
        dims[0] = 1;
    } else if (found != rank) {
        ds_fail(err, ds->path, label, "expected %d dimension%s, found %d", rank,
                rank == 1 ? "" : "s", found);
        goto done;
    } else if (rank > 0) {
        if (H5Sget_simple_extent_dims(space, dims, NULL) < 0) {
            h5_fail(err, ds->path, label, "cannot read the dataspace");
            goto done;
        }
    }
    rc = MSK_OK;
done:
    close_space(&space);
    close_type(&type);
    return rc;
}

/* Reads a string item (fixed- or variable-length) into a strlist of *n
 * strings. A scalar is one string. */
static int read_strings(msk_dataset *ds, h5_item it, const char *label,
                        size_t *n, char ***out, msk_error *err)
{
    hsize_t dims[1];
    if (item_shape(ds, it, label, H5T_STRING, 1, dims, err))
        return MSK_FAIL;
    if (dims[0] > SIZE_MAX / sizeof(char *) / 2)
        return ds_fail(err, ds->path, label, "too many strings");
    size_t count = (size_t)dims[0];

    int rc = MSK_FAIL;
    char **list = NULL, **vlen = NULL;
    hid_t type = item_type(it), memtype = H5I_INVALID_HID, space = H5I_INVALID_HID;
    if (type < 0) {
        h5_fail(err, ds->path, label, "cannot read the datatype");
        goto done;
    }
    H5T_cset_t cset = H5Tget_cset(type);
    htri_t is_vlen = H5Tis_variable_str(type);
    if (cset < 0 || is_vlen < 0) {
        h5_fail(err, ds->path, label, "cannot read the string type");
        goto done;
    }
    if (is_vlen) {
        /* Written by other tools (h5py's default): copied, then reclaimed. */
        if ((memtype = H5Tcopy(H5T_C_S1)) < 0 ||
            H5Tset_size(memtype, H5T_VARIABLE) < 0 || H5Tset_cset(memtype, cset) < 0 ||
            (space = item_space(it)) < 0) {
            h5_fail(err, ds->path, label, "cannot make a string type");
            goto done;
        }
        vlen = calloc(count ? count : 1, sizeof *vlen);
        if (!vlen) {
            ds_fail(err, ds->path, label, "out of memory");
            goto done;
        }
        if (item_read(it, memtype, vlen) < 0) {
            h5_fail(err, ds->path, label, "cannot read");
            H5Dvlen_reclaim(memtype, space, H5P_DEFAULT, vlen);
            goto done;
        }
        size_t chars = 0;
        for (size_t i = 0; i < count; i++)
            chars += (vlen[i] ? strlen(vlen[i]) : 0) + 1;
        if (!(list = strlist_alloc(count, chars))) {
            ds_fail(err, ds->path, label, "out of memory");
        } else {
            char *p = (char *)(list + count);
            for (size_t i = 0; i < count; i++) {
                const char *s = vlen[i] ? vlen[i] : "";
                size_t len = strlen(s) + 1;
                memcpy(p, s, len);
                list[i] = p;
                p += len;
            }
            rc = MSK_OK;
        }
        H5Dvlen_reclaim(memtype, space, H5P_DEFAULT, vlen);
    } else {
        size_t size = H5Tget_size(type);
        if (size == 0 || size > MAX_STRING_SIZE ||
            (count && size + 1 > SIZE_MAX / 2 / count)) {
            ds_fail(err, ds->path, label, "implausible string size %zu", size);
            goto done;
        }
        /* One byte more than the file's size, NUL-terminated: HDF5 converts
           any padding to a C string. */
        if ((memtype = string_type(size + 1, cset, H5T_STR_NULLTERM)) < 0) {
            h5_fail(err, ds->path, label, "cannot make a string type");
            goto done;
        }
        if (!(list = strlist_alloc(count, count * (size + 1)))) {
            ds_fail(err, ds->path, label, "out of memory");
            goto done;
        }
        char *chars = (char *)(list + count);
        if (count && item_read(it, memtype, chars) < 0) {
            h5_fail(err, ds->path, label, "cannot read");
            goto done;
        }
        for (size_t i = 0; i < count; i++) {
            list[i] = chars + i * (size + 1);
            list[i][size] = '\0';
        }
        rc = MSK_OK;
    }
done:
    free(vlen);
    close_space(&space);
    close_type(&memtype);
    close_type(&type);
    if (rc) {
        free(list);
        return MSK_FAIL;
    }
    *n = count;
    *out = list;
    return MSK_OK;
}

/* Attribute `name` of loc as exactly `expected` strings (a single string when
 * scalar is set). */
static int read_string_attribute(msk_dataset *ds, hid_t loc, const char *object,
                                 const char *name, int scalar, size_t expected,
                                 char ***out, msk_error *err)
{
    char label[512];
    item_label(label, sizeof label, object, name, 1);
    h5_item it = open_attribute(ds, loc, object, name, err);
    if (it.id < 0)
        return MSK_FAIL;
    size_t n = 0;
    char **list = NULL;
    int rc = read_strings(ds, it, label, &n, &list, err);
    item_close(&it);
    if (rc)
        return MSK_FAIL;
    if (scalar ? n != 1 : n != expected) {
        free(list);
        if (scalar)
            return ds_fail(err, ds->path, label, "expected one string, found %zu", n);
        return ds_fail(err, ds->path, label, "expected %zu strings, found %zu",
                       expected, n);
    }
    *out = list;
    return MSK_OK;
}

/* A header string: *out NULL when the attribute is absent. */
static int read_optional_string(msk_dataset *ds, const char *name, char **out,
                                msk_error *err)
{
    *out = NULL;
    htri_t exists = H5Aexists(ds->file, name);
    if (exists < 0)
        return h5_fail(err, ds->path, "/", "cannot look up attribute '%s'", name);
    if (!exists)
        return MSK_OK;
    char **list = NULL;
    if (read_string_attribute(ds, ds->file, "/", name, 1, 1, &list, err))
        return MSK_FAIL;
    *out = dup_string(list[0]);
    free(list);
    if (!*out)
        return ds_fail(err, ds->path, "/", "out of memory");
    return MSK_OK;
}

/* A scalar integer attribute, converted to memtype (int64 or uint64). */
static int read_integer_attribute(msk_dataset *ds, hid_t loc, const char *object,
                                  const char *name, hid_t memtype, void *out,
                                  msk_error *err)
{
    char label[512];
    item_label(label, sizeof label, object, name, 1);
    h5_item it = open_attribute(ds, loc, object, name, err);
    if (it.id < 0)
        return MSK_FAIL;
    hsize_t dims[1];
    int rc = item_shape(ds, it, label, H5T_INTEGER, 1, dims, err);
    if (rc == MSK_OK && dims[0] != 1)
        rc = ds_fail(err, ds->path, label, "expected one value, found %llu",
                     (unsigned long long)dims[0]);
    if (rc == MSK_OK && item_read(it, memtype, out) < 0)
        rc = h5_fail(err, ds->path, label, "cannot read");
    item_close(&it);
    return rc;
}

/* Opens dataset `name` of loc and checks its class and rank; dims receive
 * the extents. */
static hid_t open_array(msk_dataset *ds, hid_t loc, const char *object,
                        const char *name, H5T_class_t cls, int rank,
                        hsize_t *dims, msk_error *err)
{
    char label[512];
    item_label(label, sizeof label, object, name, 0);
    h5_item it = {open_child(ds, loc, object, name, 0, err), 0};
    if (it.id < 0)
        return H5I_INVALID_HID;
    if (item_shape(ds, it, label, cls, rank, dims, err)) {
        item_close(&it);
        return H5I_INVALID_HID;
    }
    return it.id;
}

/* Reads a whole small dataset (already shape-checked) in memtype. */
static int read_whole(msk_dataset *ds, hid_t dset, const char *label,
                      hid_t memtype, void *buf, msk_error *err)
{
    h5_item it = {dset, 0};
    if (item_read(it, memtype, buf) < 0)
        return h5_fail(err, ds->path, label, "cannot read");
    return MSK_OK;
}

static int expect_extent(msk_dataset *ds, const char *label, const char *what,
                         hsize_t found, hsize_t expected, msk_error *err)
{
    if (found == expected)
        return MSK_OK;
    return ds_fail(err, ds->path, label, "expected %llu %s, found %llu",
                   (unsigned long long)expected, what, (unsigned long long)found);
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
    item_label(label, sizeof label, m->object, name, 0);
    int rank = ncol ? 2 : 1;
    hsize_t start[2] = {(hsize_t)row0, 0}, count[2] = {(hsize_t)nrow, (hsize_t)ncol};
    hid_t file_space = H5Dget_space(dset), mem_space = H5I_INVALID_HID;
    int rc = MSK_FAIL;
    if (file_space < 0 ||
        H5Sselect_hyperslab(file_space, H5S_SELECT_SET, start, NULL, count, NULL) < 0 ||
        (mem_space = H5Screate_simple(rank, count, NULL)) < 0) {
        h5_fail(err, ds->path, label, "cannot select rows %lld..%lld",
                (long long)row0, (long long)(row0 + nrow - 1));
    } else if ((write ? H5Dwrite(dset, memtype, mem_space, file_space, H5P_DEFAULT, buf)
                      : H5Dread(dset, memtype, mem_space, file_space, H5P_DEFAULT, buf)) < 0) {
        h5_fail(err, ds->path, label, "cannot %s rows %lld..%lld",
                write ? "write" : "read", (long long)row0,
                (long long)(row0 + nrow - 1));
    } else {
        rc = MSK_OK;
    }
    close_space(&mem_space);
    close_space(&file_space);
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
        ds_fail(err, ds->path, "/muscles", "no muscle %d (the file has %d)", muscle,
                ds->nmuscle);
        return NULL;
    }
    const ds_muscle *m = &ds->muscles[muscle];
    if (row0 < 0 || nrow < 0 || row0 > m->info.nsample - nrow) {
        ds_fail(err, ds->path, m->object,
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
            return ds_fail(err, ds->path, m->object,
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
    return ds_fail(err, ds->path, m->object, "%s: row %lld column '%s' is not finite",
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
        return h5_fail(err, ds->path, object, "cannot read the allocated size");
    if (extra > (uint64_t)INT64_MAX - (uint64_t)eoa)
        return ds_fail(err, ds->path, object, "file too large");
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
    return ds_fail(err, ds->path, object, "cannot reserve %llu bytes of disk space: %s",
                   (unsigned long long)(target - ds->reserved), strerror(e));
}

/* After making objects: blocks for all of them (the estimate may have been
 * short), then the metadata written out so none waits in the cache. */
static int settle(msk_dataset *ds, const char *object, msk_error *err)
{
    if (reserve(ds, object, 0, err))
        return MSK_FAIL;
    if (H5Fflush(ds->file, H5F_SCOPE_LOCAL) < 0)
        return h5_fail(err, ds->path, object, "cannot write the metadata");
    return MSK_OK;
}

/* Creates (truncates) path and tries to reserve `bytes` in it before HDF5
 * sees it: a file that cannot be made, or a full disk, is reported with the
 * system's words, and HDF5 never starts a file it cannot write (a failed
 * H5Fcreate leaks inside HDF5 1.10 and garbles its exit). H5Fcreate then
 * truncates it again and the reservation is repeated on the real file. */
static int probe_create(const char *path, uint64_t bytes, msk_error *err)
{
    int fd = open(path, O_WRONLY | O_CREAT | O_TRUNC, 0666);
    if (fd < 0)
        return msk_error_set(err, "%s: cannot create: %s", path, strerror(errno));
    struct stat st;
    if (fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
        close(fd);
        return msk_error_set(err, "%s: cannot create: not a regular file", path);
    }
    int e = posix_fallocate(fd, 0, (off_t)bytes);
    close(fd);
    if (e == ENOSPC || e == EFBIG || e == EIO
#ifdef EDQUOT
        || e == EDQUOT
#endif
    )
        return msk_error_set(err, "%s: cannot reserve %llu bytes of disk space: %s", path,
                             (unsigned long long)bytes, strerror(e));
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
            rc = h5_fail(err, path, NULL, "cannot complete the file (flush failed)");
        else if (H5Fget_eoa(ds->file, &eoa) < 0)
            eoa = HADDR_UNDEF;
    }
    for (int i = 0; i < ds->nmuscle; i++) {
        ds_muscle *m = &ds->muscles[i];
        hid_t *ids[] = {&m->inputs, &m->outputs, &m->model, &m->group};
        for (size_t k = 0; k < sizeof ids / sizeof ids[0]; k++) {
            if (*ids[k] >= 0 && H5Oclose(*ids[k]) < 0 && rc == MSK_OK)
                rc = h5_fail(err, path, m->object, "cannot close");
            *ids[k] = H5I_INVALID_HID;
        }
        free_muscle(m);
    }
    if (ds->muscles_group >= 0 && H5Gclose(ds->muscles_group) < 0 && rc == MSK_OK)
        rc = h5_fail(err, path, "/muscles", "cannot close");
    close_plist(&ds->gcpl);
    close_plist(&ds->dcpl);
    /* Reserved blocks past the end are given back: the bytes of the file do
       not depend on the reservation. */
    if (ds->fd >= 0 && eoa != HADDR_UNDEF && ftruncate(ds->fd, (off_t)eoa) != 0 &&
        rc == MSK_OK)
        rc = ds_fail(err, path, NULL, "cannot trim the file: %s", strerror(errno));
    if (ds->file >= 0 && H5Fclose(ds->file) < 0 && rc == MSK_OK)
        rc = h5_fail(err, path, NULL, "cannot complete the file (close failed)");
    if (ds->writable && ds->failed && rc == MSK_OK)
        rc = ds_fail(err, path, NULL, "incomplete: an earlier write failed");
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
    ds->writable = writable;
    ds->fd = -1;
    ds->file = ds->muscles_group = ds->gcpl = ds->dcpl = H5I_INVALID_HID;
    return ds;
}

/* "<group>.x|y|z" for every group. */
static int make_factor_columns(msk_dataset *ds, msk_error *err)
{
    static const char axes[3] = {'x', 'y', 'z'};
    size_t chars = 0;
    for (int g = 0; g < ds->ngroup; g++)
        chars += 3 * (strlen(ds->group_names[g]) + 3);
    ds->factor_columns = strlist_alloc(3 * (size_t)ds->ngroup, chars);
    if (!ds->factor_columns)
        return ds_fail(err, ds->path, "/factors", "out of memory");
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
        return ds_fail(err, path, object, "no %s given", what);
    for (int i = 0; i < n; i++)
        if (!names[i])
            return ds_fail(err, path, object, "%s %d is NULL", what, i);
    return MSK_OK;
}

static int check_header(const char *path, const msk_dataset_header *h,
                        msk_error *err)
{
    if (!h)
        return ds_fail(err, path, NULL, "no header given");
    if (h->nmodel < 1)
        return ds_fail(err, path, "/", "nmodel %d: at least one model needed", h->nmodel);
    if (h->ngroup < 0 || h->ngroup > INT_MAX / 3)
        return ds_fail(err, path, "/groups", "invalid group count %d", h->ngroup);
    if (h->nbody < 0)
        return ds_fail(err, path, "/bodies", "invalid body count %d", h->nbody);
    if (check_names(path, "/groups", "group name", h->ngroup, h->group_names, err) ||
        check_names(path, "/bodies", "body name", h->nbody, h->body_names, err))
        return MSK_FAIL;
    if (h->nbody > 0 && !h->body_group)
        return ds_fail(err, path, "/body_group", "no body groups given");
    for (int b = 0; b < h->nbody; b++)
        if (h->body_group[b] < -1 || h->body_group[b] >= h->ngroup)
            return ds_fail(err, path, "/body_group",
                           "body '%s': group %d outside -1..%d", h->body_names[b],
                           h->body_group[b], h->ngroup - 1);
    size_t nfactor = (size_t)h->nmodel * 3 * (size_t)h->ngroup, bad;
    if (nfactor && !h->factors)
        return ds_fail(err, path, "/factors", "no factors given");
    if (nfactor && !all_finite(h->factors, nfactor, &bad))
        return ds_fail(err, path, "/factors", "model %zu column %zu is not finite",
                       bad / (3 * (size_t)h->ngroup), bad % (3 * (size_t)h->ngroup));
    return MSK_OK;
}

static int copy_header(msk_dataset *ds, const msk_dataset_header *h, msk_error *err)
{
    const char *values[NHEADER] = {h->program_version, h->model_file,
                                   h->model_sha256, h->plan};
    for (int i = 0; i < NHEADER; i++)
        if (values[i] && !(ds->header[i] = dup_string(values[i])))
            return ds_fail(err, ds->path, NULL, "out of memory");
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
        return ds_fail(err, ds->path, NULL, "out of memory");
    if (h->nbody)
        memcpy(ds->body_group, h->body_group, (size_t)h->nbody * sizeof(int));
    if (nfactor)
        memcpy(ds->factors, h->factors, nfactor * sizeof(double));
    return make_factor_columns(ds, err);
}

/* HDF5 locks files it opens; where the filesystem has no locks (some network
 * filesystems) that would refuse every file, so missing locks are ignored. */
static herr_t tolerate_missing_locks(hid_t fapl)
{
#if H5_VERSION_GE(1, 10, 7)
    return H5Pset_file_locking(fapl, 1, 1);
#else
    (void)fapl;
    return 0;
#endif
}

/* Property lists that make the bytes a function of the content alone. No
 * sieve buffer: row blocks go straight to the file, so a failing write is
 * reported by the write_rows that made it and no data wait for the close
 * (a dataset whose buffered data cannot be flushed cannot be closed). */
static int make_plists(msk_dataset *ds, hid_t *fcpl, hid_t *fapl, msk_error *err)
{
    if ((*fcpl = H5Pcreate(H5P_FILE_CREATE)) < 0 ||
        H5Pset_obj_track_times(*fcpl, 0) < 0 ||   /* the root group */
        (*fapl = H5Pcreate(H5P_FILE_ACCESS)) < 0 ||
        H5Pset_libver_bounds(*fapl, H5F_LIBVER_V18, H5F_LIBVER_V18) < 0 ||
        H5Pset_fclose_degree(*fapl, H5F_CLOSE_STRONG) < 0 ||
        H5Pset_sieve_buf_size(*fapl, 0) < 0 || tolerate_missing_locks(*fapl) < 0 ||
        (ds->gcpl = H5Pcreate(H5P_GROUP_CREATE)) < 0 ||
        H5Pset_obj_track_times(ds->gcpl, 0) < 0 ||
        (ds->dcpl = H5Pcreate(H5P_DATASET_CREATE)) < 0 ||
        H5Pset_obj_track_times(ds->dcpl, 0) < 0 ||
        H5Pset_layout(ds->dcpl, H5D_CONTIGUOUS) < 0 ||
        H5Pset_alloc_time(ds->dcpl, H5D_ALLOC_TIME_EARLY) < 0 ||
        H5Pset_fill_time(ds->dcpl, H5D_FILL_TIME_NEVER) < 0)
        return h5_fail(err, ds->path, NULL, "cannot set up HDF5 property lists");
    return MSK_OK;
}

static int write_header(msk_dataset *ds, msk_error *err)
{
    hid_t f = ds->file;
    int32_t version = MSK_DATASET_FORMAT_VERSION, nmodel = ds->nmodel;
    if (write_string_attribute(ds, f, "/", "format", MSK_DATASET_FORMAT, err) ||
        write_scalar_attribute(ds, f, "/", "format_version", H5T_STD_I32LE,
                               H5T_NATIVE_INT32, &version, err))
        return MSK_FAIL;
    for (int i = 0; i < NHEADER; i++)
        if (ds->header[i] &&
            write_string_attribute(ds, f, "/", header_keys[i], ds->header[i], err))
            return MSK_FAIL;
    if (write_scalar_attribute(ds, f, "/", "seed", H5T_STD_U64LE, H5T_NATIVE_UINT64,
                               &ds->seed, err) ||
        write_scalar_attribute(ds, f, "/", "nmodel", H5T_STD_I32LE, H5T_NATIVE_INT32,
                               &nmodel, err))
        return MSK_FAIL;

    size_t ncol = 3 * (size_t)ds->ngroup;
    hsize_t fdims[2] = {(hsize_t)ds->nmodel, ncol};
    if (write_item(ds, f, "/", "factors", 0, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, 2,
                   fdims, ds->factors, err))
        return MSK_FAIL;
    hid_t factors = H5Dopen2(f, "factors", H5P_DEFAULT);
    if (factors < 0)
        return h5_fail(err, ds->path, "/factors", "cannot open");
    int rc = write_columns(ds, factors, "/factors", ncol,
                           (const char *const *)ds->factor_columns, NULL, "1", err);
    close_object(&factors);
    if (rc)
        return MSK_FAIL;

    hsize_t bdims[1] = {(hsize_t)ds->nbody};
    int32_t *body_group = malloc((ds->nbody ? (size_t)ds->nbody : 1) * sizeof *body_group);
    if (!body_group)
        return ds_fail(err, ds->path, "/body_group", "out of memory");
    for (int b = 0; b < ds->nbody; b++)
        body_group[b] = ds->body_group[b];
    rc = write_string_dataset(ds, f, "/", "groups", (size_t)ds->ngroup,
                              (const char *const *)ds->group_names, err) ||
         write_string_dataset(ds, f, "/", "bodies", (size_t)ds->nbody,
                              (const char *const *)ds->body_names, err) ||
         write_item(ds, f, "/", "body_group", 0, H5T_STD_I32LE, H5T_NATIVE_INT32, 1,
                    bdims, body_group, err);
    free(body_group);
    if (rc)
        return MSK_FAIL;

    ds->muscles_group = H5Gcreate2(f, "muscles", H5P_DEFAULT, ds->gcpl, H5P_DEFAULT);
    if (ds->muscles_group < 0)
        return h5_fail(err, ds->path, "/muscles", "cannot create");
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
        return ds_fail(err, path, NULL, "out of memory"), NULL;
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
        rc = probe_create(path, extra, err);
    if (rc == MSK_OK)
        rc = make_plists(ds, &fcpl, &fapl, err);
    if (rc == MSK_OK) {
        ds->file = H5Fcreate(path, H5F_ACC_TRUNC, fcpl, fapl);
        if (ds->file < 0)
            rc = h5_fail(err, path, NULL, "cannot create");
    }
    close_plist(&fcpl);
    close_plist(&fapl);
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
        return h5_fail(err, ds->path, object, "cannot create");
    int64_t nsample = m->info.nsample;
    if (write_scalar_attribute(ds, m->group, object, "nsample", H5T_STD_I64LE,
                               H5T_NATIVE_INT64, &nsample, err))
        return MSK_FAIL;

    char label[512];
    hsize_t in_dims[2] = {(hsize_t)nsample, (hsize_t)m->info.nin};
    hsize_t out_dims[2] = {(hsize_t)nsample, (hsize_t)m->info.nout};
    hsize_t model_dims[1] = {(hsize_t)nsample}, length_dims[1] = {(hsize_t)ds->nmodel};
    m->inputs = create_dataset(ds, m->group, object, "inputs", H5T_IEEE_F64LE, 2,
                               in_dims, err);
    if (m->inputs < 0 ||
        write_columns(ds, m->inputs, item_label(label, sizeof label, object, "inputs", 0),
                      (size_t)m->info.nin, m->info.in_names, m->info.in_units, NULL, err))
        return MSK_FAIL;
    m->outputs = create_dataset(ds, m->group, object, "outputs", H5T_IEEE_F64LE, 2,
                                out_dims, err);
    if (m->outputs < 0 ||
        write_columns(ds, m->outputs, item_label(label, sizeof label, object, "outputs", 0),
                      (size_t)m->info.nout, m->info.out_names, NULL, "m", err))
        return MSK_FAIL;
    m->model = create_dataset(ds, m->group, object, "model", H5T_STD_I32LE, 1,
                              model_dims, err);
    if (m->model < 0)
        return MSK_FAIL;
    if (write_item(ds, m->group, object, "default_length", 0, H5T_IEEE_F64LE,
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
        return ds_fail(err, ds->path, NULL, "opened for reading, cannot add muscles");
    if (!mu || !mu->name)
        return ds_fail(err, ds->path, "/muscles", "no muscle given");
    char object[512];
    snprintf(object, sizeof object, "/muscles/%s", mu->name);
    if (!valid_link_name(mu->name))
        return ds_fail(err, ds->path, object, "invalid muscle name");
    if (msk_dataset_find_muscle(ds, mu->name) >= 0)
        return ds_fail(err, ds->path, object, "muscle added twice");
    if (mu->nsample < 0 || mu->nin < 1 || mu->nout < 1)
        return ds_fail(err, ds->path, object,
                       "invalid sizes: nsample %lld, nin %d, nout %d",
                       (long long)mu->nsample, mu->nin, mu->nout);
    if (check_names(ds->path, object, "input name", mu->nin, mu->in_names, err) ||
        check_names(ds->path, object, "input unit", mu->nin, mu->in_units, err) ||
        check_names(ds->path, object, "output name", mu->nout, mu->out_names, err))
        return MSK_FAIL;
    size_t bad;
    if (!mu->default_length)
        return ds_fail(err, ds->path, object, "no default lengths given");
    if (!all_finite(mu->default_length, (size_t)ds->nmodel, &bad))
        return ds_fail(err, ds->path, object,
                       "default_length of model %zu is not finite", bad);
    uint64_t row_bytes = 8 * ((uint64_t)mu->nin + (uint64_t)mu->nout) + 4;
    if ((uint64_t)mu->nsample > (uint64_t)INT64_MAX / 2 / row_bytes)
        return ds_fail(err, ds->path, object, "too many samples (%lld)",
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
            return ds_fail(err, ds->path, object, "out of memory");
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
    if (!m->name || !m->object || !m->in_names || !m->in_units || !m->out_names ||
        !m->default_length) {
        free_muscle(m);
        ds->nmuscle--;
        return ds_fail(err, ds->path, object, "out of memory");
    }
    memcpy(m->default_length, mu->default_length, (size_t)ds->nmodel * sizeof(double));
    m->info = (msk_dataset_muscle){
        .name = m->name, .nsample = mu->nsample, .nin = mu->nin, .nout = mu->nout,
        .in_names = (const char *const *)m->in_names,
        .in_units = (const char *const *)m->in_units,
        .out_names = (const char *const *)m->out_names,
        .default_length = m->default_length};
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
        return ds_fail(err, ds->path, NULL, "opened for reading, cannot write rows");
    if (nrow == 0)
        return MSK_OK;
    if (!inputs || !outputs || !model)
        return ds_fail(err, ds->path, m->object, "rows without inputs, outputs or model");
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
    htri_t has_format = H5Aexists(f, "format");
    if (has_format < 0)
        return h5_fail(err, ds->path, "/", "cannot look up attribute 'format'");
    if (!has_format)
        return ds_fail(err, ds->path, NULL,
                       "not a morphosim geometry-sample file (no 'format' attribute)");
    char **format = NULL;
    if (read_string_attribute(ds, f, "/", "format", 1, 1, &format, err))
        return MSK_FAIL;
    int foreign = strcmp(format[0], MSK_DATASET_FORMAT) != 0;
    if (foreign)
        ds_fail(err, ds->path, NULL,
                "not a morphosim geometry-sample file (format '%.200s', expected '%s')",
                format[0], MSK_DATASET_FORMAT);
    free(format);
    if (foreign)
        return MSK_FAIL;
    int64_t version = 0, nmodel = 0;
    if (read_integer_attribute(ds, f, "/", "format_version", H5T_NATIVE_INT64,
                               &version, err))
        return MSK_FAIL;
    if (version != MSK_DATASET_FORMAT_VERSION)
        return ds_fail(err, ds->path, NULL,
                       "format_version %lld not supported (this program reads %d)",
                       (long long)version, MSK_DATASET_FORMAT_VERSION);
    for (int i = 0; i < NHEADER; i++)
        if (read_optional_string(ds, header_keys[i], &ds->header[i], err))
            return MSK_FAIL;
    if (read_integer_attribute(ds, f, "/", "seed", H5T_NATIVE_UINT64, &ds->seed, err) ||
        read_integer_attribute(ds, f, "/", "nmodel", H5T_NATIVE_INT64, &nmodel, err))
        return MSK_FAIL;
    if (nmodel < 1 || nmodel > INT_MAX)
        return ds_fail(err, ds->path, "/ attribute 'nmodel'", "invalid model count %lld",
                       (long long)nmodel);
    ds->nmodel = (int)nmodel;

    /* Groups, then the factor table that has three columns per group. */
    size_t n = 0;
    h5_item groups = {open_child(ds, f, "/", "groups", 0, err), 0};
    if (groups.id < 0)
        return MSK_FAIL;
    int rc = read_strings(ds, groups, "/groups", &n, &ds->group_names, err);
    item_close(&groups);
    if (rc)
        return MSK_FAIL;
    if (n > INT_MAX / 3)
        return ds_fail(err, ds->path, "/groups", "too many groups (%zu)", n);
    ds->ngroup = (int)n;
    size_t ncol = 3 * n;

    hsize_t dims[2];
    hid_t factors = open_array(ds, f, "/", "factors", H5T_FLOAT, 2, dims, err);
    if (factors < 0)
        return MSK_FAIL;
    rc = expect_extent(ds, "/factors", "rows (nmodel)", dims[0], (hsize_t)nmodel, err) ||
         expect_extent(ds, "/factors", "columns (3 per group)", dims[1], ncol, err);
    char **columns = NULL, **units = NULL;
    if (rc == MSK_OK) {
        /* Recomputed from the groups; the file's names must agree. */
        rc = make_factor_columns(ds, err) ||
             read_string_attribute(ds, factors, "/factors", "columns", 0, ncol, &columns,
                                   err) ||
             read_string_attribute(ds, factors, "/factors", "units", 0, ncol, &units, err);
    }
    for (size_t c = 0; rc == MSK_OK && c < ncol; c++)
        if (strcmp(columns[c], ds->factor_columns[c]) != 0)
            rc = ds_fail(err, ds->path, "/factors attribute 'columns'",
                         "column %zu is '%.100s', expected '%s'", c, columns[c],
                         ds->factor_columns[c]);
    free(columns);
    free(units);
    if (rc == MSK_OK) {
        ds->factors = malloc((ncol ? (size_t)nmodel * ncol : 1) * sizeof(double));
        if (!ds->factors)
            rc = ds_fail(err, ds->path, "/factors", "out of memory");
        else if (ncol)
            rc = read_whole(ds, factors, "/factors", H5T_NATIVE_DOUBLE, ds->factors, err);
    }
    close_object(&factors);
    if (rc)
        return MSK_FAIL;

    /* Bodies and the group of each. */
    h5_item bodies = {open_child(ds, f, "/", "bodies", 0, err), 0};
    if (bodies.id < 0)
        return MSK_FAIL;
    rc = read_strings(ds, bodies, "/bodies", &n, &ds->body_names, err);
    item_close(&bodies);
    if (rc)
        return MSK_FAIL;
    if (n > INT_MAX)
        return ds_fail(err, ds->path, "/bodies", "too many bodies (%zu)", n);
    ds->nbody = (int)n;
    hid_t body_group = open_array(ds, f, "/", "body_group", H5T_INTEGER, 1, dims, err);
    if (body_group < 0)
        return MSK_FAIL;
    rc = expect_extent(ds, "/body_group", "entries (one per body)", dims[0], n, err);
    if (rc == MSK_OK) {
        ds->body_group = malloc((n ? n : 1) * sizeof(int));
        if (!ds->body_group)
            rc = ds_fail(err, ds->path, "/body_group", "out of memory");
        else if (n)
            rc = read_whole(ds, body_group, "/body_group", H5T_NATIVE_INT,
                            ds->body_group, err);
    }
    close_object(&body_group);
    for (int b = 0; rc == MSK_OK && b < ds->nbody; b++)
        if (ds->body_group[b] < -1 || ds->body_group[b] >= ds->ngroup)
            rc = ds_fail(err, ds->path, "/body_group", "body '%.100s': group %d outside -1..%d",
                         ds->body_names[b], ds->body_group[b], ds->ngroup - 1);
    return rc;
}

/* One muscle group: shapes of every dataset, names, units, default lengths.
 * The datasets stay open for read_rows. */
static int read_muscle(msk_dataset *ds, ds_muscle *m, msk_error *err)
{
    const char *object = m->object;
    char label[512];
    m->group = open_child(ds, ds->muscles_group, "/muscles", m->name, 1, err);
    if (m->group < 0)
        return MSK_FAIL;
    int64_t nsample = -1;
    if (read_integer_attribute(ds, m->group, object, "nsample", H5T_NATIVE_INT64,
                               &nsample, err))
        return MSK_FAIL;
    if (nsample < 0)
        return ds_fail(err, ds->path, object, "invalid nsample %lld", (long long)nsample);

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
        item_label(label, sizeof label, object, tables[t].name, 0);
        *tables[t].id = open_array(ds, m->group, object, tables[t].name, H5T_FLOAT, 2,
                                   dims, err);
        if (*tables[t].id < 0 ||
            expect_extent(ds, label, "rows (nsample)", dims[0], (hsize_t)nsample, err))
            return MSK_FAIL;
        if (dims[1] < 1 || dims[1] > INT_MAX)
            return ds_fail(err, ds->path, label, "invalid column count %llu",
                           (unsigned long long)dims[1]);
        *tables[t].ncol = (int)dims[1];
        char **units = NULL;
        if (read_string_attribute(ds, *tables[t].id, label, "columns", 0, dims[1],
                                  tables[t].names, err) ||
            read_string_attribute(ds, *tables[t].id, label, "units", 0, dims[1],
                                  &units, err))
            return MSK_FAIL;
        if (tables[t].units)
            *tables[t].units = units;
        else
            free(units);
    }

    m->model = open_array(ds, m->group, object, "model", H5T_INTEGER, 1, dims, err);
    if (m->model < 0 ||
        expect_extent(ds, item_label(label, sizeof label, object, "model", 0),
                      "rows (nsample)", dims[0], (hsize_t)nsample, err))
        return MSK_FAIL;

    item_label(label, sizeof label, object, "default_length", 0);
    hid_t length = open_array(ds, m->group, object, "default_length", H5T_FLOAT, 1,
                              dims, err);
    if (length < 0)
        return MSK_FAIL;
    int rc = expect_extent(ds, label, "entries (nmodel)", dims[0], (hsize_t)ds->nmodel,
                           err);
    if (rc == MSK_OK) {
        m->default_length = malloc((size_t)ds->nmodel * sizeof(double));
        rc = m->default_length
                 ? read_whole(ds, length, label, H5T_NATIVE_DOUBLE, m->default_length, err)
                 : ds_fail(err, ds->path, label, "out of memory");
    }
    close_object(&length);
    if (rc)
        return MSK_FAIL;

    m->info.name = m->name;
    m->info.nsample = nsample;
    m->info.in_names = (const char *const *)m->in_names;
    m->info.in_units = (const char *const *)m->in_units;
    m->info.out_names = (const char *const *)m->out_names;
    m->info.default_length = m->default_length;
    return MSK_OK;
}

/* Every link of /muscles, in name order (HDF5's index without creation-order
 * tracking). */
static int read_muscles(msk_dataset *ds, msk_error *err)
{
    ds->muscles_group = open_child(ds, ds->file, "/", "muscles", 1, err);
    if (ds->muscles_group < 0)
        return MSK_FAIL;
    H5G_info_t info;
    if (H5Gget_info(ds->muscles_group, &info) < 0)
        return h5_fail(err, ds->path, "/muscles", "cannot list");
    if (info.nlinks > INT_MAX / 2)
        return ds_fail(err, ds->path, "/muscles", "too many muscles (%llu)",
                       (unsigned long long)info.nlinks);
    int count = (int)info.nlinks;
    ds->muscles = calloc(count ? (size_t)count : 1, sizeof *ds->muscles);
    if (!ds->muscles)
        return ds_fail(err, ds->path, "/muscles", "out of memory");
    ds->capacity = count;
    for (int i = 0; i < count; i++) {
        ds_muscle *m = &ds->muscles[i];
        m->group = m->inputs = m->outputs = m->model = H5I_INVALID_HID;
        ds->nmuscle++;  /* destroy() owns it from here */
        ssize_t len = H5Lget_name_by_idx(ds->muscles_group, ".", H5_INDEX_NAME,
                                         H5_ITER_INC, (hsize_t)i, NULL, 0, H5P_DEFAULT);
        if (len < 0 || len > 4096)
            return len < 0 ? h5_fail(err, ds->path, "/muscles", "cannot list link %d", i)
                           : ds_fail(err, ds->path, "/muscles", "link %d: name too long", i);
        m->name = malloc((size_t)len + 1);
        m->object = malloc((size_t)len + sizeof "/muscles/");
        if (!m->name || !m->object)
            return ds_fail(err, ds->path, "/muscles", "out of memory");
        if (H5Lget_name_by_idx(ds->muscles_group, ".", H5_INDEX_NAME, H5_ITER_INC,
                               (hsize_t)i, m->name, (size_t)len + 1, H5P_DEFAULT) < 0)
            return h5_fail(err, ds->path, "/muscles", "cannot list link %d", i);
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
    /* Plain stdio first: a missing or unreadable file gets the system's
       words, not HDF5's. */
    FILE *probe = fopen(path, "rb");
    if (!probe)
        return msk_error_set(err, "%s: cannot open: %s", path, strerror(errno)), NULL;
    fclose(probe);
    htri_t is_hdf5 = H5Fis_hdf5(path);
    if (is_hdf5 < 0)
        return h5_fail(err, path, NULL, "not an HDF5 file (cannot check)"), NULL;
    if (is_hdf5 == 0)
        return ds_fail(err, path, NULL, "not an HDF5 file"), NULL;

    msk_dataset *ds = new_dataset(path, 0);
    if (!ds)
        return ds_fail(err, path, NULL, "out of memory"), NULL;
    int rc = MSK_OK;
    hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
    if (fapl < 0 || H5Pset_fclose_degree(fapl, H5F_CLOSE_STRONG) < 0 ||
        tolerate_missing_locks(fapl) < 0)
        rc = h5_fail(err, path, NULL, "cannot set up HDF5 property lists");
    if (rc == MSK_OK && (ds->file = H5Fopen(path, H5F_ACC_RDONLY, fapl)) < 0)
        rc = h5_fail(err, path, NULL, "not an HDF5 file or damaged");
    close_plist(&fapl);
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
    quiet_state q = quiet_begin();
    msk_dataset *ds = create_impl(path, h, err);
    quiet_end(q);
    return ds;
}

int msk_dataset_add_muscle(msk_dataset *ds, const msk_dataset_muscle *mu,
                           msk_error *err)
{
    quiet_state q = quiet_begin();
    int rc = add_muscle_impl(ds, mu, err);
    quiet_end(q);
    return rc;
}

int msk_dataset_write_rows(msk_dataset *ds, int muscle, int64_t row0,
                           int64_t nrow, const double *inputs,
                           const double *outputs, const int32_t *model,
                           msk_error *err)
{
    quiet_state q = quiet_begin();
    int rc = write_rows_impl(ds, muscle, row0, nrow, inputs, outputs, model, err);
    quiet_end(q);
    return rc;
}

int msk_dataset_close(msk_dataset *ds, msk_error *err)
{
    if (!ds)
        return MSK_OK;
    quiet_state q = quiet_begin();
    int rc = destroy(ds, err);
    quiet_end(q);
    return rc;
}

void msk_dataset_quiet_exit(void)
{
    H5dont_atexit();
}

msk_dataset *msk_dataset_open(const char *path, msk_error *err)
{
    quiet_state q = quiet_begin();
    msk_dataset *ds = open_impl(path, err);
    quiet_end(q);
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
    quiet_state q = quiet_begin();
    int rc = read_rows_impl(ds, muscle, row0, nrow, inputs, outputs, model, err);
    quiet_end(q);
    return rc;
}

void msk_dataset_close_read(msk_dataset *ds)
{
    if (!ds)
        return;
    quiet_state q = quiet_begin();
    destroy(ds, NULL);
    quiet_end(q);
}
