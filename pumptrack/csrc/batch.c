/* Batched evaluation of the generic mechanics kernels and of track jets, for Python. */
#include "geometry.h"
#include "pumptrack_layout.h"
#include "dynamics.h"
#include "pumptrack_model.h"

typedef struct {
    pt_kernel_fn fn;
    int n_out;
    int jet_order;
} pt_kernel_entry;

#define PT_ENTRY(name) {pt_##name, PT_N_OUT_##name, PT_JET_ORDER_##name},

static const pt_kernel_entry KERNEL_TABLE[] = {PT_KERNELS(PT_ENTRY)};
static const int N_KERNELS = (int)(sizeof KERNEL_TABLE / sizeof KERNEL_TABLE[0]);

int pt_kernel_n_out(int k)
{
    return (k >= 0 && k < N_KERNELS) ? KERNEL_TABLE[k].n_out : -1;
}

int pt_batch(int k, long n, const double *z, int id, const double *p, double *out)
{
    if (k < 0 || k >= N_KERNELS) return -1;
    const pt_kernel_entry *e = &KERNEL_TABLE[k];
    double jet[PT_N_JET] = {0};
    for (long i = 0; i < n; ++i) {
        const double *zi = z + PT_NZ * i;
        if (pt_geometry_jet(id, e->jet_order, zi[0], jet) != 0) return -1;
        e->fn(zi, jet, p, out + (long)e->n_out * i);
    }
    return 0;
}

int pt_jets(int id, int order, long n, const double *s, double *jet)
{
    for (long i = 0; i < n; ++i) {
        double *ji = jet + (long)PT_N_JET * i;
        for (int j = 0; j < PT_N_JET; ++j) ji[j] = 0.0;
        if (pt_geometry_jet(id, order, s[i], ji) != 0) return -1;
    }
    return 0;
}
