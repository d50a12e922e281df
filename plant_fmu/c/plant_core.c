/*
 * The plant core (plant_core.h): each function names the Python function it transcribes.
 */
#include "plant_core.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "ehss_math.h"
#include "param_check.h"

/* A parameter of the plant by its table name (its PLANT_P_* index in c->p). */
#define P(name) (c->p[PLANT_P_##name])

/* ---- parameter check: the table's rules (PlantParameters.validate) ------------------- */

PARAM_TABLE(PLANT);

/* parameters.derived_quantities, operation for operation. */
void plant_derived(const double *params, double *derived) {
    const double *r = params;
#define R(name) (r[PLANT_P_##name])
    double kq = R(Cd) * R(w) * sqrt(2.0 / R(rho));
    double xv_lim = R(xv_max) > 0.0 ? R(xv_max) : R(Kv) * R(u_max);
    double V1 = R(V10) + R(A1) * R(x_min);
    double V2 = R(V20) - R(A2) * R(x_max);
    double A1 = R(A1), A2 = R(A2), m = R(m), beta = R(beta_e), k_stop = R(k_stop);
    double K = beta * (A1 * A1 / V1 + A2 * A2 / V2) + R(k) + R(k_spring) + k_stop;
    double c = R(B) + R(c_stop);
    double disc = c * c - 4.0 * m * K;
    double rate = disc <= 0.0 ? sqrt(K / m) : (c + sqrt(disc)) / (2.0 * m);
    double leak = beta * (R(Ci) + R(Ce) + 2.0 * R(C_vl)) / (V1 < V2 ? V1 : V2);
    if (leak > rate) rate = leak;
    double spool = R(zeta_v) <= 0.5 ? R(omega_v) : 2.0 * R(zeta_v) * R(omega_v);
    if (spool > rate) rate = spool;
    double v_max = kq * xv_lim * sqrt(R(ps) - R(p0)) / (A1 < A2 ? A1 : A2);
    double F_ext = A1 * R(ps) - A2 * R(p0);
    double F_ret = A2 * R(ps) - A1 * R(p0);
    double F_max = F_ext > F_ret ? F_ext : F_ret;
    double d = F_max / k_stop;
    double x_margin = d + sqrt(d * d + m * v_max * v_max / k_stop);
    derived[PLANT_D_h_stable - PLANT_N_PARAMETERS] = PLANT_RK4_STABLE_HL / rate;
    derived[PLANT_D_v_max - PLANT_N_PARAMETERS] = v_max;
    derived[PLANT_D_F_max - PLANT_N_PARAMETERS] = F_max;
    derived[PLANT_D_x_margin - PLANT_N_PARAMETERS] = x_margin;
    derived[PLANT_D_F_hold - PLANT_N_PARAMETERS] = F_max + k_stop * x_margin;
    derived[PLANT_D_p_max - PLANT_N_PARAMETERS] = R(ps) + beta;
#undef R
}

int plant_check(const double *params, char *message, size_t size) {
    char reason[400];
    double values[PLANT_N_CHECKED];
    memcpy(values, params, PLANT_N_PARAMETERS * sizeof(double));
    plant_derived(params, values + PLANT_N_PARAMETERS);
    int bad = param_check(&TABLE, values, reason, sizeof reason);
    if (bad >= 0) snprintf(message, size, "parameter '%s': %s", PARAMETER_NAMES[bad], reason);
    return bad;
}

/* ---- right-hand side (physics.make_rhs) ---------------------------------------------- */

/* Signed square root with the C1 laminar polynomial below dp_lam (make_rhs, step 2). */
EHSS_INLINE double orifice_root(const PlantConstants *c, double d) {
    if (d >= P(dp_lam)) return sqrt(d);
    if (d <= -P(dp_lam)) return -sqrt(-d);
    double z = d * c->lam_inv;
    return c->sq_lam * z * (5.0 - z * z) * 0.25;
}

/* physics.make_rhs: returns a (m/s2) and sets dp1, dp2 (Pa/s); with extra != NULL also
 * (q1, q2, F_spring). xe is the spool opening already limited to +/- xv_lim. */
EHSS_INLINE double rhs(const PlantConstants *c, double t, double x, double v, double p1,
                       double p2, double xe, double F_ext, double *dp1_out, double *dp2_out,
                       double *extra) {
    double d1, d2;
    if (xe >= 0.0) {
        d1 = P(ps) - p1;
        d2 = p2 - P(p0);
    } else {
        d1 = p1 - P(p0);
        d2 = P(ps) - p2;
    }
    double r1 = orifice_root(c, d1);
    double r2 = orifice_root(c, d2);
    double cq = c->kq * xe;
    double q1 = cq * r1;
    double q2 = cq * r2;
    if (P(C_vl) > 0.0) { /* the metering edges' laminar leakage, supply minus tank */
        q1 += P(C_vl) * ((P(ps) - p1) - (p1 - P(p0)));
        q2 -= P(C_vl) * ((P(ps) - p2) - (p2 - P(p0)));
    }
    /* Eq. (5), second line sign-corrected (chamber 2 shrinks on extension); the chamber
     * stiffnesses beta_e/V need only x, so their divisions run beside the square roots */
    double leak = P(Ci) * (p1 - p2);
    double g1 = P(beta_e) / (P(V10) + P(A1) * x);
    double g2 = P(beta_e) / (P(V20) - P(A2) * x);
    double dp1 = g1 * (q1 - (leak + P(Ce) * p1 + P(A1) * v));
    double dp2 = g2 * ((leak - P(Ce) * p2 + P(A2) * v) - q2);
    if (p1 <= P(p0) && dp1 < 0.0) dp1 = 0.0;
    if (p2 <= P(p0) && dp2 < 0.0) dp2 = 0.0;
    /* Eq. (1) with friction, tension spring and end stops */
    double F = P(A1) * p1 - P(A2) * p2 - P(k) * x - P(B) * v - F_ext;
    if (P(F_st) > 0.0) {
        double z = v * c->vst_inv;
        F -= (P(F_c) + P(F_st) * ehss_exp(-(z * z))) * ehss_tanh(v * c->vc_inv);
    } else if (P(F_c) > 0.0) {
        F -= P(F_c) * ehss_tanh(v * c->vc_inv);
    }
    double fs = 0.0;
    if (P(t_spring_on) <= t && t < P(t_spring_off)) {
        fs = P(k_spring) * (x - P(x_spring0)) + P(F_spring0);
        if (fs > 0.0)
            F -= fs;
        else
            fs = 0.0;
    }
    if (x > P(x_max)) {
        double fst = P(k_stop) * (x - P(x_max)) + P(c_stop) * v;
        if (fst > 0.0) F -= fst;
    } else if (x < P(x_min)) {
        double fst = P(k_stop) * (P(x_min) - x) - P(c_stop) * v;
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

/* HydraulicPlant._clip_spool: xv limited to +/- the spool stroke. */
static inline double clip_spool(const PlantConstants *c, double xv) {
    double lim = c->xv_lim;
    return xv > lim ? lim : (xv < -lim ? -lim : xv);
}

/* HydraulicPlant.spool_command: Kv sat(u). */
static inline double spool_command(const PlantConstants *c, double u) {
    double us = u > P(u_max) ? P(u_max) : (u < -P(u_max) ? -P(u_max) : u);
    return P(Kv) * us;
}

/* ---- substeps and RK4 (HydraulicPlant.advance) --------------------------------------- */

/* physics.substeps: ceil(h/h_max - 1e-9), at least 1. */
static int substeps(double h, double h_max) {
    double n = ehss_ceil(h / h_max - 1e-9);
    return n > 1.0 ? (int)n : 1;
}

/* physics.step_count: the accuracy count n raised to the pressure-stiffness count. */
static int step_count(const PlantConstants *c, double h, int n, double x, double xe_abs) {
    double V1 = P(V10) + P(A1) * x;
    double V2 = P(V20) - P(A2) * x;
    double V = V1 < V2 ? V1 : V2;
    if (V > 0.0) {
        double r = h * (P(beta_e) * (c->kq_g * xe_abs + c->leak_sum) / V) / PLANT_RK4_STABLE_HL;
        if (r > n) n = r >= PLANT_MAX_SUBSTEPS ? PLANT_MAX_SUBSTEPS : (int)ehss_ceil(r - 1e-9);
    } else {
        n = PLANT_MAX_SUBSTEPS;
    }
    return n;
}

/* HydraulicPlant._derivatives: dy/dt of the RK4 state y. n = 4 (static valve): y = {x, v,
 * p1, p2} with the opening xe = drive; n = 6 (second-order spool): y = {x, v, p1, p2, xv,
 * vxv} driven towards xc = drive, the orifices seeing clip(xv). */
EHSS_INLINE void derivatives(const PlantConstants *c, double t, const double *y, int n,
                             double drive, double F_ext, double *k) {
    double xe = n == 4 ? drive : clip_spool(c, y[4]);
    k[1] = rhs(c, t, y[0], y[1], y[2], y[3], xe, F_ext, &k[2], &k[3], NULL);
    k[0] = y[1];
    if (n == 6) {
        k[4] = y[5];
        k[5] = c->w2 * (drive - y[4]) - c->two_zw * y[5];
    }
}

/* HydraulicPlant._rk4: m classical RK4 substeps of hs from t over the n states y (in and
 * out); after each the pressures are floored at p0 and the spool held in its stroke.
 * Inline, so that each call below is compiled for its constant n. */
EHSS_INLINE void rk4(const PlantConstants *c, double t, double hs, int m, int n, double drive,
                     double F_ext, double *y) {
    double k1[6], k2[6], k3[6], k4[6], ys[6];
    double hh = 0.5 * hs;
    double hs6 = hs / 6.0;
    double p0 = P(p0), lim = c->xv_lim;
    for (int i = 0; i < m; i++) {
        double ti = t + i * hs;
        double tm = ti + hh;
        derivatives(c, ti, y, n, drive, F_ext, k1);
        for (int j = 0; j < n; j++) ys[j] = y[j] + hh * k1[j];
        derivatives(c, tm, ys, n, drive, F_ext, k2);
        for (int j = 0; j < n; j++) ys[j] = y[j] + hh * k2[j];
        derivatives(c, tm, ys, n, drive, F_ext, k3);
        for (int j = 0; j < n; j++) ys[j] = y[j] + hs * k3[j];
        derivatives(c, ti + hs, ys, n, drive, F_ext, k4);
        for (int j = 0; j < n; j++) {
            y[j] = y[j] + hs6 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
        }
        if (y[2] < p0) y[2] = p0;
        if (y[3] < p0) y[3] = p0;
        if (n == 6) {
            if (y[4] > lim) {
                y[4] = lim;
                if (y[5] > 0.0) y[5] = 0.0;
            } else if (y[4] < -lim) {
                y[4] = -lim;
                if (y[5] < 0.0) y[5] = 0.0;
            }
        }
    }
}

/* ---- sensors: random.Random(seed).gauss and SensorModel.sample ----------------------- */
/* MT19937 as CPython's _randommodule.c, Box-Muller as Lib/random.py (gauss) with the
 * portable log, sin and cos of ehss_math.h (sensors.SensorModel.gauss). */

#define MT_N 624
#define MT_M 397

static void mt_init_genrand(PlantRandom *r, uint32_t s) {
    r->mt[0] = s;
    for (int i = 1; i < MT_N; i++) {
        r->mt[i] = 1812433253U * (r->mt[i - 1] ^ (r->mt[i - 1] >> 30)) + (uint32_t)i;
    }
    r->index = MT_N;
}

static void mt_init_by_array(PlantRandom *r, const uint32_t *key, int key_length) {
    mt_init_genrand(r, 19650218U);
    int i = 1, j = 0;
    int k = MT_N > key_length ? MT_N : key_length;
    for (; k; k--) {
        r->mt[i] = (r->mt[i] ^ ((r->mt[i - 1] ^ (r->mt[i - 1] >> 30)) * 1664525U)) + key[j] +
                   (uint32_t)j;
        i++;
        j++;
        if (i >= MT_N) {
            r->mt[0] = r->mt[MT_N - 1];
            i = 1;
        }
        if (j >= key_length) j = 0;
    }
    for (k = MT_N - 1; k; k--) {
        r->mt[i] =
            (r->mt[i] ^ ((r->mt[i - 1] ^ (r->mt[i - 1] >> 30)) * 1566083941U)) - (uint32_t)i;
        i++;
        if (i >= MT_N) {
            r->mt[0] = r->mt[MT_N - 1];
            i = 1;
        }
    }
    r->mt[0] = 0x80000000U;
}

static uint32_t mt_genrand(PlantRandom *r) {
    static const uint32_t mag01[2] = {0x0U, 0x9908b0dfU};
    uint32_t y;
    if (r->index >= MT_N) {
        int kk;
        for (kk = 0; kk < MT_N - MT_M; kk++) {
            y = (r->mt[kk] & 0x80000000U) | (r->mt[kk + 1] & 0x7fffffffU);
            r->mt[kk] = r->mt[kk + MT_M] ^ (y >> 1) ^ mag01[y & 0x1U];
        }
        for (; kk < MT_N - 1; kk++) {
            y = (r->mt[kk] & 0x80000000U) | (r->mt[kk + 1] & 0x7fffffffU);
            r->mt[kk] = r->mt[kk + (MT_M - MT_N)] ^ (y >> 1) ^ mag01[y & 0x1U];
        }
        y = (r->mt[MT_N - 1] & 0x80000000U) | (r->mt[0] & 0x7fffffffU);
        r->mt[MT_N - 1] = r->mt[MT_M - 1] ^ (y >> 1) ^ mag01[y & 0x1U];
        r->index = 0;
    }
    y = r->mt[r->index++];
    y ^= (y >> 11);
    y ^= (y << 7) & 0x9d2c5680U;
    y ^= (y << 15) & 0xefc60000U;
    y ^= (y >> 18);
    return y;
}

/* random.Random(seed) for an int seed: init_by_array over the 32-bit words of |seed|. */
static void random_seed(PlantRandom *r, long long seed) {
    unsigned long long a =
        seed < 0 ? 0ULL - (unsigned long long)seed : (unsigned long long)seed;
    uint32_t key[2];
    int n = 0;
    do {
        key[n++] = (uint32_t)(a & 0xffffffffULL);
        a >>= 32;
    } while (a && n < 2);
    mt_init_by_array(r, key, n);
    r->has_gauss_next = 0;
    r->gauss_next = 0.0;
}

/* random.random(): 53 random bits. */
static double random_random(PlantRandom *r) {
    uint32_t a = mt_genrand(r) >> 5, b = mt_genrand(r) >> 6;
    return (a * 67108864.0 + b) * (1.0 / 9007199254740992.0);
}

/* random.gauss(0.0, 1.0): mu + z * sigma with the cached second value of Box-Muller. */
static double random_gauss(PlantRandom *r) {
    double z;
    if (r->has_gauss_next) {
        z = r->gauss_next;
        r->has_gauss_next = 0;
    } else {
        double x2pi = random_random(r) * (2.0 * 3.141592653589793);
        double g2rad = sqrt(-2.0 * ehss_log(1.0 - random_random(r)));
        z = ehss_cos(x2pi) * g2rad;
        r->gauss_next = ehss_sin(x2pi) * g2rad;
        r->has_gauss_next = 1;
    }
    return 0.0 + z * 1.0;
}

/* SensorModel.sample: noise (x, then p1, p2), then quantisation. */
static void sample(Plant *p) {
    const PlantConstants *c = &p->c;
    double x = p->x, p1 = p->p1, p2 = p->p2;
    double xr = P(x_res), pr = P(p_res);
    if (P(x_noise) > 0.0) x = x + P(x_noise) * random_gauss(&p->rng);
    if (P(p_noise) > 0.0) {
        p1 = p1 + P(p_noise) * random_gauss(&p->rng);
        p2 = p2 + P(p_noise) * random_gauss(&p->rng);
    }
    p->x_meas = xr > 0.0 ? xr * ehss_floor(x / xr + 0.5) : x;
    p->p1_meas = pr > 0.0 ? pr * ehss_floor(p1 / pr + 0.5) : p1;
    p->p2_meas = pr > 0.0 ? pr * ehss_floor(p2 / pr + 0.5) : p2;
}

/* ---- the plant (HydraulicPlant) --------------------------------------------------------- */

/* make_rhs's derived constants and HydraulicPlant.__init__'s; every parameter in c->p. */
static void setup(PlantConstants *c, const double *r) {
    memcpy(c->p, r, sizeof c->p);
    c->m_inv = 1.0 / P(m);
    c->vc_inv = 1.0 / P(v_c);
    c->vst_inv = 1.0 / P(v_st);
    c->sq_lam = sqrt(P(dp_lam));
    c->lam_inv = P(dp_lam) > 0.0 ? 1.0 / P(dp_lam) : 0.0;
    c->kq = P(Cd) * P(w) * sqrt(2.0 / P(rho));
    c->xv_lim = P(xv_max) > 0.0 ? P(xv_max) : P(Kv) * P(u_max);
    c->spool_dynamic = P(omega_v) > 0.0;
    c->w2 = P(omega_v) * P(omega_v);
    c->two_zw = 2.0 * P(zeta_v) * P(omega_v);
    c->kq_g = P(dp_lam) > 0.0 ? c->kq * (1.25 / c->sq_lam) : 0.0;
    c->leak_sum = P(Ci) + P(Ce) + 2.0 * P(C_vl);
    c->eps = P(A2) / P(A1);
    plant_derived(r, c->derived);
}

/* plant_outputs, and the pressure rates dp1/dt, dp2/dt into rates[0], rates[1] when
 * rates != NULL (the same evaluation of rhs: the outputs are the same bits either way). */
EHSS_INLINE void evaluate(const Plant *p, double *out, double *rates) {
    const PlantConstants *c = &p->c;
    double dp1, dp2, extra[3];
    double xe = c->spool_dynamic ? clip_spool(c, p->xv) : clip_spool(c, spool_command(c, p->u));
    out[PLANT_OUT_a] = rhs(c, p->t, p->x, p->v, p->p1, p->p2, xe, p->F_ext, &dp1, &dp2, extra);
    if (rates != NULL) {
        rates[0] = dp1;
        rates[1] = dp2;
    }
    out[PLANT_OUT_x] = p->x;
    out[PLANT_OUT_v] = p->v;
    out[PLANT_OUT_p1] = p->p1;
    out[PLANT_OUT_p2] = p->p2;
    out[PLANT_OUT_pL] = p->p1 - c->eps * p->p2;
    out[PLANT_OUT_q1] = extra[0];
    out[PLANT_OUT_q2] = extra[1];
    out[PLANT_OUT_xv] = p->xv;
    out[PLANT_OUT_F_spring] = extra[2];
    out[PLANT_OUT_x_meas] = p->x_meas;
    out[PLANT_OUT_p1_meas] = p->p1_meas;
    out[PLANT_OUT_p2_meas] = p->p2_meas;
}

void plant_outputs(const Plant *p, double *out) { evaluate(p, out, NULL); }

void plant_start(Plant *p, const double *params, double t0, double *out) {
    memset(p, 0, sizeof *p);
    setup(&p->c, params);
    p->t = t0;
    p->x = params[PLANT_P_x0];
    p->v = params[PLANT_P_v0];
    p->p1 = params[PLANT_P_p1_0];
    p->p2 = params[PLANT_P_p2_0];
    p->h_cached = -1.0;
    p->n_cached = 1;
    random_seed(&p->rng, (long long)params[PLANT_P_seed]);
    sample(p);
    plant_outputs(p, out);
}

/* The error text of a non-finite value (NonFiniteError). */
static void non_finite(char *message, size_t size, const char *name, double value, double t) {
    char v[32], at[32];
    format_repr(value, v, sizeof v);
    format_repr(t, at, sizeof at);
    snprintf(message, size, "non-finite %s = %s at t = %s s", name, v, at);
}

/* physics.range_problem: 1 with the message if the state y at t is outside its physical
 * range (the position beyond an end stop by more than x_margin, a pressure above p_max),
 * else 0. */
static int range_problem(const PlantConstants *c, double t, const double *y, char *message,
                         size_t size) {
    double margin = c->derived[PLANT_D_x_margin - PLANT_N_PARAMETERS];
    double p_max = c->derived[PLANT_D_p_max - PLANT_N_PARAMETERS];
    char a[32], b[32], d[32], what[200];
    if (y[0] > P(x_max) + margin || y[0] < P(x_min) - margin) {
        int extended = y[0] > P(x_max) + margin;
        format_repr(y[0], a, sizeof a);
        format_repr(extended ? P(x_max) : P(x_min), b, sizeof b);
        format_repr(margin, d, sizeof d);
        snprintf(what, sizeof what,
                 "x = %s m is beyond the %s end stop %s = %s m by more "
                 "than x_margin = %s m",
                 a, extended ? "extended" : "retracted", extended ? "x_max" : "x_min", b, d);
    } else {
        int i = y[2] > p_max ? 2 : (y[3] > p_max ? 3 : 0);
        if (i == 0) return 0;
        format_repr(y[i], a, sizeof a);
        format_repr(p_max, b, sizeof b);
        snprintf(what, sizeof what, "%s = %s Pa is above p_max = %s Pa", i == 2 ? "p1" : "p2",
                 a, b);
    }
    char at[32], x[32], v[32], p1[32], p2[32];
    format_repr(t, at, sizeof at);
    format_repr(y[0], x, sizeof x);
    format_repr(y[1], v, sizeof v);
    format_repr(y[2], p1, sizeof p1);
    format_repr(y[3], p2, sizeof p2);
    snprintf(message, size,
             "state out of its physical range at t = %s s: %s (x = %s m, "
             "v = %s m/s, p1 = %s Pa, p2 = %s Pa)",
             at, what, x, v, p1, p2);
    return 1;
}

int plant_step(Plant *p, double t, double h, double u, double F_ext, double *out, char *message,
               size_t size) {
    const PlantConstants *c = &p->c;
    if (u - u != 0.0 || F_ext - F_ext != 0.0) {
        int bad_u = !isfinite(u);
        non_finite(message, size, bad_u ? "u" : "F_ext", bad_u ? u : F_ext, t);
        return PLANT_PLANT_ERROR_NON_FINITE;
    }
    if (h != p->h_cached) {
        if (!(h > 0.0 && isfinite(h))) {
            char hs[32], at[32];
            format_repr(h, hs, sizeof hs);
            format_repr(t, at, sizeof at);
            snprintf(message, size, "step size h must be finite and > 0, got %s at t = %s s",
                     hs, at);
            return PLANT_PLANT_ERROR_NON_FINITE;
        }
        if (!(h / P(h_max) - 1e-9 <= PLANT_MAX_SUBSTEPS)) {
            char hs[32], hm[32], at[32];
            format_repr(h, hs, sizeof hs);
            format_repr(P(h_max), hm, sizeof hm);
            format_repr(t, at, sizeof at);
            snprintf(message, size,
                     "step size h = %s s needs more than %d substeps of at "
                     "most h_max = %s s (at t = %s s)",
                     hs, PLANT_MAX_SUBSTEPS, hm, at);
            return PLANT_PLANT_ERROR_NON_FINITE;
        }
        p->n_cached = substeps(h, P(h_max));
        p->h_cached = h;
    }
    double lim = c->xv_lim;
    double xc = spool_command(c, u);
    double y[6] = {p->x, p->v, p->p1, p->p2, 0.0, 0.0};
    double xe_abs;
    if (!c->spool_dynamic) {
        y[4] = xc > lim ? lim : (xc < -lim ? -lim : xc);
        xe_abs = y[4] >= 0.0 ? y[4] : -y[4];
    } else {
        xe_abs = fabs(p->xv) + fabs(p->vxv) * h;
        if (fabs(xc) > xe_abs) xe_abs = fabs(xc);
        if (xe_abs > lim) xe_abs = lim;
    }
    int n = step_count(c, h, p->n_cached, p->x, xe_abs);
    if (!c->spool_dynamic) {
        rk4(c, t, h / n, n, 4, y[4], F_ext, y);
    } else {
        y[4] = p->xv;
        y[5] = p->vxv;
        rk4(c, t, h / n, n, 6, xc, F_ext, y);
    }
    double total = y[0] + y[1] + y[2] + y[3] + y[4] + y[5];
    if (total - total != 0.0) {
        static const char *const names[6] = {"x", "v", "p1", "p2", "xv", "vxv"};
        for (int i = 0; i < 6; i++) {
            if (!isfinite(y[i])) {
                non_finite(message, size, names[i], y[i], t + h);
                return PLANT_PLANT_ERROR_NON_FINITE;
            }
        }
    }
    if (range_problem(c, t + h, y, message, size)) return PLANT_PLANT_ERROR_OUT_OF_RANGE;
    p->last_substeps = n;
    p->x = y[0];
    p->v = y[1];
    p->p1 = y[2];
    p->p2 = y[3];
    p->xv = y[4];
    p->vxv = y[5];
    p->t = t + h;
    p->u = u;
    p->F_ext = F_ext;
    sample(p);
    plant_outputs(p, out);
    return 0;
}

/* ---- Model Exchange: the continuous-time model (HydraulicPlant.derivatives) ------------- */

/* The spool drive: the locals spool_x, spool_v, spool_a of the state y at the command u. */
static void spool_locals(const PlantConstants *c, const double *y, double u, double *locals) {
    int dyn = c->spool_dynamic;
    locals[PLANT_L_spool_x] = y[4];
    locals[PLANT_L_spool_v] = y[5];
    locals[PLANT_L_spool_a] =
        dyn ? c->w2 * (spool_command(c, u) - y[4]) - c->two_zw * y[5] : 0.0;
}

void plant_locals(const Plant *p, double *locals) {
    double out[PLANT_N_OUTPUTS];
    double y[6] = {p->x, p->v, p->p1, p->p2, 0.0, 0.0};
    if (p->c.spool_dynamic) {
        y[4] = p->xv;
        y[5] = p->vxv;
    }
    double rates[2];
    evaluate(p, out, rates);
    locals[PLANT_L_dp1] = rates[0];
    locals[PLANT_L_dp2] = rates[1];
    spool_locals(&p->c, y, p->u, locals);
}

int plant_me_evaluate(Plant *p, double t, const double *y, double u, double F_ext, double *out,
                      double *locals, double *dy, char *message, size_t size) {
    const PlantConstants *c = &p->c;
    if (u - u != 0.0 || F_ext - F_ext != 0.0) {
        int bad_u = !isfinite(u);
        non_finite(message, size, bad_u ? "u" : "F_ext", bad_u ? u : F_ext, t);
        return PLANT_PLANT_ERROR_NON_FINITE;
    }
    p->t = t;
    p->x = y[0];
    p->v = y[1];
    p->p1 = y[2];
    p->p2 = y[3];
    if (c->spool_dynamic) {
        p->xv = y[4];
        p->vxv = y[5];
    } else {
        p->xv = clip_spool(c, spool_command(c, u));
        p->vxv = 0.0;
    }
    p->u = u;
    p->F_ext = F_ext;
    p->x_meas = p->x; /* plant_me_refused: an ideal sensor in Model Exchange */
    p->p1_meas = p->p1;
    p->p2_meas = p->p2;
    double rates[2];
    evaluate(p, out, rates);
    locals[PLANT_L_dp1] = rates[0];
    locals[PLANT_L_dp2] = rates[1];
    spool_locals(c, y, u, locals);
    if (dy != NULL) {
        dy[0] = y[1];
        dy[1] = out[PLANT_OUT_a];
        dy[2] = rates[0];
        dy[3] = rates[1];
        dy[4] = y[5]; /* der(spool_x) = spool_v, inert with the static valve */
        dy[5] = locals[PLANT_L_spool_a];
    }
    return 0;
}

int plant_me_refused(const double *params, char *message, size_t size) {
    static const int noisy[4] = {PLANT_P_x_res, PLANT_P_x_noise, PLANT_P_p_res,
                                 PLANT_P_p_noise};
    static const char *const names[4] = {"x_res", "x_noise", "p_res", "p_noise"};
    for (int i = 0; i < 4; i++) {
        if (params[noisy[i]] != 0.0) {
            char v[32];
            format_repr(params[noisy[i]], v, sizeof v);
            snprintf(message, size,
                     "parameter '%s' = %s: the sensor model samples at Co-Simulation steps; "
                     "Model Exchange has ideal sensors (x_res, x_noise, p_res, p_noise = 0)",
                     names[i], v);
            return 1;
        }
    }
    return 0;
}

void plant_event_indicators(const Plant *p, const double *y, double u, double *z) {
    const PlantConstants *c = &p->c;
    double s = c->spool_dynamic ? y[4] : P(Kv) * u;
    double opening = c->spool_dynamic ? y[4] : spool_command(c, u);
    z[PLANT_Z_stop_extended] = y[0] - P(x_max);
    z[PLANT_Z_stop_retracted] = y[0] - P(x_min);
    z[PLANT_Z_command_high] = u - P(u_max);
    z[PLANT_Z_command_low] = u + P(u_max);
    z[PLANT_Z_spool_sign] = opening;
    z[PLANT_Z_stroke_high] = s - c->xv_lim;
    z[PLANT_Z_stroke_low] = s + c->xv_lim;
    z[PLANT_Z_floor_p1] = y[2] - P(p0);
    z[PLANT_Z_floor_p2] = y[3] - P(p0);
    z[PLANT_Z_spring_slack] = P(k_spring) * (y[0] - P(x_spring0)) + P(F_spring0);
}

int plant_next_time_event(const Plant *p, double t, double *next) {
    const PlantConstants *c = &p->c;
    if (t < P(t_spring_on)) {
        *next = P(t_spring_on);
        return 1;
    }
    if (t < P(t_spring_off)) {
        *next = P(t_spring_off);
        return 1;
    }
    return 0;
}

void plant_nominals(const double *params, double *nominal) {
    double derived[PLANT_N_DERIVED];
    plant_derived(params, derived);
    double lim = params[PLANT_P_xv_max] > 0.0 ? params[PLANT_P_xv_max]
                                              : params[PLANT_P_Kv] * params[PLANT_P_u_max];
    double omega = params[PLANT_P_omega_v] > 1.0 ? params[PLANT_P_omega_v] : 1.0;
    nominal[0] = params[PLANT_P_x_max] - params[PLANT_P_x_min];
    nominal[1] = derived[PLANT_D_v_max - PLANT_N_PARAMETERS];
    nominal[2] = params[PLANT_P_ps] - params[PLANT_P_p0];
    nominal[3] = nominal[2];
    nominal[4] = lim;
    nominal[5] = lim * omega;
    for (int i = 0; i < 6; i++) {
        if (!(nominal[i] > 0.0) || !isfinite(nominal[i])) nominal[i] = 1.0;
    }
}

int plant_state_problem(const Plant *p, double t, const double *y, char *message, size_t size) {
    static const char *const names[6] = {"x", "v", "p1", "p2", "spool_x", "spool_v"};
    for (int i = 0; i < 6; i++) {
        if (!isfinite(y[i])) {
            non_finite(message, size, names[i], y[i], t);
            return PLANT_PLANT_ERROR_NON_FINITE;
        }
    }
    if (range_problem(&p->c, t, y, message, size)) return PLANT_PLANT_ERROR_OUT_OF_RANGE;
    return 0;
}

/* ---- exact partial derivatives: forward mode through rhs -------------------------------- */

/* orifice_root and its slope dr/dd (the square root's slope at a zero drop with
 * dp_lam = 0 is infinite; it is given as 0 there, where q = 0 * r anyway). */
static double orifice_root_slope(const PlantConstants *c, double d, double *slope) {
    if (d >= P(dp_lam)) {
        double r = sqrt(d);
        *slope = r > 0.0 ? 0.5 / r : 0.0;
        return r;
    }
    if (d <= -P(dp_lam)) {
        double r = sqrt(-d);
        *slope = r > 0.0 ? 0.5 / r : 0.0;
        return -r;
    }
    double z = d * c->lam_inv;
    *slope = c->sq_lam * c->lam_inv * (5.0 - 3.0 * z * z) * 0.25;
    return c->sq_lam * z * (5.0 - z * z) * 0.25;
}

/* The tangent of rhs at (t, x, v, p1, p2, xe, F_ext) along (dx, dv, dp1, dp2, dxe, dF):
 * d[0] = da, d[1] = d(dp1/dt), d[2] = d(dp2/dt), d[3] = dq1, d[4] = dq2, d[5] = dF_spring.
 * Every branch is the one rhs takes at the point (one-sided at a switch). */
static void rhs_tangent(const PlantConstants *c, double t, const double *w, const double *dw,
                        double *d) {
    double x = w[0], v = w[1], p1 = w[2], p2 = w[3], xe = w[4]; /* w[5] = F_ext: linear */
    double dx = dw[0], dv = dw[1], dp1_ = dw[2], dp2_ = dw[3], dxe = dw[4], dF_ext = dw[5];
    double d1, d2, dd1, dd2;
    if (xe >= 0.0) {
        d1 = P(ps) - p1;
        dd1 = -dp1_;
        d2 = p2 - P(p0);
        dd2 = dp2_;
    } else {
        d1 = p1 - P(p0);
        dd1 = dp1_;
        d2 = P(ps) - p2;
        dd2 = -dp2_;
    }
    double s1, s2;
    double r1 = orifice_root_slope(c, d1, &s1);
    double r2 = orifice_root_slope(c, d2, &s2);
    double cq = c->kq * xe, dcq = c->kq * dxe;
    double q1 = cq * r1, q2 = cq * r2;
    double dq1 = dcq * r1 + cq * s1 * dd1;
    double dq2 = dcq * r2 + cq * s2 * dd2;
    if (P(C_vl) > 0.0) {
        q1 += P(C_vl) * ((P(ps) - p1) - (p1 - P(p0)));
        q2 -= P(C_vl) * ((P(ps) - p2) - (p2 - P(p0)));
        dq1 -= 2.0 * P(C_vl) * dp1_;
        dq2 += 2.0 * P(C_vl) * dp2_;
    }
    double leak = P(Ci) * (p1 - p2), dleak = P(Ci) * (dp1_ - dp2_);
    double V1 = P(V10) + P(A1) * x, V2 = P(V20) - P(A2) * x;
    double g1 = P(beta_e) / V1, g2 = P(beta_e) / V2;
    double dg1 = -g1 * P(A1) * dx / V1, dg2 = g2 * P(A2) * dx / V2;
    double f1 = q1 - (leak + P(Ce) * p1 + P(A1) * v);
    double df1 = dq1 - (dleak + P(Ce) * dp1_ + P(A1) * dv);
    double f2 = (leak - P(Ce) * p2 + P(A2) * v) - q2;
    double df2 = (dleak - P(Ce) * dp2_ + P(A2) * dv) - dq2;
    double r1dot = g1 * f1, r2dot = g2 * f2;
    double dr1dot = dg1 * f1 + g1 * df1, dr2dot = dg2 * f2 + g2 * df2;
    if (p1 <= P(p0) && r1dot < 0.0) dr1dot = 0.0;
    if (p2 <= P(p0) && r2dot < 0.0) dr2dot = 0.0;
    double dF = P(A1) * dp1_ - P(A2) * dp2_ - P(k) * dx - P(B) * dv - dF_ext;
    if (P(F_st) > 0.0) {
        double z = v * c->vst_inv;
        double e = ehss_exp(-(z * z)), th = ehss_tanh(v * c->vc_inv);
        double level = P(F_c) + P(F_st) * e;
        double dlevel = P(F_st) * e * (-2.0 * z * c->vst_inv) * dv;
        dF -= dlevel * th + level * (1.0 - th * th) * c->vc_inv * dv;
    } else if (P(F_c) > 0.0) {
        double th = ehss_tanh(v * c->vc_inv);
        dF -= P(F_c) * (1.0 - th * th) * c->vc_inv * dv;
    }
    double dfs = 0.0;
    if (P(t_spring_on) <= t && t < P(t_spring_off)) {
        double fs = P(k_spring) * (x - P(x_spring0)) + P(F_spring0);
        if (fs > 0.0) {
            dfs = P(k_spring) * dx;
            dF -= dfs;
        }
    }
    if (x > P(x_max)) {
        double fst = P(k_stop) * (x - P(x_max)) + P(c_stop) * v;
        if (fst > 0.0) dF -= P(k_stop) * dx + P(c_stop) * dv;
    } else if (x < P(x_min)) {
        double fst = P(k_stop) * (P(x_min) - x) - P(c_stop) * v;
        if (fst > 0.0) dF += -P(k_stop) * dx - P(c_stop) * dv;
    }
    d[0] = dF * c->m_inv;
    d[1] = dr1dot;
    d[2] = dr2dot;
    d[3] = dq1;
    d[4] = dq2;
    d[5] = dfs;
}

void plant_directional(const Plant *p, double t, const double *y, double u, double F_ext,
                       const double *seed, double *d_dy, double *d_out, double *d_locals) {
    const PlantConstants *c = &p->c;
    const double *dy = seed; /* dx, dv, dp1, dp2, dspool_x, dspool_v */
    double du = seed[6], dF = seed[7];
    /* the command Kv sat(u) and its tangent (sat: slope 1 inside +/- u_max, 0 beyond) */
    double xc = spool_command(c, u);
    double dxc = (u <= P(u_max) && u >= -P(u_max)) ? P(Kv) * du : 0.0;
    double xe, dxe;
    if (c->spool_dynamic) {
        xe = clip_spool(c, y[4]);
        dxe = (y[4] <= c->xv_lim && y[4] >= -c->xv_lim) ? dy[4] : 0.0;
    } else {
        xe = clip_spool(c, xc);
        dxe = (xc <= c->xv_lim && xc >= -c->xv_lim) ? dxc : 0.0;
    }
    double w[6] = {y[0], y[1], y[2], y[3], xe, F_ext};
    double dw[6] = {dy[0], dy[1], dy[2], dy[3], dxe, dF};
    double d[6];
    rhs_tangent(c, t, w, dw, d);
    double dsa = c->spool_dynamic ? c->w2 * (dxc - dy[4]) - c->two_zw * dy[5] : 0.0;
    d_dy[0] = dy[1];
    d_dy[1] = d[0];
    d_dy[2] = d[1];
    d_dy[3] = d[2];
    d_dy[4] = dy[5];
    d_dy[5] = dsa;
    d_out[PLANT_OUT_x] = dy[0];
    d_out[PLANT_OUT_v] = dy[1];
    d_out[PLANT_OUT_a] = d[0];
    d_out[PLANT_OUT_p1] = dy[2];
    d_out[PLANT_OUT_p2] = dy[3];
    d_out[PLANT_OUT_pL] = dy[2] - c->eps * dy[3];
    d_out[PLANT_OUT_q1] = d[3];
    d_out[PLANT_OUT_q2] = d[4];
    d_out[PLANT_OUT_xv] = c->spool_dynamic ? dy[4] : dxe; /* the state, or the static spool */
    d_out[PLANT_OUT_F_spring] = d[5];
    d_out[PLANT_OUT_x_meas] = P(x_res) > 0.0 ? 0.0 : dy[0]; /* quantised: flat */
    d_out[PLANT_OUT_p1_meas] = P(p_res) > 0.0 ? 0.0 : dy[2];
    d_out[PLANT_OUT_p2_meas] = P(p_res) > 0.0 ? 0.0 : dy[3];
    d_locals[PLANT_L_dp1] = d[1];
    d_locals[PLANT_L_dp2] = d[2];
    d_locals[PLANT_L_spool_x] = dy[4];
    d_locals[PLANT_L_spool_v] = dy[5];
    d_locals[PLANT_L_spool_a] = dsa;
}
