/* Compiled forms of the two loops of the C-shape search that numpy ran through large
 * temporaries (their allocation and memory traffic were most of the search's time):
 * cshape.screen.screen_normals (steps 5-6) and cshape.contacts.enclosed_points (the points
 * steps 7-8 measure). The same values, computed with the same floating-point operations in the
 * same order, one normal at a time.
 *
 * Built without FMA contraction (-ffp-contract=off, setup.py): every product and sum is rounded
 * as numpy rounds it. The one fused step is the projection of a point on a frame axis, which
 * numpy computes through BLAS (dgemv over the 3 columns); that kernel evaluates
 * fma(q2, x2, fma(q0, x0, q1 * x1)), written out here. tests/test_cshape_kernels.py checks
 * that this module and the numpy forms agree bit for bit.
 *
 * screen(obstacles, n_visible, cos, sin, p, n, a, b, params, zc, coll_visible, coll_unseen)
 *   obstacles (N, 3) float64, cos / sin (K,) float64, p / n / a / b (M, 3) float64,
 *   params: (half_width, r1, r2, low, reach, r1_squared, r2_squared, ring_squared) floats,
 *   outputs, written: zc (M, K) float64, coll_visible / coll_unseen (M, K) int64.
 * All arrays C-contiguous (the Python side makes them so).
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>

static inline double project(const double *q, const double *x) {
    return fma(q[2], x[2], fma(q[0], x[0], q[1] * x[1]));
}

typedef struct {
    double half, r1, r2, low, reach, r1sq, r2sq, ringsq;
} Params;

/* On x86-64 a second copy of the loop is built for CPUs with FMA, chosen when the module loads:
 * the explicit fma() calls then are one instruction instead of a libm call (the same result). */
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define CLONES __attribute__((target_clones("fma", "default")))
#else
#define CLONES
#endif

/* One normal: the near points' u, v, z (and whether visible) into the work buffers, then per
 * angle the centre height over the inner slab points and the hits of the band points. */
CLONES static void screen_normal(const double *ox, const double *oy, const double *oz, Py_ssize_t N, Py_ssize_t n_visible, const double *cs,
                          const double *sn, Py_ssize_t K, const double *p, const double *n,
                          const double *a, const double *b, const Params *P, double *zc_out,
                          int64_t *vis_out, int64_t *uns_out, double *U, double *V, double *Z,
                          char *VIS, double *BY, double *BZ, char *BV, Py_ssize_t *S) {
    Py_ssize_t L = 0;
    for (Py_ssize_t i = 0; i < N; i++) {
        double qx = ox[i] - p[0], qy = oy[i] - p[1], qz = oz[i] - p[2];
        double z = fma(qz, n[2], fma(qx, n[0], qy * n[1]));
        if (!(z >= P->low)) continue;
        double u = fma(qz, a[2], fma(qx, a[0], qy * a[1])), v = fma(qz, b[2], fma(qx, b[0], qy * b[1]));
        if (!(u * u + v * v <= P->reach)) continue;
        U[L] = u;
        V[L] = v;
        Z[L] = z;
        VIS[L] = i < n_visible;
        L++;
    }
    for (Py_ssize_t k = 0; k < K; k++) {
        const double c = cs[k], s = sn[k], ms = -sn[k];
        double zc = -P->r1;
        /* the slab members, without branches (about a third of the points, in no pattern) */
        Py_ssize_t ns = 0;
        for (Py_ssize_t j = 0; j < L; j++) {
            double X = c * U[j] + s * V[j];
            S[ns] = j;
            ns += fabs(X) <= P->half;
        }
        Py_ssize_t nb = 0;
        for (Py_ssize_t t = 0; t < ns; t++) {
            Py_ssize_t j = S[t];
            double y = ms * U[j] + c * V[j];
            double ay = fabs(y);
            double f = Z[j] - sqrt(fmax(P->r1sq - y * y, 0.0));  /* Eq 6.9, used where |y| <= r1 */
            zc = ((ay <= P->r1) && (f > zc)) ? f : zc;
            BY[nb] = y;
            BZ[nb] = Z[j];
            BV[nb] = VIS[j];
            nb += (ay > P->r1) && (ay <= P->r2);
        }
        int64_t hv = 0, hu = 0;
        for (Py_ssize_t j = 0; j < nb; j++) {
            double y = BY[j], zr = BZ[j] - zc;
            double rho2 = y * y + zr * zr;
            int hit = ((rho2 > P->ringsq) && (rho2 <= P->r2sq)) || (zr > sqrt(fmax(P->r2sq - y * y, 0.0)));
            if (hit) {
                if (BV[j]) hv++;
                else hu++;
            }
        }
        zc_out[k] = zc;
        vis_out[k] = hv;
        uns_out[k] = hu;
    }
}

static int need(Py_buffer *buf, Py_ssize_t bytes, const char *name) {
    if (buf->len != bytes || !PyBuffer_IsContiguous(buf, 'C')) {
        PyErr_Format(PyExc_ValueError, "_kernels: %s has %zd bytes, expected %zd (C-contiguous)", name,
                     buf->len, bytes);
        return 0;
    }
    return 1;
}

static PyObject *screen(PyObject *self, PyObject *args) {
    (void)self;
    Py_buffer obs, cs, sn, p, n, a, b, zc, cv, cu;
    Py_ssize_t n_visible;
    Params P;
    if (!PyArg_ParseTuple(args, "y*ny*y*y*y*y*y*(dddddddd)w*w*w*", &obs, &n_visible, &cs, &sn, &p, &n, &a, &b,
                          &P.half, &P.r1, &P.r2, &P.low, &P.reach, &P.r1sq, &P.r2sq, &P.ringsq, &zc, &cv, &cu))
        return NULL;
    Py_buffer *all[] = {&obs, &cs, &sn, &p, &n, &a, &b, &zc, &cv, &cu};
    Py_ssize_t N = obs.len / (3 * (Py_ssize_t)sizeof(double));
    Py_ssize_t K = cs.len / (Py_ssize_t)sizeof(double);
    Py_ssize_t M = p.len / (3 * (Py_ssize_t)sizeof(double));
    PyObject *ret = NULL;
    double *work = NULL;
    char *flags = NULL;
    Py_ssize_t *slab = NULL;
    if (need(&obs, N * 3 * 8, "obstacles") && need(&cs, K * 8, "cos") && need(&sn, K * 8, "sin") && need(&p, M * 24, "p") &&
        need(&n, M * 24, "n") && need(&a, M * 24, "a") && need(&b, M * 24, "b") && need(&zc, M * K * 8, "zc") &&
        need(&cv, M * K * 8, "coll_visible") && need(&cu, M * K * 8, "coll_unseen")) {
        Py_ssize_t cap = N > 0 ? N : 1;
        work = (double *)malloc(sizeof(double) * 8 * cap);
        flags = (char *)malloc(2 * cap);
        slab = (Py_ssize_t *)malloc(sizeof(Py_ssize_t) * cap);
        if (!work || !flags || !slab) {
            PyErr_NoMemory();
        } else {
            Py_BEGIN_ALLOW_THREADS
            const double *o = (const double *)obs.buf;
            double *ox = work + 5 * cap, *oy = work + 6 * cap, *oz = work + 7 * cap;
            for (Py_ssize_t i = 0; i < N; i++) {
                ox[i] = o[3 * i];
                oy[i] = o[3 * i + 1];
                oz[i] = o[3 * i + 2];
            }
            for (Py_ssize_t m = 0; m < M; m++)
                screen_normal(ox, oy, oz, N, n_visible, (const double *)cs.buf, (const double *)sn.buf,
                              K, (const double *)p.buf + 3 * m, (const double *)n.buf + 3 * m,
                              (const double *)a.buf + 3 * m, (const double *)b.buf + 3 * m, &P,
                              (double *)zc.buf + K * m, (int64_t *)cv.buf + K * m, (int64_t *)cu.buf + K * m,
                              work, work + cap, work + 2 * cap, flags, work + 3 * cap, work + 4 * cap, flags + cap, slab);
            Py_END_ALLOW_THREADS
            Py_INCREF(Py_None);
            ret = Py_None;
        }
    }
    free(work);
    free(flags);
    free(slab);
    for (size_t i = 0; i < sizeof(all) / sizeof(all[0]); i++) PyBuffer_Release(all[i]);
    return ret;
}

/* The loop of enclosed(): returns 1 when a row would overflow the width W (W > 0). */
CLONES static int enclosed_loop(const double *P, Py_ssize_t N, const double *pp, const double *nn, const double *aa,
                                const double *bb, const double *c, const double *s, const double *zcs, Py_ssize_t R,
                                double lo, double hi, double reach, double half, double r1, double h, Py_ssize_t W,
                                int64_t *cnt, double *xo, double *yo, double *zo, char *mo) {
    for (Py_ssize_t r = 0; r < R; r++) cnt[r] = 0;
    for (Py_ssize_t i = 0; i < N; i++) {
        double q[3] = {P[3 * i] - pp[0], P[3 * i + 1] - pp[1], P[3 * i + 2] - pp[2]};
        double z = project(q, nn);
        if (!((z >= lo) && (z <= hi))) continue;
        double u = project(q, aa), v = project(q, bb);
        if (!(u * u + v * v <= reach)) continue;
        for (Py_ssize_t r = 0; r < R; r++) {
            double x = c[r] * u + s[r] * v, y = -s[r] * u + c[r] * v, zr = z - zcs[r];
            if ((fabs(x) <= half) && (fabs(y) < r1) && (zr >= -h) && (zr <= r1)) {
                if (W > 0) {
                    if (cnt[r] >= W) return 1;
                    Py_ssize_t at = r * W + cnt[r];
                    xo[at] = x;
                    yo[at] = y;
                    zo[at] = zr;
                    mo[at] = 1;
                }
                cnt[r]++;
            }
        }
    }
    return 0;
}

/* enclosed(points, p, n, a, b, ca, sa, zc, params, counts, X, Y, Zr, mask)
 *   points (N, 3), p / n / a / b (3,), ca / sa / zc (R,) float64 (one row per C: cos and sin of
 *   its angle, its centre height); params (lo, hi, reach, half, r1, tip_depth);
 *   counts (R,) int64 written: the enclosed points of each row; X / Y / Zr (R, W) float64 and
 *   mask (R, W) bool: when W > 0, each row's enclosed points in point order, left-aligned (the
 *   caller has zeroed them and made W at least the largest count). */
static PyObject *enclosed(PyObject *self, PyObject *args) {
    (void)self;
    Py_buffer pts, p, n, a, b, ca, sa, zc, counts, X, Y, Zr, mask;
    double lo, hi, reach, half, r1, h;
    if (!PyArg_ParseTuple(args, "y*y*y*y*y*y*y*y*(dddddd)w*w*w*w*w*", &pts, &p, &n, &a, &b, &ca, &sa, &zc, &lo,
                          &hi, &reach, &half, &r1, &h, &counts, &X, &Y, &Zr, &mask))
        return NULL;
    Py_buffer *all[] = {&pts, &p, &n, &a, &b, &ca, &sa, &zc, &counts, &X, &Y, &Zr, &mask};
    Py_ssize_t N = pts.len / 24, R = ca.len / 8, W = R > 0 ? mask.len / R : 0;
    PyObject *ret = NULL;
    if (need(&pts, N * 24, "points") && need(&p, 24, "p") && need(&n, 24, "n") && need(&a, 24, "a") &&
        need(&b, 24, "b") && need(&ca, R * 8, "ca") && need(&sa, R * 8, "sa") && need(&zc, R * 8, "zc") &&
        need(&counts, R * 8, "counts") && need(&mask, R * W, "mask") && need(&X, R * W * 8, "X") &&
        need(&Y, R * W * 8, "Y") && need(&Zr, R * W * 8, "Zr")) {
        const double *P = (const double *)pts.buf, *pp = (const double *)p.buf, *nn = (const double *)n.buf;
        const double *aa = (const double *)a.buf, *bb = (const double *)b.buf;
        const double *c = (const double *)ca.buf, *s = (const double *)sa.buf, *zcs = (const double *)zc.buf;
        int64_t *cnt = (int64_t *)counts.buf;
        double *xo = (double *)X.buf, *yo = (double *)Y.buf, *zo = (double *)Zr.buf;
        char *mo = (char *)mask.buf;
        int overflow;
        Py_BEGIN_ALLOW_THREADS
        overflow = enclosed_loop(P, N, pp, nn, aa, bb, c, s, zcs, R, lo, hi, reach, half, r1, h, W, cnt, xo, yo, zo, mo);
        Py_END_ALLOW_THREADS
        if (overflow) {
            PyErr_SetString(PyExc_ValueError, "_kernels.enclosed: a row has more points than the arrays' width");
        } else {
            Py_INCREF(Py_None);
            ret = Py_None;
        }
    }
    for (size_t i = 0; i < sizeof(all) / sizeof(all[0]); i++) PyBuffer_Release(all[i]);
    return ret;
}

static PyMethodDef methods[] = {
    {"screen", screen, METH_VARARGS, "Steps 5-6 of the C-shape search for M normals (see the module source)."},
    {"enclosed", enclosed, METH_VARARGS, "The enclosed points of the C-shapes about one normal (see the module source)."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_kernels", "Compiled loops of the C-shape search.", -1,
                                     methods, NULL, NULL, NULL, NULL};

PyMODINIT_FUNC PyInit__kernels(void) { return PyModule_Create(&module); }
