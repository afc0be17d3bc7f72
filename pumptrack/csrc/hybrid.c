/* Batched evaluation of the hybrid kernels (flight, events, impact) and the flight RK4 step. */
#include <string.h>

#include "geometry.h"
#include "pumptrack_hybrid.h"
#include "pumptrack_layout.h"

typedef void (*pt_hybrid_fn)(const double *z, const double *jet, const double *p,
                             const double *r, double *out);

typedef struct {
    pt_hybrid_fn fn;
    int n_out;
    int jet_order;
} pt_hybrid_entry;

#define PT_HYBRID_ENTRY(name) {pt_##name, PT_N_OUT_##name, PT_JET_ORDER_##name},

static const pt_hybrid_entry HYBRID_TABLE[] = {PT_HYBRID_KERNELS(PT_HYBRID_ENTRY)};
static const int N_HYBRID = (int)(sizeof HYBRID_TABLE / sizeof HYBRID_TABLE[0]);

int pt_hybrid_n_out(int k)
{
    return (k >= 0 && k < N_HYBRID) ? HYBRID_TABLE[k].n_out : -1;
}

int pt_hybrid_batch(int k, long n, const double *z, int id, const double *p, const double *r,
                    double *out)
{
    if (k < 0 || k >= N_HYBRID) return -1;
    const pt_hybrid_entry *e = &HYBRID_TABLE[k];
    double jet[PT_N_JET] = {0};
    for (long i = 0; i < n; ++i) {
        const double *zi = z + PT_NZF * i;
        if (pt_geometry_jet(id, e->jet_order, zi[0], jet) != 0) return -1;
        e->fn(zi, jet, p, r, out + (long)e->n_out * i);
    }
    return 0;
}

/* k = f(x, u): the flight right-hand side at the state x. */
static int flight_f(const double *x, double u, int id, const double *p, double *k)
{
    double z[PT_NZF], jet[PT_N_JET] = {0};
    const double r[PT_NR] = {0};
    memcpy(z, x, PT_NXF * sizeof(double));
    z[PT_NXF] = u;
    if (pt_geometry_jet(id, PT_JET_ORDER_flight_rhs, x[0], jet) != 0) return -1;
    pt_flight_rhs(z, jet, p, r, k);
    return 0;
}

int pt_flight_step(const double *x, double u, int id, const double *p, double h, double *x_next)
{
    double k1[PT_NXF], k2[PT_NXF], k3[PT_NXF], k4[PT_NXF], w[PT_NXF];
    if (flight_f(x, u, id, p, k1) != 0) return -1;
    for (int i = 0; i < PT_NXF; ++i) w[i] = x[i] + 0.5 * h * k1[i];
    flight_f(w, u, id, p, k2);
    for (int i = 0; i < PT_NXF; ++i) w[i] = x[i] + 0.5 * h * k2[i];
    flight_f(w, u, id, p, k3);
    for (int i = 0; i < PT_NXF; ++i) w[i] = x[i] + h * k3[i];
    flight_f(w, u, id, p, k4);
    for (int i = 0; i < PT_NXF; ++i)
        x_next[i] = x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    return 0;
}
