/* Batch integrator of the compiled batch simulator (analysis.simulation.batch).
 *
 * Not compiled on its own: analysis.simulation.batch.codegen.generate_source() prepends the
 * generated prelude -- the CasADi functions wmr_sw_printed, wmr_sw_corrected, wmr_lqr_rhs,
 * wmr_catch_v, wmr_catch_vc, wmr_wheel_tq; the layout macros NX, NPAR, NOUT, PRM_*, OPT_*,
 * OUT_*, NSMP, SMP_*, NSWL, SWL_*, SWITCH_* and the work-array sizes SZ_ARG, SZ_RES, SZ_IW,
 * SZ_W; the Butcher tables RK5_* and D8_* (SciPy's coefficients as exact hexadecimal
 * literals); the lane functions vec_sw_printed, vec_sw_corrected, vec_lqr_rhs over WMR_W
 * trajectories (type vd) and their last-stage versions vec_*_c (the catch values at the same
 * state too) with the offsets VIN_*, VOUT* -- and compiles the whole with gcc -O3.
 *
 * wmr_batch_run keeps WMR_POOL trajectories in flight in a hybrid batch, else WMR_W
 * (traj_t, a state machine per trajectory: tr_init, tr_top, tr_prep, tr_post, tr_finish),
 * and advances up to WMR_W of them, preferably in one mode, per step; their stages go through
 * the lane functions together (lanes_step, the step attempt held in lane form: a row per state
 * component, gathered once per step, what tr_post reads given back after it), and so do the
 * error norms and the catch values at ynew; everything else is per trajectory.
 * wmr_batch_run_sampled is the same loop that also writes, per trajectory, the state at the
 * grid points of a shared time grid (tr_sample: from the continuous extension of each
 * accepted, possibly event-truncated step) and a log of the switches (tr_log_switch);
 * without a grid (wmr_batch_run) neither runs and the steps are the same.
 */
#ifndef WMR_PRELUDE
#error "driver.c needs the generated prelude (analysis.simulation.batch.codegen)"
#endif
#include <float.h>
#include <stdlib.h>
#include <string.h>

#define MODE_SWING 0
#define MODE_LQR 1

typedef struct {
  const double* prm;
  const double* opt;
  int swing;
  int mode;
  int inb;  /* input bounds (opt force_bound / torque_bound) finite: part of the divergence */
  double psi_ref;
  long long nfev;
} ctx_t;

static void rhs_eval(ctx_t* c, const double* x, double* xd, double* u) {
  const double* arg[SZ_ARG]; double* res[SZ_RES]; long long iw[SZ_IW]; double w[SZ_W];
  res[0] = xd; res[1] = u;
  c->nfev++;
  if (c->mode == MODE_LQR) {
    arg[0] = x; arg[1] = &c->psi_ref; arg[2] = c->prm + PRM_K; arg[3] = c->prm + PRM_p;
    wmr_lqr_rhs(arg, res, iw, w, 0);
  } else {
    arg[0] = x; arg[1] = c->prm + PRM_p; arg[2] = c->prm + PRM_k; arg[3] = c->prm + PRM_e_ref;
    if (c->swing == 0) wmr_sw_printed(arg, res, iw, w, 0);
    else wmr_sw_corrected(arg, res, iw, w, 0);
  }
}

/* the inputs u at x in the current mode, not counted in nfev (for the divergence event) */
static void inputs_at(const ctx_t* c, const double* x, double* u) {
  ctx_t tmp = *c;
  double xd[NX];
  rhs_eval(&tmp, x, xd, u);
}

static double catch_value(const double* x, double psi_ref, const double* P) {
  const double* arg[SZ_ARG]; double* res[SZ_RES]; long long iw[SZ_IW]; double w[SZ_W];
  double v = 0.0;
  arg[0] = x; arg[1] = &psi_ref; arg[2] = P; res[0] = &v;
  wmr_catch_v(arg, res, iw, w, 0);
  return v;
}

/* heading-free catch value V_c(x) = V(x; psi): catch_value(x, x[2], P), folded at codegen */
static double catch_value_c(const double* x, const double* P) {
  const double* arg[SZ_ARG]; double* res[SZ_RES]; long long iw[SZ_IW]; double w[SZ_W];
  double v = 0.0;
  arg[0] = x; arg[1] = P; res[0] = &v;
  wmr_catch_vc(arg, res, iw, w, 0);
  return v;
}

static void wheel_torques(const double* u, const double* prm, double* tq) {
  const double* arg[SZ_ARG]; double* res[SZ_RES]; long long iw[SZ_IW]; double w[SZ_W];
  arg[0] = u; arg[1] = prm + PRM_wheel_d; arg[2] = prm + PRM_wheel_R; res[0] = tq;
  wmr_wheel_tq(arg, res, iw, w, 0);
}

/* ---- event functions: value >= 0 <=> the event condition holds ---- */
#define EV_DIV 0
#define EV_SING 1
#define EV_SWITCH 2
#define EV_CATCH_IN 3
#define EV_CATCH_OUT 4
#define N_EV 5

/* what of the catch values the events in `want` need at a state: bit 0 V_c, bit 1
   V(x; psi_ref) */
static unsigned ev_needs(unsigned want, const ctx_t* c) {
  unsigned n = 0;
  if ((want & (1u << EV_DIV)) && c->mode == MODE_LQR && c->prm[PRM_v_bound] > 0.0) n |= 2u;
  if (want & (1u << EV_SWITCH)) n |= c->mode == MODE_SWING ? 1u : 2u;
  if (want & ((1u << EV_CATCH_IN) | (1u << EV_CATCH_OUT))) n |= 1u;
  return n;
}

/* the values of the events in mask `want` at x; V_c (vc) and V(x; psi_ref) (vr) are
   given when bit 0 / bit 1 of `have` is set, else computed (each at most once); u: the
   inputs at x (NULL: computed when the input bounds need them) */
static void ev_values_with(unsigned want, const double* x, const double* u, const ctx_t* c,
                           double* g, unsigned have, double vc, double vr) {
  const double* o = c->opt;
  double uu[2];
  int have_vc = (have & 1u) != 0, have_vr = (have & 2u) != 0;
  if (want & (1u << EV_DIV)) {
    double d = fabs(x[0]) / o[OPT_position_bound];
    double a = fabs(x[1]) / o[OPT_position_bound]; if (a > d) d = a;
    a = fabs(x[4]) / o[OPT_speed_bound]; if (a > d) d = a;
    a = fabs(x[5]) / o[OPT_rate_bound]; if (a > d) d = a;
    a = fabs(x[6]) / o[OPT_rate_bound]; if (a > d) d = a;
    if (c->mode == MODE_LQR && c->prm[PRM_v_bound] > 0.0) {
      if (!have_vr) { vr = catch_value(x, c->psi_ref, c->prm + PRM_P); have_vr = 1; }
      a = vr / c->prm[PRM_v_bound]; if (a > d) d = a;
    }
    if (c->inb) {
      if (!u) { inputs_at(c, x, uu); u = uu; }
      a = fabs(u[0]) / o[OPT_force_bound]; if (a > d) d = a;
      a = fabs(u[1]) / o[OPT_torque_bound]; if (a > d) d = a;
      if (!(u[0] == u[0] && u[1] == u[1])) d = NAN;
    }
    g[EV_DIV] = (d == d) ? d - 1.0 : 1.0;  /* NaN counts as diverged */
  }
  if (want & (1u << EV_SING)) {
    double rs = o[OPT_singular_radius];
    g[EV_SING] = rs * rs - (x[0] * x[0] + x[1] * x[1]);
  }
  if (want & (1u << EV_SWITCH)) {
    if (c->mode == MODE_SWING) {
      if (!have_vc) { vc = catch_value_c(x, c->prm + PRM_P); have_vc = 1; }
      g[EV_SWITCH] = c->prm[PRM_rho_in] - vc;
    } else {
      if (!have_vr) { vr = catch_value(x, c->psi_ref, c->prm + PRM_P); have_vr = 1; }
      g[EV_SWITCH] = vr - c->prm[PRM_rho_out];
    }
  }
  if (want & ((1u << EV_CATCH_IN) | (1u << EV_CATCH_OUT))) {
    if (!have_vc) vc = catch_value_c(x, c->prm + PRM_P);
    double r = vc / o[OPT_catch_level];
    g[EV_CATCH_IN] = 1.0 - r;
    g[EV_CATCH_OUT] = r - 1.0;
  }
}

static void ev_values(unsigned want, const double* x, const double* u, const ctx_t* c,
                      double* g) {
  ev_values_with(want, x, u, c, g, 0u, NAN, NAN);
}

static double ev_value(int ev, const double* x, const ctx_t* c) {
  double g[N_EV];
  ev_values(1u << ev, x, 0, c, g);
  return g[ev];
}

/* ---- continuous extension of the last step ---- */
typedef struct {
  int method;
  double t_old, h;
  double y_old[NX];
  double Q[NX][7];  /* RK45: Q = K^T P (4 columns); DOP853: F rows (7) */
} dense_t;

static void dense_build(ctx_t* c, dense_t* d, int method, double t_old, double h,
                        const double* y_old, const double* y_new, double K[][NX]) {
  d->method = method; d->t_old = t_old; d->h = h;
  memcpy(d->y_old, y_old, sizeof(double) * NX);
  if (method == 0) {
    for (int i = 0; i < NX; i++)
      for (int k = 0; k < 4; k++) {
        double acc = 0.0;
        for (int j = 0; j < 7; j++) acc += K[j][i] * RK5_P[j * 4 + k];
        d->Q[i][k] = acc;
      }
  } else {
    double yt[NX];
    for (int s = 13; s < 16; s++) {
      for (int i = 0; i < NX; i++) {
        double acc = 0.0;
        for (int j = 0; j < s; j++) acc += K[j][i] * D8_A[s * 16 + j];
        yt[i] = y_old[i] + acc * h;
      }
      rhs_eval(c, yt, K[s], 0);
    }
    for (int i = 0; i < NX; i++) {
      double dy = y_new[i] - y_old[i];
      d->Q[i][0] = dy;
      d->Q[i][1] = h * K[0][i] - dy;
      d->Q[i][2] = 2.0 * dy - h * (K[12][i] + K[0][i]);
      for (int r = 0; r < 4; r++) {
        double acc = 0.0;
        for (int j = 0; j < 16; j++) acc += D8_D[r * 16 + j] * K[j][i];
        d->Q[i][3 + r] = h * acc;
      }
    }
  }
}

static void dense_eval(const dense_t* d, double t, double* y) {
  double x = (t - d->t_old) / d->h;
  if (d->method == 0) {
    for (int i = 0; i < NX; i++) {
      double p = x, acc = 0.0;
      for (int k = 0; k < 4; k++) { acc += d->Q[i][k] * p; p *= x; }
      y[i] = d->y_old[i] + d->h * acc;
    }
  } else {
    for (int i = 0; i < NX; i++) {
      double acc = 0.0;
      for (int r = 6, n = 0; r >= 0; r--, n++) {
        acc += d->Q[i][r];
        acc *= (n % 2 == 0) ? x : (1.0 - x);
      }
      y[i] = d->y_old[i] + acc;
    }
  }
}

/* Illinois root of ev_value on [a, b]: value < 0 at a, >= 0 at b; returns a time with >= 0 */
static double locate(int ev, const dense_t* d, const ctx_t* c, double a, double b, double ga,
                     double gb) {
  double y[NX];
  int side = 0;
  if (ga >= 0.0) return a;
  for (int it = 0; it < 200; it++) {
    if (b - a <= 4.0 * DBL_EPSILON * (1.0 + fabs(b))) break;
    double m = b - gb * (b - a) / (gb - ga);
    if (!(m > a && m < b)) m = 0.5 * (a + b);
    dense_eval(d, m, y);
    double gm = ev_value(ev, y, c);
    if (gm >= 0.0) {
      b = m; gb = gm;
      if (side == 1) ga *= 0.5;
      side = 1;
    } else {
      a = m; ga = gm;
      if (side == -1) gb *= 0.5;
      side = -1;
    }
  }
  return b;
}

typedef struct {
  double peak_tl, peak_tr, peak_F, peak_tau, peak_disp, peak_r;
  double x0, y0;
} metrics_t;

static void record(metrics_t* m, const double* y, const double* u, const double* prm) {
  double tq[2];
  wheel_torques(u, prm, tq);
  if (fabs(tq[0]) > m->peak_tl) m->peak_tl = fabs(tq[0]);
  if (fabs(tq[1]) > m->peak_tr) m->peak_tr = fabs(tq[1]);
  if (fabs(u[0]) > m->peak_F) m->peak_F = fabs(u[0]);
  if (fabs(u[1]) > m->peak_tau) m->peak_tau = fabs(u[1]);
  double dx = y[0] - m->x0, dy = y[1] - m->y0;
  double dd = sqrt(dx * dx + dy * dy), r = sqrt(y[0] * y[0] + y[1] * y[1]);
  if (dd > m->peak_disp) m->peak_disp = dd;
  if (r > m->peak_r) m->peak_r = r;
}

static double initial_step(ctx_t* c, const double* y0, const double* f0, double t0, double tf,
                           int order, double rtol, double atol) {
  double scale[NX], y1[NX], f1[NX], d0 = 0, d1 = 0, d2 = 0, h0, h1;
  double L = tf - t0;
  for (int i = 0; i < NX; i++) {
    scale[i] = atol + fabs(y0[i]) * rtol;
    d0 += (y0[i] / scale[i]) * (y0[i] / scale[i]);
    d1 += (f0[i] / scale[i]) * (f0[i] / scale[i]);
  }
  d0 = sqrt(d0 / NX); d1 = sqrt(d1 / NX);
  h0 = (d0 < 1e-5 || d1 < 1e-5) ? 1e-6 : 0.01 * d0 / d1;
  if (h0 > L) h0 = L;
  for (int i = 0; i < NX; i++) y1[i] = y0[i] + h0 * f0[i];
  rhs_eval(c, y1, f1, 0);
  for (int i = 0; i < NX; i++) d2 += ((f1[i] - f0[i]) / scale[i]) * ((f1[i] - f0[i]) / scale[i]);
  d2 = sqrt(d2 / NX) / h0;
  if (d1 <= 1e-15 && d2 <= 1e-15) h1 = fmax(1e-6, h0 * 1e-3);
  else h1 = pow(0.01 / fmax(d1, d2), 1.0 / (order + 1));
  double h = 100 * h0;
  if (h1 < h) h = h1;
  if (L < h) h = L;
  return h;
}

/* events whose values are tracked at the current state: all that can be active in `mode` */
static unsigned ev_mask(const ctx_t* c, int hybrid, int catch_on) {
  unsigned m = 1u << EV_DIV;
  if (c->mode == MODE_SWING) m |= 1u << EV_SING;
  if (hybrid) m |= 1u << EV_SWITCH;
  if (catch_on) m |= (1u << EV_CATCH_IN) | (1u << EV_CATCH_OUT);
  return m;
}

/* ---- one trajectory as a state machine: up to WMR_W of them advance per step, their stage
   evaluations done together by the WMR_W-lane right-hand sides (vec_*) ---- */
typedef struct {
  ctx_t c;
  const double* x0;
  double* out;
  int* status_out;
  int method, hybrid, catch_on, ns, max_sw, rejected;
  double tf, rtol, atol, dwell, err_exp, beta, pi_exp, en_old;
  long long max_steps;
  double K[16][NX], y[NX], ynew[NX], u[2], unew[2], t, h_abs, h, t_new, min_step;
  /* the stages of the step attempt in lane form (lanes_give) and this trajectory's lane:
     K[1..ns-1] are copied from there only for the continuous extension (tr_dense) */
  const vd (*lk)[NX];
  int lane;
  double gcur[N_EV], gnew[N_EV];
  unsigned mask;
  dense_t dn;
  metrics_t m;
  int status, inside, n_sw;
  double t_enter, t_catch, t_switch;
  long long n_steps, n_rej;
  long long serial;  /* index of the trajectory in the batch (lane packing cache key) */
  int sw_hold;  /* start_swing inside the catch region: switch disarmed until V_c > rho_in */
  /* sampled run: grid teval[0..n_eval), next point i_eval; rows smp (n_eval x NSMP) and
     switch log swl ((max_sw + 1) x NSWL) of this trajectory; smp == 0: not sampled */
  const double* teval;
  double* smp;
  double* swl;
  int n_eval, i_eval;
} traj_t;

/* sampled run: does a grid point lie inside the step before tb (continuous extension)? */
static inline int tr_needs_dense(const traj_t* T, double tb) {
  return T->i_eval < T->n_eval && T->teval[T->i_eval] < tb;
}

/* sampled run: the grid points up to tb not yet sampled, in the current mode and psi_ref:
   yb at tb itself, else the continuous extension T->dn (built by the caller) */
static void tr_sample(traj_t* T, double tb, const double* yb) {
  while (T->i_eval < T->n_eval && T->teval[T->i_eval] <= tb) {
    double* r = T->smp + (long long)T->i_eval * NSMP;
    if (T->teval[T->i_eval] == tb) memcpy(r + SMP_x, yb, sizeof(double) * NX);
    else dense_eval(&T->dn, T->teval[T->i_eval], r + SMP_x);
    r[SMP_mode] = T->c.mode;
    r[SMP_psi_ref] = T->c.psi_ref;
    T->i_eval++;
  }
}

/* sampled run: log switch number n_sw (just made, at T->t, T->y; mode and psi_ref after it) */
static void tr_log_switch(traj_t* T) {
  if (!T->swl || T->n_sw < 1 || T->n_sw > T->max_sw + 1) return;
  double* r = T->swl + (long long)(T->n_sw - 1) * NSWL;
  r[SWL_t] = T->t;
  r[SWL_kind] = T->c.mode == MODE_LQR ? SWITCH_CATCH : SWITCH_RELEASE;
  memcpy(r + SWL_x, T->y, sizeof(double) * NX);
  r[SWL_psi_ref] = T->c.psi_ref;
}

#define TR_DONE 0
#define TR_STEP 1

static int tr_finish(traj_t* T) {
  double* out = T->out;
  const double* y = T->y;
  const double* prm = T->c.prm;
  if (T->status == 0 && T->catch_on && T->inside && T->t_enter + T->dwell <= T->t) {
    T->status = 1; T->t_catch = T->t_enter;
  }
  out[OUT_t_end] = T->t;
  for (int i = 0; i < NX; i++) out[OUT_x + i] = y[i];
  out[OUT_t_catch] = T->t_catch;
  out[OUT_t_switch] = T->t_switch;
  out[OUT_n_switches] = T->n_sw;
  out[OUT_peak_tau_l] = T->m.peak_tl; out[OUT_peak_tau_r] = T->m.peak_tr;
  out[OUT_peak_F] = T->m.peak_F; out[OUT_peak_tau] = T->m.peak_tau;
  out[OUT_peak_displacement] = T->m.peak_disp; out[OUT_peak_radius] = T->m.peak_r;
  out[OUT_final_sideways] = -y[0] * sin(y[2]) + y[1] * cos(y[2]);
  out[OUT_final_radius] = sqrt(y[0] * y[0] + y[1] * y[1]);
  out[OUT_V_end] = catch_value(y, y[2], prm + PRM_P);
  out[OUT_V_ref_end] = catch_value(y, T->c.psi_ref, prm + PRM_P);
  out[OUT_nfev] = (double)T->c.nfev;
  out[OUT_n_steps] = (double)T->n_steps;
  out[OUT_n_rejected] = (double)T->n_rej;
  out[OUT_mode_end] = T->c.mode;
  out[OUT_n_samples] = T->i_eval;
  *T->status_out = T->status;
  return TR_DONE;
}

/* the continuous extension of the step attempt (its inner stages from the lanes first) */
static void tr_dense(traj_t* T) {
  for (int s = 1; s < T->ns; s++)
    for (int i = 0; i < NX; i++) T->K[s][i] = T->lk[s][i][T->lane];
  dense_build(&T->c, &T->dn, T->method, T->t, T->h, T->y, T->ynew, T->K);
}

/* before a step attempt: the step budget and size; TR_STEP with T->h set, or finished */
static int tr_prep(traj_t* T) {
  if (T->n_steps + T->n_rej >= T->max_steps) { T->status = 4; return tr_finish(T); }
  if (T->h_abs < T->min_step) { T->status = 5; return tr_finish(T); }
  T->t_new = T->t + T->h_abs;
  if (T->t_new > T->tf) T->t_new = T->tf;
  T->h = T->t_new - T->t;
  T->h_abs = fabs(T->h);
  return TR_STEP;
}

/* top of the step loop: catch confirmation, horizon, minimal step */
static int tr_top(traj_t* T) {
  if (!(T->status == 0 && T->t < T->tf)) return tr_finish(T);
  if (T->catch_on && T->inside && T->t_enter + T->dwell <= T->t) {
    T->status = 1; T->t_catch = T->t_enter; return tr_finish(T);
  }
  T->min_step = 10.0 * fabs(nextafter(T->t, INFINITY) - T->t);
  T->rejected = 0;
  if (T->h_abs < T->min_step) T->h_abs = T->min_step;
  return tr_prep(T);
}

static int tr_init(traj_t* T, const double* x0, const double* prm, const double* opt,
                   double* out, int* status_out, long long serial, const double* teval,
                   double* smp, double* swl) {
  memset(T, 0, sizeof(*T));
  T->serial = serial;
  ctx_t* c = &T->c;
  c->prm = prm; c->opt = opt; c->swing = (int)opt[OPT_swing]; c->nfev = 0;
  c->inb = opt[OPT_force_bound] < INFINITY || opt[OPT_torque_bound] < INFINITY;
  if (smp) { T->teval = teval; T->smp = smp; T->swl = swl; T->n_eval = (int)opt[OPT_n_eval]; }
  T->x0 = x0; T->out = out; T->status_out = status_out;
  T->method = (int)opt[OPT_method];
  T->hybrid = (int)opt[OPT_hybrid];
  T->catch_on = opt[OPT_catch_level] > 0.0;
  T->tf = opt[OPT_t_final]; T->rtol = opt[OPT_rtol]; T->atol = opt[OPT_atol];
  T->dwell = opt[OPT_dwell];
  T->max_steps = (long long)opt[OPT_max_steps];
  T->max_sw = (int)opt[OPT_max_switches];
  T->ns = T->method == 0 ? 6 : 12;
  T->err_exp = T->method == 0 ? -1.0 / 5.0 : -1.0 / 8.0;
  /* step-size control: beta = 0 is SciPy's (integral) controller; beta > 0 the PI
     controller of Hairer's DOPRI5/DOP853, factor 0.9 err^-(1/(q+1) - 0.75 beta) err_old^beta */
  T->beta = opt[OPT_step_beta];
  T->pi_exp = T->err_exp + 0.75 * T->beta;
  T->en_old = 1e-4;
  T->t_enter = NAN; T->t_catch = NAN; T->t_switch = NAN;
  memcpy(T->y, x0, sizeof(double) * NX);
  T->m.x0 = x0[0]; T->m.y0 = x0[1];
  c->mode = (int)opt[OPT_lqr_only] ? MODE_LQR : MODE_SWING;
  c->psi_ref = prm[PRM_psi_ref] == prm[PRM_psi_ref] ? prm[PRM_psi_ref] : T->y[2];
  const int start_swing = (int)opt[OPT_start_swing];
  if (T->hybrid && c->mode == MODE_SWING && !start_swing
      && ev_value(EV_SWITCH, T->y, c) >= 0.0) {
    c->mode = MODE_LQR; c->psi_ref = T->y[2]; T->t_switch = 0.0; T->n_sw = 1;
    tr_log_switch(T);
  }
  out[OUT_V_ref_start] = catch_value(T->y, c->psi_ref, prm + PRM_P);
  T->mask = ev_mask(c, T->hybrid, T->catch_on);
  ev_values(T->mask, T->y, 0, c, T->gcur);
  T->sw_hold = T->hybrid && start_swing && T->gcur[EV_SWITCH] >= 0.0;
  if (T->smp) tr_sample(T, 0.0, T->y);
  if (T->catch_on && T->gcur[EV_CATCH_IN] >= 0.0) { T->inside = 1; T->t_enter = 0.0; }
  rhs_eval(c, T->y, T->K[0], T->u);
  record(&T->m, T->y, T->u, prm);
  if (T->gcur[EV_DIV] >= 0.0) T->status = 2;
  else if (c->mode == MODE_SWING && T->gcur[EV_SING] >= 0.0) T->status = 3;
  T->h_abs = opt[OPT_first_step] > 0.0 ? opt[OPT_first_step]
      : initial_step(c, T->y, T->K[0], 0.0, T->tf, T->method == 0 ? 4 : 7, T->rtol, T->atol);
  return tr_top(T);
}

/* the arguments of the step-factor powers: pw = base[0]^ex[0] * base[1]^ex[1] */
static void tr_pow_args(const traj_t* T, double en, double* base, double* ex) {
  base[0] = en; ex[0] = T->err_exp; base[1] = 1.0; ex[1] = 0.0;
  if (en < 1.0 && T->beta > 0.0) { ex[0] = T->pi_exp; base[1] = T->en_old; ex[1] = T->beta; }
}

/* after a step attempt (stages in T->K, T->ynew, T->unew; error norm en, the step-factor
   power pw, see tr_pow_args; the catch values at ynew given in have_v, vc, vr as in
   ev_values_with): error control, events */
static int tr_post(traj_t* T, double en, double pw, unsigned have_v, double vc, double vr) {
  ctx_t* c = &T->c;
  if (!(en < 1.0)) {
    T->h_abs *= fmax(0.2, 0.9 * pw);
    T->rejected = 1;
    T->n_rej++;
    return tr_prep(T);
  }
  double factor = en == 0.0 ? 10.0 : fmin(10.0, 0.9 * pw);
  if (T->beta > 0.0) T->en_old = fmax(en, 1e-4);
  if (T->rejected && factor > 1.0) factor = 1.0;
  T->h_abs *= factor;
  T->n_steps++;

  /* ---- events within (t, t_new]: values at the old state are gcur (same mode) ---- */
  const double t = T->t, t_new = T->t_new, h = T->h, dwell = T->dwell;
  double tev[N_EV];
  int active[N_EV], have[N_EV], dense_ready = 0;
  active[EV_DIV] = 1;
  active[EV_SING] = c->mode == MODE_SWING;
  active[EV_SWITCH] = T->hybrid && !T->sw_hold;
  active[EV_CATCH_IN] = T->catch_on && !T->inside;
  active[EV_CATCH_OUT] = T->catch_on && T->inside;
  ev_values_with(T->mask, T->ynew, T->unew, c, T->gnew, have_v, vc, vr);
  if (T->sw_hold && T->gnew[EV_SWITCH] < 0.0) T->sw_hold = 0;
  for (int e = 0; e < N_EV; e++) {
    have[e] = 0;
    if (!active[e]) continue;
    if (T->gnew[e] >= 0.0) {
      if (!dense_ready) {
        tr_dense(T); dense_ready = 1;
      }
      tev[e] = locate(e, &T->dn, c, t, t_new, T->gcur[e], T->gnew[e]);
      have[e] = 1;
    }
  }
  /* the earliest truncating event */
  int trunc = -1; double t_tr = INFINITY;
  const int order[3] = {EV_DIV, EV_SING, EV_SWITCH};
  for (int q = 0; q < 3; q++) {
    int e = order[q];
    if (have[e] && tev[e] < t_tr) { t_tr = tev[e]; trunc = e; }
  }
  /* catch exit / entry before the truncation; confirmation */
  double t_conf = INFINITY;
  if (have[EV_CATCH_OUT]) {
    if (T->inside && T->t_enter + dwell <= tev[EV_CATCH_OUT]) t_conf = T->t_enter + dwell;
    else if (tev[EV_CATCH_OUT] <= t_tr) { T->inside = 0; T->t_enter = NAN; }
  } else if (have[EV_CATCH_IN] && tev[EV_CATCH_IN] <= t_tr) {
    T->inside = 1; T->t_enter = tev[EV_CATCH_IN];
  }
  if (T->catch_on && T->inside && t_conf == INFINITY && T->t_enter + dwell <= t_new)
    t_conf = T->t_enter + dwell;
  if (t_conf < INFINITY && t_conf <= t_tr) {
    if (t_conf < t) t_conf = t;
    if (!dense_ready) {
      tr_dense(T); dense_ready = 1;
    }
    T->t_catch = T->t_enter; T->t = t_conf; dense_eval(&T->dn, T->t, T->y);
    if (T->smp) tr_sample(T, T->t, T->y);
    rhs_eval(c, T->y, T->K[0], T->u); record(&T->m, T->y, T->u, c->prm);
    T->status = 1;
    return tr_finish(T);
  }
  if (trunc >= 0) {
    T->t = t_tr;
    dense_eval(&T->dn, T->t, T->y);
    if (T->smp) tr_sample(T, T->t, T->y);
    if (trunc == EV_DIV || trunc == EV_SING) {
      T->status = trunc == EV_DIV ? 2 : 3;
      rhs_eval(c, T->y, T->K[0], T->u); record(&T->m, T->y, T->u, c->prm);
      return tr_finish(T);
    }
    /* switch */
    T->n_sw++;
    if (c->mode == MODE_SWING) {
      c->mode = MODE_LQR; c->psi_ref = T->y[2];
      if (!(T->t_switch == T->t_switch)) T->t_switch = T->t;
    } else {
      c->mode = MODE_SWING;
    }
    tr_log_switch(T);
    rhs_eval(c, T->y, T->K[0], T->u);
    record(&T->m, T->y, T->u, c->prm);
    if (T->n_sw > T->max_sw) { T->status = 6; return tr_finish(T); }
    T->mask = ev_mask(c, T->hybrid, T->catch_on);
    ev_values(T->mask, T->y, T->u, c, T->gcur);  /* new mode: event values at the switch */
    /* a start inside the heading singularity after switching back */
    if (c->mode == MODE_SWING && T->gcur[EV_SING] >= 0.0) { T->status = 3; return tr_finish(T); }
    return tr_top(T);
  }
  if (T->smp) {
    if (!dense_ready && tr_needs_dense(T, t_new)) {
      tr_dense(T); dense_ready = 1;
    }
    tr_sample(T, t_new, T->ynew);
  }
  T->t = t_new;
  memcpy(T->y, T->ynew, sizeof(double) * NX);
  memcpy(T->K[0], T->K[T->ns], sizeof(double) * NX);
  memcpy(T->gcur, T->gnew, sizeof(double) * N_EV);
  record(&T->m, T->y, T->unew, c->prm);
  return tr_top(T);
}

/* ---- the lanes: stage evaluations of up to WMR_W trajectories at once ---- */
typedef struct {
  /* the inputs of the closed loops, with P after them for the last-stage functions
     (vec_*_c: the catch values at the same state; the lane functions read the state from
     the caller's rows, its rows here are unused but by wmr_rhs_bench_lanes); their outputs
     in mixed modes */
  vd in_sw[VIN_SWC], in_lqr[VIN_LQRC], out[VOUT_LQRC];
  /* the step attempt in lane form (row i: component i of each lane): y, h and K[0] gathered
     from the trajectories, the stages K[1..ns], ynew and unew computed here; K[ns], ynew and
     unew given back to the trajectories at the end of the step, the inner stages read from
     here for a continuous extension (lanes_give, tr_dense) */
  vd y[NX], ynew[NX], unew[2], h, K[13][NX];
  /* catch_vals: the batch's events need catch values (hybrid, a catch set or the LQR), then
     the last stage gives V_c (cv[0]) and, in the LQR, V(x; psi_ref) (cv[1]) at ynew */
  int catch_vals;
  vd cv[2];
  /* whose parameters each lane's input rows hold (serial; -1 none) and, for the LQR, the
     psi_ref packed: they are written again only when these change */
  long long sw_id[WMR_W], lqr_id[WMR_W];
  double lqr_psi[WMR_W];
  /* the step's lanes (lanes_pack): in the LQR, any in swing-up / in the LQR, the swing-up
     law; in mixed modes the lane whose row of the other function each lane repeats */
  int lqr[WMR_W], any_sw, any_lqr, swing, donor[WMR_W];
} lanes_t;

static void lanes_init(lanes_t* V) {
  memset(V, 0, sizeof(*V));
  for (int l = 0; l < WMR_W; l++) {
    V->sw_id[l] = -1; V->lqr_id[l] = -1;
  }
}

static int lanes_first(const int* act) {
  for (int l = 0; l < WMR_W; l++) if (act[l]) return l;
  return -1;
}

/* before the stages of a step: each lane's parameter rows of the function of its mode
   (idle lanes: those of an active one); in mixed modes also the other function's rows of
   each lane, a valid row of a lane in that mode (its donor; results dropped) */
static void lanes_pack(traj_t* const* L, const int* act, lanes_t* V) {
  int any_sw = 0, any_lqr = 0;
  const int first = lanes_first(act);
  V->swing = L[first]->c.swing;
  for (int l = 0; l < WMR_W; l++) {
    int src = act[l] ? l : first;  /* idle lanes repeat an active one (results dropped) */
    const traj_t* T = L[src];
    const double* prm = T->c.prm;
    V->lqr[l] = T->c.mode == MODE_LQR;
    if (T->c.mode == MODE_LQR) {
      if (act[l]) any_lqr = 1;
      if (V->lqr_id[l] != T->serial || !(V->lqr_psi[l] == T->c.psi_ref)) {
        V->in_lqr[VIN_LQR_psi_ref][l] = T->c.psi_ref;
        for (int i = 0; i < 12; i++) V->in_lqr[VIN_LQR_K + i][l] = prm[PRM_K + i];
        for (int i = 0; i < 5; i++) V->in_lqr[VIN_LQR_p + i][l] = prm[PRM_p + i];
        if (V->catch_vals)
          for (int i = 0; i < 36; i++) V->in_lqr[VIN_LQRC_P + i][l] = prm[PRM_P + i];
        V->lqr_id[l] = T->serial; V->lqr_psi[l] = T->c.psi_ref;
      }
    } else {
      if (act[l]) any_sw = 1;
      if (V->sw_id[l] != T->serial) {
        for (int i = 0; i < 5; i++) V->in_sw[VIN_SW_p + i][l] = prm[PRM_p + i];
        for (int i = 0; i < 5; i++) V->in_sw[VIN_SW_k + i][l] = prm[PRM_k + i];
        V->in_sw[VIN_SW_e_ref][l] = prm[PRM_e_ref];
        if (V->catch_vals)
          for (int i = 0; i < 36; i++) V->in_sw[VIN_SWC_P + i][l] = prm[PRM_P + i];
        V->sw_id[l] = T->serial;
      }
    }
  }
  V->any_sw = any_sw; V->any_lqr = any_lqr;
  if (!(any_sw && any_lqr)) return;
  int d_sw = -1, d_lqr = -1;
  for (int q = WMR_W - 1; q >= 0; q--)
    if (act[q]) { if (V->lqr[q]) d_lqr = q; else d_sw = q; }
  for (int l = 0; l < WMR_W; l++) {
    const int d = V->lqr[l] ? d_sw : d_lqr;
    V->donor[l] = d;
    if (V->lqr[l]) {
      for (int i = 0; i < VIN_SWC; i++) V->in_sw[i][l] = V->in_sw[i][d];
      V->sw_id[l] = V->sw_id[d];
    } else {
      for (int i = 0; i < VIN_LQRC; i++) V->in_lqr[i][l] = V->in_lqr[i][d];
      V->lqr_id[l] = V->lqr_id[d]; V->lqr_psi[l] = V->lqr_psi[d];
    }
  }
}

/* the closed-loop RHS at the lane states ys (idle lanes: the values of an active one) of
   the active lanes, parameters packed by lanes_pack: the derivatives into kd, the inputs
   into ud (0: not wanted), the catch values into cv as V->cv (0: not wanted; else by the
   last-stage functions, P packed).  In one mode the lane function reads ys and writes kd,
   ud, cv itself (no copies in and out; the state rows of V->in_* unused); in mixed modes
   each function reads a copy of ys with the other mode's lanes replaced by their donor's
   state, writes V->out, and each lane takes its own function's rows from there */
static void lanes_rhs(const int* act, const vd* ys, vd* kd, vd* ud, vd* cv, lanes_t* V) {
  const int mixed = V->any_sw && V->any_lqr;
  for (int pass = 0; pass < 2; pass++) {
    int mode = pass == 0 ? MODE_SWING : MODE_LQR;
    if (mode == MODE_SWING && !V->any_sw) continue;
    if (mode == MODE_LQR && !V->any_lqr) continue;
    vd xs[NX];
    const vd* x = ys;
    vd *o0 = kd, *o1 = ud ? ud : V->out + NX, *o2 = cv ? cv : V->out + VOUT_V_c;
    if (mixed) {
      for (int i = 0; i < NX; i++) xs[i] = ys[i];
      for (int l = 0; l < WMR_W; l++)
        if (V->lqr[l] != (mode == MODE_LQR))
          for (int i = 0; i < NX; i++) xs[i][l] = ys[i][V->donor[l]];
      x = xs; o0 = V->out; o1 = V->out + NX; o2 = V->out + VOUT_V_c;
    }
    if (mode == MODE_LQR) (cv ? vec_lqr_rhs_c : vec_lqr_rhs)(x, V->in_lqr, o0, o1, o2);
    else if (V->swing == 0) (cv ? vec_sw_printed_c : vec_sw_printed)(x, V->in_sw, o0, o1, o2);
    else (cv ? vec_sw_corrected_c : vec_sw_corrected)(x, V->in_sw, o0, o1, o2);
    if (mixed) {
      const int nv = !cv ? 0 : mode == MODE_LQR ? 2 : 1;  /* V_c; in the LQR also V */
      for (int l = 0; l < WMR_W; l++) {
        if (!act[l] || V->lqr[l] != (mode == MODE_LQR)) continue;
        for (int i = 0; i < NX; i++) kd[i][l] = V->out[i][l];
        if (ud) { ud[0][l] = V->out[NX][l]; ud[1][l] = V->out[NX + 1][l]; }
        for (int j = 0; j < nv; j++) cv[j][l] = V->out[VOUT_V_c + j][l];
      }
    }
  }
}

/* one step attempt of every active lane (SciPy's rk_step, stages across lanes, in lane
   form: V->y, V->h, V->K[0] in, V->K[1..ns], V->ynew, V->unew and, with V->catch_vals, the
   catch values at ynew V->cv out); inlined with constant ns, lda (the stage sums unroll) */
static inline __attribute__((always_inline)) void lanes_step_m(
    traj_t* const* L, const int* act, const int ns, const int lda, const double* A,
    const double* B, lanes_t* V) {
  const int first = lanes_first(act);
  for (int l = 0; l < WMR_W; l++) {  /* idle lanes repeat an active one (results dropped) */
    const traj_t* T = L[act[l] ? l : first];
    V->h[l] = T->h;
    for (int i = 0; i < NX; i++) { V->y[i][l] = T->y[i]; V->K[0][i][l] = T->K[0][i]; }
  }
  lanes_pack(L, act, V);
  vd ys[NX];
  for (int s = 1; s <= ns; s++) {
    /* the stage sums, j outer and the state inner, each lane and component summing its
       stages in order (the bits of one trajectory at a time) */
    vd acc[NX];
    for (int i = 0; i < NX; i++) acc[i] = vbcast(0.0);
    const int nj = s < ns ? s : ns;
    const double* w = s < ns ? A + s * lda : B;
    for (int j = 0; j < nj; j++)
      for (int i = 0; i < NX; i++) acc[i] += V->K[j][i] * w[j];
    if (s < ns) {
      for (int i = 0; i < NX; i++) ys[i] = V->y[i] + acc[i] * V->h;
      lanes_rhs(act, ys, V->K[s], 0, 0, V);
    } else {
      for (int i = 0; i < NX; i++) V->ynew[i] = V->y[i] + V->h * acc[i];
      lanes_rhs(act, V->ynew, V->K[s], V->unew, V->catch_vals ? V->cv : 0, V);
    }
  }
  for (int l = 0; l < WMR_W; l++) if (act[l]) L[l]->c.nfev += ns;
}

static void lanes_step(traj_t* const* L, const int* act, int method, lanes_t* V) {
  if (method == 0) lanes_step_m(L, act, 6, 7, RK5_A, RK5_B, V);
  else lanes_step_m(L, act, 12, 16, D8_A, D8_B, V);
}

/* the step attempt back to the active lanes' trajectories: T->K[ns], T->ynew, T->unew (what
   tr_post reads), the inner stages by reference (T->lk, T->lane: for tr_dense, while V holds
   this step) */
static void lanes_give(traj_t* const* L, const int* act, int ns, const lanes_t* V) {
  for (int l = 0; l < WMR_W; l++) {
    if (!act[l]) continue;
    traj_t* T = L[l];
    for (int i = 0; i < NX; i++) T->K[ns][i] = V->K[ns][i][l];
    T->lk = (const vd (*)[NX])V->K; T->lane = l;
    for (int i = 0; i < NX; i++) T->ynew[i] = V->ynew[i][l];
    T->unew[0] = V->unew[0][l]; T->unew[1] = V->unew[1][l];
  }
}

/* the catch values the events need at ynew of the lanes that accepted their step (given
   by the last stage, V->cv): have[l] bit 0 V_c -> vc[l], bit 1 V(x; psi_ref) -> vr[l]
   (none without V->catch_vals: then no event needs them) */
static void lanes_catch_values(traj_t* const* L, const int* act, const double* en,
                               const lanes_t* V, unsigned* have, double* vc, double* vr) {
  for (int l = 0; l < WMR_W; l++) {
    have[l] = V->catch_vals && act[l] && en[l] < 1.0 ? ev_needs(L[l]->mask, &L[l]->c) : 0u;
    if (have[l] & 1u) vc[l] = V->cv[0][l];
    if (have[l] & 2u) vr[l] = V->cv[1][l];
  }
}

/* the error norms of the active lanes -- SciPy's RK45 norm rms(h (K^T E) / scale) and its
   DOP853 norm from the 5th- and 3rd-order estimates, scale = atol + max(|y|, |ynew|) rtol --
   computed across the lanes, each lane in SciPy's order of operations (so bit for bit what
   one trajectory at a time gives), and their step-factor powers (one vector pow); idle
   lanes repeat an active one (results dropped) */
static void lanes_error(traj_t* const* L, const int* act, const lanes_t* V, double* en,
                        double* pw) {
  const int first = lanes_first(act);
  const traj_t* S[WMR_W];
  const vd hv = V->h;
  vd at, rt;
  for (int l = 0; l < WMR_W; l++) {
    S[l] = L[act[l] ? l : first];
    at[l] = S[l]->atol; rt[l] = S[l]->rtol;
  }
  vd sc[NX];
  for (int i = 0; i < NX; i++) {
    vd m;
    for (int l = 0; l < WMR_W; l++) {
      double a = fabs(V->y[i][l]), b = fabs(V->ynew[i][l]);
      m[l] = a > b ? a : b;
    }
    sc[i] = at + m * rt;
  }
  if (S[0]->method == 0) {
    vd s2 = vbcast(0.0);
    for (int i = 0; i < NX; i++) {
      vd acc = vbcast(0.0);
      for (int j = 0; j < 7; j++) acc += V->K[j][i] * RK5_E[j];
      vd e = acc * hv / sc[i];
      s2 += e * e;
    }
    for (int l = 0; l < WMR_W; l++) en[l] = sqrt(s2[l] / NX);
  } else {
    vd e5 = vbcast(0.0), e3 = vbcast(0.0);
    for (int i = 0; i < NX; i++) {
      vd a5 = vbcast(0.0), a3 = vbcast(0.0);
      for (int j = 0; j < 13; j++) { a5 += V->K[j][i] * D8_E5[j]; a3 += V->K[j][i] * D8_E3[j]; }
      a5 = a5 / sc[i]; a3 = a3 / sc[i];
      e5 += a5 * a5; e3 += a3 * a3;
    }
    for (int l = 0; l < WMR_W; l++)
      en[l] = (e5[l] == 0.0 && e3[l] == 0.0) ? 0.0
              : fabs(hv[l]) * e5[l] / sqrt((e5[l] + 0.01 * e3[l]) * NX);
  }
  vd b0 = vbcast(1.0), e0 = vbcast(0.0), b1 = vbcast(1.0), e1 = vbcast(0.0);
  int pi_any = 0;
  for (int l = 0; l < WMR_W; l++) {
    if (!act[l]) continue;
    double base[2], ex[2];
    tr_pow_args(L[l], en[l], base, ex);
    b0[l] = base[0]; e0[l] = ex[0]; b1[l] = base[1]; e1[l] = ex[1];
    pi_any |= ex[1] != 0.0;
  }
  /* the PI factor err_old^beta only where a lane has one (else x^0 = 1 exactly) */
  vd p = pi_any ? V_POW(b0, e0) * V_POW(b1, e1) : V_POW(b0, e0);
  for (int l = 0; l < WMR_W; l++) pw[l] = p[l];
}

/* ---- exported entry points ---- */
/* trajectories in flight in a hybrid batch: more than the lanes, so that each step can fill
   the lanes with trajectories in one mode (a lane group in mixed modes evaluates both
   right-hand sides); a batch in one mode keeps WMR_W */
#ifndef WMR_POOL
#define WMR_POOL (8 * WMR_W)
#endif
#if WMR_POOL > 64
#error "WMR_POOL: at most 64 trajectories in flight (bit masks of 64 bits)"
#endif

/* the trajectories of the next step: up to WMR_W of the live ones (bit s of live; of
   those in the LQR: lqr), those in the mode most of them are in first, then the others,
   each in the order of s; returns how many (slot[0..k)) */
static inline int pick_lanes(unsigned long long live, unsigned long long lqr, int* slot) {
  const unsigned long long in_lqr = live & lqr, in_sw = live & ~lqr;
  const int want_lqr = __builtin_popcountll(in_lqr) > __builtin_popcountll(in_sw);
  unsigned long long f = want_lqr ? in_lqr : in_sw, g = want_lqr ? in_sw : in_lqr;
  int k = 0;
  for (; f && k < WMR_W; f &= f - 1) slot[k++] = __builtin_ctzll(f);
  for (; g && k < WMR_W; g &= g - 1) slot[k++] = __builtin_ctzll(g);
  return k;
}

/* the batch loop; teval, smp, swl: grid and buffers of a sampled run (smp == 0: none).
   Each step takes up to WMR_W of the trajectories in flight into the lanes: those in the
   mode most of them are in first, then the others.  A trajectory's arithmetic does not
   depend on its lane or on which trajectories share its step, so the results are those of
   one trajectory at a time, in any grouping. */
static int batch_run(long long n, const double* x0, const double* prm, const double* opt,
                     double* out, int* status, const double* teval, double* smp,
                     double* swl) {
  traj_t* T = (traj_t*)malloc(sizeof(traj_t) * WMR_POOL);
  lanes_t lanes;  /* on the stack: vector alignment */
  lanes_t* V = &lanes;
  double en[WMR_W], pw[WMR_W], vc[WMR_W], vr[WMR_W];
  unsigned have[WMR_W];
  if (!T) return -1;
  lanes_init(V);
  V->catch_vals = (int)opt[OPT_hybrid] || opt[OPT_catch_level] > 0.0 || (int)opt[OPT_lqr_only];
  traj_t* L[WMR_W];
  int act[WMR_W], slot[WMR_W];
  /* the trajectories in flight and those of them in the LQR, as bit masks over the pool
     (beside them: not a cache line of each 2 kB traj_t read per step) */
  unsigned long long live = 0, lqr = 0;
  long long next = 0;
  const int method = (int)opt[OPT_method];
  const long long n_smp = (long long)opt[OPT_n_eval] * NSMP;
  const long long n_swl = ((long long)opt[OPT_max_switches] + 1) * NSWL;
  /* one mode only without a catch: then the lanes' own trajectories are all there is */
  const int pool = (int)opt[OPT_hybrid] ? WMR_POOL : WMR_W;
  const unsigned long long all = pool == 64 ? ~0ull : (1ull << pool) - 1;
  for (;;) {
    for (unsigned long long f = all & ~live; f && next < n; f &= f - 1) {
      const int s = __builtin_ctzll(f);
      while (next < n) {
        const int ok = tr_init(T + s, x0 + next * NX, prm + next * NPAR, opt, out + next * NOUT,
                               status + next, next, teval,
                               smp ? smp + next * n_smp : 0, smp ? swl + next * n_swl : 0)
                       == TR_STEP;
        next++;
        if (ok) {
          live |= 1ull << s;
          if (T[s].c.mode == MODE_LQR) lqr |= 1ull << s; else lqr &= ~(1ull << s);
          break;
        }
      }
    }
    const int k = pick_lanes(live, lqr, slot);
    if (k == 0) break;
    for (int l = 0; l < WMR_W; l++) { act[l] = l < k; L[l] = T + slot[l < k ? l : 0]; }
    lanes_step(L, act, method, V);
    lanes_error(L, act, V, en, pw);
    lanes_catch_values(L, act, en, V, have, vc, vr);
    lanes_give(L, act, method == 0 ? 6 : 12, V);
    for (int l = 0; l < k; l++) {
      const unsigned long long b = 1ull << slot[l];
      if (tr_post(L[l], en[l], pw[l], have[l], vc[l], vr[l]) != TR_STEP) live &= ~b;
      if (L[l]->c.mode == MODE_LQR) lqr |= b; else lqr &= ~b;
    }
  }
  free(T);
  return 0;
}

int wmr_batch_run(long long n, const double* x0, const double* prm, const double* opt,
                  double* out, int* status) {
  return batch_run(n, x0, prm, opt, out, status, 0, 0, 0);
}

/* a sampled run: teval (opt[n_eval] points, sorted, in [0, t_final]); smp
   (n x n_eval x NSMP) and swl (n x (max_switches + 1) x NSWL) receive the samples and the
   switch logs (rows past out[n_samples] / n_switches are left as they were) */
int wmr_batch_run_sampled(long long n, const double* x0, const double* prm, const double* opt,
                          double* out, int* status, const double* teval, double* smp,
                          double* swl) {
  return batch_run(n, x0, prm, opt, out, status, teval, smp, swl);
}

/* closed-loop RHS at one state, for checks: mode 0 swing (law from opt), 1 LQR */
int wmr_rhs(const double* x, const double* prm, const double* opt, int mode, double psi_ref,
            double* xd, double* u) {
  ctx_t c;
  c.prm = prm; c.opt = opt; c.swing = (int)opt[OPT_swing]; c.mode = mode; c.psi_ref = psi_ref;
  c.nfev = 0;
  rhs_eval(&c, x, xd, u);
  return 0;
}

double wmr_catch_value(const double* x, double psi_ref, const double* P) {
  return catch_value(x, psi_ref, P);
}

/* cost of the compiled RHS: reps evaluations at states x + tiny drifts; returns a checksum */
double wmr_rhs_bench(long long reps, const double* x, const double* prm, const double* opt,
                     int mode) {
  ctx_t c;
  double y[NX], xd[NX], sum = 0.0;
  c.prm = prm; c.opt = opt; c.swing = (int)opt[OPT_swing]; c.mode = mode; c.psi_ref = x[2];
  c.nfev = 0;
  memcpy(y, x, sizeof(double) * NX);
  for (long long r = 0; r < reps; r++) {
    rhs_eval(&c, y, xd, 0);
    for (int i = 0; i < NX; i++) { sum += xd[i]; y[i] += 1e-12 * xd[i]; }
  }
  return sum;
}

/* cost of the compiled RHS over m distinct states X (m x NX, cycled reps times in order):
   the libm branches see varied arguments, as along trajectories; returns a checksum */
double wmr_rhs_bench_states(long long reps, long long m, const double* X, const double* prm,
                            const double* opt, int mode) {
  ctx_t c;
  double xd[NX], sum = 0.0;
  c.prm = prm; c.opt = opt; c.swing = (int)opt[OPT_swing]; c.mode = mode; c.psi_ref = 0.0;
  c.nfev = 0;
  for (long long r = 0; r < reps; r++)
    for (long long k = 0; k < m; k++) {
      rhs_eval(&c, X + k * NX, xd, 0);
      sum += xd[4];
    }
  return sum;
}

/* cost of the lane RHS (swing-up law of opt) over m states X (m x NX, m a multiple of
   WMR_W), packing of the states and parameters included; returns a checksum */
double wmr_rhs_bench_lanes(long long reps, long long m, const double* X, const double* prm,
                           const double* opt) {
  lanes_t V;
  double sum = 0.0;
  const int swing = (int)opt[OPT_swing];
  for (int i = 0; i < VIN_SW; i++) for (int l = 0; l < WMR_W; l++) V.in_sw[i][l] = 0.0;
  for (long long r = 0; r < reps; r++)
    for (long long g = 0; g + WMR_W <= m; g += WMR_W) {
      for (int l = 0; l < WMR_W; l++) {
        const double* y = X + (g + l) * NX;
        for (int i = 0; i < NX; i++) V.in_sw[VIN_SW_x + i][l] = y[i];
        for (int i = 0; i < 5; i++) V.in_sw[VIN_SW_p + i][l] = prm[PRM_p + i];
        for (int i = 0; i < 5; i++) V.in_sw[VIN_SW_k + i][l] = prm[PRM_k + i];
        V.in_sw[VIN_SW_e_ref][l] = prm[PRM_e_ref];
      }
      vd* o = V.out;
      if (swing == 0) vec_sw_printed(V.in_sw + VIN_SW_x, V.in_sw, o, o + NX, o + VOUT_V_c);
      else vec_sw_corrected(V.in_sw + VIN_SW_x, V.in_sw, o, o + NX, o + VOUT_V_c);
      sum += V.out[4][0];
    }
  return sum;
}

/* the lane RHS at WMR_W states x (WMR_W x NX), for checks: mode 0 swing (law from opt),
   1 LQR with psi_ref; xd (WMR_W x NX), u (WMR_W x 2) */
int wmr_rhs_lanes(const double* x, const double* prm, const double* opt, int mode,
                  double psi_ref, double* xd, double* u) {
  traj_t* T = (traj_t*)malloc(sizeof(traj_t) * WMR_W);
  lanes_t V;
  traj_t* L[WMR_W];
  int act[WMR_W];
  vd ys[NX], kd[NX], ud[2];
  if (!T) return -1;
  lanes_init(&V);
  for (int l = 0; l < WMR_W; l++) {
    memset(T + l, 0, sizeof(traj_t));
    T[l].c.prm = prm; T[l].c.opt = opt; T[l].c.swing = (int)opt[OPT_swing];
    T[l].c.mode = mode; T[l].c.psi_ref = psi_ref;
    T[l].serial = l;
    L[l] = T + l; act[l] = 1;
    for (int i = 0; i < NX; i++) ys[i][l] = x[l * NX + i];
  }
  lanes_pack(L, act, &V);
  lanes_rhs(act, ys, kd, ud, 0, &V);
  for (int l = 0; l < WMR_W; l++) {
    for (int i = 0; i < NX; i++) xd[l * NX + i] = kd[i][l];
    u[2 * l] = ud[0][l]; u[2 * l + 1] = ud[1][l];
  }
  free(T);
  return 0;
}
