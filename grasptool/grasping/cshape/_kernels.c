/* Compiled forms of the loops of the C-shape search that numpy ran through large temporaries
 * (their allocation and memory traffic were most of the search's time): cshape.screen's
 * screen_normals (steps 5-6), and in cshape.contacts enclosed_points (the points steps 7-8
 * measure), side_lines, contact_depth and fit_circles' sums. The same values, computed with the
 * same floating-point operations in the same order, one normal (or row) at a time.
 *
 * Built without FMA contraction (-ffp-contract=off, setup.py): every product and sum is rounded
 * as numpy rounds it. The one fused step is the projection of a point on a frame axis, which
 * numpy computes through BLAS (dgemv over the 3 columns, added into a zeroed y); that kernel
 * evaluates 0 + fma(q2, x2, fma(q0, x0, q1 * x1)), written out here. Row sums follow numpy's
 * pairwise summation over the padded row (pairwise() below). tests/test_cshape_kernels.py checks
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

static inline double project3(double q0, double q1, double q2, const double *x) {
    return 0. + fma(q2, x[2], fma(q0, x[0], q1 * x[1]));  /* 0 + : dgemv adds into a zeroed y (-0 -> +0) */
}

static inline double project(const double *q, const double *x) { return project3(q[0], q[1], q[2], x); }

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
        double z = project3(qx, qy, qz, n);
        if (!(z >= P->low)) continue;
        double u = project3(qx, qy, qz, a), v = project3(qx, qy, qz, b);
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

/* numpy's pairwise summation of a contiguous row, as arr.sum(axis=-1) runs it (8 accumulators
 * below 128 elements, halves above), added to 0 as a reduction starts. */
static double pairwise(const double *a, Py_ssize_t n) {
    if (n < 8) {
        double res = 0.;
        for (Py_ssize_t i = 0; i < n; i++) res += a[i];
        return res;
    }
    if (n <= 128) {
        double r[8];
        for (int j = 0; j < 8; j++) r[j] = a[j];
        Py_ssize_t i;
        for (i = 8; i < n - (n % 8); i += 8)
            for (int j = 0; j < 8; j++) r[j] += a[i + j];
        double res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]));
        for (; i < n; i++) res += a[i];
        return res;
    }
    Py_ssize_t n2 = n / 2;
    n2 -= n2 % 8;
    return pairwise(a, n2) + pairwise(a + n2, n - n2);
}

static double row_sum(const double *a, Py_ssize_t n) { return 0. + pairwise(a, n); }

/* geometry.fit_lines of one row (x, y, mask of W entries), buf W doubles of scratch: out
 * k, b, dist, n. A masked-out entry is a zero of the sums (numpy's ±0 products change no sum). */
static void fit_line(const double *x, const double *y, const char *m, Py_ssize_t W, double *buf, double *out) {
    Py_ssize_t cnt = 0;
    for (Py_ssize_t i = 0; i < W; i++) cnt += m[i] != 0;
    double n = (double)cnt, safe = n > 1. ? n : 1.;
    for (Py_ssize_t i = 0; i < W; i++) buf[i] = m[i] ? x[i] : 0.;
    double mx = row_sum(buf, W) / safe;
    for (Py_ssize_t i = 0; i < W; i++) buf[i] = m[i] ? y[i] : 0.;
    double my = row_sum(buf, W) / safe;
    for (Py_ssize_t i = 0; i < W; i++) {
        double dx = x[i] - mx;
        buf[i] = m[i] ? dx * dx : 0.;
    }
    double sxx = row_sum(buf, W);
    for (Py_ssize_t i = 0; i < W; i++) {
        double dx = x[i] - mx, dy = y[i] - my;
        buf[i] = m[i] ? dx * dy : 0.;
    }
    double sxy = row_sum(buf, W);
    double k = sxx > 1e-12 ? sxy / (sxx > 1e-12 ? sxx : 1e-12) : 0.0;
    double b = my - k * mx, den = sqrt(1 + k * k);
    for (Py_ssize_t i = 0; i < W; i++) buf[i] = m[i] ? fabs(y[i] - (k * x[i] + b)) / den : 0.;
    out[0] = k;
    out[1] = b;
    out[2] = row_sum(buf, W) / safe;
    out[3] = n;
}

/* sides(X, Y, mask, side_band, ymin, ymax, left, right, fits): contacts.side_lines' arrays.
 *   X / Y (R, W) float64, mask (R, W) bool; written: ymin / ymax (R,), left / right (R, W) bool
 *   (the points within side_band of each extreme), fits (R, 8): k, b, dist, n of the left
 *   then of the right side's line (geometry.fit_lines). */
static PyObject *sides(PyObject *self, PyObject *args) {
    (void)self;
    Py_buffer X, Y, M, YMIN, YMAX, LEFT, RIGHT, FITS;
    double band;
    if (!PyArg_ParseTuple(args, "y*y*y*dw*w*w*w*w*", &X, &Y, &M, &band, &YMIN, &YMAX, &LEFT, &RIGHT, &FITS))
        return NULL;
    Py_buffer *all[] = {&X, &Y, &M, &YMIN, &YMAX, &LEFT, &RIGHT, &FITS};
    Py_ssize_t R = YMIN.len / 8, W = R > 0 ? M.len / R : 0;
    PyObject *ret = NULL;
    double *buf = NULL;
    if (need(&YMIN, R * 8, "ymin") && need(&YMAX, R * 8, "ymax") && need(&M, R * W, "mask") &&
        need(&X, R * W * 8, "X") && need(&Y, R * W * 8, "Y") && need(&LEFT, R * W, "left") &&
        need(&RIGHT, R * W, "right") && need(&FITS, R * 64, "fits")) {
        buf = (double *)malloc(sizeof(double) * (W > 0 ? W : 1));
        if (!buf) {
            PyErr_NoMemory();
        } else {
            const double *x = (const double *)X.buf, *y = (const double *)Y.buf;
            const char *m = (const char *)M.buf;
            double *ymin = (double *)YMIN.buf, *ymax = (double *)YMAX.buf, *fits = (double *)FITS.buf;
            char *left = (char *)LEFT.buf, *right = (char *)RIGHT.buf;
            Py_BEGIN_ALLOW_THREADS
            for (Py_ssize_t r = 0; r < R; r++) {
                const double *xr = x + r * W, *yr = y + r * W;
                const char *mr = m + r * W;
                double lo = INFINITY, hi = -INFINITY;
                for (Py_ssize_t i = 0; i < W; i++)
                    if (mr[i]) {
                        lo = yr[i] < lo ? yr[i] : lo;
                        hi = yr[i] > hi ? yr[i] : hi;
                    }
                double lo_band = lo + band, hi_band = hi - band;
                for (Py_ssize_t i = 0; i < W; i++) {
                    left[r * W + i] = mr[i] && (yr[i] <= lo_band);
                    right[r * W + i] = mr[i] && (yr[i] >= hi_band);
                }
                ymin[r] = lo;
                ymax[r] = hi;
                fit_line(xr, yr, left + r * W, W, buf, fits + 8 * r);
                fit_line(xr, yr, right + r * W, W, buf, fits + 8 * r + 4);
            }
            Py_END_ALLOW_THREADS
            Py_INCREF(Py_None);
            ret = Py_None;
        }
    }
    free(buf);
    for (size_t i = 0; i < sizeof(all) / sizeof(all[0]); i++) PyBuffer_Release(all[i]);
    return ret;
}

/* The mean of Zr over the entries where d <= max(contact_band, the k-th smallest d), k =
 * min(2, W - 1) (np.partition's pick): one side's contact depth in contacts.contact_depth. */
static double side_depth(const double *d, const double *zr, Py_ssize_t W, double contact_band, double *buf) {
    Py_ssize_t k = W - 1 < 2 ? W - 1 : 2;
    double t[3] = {INFINITY, INFINITY, INFINITY};  /* the k + 1 smallest, ascending */
    Py_ssize_t seen = 0;
    for (Py_ssize_t i = 0; i < W; i++) {
        double v = d[i];
        Py_ssize_t j = seen < k + 1 ? seen : k + 1;
        if (j == k + 1 && !(v < t[k])) continue;
        if (j == k + 1) j = k;
        while (j > 0 && v < t[j - 1]) {
            t[j] = t[j - 1];
            j--;
        }
        t[j] = v;
        if (seen < k + 1) seen++;
    }
    double third = t[k], thr = contact_band > third ? contact_band : third;
    Py_ssize_t cnt = 0;
    for (Py_ssize_t i = 0; i < W; i++) {
        int in = d[i] <= thr;
        buf[i] = in ? zr[i] : 0.;
        cnt += in;
    }
    return row_sum(buf, W) / (double)(cnt > 1 ? cnt : 1);
}

/* depth(Y, Zr, mask, left, right, ymin, ymax, extent, (contact_band, side_band, min_grasp_depth),
 *       z_grasp, y_mid, steep): contacts.contact_depth. Y / Zr (R, W) float64, mask / left / right
 *   (R, W) bool, ymin / ymax / extent (R,) float64; written: z_grasp / y_mid (R,) float64, steep
 *   (R,) bool. */
static PyObject *depth(PyObject *self, PyObject *args) {
    (void)self;
    Py_buffer Y, Z, M, LEFT, RIGHT, YMIN, YMAX, EXT, ZG, YM, ST;
    double contact_band, band, min_depth;
    if (!PyArg_ParseTuple(args, "y*y*y*y*y*y*y*y*(ddd)w*w*w*", &Y, &Z, &M, &LEFT, &RIGHT, &YMIN, &YMAX, &EXT,
                          &contact_band, &band, &min_depth, &ZG, &YM, &ST))
        return NULL;
    Py_buffer *all[] = {&Y, &Z, &M, &LEFT, &RIGHT, &YMIN, &YMAX, &EXT, &ZG, &YM, &ST};
    Py_ssize_t R = YMIN.len / 8, W = R > 0 ? M.len / R : 0;
    PyObject *ret = NULL;
    double *buf = NULL;
    if (need(&Y, R * W * 8, "Y") && need(&Z, R * W * 8, "Zr") && need(&M, R * W, "mask") &&
        need(&LEFT, R * W, "left") && need(&RIGHT, R * W, "right") && need(&YMIN, R * 8, "ymin") &&
        need(&YMAX, R * 8, "ymax") && need(&EXT, R * 8, "extent") && need(&ZG, R * 8, "z_grasp") &&
        need(&YM, R * 8, "y_mid") && need(&ST, R, "steep")) {
        buf = (double *)malloc(sizeof(double) * 2 * (W > 0 ? W : 1));
        if (!buf) {
            PyErr_NoMemory();
        } else {
            Py_BEGIN_ALLOW_THREADS
            for (Py_ssize_t r = 0; r < R; r++) {
                const double *y = (const double *)Y.buf + r * W, *zr = (const double *)Z.buf + r * W;
                const char *m = (const char *)M.buf + r * W, *lf = (const char *)LEFT.buf + r * W;
                const char *rt = (const char *)RIGHT.buf + r * W;
                double lo = ((const double *)YMIN.buf)[r], hi = ((const double *)YMAX.buf)[r];
                double ext = ((const double *)EXT.buf)[r];
                double ym = (lo + hi) / 2, *d = buf + W;
                for (Py_ssize_t i = 0; i < W; i++) d[i] = m[i] ? y[i] - lo : INFINITY;
                double z0 = side_depth(d, zr, W, contact_band, buf);
                for (Py_ssize_t i = 0; i < W; i++) d[i] = m[i] ? hi - y[i] : INFINITY;
                double z1 = side_depth(d, zr, W, contact_band, buf);
                double z_contacts = (z0 + z1) / 2;
                double lmax = -INFINITY, lmin = INFINITY, rmax = -INFINITY, rmin = INFINITY;
                double fmax_ = -INFINITY, emax = -INFINITY;
                int any_front = 0;
                for (Py_ssize_t i = 0; i < W; i++) {
                    double v = zr[i];
                    if (lf[i]) {
                        lmax = v > lmax ? v : lmax;
                        lmin = v < lmin ? v : lmin;
                    }
                    if (rt[i]) {
                        rmax = v > rmax ? v : rmax;
                        rmin = v < rmin ? v : rmin;
                    }
                    if (m[i]) {
                        emax = v > emax ? v : emax;
                        if (fabs(y[i] - ym) <= band) {
                            any_front = 1;
                            fmax_ = v > fmax_ ? v : fmax_;
                        }
                    }
                }
                double span0 = lmax - lmin, span1 = rmax - rmin;
                int steep = (span0 > span1 ? span0 : span1) > band;
                double front_max = any_front ? fmax_ : emax, floor_ = front_max - 2 * band;
                Py_ssize_t cnt = 0;
                for (Py_ssize_t i = 0; i < W; i++) {
                    int in = m[i] && (fabs(y[i] - ym) <= band) && (zr[i] >= floor_);
                    buf[i] = in ? zr[i] : 0.;
                    cnt += in;
                }
                double z_front = cnt ? row_sum(buf, W) / (double)cnt : front_max;
                double zg = z_contacts;
                if (steep) {
                    double alt = z_front - ext / 2;
                    zg = alt < z_contacts ? alt : z_contacts;
                }
                double cap = z_front - min_depth;
                ((double *)ZG.buf)[r] = cap < zg ? cap : zg;
                ((double *)YM.buf)[r] = ym;
                ((char *)ST.buf)[r] = (char)steep;
            }
            Py_END_ALLOW_THREADS
            Py_INCREF(Py_None);
            ret = Py_None;
        }
    }
    free(buf);
    for (size_t i = 0; i < sizeof(all) / sizeof(all[0]); i++) PyBuffer_Release(all[i]);
    return ret;
}

/* circle_sums(y, z, mask, sums): the sums contacts.fit_circles solves for, per row: the count,
 *   Σy, Σz, Σy², Σz², Σyz, Σ(y²+z²)y, Σ(y²+z²)z, Σ(y²+z²) over the masked entries ((R, 9) float64).
 * circle_resid(y, z, mask, cy, cz, radius, resid): the mean distance of the masked points to
 *   each row's circle ((R,) float64 in, (R,) written). */
static PyObject *circle_sums(PyObject *self, PyObject *args) {
    (void)self;
    Py_buffer Y, Z, M, OUT;
    if (!PyArg_ParseTuple(args, "y*y*y*w*", &Y, &Z, &M, &OUT)) return NULL;
    Py_buffer *all[] = {&Y, &Z, &M, &OUT};
    Py_ssize_t R = OUT.len / 72, W = R > 0 ? M.len / R : 0;
    PyObject *ret = NULL;
    double *buf = NULL;
    if (need(&OUT, R * 72, "sums") && need(&M, R * W, "mask") && need(&Y, R * W * 8, "y") && need(&Z, R * W * 8, "z")) {
        buf = (double *)malloc(sizeof(double) * (W > 0 ? W : 1));
        if (!buf) {
            PyErr_NoMemory();
        } else {
            Py_BEGIN_ALLOW_THREADS
            for (Py_ssize_t r = 0; r < R; r++) {
                const double *y = (const double *)Y.buf + r * W, *z = (const double *)Z.buf + r * W;
                const char *m = (const char *)M.buf + r * W;
                double *o = (double *)OUT.buf + 9 * r;
                Py_ssize_t cnt = 0;
                for (Py_ssize_t i = 0; i < W; i++) cnt += m[i] != 0;
                o[0] = (double)cnt;
                for (int q = 1; q < 9; q++) {
                    for (Py_ssize_t i = 0; i < W; i++) {
                        double a = y[i], b = z[i], rr = a * a + b * b, v;
                        switch (q) {
                            case 1: v = a; break;
                            case 2: v = b; break;
                            case 3: v = a * a; break;
                            case 4: v = b * b; break;
                            case 5: v = a * b; break;
                            case 6: v = rr * a; break;
                            case 7: v = rr * b; break;
                            default: v = rr; break;
                        }
                        buf[i] = m[i] ? v : 0.;
                    }
                    o[q] = row_sum(buf, W);
                }
            }
            Py_END_ALLOW_THREADS
            Py_INCREF(Py_None);
            ret = Py_None;
        }
    }
    free(buf);
    for (size_t i = 0; i < sizeof(all) / sizeof(all[0]); i++) PyBuffer_Release(all[i]);
    return ret;
}

static PyObject *circle_resid(PyObject *self, PyObject *args) {
    (void)self;
    Py_buffer Y, Z, M, CY, CZ, RAD, OUT;
    if (!PyArg_ParseTuple(args, "y*y*y*y*y*y*w*", &Y, &Z, &M, &CY, &CZ, &RAD, &OUT)) return NULL;
    Py_buffer *all[] = {&Y, &Z, &M, &CY, &CZ, &RAD, &OUT};
    Py_ssize_t R = OUT.len / 8, W = R > 0 ? M.len / R : 0;
    PyObject *ret = NULL;
    double *buf = NULL;
    if (need(&OUT, R * 8, "resid") && need(&CY, R * 8, "cy") && need(&CZ, R * 8, "cz") && need(&RAD, R * 8, "radius") &&
        need(&M, R * W, "mask") && need(&Y, R * W * 8, "y") && need(&Z, R * W * 8, "z")) {
        buf = (double *)malloc(sizeof(double) * (W > 0 ? W : 1));
        if (!buf) {
            PyErr_NoMemory();
        } else {
            Py_BEGIN_ALLOW_THREADS
            for (Py_ssize_t r = 0; r < R; r++) {
                const double *y = (const double *)Y.buf + r * W, *z = (const double *)Z.buf + r * W;
                const char *m = (const char *)M.buf + r * W;
                double cy = ((const double *)CY.buf)[r], cz = ((const double *)CZ.buf)[r];
                double rad = ((const double *)RAD.buf)[r];
                Py_ssize_t cnt = 0;
                for (Py_ssize_t i = 0; i < W; i++) {
                    double dy = y[i] - cy, dz = z[i] - cz;
                    buf[i] = m[i] ? fabs(sqrt(dy * dy + dz * dz) - rad) : 0.;
                    cnt += m[i] != 0;
                }
                double ones = (double)cnt;
                ((double *)OUT.buf)[r] = row_sum(buf, W) / (ones > 1. ? ones : 1.);
            }
            Py_END_ALLOW_THREADS
            Py_INCREF(Py_None);
            ret = Py_None;
        }
    }
    free(buf);
    for (size_t i = 0; i < sizeof(all) / sizeof(all[0]); i++) PyBuffer_Release(all[i]);
    return ret;
}

static PyMethodDef methods[] = {
    {"screen", screen, METH_VARARGS, "Steps 5-6 of the C-shape search for M normals (see the module source)."},
    {"enclosed", enclosed, METH_VARARGS, "The enclosed points of the C-shapes about one normal (see the module source)."},
    {"circle_sums", circle_sums, METH_VARARGS, "The sums of contacts.fit_circles (see the module source)."},
    {"circle_resid", circle_resid, METH_VARARGS, "The residuals of contacts.fit_circles (see the module source)."},
    {"depth", depth, METH_VARARGS, "contacts.contact_depth (see the module source)."},
    {"sides", sides, METH_VARARGS, "contacts.side_lines' masks, extremes and side lines (see the module source)."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_kernels", "Compiled loops of the C-shape search.", -1,
                                     methods, NULL, NULL, NULL, NULL};

PyMODINIT_FUNC PyInit__kernels(void) { return PyModule_Create(&module); }
