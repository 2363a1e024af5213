/* osim.c - OpenSim 4.x .osim reader and scaled-model writer (libxml2).
 *
 * The reader walks the document tree and fills an msk_model; whatever it does
 * not understand that could change the geometry (wrap objects, constraints
 * other than a CoordinateCouplerConstraint with one independent coordinate,
 * other joints, functions or path points) is refused with "file:line:
 * message" rather than silently ignored, so a model that loads is a model
 * whose geometry is reproduced exactly. Forces with a GeometryPath that are
 * not the supported muscles are read as path forces: geometry only.
 *
 * The writer re-reads the source document and changes only numbers (and adds
 * MultiplierFunction wrappers), so that comments, display properties and every
 * component this library ignores survive a scale round trip.
 *
 * Thread safety: every parse uses its own parser context and reports errors
 * through it (no global error handlers); nothing is printed. */
#define _POSIX_C_SOURCE 200809L

#include "msk/osim.h"
#include "msk/function.h"
#include "msk/tsv.h"
#include "model_build.h"

#include <libxml/parser.h>
#include <libxml/tree.h>
#include <libxml/xmlerror.h>

#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#define NAME_LEN 256   /* longest name attribute accepted, with the NUL   */
#define TEXT_LEN 1024  /* longest socket path / flag text accepted        */
#define DESC_LEN (NAME_LEN + 64)

/* No network, no external entities (not loading the DTD, not substituting
   entities), no messages on stderr; line numbers beyond 65535 kept. */
#define XML_OPTIONS \
    (XML_PARSE_NONET | XML_PARSE_NOERROR | XML_PARSE_NOWARNING | XML_PARSE_BIG_LINES)

enum { OPTIONAL = 0, REQUIRED = 1 };

/* Shared by reader and writer: where messages point, and what is filled. */
typedef struct ctx {
    const char *file;      /* document name for messages                   */
    msk_error *err;
    msk_model *m;          /* reader: the model being filled               */
    const msk_model *sm;   /* writer: the scaled model whose numbers go out */
    int cap_body, cap_joint, cap_coord, cap_coupler, cap_point, cap_muscle, cap_path_force;
    int cap_geom, cap_contact, cap_marker;
} ctx;

static const char *const AXIS_NAMES[6] = {
    "rotation1", "rotation2", "rotation3",
    "translation1", "translation2", "translation3"
};

/* ======================================================================
 * Messages
 * ====================================================================== */

static int fail(ctx *c, const xmlNode *at, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));

/* Messages are one line: names and text quoted from the document (and
   libxml2's own messages) may hold newlines or tabs. */
static void one_line(char *s)
{
    for (; *s; s++)
        if ((unsigned char)*s < 0x20) *s = ' ';
}

static int fail(ctx *c, const xmlNode *at, const char *fmt, ...)
{
    char msg[900];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    one_line(msg);
    if (at) return msk_error_set(c->err, "%s:%ld: %s", c->file, xmlGetLineNo(at), msg);
    return msk_error_set(c->err, "%s: %s", c->file, msg);
}

/* "Type 'name'" (or just "Type") of an element, for messages. */
static const char *describe(const xmlNode *n, char *buf, size_t size)
{
    xmlChar *v = xmlGetProp(n, BAD_CAST "name");
    if (v && *v) snprintf(buf, size, "%s '%.*s'", (const char *)n->name, NAME_LEN, (const char *)v);
    else snprintf(buf, size, "%s", (const char *)n->name);
    xmlFree(v);
    return buf;
}

/* Errors of the model-building helpers carry no position: add it. */
static int prefix(ctx *c, const xmlNode *at)
{
    return msk_error_prefix(c->err, "%s:%ld: ", c->file, at ? xmlGetLineNo(at) : 0L);
}

/* ======================================================================
 * Tree helpers
 * ====================================================================== */

static int is(const xmlNode *n, const char *name)
{
    return n && n->type == XML_ELEMENT_NODE && strcmp((const char *)n->name, name) == 0;
}

static xmlNode *elem_from(xmlNode *n)
{
    while (n && n->type != XML_ELEMENT_NODE) n = n->next;
    return n;
}

static xmlNode *first_elem(const xmlNode *parent)
{
    return parent ? elem_from(parent->children) : NULL;
}

static xmlNode *next_elem(const xmlNode *n) { return elem_from(n->next); }

static xmlNode *child(const xmlNode *parent, const char *name)
{
    for (xmlNode *e = first_elem(parent); e; e = next_elem(e))
        if (is(e, name)) return e;
    return NULL;
}

/* The <objects> of a Model-level set such as BodySet (NULL if absent). */
static xmlNode *set_objects(const xmlNode *model, const char *set)
{
    return child(child(model, set), "objects");
}

/* Iterative (bounded stack) search of the subtree below top. */
static int has_descendant(const xmlNode *top, const char *name)
{
    const xmlNode *n = top->children;
    while (n && n != top) {
        if (is(n, name)) return 1;
        if (n->type == XML_ELEMENT_NODE && n->children) { n = n->children; continue; }
        while (n != top && !n->next) n = n->parent;
        if (n != top) n = n->next;
    }
    return 0;
}

static int is_ws(char ch) { return ch == ' ' || ch == '\t' || ch == '\n' || ch == '\r'; }

static int ieq(const char *a, const char *b)
{
    for (; *a && *b; a++, b++) {
        char x = *a >= 'A' && *a <= 'Z' ? (char)(*a + 32) : *a;
        char y = *b >= 'A' && *b <= 'Z' ? (char)(*b + 32) : *b;
        if (x != y) return 0;
    }
    return *a == *b;
}

/* Copies attribute `attr` of n into buf (NAME_LEN bytes); "" when absent. */
static int get_attr(ctx *c, const xmlNode *n, const char *attr, char *buf)
{
    buf[0] = 0;
    xmlChar *v = xmlGetProp(n, BAD_CAST attr);
    if (!v) return MSK_OK;
    size_t len = strlen((const char *)v);
    if (len >= NAME_LEN) {
        xmlFree(v);
        return fail(c, n, "%s: attribute '%s' is longer than %d characters",
                    (const char *)n->name, attr, NAME_LEN - 1);
    }
    memcpy(buf, v, len + 1);
    xmlFree(v);
    return MSK_OK;
}

static int get_name(ctx *c, const xmlNode *n, char *buf, int required)
{
    if (get_attr(c, n, "name", buf)) return MSK_FAIL;
    if (required && !buf[0]) return fail(c, n, "%s without a name", (const char *)n->name);
    return MSK_OK;
}

/* Trimmed text of element el into buf (TEXT_LEN bytes); "" when el is NULL. */
static int get_text(ctx *c, const xmlNode *el, char *buf)
{
    buf[0] = 0;
    if (!el) return MSK_OK;
    xmlChar *v = xmlNodeGetContent(el);
    if (!v) return fail(c, el, "out of memory");
    const char *s = (const char *)v;
    while (is_ws(*s)) s++;
    size_t len = strlen(s);
    while (len && is_ws(s[len - 1])) len--;
    if (len >= TEXT_LEN) {
        xmlFree(v);
        return fail(c, el, "<%s>: text longer than %d characters", (const char *)el->name,
                    TEXT_LEN - 1);
    }
    memcpy(buf, s, len);
    buf[len] = 0;
    xmlFree(v);
    return MSK_OK;
}

/* The part of a socket path after its last '/' ("/jointset/knee_r/knee_angle_r"
   names coordinate knee_angle_r). */
static const char *last_component(const char *path)
{
    const char *s = strrchr(path, '/');
    return s ? s + 1 : path;
}

/* ======================================================================
 * Numbers
 * ====================================================================== */

/* Parses the whitespace-separated numbers of element el (field `field` of
   owner), stores the first `cap` in out and counts all of them. */
static int parse_numbers(ctx *c, const xmlNode *owner, const xmlNode *el, const char *field,
                         double *out, int cap, int *count)
{
    char d[DESC_LEN];
    xmlChar *v = xmlNodeGetContent(el);
    if (!v) return fail(c, el, "out of memory");
    char *s = (char *)v;
    int n = 0, rc = MSK_OK;
    for (;;) {
        while (is_ws(*s)) s++;
        if (!*s) break;
        char *end = s;
        while (*end && !is_ws(*end)) end++;
        char save = *end;
        *end = 0;   /* the content is our copy: terminate the token in place */
        double x;
        if (msk_parse_double(s, &x) != MSK_OK) {
            rc = fail(c, el, "%s: field '%s': '%.40s' is not a number",
                      describe(owner, d, sizeof d), field, s);
            break;
        }
        *end = save;
        if (n < cap) out[n] = x;
        n++;
        s = end;
    }
    xmlFree(v);
    *count = n;
    return rc;
}

/* Exactly n numbers from owner's child element `field` into out.
   Returns 1 when read, 0 when absent and optional (out untouched), or
   MSK_FAIL. */
static int read_numbers(ctx *c, const xmlNode *owner, const char *field, int n, double *out,
                        int required)
{
    char d[DESC_LEN];
    const xmlNode *el = child(owner, field);
    if (!el) {
        if (!required) return 0;
        return fail(c, owner, "%s: field '%s' is missing", describe(owner, d, sizeof d), field);
    }
    int count;
    if (parse_numbers(c, owner, el, field, out, n, &count)) return MSK_FAIL;
    if (count != n)
        return fail(c, el, "%s: field '%s': expected %d number%s, got %d",
                    describe(owner, d, sizeof d), field, n, n == 1 ? "" : "s", count);
    return 1;
}

/* All numbers (at least min) of owner's required child `field`, in a new
   array the caller frees. */
static int read_array(ctx *c, const xmlNode *owner, const char *field, int min, double **out,
                      int *count)
{
    char d[DESC_LEN];
    *out = NULL;
    *count = 0;
    const xmlNode *el = child(owner, field);
    if (!el) return fail(c, owner, "%s: field '%s' is missing", describe(owner, d, sizeof d), field);
    int n;
    if (parse_numbers(c, owner, el, field, NULL, 0, &n)) return MSK_FAIL;
    if (n < min)
        return fail(c, el, "%s: field '%s': expected at least %d number%s, got %d",
                    describe(owner, d, sizeof d), field, min, min == 1 ? "" : "s", n);
    double *a = malloc(sizeof *a * (size_t)n);
    if (!a) return fail(c, el, "out of memory");
    if (parse_numbers(c, owner, el, field, a, n, &n)) { free(a); return MSK_FAIL; }
    *out = a;
    *count = n;
    return MSK_OK;
}

typedef struct num_field {
    const char *name;
    int n;
    double *out;
    int required;
} num_field;

static int read_fields(ctx *c, const xmlNode *owner, const num_field *f, int count)
{
    for (int i = 0; i < count; i++)
        if (read_numbers(c, owner, f[i].name, f[i].n, f[i].out, f[i].required) < 0)
            return MSK_FAIL;
    return MSK_OK;
}

/* Optional true/false flag; *out keeps its default when absent. */
static int read_bool(ctx *c, const xmlNode *owner, const char *name, int *out)
{
    char t[TEXT_LEN], d[DESC_LEN];
    const xmlNode *el = child(owner, name);
    if (!el) return MSK_OK;
    if (get_text(c, el, t)) return MSK_FAIL;
    if (ieq(t, "true") || strcmp(t, "1") == 0) *out = 1;
    else if (ieq(t, "false") || strcmp(t, "0") == 0) *out = 0;
    else return fail(c, el, "%s: field '%s': '%.40s' is not true or false",
                     describe(owner, d, sizeof d), name, t);
    return MSK_OK;
}

/* ======================================================================
 * Model growth and lookups
 * ====================================================================== */

/* A zeroed slot at index `count` of the array *arrayp, grown as needed;
   NULL (error set) when out of memory. arrayp is the address of one of the
   model's array pointers (copied with memcpy to stay clear of aliasing). */
static void *grow(ctx *c, void *arrayp, int count, int *cap, size_t size)
{
    void *a;
    memcpy(&a, arrayp, sizeof a);
    if (count >= *cap) {
        if (*cap > INT_MAX / 4) { fail(c, NULL, "too many elements"); return NULL; }
        int ncap = *cap ? 2 * *cap : 16;
        void *p = realloc(a, (size_t)ncap * size);
        if (!p) { fail(c, NULL, "out of memory"); return NULL; }
        a = p;
        memcpy(arrayp, &a, sizeof a);
        *cap = ncap;
    }
    char *slot = (char *)a + (size_t)count * size;
    memset(slot, 0, size);
    return slot;
}

static int add_name(ctx *c, const xmlNode *at, const char *s, int *off)
{
    int o = msk_model_add_name(c->m, s);
    if (o < 0) return fail(c, at, "out of memory");
    *off = o;
    return MSK_OK;
}

static int find_geometry(const msk_model *m, const char *name)
{
    for (int i = 0; i < m->ngeometry; i++)
        if (strcmp(MSK_NAME(m, m->geometry[i].name), name) == 0) return i;
    return -1;
}

static int find_marker(const msk_model *m, const char *name)
{
    for (int i = 0; i < m->nmarker; i++)
        if (strcmp(MSK_NAME(m, m->markers[i].name), name) == 0) return i;
    return -1;
}

/* Body named by a frame socket: "/ground", "/bodyset/NAME" or a bare body
   name. Other paths (offset frames, relative paths) are not supported. */
static int resolve_body(ctx *c, const xmlNode *at, const char *who, const char *path, int *body)
{
    const char *name = path;
    if (strcmp(path, "/ground") == 0) { *body = 0; return MSK_OK; }
    if (strncmp(path, "/bodyset/", 9) == 0) name = path + 9;
    if (!*name || strchr(name, '/'))
        return fail(c, at, "%s: unsupported frame path '%s' (expected /bodyset/NAME or /ground)",
                    who, path);
    *body = msk_model_body(c->m, name);
    if (*body < 0) return fail(c, at, "%s: unknown body '%s'", who, path);
    return MSK_OK;
}

/* Body of owner's required frame socket element `socket`. */
static int socket_body(ctx *c, const xmlNode *owner, const char *socket, int *body)
{
    char path[TEXT_LEN], d[DESC_LEN];
    const xmlNode *el = child(owner, socket);
    describe(owner, d, sizeof d);
    if (get_text(c, el, path)) return MSK_FAIL;
    if (!path[0]) return fail(c, el ? el : owner, "%s: %s is missing", d, socket);
    return resolve_body(c, el, d, path, body);
}

/* Coordinate of owner's socket element `socket` (a path whose last component
   names it); -1 when absent or empty and not required. */
static int socket_coordinate(ctx *c, const xmlNode *owner, const char *socket, int required,
                             int *coord)
{
    char path[TEXT_LEN], d[DESC_LEN];
    const xmlNode *el = child(owner, socket);
    *coord = -1;
    if (get_text(c, el, path)) return MSK_FAIL;
    if (!path[0]) {
        if (!required) return MSK_OK;
        return fail(c, el ? el : owner, "%s: %s is missing", describe(owner, d, sizeof d), socket);
    }
    *coord = msk_model_coordinate(c->m, last_component(path));
    if (*coord < 0)
        return fail(c, el, "%s: unknown coordinate '%s'", describe(owner, d, sizeof d), path);
    return MSK_OK;
}

/* Wrapping is not implemented: a wrap object anywhere refuses the model. */
static int check_no_wraps(ctx *c, const xmlNode *frame)
{
    char a[DESC_LEN], b[DESC_LEN];
    const xmlNode *w = first_elem(child(child(frame, "WrapObjectSet"), "objects"));
    if (!w) return MSK_OK;
    return fail(c, w, "wrap object %s on %s is not supported (wrapping is not implemented)",
                describe(w, a, sizeof a), describe(frame, b, sizeof b));
}

/* ======================================================================
 * Functions
 * ====================================================================== */

static int x_increasing(ctx *c, const xmlNode *fe, const char *where, const double *x, int n)
{
    for (int i = 1; i < n; i++)
        if (!(x[i] > x[i - 1]))
            return fail(c, fe, "SimmSpline in %s: x must be strictly increasing (x[%d] = %.17g, x[%d] = %.17g)",
                        where, i - 1, x[i - 1], i, x[i]);
    return MSK_OK;
}

/* A Constant, LinearFunction, PolynomialFunction or SimmSpline element. */
static int read_plain_function(ctx *c, const xmlNode *fe, const char *where, double scale,
                               int has_multiplier, int *index)
{
    double *a = NULL, *b = NULL, value = 0;
    int n = 0, nb = 0, rc = MSK_FAIL;
    msk_function_type type;
    if (is(fe, "Constant")) {
        type = MSK_FN_CONSTANT;
        if (read_numbers(c, fe, "value", 1, &value, OPTIONAL) < 0) return MSK_FAIL;
    } else if (is(fe, "LinearFunction") || is(fe, "PolynomialFunction")) {
        type = is(fe, "LinearFunction") ? MSK_FN_LINEAR : MSK_FN_POLYNOMIAL;
        if (read_array(c, fe, "coefficients", 1, &a, &n)) return MSK_FAIL;
        if (type == MSK_FN_LINEAR && n != 2) {
            fail(c, child(fe, "coefficients"),
                 "LinearFunction in %s: field 'coefficients': expected 2 numbers, got %d", where, n);
            goto done;
        }
    } else if (is(fe, "SimmSpline")) {
        type = MSK_FN_SIMMSPLINE;
        if (read_array(c, fe, "x", 2, &a, &n) || read_array(c, fe, "y", 2, &b, &nb)) goto done;
        if (n != nb) {
            fail(c, fe, "SimmSpline in %s: %d x values but %d y values", where, n, nb);
            goto done;
        }
        if (x_increasing(c, fe, where, a, n)) goto done;
    } else {
        return fail(c, fe, "unsupported function type '%s' in %s", (const char *)fe->name, where);
    }
    *index = msk_model_add_function(c->m, type, type == MSK_FN_CONSTANT ? 1 : n,
                                    type == MSK_FN_CONSTANT ? &value : a, b, scale,
                                    has_multiplier, c->err);
    rc = *index < 0 ? prefix(c, fe) : MSK_OK;
done:
    free(a);
    free(b);
    return rc;
}

/* The single element child of el, which must hold exactly one. */
static int only_child(ctx *c, const xmlNode *el, const char *where, xmlNode **out)
{
    xmlNode *e = first_elem(el);
    if (!e || next_elem(e))
        return fail(c, el, "<%s> in %s must contain exactly one function element",
                    (const char *)el->name, where);
    *out = e;
    return MSK_OK;
}

/* A function element, possibly one MultiplierFunction around a plain one
   (whose scale the model folds into msk_function.scale). */
static int read_function(ctx *c, const xmlNode *fe, const char *where, int *index)
{
    double scale = 1;
    if (!is(fe, "MultiplierFunction")) return read_plain_function(c, fe, where, 1, 0, index);
    xmlNode *fn = child(fe, "function"), *inner;
    if (!fn) return fail(c, fe, "MultiplierFunction in %s has no <function>", where);
    if (only_child(c, fn, where, &inner)) return MSK_FAIL;
    if (is(inner, "MultiplierFunction"))
        return fail(c, inner, "nested MultiplierFunction in %s is not supported", where);
    if (read_numbers(c, fe, "scale", 1, &scale, OPTIONAL) < 0) return MSK_FAIL;
    return read_plain_function(c, inner, where, scale, 1, index);
}

/* OpenSim's SpatialTransform::connectToJoint gives an axis without a function
   LinearFunction(1, 0) of its coordinate, or Constant(0) if it has none. */
static int add_default_function(ctx *c, const xmlNode *at, int linear, int *index)
{
    static const double lin[2] = { 1, 0 }, zero[1] = { 0 };
    *index = linear ? msk_model_add_function(c->m, MSK_FN_LINEAR, 2, lin, NULL, 1, 0, c->err)
                    : msk_model_add_function(c->m, MSK_FN_CONSTANT, 1, zero, NULL, 1, 0, c->err);
    return *index < 0 ? prefix(c, at) : MSK_OK;
}

/* ======================================================================
 * Bodies
 * ====================================================================== */

static int read_ground(ctx *c, const xmlNode *model)
{
    const xmlNode *g = child(model, "Ground");
    char name[NAME_LEN];
    strcpy(name, "ground");
    if (g) {
        if (get_name(c, g, name, OPTIONAL) || check_no_wraps(c, g)) return MSK_FAIL;
        if (!name[0]) strcpy(name, "ground");
    }
    msk_body *b = grow(c, &c->m->bodies, 0, &c->cap_body, sizeof *b);
    if (!b) return MSK_FAIL;
    c->m->nbody = 1;
    b->parent = b->joint = -1;
    b->scale[0] = b->scale[1] = b->scale[2] = 1;
    return add_name(c, g, name, &b->name);
}

static int read_body(ctx *c, xmlNode *be)
{
    msk_model *m = c->m;
    char name[NAME_LEN];
    msk_body b;
    memset(&b, 0, sizeof b);
    if (!is(be, "Body"))
        return fail(c, be, "unsupported element <%s> in BodySet (only Body)", (const char *)be->name);
    if (get_name(c, be, name, REQUIRED) || check_no_wraps(c, be)) return MSK_FAIL;
    if (msk_model_body(m, name) >= 0) return fail(c, be, "duplicate body name '%s'", name);
    const num_field f[] = {
        { "mass", 1, &b.mass, REQUIRED },
        { "mass_center", 3, b.com, REQUIRED },
        { "inertia", 6, b.inertia, REQUIRED },
    };
    if (read_fields(c, be, f, 3)) return MSK_FAIL;
    if (b.mass < 0) return fail(c, child(be, "mass"), "Body '%s': negative mass", name);
    b.parent = b.joint = -1;
    b.scale[0] = b.scale[1] = b.scale[2] = 1;
    if (add_name(c, be, name, &b.name)) return MSK_FAIL;
    msk_body *slot = grow(c, &m->bodies, m->nbody, &c->cap_body, sizeof *slot);
    if (!slot) return MSK_FAIL;
    *slot = b;
    m->nbody++;
    return MSK_OK;
}

/* ======================================================================
 * Joints
 * ====================================================================== */

/* The frame called `name` in the joint's own <frames> (names such as
   pelvis_offset recur in several joints), or NULL. */
static xmlNode *find_frame(const xmlNode *je, const char *name)
{
    for (xmlNode *f = first_elem(child(je, "frames")); f; f = next_elem(f)) {
        xmlChar *v = xmlGetProp(f, BAD_CAST "name");
        int match = v && strcmp((const char *)v, name) == 0;
        xmlFree(v);
        if (match) return f;
    }
    return NULL;
}

/* Body and offset (X_PF or X_BM) of a joint socket: a PhysicalOffsetFrame of
   the joint, or a body directly (identity offset). */
static int read_joint_frame(ctx *c, const xmlNode *je, const char *jname, const char *socket,
                            int *body, double pos[3], double ori[3], double rot[9])
{
    char path[TEXT_LEN], parent[TEXT_LEN], who[DESC_LEN];
    const xmlNode *se = child(je, socket);
    if (get_text(c, se, path)) return MSK_FAIL;
    snprintf(who, sizeof who, "joint '%s'", jname);
    if (!path[0]) return fail(c, se ? se : je, "%s: %s is missing", who, socket);
    const xmlNode *fr = find_frame(je, path);
    if (!fr) {
        if (!strchr(path, '/') && msk_model_body(c->m, path) < 0)
            return fail(c, se, "%s: %s '%s' is neither a frame of the joint nor a body", who,
                        socket, path);
        if (resolve_body(c, se, who, path, body)) return MSK_FAIL;
    } else {
        if (!is(fr, "PhysicalOffsetFrame"))
            return fail(c, fr, "%s: unsupported frame type '%s' ('%s')", who,
                        (const char *)fr->name, path);
        describe(fr, who, sizeof who);
        const xmlNode *pe = child(fr, "socket_parent");
        if (get_text(c, pe, parent) || check_no_wraps(c, fr)) return MSK_FAIL;
        if (!parent[0]) return fail(c, fr, "%s: socket_parent is missing", who);
        /* "x_offset" or "../x_offset": a sibling frame, not a body */
        if (strncmp(parent, "/bodyset/", 9) != 0 && strcmp(parent, "/ground") != 0 &&
            find_frame(je, last_component(parent)))
            return fail(c, pe, "%s: attached to offset frame '%s' (offset frames of offset frames are not supported)",
                        who, parent);
        if (resolve_body(c, pe, who, parent, body)) return MSK_FAIL;
        if (read_numbers(c, fr, "translation", 3, pos, OPTIONAL) < 0 ||
            read_numbers(c, fr, "orientation", 3, ori, OPTIONAL) < 0)
            return MSK_FAIL;
    }
    msk_rotation_xyz(ori, rot);
    return MSK_OK;
}

/* Reversed joints swap the roles of parent and child; not supported. */
static int check_not_reversed(ctx *c, const xmlNode *je, const char *jname)
{
    char t[TEXT_LEN];
    const xmlNode *re = child(je, "reverse");
    xmlChar *v = xmlGetProp(je, BAD_CAST "reverse");
    int rev = v && ieq((const char *)v, "true");
    xmlFree(v);
    if (!rev && re) {
        if (get_text(c, re, t)) return MSK_FAIL;
        rev = ieq(t, "true") || strcmp(t, "1") == 0;
    }
    if (rev) return fail(c, re ? re : je, "joint '%s': reversed joints are not supported", jname);
    return MSK_OK;
}

static int read_coordinate(ctx *c, xmlNode *ce, int joint)
{
    msk_model *m = c->m;
    char name[NAME_LEN];
    msk_coordinate k;
    memset(&k, 0, sizeof k);
    if (!is(ce, "Coordinate"))
        return fail(c, ce, "unsupported element <%s> in joint coordinates", (const char *)ce->name);
    if (get_name(c, ce, name, REQUIRED)) return MSK_FAIL;
    if (msk_model_coordinate(m, name) >= 0)
        return fail(c, ce, "duplicate coordinate name '%s'", name);
    k.joint = joint;
    k.range[0] = -10;   /* OpenSim's Coordinate default range */
    k.range[1] = 10;
    const num_field f[] = {
        { "default_value", 1, &k.default_value, OPTIONAL },
        { "range", 2, k.range, OPTIONAL },
    };
    if (read_fields(c, ce, f, 2) || read_bool(c, ce, "clamped", &k.clamped) ||
        read_bool(c, ce, "locked", &k.locked))
        return MSK_FAIL;
    if (k.range[0] > k.range[1])
        return fail(c, child(ce, "range"), "Coordinate '%s': range minimum exceeds maximum", name);
    if (add_name(c, ce, name, &k.name)) return MSK_FAIL;
    msk_coordinate *slot = grow(c, &m->coords, m->ncoord, &c->cap_coord, sizeof *slot);
    if (!slot) return MSK_FAIL;
    *slot = k;
    m->ncoord++;
    return MSK_OK;
}

/* The coordinate (of this joint) a TransformAxis depends on, -1 for none. */
static int axis_coordinate(ctx *c, const xmlNode *ta, const msk_joint *j, const char *where,
                           int *coord)
{
    char text[TEXT_LEN];
    const xmlNode *ce = child(ta, "coordinates");
    *coord = -1;
    if (get_text(c, ce, text)) return MSK_FAIL;
    if (!text[0]) return MSK_OK;
    size_t len = strcspn(text, " \t\r\n");
    if (text[len])
        return fail(c, ce, "%s: multi-coordinate TransformAxis not supported ('%s')", where, text);
    for (int k = j->coord_adr; k < j->coord_adr + j->ncoord; k++)
        if (strcmp(MSK_NAME(c->m, c->m->coords[k].name), text) == 0) { *coord = k; return MSK_OK; }
    return fail(c, ce, "%s: coordinate '%s' is not a coordinate of this joint", where, text);
}

/* The function element of a TransformAxis: its one element child besides
   <coordinates> and <axis>; NULL when it has none. */
static int axis_function_elem(ctx *c, const xmlNode *ta, const char *where, xmlNode **out)
{
    *out = NULL;
    for (xmlNode *e = first_elem(ta); e; e = next_elem(e)) {
        if (is(e, "coordinates") || is(e, "axis")) continue;
        if (*out) return fail(c, e, "%s: more than one function element", where);
        *out = e;
    }
    return MSK_OK;
}

static int read_transform_axis(ctx *c, const xmlNode *ta, msk_joint *j, int i, const char *where)
{
    msk_transform_axis *ax = &j->axes[i];
    xmlNode *fe;
    if (read_numbers(c, ta, "axis", 3, ax->axis, REQUIRED) < 0) return MSK_FAIL;
    double norm = sqrt(ax->axis[0] * ax->axis[0] + ax->axis[1] * ax->axis[1] +
                       ax->axis[2] * ax->axis[2]);
    if (!(norm > 0) || !isfinite(norm)) return fail(c, child(ta, "axis"), "%s: zero axis", where);
    for (int k = 0; k < 3; k++) ax->axis[k] /= norm;
    if (axis_coordinate(c, ta, j, where, &ax->coord) || axis_function_elem(c, ta, where, &fe))
        return MSK_FAIL;
    if (fe) return read_function(c, fe, where, &ax->fn);
    return add_default_function(c, ta, ax->coord >= 0, &ax->fn);
}

/* Simbody needs independent axes; CustomJoint::extendFinalizeFromProperties
   refuses collinear ones with the same tolerance. */
static int check_collinear(ctx *c, const xmlNode *at, const msk_joint *j, const char *jname)
{
    static const int pair[3][2] = { { 0, 1 }, { 0, 2 }, { 1, 2 } };
    for (int s = 0; s <= 3; s += 3)
        for (int p = 0; p < 3; p++) {
            const double *a = j->axes[s + pair[p][0]].axis, *b = j->axes[s + pair[p][1]].axis;
            double x = a[1] * b[2] - a[2] * b[1], y = a[2] * b[0] - a[0] * b[2],
                   z = a[0] * b[1] - a[1] * b[0];
            if (sqrt(x * x + y * y + z * z) < 1e-5)
                return fail(c, at, "CustomJoint '%s' has collinear axes %s and %s", jname,
                            AXIS_NAMES[s + pair[p][0]], AXIS_NAMES[s + pair[p][1]]);
        }
    return MSK_OK;
}

static int axis_index(const char *name)
{
    for (int i = 0; i < 6; i++)
        if (strcmp(name, AXIS_NAMES[i]) == 0) return i;
    return -1;
}

/* Axes given by direction index (0 x, 1 y, 2 z), each driven by
   LinearFunction(1, 0) of the joint coordinate coord[i] (in file order) or
   Constant(0) where coord is NULL or coord[i] < 0. Used for the axes a
   CustomJoint leaves out and for the joint types of a fixed mobilizer. */
static int fixed_axes(ctx *c, const xmlNode *at, msk_joint *j, const int dir[6],
                      const int present[6], const int coord[6])
{
    for (int i = 0; i < 6; i++) {
        if (present && present[i]) continue;
        msk_transform_axis *ax = &j->axes[i];
        memset(ax->axis, 0, sizeof ax->axis);
        ax->axis[dir[i]] = 1;
        ax->coord = coord && coord[i] >= 0 ? j->coord_adr + coord[i] : -1;
        if (add_default_function(c, at, ax->coord >= 0, &ax->fn)) return MSK_FAIL;
    }
    return MSK_OK;
}

static const int XYZ_XYZ[6] = { 0, 1, 2, 0, 1, 2 };

static int read_custom_axes(ctx *c, const xmlNode *je, msk_joint *j, const char *jname)
{
    const xmlNode *st = child(je, "SpatialTransform");
    int present[6] = { 0 };
    char an[NAME_LEN], where[2 * NAME_LEN + 64];
    for (xmlNode *ta = first_elem(st); ta; ta = next_elem(ta)) {
        if (!is(ta, "TransformAxis"))
            return fail(c, ta, "joint '%s': unsupported element <%s> in SpatialTransform", jname,
                        (const char *)ta->name);
        if (get_name(c, ta, an, REQUIRED)) return MSK_FAIL;
        int i = axis_index(an);
        if (i < 0)
            return fail(c, ta, "joint '%s': unknown TransformAxis '%s' (expected rotation1..3, translation1..3)",
                        jname, an);
        if (present[i]) return fail(c, ta, "joint '%s': duplicate TransformAxis '%s'", jname, an);
        present[i] = 1;
        snprintf(where, sizeof where, "joint '%s' TransformAxis '%s'", jname, an);
        if (read_transform_axis(c, ta, j, i, where)) return MSK_FAIL;
    }
    if (fixed_axes(c, je, j, XYZ_XYZ, present, NULL)) return MSK_FAIL;
    return check_collinear(c, st ? st : je, j, jname);
}

/* A joint type OpenSim builds on a fixed Simbody mobilizer, written as the six
   CustomJoint axes (rotation1..3, successive body-fixed rotations, then
   translation1..3 along F's axes): direction of each axis (0 x, 1 y, 2 z) and
   the coordinate (file order) whose value it takes, -1 for none. Indexed by
   msk_joint_type; CUSTOM reads its own axes. */
typedef struct mobilizer_axes {
    const char *element;
    int ncoord;
    int dir[6];
    int coord[6];
} mobilizer_axes;

#define NONE -1
static const mobilizer_axes MOBILIZERS[] = {
    [MSK_JOINT_CUSTOM] = { "CustomJoint", 0, { 0 }, { 0 } },
    /* Pin: rotation about the common z axis. */
    [MSK_JOINT_PIN] = { "PinJoint", 1, { 2, 0, 1, 0, 1, 2 }, { 0, NONE, NONE, NONE, NONE, NONE } },
    [MSK_JOINT_WELD] = { "WeldJoint", 0, { 0, 1, 2, 0, 1, 2 },
                         { NONE, NONE, NONE, NONE, NONE, NONE } },
    /* Universal: about x by q0, then about the new y by q1; u = qdot. */
    [MSK_JOINT_UNIVERSAL] = { "UniversalJoint", 2, { 0, 1, 2, 0, 1, 2 },
                              { 0, 1, NONE, NONE, NONE, NONE } },
    /* Slider: translation along the common x axis by q0. */
    [MSK_JOINT_SLIDER] = { "SliderJoint", 1, { 0, 1, 2, 0, 1, 2 },
                           { NONE, NONE, NONE, 0, NONE, NONE } },
    /* Planar (rz, tx, ty): R = Rz(rz), p_FM = (tx, ty, 0) along F's axes
       (RBNodePlanar::calcX_FM translates along Fx, Fy, unrotated). */
    [MSK_JOINT_PLANAR] = { "PlanarJoint", 3, { 2, 0, 1, 0, 1, 2 }, { 0, NONE, NONE, 1, 2, NONE } },
    /* Ball: OpenSim switches Simbody to Euler angles (Model::initializeState,
       setUseEulerAngles), so q are body-fixed X-Y-Z angles; u is w_FM. */
    [MSK_JOINT_BALL] = { "BallJoint", 3, { 0, 1, 2, 0, 1, 2 }, { 0, 1, 2, NONE, NONE, NONE } },
    /* Gimbal: body-fixed X-Y-Z angles, u = qdot. */
    [MSK_JOINT_GIMBAL] = { "GimbalJoint", 3, { 0, 1, 2, 0, 1, 2 }, { 0, 1, 2, NONE, NONE, NONE } },
    /* Free (rx, ry, rz, tx, ty, tz), Euler-angle mode: R = Rx Ry Rz body-fixed,
       p_FM = (tx, ty, tz) expressed in F (RBNodeFree::calcX_FM). */
    [MSK_JOINT_FREE] = { "FreeJoint", 6, { 0, 1, 2, 0, 1, 2 }, { 0, 1, 2, 3, 4, 5 } },
};
#undef NONE
#define NMOBILIZER ((int)(sizeof MOBILIZERS / sizeof MOBILIZERS[0]))

static int read_joint_axes(ctx *c, const xmlNode *je, msk_joint *j, const char *jname)
{
    if (j->type == MSK_JOINT_CUSTOM) return read_custom_axes(c, je, j, jname);
    const mobilizer_axes *mob = &MOBILIZERS[j->type];
    if (j->ncoord != mob->ncoord) {
        if (mob->ncoord == 0)
            return fail(c, je, "%s '%s' cannot have coordinates, has %d", mob->element, jname,
                        j->ncoord);
        return fail(c, je, "%s '%s' needs exactly %d coordinate%s, has %d", mob->element, jname,
                    mob->ncoord, mob->ncoord == 1 ? "" : "s", j->ncoord);
    }
    return fixed_axes(c, je, j, mob->dir, NULL, mob->coord);
}

/* EllipsoidJoint (and anything else) stays refused: its mobilizer moves M's
   origin on an ellipsoid, which six CustomJoint axes cannot express. */
static int joint_type(const xmlNode *je, msk_joint_type *t)
{
    for (int i = 0; i < NMOBILIZER; i++)
        if (is(je, MOBILIZERS[i].element)) {
            *t = (msk_joint_type)i;
            return 1;
        }
    return 0;
}

static int read_joint(ctx *c, xmlNode *je)
{
    msk_model *m = c->m;
    char name[NAME_LEN];
    msk_joint j;
    memset(&j, 0, sizeof j);
    if (get_name(c, je, name, OPTIONAL)) return MSK_FAIL;
    if (!joint_type(je, &j.type))
        return fail(c, je, "unsupported joint type '%s' (joint '%s')", (const char *)je->name, name);
    if (!name[0]) return fail(c, je, "%s without a name", (const char *)je->name);
    if (msk_model_joint(m, name) >= 0) return fail(c, je, "duplicate joint name '%s'", name);
    if (check_not_reversed(c, je, name) ||
        read_joint_frame(c, je, name, "socket_parent_frame", &j.parent_body, j.parent_pos,
                         j.parent_ori, j.parent_rot) ||
        read_joint_frame(c, je, name, "socket_child_frame", &j.child_body, j.child_pos,
                         j.child_ori, j.child_rot) ||
        add_name(c, je, name, &j.name))
        return MSK_FAIL;
    if (j.parent_body == j.child_body)
        return fail(c, je, "joint '%s': parent and child are the same body '%s'", name,
                    MSK_NAME(m, m->bodies[j.child_body].name));
    j.coord_adr = m->ncoord;
    for (xmlNode *ce = first_elem(child(je, "coordinates")); ce; ce = next_elem(ce))
        if (read_coordinate(c, ce, m->njoint)) return MSK_FAIL;
    j.ncoord = m->ncoord - j.coord_adr;
    if (read_joint_axes(c, je, &j, name)) return MSK_FAIL;
    msk_joint *slot = grow(c, &m->joints, m->njoint, &c->cap_joint, sizeof *slot);
    if (!slot) return MSK_FAIL;
    *slot = j;
    m->njoint++;
    return MSK_OK;
}

/* ======================================================================
 * Muscles, path forces and their paths
 * ====================================================================== */

static int point_type(const xmlNode *pe, msk_point_type *t)
{
    if (is(pe, "PathPoint")) *t = MSK_POINT_FIXED;
    else if (is(pe, "ConditionalPathPoint")) *t = MSK_POINT_CONDITIONAL;
    else if (is(pe, "MovingPathPoint")) *t = MSK_POINT_MOVING;
    else return 0;
    return 1;
}

static int read_moving_axes(ctx *c, const xmlNode *pe, msk_path_point *p, const char *who)
{
    char socket[32], loc[16], where[DESC_LEN + 32];
    for (int a = 0; a < 3; a++) {
        snprintf(socket, sizeof socket, "socket_%c_coordinate", 'x' + a);
        snprintf(loc, sizeof loc, "%c_location", 'x' + a);
        snprintf(where, sizeof where, "%s %s", who, loc);
        const xmlNode *le = child(pe, loc);
        xmlNode *fe;
        if (socket_coordinate(c, pe, socket, OPTIONAL, &p->move_coord[a])) return MSK_FAIL;
        if (!le) return fail(c, pe, "%s: field '%s' is missing", who, loc);
        if (only_child(c, le, where, &fe) || read_function(c, fe, where, &p->move_fn[a]))
            return MSK_FAIL;
    }
    return MSK_OK;
}

/* `kind` and `owner` name the force in messages ("muscle 'soleus_r'"). */
static int read_path_point(ctx *c, xmlNode *pe, const char *kind, const char *owner)
{
    msk_model *m = c->m;
    char name[NAME_LEN], who[DESC_LEN];
    msk_path_point p;
    memset(&p, 0, sizeof p);
    p.coord = -1;
    for (int a = 0; a < 3; a++) p.move_coord[a] = p.move_fn[a] = -1;
    if (!point_type(pe, &p.type))
        return fail(c, pe, "%s '%s': unsupported path point type '%s'", kind, owner,
                    (const char *)pe->name);
    describe(pe, who, sizeof who);
    if (get_name(c, pe, name, OPTIONAL) || socket_body(c, pe, "socket_parent_frame", &p.body))
        return MSK_FAIL;
    if (p.type != MSK_POINT_MOVING && read_numbers(c, pe, "location", 3, p.loc, REQUIRED) < 0)
        return MSK_FAIL;
    if (p.type == MSK_POINT_CONDITIONAL &&
        (socket_coordinate(c, pe, "socket_coordinate", REQUIRED, &p.coord) ||
         read_numbers(c, pe, "range", 2, p.range, REQUIRED) < 0))
        return MSK_FAIL;
    if (p.type == MSK_POINT_MOVING && read_moving_axes(c, pe, &p, who)) return MSK_FAIL;
    if (add_name(c, pe, name, &p.name)) return MSK_FAIL;
    msk_path_point *slot = grow(c, &m->points, m->npoint, &c->cap_point, sizeof *slot);
    if (!slot) return MSK_FAIL;
    *slot = p;
    m->npoint++;
    return MSK_OK;
}

static int muscle_type(const xmlNode *fe, msk_muscle_type *t)
{
    if (is(fe, "Thelen2003Muscle")) *t = MSK_MUSCLE_THELEN2003;
    else if (is(fe, "Millard2012EquilibriumMuscle")) *t = MSK_MUSCLE_MILLARD2012;
    else if (is(fe, "DeGrooteFregly2016Muscle")) *t = MSK_MUSCLE_DEGROOTE2016;
    else return 0;
    return 1;
}

/* The <objects> of a muscle's path point set (NULL if absent). */
static xmlNode *path_points(const xmlNode *fe)
{
    return child(child(child(fe, "GeometryPath"), "PathPointSet"), "objects");
}

/* Muscles and path forces share one name space: `sampler eval --muscles`
   names either. */
static int unique_force_name(ctx *c, const xmlNode *fe, const char *name)
{
    if (msk_model_muscle(c->m, name) >= 0) return fail(c, fe, "duplicate muscle name '%s'", name);
    if (msk_model_path_force(c->m, name) >= 0) return fail(c, fe, "duplicate path force name '%s'", name);
    return MSK_OK;
}

/* The GeometryPath of force fe: its points appended to m->points. */
static int read_geometry_path(ctx *c, xmlNode *fe, const char *kind, const char *name, msk_path *path)
{
    msk_model *m = c->m;
    char d[DESC_LEN];
    const xmlNode *gp = child(fe, "GeometryPath");
    if (!gp) return fail(c, fe, "%s has no GeometryPath", describe(fe, d, sizeof d));
    const xmlNode *pw = first_elem(child(child(gp, "PathWrapSet"), "objects"));
    if (pw)
        return fail(c, pw, "%s '%s': path wrap %s is not supported (wrapping is not implemented)",
                    kind, name, describe(pw, d, sizeof d));
    path->point_adr = m->npoint;
    for (xmlNode *pe = first_elem(path_points(fe)); pe; pe = next_elem(pe))
        if (read_path_point(c, pe, kind, name)) return MSK_FAIL;
    path->npoint = m->npoint - path->point_adr;
    if (path->npoint < 2)
        return fail(c, gp, "%s '%s' has %d path point%s (needs at least 2)", kind, name, path->npoint,
                    path->npoint == 1 ? "" : "s");
    return MSK_OK;
}

static int read_muscle(ctx *c, xmlNode *fe, msk_muscle_type type)
{
    msk_model *m = c->m;
    char name[NAME_LEN];
    msk_muscle mu;
    memset(&mu, 0, sizeof mu);
    if (get_name(c, fe, name, REQUIRED) || unique_force_name(c, fe, name)) return MSK_FAIL;
    mu.type = type;
    mu.v_max = 10;   /* class default; absent in most models */
    const num_field f[] = {
        { "max_isometric_force", 1, &mu.f_iso, REQUIRED },
        { "optimal_fiber_length", 1, &mu.l_opt, REQUIRED },
        { "tendon_slack_length", 1, &mu.l_ts, REQUIRED },
        { "pennation_angle_at_optimal", 1, &mu.pennation, REQUIRED },
        { "max_contraction_velocity", 1, &mu.v_max, OPTIONAL },
    };
    if (read_fields(c, fe, f, 5) || read_geometry_path(c, fe, "muscle", name, &mu.path) ||
        add_name(c, fe, name, &mu.name))
        return MSK_FAIL;
    msk_muscle *slot = grow(c, &m->muscles, m->nmuscle, &c->cap_muscle, sizeof *slot);
    if (!slot) return MSK_FAIL;
    *slot = mu;
    m->nmuscle++;
    return MSK_OK;
}

static msk_path_force_type path_force_type(const xmlNode *fe)
{
    if (is(fe, "PathActuator")) return MSK_PATH_ACTUATOR;
    if (is(fe, "PathSpring")) return MSK_PATH_SPRING;
    return MSK_PATH_OTHER;
}

/* PathActuator and PathSpring always have a path (one without a GeometryPath,
   OpenSim 4.5's FunctionBasedPath say, is refused when read); any other
   force with a GeometryPath of its own is a path force of class OTHER. */
static int is_path_force(const xmlNode *fe)
{
    return path_force_type(fe) != MSK_PATH_OTHER || child(fe, "GeometryPath");
}

/* A force with a GeometryPath that is no muscle the stages model: its path,
   class name and the cheap parameters of PathActuator and PathSpring
   (OpenSim 4 property names; absent ones keep OpenSim's defaults). */
static int read_path_force(ctx *c, xmlNode *fe)
{
    msk_model *m = c->m;
    char name[NAME_LEN];
    msk_path_force pf;
    memset(&pf, 0, sizeof pf);
    pf.type = path_force_type(fe);
    pf.optimal_force = 1;
    pf.resting_length = pf.stiffness = pf.dissipation = NAN;
    const num_field actuator[] = {
        { "optimal_force", 1, &pf.optimal_force, OPTIONAL },
    };
    const num_field spring[] = {
        { "resting_length", 1, &pf.resting_length, OPTIONAL },
        { "stiffness", 1, &pf.stiffness, OPTIONAL },
        { "dissipation", 1, &pf.dissipation, OPTIONAL },
    };
    if (get_name(c, fe, name, REQUIRED) || unique_force_name(c, fe, name) ||
        (pf.type == MSK_PATH_ACTUATOR && read_fields(c, fe, actuator, 1)) ||
        (pf.type == MSK_PATH_SPRING && read_fields(c, fe, spring, 3)) ||
        read_geometry_path(c, fe, "path force", name, &pf.path) || add_name(c, fe, name, &pf.name) ||
        add_name(c, fe, (const char *)fe->name, &pf.class_name))
        return MSK_FAIL;
    msk_path_force *slot = grow(c, &m->path_forces, m->npath_force, &c->cap_path_force, sizeof *slot);
    if (!slot) return MSK_FAIL;
    *slot = pf;
    m->npath_force++;
    return MSK_OK;
}

/* ======================================================================
 * Contact
 * ====================================================================== */

static int read_geometry(ctx *c, xmlNode *ge)
{
    msk_model *m = c->m;
    char name[NAME_LEN];
    msk_contact_geometry g;
    memset(&g, 0, sizeof g);
    if (is(ge, "ContactHalfSpace")) g.is_half_space = 1;
    else if (!is(ge, "ContactSphere"))
        return fail(c, ge, "unsupported contact geometry type '%s'", (const char *)ge->name);
    if (get_name(c, ge, name, REQUIRED)) return MSK_FAIL;
    if (find_geometry(m, name) >= 0) return fail(c, ge, "duplicate contact geometry name '%s'", name);
    const num_field f[] = {
        { "location", 3, g.loc, OPTIONAL },
        { "orientation", 3, g.ori, OPTIONAL },
        { "radius", 1, &g.radius, REQUIRED },
    };
    if (socket_body(c, ge, "socket_frame", &g.body) ||
        read_fields(c, ge, f, g.is_half_space ? 2 : 3) || add_name(c, ge, name, &g.name))
        return MSK_FAIL;
    msk_contact_geometry *slot = grow(c, &m->geometry, m->ngeometry, &c->cap_geom, sizeof *slot);
    if (!slot) return MSK_FAIL;
    *slot = g;
    m->ngeometry++;
    return MSK_OK;
}

/* Contact geometry named by a socket path's last component, of the
   expected kind. */
static int contact_socket(ctx *c, const xmlNode *fe, const char *socket, int half_space,
                          int *index)
{
    char path[TEXT_LEN], d[DESC_LEN];
    const xmlNode *el = child(fe, socket);
    describe(fe, d, sizeof d);
    if (get_text(c, el, path)) return MSK_FAIL;
    if (!path[0]) return fail(c, el ? el : fe, "%s: %s is missing", d, socket);
    *index = find_geometry(c->m, last_component(path));
    if (*index < 0) return fail(c, el, "%s: unknown contact geometry '%s'", d, path);
    if (c->m->geometry[*index].is_half_space != half_space)
        return fail(c, el, "%s: '%s' is not a %s", d, path,
                    half_space ? "ContactHalfSpace" : "ContactSphere");
    return MSK_OK;
}

static int read_contact(ctx *c, xmlNode *fe)
{
    msk_model *m = c->m;
    char name[NAME_LEN];
    msk_contact_force k;
    memset(&k, 0, sizeof k);
    k.constant_contact_force = 1e-5;   /* SmoothSphereHalfSpaceForce defaults */
    k.hertz_smoothing = 300;
    k.hunt_crossley_smoothing = 50;
    const num_field f[] = {
        { "stiffness", 1, &k.stiffness, REQUIRED },
        { "dissipation", 1, &k.dissipation, REQUIRED },
        { "static_friction", 1, &k.static_friction, REQUIRED },
        { "dynamic_friction", 1, &k.dynamic_friction, REQUIRED },
        { "viscous_friction", 1, &k.viscous_friction, REQUIRED },
        { "transition_velocity", 1, &k.transition_velocity, REQUIRED },
        { "constant_contact_force", 1, &k.constant_contact_force, OPTIONAL },
        { "hertz_smoothing", 1, &k.hertz_smoothing, OPTIONAL },
        { "hunt_crossley_smoothing", 1, &k.hunt_crossley_smoothing, OPTIONAL },
    };
    if (get_name(c, fe, name, REQUIRED) ||
        contact_socket(c, fe, "socket_sphere", 0, &k.sphere) ||
        contact_socket(c, fe, "socket_half_space", 1, &k.half_space) ||
        read_fields(c, fe, f, (int)(sizeof f / sizeof f[0])) || add_name(c, fe, name, &k.name))
        return MSK_FAIL;
    msk_contact_force *slot = grow(c, &m->contacts, m->ncontact, &c->cap_contact, sizeof *slot);
    if (!slot) return MSK_FAIL;
    *slot = k;
    m->ncontact++;
    return MSK_OK;
}

/* ======================================================================
 * Forces, markers, constraints, the model
 * ====================================================================== */

static int read_force(ctx *c, xmlNode *fe)
{
    char d[DESC_LEN];
    msk_muscle_type t;
    if (muscle_type(fe, &t)) return read_muscle(c, fe, t);
    if (is(fe, "SmoothSphereHalfSpaceForce")) return read_contact(c, fe);
    if (is_path_force(fe)) return read_path_force(c, fe);
    if (has_descendant(fe, "GeometryPath"))
        return fail(c, fe, "unsupported path force %s (its GeometryPath is not the force's own property)",
                    describe(fe, d, sizeof d));
    return MSK_OK;   /* forces without a path do not change the geometry */
}

static int read_marker(ctx *c, xmlNode *me)
{
    msk_model *m = c->m;
    char name[NAME_LEN];
    msk_marker k;
    memset(&k, 0, sizeof k);
    if (!is(me, "Marker"))
        return fail(c, me, "unsupported element <%s> in MarkerSet (only Marker)", (const char *)me->name);
    if (get_name(c, me, name, REQUIRED)) return MSK_FAIL;
    if (find_marker(m, name) >= 0) return fail(c, me, "duplicate marker name '%s'", name);
    if (socket_body(c, me, "socket_parent_frame", &k.body) ||
        read_numbers(c, me, "location", 3, k.loc, REQUIRED) < 0 || add_name(c, me, name, &k.name))
        return MSK_FAIL;
    msk_marker *slot = grow(c, &m->markers, m->nmarker, &c->cap_marker, sizeof *slot);
    if (!slot) return MSK_FAIL;
    *slot = k;
    m->nmarker++;
    return MSK_OK;
}

/* OpenSim's Coordinate motion type (CustomJoint::constructCoordinates): an
   axis driven by an unwrapped LinearFunction of slope +-1 makes the
   coordinate rotational (axes 1-3) or translational (4-6), the last such axis
   deciding; other functions leave it "coupled" unless a pure axis decided.
   The fixed joint types store Linear(1,0) axes, so the same rule gives their
   coordinates' types: Pin, Universal, Ball, Gimbal rotational, Slider
   translational, Planar rz and Free rx..rz rotational, their t* translational. */
static int is_translational(const msk_model *m, int k)
{
    const msk_joint *jt = &m->joints[m->coords[k].joint];
    int translational = 0;
    for (int i = 0; i < 6; i++) {
        const msk_function *f = &m->functions[jt->axes[i].fn];
        if (jt->axes[i].coord == k && f->type == MSK_FN_LINEAR && !f->has_multiplier &&
            fabs(m->fdata[f->adr]) == 1.0)
            translational = i >= 3;
    }
    return translational;
}

/* The coordinate named by field `field` of a coupler (a plain name, as
   OpenSim looks it up in the CoordinateSet). */
static int coupler_coordinate(ctx *c, const xmlNode *ce, const char *who, const char *field,
                              const char *role, int *coord)
{
    char text[TEXT_LEN];
    const xmlNode *el = child(ce, field);
    if (get_text(c, el, text)) return MSK_FAIL;
    if (!text[0]) return fail(c, el ? el : ce, "%s: %s is missing", who, field);
    size_t len = strcspn(text, " \t\r\n");
    if (text[len]) {
        int n = 0;
        for (const char *s = text; *s;) {
            while (is_ws(*s)) s++;
            if (*s) n++;
            while (*s && !is_ws(*s)) s++;
        }
        return fail(c, el, "%s: %d %s coordinates ('%s') are not supported (only one)", who, n, role,
                    text);
    }
    *coord = msk_model_coordinate(c->m, text);
    if (*coord < 0) return fail(c, el, "%s: unknown %s coordinate '%s'", who, role, text);
    return MSK_OK;
}

/* What the kinematics cannot reproduce by setting the dependent coordinate
   from the independent one in a single pass. */
static int check_coupler(ctx *c, const xmlNode *ce, const char *who, const msk_coupler *k)
{
    const msk_model *m = c->m;
    const char *dep = MSK_NAME(m, m->coords[k->dependent].name);
    if (k->dependent == k->independent)
        return fail(c, ce, "%s: coordinate '%s' is both independent and dependent", who, dep);
    if (m->coords[k->dependent].locked)
        return fail(c, ce, "%s: dependent coordinate '%s' is locked", who, dep);
    /* ScaleTool multiplies scale_factor of a translational dependent. */
    if (is_translational(m, k->dependent))
        return fail(c, ce, "%s: dependent coordinate '%s' is translational (scaling its coupler is not implemented)",
                    who, dep);
    for (int i = 0; i < m->ncoupler; i++) {
        const msk_coupler *o = &m->couplers[i];
        const char *other = MSK_NAME(m, o->name);
        if (o->dependent == k->dependent)
            return fail(c, ce, "%s: coordinate '%s' is already the dependent coordinate of '%s'", who, dep,
                        other);
        int shared = o->dependent == k->independent ? k->independent
                     : o->independent == k->dependent ? k->dependent : -1;
        if (shared >= 0)
            return fail(c, ce, "%s: coordinate '%s' is dependent in one coupler and independent in the other ('%s'): chained couplers are not supported",
                        who, MSK_NAME(m, m->coords[shared].name), other);
    }
    return MSK_OK;
}

static int read_coupler(ctx *c, const xmlNode *ce)
{
    msk_model *m = c->m;
    char name[NAME_LEN], who[DESC_LEN];
    msk_coupler k;
    memset(&k, 0, sizeof k);
    k.scale = 1;   /* OpenSim's default scale_factor */
    describe(ce, who, sizeof who);
    if (get_name(c, ce, name, OPTIONAL) ||
        coupler_coordinate(c, ce, who, "independent_coordinate_names", "independent", &k.independent) ||
        coupler_coordinate(c, ce, who, "dependent_coordinate_name", "dependent", &k.dependent) ||
        read_numbers(c, ce, "scale_factor", 1, &k.scale, OPTIONAL) < 0)
        return MSK_FAIL;
    const xmlNode *fe = child(ce, "coupled_coordinates_function");
    xmlNode *fn;
    if (!fe) return fail(c, ce, "%s: coupled_coordinates_function is missing", who);
    if (only_child(c, fe, who, &fn) || read_function(c, fn, who, &k.fn) ||
        check_coupler(c, ce, who, &k) || add_name(c, ce, name, &k.name))
        return MSK_FAIL;
    msk_coupler *slot = grow(c, &m->couplers, m->ncoupler, &c->cap_coupler, sizeof *slot);
    if (!slot) return MSK_FAIL;
    *slot = k;
    m->ncoupler++;
    return MSK_OK;
}

/* <isEnforced> (OpenSim 4), else the older <isDisabled> negated; enforced
   when neither is given (the property's default). */
static int constraint_enforced(ctx *c, const xmlNode *ce, int *enforced)
{
    int disabled = 0;
    *enforced = 1;
    if (child(ce, "isEnforced")) return read_bool(c, ce, "isEnforced", enforced);
    if (read_bool(c, ce, "isDisabled", &disabled)) return MSK_FAIL;
    *enforced = !disabled;
    return MSK_OK;
}

/* A constraint that is not enforced does not act on the kinematics. Any
   other constraint couples coordinates in a way r = -dL/dq along the
   kinematics here would not reproduce. */
static int read_constraint(ctx *c, xmlNode *ce)
{
    char d[DESC_LEN];
    int enforced;
    if (constraint_enforced(c, ce, &enforced)) return MSK_FAIL;
    if (!enforced) return MSK_OK;
    if (is(ce, "CoordinateCouplerConstraint")) return read_coupler(c, ce);
    return fail(c, ce, "constraint %s is not supported", describe(ce, d, sizeof d));
}

static int for_each(ctx *c, const xmlNode *model, const char *set, int (*fn)(ctx *, xmlNode *))
{
    for (xmlNode *e = first_elem(set_objects(model, set)); e; e = next_elem(e))
        if (fn(c, e)) return MSK_FAIL;
    return MSK_OK;
}

/* The Model element of an OpenSim 4 document. */
static int find_model(ctx *c, xmlDoc *doc, xmlNode **model)
{
    char v[NAME_LEN];
    double version;
    xmlNode *root = xmlDocGetRootElement(doc);
    if (!is(root, "OpenSimDocument"))
        return fail(c, root, "root element is <%s>, not <OpenSimDocument>",
                    root ? (const char *)root->name : "");
    if (get_attr(c, root, "Version", v)) return MSK_FAIL;
    /* 3.x documents nest joints inside bodies: a different format. */
    if (v[0] && (msk_parse_double(v, &version) != MSK_OK || version < 40000))
        return fail(c, root, "OpenSimDocument Version '%s' is not supported (OpenSim 4 format, 40000 or later)", v);
    *model = child(root, "Model");
    if (!*model) return fail(c, root, "OpenSimDocument has no <Model>");
    return MSK_OK;
}

static int check_unit(ctx *c, const xmlNode *model, const char *field, const char *a,
                      const char *b)
{
    char t[TEXT_LEN];
    const xmlNode *el = child(model, field);
    if (!el) return MSK_OK;
    if (get_text(c, el, t)) return MSK_FAIL;
    if (!ieq(t, a) && !ieq(t, b))
        return fail(c, el, "%s '%.40s' is not supported (only %s)", field, t, a);
    return MSK_OK;
}

static int read_header(ctx *c, const xmlNode *model)
{
    char name[NAME_LEN];
    c->m->gravity[0] = 0;
    c->m->gravity[1] = -9.80665;
    c->m->gravity[2] = 0;
    if (check_unit(c, model, "length_units", "meters", "m") ||
        check_unit(c, model, "force_units", "N", "newtons") ||
        read_numbers(c, model, "gravity", 3, c->m->gravity, OPTIONAL) < 0 ||
        get_name(c, model, name, OPTIONAL))
        return MSK_FAIL;
    return add_name(c, model, name, &c->m->model_name);
}

/* Sets are read by name, not in file order: the contact forces in ForceSet
   refer to ContactGeometrySet, which follows it. <defaults> is never
   visited (it holds template objects, not model components). */
static int read_model(ctx *c, xmlDoc *doc)
{
    xmlNode *model;
    if (find_model(c, doc, &model) || read_header(c, model) || read_ground(c, model) ||
        for_each(c, model, "BodySet", read_body) || for_each(c, model, "JointSet", read_joint) ||
        for_each(c, model, "ConstraintSet", read_constraint) ||
        for_each(c, model, "ContactGeometrySet", read_geometry) ||
        for_each(c, model, "MarkerSet", read_marker) || for_each(c, model, "ForceSet", read_force))
        return MSK_FAIL;
    if (msk_model_compile(c->m, c->err)) return msk_error_prefix(c->err, "%s: ", c->file);
    return MSK_OK;
}

/* ======================================================================
 * Files and parsing
 * ====================================================================== */

static int read_file(const char *path, char **buf, size_t *size, msk_error *err)
{
    FILE *f = fopen(path, "rb");
    size_t n = 0, cap = 1 << 16;
    char *b = NULL;
    *buf = NULL;
    *size = 0;
    if (!f) return msk_error_set(err, "%s: cannot open: %s", path, strerror(errno));
    for (;;) {
        if (!b || n == cap) {
            if (b) cap *= 2;
            if (cap > (size_t)INT_MAX) { fclose(f); free(b); return msk_error_set(err, "%s: file too large", path); }
            char *p = realloc(b, cap);
            if (!p) { fclose(f); free(b); return msk_error_set(err, "%s: out of memory", path); }
            b = p;
        }
        size_t got = fread(b + n, 1, cap - n, f);
        n += got;
        if (got == 0) break;
    }
    if (ferror(f)) {
        int e = errno;
        fclose(f);
        free(b);
        return msk_error_set(err, "%s: cannot read: %s", path, strerror(e));
    }
    fclose(f);
    *buf = b;
    *size = n;
    return MSK_OK;
}

static xmlDoc *parse_xml(const char *buf, size_t size, const char *name, msk_error *err)
{
    if (size > (size_t)INT_MAX) { msk_error_set(err, "%s: document too large", name); return NULL; }
    xmlParserCtxt *pc = xmlNewParserCtxt();
    if (!pc) { msk_error_set(err, "%s: out of memory", name); return NULL; }
    xmlDoc *doc = xmlCtxtReadMemory(pc, buf, (int)size, name, NULL, XML_OPTIONS);
    if (!doc) {
        const xmlError *e = xmlCtxtGetLastError(pc);
        char msg[512];
        snprintf(msg, sizeof msg, "%s", e && e->message ? e->message : "cannot parse");
        size_t len = strlen(msg);
        while (len > 0 && is_ws(msg[len - 1])) msg[--len] = 0;   /* ends with '\n' */
        one_line(msg);
        msk_error_set(err, "%s:%d: malformed XML: %s", name, e ? e->line : 0, msg);
    }
    xmlFreeParserCtxt(pc);
    return doc;
}

static xmlDoc *load_xml(const char *path, msk_error *err)
{
    char *buf;
    size_t size;
    if (read_file(path, &buf, &size, err)) return NULL;
    xmlDoc *doc = parse_xml(buf, size, path, err);
    free(buf);
    return doc;
}

msk_model *msk_osim_read_memory(const char *buffer, size_t size, const char *name,
                                msk_error *err)
{
    if (!name) name = "(memory)";
    if (!buffer) { msk_error_set(err, "%s: no buffer", name); return NULL; }
    xmlDoc *doc = parse_xml(buffer, size, name, err);
    if (!doc) return NULL;
    ctx c;
    memset(&c, 0, sizeof c);
    c.file = name;
    c.err = err;
    c.m = calloc(1, sizeof *c.m);
    if (!c.m || !(c.m->source = strdup(name))) {
        msk_error_set(err, "%s: out of memory", name);
        if (c.m) msk_model_destroy(c.m);
        xmlFreeDoc(doc);
        return NULL;
    }
    if (read_model(&c, doc)) {
        msk_model_destroy(c.m);
        c.m = NULL;
    }
    xmlFreeDoc(doc);
    return c.m;
}

msk_model *msk_osim_read(const char *path, msk_error *err)
{
    char *buf;
    size_t size;
    if (!path) { msk_error_set(err, "msk_osim_read: no path"); return NULL; }
    if (read_file(path, &buf, &size, err)) return NULL;
    msk_model *m = msk_osim_read_memory(buf, size, path, err);
    free(buf);
    return m;
}

/* ======================================================================
 * Writer
 * ====================================================================== */

/* Sets owner's child `field` (created if absent) to n numbers, "%.17g" so
   that they read back exactly. */
static int set_numbers(ctx *c, xmlNode *owner, const char *field, const double *v, int n)
{
    char buf[6 * 32];
    size_t len = 0;
    xmlNode *el = child(owner, field);
    if (!el && !(el = xmlNewChild(owner, NULL, BAD_CAST field, NULL)))
        return fail(c, owner, "out of memory");
    for (int i = 0; i < n && i < 6; i++)
        len += (size_t)snprintf(buf + len, sizeof buf - len, "%s%.17g", i ? " " : "", v[i]);
    xmlNodeSetContent(el, BAD_CAST buf);
    return MSK_OK;
}

/* Indentation of the line an element starts on ("" if unknown), so that
   inserted elements line up with the file's own formatting. */
static void indentation(const xmlNode *n, char *buf)
{
    buf[0] = 0;
    if (!n->prev || n->prev->type != XML_TEXT_NODE || !n->prev->content) return;
    const char *s = strrchr((const char *)n->prev->content, '\n');
    if (!s || strlen(s + 1) >= 64) return;
    for (const char *p = s + 1; *p; p++)
        if (*p != ' ' && *p != '\t') return;
    strcpy(buf, s + 1);
}

/* Best effort: a lost whitespace node changes only the layout. */
static void add_ws(xmlNode *parent, const char *indent, const char *unit, int units)
{
    char buf[256];
    int len = snprintf(buf, sizeof buf, "\n%s", indent);
    for (int i = 0; i < units && len < (int)sizeof buf - 8; i++)
        len += snprintf(buf + len, sizeof buf - (size_t)len, "%s", unit);
    xmlNode *t = xmlNewDocText(parent->doc, BAD_CAST buf);
    if (t && !xmlAddChild(parent, t)) xmlFreeNode(t);
}

/* Re-indents a moved subtree by `extra` (iterative: bounded stack). */
static void shift_indent(xmlNode *top, const char *extra)
{
    xmlNode *n = top->children;
    while (n && n != top) {
        if (n->type == XML_TEXT_NODE && n->content && strchr((const char *)n->content, '\n')) {
            const char *s = (const char *)n->content;
            while (is_ws(*s)) s++;
            if (!*s) xmlNodeAddContent(n, BAD_CAST extra);
        }
        if (n->type == XML_ELEMENT_NODE && n->children) { n = n->children; continue; }
        while (n != top && !n->next) n = n->parent;
        if (n != top) n = n->next;
    }
}

/* Replaces function element fe by
   <MultiplierFunction [name]><function>fe</function><scale>s</scale></MultiplierFunction>
   carrying over fe's name attribute (name="function" in a TransformAxis,
   none in a MovingPathPoint, as the ScaleTool writes them). */
static int wrap_in_multiplier(ctx *c, xmlNode *fe, double scale)
{
    char num[32], ind[64], twice[8];
    snprintf(num, sizeof num, "%.17g", scale);
    indentation(fe, ind);
    const char *unit = strchr(ind, '\t') ? "\t" : "  ";
    xmlNode *mf = xmlNewDocNode(fe->doc, fe->ns, BAD_CAST "MultiplierFunction", NULL);
    xmlNode *fn = xmlNewDocNode(fe->doc, fe->ns, BAD_CAST "function", NULL);
    xmlNode *sc = xmlNewDocNode(fe->doc, fe->ns, BAD_CAST "scale", BAD_CAST num);
    xmlChar *name = xmlGetProp(fe, BAD_CAST "name");
    if (!mf || !fn || !sc || (name && !xmlSetProp(mf, BAD_CAST "name", name))) {
        xmlFreeNode(mf);
        xmlFreeNode(fn);
        xmlFreeNode(sc);
        xmlFree(name);
        return fail(c, fe, "out of memory");
    }
    xmlFree(name);
    xmlReplaceNode(fe, mf);
    if (ind[0]) add_ws(mf, ind, unit, 1);
    xmlAddChild(mf, fn);
    if (ind[0]) add_ws(mf, ind, unit, 1);
    xmlAddChild(mf, sc);
    if (ind[0]) {
        add_ws(mf, ind, unit, 0);
        add_ws(fn, ind, unit, 2);
    }
    xmlAddChild(fn, fe);
    if (ind[0]) {
        add_ws(fn, ind, unit, 1);
        snprintf(twice, sizeof twice, "%s%s", unit, unit);
        shift_indent(fe, twice);
    }
    return MSK_OK;
}

/* A function element for a model function the file does not spell out (a
   TransformAxis without one: LinearFunction(1, 0) or Constant(0)). */
static xmlNode *new_function_elem(ctx *c, xmlNode *parent, const msk_function *f)
{
    char buf[64];
    const double *d = c->sm->fdata + f->adr;
    int linear = f->type == MSK_FN_LINEAR;
    if (linear) snprintf(buf, sizeof buf, "%.17g %.17g", d[0], d[1]);
    else snprintf(buf, sizeof buf, "%.17g", d[0]);
    xmlNode *fe = xmlNewChild(parent, NULL, BAD_CAST(linear ? "LinearFunction" : "Constant"), NULL);
    if (!fe || !xmlSetProp(fe, BAD_CAST "name", BAD_CAST "function") ||
        !xmlNewChild(fe, NULL, BAD_CAST(linear ? "coefficients" : "value"), BAD_CAST buf))
        return NULL;
    return fe;
}

/* Makes function element fe carry the multiplier of model function fn. */
static int apply_multiplier(ctx *c, xmlNode *fe, int fn)
{
    if (fn < 0 || fn >= c->sm->nfunction)
        return fail(c, fe, "function index %d out of range in the scaled model", fn);
    const msk_function *f = &c->sm->functions[fn];
    if (!f->has_multiplier) return MSK_OK;
    if (is(fe, "MultiplierFunction")) return set_numbers(c, fe, "scale", &f->scale, 1);
    return wrap_in_multiplier(c, fe, f->scale);
}

static int write_body(ctx *c, xmlNode *be)
{
    char name[NAME_LEN];
    double sf[3];
    if (get_name(c, be, name, REQUIRED)) return MSK_FAIL;
    int b = msk_model_body(c->sm, name);
    if (b <= 0) return fail(c, be, "body '%s' is not in the scaled model", name);
    const msk_body *bd = &c->sm->bodies[b];
    if (set_numbers(c, be, "mass", &bd->mass, 1) || set_numbers(c, be, "mass_center", bd->com, 3) ||
        set_numbers(c, be, "inertia", bd->inertia, 6))
        return MSK_FAIL;
    /* Meshes only: FrameGeometry (the axes display) keeps its size. */
    for (xmlNode *g = first_elem(child(be, "attached_geometry")); g; g = next_elem(g)) {
        if (!is(g, "Mesh")) continue;
        sf[0] = sf[1] = sf[2] = 1;
        if (read_numbers(c, g, "scale_factors", 3, sf, OPTIONAL) < 0) return MSK_FAIL;
        for (int i = 0; i < 3; i++) sf[i] *= bd->scale[i];
        if (set_numbers(c, g, "scale_factors", sf, 3)) return MSK_FAIL;
    }
    return MSK_OK;
}

static int write_joint_frame(ctx *c, xmlNode *je, const char *socket, const double pos[3])
{
    char path[TEXT_LEN];
    if (get_text(c, child(je, socket), path)) return MSK_FAIL;
    xmlNode *fr = find_frame(je, path);
    return fr ? set_numbers(c, fr, "translation", pos, 3) : MSK_OK;
}

static int write_transform_axes(ctx *c, xmlNode *je, const msk_joint *jt, const char *jname)
{
    char an[NAME_LEN], where[2 * NAME_LEN + 64];
    for (xmlNode *ta = first_elem(child(je, "SpatialTransform")); ta; ta = next_elem(ta)) {
        xmlNode *fe;
        if (get_name(c, ta, an, REQUIRED)) return MSK_FAIL;
        int i = axis_index(an);
        if (i < 0) return fail(c, ta, "joint '%s': unknown TransformAxis '%s'", jname, an);
        snprintf(where, sizeof where, "joint '%s' TransformAxis '%s'", jname, an);
        if (axis_function_elem(c, ta, where, &fe)) return MSK_FAIL;
        int fn = jt->axes[i].fn;
        if (!fe && fn >= 0 && fn < c->sm->nfunction && c->sm->functions[fn].has_multiplier &&
            !(fe = new_function_elem(c, ta, &c->sm->functions[fn])))
            return fail(c, ta, "out of memory");
        if (fe && apply_multiplier(c, fe, fn)) return MSK_FAIL;
    }
    /* An axis missing from the file is Constant(0): a multiplier on it
       changes nothing, and PinJoint / WeldJoint carry no functions. */
    return MSK_OK;
}

static int write_joint(ctx *c, xmlNode *je)
{
    char name[NAME_LEN];
    if (get_name(c, je, name, REQUIRED)) return MSK_FAIL;
    int j = msk_model_joint(c->sm, name);
    if (j < 0) return fail(c, je, "joint '%s' is not in the scaled model", name);
    const msk_joint *jt = &c->sm->joints[j];
    if (write_joint_frame(c, je, "socket_parent_frame", jt->parent_pos) ||
        write_joint_frame(c, je, "socket_child_frame", jt->child_pos))
        return MSK_FAIL;
    return is(je, "CustomJoint") ? write_transform_axes(c, je, jt, name) : MSK_OK;
}

static int write_path_point(ctx *c, xmlNode *pe, const msk_path_point *p, const char *kind,
                            const char *owner)
{
    char loc[16];
    msk_point_type t;
    if (!point_type(pe, &t) || t != p->type)
        return fail(c, pe, "%s '%s': path point <%s> does not match the scaled model", kind, owner,
                    (const char *)pe->name);
    if (t != MSK_POINT_MOVING) return set_numbers(c, pe, "location", p->loc, 3);
    for (int a = 0; a < 3; a++) {
        snprintf(loc, sizeof loc, "%c_location", 'x' + a);
        xmlNode *fe = first_elem(child(pe, loc));
        if (!fe) return fail(c, pe, "%s '%s': MovingPathPoint without %s", kind, owner, loc);
        if (apply_multiplier(c, fe, p->move_fn[a])) return MSK_FAIL;
    }
    return MSK_OK;
}

/* The scaled locations of a force's path points. Points are matched by
   position: names are optional and not unique. */
static int write_path_points(ctx *c, xmlNode *fe, const char *kind, const char *name, const msk_path *path)
{
    int n = 0;
    for (xmlNode *pe = first_elem(path_points(fe)); pe; pe = next_elem(pe)) n++;
    if (n != path->npoint)
        return fail(c, fe, "%s '%s': %d path points in the document, %d in the scaled model",
                    kind, name, n, path->npoint);
    int i = 0;
    for (xmlNode *pe = first_elem(path_points(fe)); pe; pe = next_elem(pe), i++)
        if (write_path_point(c, pe, &c->sm->points[path->point_adr + i], kind, name)) return MSK_FAIL;
    return MSK_OK;
}

/* Path forces keep their parameters: OpenSim scales none of PathActuator's
   or PathSpring's, only their path points. */
static int write_path_force(ctx *c, xmlNode *fe)
{
    char name[NAME_LEN];
    if (get_name(c, fe, name, REQUIRED)) return MSK_FAIL;
    int k = msk_model_path_force(c->sm, name);
    if (k < 0) return fail(c, fe, "path force '%s' is not in the scaled model", name);
    return write_path_points(c, fe, "path force", name, &c->sm->path_forces[k].path);
}

static int write_force(ctx *c, xmlNode *fe)
{
    char name[NAME_LEN];
    msk_muscle_type t;
    if (!muscle_type(fe, &t))
        return is_path_force(fe) ? write_path_force(c, fe) : MSK_OK;
    if (get_name(c, fe, name, REQUIRED)) return MSK_FAIL;
    int k = msk_model_muscle(c->sm, name);
    if (k < 0) return fail(c, fe, "muscle '%s' is not in the scaled model", name);
    const msk_muscle *mu = &c->sm->muscles[k];
    if (set_numbers(c, fe, "optimal_fiber_length", &mu->l_opt, 1) ||
        set_numbers(c, fe, "tendon_slack_length", &mu->l_ts, 1))
        return MSK_FAIL;
    return write_path_points(c, fe, "muscle", name, &mu->path);
}

static int write_marker(ctx *c, xmlNode *me)
{
    char name[NAME_LEN];
    if (get_name(c, me, name, REQUIRED)) return MSK_FAIL;
    int k = find_marker(c->sm, name);
    if (k < 0) return fail(c, me, "marker '%s' is not in the scaled model", name);
    return set_numbers(c, me, "location", c->sm->markers[k].loc, 3);
}

/* Serialises to out_path.tmp.<pid>, then renames: readers of out_path never
   see a half-written file. */
static int save_xml(xmlDoc *doc, const char *out, msk_error *err)
{
    xmlChar *mem = NULL;
    int size = 0, rc = MSK_OK;
    struct stat st;
    /* rename() would replace a device or FIFO by a regular file. */
    if (stat(out, &st) == 0 && !S_ISREG(st.st_mode))
        return msk_error_set(err, "%s: exists and is not a regular file", out);
    xmlDocDumpMemoryEnc(doc, &mem, &size, "UTF-8");
    if (!mem || size < 0) { xmlFree(mem); return msk_error_set(err, "%s: out of memory", out); }
    size_t len = strlen(out) + 32;
    char *tmp = malloc(len);
    if (!tmp) { xmlFree(mem); return msk_error_set(err, "%s: out of memory", out); }
    snprintf(tmp, len, "%s.tmp.%ld", out, (long)getpid());
    FILE *f = fopen(tmp, "wb");
    if (!f) {
        rc = msk_error_set(err, "%s: cannot create: %s", tmp, strerror(errno));
    } else {
        int e = 0;
        if (fwrite(mem, 1, (size_t)size, f) != (size_t)size) e = errno ? errno : EIO;
        if (fclose(f) != 0 && !e) e = errno ? errno : EIO;
        if (e) rc = msk_error_set(err, "%s: cannot write: %s", tmp, strerror(e));
        else if (rename(tmp, out) != 0)
            rc = msk_error_set(err, "%s: cannot rename %s to it: %s", out, tmp, strerror(errno));
        if (rc) remove(tmp);
    }
    free(tmp);
    xmlFree(mem);
    return rc;
}

int msk_osim_write(const msk_model *scaled, const char *out_path, msk_error *err)
{
    if (!scaled || !scaled->source || !out_path)
        return msk_error_set(err, "msk_osim_write: no model, source document or output path");
    xmlDoc *doc = load_xml(scaled->source, err);
    if (!doc) return MSK_FAIL;
    ctx c;
    memset(&c, 0, sizeof c);
    c.file = scaled->source;
    c.err = err;
    c.sm = scaled;
    xmlNode *model;
    int rc = MSK_FAIL;
    if (!find_model(&c, doc, &model) && !for_each(&c, model, "BodySet", write_body) &&
        !for_each(&c, model, "JointSet", write_joint) &&
        !for_each(&c, model, "ForceSet", write_force) &&
        !for_each(&c, model, "MarkerSet", write_marker))
        rc = save_xml(doc, out_path, err);
    xmlFreeDoc(doc);
    return rc;
}
