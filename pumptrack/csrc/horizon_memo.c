/* The horizon externals' memo of their last point; see horizon_memo.h. */
#include <pthread.h>
#include <stdlib.h>
#include <string.h>

#include "horizon_memo.h"

#define NX PT_NX
#define ND PT_NZ_DT
#define PER_INTERVAL (NX + 2 * NX * ND + NX * ND * ND) /* doubles of y, J1, J2, H */
/* Largest memo kept [bytes]: above it (some 170 000 intervals) a horizon is computed afresh. */
#define MAX_BYTES ((size_t)256 << 20)

typedef struct {
    int kind; /* -1: empty */
    long n;
    size_t key_len, key_capacity; /* doubles in the key, and room for them */
    size_t capacity;              /* intervals the arrays hold */
    double *key;                  /* the point's parts, then c */
    double *data;                 /* y, J1, J2, H of every interval */
    pt_steps steps;
} memo_t;

static pthread_key_t memo_key;
static pthread_once_t memo_once = PTHREAD_ONCE_INIT;
static int memo_key_ok;

static void memo_free(void *p)
{
    memo_t *m = p;
    free(m->key), free(m->data), free(m);
}

static void memo_key_create(void) { memo_key_ok = pthread_key_create(&memo_key, memo_free) == 0; }

/* This thread's memo, made on first use (freed when the thread ends); NULL without memory. */
static memo_t *this_thread(void)
{
    pthread_once(&memo_once, memo_key_create);
    if (!memo_key_ok) return 0;
    memo_t *m = pthread_getspecific(memo_key);
    if (m) return m;
    m = calloc(1, sizeof *m);
    if (!m) return 0;
    m->kind = -1;
    if (pthread_setspecific(memo_key, m) != 0) return free(m), (memo_t *)0;
    return m;
}

static size_t key_length(long n, const pt_point *p)
{
    size_t len = (size_t)p->nc;
    for (int g = 0; g < p->n_parts; ++g) len += (size_t)p->size[g] * (size_t)n;
    return len;
}

/* Whether len doubles at a (NULL: zeros) have the bits of key's. */
static int same(const double *a, const double *key, size_t len)
{
    static const double zero = 0.0;
    if (a) return memcmp(a, key, len * sizeof *a) == 0;
    for (size_t i = 0; i < len; ++i)
        if (memcmp(key + i, &zero, sizeof zero) != 0) return 0;
    return 1;
}

static int holds(const memo_t *m, int kind, long n, const pt_point *p)
{
    if (m->kind != kind || m->n != n || m->key_len != key_length(n, p)) return 0;
    const double *key = m->key;
    for (int g = 0; g < p->n_parts; ++g) {
        const size_t len = (size_t)p->size[g] * (size_t)n;
        if (!same(p->part[g], key, len)) return 0;
        key += len;
    }
    return same(p->c, key, (size_t)p->nc);
}

/* Room for n intervals and a key of len doubles; 0 when there is no memory for it. */
static int reserve(memo_t *m, long n, size_t len)
{
    if ((size_t)n * PER_INTERVAL * sizeof(double) > MAX_BYTES) return 0;
    if ((size_t)n > m->capacity) {
        double *data = realloc(m->data, (size_t)n * PER_INTERVAL * sizeof(double));
        if (!data) return 0;
        m->data = data, m->capacity = (size_t)n;
    }
    if (len > m->key_capacity) {
        double *key = realloc(m->key, len * sizeof(double));
        if (!key) return 0;
        m->key = key, m->key_capacity = len;
    }
    return 1;
}

pt_steps *pt_memo_at(int kind, long n, const pt_point *p)
{
    memo_t *m = this_thread();
    if (!m) return 0;
    if (holds(m, kind, n, p)) return &m->steps;
    m->kind = -1;
    const size_t len = key_length(n, p);
    if (!reserve(m, n, len)) return 0;
    double *key = m->key;
    for (int g = 0; g < p->n_parts; ++g) {
        const size_t m = (size_t)p->size[g] * (size_t)n;
        if (p->part[g]) memcpy(key, p->part[g], m * sizeof(double));
        else memset(key, 0, m * sizeof(double));
        key += m;
    }
    memcpy(key, p->c, (size_t)p->nc * sizeof(double));
    m->kind = kind, m->n = n, m->key_len = len;
    double *y = m->data, *J1 = y + (size_t)n * NX, *J2 = J1 + (size_t)n * NX * ND;
    m->steps = (pt_steps){.y = y, .J1 = J1, .J2 = J2, .H = J2 + (size_t)n * NX * ND};
    return &m->steps;
}
