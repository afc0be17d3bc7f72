/* RK4 step of x' = f(x, u) with exact first and second derivatives (forward mode through the
 * four stages), built on the generated kernels and a track's jet, and the path-constraint
 * quantities at its stages. The differentiated inputs are z = (x, u), or z = (x, u, h) for a
 * free step (free-time problems: h = T/N is a variable). */
#include <string.h>

#include "casadi_blocks.h"
#include "dynamics.h"
#include "geometry.h"
#include "pumptrack_layout.h"
#include "pumptrack_model.h"

#define NX PT_NX
#define NZ PT_NZ

/* Unpack a packed lower-triangular Hessian (pumptrack.layout.TRIL) into a full matrix. */
static void unpack_tril(const double *tril, double hess[NZ][NZ])
{
    for (int i = 0, n = 0; i < NZ; ++i)
        for (int j = 0; j <= i; ++j, ++n) hess[i][j] = hess[j][i] = tril[n];
}

#define RK4_ND NZ
#define RK4_NS fixed
#include "rk4_template.h"
#define RK4_ND PT_NZ_DT
#define RK4_NS free
#include "rk4_template.h"

/* The step (x_next, J, H) and the path quantities at its stages (y, J, H) of one template
 * instance: pt_rk4_step and pt_rk4_path (fixed h), pt_rk4_step_dt and pt_rk4_path_dt (free). */
#define PT_RK4_API(NS, SUFFIX)                                                                \
    void pt_rk4_step##SUFFIX(int order, const double *x, double u, int id, const double *p,  \
                             double h, double *x_next, double *J, double *H)                 \
    {                                                                                         \
        rk4_##NS(order, x, u, id, p, h, x_next, J, H, 0, 0, 0);                               \
    }                                                                                         \
    void pt_rk4_path##SUFFIX(int order, const double *x, double u, int id, const double *p,  \
                             double h, double *y, double *J, double *H)                      \
    {                                                                                         \
        rk4_##NS(order, x, u, id, p, h, 0, 0, 0, y, J, H);                                    \
    }

PT_RK4_API(fixed, )
PT_RK4_API(free, _dt)

void pt_simulate(long n_steps, double h, const double *x0, const double *u, int id,
                 const double *p, double *traj)
{
    memcpy(traj, x0, NX * sizeof(double));
    for (long t = 0; t < n_steps; ++t)
        pt_rk4_step(0, traj + NX * t, u[t], id, p, h, traj + NX * (t + 1), 0, 0);
}
