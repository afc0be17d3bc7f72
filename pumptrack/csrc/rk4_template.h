/* The RK4 step with forward derivatives, a template: rk4.c includes it once per number of
 * differentiated inputs RK4_ND (NZ: z = (x, u); NZ + 1: z = (x, u, h)), with RK4_NS the
 * namespace of its names. Not a header of its own: it has no include guard on purpose. */
#define RK4_CAT2(a, b) a##_##b
#define RK4_CAT(a, b) RK4_CAT2(a, b)
#define jet RK4_CAT(jet, RK4_NS)
#define mirror RK4_CAT(mirror, RK4_NS)
#define compose RK4_CAT(compose, RK4_NS)
#define stage RK4_CAT(stage, RK4_NS)
#define path_at RK4_CAT(path_at, RK4_NS)
#define axpy RK4_CAT(axpy, RK4_NS)
#define rk4 RK4_CAT(rk4, RK4_NS)

/* A value with its first and second derivatives with respect to the RK4_ND differentiated
 * inputs (the array sizes are the template's: a fixed step does not pay for the free one's).
 * Only the upper triangle dd[.][a][b], a <= b, is computed; it is mirrored on output. */
typedef struct {
    double v[NZ];
    double d[NZ][RK4_ND];
    double dd[NZ][RK4_ND][RK4_ND];
} jet;

/* The full symmetric matrix (row-major) of an upper triangle. */
static void mirror(double dd[RK4_ND][RK4_ND], double *H)
{
    for (int a = 0; a < RK4_ND; ++a)
        for (int b = 0; b < RK4_ND; ++b) H[RK4_ND * a + b] = a <= b ? dd[a][b] : dd[b][a];
}

/* A scalar phi(w) with gradient and Hessian in w, composed with the jet w(z): phi's value and
 * its first and (order 2) second derivatives in z by the chain rule. */
static void compose(int order, double value, const double *grad, double hess[NZ][NZ],
                    const jet *w, double *v, double *d, double dd[RK4_ND][RK4_ND])
{
    const int nd = RK4_ND;
    *v = value;
    if (order < 1) return;
    for (int a = 0; a < nd; ++a) {
        double s = 0.0;
        for (int j = 0; j < NZ; ++j) s += grad[j] * w->d[j][a];
        d[a] = s;
    }
    if (order < 2) return;
    double hw[NZ][RK4_ND]; /* hess * dw/dz */
    for (int j = 0; j < NZ; ++j)
        for (int b = 0; b < nd; ++b) {
            double s = 0.0;
            for (int m = 0; m < NZ; ++m) s += hess[j][m] * w->d[m][b];
            hw[j][b] = s;
        }
    for (int a = 0; a < nd; ++a)
        for (int b = a; b < nd; ++b) {
            double s = 0.0;
            for (int j = 0; j < NZ; ++j) s += w->d[j][a] * hw[j][b] + grad[j] * w->dd[j][a][b];
            dd[a][b] = s;
        }
}

/* Stage k = f(w) with w = (y, u): value, and derivatives up to `order` by the chain rule.
 * Only row PT_ROW_ACC of f (s'') is nonlinear; the others copy entries of w. */
static void stage(int order, const jet *w, int id, const double *p, jet *k)
{
    double o[PT_N_OUT_rhs_jac > PT_N_OUT_sdd_hess ? PT_N_OUT_rhs_jac : PT_N_OUT_sdd_hess];
    double g[PT_N_JET] = {0};
    double acc, grad[NZ];
    double hess[NZ][NZ] = {{0}};
    const pt_dynamics *dyn = pt_dynamics_for(p);
    if (order == 0) {
        pt_geometry_jet(id, dyn->order_rhs, w->v[0], g);
        dyn->rhs(w->v, g, p, o);
        memcpy(k->v, o + PT_OFF_rhs_f, NX * sizeof(double));
        return;
    }
    if (order == 1) { /* f and df/dz (4x5 row-major): s'' and its gradient are row PT_ROW_ACC */
        pt_geometry_jet(id, dyn->order_rhs_jac, w->v[0], g);
        dyn->rhs_jac(w->v, g, p, o);
        acc = o[PT_OFF_rhs_jac_f + PT_ROW_ACC];
        memcpy(grad, o + PT_OFF_rhs_jac_df_dz + NZ * PT_ROW_ACC, sizeof grad);
    } else { /* value, gradient, packed lower-triangular Hessian */
        pt_geometry_jet(id, dyn->order_sdd_hess, w->v[0], g);
        dyn->sdd_hess(w->v, g, p, o);
        acc = o[PT_OFF_sdd_hess_sdd];
        memcpy(grad, o + PT_OFF_sdd_hess_grad, sizeof grad);
        unpack_tril(o + PT_OFF_sdd_hess_hess_tril, hess);
    }
    static const int copied[NX] = PT_RHS_COPIES; /* which w a linear row copies */
    for (int i = 0; i < NX; ++i) {
        if (copied[i] >= 0) {
            const int c = copied[i];
            k->v[i] = w->v[c];
            memcpy(k->d[i], w->d[c], sizeof k->d[i]);
            if (order > 1) memcpy(k->dd[i], w->dd[c], sizeof k->dd[i]);
            continue;
        }
        compose(order, acc, grad, hess, w, &k->v[i], k->d[i], k->dd[i]);
    }
}

/* The path quantities at stage point w, into entries q0.. of y, J, H (y's layout: J is
 * rows x RK4_ND, H rows x RK4_ND x RK4_ND). Each order uses the cheapest kernel that has it:
 * contact (values), contact_jac, contact_hess. */
static void path_at(int order, const jet *w, int id, const double *p, int q0, double *y,
                    double *J, double *H)
{
    double o[PT_N_OUT_contact_hess > PT_N_OUT_contact ? PT_N_OUT_contact_hess : PT_N_OUT_contact];
    double g[PT_N_JET] = {0};
    double hess[NZ][NZ] = {{0}}, d[RK4_ND], dd[RK4_ND][RK4_ND];
    if (order == 0) {
        static const int offsets[PT_N_PATH] = PT_PATH_CONTACT_OFFSETS;
        pt_geometry_jet(id, PT_JET_ORDER_contact, w->v[0], g);
        pt_contact(w->v, g, p, o);
        for (int q = 0; q < PT_N_PATH; ++q) y[q0 + q] = o[offsets[q]];
        return;
    }
    const int width = order == 1 ? PT_PATH_BLOCK_JAC : PT_PATH_BLOCK;
    pt_geometry_jet(id, order == 1 ? PT_JET_ORDER_contact_jac : PT_JET_ORDER_contact_hess,
                    w->v[0], g);
    (order == 1 ? pt_contact_jac : pt_contact_hess)(w->v, g, p, o);
    for (int q = 0; q < PT_N_PATH; ++q) {
        const double *b = o + width * q;
        if (order >= 2) unpack_tril(b + 1 + NZ, hess);
        compose(order, b[0], b + 1, hess, w, &y[q0 + q], d, dd);
        if (J) memcpy(J + RK4_ND * (q0 + q), d, sizeof d);
        if (order >= 2 && H) mirror(dd, H + RK4_ND * RK4_ND * (q0 + q));
    }
}

/* w = base + c h k on the state rows; w[4] stays u. With a free step, h is direction hd = NZ
 * of z: d(c h k) = c (h dk + k dh), d2(c h k) = c (h d2k + dk dh^T + dh dk^T). */
static inline void axpy(int order, const jet *base, double c, double h, const jet *k, jet *w)
{
    const double ch = c * h;
    const int nd = RK4_ND, hd = RK4_ND > NZ ? NZ : -1;
    for (int i = 0; i < NX; ++i) {
        w->v[i] = base->v[i] + ch * k->v[i];
        if (order < 1) continue;
        for (int a = 0; a < nd; ++a) w->d[i][a] = base->d[i][a] + ch * k->d[i][a];
        if (hd >= 0) w->d[i][hd] += c * k->v[i];
        if (order < 2) continue;
        for (int a = 0; a < nd; ++a)
            for (int b = a; b < nd; ++b)
                w->dd[i][a][b] = base->dd[i][a][b] + ch * k->dd[i][a][b];
        if (hd < 0) continue;
        for (int a = 0; a < hd; ++a) w->dd[i][a][hd] += c * k->d[i][a];
        w->dd[i][hd][hd] += 2.0 * c * k->d[i][hd];
    }
}

/* The RK4 step, and (y_path != 0) the path quantities at its four stages: J = d x_next / dz is
 * 4 x RK4_ND row-major, H 4 x RK4_ND x RK4_ND, and the same for the path rows. */
static void rk4(int order, const double *x, double u, int id, const double *p, double h,
                double *x_next, double *J, double *H, double *y_path, double *J_path,
                double *H_path)
{
    static const double c_in[4] = PT_RK4_OFFSETS; /* stage offsets */
    static const double b_out[4] = PT_RK4_WEIGHTS; /* output weights */
    const int nd = RK4_ND;
    jet z, w, k, acc;
    memset(&z, 0, sizeof z);
    for (int i = 0; i < NX; ++i) z.v[i] = x[i];
    z.v[NX] = u;
    for (int a = 0; a < NZ; ++a) z.d[a][a] = 1.0;
    w = z;
    acc = z;
    for (int s = 0; s < 4; ++s) {
        if (s > 0) axpy(order, &z, c_in[s], h, &k, &w);
        if (y_path) path_at(order, &w, id, p, s * PT_N_PATH, y_path, J_path, H_path);
        if (s == 3 && !x_next) break; /* the last slope only moves x_next */
        stage(order, &w, id, p, &k);
        axpy(order, &acc, b_out[s], h, &k, &acc);
    }
    if (!x_next) return;
    memcpy(x_next, acc.v, NX * sizeof(double));
    if (order >= 1 && J)
        for (int i = 0; i < NX; ++i) memcpy(J + nd * i, acc.d[i], sizeof acc.d[i]);
    if (order >= 2 && H)
        for (int i = 0; i < NX; ++i) mirror(acc.dd[i], H + nd * nd * i);
}

#undef jet
#undef mirror
#undef compose
#undef stage
#undef path_at
#undef axpy
#undef rk4
#undef RK4_ND
#undef RK4_NS
