/* The host survives memory exhaustion (issue 11): under an address-space
 * limit (setrlimit RLIMIT_AS), spherize_map and spherize_validate on a mesh
 * too large for it return SPHERIZE_OUT_OF_MEMORY with a message saying so;
 * the caller frees the mesh, and the same process then maps a small mesh
 * successfully. Run by ctest as cpp.oom; exit 77 (skipped) where RLIMIT_AS
 * is not available. */
#include "spherize.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#if defined(__linux__)
#include <sys/resource.h>
#define HAVE_RLIMIT_AS 1
#endif

typedef struct {
    double *p;
    uint32_t *t;
    size_t nv, nt;
} mesh;

/* A latitude-longitude sphere: 2 poles and rings-1 rings of `seg` vertices;
 * 2 seg (rings - 1) faces, wound outward. NULL arrays when malloc fails. */
static mesh uv_sphere(size_t rings, size_t seg) {
    mesh m;
    size_t r, s, f = 0;
    const double pi = 3.14159265358979323846;
    m.nv = 2 + (rings - 1) * seg;
    m.nt = 2 * seg * (rings - 1);
    m.p = malloc(3 * m.nv * sizeof *m.p);
    m.t = malloc(3 * m.nt * sizeof *m.t);
    if (!m.p || !m.t) {
        return m;
    }
    m.p[0] = 0, m.p[1] = 0, m.p[2] = 1;
    m.p[3] = 0, m.p[4] = 0, m.p[5] = -1;
    for (r = 1; r < rings; r++) {
        double th = pi * (double)r / (double)rings;
        for (s = 0; s < seg; s++) {
            double ph = 2 * pi * (double)s / (double)seg;
            double *q = m.p + 3 * (2 + (r - 1) * seg + s);
            q[0] = sin(th) * cos(ph);
            q[1] = sin(th) * sin(ph);
            q[2] = cos(th);
        }
    }
#define V(r, s) ((uint32_t)(2 + ((r) - 1) * seg + ((s) % seg)))
#define FACE(a, b, c) (m.t[3 * f] = (a), m.t[3 * f + 1] = (b), m.t[3 * f + 2] = (c), f++)
    for (s = 0; s < seg; s++) {
        FACE(0, V(1, s), V(1, s + 1));
        FACE(1, V(rings - 1, s + 1), V(rings - 1, s));
    }
    for (r = 1; r + 1 < rings; r++) {
        for (s = 0; s < seg; s++) {
            FACE(V(r, s), V(r + 1, s), V(r + 1, s + 1));
            FACE(V(r, s), V(r + 1, s + 1), V(r, s + 1));
        }
    }
    return m;
}

static void free_mesh(mesh *m) {
    free(m->p);
    free(m->t);
    m->p = NULL;
    m->t = NULL;
}

static int failures = 0;
#define CHECK(c, ...)                                                                 \
    do {                                                                              \
        if (!(c)) {                                                                   \
            fprintf(stderr, "FAILED %s:%d: %s: ", __FILE__, __LINE__, #c);            \
            fprintf(stderr, __VA_ARGS__);                                             \
            fprintf(stderr, "\n");                                                    \
            failures++;                                                               \
        }                                                                             \
    } while (0)

static const char *last_error(void) {
    static char buf[1024];
    spherize_last_error_message(buf, sizeof buf);
    return buf;
}

/* The process's address space in use (bytes), from /proc/self/statm. */
static size_t address_space_in_use(void) {
    unsigned long pages = 0;
    FILE *f = fopen("/proc/self/statm", "r");
    if (f) {
        if (fscanf(f, "%lu", &pages) != 1) {
            pages = 0;
        }
        fclose(f);
    }
    return (size_t)pages * 4096;
}

static int map_small(const char *when) {
    mesh s = uv_sphere(12, 16);
    double *out = malloc(3 * s.nv * sizeof *out);
    spherize_report r;
    spherize_status st;
    size_t i;
    int ok = 1;
    CHECK(s.p && s.t && out, "allocating the small mesh (%s)", when);
    if (!s.p || !s.t || !out) {
        return 0;
    }
    memset(&r, 0, sizeof r);
    r.struct_size = sizeof r;
    st = spherize_map(s.p, 0, s.nv, s.t, s.nt, NULL, out, &r);
    CHECK(st == SPHERIZE_OK, "small mesh %s: %s: %s", when, spherize_status_name(st), last_error());
    if (st == SPHERIZE_OK) {
        for (i = 0; i < s.nv; i++) {
            double l = sqrt(out[3 * i] * out[3 * i] + out[3 * i + 1] * out[3 * i + 1] +
                            out[3 * i + 2] * out[3 * i + 2]);
            if (fabs(l - 1) > 1e-12) {
                ok = 0;
            }
        }
        CHECK(ok, "small mesh %s: a point is off the sphere", when);
        CHECK(r.flipped_faces == 0 && r.degenerate_faces == 0, "small mesh %s: %llu flipped, %llu degenerate",
              when, (unsigned long long)r.flipped_faces, (unsigned long long)r.degenerate_faces);
    } else {
        ok = 0;
    }
    free(out);
    free_mesh(&s);
    return ok;
}

int main(void) {
#ifndef HAVE_RLIMIT_AS
    printf("SKIPPED: RLIMIT_AS is not available on this platform\n");
    return 77;
#else
    struct rlimit lim;
    size_t in_use, headroom = (size_t)512 << 20;
    mesh big;
    double *out;
    spherize_status st;
    int round;

    /* Before the limit: the library works. */
    map_small("before the limit");

    /* ~1 million vertices and 2 million faces: 48 MB of arrays, but a map of
     * it needs gigabytes. */
    big = uv_sphere(1001, 1000);
    out = malloc(3 * big.nv * sizeof *out);
    if (!big.p || !big.t || !out) {
        printf("SKIPPED: cannot allocate the large test mesh before the limit\n");
        return 77;
    }
    in_use = address_space_in_use();
    if (in_use == 0) {
        printf("SKIPPED: /proc/self/statm is not readable\n");
        return 77;
    }
    lim.rlim_cur = lim.rlim_max = in_use + headroom;
    if (setrlimit(RLIMIT_AS, &lim) != 0) {
        printf("SKIPPED: setrlimit(RLIMIT_AS) failed\n");
        return 77;
    }
    printf("address space limited to %zu MiB (%zu MiB in use); large mesh: %zu vertices, %zu faces\n",
           (size_t)(lim.rlim_cur >> 20), in_use >> 20, big.nv, big.nt);

    for (round = 0; round < 2; round++) {
        st = spherize_map(big.p, 0, big.nv, big.t, big.nt, NULL, out, NULL);
        CHECK(st == SPHERIZE_OUT_OF_MEMORY, "map of the large mesh: %s: %s", spherize_status_name(st),
              last_error());
        CHECK(strstr(last_error(), "out of memory") != NULL, "message: %s", last_error());
        printf("spherize_map, large mesh: %s: %s\n", spherize_status_name(st), last_error());
        st = spherize_validate(big.p, 0, big.nv, big.t, big.nt, NULL, NULL, NULL);
        CHECK(st == SPHERIZE_OUT_OF_MEMORY, "validation of the large mesh: %s: %s",
              spherize_status_name(st), last_error());
        printf("spherize_validate, large mesh: %s: %s\n", spherize_status_name(st), last_error());
        /* The host lives on: the same process maps a small mesh under the limit. */
        CHECK(map_small("under the limit"), "the small mesh did not map under the limit");
    }
    free(out);
    free_mesh(&big);
    CHECK(map_small("after freeing the large mesh"), "the small mesh did not map after freeing");
    if (failures) {
        fprintf(stderr, "%d failures\n", failures);
        return 1;
    }
    printf("ok: SPHERIZE_OUT_OF_MEMORY under the limit, and the process maps a small mesh afterwards\n");
    return 0;
#endif
}
