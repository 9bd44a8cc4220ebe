/*
 * C99 consumer of spherize.h, compiled by tests/c_consumer.rs with
 * -std=c99 -Wall -Wextra -Werror -pedantic and linked against the built
 * libspherize. It calls every exported function, every error path that a
 * caller can reach (NULL arguments, bad options, each kind of invalid mesh
 * built here, buffers too small, cancellation), and checks after every
 * failure that no output was written.
 *
 * Exit status: 0 when every check passed, 1 otherwise (each failed check is
 * printed with its line).
 */
#include "spherize.h"

#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int checks = 0;
static int failures = 0;

#define CHECK(cond)                                                              \
    do {                                                                         \
        checks++;                                                                \
        if (!(cond)) {                                                           \
            failures++;                                                          \
            fprintf(stderr, "%s:%d: check failed: %s\n", __FILE__, __LINE__, #cond); \
        }                                                                        \
    } while (0)

#define MAXV 64
#define MAXT 128
#define SENTINEL 777.0

static char message[2048];

static const char *last_message(void) {
    spherize_last_error_message(message, sizeof message);
    return message;
}

/* Checks a status and, for a failure, that the message contains `needle`. */
static void expect(const char *what, int line, spherize_status got, spherize_status want,
                   const char *needle) {
    checks++;
    if (got != want) {
        failures++;
        fprintf(stderr, "line %d: %s: got %s, want %s (message: %s)\n", line, what,
                spherize_status_name(got), spherize_status_name(want), last_message());
        return;
    }
    if (want != SPHERIZE_OK && needle != NULL) {
        checks++;
        if (strstr(last_message(), needle) == NULL) {
            failures++;
            fprintf(stderr, "line %d: %s: message \"%s\" lacks \"%s\"\n", line, what, message,
                    needle);
        }
    }
}
#define EXPECT(what, got, want, needle) expect(what, __LINE__, got, want, needle)

typedef struct mesh {
    double pos[3 * MAXV];
    size_t nv;
    uint32_t tri[3 * MAXT];
    size_t nt;
} mesh;

static void add_vertex(mesh *m, double x, double y, double z) {
    m->pos[3 * m->nv] = x;
    m->pos[3 * m->nv + 1] = y;
    m->pos[3 * m->nv + 2] = z;
    m->nv++;
}

static void add_face(mesh *m, uint32_t a, uint32_t b, uint32_t c) {
    m->tri[3 * m->nt] = a;
    m->tri[3 * m->nt + 1] = b;
    m->tri[3 * m->nt + 2] = c;
    m->nt++;
}

/* The regular tetrahedron of src/shapes.rs, outward wound. */
static mesh tetrahedron(void) {
    mesh m;
    memset(&m, 0, sizeof m);
    add_vertex(&m, 1, 1, 1);
    add_vertex(&m, 1, -1, -1);
    add_vertex(&m, -1, 1, -1);
    add_vertex(&m, -1, -1, 1);
    add_face(&m, 0, 1, 2);
    add_face(&m, 0, 3, 1);
    add_face(&m, 0, 2, 3);
    add_face(&m, 1, 3, 2);
    return m;
}

/* The cube of src/shapes.rs: 8 vertices, 12 faces, outward wound. */
static mesh cube(void) {
    static const uint32_t quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                                         {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
    mesh m;
    int i;
    memset(&m, 0, sizeof m);
    for (i = 0; i < 8; i++) {
        add_vertex(&m, (i & 1) * 2.0 - 1.0, ((i >> 1) & 1) * 2.0 - 1.0, ((i >> 2) & 1) * 2.0 - 1.0);
    }
    for (i = 0; i < 6; i++) {
        add_face(&m, quads[i][0], quads[i][1], quads[i][2]);
        add_face(&m, quads[i][0], quads[i][2], quads[i][3]);
    }
    return m;
}

static mesh inward(mesh m) {
    size_t f;
    for (f = 0; f < m.nt; f++) {
        uint32_t t = m.tri[3 * f + 1];
        m.tri[3 * f + 1] = m.tri[3 * f + 2];
        m.tri[3 * f + 2] = t;
    }
    return m;
}

/* A torus of n x n quads (two triangles each), genus 1. */
static mesh torus(int n) {
    mesh m;
    int i, j;
    const double pi = 3.14159265358979323846;
    memset(&m, 0, sizeof m);
    for (i = 0; i < n; i++) {
        for (j = 0; j < n; j++) {
            double u = 2 * pi * i / n, v = 2 * pi * j / n;
            add_vertex(&m, (2 + cos(v)) * cos(u), (2 + cos(v)) * sin(u), sin(v));
        }
    }
    for (i = 0; i < n; i++) {
        for (j = 0; j < n; j++) {
            uint32_t a = (uint32_t)(i * n + j), b = (uint32_t)(((i + 1) % n) * n + j);
            uint32_t c = (uint32_t)(((i + 1) % n) * n + (j + 1) % n);
            uint32_t d = (uint32_t)(i * n + (j + 1) % n);
            add_face(&m, a, b, c);
            add_face(&m, a, c, d);
        }
    }
    return m;
}

/* Appends a copy of `b`, translated by (dx, 0, 0), to `a`. */
static mesh join(mesh a, const mesh *b, double dx) {
    size_t v, f;
    uint32_t base = (uint32_t)a.nv;
    for (v = 0; v < b->nv; v++) {
        add_vertex(&a, b->pos[3 * v] + dx, b->pos[3 * v + 1], b->pos[3 * v + 2]);
    }
    for (f = 0; f < b->nt; f++) {
        add_face(&a, b->tri[3 * f] + base, b->tri[3 * f + 1] + base, b->tri[3 * f + 2] + base);
    }
    return a;
}

/* A triangular bipyramid whose top apex is pushed below the equator: closed,
 * genus 0, positive volume, but its three top faces face away from the
 * centroid, so it is not star-shaped from there. */
static mesh dented_bipyramid(void) {
    mesh m;
    int i;
    const double pi = 3.14159265358979323846;
    memset(&m, 0, sizeof m);
    for (i = 0; i < 3; i++) {
        add_vertex(&m, cos(2 * pi * i / 3), sin(2 * pi * i / 3), 0);
    }
    add_vertex(&m, 0, 0, -0.5);
    add_vertex(&m, 0, 0, -1);
    add_face(&m, 0, 1, 3);
    add_face(&m, 1, 2, 3);
    add_face(&m, 2, 0, 3);
    add_face(&m, 1, 0, 4);
    add_face(&m, 2, 1, 4);
    add_face(&m, 0, 2, 4);
    return m;
}

static void fill(double *p, size_t n) {
    size_t i;
    for (i = 0; i < n; i++) p[i] = SENTINEL;
}

static int untouched(const double *p, size_t n) {
    size_t i;
    for (i = 0; i < n; i++) {
        if (p[i] != SENTINEL) return 0;
    }
    return 1;
}

static int bytes_equal(const void *a, const void *b, size_t n) { return memcmp(a, b, n) == 0; }

/* det[a, b, c]: the orientation of face (a, b, c) seen from the origin. */
static double det3(const double *a, const double *b, const double *c) {
    return a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) +
           a[2] * (b[0] * c[1] - b[1] * c[0]);
}

/* Every referenced point on the unit sphere; every face oriented with `sign`. */
static int is_sphere_map(const mesh *m, const double *s, int sign) {
    size_t v, f;
    for (v = 0; v < m->nv; v++) {
        double r = sqrt(s[3 * v] * s[3 * v] + s[3 * v + 1] * s[3 * v + 1] +
                        s[3 * v + 2] * s[3 * v + 2]);
        if (!(fabs(r - 1.0) <= 1e-12)) return 0;
    }
    for (f = 0; f < m->nt; f++) {
        const uint32_t *t = &m->tri[3 * f];
        double d = det3(&s[3 * t[0]], &s[3 * t[1]], &s[3 * t[2]]);
        if (!(d * sign > 0)) return 0;
    }
    return 1;
}

static spherize_report sentinel_report(void) {
    spherize_report r;
    memset(&r, 0x5a, sizeof r);
    r.struct_size = sizeof r;
    return r;
}

static spherize_distortion sentinel_distortion(void) {
    spherize_distortion d;
    memset(&d, 0x5a, sizeof d);
    d.struct_size = sizeof d;
    return d;
}

/* The mesh is refused by every call that validates it, with `want` and a
 * message containing `needle`, and nothing is written. */
static void check_refused(const char *name, const mesh *m, spherize_status want,
                          const char *needle, int measured_alike) {
    double out[3 * MAXV];
    uint32_t tris_out[3 * MAXT], ids[MAXV];
    spherize_report r = sentinel_report(), r0 = r;
    spherize_distortion d = sentinel_distortion(), d0 = d;
    int32_t orientation = 99;
    size_t unref = 99, nv = 12345, nt = 12345;
    char what[128];

    snprintf(what, sizeof what, "validate %s", name);
    EXPECT(what, spherize_validate(m->pos, 0, m->nv, m->tri, m->nt, NULL, &orientation, &unref),
           want, needle);
    CHECK(orientation == 99 && unref == 99);

    snprintf(what, sizeof what, "map %s", name);
    fill(out, 3 * MAXV);
    EXPECT(what, spherize_map(m->pos, 0, m->nv, m->tri, m->nt, NULL, out, &r), want, needle);
    CHECK(untouched(out, 3 * MAXV));
    CHECK(bytes_equal(&r, &r0, sizeof r));

    snprintf(what, sizeof what, "simplify %s (count query)", name);
    EXPECT(what,
           spherize_simplify(m->pos, 0, m->nv, m->tri, m->nt, NULL, 0, 0, &nv, &nt, NULL, NULL,
                             NULL),
           want, needle);
    CHECK(nv == 12345 && nt == 12345);
    snprintf(what, sizeof what, "simplify %s", name);
    fill(out, 3 * MAXV);
    memset(tris_out, 0x5a, sizeof tris_out);
    memset(ids, 0x5a, sizeof ids);
    EXPECT(what,
           spherize_simplify(m->pos, 0, m->nv, m->tri, m->nt, NULL, MAXV, MAXT, &nv, &nt, out, ids,
                             tris_out),
           want, needle);
    CHECK(nv == 12345 && nt == 12345);
    CHECK(untouched(out, 3 * MAXV));
    CHECK(tris_out[0] == 0x5a5a5a5au && tris_out[3 * MAXT - 1] == 0x5a5a5a5au);
    CHECK(ids[0] == 0x5a5a5a5au && ids[MAXV - 1] == 0x5a5a5a5au);

    if (measured_alike) {
        snprintf(what, sizeof what, "measure %s", name);
        EXPECT(what, spherize_measure(m->pos, 0, m->nv, m->tri, m->nt, m->pos, 0, &d), want,
               needle);
        CHECK(bytes_equal(&d, &d0, sizeof d));
    }
}

static void test_version(void) {
    uint32_t major = 99, minor = 99, patch = 99;
    char expected[64];
    const char *v = spherize_version(&major, &minor, &patch);
    CHECK(v != NULL);
    CHECK(major == SPHERIZE_VERSION_MAJOR);
    CHECK(minor == SPHERIZE_VERSION_MINOR);
    CHECK(patch == SPHERIZE_VERSION_PATCH);
    snprintf(expected, sizeof expected, "%d.%d.%d", SPHERIZE_VERSION_MAJOR, SPHERIZE_VERSION_MINOR,
             SPHERIZE_VERSION_PATCH);
    CHECK(v != NULL && strcmp(v, expected) == 0);
    CHECK(spherize_version(NULL, NULL, NULL) == v);
}

#define CHECK_NAME(s) CHECK(strcmp(spherize_status_name(s), #s) == 0)

static void test_status_names(void) {
    uint32_t s, t;
    CHECK_NAME(SPHERIZE_OK);
    CHECK_NAME(SPHERIZE_NULL_ARGUMENT);
    CHECK_NAME(SPHERIZE_INVALID_OPTION);
    CHECK_NAME(SPHERIZE_INDEX_OUT_OF_RANGE);
    CHECK_NAME(SPHERIZE_NON_FINITE_COORDINATE);
    CHECK_NAME(SPHERIZE_DEGENERATE_FACE);
    CHECK_NAME(SPHERIZE_DUPLICATE_FACE);
    CHECK_NAME(SPHERIZE_NON_MANIFOLD_EDGE);
    CHECK_NAME(SPHERIZE_NON_MANIFOLD_VERTEX);
    CHECK_NAME(SPHERIZE_OPEN_BOUNDARY);
    CHECK_NAME(SPHERIZE_INCONSISTENT_ORIENTATION);
    CHECK_NAME(SPHERIZE_MULTIPLE_COMPONENTS);
    CHECK_NAME(SPHERIZE_GENUS_NOT_ZERO);
    CHECK_NAME(SPHERIZE_TOO_FEW_VERTICES);
    CHECK_NAME(SPHERIZE_UNREFERENCED_VERTEX);
    CHECK_NAME(SPHERIZE_DID_NOT_CONVERGE);
    CHECK_NAME(SPHERIZE_CANCELLED);
    CHECK_NAME(SPHERIZE_OUT_OF_MEMORY);
    CHECK_NAME(SPHERIZE_PANIC);
    CHECK_NAME(SPHERIZE_BUFFER_TOO_SMALL);
    CHECK_NAME(SPHERIZE_NOT_STAR_SHAPED);
    CHECK_NAME(SPHERIZE_ZERO_VOLUME);
    CHECK_NAME(SPHERIZE_CERTIFICATION_FAILED);
    CHECK(strcmp(spherize_status_name(SPHERIZE_CERTIFICATION_FAILED + 1),
                 "SPHERIZE_UNKNOWN_STATUS") == 0);
    CHECK(strcmp(spherize_status_name(0xffffffffu), "SPHERIZE_UNKNOWN_STATUS") == 0);
    /* names are distinct */
    for (s = 0; s <= SPHERIZE_CERTIFICATION_FAILED; s++) {
        for (t = s + 1; t <= SPHERIZE_CERTIFICATION_FAILED; t++) {
            CHECK(strcmp(spherize_status_name(s), spherize_status_name(t)) != 0);
        }
    }
}

static void test_options_init(void) {
    spherize_options o;
    union {
        spherize_options o;
        unsigned char bytes[sizeof(spherize_options) + 16];
    } big;
    size_t old = offsetof(spherize_options, err) + sizeof(double);

    memset(&o, 0x5a, sizeof o);
    EXPECT("options_init", spherize_options_init(&o, sizeof o), SPHERIZE_OK, NULL);
    CHECK(o.struct_size == sizeof o);
    CHECK(o.method == SPHERIZE_METHOD_CURVATURE);
    CHECK(o.curvature == SPHERIZE_CURVATURE_KS);
    CHECK(o.err == 0.05);
    CHECK(o.dist == 1e-4);
    CHECK(o.iterations == 1000);
    CHECK(o.max_rounds == 20);
    CHECK(o.relax_sweeps == 4);
    CHECK(o.alexa_iterations == 10000);
    CHECK(o.flags == 0);
    CHECK(o.progress == NULL);
    CHECK(o.user_data == NULL);
    CHECK(o.energy == SPHERIZE_ENERGY_BALANCED);
    CHECK(o.area_weight == 0.0);
    CHECK(o.threads == 0);
    CHECK(SPHERIZE_MAX_THREADS == 1024);
    /* the energies' stable values */
    CHECK(SPHERIZE_ENERGY_DEFAULT == 0 && SPHERIZE_ENERGY_BALANCED == 1);
    CHECK(SPHERIZE_ENERGY_CONFORMAL == 2 && SPHERIZE_ENERGY_AUTHALIC == 3);
    /* a struct of the size before energy and area_weight were added: they stay unwritten */
    {
        spherize_options pattern;
        size_t before = offsetof(spherize_options, energy);
        memset(&o, 0x5a, sizeof o);
        memset(&pattern, 0x5a, sizeof pattern);
        EXPECT("options_init (size before energy)", spherize_options_init(&o, before), SPHERIZE_OK,
               NULL);
        CHECK(o.struct_size == before && o.user_data == NULL && o.relax_sweeps == 4);
        CHECK(bytes_equal((unsigned char *)&o + before, (unsigned char *)&pattern + before,
                          sizeof o - before));
    }
    /* a struct of the size before threads was added: it stays unwritten */
    {
        spherize_options pattern;
        size_t before = offsetof(spherize_options, threads);
        memset(&o, 0x5a, sizeof o);
        memset(&pattern, 0x5a, sizeof pattern);
        EXPECT("options_init (size before threads)", spherize_options_init(&o, before),
               SPHERIZE_OK, NULL);
        CHECK(o.struct_size == before && o.energy == SPHERIZE_ENERGY_BALANCED &&
              o.area_weight == 0.0);
        CHECK(bytes_equal((unsigned char *)&o + before, (unsigned char *)&pattern + before,
                          sizeof o - before));
    }

    /* An older, smaller struct: only its fields are written. */
    memset(&o, 0x5a, sizeof o);
    EXPECT("options_init (older size)", spherize_options_init(&o, old), SPHERIZE_OK, NULL);
    CHECK(o.struct_size == old);
    CHECK(o.err == 0.05);
    {
        spherize_options pattern;
        memset(&pattern, 0x5a, sizeof pattern);
        CHECK(bytes_equal((unsigned char *)&o + old, (unsigned char *)&pattern + old,
                          sizeof o - old));
    }

    EXPECT("options_init NULL", spherize_options_init(NULL, sizeof o), SPHERIZE_NULL_ARGUMENT,
           "options is NULL");
    memset(&o, 0x5a, sizeof o);
    EXPECT("options_init size 0", spherize_options_init(&o, 0), SPHERIZE_INVALID_OPTION,
           "struct_size is 0");
    {
        spherize_options pattern;
        memset(&pattern, 0x5a, sizeof pattern);
        CHECK(bytes_equal(&o, &pattern, sizeof o));
    }
    memset(&big, 0x5a, sizeof big);
    EXPECT("options_init newer size", spherize_options_init(&big.o, sizeof big.bytes),
           SPHERIZE_INVALID_OPTION, "struct_size is");
    CHECK(big.bytes[0] == 0x5a && big.bytes[sizeof big.bytes - 1] == 0x5a);
}

typedef struct progress_log {
    int calls;
    int bad;
    uint32_t first_stage;
    uint32_t last_stage;
    uint32_t cancel_at_stage; /* cancel on the first call in this stage; 99: never */
    void *self;
} progress_log;

static int on_progress(double fraction, uint32_t stage, void *user_data) {
    progress_log *log = (progress_log *)user_data;
    if (log->self != log) log->bad++;
    if (!(fraction >= 0.0 && fraction <= 1.0)) log->bad++;
    if (stage > SPHERIZE_STAGE_BASELINE) log->bad++;
    if (log->calls == 0) log->first_stage = stage;
    log->last_stage = stage;
    log->calls++;
    return stage == log->cancel_at_stage;
}

static void test_map_success(void) {
    mesh m = cube(), in = inward(cube()), t = tetrahedron();
    double out[3 * MAXV], out2[3 * MAXV];
    spherize_options o;
    spherize_report r = sentinel_report();
    int32_t orientation = 0;
    size_t unref = 99;

    EXPECT("validate cube", spherize_validate(m.pos, 0, m.nv, m.tri, m.nt, NULL, &orientation, &unref),
           SPHERIZE_OK, NULL);
    CHECK(orientation == 1 && unref == 0);
    EXPECT("validate cube, outputs NULL", spherize_validate(m.pos, 0, m.nv, m.tri, m.nt, NULL, NULL, NULL),
           SPHERIZE_OK, NULL);
    EXPECT("validate inward cube",
           spherize_validate(in.pos, 0, in.nv, in.tri, in.nt, NULL, &orientation, NULL),
           SPHERIZE_OK, NULL);
    CHECK(orientation == -1);
    EXPECT("validate tetrahedron",
           spherize_validate(t.pos, 0, t.nv, t.tri, t.nt, NULL, &orientation, NULL), SPHERIZE_OK,
           NULL);
    CHECK(orientation == 1);

    fill(out, 3 * MAXV);
    EXPECT("map cube", spherize_map(m.pos, 0, m.nv, m.tri, m.nt, NULL, out, &r), SPHERIZE_OK, NULL);
    CHECK(is_sphere_map(&m, out, 1));
    CHECK(untouched(out + 3 * m.nv, 3 * (MAXV - m.nv)));
    CHECK(r.struct_size == sizeof r);
    CHECK(r.input_vertices == 8 && r.input_faces == 12 && r.unreferenced_vertices == 0);
    CHECK(r.flipped_faces == 0 && r.degenerate_faces == 0);
    CHECK(r.path == SPHERIZE_PATH_NORMAL || r.path == SPHERIZE_PATH_FALLBACK);
    CHECK(r.simplified_vertices >= 4 && r.simplified_vertices <= 8);
    CHECK(r.time_total >= 0 && r.time_total >= r.time_validate && r.time_total < 60);
    /* the fields added after the first release are written and sane */
    CHECK(r.stretch_efficiency > 0 && r.stretch_efficiency <= 1);
    CHECK(isfinite(r.area_ratio_std) && r.area_ratio_std >= 0);
    CHECK(isfinite(r.log_area_std) && r.log_area_std >= 0);
    CHECK(r.area_weight == 0.77); /* the balanced energy's weight */
    CHECK(r.optimize_levels <= r.input_vertices);
    CHECK(r.optimize_iterations <= 4); /* relax_sweeps, default 4, bounds the final phase */
    /* the balanced energy's rebalancing: at most 3 Newton iterations per sweep, in two runs */
    CHECK(r.rebalance_iterations <= 24);

    /* defaults from init equal NULL options; the report is optional */
    EXPECT("options_init", spherize_options_init(&o, sizeof o), SPHERIZE_OK, NULL);
    fill(out2, 3 * MAXV);
    EXPECT("map cube, init options", spherize_map(m.pos, 0, m.nv, m.tri, m.nt, &o, out2, NULL),
           SPHERIZE_OK, NULL);
    CHECK(bytes_equal(out, out2, sizeof out));
    /* zeroed fields mean defaults */
    memset(&o, 0, sizeof o);
    o.struct_size = sizeof o;
    fill(out2, 3 * MAXV);
    EXPECT("map cube, zeroed options", spherize_map(m.pos, 0, m.nv, m.tri, m.nt, &o, out2, NULL),
           SPHERIZE_OK, NULL);
    CHECK(bytes_equal(out, out2, sizeof out));
    /* an older, smaller options struct */
    o.struct_size = offsetof(spherize_options, curvature);
    o.err = -5; /* beyond its struct_size: not read */
    fill(out2, 3 * MAXV);
    EXPECT("map cube, older options", spherize_map(m.pos, 0, m.nv, m.tri, m.nt, &o, out2, NULL),
           SPHERIZE_OK, NULL);
    CHECK(bytes_equal(out, out2, sizeof out));
    /* an options struct of the size before energy and area_weight: they take their defaults,
     * and the (bad) values beyond its struct_size are not read */
    spherize_options_init(&o, sizeof o);
    o.struct_size = offsetof(spherize_options, energy);
    o.energy = 99;
    o.area_weight = NAN;
    fill(out2, 3 * MAXV);
    EXPECT("map cube, options before energy",
           spherize_map(m.pos, 0, m.nv, m.tri, m.nt, &o, out2, NULL), SPHERIZE_OK, NULL);
    CHECK(bytes_equal(out, out2, sizeof out));
    EXPECT("validate cube, options before energy",
           spherize_validate(m.pos, 0, m.nv, m.tri, m.nt, &o, NULL, NULL), SPHERIZE_OK, NULL);
    /* an options struct of the size before threads: the default, and the (bad) value beyond
     * its struct_size is not read */
    spherize_options_init(&o, sizeof o);
    o.struct_size = offsetof(spherize_options, threads);
    o.threads = 5000;
    fill(out2, 3 * MAXV);
    EXPECT("map cube, options before threads",
           spherize_map(m.pos, 0, m.nv, m.tri, m.nt, &o, out2, NULL), SPHERIZE_OK, NULL);
    CHECK(bytes_equal(out, out2, sizeof out));
    EXPECT("validate cube, options before threads",
           spherize_validate(m.pos, 0, m.nv, m.tri, m.nt, &o, NULL, NULL), SPHERIZE_OK, NULL);
    /* every energy, and area weights in (0, 1], are accepted; the report's weight is the one
     * asked for, else the energy's own (balanced 0.77, conformal 0, authalic 0.99) */
    {
        static const uint32_t energies[] = {SPHERIZE_ENERGY_DEFAULT, SPHERIZE_ENERGY_BALANCED,
                                            SPHERIZE_ENERGY_CONFORMAL, SPHERIZE_ENERGY_AUTHALIC};
        static const double presets[] = {0.77, 0.77, 0.0, 0.99};
        static const double weights[] = {0.0, 1e-3, 0.3, 1.0};
        size_t i, j;
        for (i = 0; i < sizeof energies / sizeof energies[0]; i++) {
            for (j = 0; j < sizeof weights / sizeof weights[0]; j++) {
                char what[96];
                spherize_options_init(&o, sizeof o);
                o.energy = energies[i];
                o.area_weight = weights[j];
                r = sentinel_report();
                fill(out2, 3 * MAXV);
                snprintf(what, sizeof what, "map cube, energy %u, area_weight %g",
                         (unsigned)energies[i], weights[j]);
                EXPECT(what, spherize_map(m.pos, 0, m.nv, m.tri, m.nt, &o, out2, &r), SPHERIZE_OK,
                       NULL);
                CHECK(is_sphere_map(&m, out2, 1));
                CHECK(r.area_weight == (weights[j] != 0.0 ? weights[j] : presets[i]));
                CHECK(r.stretch_efficiency > 0 && r.stretch_efficiency <= 1);
                CHECK(r.optimize_iterations <= 4);
                /* no rebalancing but for the balanced energy at its own weight */
                CHECK(r.rebalance_iterations == 0 ||
                      (presets[i] == 0.77 && weights[j] == 0.0 && r.rebalance_iterations <= 24));
                snprintf(what, sizeof what, "validate cube, energy %u, area_weight %g",
                         (unsigned)energies[i], weights[j]);
                EXPECT(what, spherize_validate(m.pos, 0, m.nv, m.tri, m.nt, &o, NULL, NULL),
                       SPHERIZE_OK, NULL);
            }
        }
    }
    /* flags and the other methods' options are accepted */
    spherize_options_init(&o, sizeof o);
    o.flags = SPHERIZE_FLAG_NO_RELAX | SPHERIZE_FLAG_NO_SIMPLIFY | SPHERIZE_FLAG_IGNORE_UNREFERENCED;
    o.curvature = SPHERIZE_CURVATURE_K;
    o.err = 0.2;
    o.iterations = 10;
    o.max_rounds = 3;
    fill(out2, 3 * MAXV);
    r = sentinel_report();
    EXPECT("map cube, flags", spherize_map(m.pos, 0, m.nv, m.tri, m.nt, &o, out2, &r),
           SPHERIZE_OK, NULL);
    CHECK(is_sphere_map(&m, out2, 1));
    /* SPHERIZE_FLAG_NO_RELAX: no final phase of the optimizer */
    CHECK(r.optimize_iterations == 0 && r.relax_moves == 0);
    /* ... also when relax_sweeps is set, which the flag overrides */
    spherize_options_init(&o, sizeof o);
    o.flags = SPHERIZE_FLAG_NO_RELAX;
    o.relax_sweeps = 7;
    r = sentinel_report();
    EXPECT("map cube, NO_RELAX and relax_sweeps 7",
           spherize_map(m.pos, 0, m.nv, m.tri, m.nt, &o, out2, &r), SPHERIZE_OK, NULL);
    CHECK(is_sphere_map(&m, out2, 1));
    CHECK(r.optimize_iterations == 0 && r.relax_moves == 0);
    /* SPHERIZE_FLAG_NEWTON: the final phase takes Newton steps, still bijective */
    CHECK(SPHERIZE_FLAG_NEWTON == 8);
    spherize_options_init(&o, sizeof o);
    o.flags = SPHERIZE_FLAG_NEWTON;
    o.relax_sweeps = 12;
    r = sentinel_report();
    EXPECT("map cube, NEWTON", spherize_map(m.pos, 0, m.nv, m.tri, m.nt, &o, out2, &r),
           SPHERIZE_OK, NULL);
    CHECK(is_sphere_map(&m, out2, 1));
    CHECK(r.optimize_iterations <= 12);
    /* relax_sweeps bounds the iterations of the final phase */
    {
        static const uint32_t sweeps[] = {1, 2, 3, 12};
        size_t i;
        for (i = 0; i < sizeof sweeps / sizeof sweeps[0]; i++) {
            spherize_options_init(&o, sizeof o);
            o.relax_sweeps = sweeps[i];
            r = sentinel_report();
            EXPECT("map cube, relax_sweeps", spherize_map(m.pos, 0, m.nv, m.tri, m.nt, &o, out2, &r),
                   SPHERIZE_OK, NULL);
            CHECK(is_sphere_map(&m, out2, 1));
            CHECK(r.optimize_iterations <= sweeps[i]);
        }
    }

    /* an older, smaller report struct is filled field by field */
    {
        spherize_report small = sentinel_report(), pattern = sentinel_report();
        size_t size = offsetof(spherize_report, input_faces) + sizeof(uint64_t);
        small.struct_size = size;
        fill(out2, 3 * MAXV);
        EXPECT("map cube, older report",
               spherize_map(m.pos, 0, m.nv, m.tri, m.nt, NULL, out2, &small), SPHERIZE_OK, NULL);
        CHECK(small.struct_size == size);
        CHECK(small.input_vertices == 8 && small.input_faces == 12);
        CHECK(bytes_equal((unsigned char *)&small + size, (unsigned char *)&pattern + size,
                          sizeof small - size));
    }

    /* a report of the size before the fields added after the first release */
    {
        spherize_report small = sentinel_report(), pattern = sentinel_report();
        size_t size = offsetof(spherize_report, stretch_efficiency);
        small.struct_size = size;
        EXPECT("map cube, report before stretch_efficiency",
               spherize_map(m.pos, 0, m.nv, m.tri, m.nt, NULL, out2, &small), SPHERIZE_OK, NULL);
        CHECK(small.input_vertices == 8 && small.time_total >= 0 && small.time_total < 60);
        CHECK(bytes_equal((unsigned char *)&small + size, (unsigned char *)&pattern + size,
                          sizeof small - size));
    }

    /* inward wound: accepted, the map keeps the input's orientation */
    fill(out2, 3 * MAXV);
    EXPECT("map inward cube", spherize_map(in.pos, 0, in.nv, in.tri, in.nt, NULL, out2, NULL),
           SPHERIZE_OK, NULL);
    CHECK(is_sphere_map(&in, out2, -1));
    fill(out2, 3 * MAXV);
    EXPECT("map tetrahedron", spherize_map(t.pos, 0, t.nv, t.tri, t.nt, NULL, out2, NULL),
           SPHERIZE_OK, NULL);
    CHECK(is_sphere_map(&t, out2, 1));
}

/* Interleaved and unaligned vertex buffers give the packed result, bit for bit. */
static void test_strides(void) {
    typedef struct vertex {
        double p[3];
        float uv[2];
    } vertex;
    mesh m = cube();
    vertex interleaved[8];
    union {
        double align;
        unsigned char bytes[8 * 28 + 8];
    } odd;
    double packed[3 * 8], out[3 * 8];
    size_t v;
    for (v = 0; v < 8; v++) {
        memcpy(interleaved[v].p, &m.pos[3 * v], 3 * sizeof(double));
        interleaved[v].uv[0] = interleaved[v].uv[1] = -1.0f;
        memcpy(odd.bytes + 28 * v, &m.pos[3 * v], 3 * sizeof(double));
    }
    EXPECT("map packed", spherize_map(m.pos, 0, 8, m.tri, m.nt, NULL, packed, NULL), SPHERIZE_OK,
           NULL);
    EXPECT("map stride 24", spherize_map(m.pos, 24, 8, m.tri, m.nt, NULL, out, NULL), SPHERIZE_OK,
           NULL);
    CHECK(bytes_equal(packed, out, sizeof out));
    EXPECT("map interleaved",
           spherize_map(interleaved[0].p, sizeof(vertex), 8, m.tri, m.nt, NULL, out, NULL),
           SPHERIZE_OK, NULL);
    CHECK(bytes_equal(packed, out, sizeof out));
    /* 28 bytes apart: every point but the first is misaligned for double */
    EXPECT("map stride 28",
           spherize_map(&odd.align, 28, 8, m.tri, m.nt, NULL, out, NULL),
           SPHERIZE_OK, NULL);
    CHECK(bytes_equal(packed, out, sizeof out));
    fill(out, 3 * 8);
    EXPECT("map stride 16", spherize_map(m.pos, 16, 8, m.tri, m.nt, NULL, out, NULL),
           SPHERIZE_INVALID_OPTION, "the stride of positions is 16 bytes");
    CHECK(untouched(out, 3 * 8));
}

static void test_unreferenced(void) {
    mesh m = tetrahedron();
    double out[3 * MAXV];
    spherize_options o;
    spherize_report r = sentinel_report();
    size_t unref = 99;
    int32_t orientation = 0;
    add_vertex(&m, 0.5, 0.25, 3.0);
    check_refused("tetrahedron + unused vertex", &m, SPHERIZE_UNREFERENCED_VERTEX,
                  "vertex 4 is used by no face (1 such vertices", 0);
    spherize_options_init(&o, sizeof o);
    o.flags = SPHERIZE_FLAG_IGNORE_UNREFERENCED;
    EXPECT("validate, ignore unreferenced",
           spherize_validate(m.pos, 0, m.nv, m.tri, m.nt, &o, &orientation, &unref), SPHERIZE_OK,
           NULL);
    CHECK(unref == 1 && orientation == 1);
    fill(out, 3 * MAXV);
    EXPECT("map, ignore unreferenced", spherize_map(m.pos, 0, m.nv, m.tri, m.nt, &o, out, &r),
           SPHERIZE_OK, NULL);
    CHECK(is_sphere_map(&m, out, 1)); /* the unused vertex too is a unit vector */
    CHECK(r.unreferenced_vertices == 1 && r.input_vertices == 5);
    {
        spherize_distortion d = sentinel_distortion();
        EXPECT("measure with an unused vertex",
               spherize_measure(m.pos, 0, m.nv, m.tri, m.nt, out, 0, &d), SPHERIZE_OK, NULL);
    }
}

static void test_invalid_meshes(void) {
    mesh m;

    m = tetrahedron();
    m.nv = 3;
    m.nt = 1;
    check_refused("3 vertices", &m, SPHERIZE_TOO_FEW_VERTICES,
                  "the mesh has 3 vertices; a closed triangulated surface needs at least 4", 1);
    m = tetrahedron();
    m.nt = 3;
    check_refused("3 faces", &m, SPHERIZE_TOO_FEW_VERTICES, "the mesh has 3 faces", 1);

    m = tetrahedron();
    m.tri[7] = 7;
    check_refused("index 7", &m, SPHERIZE_INDEX_OUT_OF_RANGE,
                  "face 2 uses vertex 7 but there are 4 vertices", 1);

    m = tetrahedron();
    m.pos[3 * 2 + 1] = NAN;
    check_refused("NaN", &m, SPHERIZE_NON_FINITE_COORDINATE,
                  "vertex 2 has a non-finite coordinate (y = NaN)", 1);
    m = tetrahedron();
    m.pos[3 * 3 + 2] = -INFINITY;
    check_refused("-inf", &m, SPHERIZE_NON_FINITE_COORDINATE,
                  "vertex 3 has a non-finite coordinate (z = -inf)", 1);

    m = tetrahedron();
    m.tri[3 * 1 + 2] = m.tri[3 * 1];
    check_refused("repeated vertex", &m, SPHERIZE_DEGENERATE_FACE, "face 1 uses vertex 0 twice", 1);

    /* cube with vertex 2 moved onto the segment 0-3: face (0, 2, 3) is collinear */
    m = cube();
    m.pos[3 * 2] = 0;
    m.pos[3 * 2 + 1] = 0;
    m.pos[3 * 2 + 2] = -1;
    check_refused("collinear face", &m, SPHERIZE_DEGENERATE_FACE,
                  "face 0 has zero area: its corners (vertices 0, 2, 3) are collinear", 1);

    m = tetrahedron();
    add_face(&m, 2, 0, 1);
    check_refused("duplicate face", &m, SPHERIZE_DUPLICATE_FACE,
                  "faces 0 and 4 both use vertices (0, 1, 2)", 1);

    m = tetrahedron();
    add_vertex(&m, 2, 2, 2);
    add_face(&m, 0, 1, 4);
    check_refused("edge of 3 faces", &m, SPHERIZE_NON_MANIFOLD_EDGE,
                  "edge (0, 1) is shared by 3 faces (faces 0, 1, 4)", 1);

    {
        /* two tetrahedra sharing vertex 0 */
        mesh a = tetrahedron(), b = tetrahedron();
        size_t f;
        m = join(a, &b, 2.0);
        /* glue: vertex 4 (the copy of 0) becomes 0, then drop it by moving vertex 7 into slot 4 */
        for (f = 0; f < m.nt * 3; f++) {
            if (m.tri[f] == 4) m.tri[f] = 0;
            if (m.tri[f] == 7) m.tri[f] = 4;
        }
        memcpy(&m.pos[3 * 4], &m.pos[3 * 7], 3 * sizeof(double));
        m.nv = 7;
        check_refused("pinched vertex", &m, SPHERIZE_NON_MANIFOLD_VERTEX,
                      "vertex 0 is pinched: its link has 2 components (6 faces meet there)", 1);
    }

    m = cube();
    m.nt = 11;
    check_refused("cube minus a face", &m, SPHERIZE_OPEN_BOUNDARY,
                  "the surface is open: 3 boundary edges", 1);

    m = tetrahedron();
    {
        uint32_t tmp = m.tri[3 * 3 + 1];
        m.tri[3 * 3 + 1] = m.tri[3 * 3 + 2];
        m.tri[3 * 3 + 2] = tmp;
    }
    check_refused("one face flipped", &m, SPHERIZE_INCONSISTENT_ORIENTATION,
                  "their orientations disagree", 1);

    {
        mesh a = tetrahedron(), b = tetrahedron();
        m = join(a, &b, 5.0);
        check_refused("two tetrahedra", &m, SPHERIZE_MULTIPLE_COMPONENTS,
                      "the faces form 2 connected components (face 0 and face 4 are in different ones)",
                      1);
    }

    m = torus(4);
    check_refused("torus", &m, SPHERIZE_GENUS_NOT_ZERO,
                  "genus is 1 (V - E + F = 16 - 48 + 32 = 0), only genus 0", 1);

    /* a flat, closed, double-sided square: zero enclosed volume */
    memset(&m, 0, sizeof m);
    add_vertex(&m, -1, -1, 0);
    add_vertex(&m, 1, -1, 0);
    add_vertex(&m, 1, 1, 0);
    add_vertex(&m, -1, 1, 0);
    add_vertex(&m, 0, 0, 0);
    add_face(&m, 0, 1, 4);
    add_face(&m, 1, 2, 4);
    add_face(&m, 2, 3, 4);
    add_face(&m, 3, 0, 4);
    add_face(&m, 0, 2, 1);
    add_face(&m, 0, 3, 2);
    check_refused("flat", &m, SPHERIZE_ZERO_VOLUME, "the enclosed volume is 0", 1);
}

static void test_null_and_bad_arguments(void) {
    mesh m = cube();
    double out[3 * MAXV], sphere[3 * MAXV];
    spherize_options o;
    spherize_report r = sentinel_report(), r0;
    spherize_distortion d = sentinel_distortion(), d0 = d;
    size_t nv = 12345, nt = 12345;

    fill(out, 3 * MAXV);
    EXPECT("map NULL positions", spherize_map(NULL, 0, m.nv, m.tri, m.nt, NULL, out, NULL),
           SPHERIZE_NULL_ARGUMENT, "positions is NULL");
    EXPECT("map NULL triangles", spherize_map(m.pos, 0, m.nv, NULL, m.nt, NULL, out, NULL),
           SPHERIZE_NULL_ARGUMENT, "triangles is NULL");
    EXPECT("map NULL out_sphere", spherize_map(m.pos, 0, m.nv, m.tri, m.nt, NULL, NULL, &r),
           SPHERIZE_NULL_ARGUMENT, "out_sphere is NULL");
    CHECK(untouched(out, 3 * MAXV));
    EXPECT("validate NULL positions", spherize_validate(NULL, 0, m.nv, m.tri, m.nt, NULL, NULL, NULL),
           SPHERIZE_NULL_ARGUMENT, "positions is NULL");
    EXPECT("validate NULL triangles", spherize_validate(m.pos, 0, m.nv, NULL, m.nt, NULL, NULL, NULL),
           SPHERIZE_NULL_ARGUMENT, "triangles is NULL");
    EXPECT("simplify NULL out_vertex_count",
           spherize_simplify(m.pos, 0, m.nv, m.tri, m.nt, NULL, 0, 0, NULL, &nt, NULL, NULL, NULL),
           SPHERIZE_NULL_ARGUMENT, "out_vertex_count is NULL");
    EXPECT("simplify NULL out_triangle_count",
           spherize_simplify(m.pos, 0, m.nv, m.tri, m.nt, NULL, 0, 0, &nv, NULL, NULL, NULL, NULL),
           SPHERIZE_NULL_ARGUMENT, "out_triangle_count is NULL");
    EXPECT("simplify NULL positions",
           spherize_simplify(NULL, 0, m.nv, m.tri, m.nt, NULL, 0, 0, &nv, &nt, NULL, NULL, NULL),
           SPHERIZE_NULL_ARGUMENT, "positions is NULL");
    CHECK(nv == 12345 && nt == 12345);
    EXPECT("measure NULL out", spherize_measure(m.pos, 0, m.nv, m.tri, m.nt, m.pos, 0, NULL),
           SPHERIZE_NULL_ARGUMENT, "out_distortion is NULL");
    EXPECT("measure NULL sphere", spherize_measure(m.pos, 0, m.nv, m.tri, m.nt, NULL, 0, &d),
           SPHERIZE_NULL_ARGUMENT, "sphere is NULL");
    EXPECT("measure NULL positions", spherize_measure(NULL, 0, m.nv, m.tri, m.nt, m.pos, 0, &d),
           SPHERIZE_NULL_ARGUMENT, "positions is NULL");
    CHECK(bytes_equal(&d, &d0, sizeof d));

    /* bad options: each refused by map and validate, nothing written */
#define BAD_OPTION(field_assignment, needle)                                                   \
    do {                                                                                       \
        spherize_options_init(&o, sizeof o);                                                   \
        field_assignment;                                                                      \
        fill(out, 3 * MAXV);                                                                   \
        r = sentinel_report();                                                                 \
        r0 = r;                                                                                \
        EXPECT("map: " #field_assignment, spherize_map(m.pos, 0, m.nv, m.tri, m.nt, &o, out, &r), \
               SPHERIZE_INVALID_OPTION, needle);                                               \
        CHECK(untouched(out, 3 * MAXV));                                                       \
        CHECK(bytes_equal(&r, &r0, sizeof r));                                                 \
        EXPECT("validate: " #field_assignment,                                                 \
               spherize_validate(m.pos, 0, m.nv, m.tri, m.nt, &o, NULL, NULL),                 \
               SPHERIZE_INVALID_OPTION, needle);                                               \
    } while (0)
    BAD_OPTION(o.struct_size = 0, "spherize_options.struct_size is 0");
    BAD_OPTION(o.struct_size = 4, "spherize_options.struct_size is 4");
    BAD_OPTION(o.struct_size = sizeof o + 8, "built against a newer spherize.h");
    BAD_OPTION(o.flags = 0x100, "flags has unknown bits 0x100");
    BAD_OPTION(o.method = 9, "method is 9");
    BAD_OPTION(o.curvature = 7, "curvature is 7");
    BAD_OPTION(o.err = -0.5, "err is -0.5");
    BAD_OPTION(o.err = 2, "err is 2");
    BAD_OPTION(o.err = NAN, "err is NaN");
    BAD_OPTION(o.dist = -1, "dist is -1");
    BAD_OPTION(o.dist = INFINITY, "dist is inf");
    BAD_OPTION(o.energy = 99, "energy is 99 but must be 0 (default), 1 (SPHERIZE_ENERGY_BALANCED), "
                              "2 (SPHERIZE_ENERGY_CONFORMAL) or 3 (SPHERIZE_ENERGY_AUTHALIC)");
    BAD_OPTION(o.energy = 4, "energy is 4");
    BAD_OPTION(o.area_weight = -0.5, "area_weight is -0.5 but must be 0 (the energy's own weight) "
                                     "or in (0, 1]");
    BAD_OPTION(o.area_weight = 1.5, "area_weight is 1.5");
    BAD_OPTION(o.area_weight = NAN, "area_weight is NaN");
    BAD_OPTION(o.area_weight = -INFINITY, "area_weight is -inf");
    BAD_OPTION((o.energy = SPHERIZE_ENERGY_CONFORMAL, o.area_weight = 1.0 + 1e-12),
               "area_weight is 1.000000000001");
    BAD_OPTION(o.threads = 5000, "threads is 5000 but must be at most 1024 (0: one per core)");
    BAD_OPTION(o.threads = SPHERIZE_MAX_THREADS + 1, "threads is 1025");
    BAD_OPTION(o.threads = UINT32_MAX, "threads is 4294967295");
#undef BAD_OPTION

    /* a bad report struct is refused before any work */
    fill(out, 3 * MAXV);
    r = sentinel_report();
    r.struct_size = sizeof r + 8;
    EXPECT("map, newer report", spherize_map(m.pos, 0, m.nv, m.tri, m.nt, NULL, out, &r),
           SPHERIZE_INVALID_OPTION, "spherize_report.struct_size is");
    CHECK(untouched(out, 3 * MAXV));
    r.struct_size = 0;
    EXPECT("map, report size 0", spherize_map(m.pos, 0, m.nv, m.tri, m.nt, NULL, out, &r),
           SPHERIZE_INVALID_OPTION, "spherize_report.struct_size is 0");
    CHECK(untouched(out, 3 * MAXV));

    /* measure: bad sphere input */
    EXPECT("map for measure", spherize_map(m.pos, 0, m.nv, m.tri, m.nt, NULL, sphere, NULL),
           SPHERIZE_OK, NULL);
    sphere[3 * 3] = NAN;
    EXPECT("measure NaN sphere", spherize_measure(m.pos, 0, m.nv, m.tri, m.nt, sphere, 0, &d),
           SPHERIZE_NON_FINITE_COORDINATE, "sphere point 3 has a non-finite coordinate (x = NaN)");
    EXPECT("measure sphere stride 8", spherize_measure(m.pos, 0, m.nv, m.tri, m.nt, m.pos, 8, &d),
           SPHERIZE_INVALID_OPTION, "the stride of sphere is 8 bytes");
    d.struct_size = 3;
    EXPECT("measure distortion size 3",
           spherize_measure(m.pos, 0, m.nv, m.tri, m.nt, m.pos, 0, &d), SPHERIZE_INVALID_OPTION,
           "spherize_distortion.struct_size is 3");
    d.struct_size = sizeof d;
    CHECK(bytes_equal(&d, &d0, sizeof d));
}

static void test_simplify(void) {
    mesh m = cube(), in = inward(cube());
    size_t nv = 0, nt = 0, nv2 = 0, nt2 = 0, i;
    double pos[3 * MAXV];
    uint32_t ids[MAXV], tris[3 * MAXT];
    spherize_options o;

    EXPECT("simplify count query",
           spherize_simplify(m.pos, 0, m.nv, m.tri, m.nt, NULL, 0, 0, &nv, &nt, NULL, NULL, NULL),
           SPHERIZE_OK, NULL);
    CHECK(nv >= 4 && nv <= m.nv && nt == 2 * nv - 4);
    fill(pos, 3 * MAXV);
    EXPECT("simplify",
           spherize_simplify(m.pos, 0, m.nv, m.tri, m.nt, NULL, nv, nt, &nv2, &nt2, pos, ids, tris),
           SPHERIZE_OK, NULL);
    CHECK(nv2 == nv && nt2 == nt);
    for (i = 0; i < nv; i++) {
        CHECK(ids[i] < m.nv && (i == 0 || ids[i] > ids[i - 1]));
        CHECK(isfinite(pos[3 * i]) && isfinite(pos[3 * i + 1]) && isfinite(pos[3 * i + 2]));
    }
    CHECK(untouched(pos + 3 * nv, 3 * (MAXV - nv)));
    for (i = 0; i < 3 * nt; i++) CHECK(tris[i] < nv);
    /* optional buffers: only the triangles */
    EXPECT("simplify, triangles only",
           spherize_simplify(m.pos, 0, m.nv, m.tri, m.nt, NULL, 0, nt, &nv2, &nt2, NULL, NULL, tris),
           SPHERIZE_OK, NULL);

    /* buffers too small: nothing written, the message says what is needed */
    if (nv > 0 && nt > 0) {
        nv2 = nt2 = 12345;
        fill(pos, 3 * MAXV);
        EXPECT("simplify, vertex_capacity too small",
               spherize_simplify(m.pos, 0, m.nv, m.tri, m.nt, NULL, nv - 1, nt, &nv2, &nt2, pos,
                                 NULL, NULL),
               SPHERIZE_BUFFER_TOO_SMALL, "vertices but vertex_capacity is");
        CHECK(untouched(pos, 3 * MAXV) && nv2 == 12345 && nt2 == 12345);
        memset(ids, 0x5a, sizeof ids);
        EXPECT("simplify, ids capacity too small",
               spherize_simplify(m.pos, 0, m.nv, m.tri, m.nt, NULL, nv - 1, nt, &nv2, &nt2, NULL,
                                 ids, NULL),
               SPHERIZE_BUFFER_TOO_SMALL, "vertices but vertex_capacity is");
        CHECK(ids[0] == 0x5a5a5a5au && nv2 == 12345);
        memset(tris, 0x5a, sizeof tris);
        EXPECT("simplify, triangle_capacity too small",
               spherize_simplify(m.pos, 0, m.nv, m.tri, m.nt, NULL, nv, nt - 1, &nv2, &nt2, pos,
                                 ids, tris),
               SPHERIZE_BUFFER_TOO_SMALL, "triangles but triangle_capacity is");
        CHECK(tris[0] == 0x5a5a5a5au && untouched(pos, 3 * MAXV) && nt2 == 12345);
    }

    /* no simplification: the input itself, in its coordinates and winding */
    spherize_options_init(&o, sizeof o);
    o.flags = SPHERIZE_FLAG_NO_SIMPLIFY;
    EXPECT("simplify, no simplification, inward",
           spherize_simplify(in.pos, 0, in.nv, in.tri, in.nt, &o, MAXV, MAXT, &nv, &nt, pos, ids,
                             tris),
           SPHERIZE_OK, NULL);
    CHECK(nv == in.nv && nt == in.nt);
    for (i = 0; i < nv && i < in.nv; i++) {
        CHECK(ids[i] == i);
        CHECK(fabs(pos[3 * i] - in.pos[3 * i]) < 1e-12 &&
              fabs(pos[3 * i + 1] - in.pos[3 * i + 1]) < 1e-12 &&
              fabs(pos[3 * i + 2] - in.pos[3 * i + 2]) < 1e-12);
    }
    CHECK(nt == in.nt && bytes_equal(tris, in.tri, 3 * in.nt * sizeof(uint32_t)));
}

static void test_measure(void) {
    mesh m = cube();
    double sphere[3 * MAXV];
    spherize_distortion d = sentinel_distortion(), d0 = d;
    EXPECT("map", spherize_map(m.pos, 0, m.nv, m.tri, m.nt, NULL, sphere, NULL), SPHERIZE_OK, NULL);
    EXPECT("measure", spherize_measure(m.pos, 0, m.nv, m.tri, m.nt, sphere, 0, &d), SPHERIZE_OK,
           NULL);
    CHECK(d.struct_size == sizeof d);
    CHECK(!bytes_equal(&d, &d0, sizeof d));
    CHECK(d.flipped == 0 && d.degenerate == 0);
    CHECK(isfinite(d.angle_sum) && d.angle_sum >= 0 && isfinite(d.area) && d.area >= 0);
    CHECK(isfinite(d.angle_mean) && d.angle_mean >= 0 && d.angle_mean <= d.angle_sum);
    CHECK(d.conformal_max >= d.conformal_mean);
    CHECK(d.stretch_efficiency > 0 && d.stretch_efficiency <= 1);
    CHECK(isfinite(d.area_ratio_std) && d.area_ratio_std >= 0);
    /* the report of the map measured the same map */
    {
        spherize_report r = sentinel_report();
        double s2[3 * MAXV];
        EXPECT("map with report", spherize_map(m.pos, 0, m.nv, m.tri, m.nt, NULL, s2, &r),
               SPHERIZE_OK, NULL);
        CHECK(bytes_equal(s2, sphere, m.nv * 3 * sizeof(double)));
        CHECK(fabs(r.stretch_efficiency - d.stretch_efficiency) <= 1e-12);
        CHECK(fabs(r.area_ratio_std - d.area_ratio_std) <= 1e-12 * (1 + d.area_ratio_std));
        CHECK(fabs(r.log_area_std - d.log_area_std) <= 1e-12 * (1 + d.log_area_std));
    }
    /* the identity of the cube: no stretch, every face keeps its share of the area */
    {
        spherize_distortion id = sentinel_distortion();
        EXPECT("measure identity", spherize_measure(m.pos, 0, m.nv, m.tri, m.nt, m.pos, 0, &id),
               SPHERIZE_OK, NULL);
        CHECK(fabs(id.stretch_efficiency - 1.0) <= 1e-12 && id.stretch_efficiency <= 1.0);
        CHECK(id.area_ratio_std >= 0 && id.area_ratio_std <= 1e-12);
    }
    /* the box [-2, 2] x [-1, 1]^2 onto the cube, by hand: the 4 triangles facing +-x keep
     * their shape (L2^2 = 1, A_M = A_S = 2); the 8 others are stretched by diag(2, 1)
     * (L2^2 = (4 + 1) / 2, A_M = 4, A_S = 2). L2^2 = (4*2*1 + 8*4*2.5) / 40 * 24 / 40 = 1.32,
     * efficiency 25/33. Area ratios (2/24)/(2/40) = 5/3 (4 faces) and (2/24)/(4/40) = 5/6
     * (8 faces): mean 10/9, standard deviation 5 / (9 sqrt 2). */
    {
        mesh box = cube();
        spherize_distortion b = sentinel_distortion();
        size_t v;
        for (v = 0; v < box.nv; v++) box.pos[3 * v] *= 2.0;
        EXPECT("measure box onto cube",
               spherize_measure(box.pos, 0, box.nv, box.tri, box.nt, m.pos, 0, &b), SPHERIZE_OK,
               NULL);
        CHECK(fabs(b.stretch_efficiency - 25.0 / 33.0) <= 1e-14);
        CHECK(fabs(b.area_ratio_std - 5.0 / (9.0 * sqrt(2.0))) <= 1e-14);
    }
    /* a struct of the size before stretch_efficiency: the new fields stay unwritten */
    {
        spherize_distortion small = sentinel_distortion(), pattern = sentinel_distortion();
        size_t size = offsetof(spherize_distortion, stretch_efficiency);
        small.struct_size = size;
        EXPECT("measure, struct before stretch_efficiency",
               spherize_measure(m.pos, 0, m.nv, m.tri, m.nt, sphere, 0, &small), SPHERIZE_OK, NULL);
        CHECK(small.conformal_max == d.conformal_max);
        CHECK(bytes_equal((unsigned char *)&small + size, (unsigned char *)&pattern + size,
                          sizeof small - size));
    }
    /* an older, smaller struct: only the fields that fit */
    {
        spherize_distortion small = sentinel_distortion(), pattern = sentinel_distortion();
        size_t size = offsetof(spherize_distortion, angle_mean);
        small.struct_size = size;
        EXPECT("measure, older struct",
               spherize_measure(m.pos, 0, m.nv, m.tri, m.nt, sphere, 0, &small), SPHERIZE_OK, NULL);
        CHECK(small.angle_sum == d.angle_sum);
        CHECK(bytes_equal((unsigned char *)&small + size, (unsigned char *)&pattern + size,
                          sizeof small - size));
    }
}

static void test_progress_and_cancel(void) {
    mesh m = cube();
    double out[3 * MAXV];
    spherize_options o;
    spherize_report r = sentinel_report(), r0 = r;
    progress_log log;

    spherize_options_init(&o, sizeof o);
    o.progress = on_progress;
    o.user_data = &log;

    memset(&log, 0, sizeof log);
    log.self = &log;
    log.cancel_at_stage = 99;
    EXPECT("map with progress", spherize_map(m.pos, 0, m.nv, m.tri, m.nt, &o, out, NULL),
           SPHERIZE_OK, NULL);
    CHECK(log.calls >= 2 && log.bad == 0);
    CHECK(log.first_stage == SPHERIZE_STAGE_VALIDATE);
    CHECK(log.last_stage == SPHERIZE_STAGE_CERTIFY);

    /* cancel at the first call */
    memset(&log, 0, sizeof log);
    log.self = &log;
    log.cancel_at_stage = SPHERIZE_STAGE_VALIDATE;
    fill(out, 3 * MAXV);
    EXPECT("map cancelled at once", spherize_map(m.pos, 0, m.nv, m.tri, m.nt, &o, out, &r),
           SPHERIZE_CANCELLED, "cancelled by the progress callback");
    CHECK(log.calls == 1);
    CHECK(untouched(out, 3 * MAXV));
    CHECK(bytes_equal(&r, &r0, sizeof r));

    /* cancel in the last stage: the map is computed but not written */
    memset(&log, 0, sizeof log);
    log.self = &log;
    log.cancel_at_stage = SPHERIZE_STAGE_CERTIFY;
    fill(out, 3 * MAXV);
    EXPECT("map cancelled while certifying", spherize_map(m.pos, 0, m.nv, m.tri, m.nt, &o, out, &r),
           SPHERIZE_CANCELLED, "cancelled by the progress callback");
    CHECK(log.calls >= 2 && log.last_stage == SPHERIZE_STAGE_CERTIFY);
    CHECK(untouched(out, 3 * MAXV));
    CHECK(bytes_equal(&r, &r0, sizeof r));
}

/* A bumpy, stretched latitude-longitude sphere of 2 + (lat - 1) * lon vertices and
 * 2 * lon * (lat - 1) faces, outward wound, in malloc'd arrays (free with free_big). */
typedef struct big_mesh {
    double *pos;
    size_t nv;
    uint32_t *tri;
    size_t nt;
} big_mesh;

static big_mesh bumpy_sphere(int lat, int lon) {
    const double pi = 3.14159265358979323846;
    big_mesh m;
    int i, j;
    size_t v = 0, f = 0;
    uint32_t south;
    m.nv = 2 + (size_t)(lat - 1) * (size_t)lon;
    m.nt = 2 * (size_t)lon * (size_t)(lat - 1);
    m.pos = (double *)malloc(3 * m.nv * sizeof(double));
    m.tri = (uint32_t *)malloc(3 * m.nt * sizeof(uint32_t));
    if (m.pos == NULL || m.tri == NULL) {
        fprintf(stderr, "out of memory\n");
        exit(1);
    }
#define PUT_VERTEX(theta, phi)                                                                   \
    do {                                                                                         \
        double r_ = 1.0 + 0.15 * sin(3 * (theta)) * cos(4 * (phi));                              \
        m.pos[3 * v] = 1.6 * r_ * sin(theta) * cos(phi);                                         \
        m.pos[3 * v + 1] = r_ * sin(theta) * sin(phi);                                           \
        m.pos[3 * v + 2] = 0.8 * r_ * cos(theta);                                                \
        v++;                                                                                     \
    } while (0)
    PUT_VERTEX(0.0, 0.0); /* north pole, vertex 0 */
    for (i = 1; i < lat; i++) {
        for (j = 0; j < lon; j++) PUT_VERTEX(pi * i / lat, 2 * pi * j / lon);
    }
    PUT_VERTEX(pi, 0.0); /* south pole */
#undef PUT_VERTEX
    south = (uint32_t)(m.nv - 1);
#define RING(i, j) ((uint32_t)(1 + (size_t)((i) - 1) * (size_t)lon + (size_t)((j) % lon)))
#define PUT_FACE(a, b, c) (m.tri[3 * f] = (a), m.tri[3 * f + 1] = (b), m.tri[3 * f + 2] = (c), f++)
    for (j = 0; j < lon; j++) {
        PUT_FACE(0, RING(1, j), RING(1, j + 1));
        PUT_FACE(south, RING(lat - 1, j + 1), RING(lat - 1, j));
    }
    for (i = 1; i < lat - 1; i++) {
        for (j = 0; j < lon; j++) {
            PUT_FACE(RING(i, j), RING(i + 1, j), RING(i + 1, j + 1));
            PUT_FACE(RING(i, j), RING(i + 1, j + 1), RING(i, j + 1));
        }
    }
#undef PUT_FACE
#undef RING
    CHECK(v == m.nv && f == m.nt);
    return m;
}

static void free_big(big_mesh *m) {
    free(m->pos);
    free(m->tri);
}

/* The map does not depend on the number of threads of the optimizer: byte for byte the same
 * sphere for 1, 2, 3 threads and the default (one per core). The mesh has more than 4096
 * faces, so that the optimizer's sums run in more than one chunk. */
static void test_threads(void) {
    big_mesh m = bumpy_sphere(40, 64);
    static const uint32_t counts[] = {1, 2, 3, 0};
    double *first = (double *)malloc(3 * m.nv * sizeof(double));
    double *out = (double *)malloc(3 * m.nv * sizeof(double));
    spherize_report r0 = sentinel_report(), r;
    size_t i, f;
    int positive = 1;
    if (first == NULL || out == NULL) {
        fprintf(stderr, "out of memory\n");
        exit(1);
    }
    CHECK(m.nv == 2498 && m.nt == 4992);
    for (i = 0; i < sizeof counts / sizeof counts[0]; i++) {
        spherize_options o;
        char what[64];
        double *dst = i == 0 ? first : out;
        spherize_options_init(&o, sizeof o);
        o.threads = counts[i];
        r = sentinel_report();
        snprintf(what, sizeof what, "map bumpy sphere, %u threads", (unsigned)counts[i]);
        EXPECT(what, spherize_map(m.pos, 0, m.nv, m.tri, m.nt, &o, dst, &r), SPHERIZE_OK, NULL);
        CHECK(r.flipped_faces == 0 && r.degenerate_faces == 0);
        CHECK(r.optimize_levels > 0 && r.optimize_iterations > 0 &&
              r.optimize_iterations <= 4);
        if (i == 0) {
            r0 = r;
            for (f = 0; f < m.nt; f++) {
                const uint32_t *t = &m.tri[3 * f];
                if (!(det3(&first[3 * t[0]], &first[3 * t[1]], &first[3 * t[2]]) > 0)) positive = 0;
            }
            CHECK(positive);
        } else {
            CHECK(bytes_equal(first, out, 3 * m.nv * sizeof(double)));
            CHECK(r.relax_moves == r0.relax_moves && r.splits == r0.splits);
            CHECK(r.optimize_levels == r0.optimize_levels &&
                  r.optimize_iterations == r0.optimize_iterations &&
                  r.rebalance_iterations == r0.rebalance_iterations);
            CHECK(bytes_equal(&r.stretch_efficiency, &r0.stretch_efficiency, sizeof(double)));
            CHECK(bytes_equal(&r.angle_distortion_sum, &r0.angle_distortion_sum, sizeof(double)));
        }
    }
    free(first);
    free(out);
    free_big(&m);
}

static void test_baselines(void) {
    mesh m = dented_bipyramid(), c = cube();
    double out[3 * MAXV];
    spherize_options o;
    spherize_status s;

    EXPECT("validate dented bipyramid",
           spherize_validate(m.pos, 0, m.nv, m.tri, m.nt, NULL, NULL, NULL), SPHERIZE_OK, NULL);
    spherize_options_init(&o, sizeof o);
    o.method = SPHERIZE_METHOD_RADIAL;
    fill(out, 3 * MAXV);
    EXPECT("radial on a mesh that is not star-shaped",
           spherize_map(m.pos, 0, m.nv, m.tri, m.nt, &o, out, NULL), SPHERIZE_NOT_STAR_SHAPED,
           NULL);
    CHECK(untouched(out, 3 * MAXV));

    /* Alexa either converges to a valid map or says it did not, writing nothing. */
    o.method = SPHERIZE_METHOD_ALEXA;
    o.alexa_iterations = 200;
    fill(out, 3 * MAXV);
    s = spherize_map(c.pos, 0, c.nv, c.tri, c.nt, &o, out, NULL);
    CHECK(s == SPHERIZE_OK || s == SPHERIZE_DID_NOT_CONVERGE);
    if (s == SPHERIZE_OK) {
        CHECK(is_sphere_map(&c, out, 1));
    } else {
        CHECK(untouched(out, 3 * MAXV));
    }
}

static void test_last_error_message(void) {
    mesh m = tetrahedron();
    char small[5];
    size_t n, k;
    m.tri[7] = 7;
    spherize_validate(m.pos, 0, m.nv, m.tri, m.nt, NULL, NULL, NULL);
    n = spherize_last_error_message(NULL, 0);
    CHECK(n == strlen("face 2 uses vertex 7 but there are 4 vertices"));
    CHECK(spherize_last_error_message(NULL, 100) == n);
    memset(small, 'x', sizeof small);
    k = spherize_last_error_message(small, sizeof small);
    CHECK(k == n);
    CHECK(memcmp(small, "face", 4) == 0 && small[4] == '\0');
    memset(small, 'x', sizeof small);
    CHECK(spherize_last_error_message(small, 0) == n && small[0] == 'x');
    CHECK(spherize_last_error_message(small, 1) == n && small[0] == '\0');
    CHECK(strcmp(last_message(), "face 2 uses vertex 7 but there are 4 vertices") == 0);
    /* a successful call leaves the last failure's message */
    m = tetrahedron();
    CHECK(spherize_validate(m.pos, 0, m.nv, m.tri, m.nt, NULL, NULL, NULL) == SPHERIZE_OK);
    CHECK(strcmp(last_message(), "face 2 uses vertex 7 but there are 4 vertices") == 0);
}

int main(void) {
    test_version();
    test_status_names();
    test_options_init();
    test_map_success();
    test_strides();
    test_unreferenced();
    test_invalid_meshes();
    test_null_and_bad_arguments();
    test_simplify();
    test_measure();
    test_progress_and_cancel();
    test_threads();
    test_baselines();
    test_last_error_message();
    printf("consumer.c: %d checks, %d failed\n", checks, failures);
    return failures == 0 ? 0 : 1;
}
