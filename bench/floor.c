/* The floor of one kernel call per point: a loop over points that performs only the operations
 * one native call executes per point, and nothing else. A call on a track (csrc/batch.c) runs
 * the track's jet at the kernel's order (the raw jet kernel, plus the generic jet compositions
 * unless the rider direction is unit) and then the generic mechanics kernel; the budget is the
 * sum of their operation counts (generated/pumptrack_model_ops.json).
 *
 * bench/floor.py compiles this file with pumptrack.native_build.COMPILE_ARGS and the
 * counts as macros, per point:
 *   FLOOR_SINCOS  sin/cos pairs on one argument each (gcc merges a pair into one sincos call,
 *                 as it does in the generated jets, which take sin and cos of one angle)
 *   FLOOR_ADD     additions and subtractions (negations included)
 *   FLOOR_MUL     multiplications (a power counts as one, as in the operation count)
 *   FLOOR_DIV     divisions (at least 1)
 * Every operation works on values that depend on the point's data, in LANES independent
 * chains, so the compiler can neither fold nor drop them and the CPU can overlap them as it
 * does the kernels' independent temporaries. Values stay bounded (a * v * w with w = 1 / v,
 * a + t - t, a / v * v), so no overflow or subnormal slows the loop. Without -ffast-math the
 * compiler may not reassociate these back into no-ops. The counts are exact: each cosine
 * joins t by one addition, v = 1 + t t is one multiplication and one addition, w = 1 / v one
 * division, the final sum LANES - 1 additions, all taken from the budgets.
 */
#pragma GCC optimize("no-tree-vectorize") /* scalar, like the kernels: one op is one op */

#include <math.h>

#define LANES 8
#define EACH_LANE(OP) OP(a0) OP(a1) OP(a2) OP(a3) OP(a4) OP(a5) OP(a6) OP(a7)

/* Apply OP n times in total, round-robin over the lanes (the switch takes the remainder). */
#define TIMES(n, OP)                                                                           \
    do {                                                                                       \
        for (int r_ = 0; r_ < (n) / LANES; ++r_) { EACH_LANE(OP) }                              \
        switch ((n) % LANES) {                                                                 \
        case 7: OP(a6) /* fall through */                                                      \
        case 6: OP(a5) /* fall through */                                                      \
        case 5: OP(a4) /* fall through */                                                      \
        case 4: OP(a3) /* fall through */                                                      \
        case 3: OP(a2) /* fall through */                                                      \
        case 2: OP(a1) /* fall through */                                                      \
        case 1: OP(a0) /* fall through */                                                      \
        default: break;                                                                        \
        }                                                                                      \
    } while (0)

#define SINCOS(a) c = cos(a), a = sin(a), t = t + c;
#define MUL_PAIR(a) a = a * v * w;
#define MUL_ONE(a) a = a * v;
#define ADD_PAIR(a) a = a + t - t;
#define ADD_ONE(a) a = a + t;
#define DIV_UNDONE(a) a = a / v * v;

#if FLOOR_DIV < 1 || FLOOR_MUL < FLOOR_DIV || FLOOR_ADD < LANES + FLOOR_SINCOS
#error "the floor needs FLOOR_DIV >= 1, FLOOR_MUL >= FLOOR_DIV, FLOOR_ADD >= LANES + FLOOR_SINCOS"
#endif

/* Operations left once the fixed ones are taken (see the top of the file). */
#define MUL_FREE (FLOOR_MUL - FLOOR_DIV)
#define ADD_FREE (FLOOR_ADD - LANES - FLOOR_SINCOS)

/* out[i] = a value that depends on every operation done for point i of z (n x 5). */
void floor_batch(long n, const double *z, double *out)
{
    for (long i = 0; i < n; ++i) {
        const double *q = z + 5 * i;
        double a0 = q[0], a1 = q[1], a2 = q[2], a3 = q[3], a4 = q[4];
        double a5 = 0.5, a6 = 1.5, a7 = 2.5; /* distinct starts: no chain is a copy of another */
        double c, t = q[1];
        TIMES(FLOOR_SINCOS, SINCOS);
        const double v = 1.0 + t * t; /* >= 1 */
        const double w = 1.0 / v;
        TIMES(FLOOR_DIV - 1, DIV_UNDONE);
        TIMES(MUL_FREE / 2, MUL_PAIR);
        TIMES(MUL_FREE % 2, MUL_ONE);
        TIMES(ADD_FREE / 2, ADD_PAIR);
        TIMES(ADD_FREE % 2, ADD_ONE);
        out[i] = a0 + a1 + a2 + a3 + a4 + a5 + a6 + a7;
    }
}
