/* h5util.h (internal to libmsk) - the HDF5 conventions shared by the file
 * formats of libmsk (dataset.c: geometry samples, weights.c: networks).
 *
 * Determinism: objects are created with time tracking off, the file format
 * is pinned (libver bounds v1.8..v1.8), strings are fixed-length NUL-padded
 * ASCII sized to the longest (variable-length strings would put heap
 * addresses into the file) with the padding zeroed.
 *
 * Errors: a public entry point brackets its work with msk_h5_quiet_begin /
 * msk_h5_quiet_end so HDF5 prints nothing, and a failure becomes one
 * msk_error line "<file>: <object>: <what>[: <innermost HDF5 message>]".
 * Every helper below reports its own failure that way and returns MSK_FAIL
 * (or H5I_INVALID_HID for those that return an id).
 *
 * Reading: every call and every shape is checked before a number is
 * trusted, so a damaged or foreign file is refused rather than crashing the
 * caller. Children are opened only through hard links (soft or external
 * links would lead out of the file). */
#ifndef MSK_H5UTIL_H
#define MSK_H5UTIL_H

#include <hdf5.h>

#include <stddef.h>
#include <stdint.h>

#include "msk/error.h"

/* The file the helpers work on: its path for messages and, when writing,
 * the dataset creation property list (H5I_INVALID_HID otherwise). */
typedef struct msk_h5_file {
    const char *path;
    hid_t dcpl;
} msk_h5_file;

/* ---- errors ------------------------------------------------------------- */

/* HDF5's automatic error printing, saved and switched off for one public
 * call; msk_h5_quiet_end restores it so other users of HDF5 in the process
 * keep their setting. */
typedef struct msk_h5_quiet {
    H5E_auto2_t func;
    void *data;
} msk_h5_quiet;

msk_h5_quiet msk_h5_quiet_begin(void);
void msk_h5_quiet_end(msk_h5_quiet q);

/* A failed HDF5 call: "<path>: <object>: <what>: <innermost HDF5 message>"
 * (object may be NULL, path NULL gives "(no file)"). Call it before any
 * other HDF5 call, which would clear HDF5's error stack. */
int msk_h5_fail(msk_error *err, const char *path, const char *object,
                const char *fmt, ...) __attribute__((format(printf, 4, 5)));

/* A problem found by the caller (wrong shape, bad argument): the same line
 * without HDF5's message. */
int msk_h5_error(msk_error *err, const char *path, const char *object,
                 const char *fmt, ...) __attribute__((format(printf, 4, 5)));

/* ---- small utilities ---------------------------------------------------- */

/* A list of n strings in one allocation: the pointer array, then `chars`
 * bytes for the text. One free() releases it. NULL on overflow or when out
 * of memory. */
char **msk_h5_strlist_alloc(size_t n, size_t chars);

/* Close an id unless it is negative, and set it to H5I_INVALID_HID. */
void msk_h5_close_object(hid_t *id);
void msk_h5_close_attribute(hid_t *id);
void msk_h5_close_space(hid_t *id);
void msk_h5_close_type(hid_t *id);
void msk_h5_close_plist(hid_t *id);

/* Fixed-length string type of `size` bytes (at least 1). */
hid_t msk_h5_string_type(size_t size, H5T_cset_t cset, H5T_str_t pad);

/* ---- one dataset or attribute, whichever -------------------------------- */

/* Attributes and datasets are read and written the same way; this pairs an
 * id with its kind so the string and number helpers serve both. */
typedef struct msk_h5_item {
    hid_t id;
    int is_attribute;
} msk_h5_item;

hid_t msk_h5_item_type(msk_h5_item it);
hid_t msk_h5_item_space(msk_h5_item it);
herr_t msk_h5_item_read(msk_h5_item it, hid_t memtype, void *buf);
herr_t msk_h5_item_write(msk_h5_item it, hid_t memtype, const void *buf);
void msk_h5_item_close(msk_h5_item *it);

/* Describes an item in messages: "/a/b" for a dataset, "/a/b attribute 'c'"
 * for an attribute of /a/b. Returns buf. */
const char *msk_h5_label(char *buf, size_t size, const char *object,
                         const char *name, int is_attribute);

/* ---- files -------------------------------------------------------------- */

/* HDF5 locks files it opens; where the filesystem has no locks (some network
 * filesystems) that would refuse every file, so missing locks are ignored. */
herr_t msk_h5_tolerate_missing_locks(hid_t fapl);

/* Property lists that make the bytes a function of the content alone: fcpl
 * (root group untimed), fapl (libver v1.8..v1.8, strong close, no sieve
 * buffer, missing locks tolerated), gcpl (untimed; may be NULL) and dcpl
 * (untimed, contiguous, allocated at creation, no fill values). On failure
 * the caller closes whatever was made (all ids start as H5I_INVALID_HID). */
herr_t msk_h5_write_plists(hid_t *fcpl, hid_t *fapl, hid_t *gcpl, hid_t *dcpl);

/* Creates (truncates) path and, when bytes > 0, tries to reserve that many
 * bytes in it before HDF5 sees it: a file that cannot be made, or a full
 * disk, is reported with the system's words, and HDF5 never starts a file it
 * cannot write (a failed H5Fcreate leaks inside HDF5 1.10 and garbles its
 * exit). H5Fcreate then truncates it again. Filesystems without fallocate
 * support: no reservation. */
int msk_h5_probe_create(const char *path, uint64_t bytes, msk_error *err);

/* Before HDF5 sees a file to read: plain stdio first, so a missing or
 * unreadable file gets the system's words, then H5Fis_hdf5. */
int msk_h5_probe(const char *path, msk_error *err);

/* Opens path read-only (strong close degree, missing locks tolerated). */
hid_t msk_h5_open_readonly(const char *path, msk_error *err);

/* The root attributes `format` (a string) and `format_version` (an integer)
 * must be `format` and `version`; `what` names the kind of file in messages
 * ("not a morphosim <what> file ..."). */
int msk_h5_check_format(const msk_h5_file *f, hid_t file, const char *format,
                        int version, const char *what, msk_error *err);

/* ---- writing ------------------------------------------------------------ */

/* Creates attribute or dataset `name` of loc with the given file type and
 * shape (rank 0: scalar) and writes buf, which holds the whole content in
 * memtype. Datasets use f->dcpl. */
int msk_h5_write_item(const msk_h5_file *f, hid_t loc, const char *object,
                      const char *name, int is_attribute, hid_t filetype,
                      hid_t memtype, int rank, const hsize_t *dims,
                      const void *buf, msk_error *err);

/* n strings (n == 0 with scalar: one string s[0] as a scalar) as one
 * fixed-length NUL-padded string item, sized to the longest. */
int msk_h5_write_strings(const msk_h5_file *f, hid_t loc, const char *object,
                         const char *name, int is_attribute, int scalar,
                         size_t n, const char *const *s, msk_error *err);

int msk_h5_write_string_attribute(const msk_h5_file *f, hid_t loc,
                                  const char *object, const char *name,
                                  const char *value, msk_error *err);
int msk_h5_write_string_array_attribute(const msk_h5_file *f, hid_t loc,
                                        const char *object, const char *name,
                                        size_t n, const char *const *s,
                                        msk_error *err);
int msk_h5_write_string_dataset(const msk_h5_file *f, hid_t loc,
                                const char *object, const char *name, size_t n,
                                const char *const *s, msk_error *err);
int msk_h5_write_scalar_attribute(const msk_h5_file *f, hid_t loc,
                                  const char *object, const char *name,
                                  hid_t filetype, hid_t memtype,
                                  const void *value, msk_error *err);

/* A dataset of the given shape (f->dcpl), to be written later. */
hid_t msk_h5_create_dataset(const msk_h5_file *f, hid_t loc, const char *object,
                            const char *name, hid_t filetype, int rank,
                            const hsize_t *dims, msk_error *err);

/* ---- reading ------------------------------------------------------------ */

/* Opens child `name` of loc (a group or dataset) after checking that it
 * exists as a hard link. */
hid_t msk_h5_open_child(const msk_h5_file *f, hid_t loc, const char *object,
                        const char *name, int is_group, msk_error *err);

msk_h5_item msk_h5_open_attribute(const msk_h5_file *f, hid_t loc,
                                  const char *object, const char *name,
                                  msk_error *err);

/* Type class and shape of an item: rank must be `rank` (a scalar counts as
 * rank 1 with one element when rank is 1); dims[0..rank) receive the
 * extents. */
int msk_h5_item_shape(const msk_h5_file *f, msk_h5_item it, const char *label,
                      H5T_class_t expected, int rank, hsize_t *dims,
                      msk_error *err);

/* Type class and shape of an item of any rank up to maxrank: *rank receives
 * the rank (0 for a scalar), dims[0..*rank) the extents. */
int msk_h5_item_extent(const msk_h5_file *f, msk_h5_item it, const char *label,
                       H5T_class_t expected, int maxrank, int *rank,
                       hsize_t *dims, msk_error *err);

/* Reads a string item (fixed- or variable-length) into a strlist of *n
 * strings. A scalar is one string. */
int msk_h5_read_strings(const msk_h5_file *f, msk_h5_item it, const char *label,
                        size_t *n, char ***out, msk_error *err);

/* Attribute `name` of loc as exactly `expected` strings (a single string when
 * scalar is set); *out is a strlist. */
int msk_h5_read_string_attribute(const msk_h5_file *f, hid_t loc,
                                 const char *object, const char *name,
                                 int scalar, size_t expected, char ***out,
                                 msk_error *err);

/* A scalar integer attribute, converted to memtype (e.g. int64 or uint64). */
int msk_h5_read_integer_attribute(const msk_h5_file *f, hid_t loc,
                                  const char *object, const char *name,
                                  hid_t memtype, void *out, msk_error *err);

/* A scalar floating-point attribute, as a double. */
int msk_h5_read_double_attribute(const msk_h5_file *f, hid_t loc,
                                 const char *object, const char *name,
                                 double *out, msk_error *err);

/* A one-dimensional floating-point attribute of exactly n entries, as
 * doubles. */
int msk_h5_read_double_array_attribute(const msk_h5_file *f, hid_t loc,
                                       const char *object, const char *name,
                                       size_t n, double *out, msk_error *err);

/* Opens dataset `name` of loc and checks its class and rank; dims receive
 * the extents. */
hid_t msk_h5_open_array(const msk_h5_file *f, hid_t loc, const char *object,
                        const char *name, H5T_class_t cls, int rank,
                        hsize_t *dims, msk_error *err);

/* Reads a whole small dataset (already shape-checked) in memtype. */
int msk_h5_read_whole(const msk_h5_file *f, hid_t dset, const char *label,
                      hid_t memtype, void *buf, msk_error *err);

/* "<label>: expected <expected> <what>, found <found>" unless equal. */
int msk_h5_expect_extent(const msk_h5_file *f, const char *label,
                         const char *what, hsize_t found, hsize_t expected,
                         msk_error *err);

#endif
