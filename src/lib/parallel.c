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

/* ---- the pool ------------------------------------------------------------------ */

struct srsw_pool {
    srsw_mem *mem;
    pthread_mutex_t lock;
    pthread_cond_t wake, done;
    pthread_t th[SRSW_MAX_THREADS];
    int nthreads;         /* threads started (workers 1 .. nthreads) */
    uint64_t gen;         /* one per job */
    int active, running;  /* threads taking part in the job / still in it */
    int quit;
    pf_state job;         /* next, n, rc, fn, arg (lock: the pool's) */
};

typedef struct pool_thread { srsw_pool *p; int id; } pool_thread;

/* Items of the current job until none is left (or one failed). */
static void pool_work(srsw_pool *p, int id) {
    for (;;) {
        pthread_mutex_lock(&p->lock);
        uint32_t i = p->job.next;
        int stop = p->job.rc != 0 || i >= p->job.n;
        if (!stop) p->job.next++;
        pthread_mutex_unlock(&p->lock);
        if (stop) return;
        int rc = p->job.fn(p->job.arg, i, id);
        if (rc) {
            pthread_mutex_lock(&p->lock);
            if (!p->job.rc) p->job.rc = rc;
            pthread_mutex_unlock(&p->lock);
        }
    }
}

static void *pool_main(void *arg) {
    pool_thread *pt = arg;
    srsw_pool *p = pt->p;
    int id = pt->id;
    uint64_t seen = 0;
    pthread_mutex_lock(&p->lock);
    for (;;) {
        while (!p->quit && p->gen == seen) pthread_cond_wait(&p->wake, &p->lock);
        if (p->quit) break;
        seen = p->gen;
        if (id > p->active) continue;
        pthread_mutex_unlock(&p->lock);
        pool_work(p, id);
        pthread_mutex_lock(&p->lock);
        if (--p->running == 0) pthread_cond_signal(&p->done);
    }
    pthread_mutex_unlock(&p->lock);
    return NULL;
}

int srsw_pool_create(srsw_pool **out, int workers, srsw_mem *mem) {
    *out = NULL;
    if (workers <= 1) return SRSW_OK;
    srsw_pool *p = mem_alloc(mem, sizeof *p + (size_t)workers * sizeof(pool_thread));
    if (!p) return SRSW_ENOMEM;
    p->mem = mem;
    pool_thread *pts = (pool_thread *)(void *)(p + 1);
    if (pthread_mutex_init(&p->lock, NULL)) { mem_free(mem, p); return SRSW_ENOMEM; }
    pthread_cond_init(&p->wake, NULL);
    pthread_cond_init(&p->done, NULL);
    pthread_attr_t attr;
    pthread_attr_init(&attr);
    pthread_attr_setstacksize(&attr, SRSW_POOL_STACK);
    for (int i = 1; i < workers && i < SRSW_MAX_THREADS; i++) {
        if (!mem_charge(mem, SRSW_POOL_STACK)) break;   /* the limit counts stacks too */
        pts[i].p = p; pts[i].id = i;
        if (pthread_create(&p->th[i], &attr, pool_main, &pts[i]) != 0) { mem_uncharge(mem, SRSW_POOL_STACK); break; }
        p->nthreads = i;
    }
    pthread_attr_destroy(&attr);
    *out = p;
    return SRSW_OK;
}

int srsw_pool_size(const srsw_pool *p) { return p ? p->nthreads + 1 : 1; }

int srsw_pool_start(srsw_pool *p, int workers, uint32_t n, int (*fn)(void *, uint32_t, int), void *arg) {
    if (!p || workers <= 1 || n <= 1 || p->nthreads == 0) return 0;
    pthread_mutex_lock(&p->lock);
    p->job.next = 0; p->job.n = n; p->job.rc = 0; p->job.fn = fn; p->job.arg = arg;
    p->active = workers - 1 < p->nthreads ? workers - 1 : p->nthreads;
    p->running = p->active;
    p->gen++;
    pthread_cond_broadcast(&p->wake);
    pthread_mutex_unlock(&p->lock);
    return 1;
}

int srsw_pool_finish(srsw_pool *p) {
    pool_work(p, 0);
    pthread_mutex_lock(&p->lock);
    while (p->running > 0) pthread_cond_wait(&p->done, &p->lock);
    int rc = p->job.rc;
    pthread_mutex_unlock(&p->lock);
    return rc;
}

int srsw_pool_run(srsw_pool *p, int workers, uint32_t n, int (*fn)(void *, uint32_t, int), void *arg) {
    if (!srsw_pool_start(p, workers, n, fn, arg)) return srsw_parallel_for(1, n, fn, arg);
    return srsw_pool_finish(p);
}

void srsw_pool_destroy(srsw_pool *p) {
    if (!p) return;
    pthread_mutex_lock(&p->lock);
    p->quit = 1;
    pthread_cond_broadcast(&p->wake);
    pthread_mutex_unlock(&p->lock);
    for (int i = 1; i <= p->nthreads; i++) { pthread_join(p->th[i], NULL); mem_uncharge(p->mem, SRSW_POOL_STACK); }
    pthread_cond_destroy(&p->wake);
    pthread_cond_destroy(&p->done);
    pthread_mutex_destroy(&p->lock);
    mem_free(p->mem, p);
}
