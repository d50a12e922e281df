/*
 * The plant core shared by the native plant FMU (ehss_plant_native.c) and the native RK4
 * core of the pythonfmu plant (ehss_rk4_module.c): a transcription of plant_fmu/physics.py
 * (make_rhs) and plant_fmu/rk4_steppers.py (the substep rule and the RK4 substeps of the
 * generated steppers), operation for operation and in the same order, so that results
 * agree with the Python core to the last bit. Standard C99 and libm only; no FMI, no
 * Python.
 *
 * Compile without -ffast-math and with -ffp-contract=off (no fused multiply-add).
 * docs/plant.md specifies the numerics.
 */
#ifndef EHSS_PLANT_CORE_H
#define EHSS_PLANT_CORE_H

#include <math.h>

typedef struct {
    /* the constants of make_rhs / rk4_steppers._constants (SI units) */
    double A1, A2, m_inv, B, k, F_c, vc_inv, ps, p0, beta, Ci, Ce, V10, V20, dp_lam;
    double sq_lam, lam_inv, kq, xv_lim, x_min, x_max, k_stop, c_stop;
    double k_spring, x_spring0, F_spring0, t_on, t_off, w2, two_zw;
    double kq_g, leak_sum;      /* pressure-stiffness bound (HydraulicPlant.__init__) */
    int spool_dynamic;
    /* HydraulicPlant (used by the native FMU's advance only) */
    double u_max, Kv, h_max, eps;
    double h_cached;
    int n_cached;
    int last_substeps;
} Core;

/* Signed square root with the C1 laminar polynomial below dp_lam (docs/plant.md rhs 2). */
static inline double orifice_root(const Core *c, double d) {
    if (d >= c->dp_lam) return sqrt(d);
    if (d <= -c->dp_lam) return -sqrt(-d);
    double z = d * c->lam_inv;
    return c->sq_lam * z * (5.0 - z * z) * 0.25;
}

/* physics.make_rhs: returns a (m/s2) and sets dp1, dp2 (Pa/s); with extra != NULL also
 * (q1, q2, F_spring). xe is the spool opening already limited to +/- xv_lim. */
static inline double rhs(const Core *c, double t, double x, double v, double p1, double p2,
                         double xe, double F_ext, double *dp1_out, double *dp2_out,
                         double *extra) {
    double d1, d2;
    if (xe >= 0.0) {
        d1 = c->ps - p1;
        d2 = p2 - c->p0;
    } else {
        d1 = p1 - c->p0;
        d2 = c->ps - p2;
    }
    double r1 = orifice_root(c, d1);
    double r2 = orifice_root(c, d2);
    double cq = c->kq * xe;
    double q1 = cq * r1;
    double q2 = cq * r2;
    /* Eq. (5), second line sign-corrected (chamber 2 shrinks on extension) */
    double leak = c->Ci * (p1 - p2);
    double dp1 = c->beta * (q1 - leak - c->Ce * p1 - c->A1 * v) / (c->V10 + c->A1 * x);
    double dp2 = c->beta * (leak - q2 - c->Ce * p2 + c->A2 * v) / (c->V20 - c->A2 * x);
    if (p1 <= c->p0 && dp1 < 0.0) dp1 = 0.0;
    if (p2 <= c->p0 && dp2 < 0.0) dp2 = 0.0;
    /* Eq. (1) with friction, tension spring and end stops */
    double F = c->A1 * p1 - c->A2 * p2 - c->k * x - c->B * v - F_ext;
    if (c->F_c > 0.0) F -= c->F_c * tanh(v * c->vc_inv);
    double fs = 0.0;
    if (c->t_on <= t && t < c->t_off) {
        fs = c->k_spring * (x - c->x_spring0) + c->F_spring0;
        if (fs > 0.0) F -= fs;
        else fs = 0.0;
    }
    if (x > c->x_max) {
        double fst = c->k_stop * (x - c->x_max) + c->c_stop * v;
        if (fst > 0.0) F -= fst;
    } else if (x < c->x_min) {
        double fst = c->k_stop * (c->x_min - x) - c->c_stop * v;
        if (fst > 0.0) F += fst;
    }
    *dp1_out = dp1;
    *dp2_out = dp2;
    if (extra) {
        extra[0] = q1;
        extra[1] = q2;
        extra[2] = fs;
    }
    return F * c->m_inv;
}

static inline double clip_spool(const Core *c, double xv) {
    double lim = c->xv_lim;
    return xv > lim ? lim : (xv < -lim ? -lim : xv);
}

/* physics.substeps: ceil(h/h_max - 1e-9), at least 1. */
static inline int substeps(double h, double h_max) {
    double n = ceil(h / h_max - 1e-9);
    return n > 1.0 ? (int)n : 1;
}

#define RK4_STABLE_HL 2.0
#define MAX_SUBSTEPS 10000

/* rk4_steppers.SUBSTEPS: the substep count of a step of h (s) from position x (m) with
 * the spool opening bounded by xe_abs (m), given the accuracy count n = ceil(h/h_max):
 * the pressure-stiffness count when larger (hs beta_e (kq g_max xe_abs + Ci + Ce) /
 * min(V1, V2) <= RK4_STABLE_HL), MAX_SUBSTEPS when a chamber volume is not positive. */
static inline int step_count(const Core *c, double h, int n, double x, double xe_abs) {
    double V1 = c->V10 + c->A1 * x;
    double V2 = c->V20 - c->A2 * x;
    double V = V1 < V2 ? V1 : V2;
    if (V > 0.0) {
        double r = h * (c->beta * (c->kq_g * xe_abs + c->leak_sum) / V) / RK4_STABLE_HL;
        if (r > n) n = r >= MAX_SUBSTEPS ? MAX_SUBSTEPS : (int)ceil(r - 1e-9);
    } else {
        n = MAX_SUBSTEPS;
    }
    return n;
}

/* n RK4 substeps of hs (s) from t with the static spool opening xe (m, limited) and the
 * load F_ext (N); y = {x, v, p1, p2} in and out; pressures floored at p0 after each
 * (docs/plant.md, advance 5). */
static inline void rk4_static(const Core *c, double t, double hs, int n, double xe,
                              double F_ext, double *y) {
    double x = y[0], v = y[1], p1 = y[2], p2 = y[3], p0 = c->p0;
    double hh = 0.5 * hs;
    double hs6 = hs / 6.0;
    double a2, a3, a4, b1, b2, b3, b4, c1, c2, c3, c4, d1, d2, d3, d4;
    for (int i = 0; i < n; i++) {
        double ti = t + i * hs;
        double tm = ti + hh;
        b1 = rhs(c, ti, x, v, p1, p2, xe, F_ext, &c1, &d1, NULL);
        a2 = v + hh * b1;
        b2 = rhs(c, tm, x + hh * v, a2, p1 + hh * c1, p2 + hh * d1, xe, F_ext, &c2, &d2,
                 NULL);
        a3 = v + hh * b2;
        b3 = rhs(c, tm, x + hh * a2, a3, p1 + hh * c2, p2 + hh * d2, xe, F_ext, &c3, &d3,
                 NULL);
        a4 = v + hs * b3;
        b4 = rhs(c, ti + hs, x + hs * a3, a4, p1 + hs * c3, p2 + hs * d3, xe, F_ext, &c4,
                 &d4, NULL);
        x = x + hs6 * (v + 2.0 * a2 + 2.0 * a3 + a4);
        v = v + hs6 * (b1 + 2.0 * b2 + 2.0 * b3 + b4);
        p1 = p1 + hs6 * (c1 + 2.0 * c2 + 2.0 * c3 + c4);
        p2 = p2 + hs6 * (d1 + 2.0 * d2 + 2.0 * d3 + d4);
        if (p1 < p0) p1 = p0;
        if (p2 < p0) p2 = p0;
    }
    y[0] = x;
    y[1] = v;
    y[2] = p1;
    y[3] = p2;
}

/* n RK4 substeps of hs (s) from t over the six states y = {x, v, p1, p2, xv, vxv} (in and
 * out) with the second-order spool driven towards xc (m) and the load F_ext (N); after
 * each, the pressures are floored at p0 and the spool held in its stroke (docs/plant.md,
 * advance 6). */
static inline void rk4_spool(const Core *c, double t, double hs, int n, double xc,
                             double F_ext, double *y) {
    double x = y[0], v = y[1], p1 = y[2], p2 = y[3], xv = y[4], vxv = y[5];
    double p0 = c->p0, lim = c->xv_lim, w2 = c->w2, two_zw = c->two_zw;
    double hh = 0.5 * hs;
    double hs6 = hs / 6.0;
    double a2, a3, a4, b1, b2, b3, b4, c1, c2, c3, c4, d1, d2, d3, d4;
    double e2, e3, e4, f1, f2, f3, f4, sv, xe;
    for (int i = 0; i < n; i++) {
        double ti = t + i * hs;
        double tm = ti + hh;
        xe = clip_spool(c, xv);
        b1 = rhs(c, ti, x, v, p1, p2, xe, F_ext, &c1, &d1, NULL);
        f1 = w2 * (xc - xv) - two_zw * vxv;
        a2 = v + hh * b1;
        e2 = vxv + hh * f1;
        sv = xv + hh * vxv;
        xe = clip_spool(c, sv);
        b2 = rhs(c, tm, x + hh * v, a2, p1 + hh * c1, p2 + hh * d1, xe, F_ext, &c2, &d2,
                 NULL);
        f2 = w2 * (xc - sv) - two_zw * e2;
        a3 = v + hh * b2;
        e3 = vxv + hh * f2;
        sv = xv + hh * e2;
        xe = clip_spool(c, sv);
        b3 = rhs(c, tm, x + hh * a2, a3, p1 + hh * c2, p2 + hh * d2, xe, F_ext, &c3, &d3,
                 NULL);
        f3 = w2 * (xc - sv) - two_zw * e3;
        a4 = v + hs * b3;
        e4 = vxv + hs * f3;
        sv = xv + hs * e3;
        xe = clip_spool(c, sv);
        b4 = rhs(c, ti + hs, x + hs * a3, a4, p1 + hs * c3, p2 + hs * d3, xe, F_ext, &c4,
                 &d4, NULL);
        f4 = w2 * (xc - sv) - two_zw * e4;
        x = x + hs6 * (v + 2.0 * a2 + 2.0 * a3 + a4);
        v = v + hs6 * (b1 + 2.0 * b2 + 2.0 * b3 + b4);
        p1 = p1 + hs6 * (c1 + 2.0 * c2 + 2.0 * c3 + c4);
        p2 = p2 + hs6 * (d1 + 2.0 * d2 + 2.0 * d3 + d4);
        xv = xv + hs6 * (vxv + 2.0 * e2 + 2.0 * e3 + e4);
        vxv = vxv + hs6 * (f1 + 2.0 * f2 + 2.0 * f3 + f4);
        if (p1 < p0) p1 = p0;
        if (p2 < p0) p2 = p0;
        if (xv > lim) {
            xv = lim;
            if (vxv > 0.0) vxv = 0.0;
        } else if (xv < -lim) {
            xv = -lim;
            if (vxv < 0.0) vxv = 0.0;
        }
    }
    y[0] = x;
    y[1] = v;
    y[2] = p1;
    y[3] = p2;
    y[4] = xv;
    y[5] = vxv;
}

#endif
