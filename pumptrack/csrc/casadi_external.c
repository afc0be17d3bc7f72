/* CasADi external-function interface (casadi.external(name, library)) to the model.
 *
 * Five functions, each with the derivatives IPOPT's exact Hessian needs, all computed here:
 *   pt_ode(x[4], u, c)         -> y[4]  continuous dynamics x' = f(x, u; p) (h in c is unused)
 *   pt_rk4(x[4], u, c)         -> y[4]  one RK4 step of the step h in c
 *   pt_path(x[4], u, c)        -> y[4 PT_N_PATH]  the path-constraint quantities (N, T, S,
 *                                 P_link) at the four stages of the RK4 step (pt_rk4_path)
 *   pt_rk4_dt(x[4], u, dt, c)  -> y[4]  one RK4 step of size dt, differentiated in dt too
 *   pt_path_dt(x[4], u, dt, c) -> y[4 PT_N_PATH]  the same quantities on a step of size dt
 *                                 (the _dt pair: free-time problems; h in c is unused)
 * with c = (p, h, geometry id) as laid out in generated/pumptrack_layout.h.
 * Each comes in five levels, CasADi's naming:
 *   F            the function
 *   jac_F        its Jacobian          (used for the constraint Jacobian)
 *   jac_jac_F    the Jacobian of jac_F
 *   adj1_F       reverse mode, J^T adj_y (used for the gradient of the Lagrangian)
 *   jac_adj1_F   the Jacobian of adj1_F: sum_i adj_y[i] d2y_i/dz2 and J^T (the Hessian)
 * A Jacobian level takes (inputs..., nominal outputs...) and returns one block per (output,
 * input) pair, output-major, block (o, i) of shape numel(o) x numel(i), dense column-major.
 * Blocks with respect to nominal outputs and the constant input are structurally empty.
 *
 * The last input c (parameters, step) is constant data: <name>_diff_in says it is not
 * differentiable. pumptrack feeds it numeric constants (pumptrack/casadi_model.py).
 */
#include <stdio.h>
#include <string.h>

#include "casadi_blocks.h"
#include "dynamics.h"
#include "geometry.h"
#include "pumptrack_layout.h"
#include "pumptrack_model.h"

typedef long long int casadi_int;
typedef double casadi_real;

#define NX PT_NX
#define NZ PT_NZ
#define ND PT_NZ_DT
#define MAX_IN 10  /* jac_adj1 of pt_rk4_dt: 4 inputs, out_y, adj_y, 4 nominal outputs */
#define MAX_OUT 24 /* its blocks: 4 outputs x 6 inputs */
#define MAX_C PT_N_C_STEP
#define N_PATH_STEP (4 * PT_N_PATH) /* path quantities at the four stages of a step */
#define MAX_NY (NX > N_PATH_STEP ? NX : N_PATH_STEP)
/* Most columns of a block: a Jacobian block's columns are an input's entries, and the widest
 * input (jac_y_c of the jac_jac level) has MAX_NY x MAX_C of them. */
#define MAX_COLS (MAX_NY * MAX_C)
#define EXPORT __attribute__((visibility("default")))

/* ------------------------------------------------------------------ the numerics */

/* y = F(z, c) and, by order, J = dy/dz (ny x nd row-major), H = d2y/dz2 (ny x nd x nd). */
typedef void (*pt_eval_fn)(int order, const double *z, const double *c, double *y, double *J,
                           double *H);

static void ode_eval(int order, const double *z, const double *c, double *y, double *J,
                     double *H)
{
    double o[PT_N_OUT_rhs_jac > PT_N_OUT_sdd_hess ? PT_N_OUT_rhs_jac : PT_N_OUT_sdd_hess];
    double g[PT_N_JET] = {0};
    const int id = (int)c[PT_C_GEOMETRY];
    const pt_dynamics *dyn = pt_dynamics_for(c);
    if (order == 0) {
        pt_geometry_jet(id, dyn->order_rhs, z[0], g);
        dyn->rhs(z, g, c, o);
        memcpy(y, o + PT_OFF_rhs_f, NX * sizeof(double));
        return;
    }
    pt_geometry_jet(id, order == 1 ? dyn->order_rhs_jac : dyn->order_sdd_hess, z[0], g);
    dyn->rhs_jac(z, g, c, o);
    memcpy(y, o + PT_OFF_rhs_jac_f, NX * sizeof(double));
    memcpy(J, o + PT_OFF_rhs_jac_df_dz, NX * NZ * sizeof(double));
    if (order < 2) return;
    dyn->sdd_hess(z, g, c, o); /* only row PT_ROW_ACC (s'') of f is nonlinear */
    memset(H, 0, NX * NZ * NZ * sizeof(double));
    double *Hacc = H + NZ * NZ * PT_ROW_ACC;
    for (int i = 0, n = 0; i < NZ; ++i)
        for (int j = 0; j <= i; ++j, ++n)
            Hacc[NZ * i + j] = Hacc[NZ * j + i] = o[PT_OFF_sdd_hess_hess_tril + n];
}

static void rk4_eval(int order, const double *z, const double *c, double *y, double *J,
                     double *H)
{
    pt_rk4_step(order, z, z[NX], (int)c[PT_C_GEOMETRY], c, c[PT_C_H], y, J, H);
}

/* The path quantities at the four stages of an RK4 step (pt_rk4_path). */
static void path_eval(int order, const double *z, const double *c, double *y, double *J,
                      double *H)
{
    pt_rk4_path(order, z, z[NX], (int)c[PT_C_GEOMETRY], c, c[PT_C_H], y, J, H);
}

static void rk4_dt_eval(int order, const double *z, const double *c, double *y, double *J,
                        double *H)
{
    pt_rk4_step_dt(order, z, z[NX], (int)c[PT_C_GEOMETRY], c, z[NX + 1], y, J, H);
}

static void path_dt_eval(int order, const double *z, const double *c, double *y, double *J,
                         double *H)
{
    pt_rk4_path_dt(order, z, z[NX], (int)c[PT_C_GEOMETRY], c, z[NX + 1], y, J, H);
}

/* ------------------------------------------------------------------ the signatures */

typedef struct {
    char name[32];
    int nrow, ncol;
    int dense; /* 0: structurally empty */
    int diff;  /* differentiable input (x, u, dt, adjoint seed) */
    casadi_int sp[2 + MAX_COLS + 1];
} pt_block;

typedef struct {
    int n_in, n_out;
    pt_block in[MAX_IN], out[MAX_OUT];
} pt_level;

enum { F_LEVEL, JAC, JAC_JAC, ADJ1, JAC_ADJ1, N_LEVELS };

typedef struct {
    pt_eval_fn eval;
    const pt_signature *sig;
    int ny; /* entries of the output y */
    const char *names[PT_MAX_PARTS]; /* of the differentiated inputs */
    int n_c;
    const char *name_c;
    int ready;
    pt_level level[N_LEVELS];
} pt_cfun;

static pt_block block(const char *name, int nrow, int ncol, int dense, int diff)
{
    pt_block b;
    memset(&b, 0, sizeof b);
    snprintf(b.name, sizeof b.name, "%s", name);
    b.nrow = nrow, b.ncol = ncol, b.dense = dense, b.diff = diff;
    b.sp[0] = nrow, b.sp[1] = ncol;
    if (dense) b.sp[2] = 1; /* CasADi's dense shortcut; else ncol + 1 zero offsets */
    return b;
}

/* The Jacobian of level src: inputs (src inputs, nominal outputs), one block per pair. */
static void jacobian_level(const pt_level *src, pt_level *dst)
{
    char name[40];
    dst->n_in = src->n_in + src->n_out;
    dst->n_out = src->n_out * src->n_in;
    memcpy(dst->in, src->in, (size_t)src->n_in * sizeof(pt_block));
    for (int o = 0; o < src->n_out; ++o) {
        const pt_block *ob = &src->out[o];
        snprintf(name, sizeof name, "out_%s", ob->name);
        dst->in[src->n_in + o] = block(name, ob->nrow, ob->ncol, 0, 0);
        for (int i = 0; i < src->n_in; ++i) {
            const pt_block *ib = &src->in[i];
            snprintf(name, sizeof name, "jac_%s_%s", ob->name, ib->name);
            dst->out[o * src->n_in + i] = block(name, ob->nrow * ob->ncol, ib->nrow * ib->ncol,
                                                ob->dense && ib->diff, 0);
        }
    }
}

static pt_cfun *ready(pt_cfun *f)
{
    if (f->ready) return f;
    pt_level *L = f->level;
    const int n = f->sig->n;
    char name[40];
    L[F_LEVEL].n_in = n + 1, L[F_LEVEL].n_out = 1;
    for (int g = 0; g < n; ++g) L[F_LEVEL].in[g] = block(f->names[g], f->sig->size[g], 1, 1, 1);
    L[F_LEVEL].in[n] = block(f->name_c, f->n_c, 1, 1, 0);
    L[F_LEVEL].out[0] = block("y", f->ny, 1, 1, 0);
    jacobian_level(&L[F_LEVEL], &L[JAC]);
    jacobian_level(&L[JAC], &L[JAC_JAC]);
    L[ADJ1].n_in = n + 3, L[ADJ1].n_out = n + 1;
    memcpy(L[ADJ1].in, L[F_LEVEL].in, (size_t)(n + 1) * sizeof(pt_block));
    L[ADJ1].in[n + 1] = block("out_y", f->ny, 1, 0, 0);
    L[ADJ1].in[n + 2] = block("adj_y", f->ny, 1, 1, 1);
    for (int g = 0; g < n; ++g) {
        snprintf(name, sizeof name, "adj_%s", f->names[g]);
        L[ADJ1].out[g] = block(name, f->sig->size[g], 1, 1, 0);
    }
    snprintf(name, sizeof name, "adj_%s", f->name_c);
    L[ADJ1].out[n] = block(name, f->n_c, 1, 0, 0);
    jacobian_level(&L[ADJ1], &L[JAC_ADJ1]);
    f->ready = 1;
    return f;
}

#define STEP_PARTS {"x", "u"}
#define STEP_DT_PARTS {"x", "u", "dt"}
static pt_cfun ODE = {ode_eval, &PT_SIG_STEP, NX, STEP_PARTS, PT_N_C_STEP, "c", 0, {{0}}};
static pt_cfun RK4 = {rk4_eval, &PT_SIG_STEP, NX, STEP_PARTS, PT_N_C_STEP, "c", 0, {{0}}};
static pt_cfun PATH = {path_eval, &PT_SIG_STEP, N_PATH_STEP, STEP_PARTS, PT_N_C_STEP, "c", 0,
                       {{0}}};
static pt_cfun RK4_DT = {rk4_dt_eval, &PT_SIG_STEP_DT, NX, STEP_DT_PARTS, PT_N_C_STEP, "c", 0,
                         {{0}}};
static pt_cfun PATH_DT = {path_dt_eval, &PT_SIG_STEP_DT, N_PATH_STEP, STEP_DT_PARTS, PT_N_C_STEP,
                          "c", 0, {{0}}};

/* ------------------------------------------------------------------ evaluation */

/* Evaluate one level; NULL inputs are zeros, NULL outputs are not wanted. */
static int eval(pt_cfun *f, int level, const casadi_real **arg, casadi_real **res)
{
    const pt_signature *s = f->sig;
    const int ny = f->ny;
    double z[ND] = {0}, c[MAX_C] = {0}, lam[MAX_NY] = {0};
    double y[MAX_NY], J[MAX_NY * ND], H[MAX_NY * ND * ND];
    for (int g = 0; g < s->n; ++g)
        if (arg[g]) memcpy(z + s->first[g], arg[g], (size_t)s->size[g] * sizeof(double));
    if (arg[s->n]) memcpy(c, arg[s->n], (size_t)f->n_c * sizeof(double));
    if ((level == ADJ1 || level == JAC_ADJ1) && arg[s->n + 2])
        memcpy(lam, arg[s->n + 2], (size_t)ny * sizeof(double));
    const int order = level == F_LEVEL ? 0 : (level == JAC || level == ADJ1) ? 1 : 2;
    f->eval(order, z, c, y, J, H);
    switch (level) {
    case F_LEVEL:
        if (res[0]) memcpy(res[0], y, (size_t)ny * sizeof(double));
        break;
    case JAC:
        pt_write_jac(s, ny, 0, J, res);
        break;
    case JAC_JAC:
        pt_write_jac_jac(s, ny, H, res);
        break;
    case ADJ1:
        pt_write_adj1(s, ny, 0, J, lam, res);
        break;
    case JAC_ADJ1:
        pt_write_jac_adj1(s, ny, 0, J, H, lam, res);
        break;
    default:
        return 1;
    }
    return 0;
}

/* ------------------------------------------------------------------ exported symbols */

static const pt_level *lvl(pt_cfun *f, int level) { return &ready(f)->level[level]; }

static const char *name_in(pt_cfun *f, int level, casadi_int i)
{
    const pt_level *L = lvl(f, level);
    return (i >= 0 && i < L->n_in) ? L->in[i].name : 0;
}

static const char *name_out(pt_cfun *f, int level, casadi_int i)
{
    const pt_level *L = lvl(f, level);
    return (i >= 0 && i < L->n_out) ? L->out[i].name : 0;
}

static const casadi_int *sparsity_in(pt_cfun *f, int level, casadi_int i)
{
    const pt_level *L = lvl(f, level);
    return (i >= 0 && i < L->n_in) ? L->in[i].sp : 0;
}

static const casadi_int *sparsity_out(pt_cfun *f, int level, casadi_int i)
{
    const pt_level *L = lvl(f, level);
    return (i >= 0 && i < L->n_out) ? L->out[i].sp : 0;
}

static int work(pt_cfun *f, int level, casadi_int *sz_arg, casadi_int *sz_res,
                casadi_int *sz_iw, casadi_int *sz_w)
{
    const pt_level *L = lvl(f, level);
    if (sz_arg) *sz_arg = L->n_in;
    if (sz_res) *sz_res = L->n_out;
    if (sz_iw) *sz_iw = 0;
    if (sz_w) *sz_w = 0;
    return 0;
}

#define PT_LEVEL(SYM, CF, LEVEL)                                                              \
    EXPORT int SYM(const casadi_real **arg, casadi_real **res, casadi_int *iw,               \
                   casadi_real *w, int mem)                                                   \
    {                                                                                         \
        (void)iw, (void)w, (void)mem;                                                         \
        return eval(&CF, LEVEL, arg, res);                                                    \
    }                                                                                         \
    EXPORT casadi_int SYM##_n_in(void) { return lvl(&CF, LEVEL)->n_in; }                      \
    EXPORT casadi_int SYM##_n_out(void) { return lvl(&CF, LEVEL)->n_out; }                    \
    EXPORT const char *SYM##_name_in(casadi_int i) { return name_in(&CF, LEVEL, i); }         \
    EXPORT const char *SYM##_name_out(casadi_int i) { return name_out(&CF, LEVEL, i); }       \
    EXPORT const casadi_int *SYM##_sparsity_in(casadi_int i)                                  \
    {                                                                                         \
        return sparsity_in(&CF, LEVEL, i);                                                    \
    }                                                                                         \
    EXPORT const casadi_int *SYM##_sparsity_out(casadi_int i)                                 \
    {                                                                                         \
        return sparsity_out(&CF, LEVEL, i);                                                   \
    }                                                                                         \
    EXPORT int SYM##_work(casadi_int *a, casadi_int *r, casadi_int *iw, casadi_int *w)        \
    {                                                                                         \
        return work(&CF, LEVEL, a, r, iw, w);                                                 \
    }

#define PT_CASADI_FUNCTION(NAME, CF)                                                          \
    PT_LEVEL(NAME, CF, F_LEVEL)                                                               \
    PT_LEVEL(jac_##NAME, CF, JAC)                                                             \
    PT_LEVEL(jac_jac_##NAME, CF, JAC_JAC)                                                     \
    PT_LEVEL(adj1_##NAME, CF, ADJ1)                                                           \
    PT_LEVEL(jac_adj1_##NAME, CF, JAC_ADJ1)                                                   \
    EXPORT int NAME##_diff_in(casadi_int i) { return i != CF.sig->n; }                        \
    EXPORT int NAME##_diff_out(casadi_int i) { return i == 0; }

PT_CASADI_FUNCTION(pt_ode, ODE)
PT_CASADI_FUNCTION(pt_rk4, RK4)
PT_CASADI_FUNCTION(pt_path, PATH)
PT_CASADI_FUNCTION(pt_rk4_dt, RK4_DT)
PT_CASADI_FUNCTION(pt_path_dt, PATH_DT)
