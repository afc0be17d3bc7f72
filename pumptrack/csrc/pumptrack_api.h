/* pumptrack native API: what Python (cffi) calls. Plain prototypes only: this file is also the
 * cffi cdef, so it holds no preprocessor logic.
 *
 * z = (s, ds, l, dl, u) per point, p = (m_b, m_r, g_grav); a track's geometry is an id returned
 * by pt_geometry_add. Layouts: generated/pumptrack_layout.h (from pumptrack/layout.py).
 * Kernels are numbered in the order of KERNELS in generated/pumptrack_model.py.
 */

/* A jet evaluator: fill the jet entries up to `order` at s from the evaluator's data; with
 * PT_JET_WITH_NORMAL or'ed into the order, the surface normal's entries too. */
typedef void (*pt_jet_fn)(int order, double s, const double *data, double *jet);
/* Register a geometry (the data is copied); returns its id, or -1 when full or out of memory. */
int pt_geometry_add(pt_jet_fn fn, long n_data, const double *data);
/* The jet evaluator of sampled closed tracks (csrc/fourier.c). */
void pt_jet_fourier(int order, double s, const double *data, double *jet);
/* Evaluate geometry id's jet of the given order at n values of s: jet is n x PT_N_JET. */
int pt_jets(int id, int order, long n, const double *s, double *jet);

/* Number of outputs of kernel k, or -1 for an unknown k. */
int pt_kernel_n_out(int k);
/* Evaluate kernel k at n points on geometry id: z is n x 5 row-major, out is n x
 * pt_kernel_n_out(k). Returns 0, or -1 for an unknown kernel or geometry. */
int pt_batch(int k, long n, const double *z, int id, const double *p, double *out);

/* One RK4 step of x' = f(x, u) with step h on geometry id. order 0: x_next only; order 1: also
 * J = d x_next / d(x, u), 4x5 row-major; order 2: also H[i][a][b] = d2 x_next[i] / dz_a dz_b,
 * 4x5x5. J and H may be NULL when not requested. */
void pt_rk4_step(int order, const double *x, double u, int id, const double *p, double h,
                 double *x_next, double *J, double *H);
/* The path-constraint quantities (PT_N_PATH of them, pumptrack.layout.PATH_QUANTITIES) at the
 * four stages of one RK4 step: y[PT_N_PATH * stage + q], with J and H by order as above. */
void pt_rk4_path(int order, const double *x, double u, int id, const double *p, double h,
                 double *y, double *J, double *H);
/* The same step and path quantities with h differentiated too: z = (x, u, h), J is ny x 6
 * row-major, H ny x 6 x 6 (free-time problems, where h = T/N is a variable). */
void pt_rk4_step_dt(int order, const double *x, double u, int id, const double *p, double h,
                    double *x_next, double *J, double *H);
void pt_rk4_path_dt(int order, const double *x, double u, int id, const double *p, double h,
                    double *y, double *J, double *H);
/* n_steps RK4 steps from x0 with inputs u[0..n_steps-1]: traj is (n_steps + 1) x 4. */
void pt_simulate(long n_steps, double h, const double *x0, const double *u, int id,
                 const double *p, double *traj);

/* Horizon length N whose sparsity patterns the next casadi.external("pt_rk4_horizon") (or
 * "pt_rk4_horizon_dt") and its derivative functions see (csrc/casadi_horizon.c). Returns 0,
 * or -1 for N <= 0. */
int pt_set_horizon(long n);

/* Raw jet of a closed-form track (PT_N_RAW entries) to the mechanics' jet (csrc/compose.c):
 * a direction part (PT_JET_ORDER + 1 orders) to a unit vector, given as unit, normalised, or
 * banked (the part is the bank angle; the tangent comes from the raw centreline). */
typedef void (*pt_direction_fn)(const double *raw, const double *part, double *out);
void pt_direction_unit(const double *raw, const double *part, double *out);
void pt_direction_normalise(const double *raw, const double *part, double *out);
void pt_direction_banked(const double *raw, const double *part, double *out);
/* normal may be NULL: the jet's surface-normal entries are then left untouched. */
void pt_compose(const double *raw, pt_direction_fn rider, pt_direction_fn normal, double *jet);

/* Hybrid dynamics (csrc/hybrid.c, generated/pumptrack_hybrid.c): z_f = (s, ds, gap, dgap, l, dl, u)
 * per point, r = (e,). Kernels are numbered in the order of KERNELS in
 * generated/pumptrack_hybrid.py. */
/* Number of outputs of hybrid kernel k, or -1 for an unknown k. */
int pt_hybrid_n_out(int k);
/* Evaluate hybrid kernel k at n points on geometry id: z is n x 7 row-major, out is n x
 * pt_hybrid_n_out(k). Returns 0, or -1 for an unknown kernel or geometry. */
int pt_hybrid_batch(int k, long n, const double *z, int id, const double *p, const double *r,
                    double *out);
/* One RK4 step of the flight dynamics x_f' = f(x_f, u), u held, step h: x_next (6 entries).
 * Returns 0, or -1 for an unknown geometry. */
int pt_flight_step(const double *x, double u, int id, const double *p, double h, double *x_next);
