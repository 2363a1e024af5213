/* h5util.c - HDF5 helpers shared by dataset.c and weights.c (see h5util.h). */
#define _POSIX_C_SOURCE 200809L  /* posix_fallocate */
#include "h5util.h"

#include <errno.h>
#include <fcntl.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

/* Largest fixed-length string element the reader accepts; a bigger size in a
 * file is damage, not data (a plan is a few kilobytes). */
#define MAX_STRING_SIZE ((size_t)1 << 24)

/* ---- errors ------------------------------------------------------------- */

msk_h5_quiet msk_h5_quiet_begin(void)
{
    msk_h5_quiet q = {NULL, NULL};
    if (H5Eget_auto2(H5E_DEFAULT, &q.func, &q.data) < 0)
        q.func = NULL;
    H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
    return q;
}

void msk_h5_quiet_end(msk_h5_quiet q)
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

int msk_h5_fail(msk_error *err, const char *path, const char *object,
                const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    int rc = vfail(err, 1, path, object, fmt, ap);
    va_end(ap);
    return rc;
}

int msk_h5_error(msk_error *err, const char *path, const char *object,
                 const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    int rc = vfail(err, 0, path, object, fmt, ap);
    va_end(ap);
    return rc;
}

/* ---- small utilities ---------------------------------------------------- */

char **msk_h5_strlist_alloc(size_t n, size_t chars)
{
    if (n > (SIZE_MAX - chars) / sizeof(char *))
        return NULL;
    size_t bytes = n * sizeof(char *) + chars;
    return malloc(bytes ? bytes : 1);
}

void msk_h5_close_object(hid_t *id)
{
    if (*id >= 0)
        H5Oclose(*id);
    *id = H5I_INVALID_HID;
}

void msk_h5_close_attribute(hid_t *id)
{
    if (*id >= 0)
        H5Aclose(*id);
    *id = H5I_INVALID_HID;
}

void msk_h5_close_space(hid_t *id)
{
    if (*id >= 0)
        H5Sclose(*id);
    *id = H5I_INVALID_HID;
}

void msk_h5_close_type(hid_t *id)
{
    if (*id >= 0)
        H5Tclose(*id);
    *id = H5I_INVALID_HID;
}

void msk_h5_close_plist(hid_t *id)
{
    if (*id >= 0)
        H5Pclose(*id);
    *id = H5I_INVALID_HID;
}

hid_t msk_h5_string_type(size_t size, H5T_cset_t cset, H5T_str_t pad)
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

hid_t msk_h5_item_type(msk_h5_item it)
{
    return it.is_attribute ? H5Aget_type(it.id) : H5Dget_type(it.id);
}

hid_t msk_h5_item_space(msk_h5_item it)
{
    return it.is_attribute ? H5Aget_space(it.id) : H5Dget_space(it.id);
}

herr_t msk_h5_item_read(msk_h5_item it, hid_t memtype, void *buf)
{
    return it.is_attribute ? H5Aread(it.id, memtype, buf)
                           : H5Dread(it.id, memtype, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf);
}

herr_t msk_h5_item_write(msk_h5_item it, hid_t memtype, const void *buf)
{
    return it.is_attribute ? H5Awrite(it.id, memtype, buf)
                           : H5Dwrite(it.id, memtype, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf);
}

void msk_h5_item_close(msk_h5_item *it)
{
    if (it->is_attribute)
        msk_h5_close_attribute(&it->id);
    else
        msk_h5_close_object(&it->id);
}

const char *msk_h5_label(char *buf, size_t size, const char *object,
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

/* ---- files -------------------------------------------------------------- */

herr_t msk_h5_tolerate_missing_locks(hid_t fapl)
{
#if H5_VERSION_GE(1, 10, 7)
    return H5Pset_file_locking(fapl, 1, 1);
#else
    (void)fapl;
    return 0;
#endif
}

/* No sieve buffer: writes go straight to the file, so a failing write is
 * reported by the call that made it and no data wait for the close (a
 * dataset whose buffered data cannot be flushed cannot be closed). */
herr_t msk_h5_write_plists(hid_t *fcpl, hid_t *fapl, hid_t *gcpl, hid_t *dcpl)
{
    if ((*fcpl = H5Pcreate(H5P_FILE_CREATE)) < 0 ||
        H5Pset_obj_track_times(*fcpl, 0) < 0 ||   /* the root group */
        (*fapl = H5Pcreate(H5P_FILE_ACCESS)) < 0 ||
        H5Pset_libver_bounds(*fapl, H5F_LIBVER_V18, H5F_LIBVER_V18) < 0 ||
        H5Pset_fclose_degree(*fapl, H5F_CLOSE_STRONG) < 0 ||
        H5Pset_sieve_buf_size(*fapl, 0) < 0 || msk_h5_tolerate_missing_locks(*fapl) < 0 ||
        (gcpl && ((*gcpl = H5Pcreate(H5P_GROUP_CREATE)) < 0 ||
                  H5Pset_obj_track_times(*gcpl, 0) < 0)) ||
        (*dcpl = H5Pcreate(H5P_DATASET_CREATE)) < 0 ||
        H5Pset_obj_track_times(*dcpl, 0) < 0 ||
        H5Pset_layout(*dcpl, H5D_CONTIGUOUS) < 0 ||
        H5Pset_alloc_time(*dcpl, H5D_ALLOC_TIME_EARLY) < 0 ||
        H5Pset_fill_time(*dcpl, H5D_FILL_TIME_NEVER) < 0)
        return -1;
    return 0;
}

int msk_h5_probe_create(const char *path, uint64_t bytes, msk_error *err)
{
    int fd = open(path, O_WRONLY | O_CREAT | O_TRUNC, 0666);
    if (fd < 0)
        return msk_error_set(err, "%s: cannot create: %s", path, strerror(errno));
    struct stat st;
    if (fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
        close(fd);
        return msk_error_set(err, "%s: cannot create: not a regular file", path);
    }
    int e = bytes ? posix_fallocate(fd, 0, (off_t)bytes) : 0;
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

int msk_h5_probe(const char *path, msk_error *err)
{
    FILE *probe = fopen(path, "rb");
    if (!probe)
        return msk_error_set(err, "%s: cannot open: %s", path, strerror(errno));
    fclose(probe);
    htri_t is_hdf5 = H5Fis_hdf5(path);
    if (is_hdf5 < 0)
        return msk_h5_fail(err, path, NULL, "not an HDF5 file (cannot check)");
    if (is_hdf5 == 0)
        return msk_h5_error(err, path, NULL, "not an HDF5 file");
    return MSK_OK;
}

hid_t msk_h5_open_readonly(const char *path, msk_error *err)
{
    hid_t file = H5I_INVALID_HID;
    hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
    if (fapl < 0 || H5Pset_fclose_degree(fapl, H5F_CLOSE_STRONG) < 0 ||
        msk_h5_tolerate_missing_locks(fapl) < 0)
        msk_h5_fail(err, path, NULL, "cannot set up HDF5 property lists");
    else if ((file = H5Fopen(path, H5F_ACC_RDONLY, fapl)) < 0)
        msk_h5_fail(err, path, NULL, "not an HDF5 file or damaged");
    msk_h5_close_plist(&fapl);
    return file;
}

int msk_h5_check_format(const msk_h5_file *f, hid_t file, const char *format,
                        int version, const char *what, msk_error *err)
{
    htri_t has_format = H5Aexists(file, "format");
    if (has_format < 0)
        return msk_h5_fail(err, f->path, "/", "cannot look up attribute 'format'");
    if (!has_format)
        return msk_h5_error(err, f->path, NULL,
                            "not a morphosim %s file (no 'format' attribute)", what);
    char **found = NULL;
    if (msk_h5_read_string_attribute(f, file, "/", "format", 1, 1, &found, err))
        return MSK_FAIL;
    int foreign = strcmp(found[0], format) != 0;
    if (foreign)
        msk_h5_error(err, f->path, NULL,
                     "not a morphosim %s file (format '%.200s', expected '%s')", what,
                     found[0], format);
    free(found);
    if (foreign)
        return MSK_FAIL;
    int64_t found_version = 0;
    if (msk_h5_read_integer_attribute(f, file, "/", "format_version", H5T_NATIVE_INT64,
                                      &found_version, err))
        return MSK_FAIL;
    if (found_version != version)
        return msk_h5_error(err, f->path, NULL,
                            "format_version %lld not supported (this program reads %d)",
                            (long long)found_version, version);
    return MSK_OK;
}

/* ---- writing ------------------------------------------------------------ */

int msk_h5_write_item(const msk_h5_file *f, hid_t loc, const char *object,
                      const char *name, int is_attribute, hid_t filetype,
                      hid_t memtype, int rank, const hsize_t *dims,
                      const void *buf, msk_error *err)
{
    char label[512];
    msk_h5_label(label, sizeof label, object, name, is_attribute);
    hid_t space = rank ? H5Screate_simple(rank, dims, NULL) : H5Screate(H5S_SCALAR);
    if (space < 0)
        return msk_h5_fail(err, f->path, label, "cannot create the dataspace");
    msk_h5_item it = {H5I_INVALID_HID, is_attribute};
    it.id = is_attribute
                ? H5Acreate2(loc, name, filetype, space, H5P_DEFAULT, H5P_DEFAULT)
                : H5Dcreate2(loc, name, filetype, space, H5P_DEFAULT, f->dcpl,
                             H5P_DEFAULT);
    int rc = MSK_OK;
    if (it.id < 0)
        rc = msk_h5_fail(err, f->path, label, "cannot create");
    else if (msk_h5_item_write(it, memtype, buf) < 0)
        rc = msk_h5_fail(err, f->path, label, "cannot write");
    msk_h5_item_close(&it);
    msk_h5_close_space(&space);
    return rc;
}

int msk_h5_write_strings(const msk_h5_file *f, hid_t loc, const char *object,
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
        return msk_h5_error(err, f->path, object, "'%s': strings too long", name);
    /* calloc: the padding after each string is part of the file's bytes. */
    char *buf = calloc(count ? count * width : 1, 1);
    if (!buf)
        return msk_h5_error(err, f->path, object, "'%s': out of memory", name);
    for (size_t i = 0; i < count; i++)
        memcpy(buf + i * width, s[i], strlen(s[i]));
    int rc = MSK_FAIL;
    hid_t type = msk_h5_string_type(width, H5T_CSET_ASCII, H5T_STR_NULLPAD);
    if (type < 0) {
        msk_h5_fail(err, f->path, object, "'%s': cannot make a string type", name);
    } else {
        hsize_t dims[1] = {count};
        rc = msk_h5_write_item(f, loc, object, name, is_attribute, type, type,
                               scalar ? 0 : 1, dims, buf, err);
    }
    msk_h5_close_type(&type);
    free(buf);
    return rc;
}

int msk_h5_write_string_attribute(const msk_h5_file *f, hid_t loc,
                                  const char *object, const char *name,
                                  const char *value, msk_error *err)
{
    return msk_h5_write_strings(f, loc, object, name, 1, 1, 1, &value, err);
}

int msk_h5_write_string_array_attribute(const msk_h5_file *f, hid_t loc,
                                        const char *object, const char *name,
                                        size_t n, const char *const *s,
                                        msk_error *err)
{
    return msk_h5_write_strings(f, loc, object, name, 1, 0, n, s, err);
}

int msk_h5_write_string_dataset(const msk_h5_file *f, hid_t loc,
                                const char *object, const char *name, size_t n,
                                const char *const *s, msk_error *err)
{
    return msk_h5_write_strings(f, loc, object, name, 0, 0, n, s, err);
}

int msk_h5_write_scalar_attribute(const msk_h5_file *f, hid_t loc,
                                  const char *object, const char *name,
                                  hid_t filetype, hid_t memtype,
                                  const void *value, msk_error *err)
{
    return msk_h5_write_item(f, loc, object, name, 1, filetype, memtype, 0, NULL,
                             value, err);
}

hid_t msk_h5_create_dataset(const msk_h5_file *f, hid_t loc, const char *object,
                            const char *name, hid_t filetype, int rank,
                            const hsize_t *dims, msk_error *err)
{
    char label[512];
    msk_h5_label(label, sizeof label, object, name, 0);
    hid_t space = H5Screate_simple(rank, dims, NULL);
    if (space < 0) {
        msk_h5_fail(err, f->path, label, "cannot create the dataspace");
        return H5I_INVALID_HID;
    }
    hid_t d = H5Dcreate2(loc, name, filetype, space, H5P_DEFAULT, f->dcpl,
                         H5P_DEFAULT);
    if (d < 0)
        msk_h5_fail(err, f->path, label, "cannot create");
    msk_h5_close_space(&space);
    return d;
}

/* ---- reading ------------------------------------------------------------ */

hid_t msk_h5_open_child(const msk_h5_file *f, hid_t loc, const char *object,
                        const char *name, int is_group, msk_error *err)
{
    char label[512];
    msk_h5_label(label, sizeof label, object, name, 0);
    htri_t exists = H5Lexists(loc, name, H5P_DEFAULT);
    if (exists < 0) {
        msk_h5_fail(err, f->path, label, "cannot look up");
        return H5I_INVALID_HID;
    }
    if (!exists) {
        msk_h5_error(err, f->path, label, "missing %s", is_group ? "group" : "dataset");
        return H5I_INVALID_HID;
    }
    H5L_info_t info;
    if (H5Lget_info(loc, name, &info, H5P_DEFAULT) < 0) {
        msk_h5_fail(err, f->path, label, "cannot look up");
        return H5I_INVALID_HID;
    }
    if (info.type != H5L_TYPE_HARD) {
        msk_h5_error(err, f->path, label, "is a soft or external link, expected a %s",
                     is_group ? "group" : "dataset");
        return H5I_INVALID_HID;
    }
    hid_t id = is_group ? H5Gopen2(loc, name, H5P_DEFAULT)
                        : H5Dopen2(loc, name, H5P_DEFAULT);
    if (id < 0)
        msk_h5_fail(err, f->path, label, "cannot open as a %s",
                    is_group ? "group" : "dataset");
    return id;
}

msk_h5_item msk_h5_open_attribute(const msk_h5_file *f, hid_t loc,
                                  const char *object, const char *name,
                                  msk_error *err)
{
    char label[512];
    msk_h5_label(label, sizeof label, object, name, 1);
    msk_h5_item it = {H5I_INVALID_HID, 1};
    htri_t exists = H5Aexists(loc, name);
    if (exists < 0)
        msk_h5_fail(err, f->path, label, "cannot look up");
    else if (!exists)
        msk_h5_error(err, f->path, object, "missing attribute '%s'", name);
    else if ((it.id = H5Aopen(loc, name, H5P_DEFAULT)) < 0)
        msk_h5_fail(err, f->path, label, "cannot open");
    return it;
}

/* Class check shared by item_shape and item_extent; the open dataspace
 * goes to *space. */
static int class_and_space(const msk_h5_file *f, msk_h5_item it, const char *label,
                           H5T_class_t expected, hid_t *space, msk_error *err)
{
    static const char *const class_names[] = {
        [H5T_INTEGER] = "integers", [H5T_FLOAT] = "floating-point numbers",
        [H5T_STRING] = "strings"};
    int rc = MSK_FAIL;
    hid_t type = msk_h5_item_type(it);
    if (type < 0) {
        msk_h5_fail(err, f->path, label, "cannot read the datatype");
        goto done;
    }
    H5T_class_t cls = H5Tget_class(type);
    if (cls != expected) {
        msk_h5_error(err, f->path, label, "expected %s", class_names[expected]);
        goto done;
    }
    if ((*space = msk_h5_item_space(it)) < 0) {
        msk_h5_fail(err, f->path, label, "cannot read the dataspace");
        goto done;
    }
    rc = MSK_OK;
done:
    msk_h5_close_type(&type);
    return rc;
}

int msk_h5_item_shape(const msk_h5_file *f, msk_h5_item it, const char *label,
                      H5T_class_t expected, int rank, hsize_t *dims,
                      msk_error *err)
{
    int rc = MSK_FAIL;
    hid_t space = H5I_INVALID_HID;
    if (class_and_space(f, it, label, expected, &space, err))
        goto done;
    int found = H5Sget_simple_extent_ndims(space);
    if (found < 0) {
        msk_h5_fail(err, f->path, label, "cannot read the dataspace");
        goto done;
    }
    if (found == 0 && rank == 1 && H5Sget_simple_extent_type(space) == H5S_SCALAR) {
        dims[0] = 1;
    } else if (found != rank) {
        msk_h5_error(err, f->path, label, "expected %d dimension%s, found %d", rank,
                     rank == 1 ? "" : "s", found);
        goto done;
    } else if (rank > 0) {
        if (H5Sget_simple_extent_dims(space, dims, NULL) < 0) {
            msk_h5_fail(err, f->path, label, "cannot read the dataspace");
            goto done;
        }
    }
    rc = MSK_OK;
done:
    msk_h5_close_space(&space);
    return rc;
}

int msk_h5_item_extent(const msk_h5_file *f, msk_h5_item it, const char *label,
                       H5T_class_t expected, int maxrank, int *rank,
                       hsize_t *dims, msk_error *err)
{
    int rc = MSK_FAIL;
    hid_t space = H5I_INVALID_HID;
    if (class_and_space(f, it, label, expected, &space, err))
        goto done;
    H5S_class_t kind = H5Sget_simple_extent_type(space);
    int found = H5Sget_simple_extent_ndims(space);
    if (kind < 0 || found < 0) {
        msk_h5_fail(err, f->path, label, "cannot read the dataspace");
        goto done;
    }
    if (kind == H5S_NULL) {
        msk_h5_error(err, f->path, label, "no data (null dataspace)");
        goto done;
    }
    if (found > maxrank) {
        msk_h5_error(err, f->path, label, "expected at most %d dimension%s, found %d",
                     maxrank, maxrank == 1 ? "" : "s", found);
        goto done;
    }
    if (found > 0 && H5Sget_simple_extent_dims(space, dims, NULL) < 0) {
        msk_h5_fail(err, f->path, label, "cannot read the dataspace");
        goto done;
    }
    *rank = found;
    rc = MSK_OK;
done:
    msk_h5_close_space(&space);
    return rc;
}

int msk_h5_read_strings(const msk_h5_file *f, msk_h5_item it, const char *label,
                        size_t *n, char ***out, msk_error *err)
{
    hsize_t dims[1];
    if (msk_h5_item_shape(f, it, label, H5T_STRING, 1, dims, err))
        return MSK_FAIL;
    if (dims[0] > SIZE_MAX / sizeof(char *) / 2)
        return msk_h5_error(err, f->path, label, "too many strings");
    size_t count = (size_t)dims[0];

    int rc = MSK_FAIL;
    char **list = NULL, **vlen = NULL;
    hid_t type = msk_h5_item_type(it), memtype = H5I_INVALID_HID,
          space = H5I_INVALID_HID;
    if (type < 0) {
        msk_h5_fail(err, f->path, label, "cannot read the datatype");
        goto done;
    }
    H5T_cset_t cset = H5Tget_cset(type);
    htri_t is_vlen = H5Tis_variable_str(type);
    if (cset < 0 || is_vlen < 0) {
        msk_h5_fail(err, f->path, label, "cannot read the string type");
        goto done;
    }
    if (is_vlen) {
        /* Written by other tools (h5py's default): copied, then reclaimed. */
        if ((memtype = H5Tcopy(H5T_C_S1)) < 0 ||
            H5Tset_size(memtype, H5T_VARIABLE) < 0 || H5Tset_cset(memtype, cset) < 0 ||
            (space = msk_h5_item_space(it)) < 0) {
            msk_h5_fail(err, f->path, label, "cannot make a string type");
            goto done;
        }
        vlen = calloc(count ? count : 1, sizeof *vlen);
        if (!vlen) {
            msk_h5_error(err, f->path, label, "out of memory");
            goto done;
        }
        if (msk_h5_item_read(it, memtype, vlen) < 0) {
            msk_h5_fail(err, f->path, label, "cannot read");
            H5Dvlen_reclaim(memtype, space, H5P_DEFAULT, vlen);
            goto done;
        }
        size_t chars = 0;
        for (size_t i = 0; i < count; i++)
            chars += (vlen[i] ? strlen(vlen[i]) : 0) + 1;
        if (!(list = msk_h5_strlist_alloc(count, chars))) {
            msk_h5_error(err, f->path, label, "out of memory");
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
            msk_h5_error(err, f->path, label, "implausible string size %zu", size);
            goto done;
        }
        /* One byte more than the file's size, NUL-terminated: HDF5 converts
           any padding to a C string. */
        if ((memtype = msk_h5_string_type(size + 1, cset, H5T_STR_NULLTERM)) < 0) {
            msk_h5_fail(err, f->path, label, "cannot make a string type");
            goto done;
        }
        if (!(list = msk_h5_strlist_alloc(count, count * (size + 1)))) {
            msk_h5_error(err, f->path, label, "out of memory");
            goto done;
        }
        char *chars = (char *)(list + count);
        if (count && msk_h5_item_read(it, memtype, chars) < 0) {
            msk_h5_fail(err, f->path, label, "cannot read");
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
    msk_h5_close_space(&space);
    msk_h5_close_type(&memtype);
    msk_h5_close_type(&type);
    if (rc) {
        free(list);
        return MSK_FAIL;
    }
    *n = count;
    *out = list;
    return MSK_OK;
}

int msk_h5_read_string_attribute(const msk_h5_file *f, hid_t loc,
                                 const char *object, const char *name,
                                 int scalar, size_t expected, char ***out,
                                 msk_error *err)
{
    char label[512];
    msk_h5_label(label, sizeof label, object, name, 1);
    msk_h5_item it = msk_h5_open_attribute(f, loc, object, name, err);
    if (it.id < 0)
        return MSK_FAIL;
    size_t n = 0;
    char **list = NULL;
    int rc = msk_h5_read_strings(f, it, label, &n, &list, err);
    msk_h5_item_close(&it);
    if (rc)
        return MSK_FAIL;
    if (scalar ? n != 1 : n != expected) {
        free(list);
        if (scalar)
            return msk_h5_error(err, f->path, label, "expected one string, found %zu", n);
        return msk_h5_error(err, f->path, label, "expected %zu strings, found %zu",
                            expected, n);
    }
    *out = list;
    return MSK_OK;
}

/* A scalar attribute of class cls, converted to memtype. */
static int read_scalar_attribute(const msk_h5_file *f, hid_t loc, const char *object,
                                 const char *name, H5T_class_t cls, hid_t memtype,
                                 void *out, msk_error *err)
{
    char label[512];
    msk_h5_label(label, sizeof label, object, name, 1);
    msk_h5_item it = msk_h5_open_attribute(f, loc, object, name, err);
    if (it.id < 0)
        return MSK_FAIL;
    hsize_t dims[1];
    int rc = msk_h5_item_shape(f, it, label, cls, 1, dims, err);
    if (rc == MSK_OK && dims[0] != 1)
        rc = msk_h5_error(err, f->path, label, "expected one value, found %llu",
                          (unsigned long long)dims[0]);
    if (rc == MSK_OK && msk_h5_item_read(it, memtype, out) < 0)
        rc = msk_h5_fail(err, f->path, label, "cannot read");
    msk_h5_item_close(&it);
    return rc;
}

int msk_h5_read_integer_attribute(const msk_h5_file *f, hid_t loc,
                                  const char *object, const char *name,
                                  hid_t memtype, void *out, msk_error *err)
{
    return read_scalar_attribute(f, loc, object, name, H5T_INTEGER, memtype, out, err);
}

int msk_h5_read_double_attribute(const msk_h5_file *f, hid_t loc,
                                 const char *object, const char *name,
                                 double *out, msk_error *err)
{
    return read_scalar_attribute(f, loc, object, name, H5T_FLOAT, H5T_NATIVE_DOUBLE,
                                 out, err);
}

int msk_h5_read_double_array_attribute(const msk_h5_file *f, hid_t loc,
                                       const char *object, const char *name,
                                       size_t n, double *out, msk_error *err)
{
    char label[512];
    msk_h5_label(label, sizeof label, object, name, 1);
    msk_h5_item it = msk_h5_open_attribute(f, loc, object, name, err);
    if (it.id < 0)
        return MSK_FAIL;
    hsize_t dims[1];
    int rc = msk_h5_item_shape(f, it, label, H5T_FLOAT, 1, dims, err);
    if (rc == MSK_OK)
        rc = msk_h5_expect_extent(f, label, "entries", dims[0], (hsize_t)n, err);
    if (rc == MSK_OK && n && msk_h5_item_read(it, H5T_NATIVE_DOUBLE, out) < 0)
        rc = msk_h5_fail(err, f->path, label, "cannot read");
    msk_h5_item_close(&it);
    return rc;
}

hid_t msk_h5_open_array(const msk_h5_file *f, hid_t loc, const char *object,
                        const char *name, H5T_class_t cls, int rank,
                        hsize_t *dims, msk_error *err)
{
    char label[512];
    msk_h5_label(label, sizeof label, object, name, 0);
    msk_h5_item it = {msk_h5_open_child(f, loc, object, name, 0, err), 0};
    if (it.id < 0)
        return H5I_INVALID_HID;
    if (msk_h5_item_shape(f, it, label, cls, rank, dims, err)) {
        msk_h5_item_close(&it);
        return H5I_INVALID_HID;
    }
    return it.id;
}

int msk_h5_read_whole(const msk_h5_file *f, hid_t dset, const char *label,
                      hid_t memtype, void *buf, msk_error *err)
{
    msk_h5_item it = {dset, 0};
    if (msk_h5_item_read(it, memtype, buf) < 0)
        return msk_h5_fail(err, f->path, label, "cannot read");
    return MSK_OK;
}

int msk_h5_expect_extent(const msk_h5_file *f, const char *label,
                         const char *what, hsize_t found, hsize_t expected,
                         msk_error *err)
{
    if (found == expected)
        return MSK_OK;
    return msk_h5_error(err, f->path, label, "expected %llu %s, found %llu",
                        (unsigned long long)expected, what, (unsigned long long)found);
}
