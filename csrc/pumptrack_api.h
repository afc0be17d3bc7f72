/* pumptrack native API: what Python (cffi) calls. Plain prototypes only: this file is also the
 * cffi cdef, so it holds no preprocessor logic.
 *
 * z = (phi, dphi, l, dl, u) per point, p = (m_b, m_r, g_grav, R, r, lam).
 * Kernels are numbered in the order of KERNELS in generated/pumptrack_model.py.
 */

/* Number of outputs of kernel k, or -1 for an unknown k. */
int pt_kernel_n_out(int k);
/* Evaluate kernel k at n points: z is n x 5 row-major, out is n x pt_kernel_n_out(k).
 * Returns 0, or -1 for an unknown k. */
int pt_batch(int k, long n, const double *z, const double *p, double *out);

/* One RK4 step of x' = f(x, u) with step h. order 0: x_next only; order 1: also
 * J = d x_next / d(x, u), 4x5 row-major; order 2: also H[i][a][b] = d2 x_next[i] / dz_a dz_b,
 * 4x5x5. J and H may be NULL when not requested. */
void pt_rk4_step(int order, const double *x, double u, const double *p, double h,
                 double *x_next, double *J, double *H);
/* n_steps RK4 steps from x0 with inputs u[0..n_steps-1]: traj is (n_steps + 1) x 4. */
void pt_simulate(long n_steps, double h, const double *x0, const double *u, const double *p,
                 double *traj);

/* Horizon length N whose sparsity patterns the next casadi.external("pt_rk4_horizon") and its
 * derivative functions see (csrc/casadi_horizon.c). Returns 0, or -1 for N <= 0. */
int pt_set_horizon(long n);
