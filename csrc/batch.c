/* Batched evaluation of the generated kernels over arrays of points, for Python. */
#include "pumptrack_api.h"
#include "pumptrack_model.h"

typedef void (*pt_kernel_fn)(const double *z, const double *p, double *out);

typedef struct {
    pt_kernel_fn fn;
    int n_out;
} pt_kernel_entry;

#define PT_ENTRY(name) {pt_##name, PT_N_OUT_##name},

static const pt_kernel_entry KERNEL_TABLE[] = {PT_KERNELS(PT_ENTRY)};
static const int N_KERNELS = (int)(sizeof KERNEL_TABLE / sizeof KERNEL_TABLE[0]);

int pt_kernel_n_out(int k)
{
    return (k >= 0 && k < N_KERNELS) ? KERNEL_TABLE[k].n_out : -1;
}

int pt_batch(int k, long n, const double *z, const double *p, double *out)
{
    if (k < 0 || k >= N_KERNELS) return -1;
    const pt_kernel_fn fn = KERNEL_TABLE[k].fn;
    const int n_out = KERNEL_TABLE[k].n_out;
    for (long i = 0; i < n; ++i) fn(z + 5 * i, p, out + (long)n_out * i);
    return 0;
}
