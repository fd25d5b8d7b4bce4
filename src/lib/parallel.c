/* parallel.c - a minimal tile-parallel loop on POSIX threads. */
#include <pthread.h>
#include <unistd.h>
#include "parallel.h"

int srsw_worker_count(int requested, uint32_t jobs) {
    long n = requested;
    if (n <= 0) {
        n = sysconf(_SC_NPROCESSORS_ONLN);
        if (n < 1) n = 1;
    }
    if (n > SRSW_MAX_THREADS) n = SRSW_MAX_THREADS;
    if (jobs > 0 && (uint32_t)n > jobs) n = (long)jobs;
    return n < 1 ? 1 : (int)n;
}

typedef struct pf_state {
    pthread_mutex_t lock;
    uint32_t next, n;
    int rc;
    int (*fn)(void *, uint32_t, int);
    void *arg;
} pf_state;

typedef struct pf_worker { pf_state *st; int id; } pf_worker;

static void *pf_run(void *p) {
    pf_worker *w = p;
    pf_state *st = w->st;
    for (;;) {
        pthread_mutex_lock(&st->lock);
        uint32_t i = st->next;
        int stop = st->rc != 0 || i >= st->n;
        if (!stop) st->next++;
        pthread_mutex_unlock(&st->lock);
        if (stop) break;
        int rc = st->fn(st->arg, i, w->id);
        if (rc) {
            pthread_mutex_lock(&st->lock);
            if (!st->rc) st->rc = rc;
            pthread_mutex_unlock(&st->lock);
        }
    }
    return NULL;
}

int srsw_parallel_for(int workers, uint32_t n, int (*fn)(void *, uint32_t, int), void *arg) {
    if (workers <= 1 || n <= 1) {
        for (uint32_t i = 0; i < n; i++) { int rc = fn(arg, i, 0); if (rc) return rc; }
        return 0;
    }
    pf_state st = {PTHREAD_MUTEX_INITIALIZER, 0, n, 0, fn, arg};
    pthread_t th[SRSW_MAX_THREADS];
    pf_worker ws[SRSW_MAX_THREADS];
    int started = 0;
    for (int i = 1; i < workers; i++) {
        ws[i].st = &st; ws[i].id = i;
        if (pthread_create(&th[i], NULL, pf_run, &ws[i]) != 0) break;
        started = i;
    }
    ws[0].st = &st; ws[0].id = 0;
    pf_run(&ws[0]);
    for (int i = 1; i <= started; i++) pthread_join(th[i], NULL);
    return st.rc;
}
