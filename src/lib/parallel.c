/* parallel.c - a minimal tile-parallel loop on POSIX threads. */
#include <pthread.h>
#include <unistd.h>
#include <string.h>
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

/* Started jobs, oldest first: threads take the items of the oldest job
 * that has items left, so that a second job fills the threads that the
 * first one's last items leave idle. */
typedef struct pool_job {
    uint32_t next, n, done;   /* items handed out, in all, finished */
    int rc, active;           /* first failure; workers 0 .. active - 1 take part */
    int (*fn)(void *, uint32_t, int);
    void *arg;
} pool_job;

struct srsw_pool {
    srsw_mem *mem;
    pthread_mutex_t lock;
    pthread_cond_t wake, done;
    pthread_t th[SRSW_MAX_THREADS];
    int nthreads;         /* threads started */
    int helps;            /* the caller is worker 0, the threads 1 .. nthreads; else they are 0 .. nthreads - 1 */
    uint64_t first, end;  /* jobs first .. end - 1 are started and not finished */
    int quit;
    pool_job jobs[SRSW_POOL_JOBS];   /* job k at jobs[k % SRSW_POOL_JOBS] */
};

typedef struct pool_thread { srsw_pool *p; int id; } pool_thread;

/* With the lock held: the oldest started job with an item for thread id
 * (and its number in *k), or NULL. */
static pool_job *job_with_item(srsw_pool *p, int id, uint64_t *k) {
    for (uint64_t j = p->first; j < p->end; j++) {
        pool_job *b = &p->jobs[j % SRSW_POOL_JOBS];
        if (id < b->active && b->next < b->n && !b->rc) { *k = j; return b; }
    }
    return NULL;
}

/* With the lock held: item i of job b, run without it. */
static void run_item(srsw_pool *p, pool_job *b, int id) {
    uint32_t i = b->next++;
    pthread_mutex_unlock(&p->lock);
    int rc = b->fn(b->arg, i, id);
    pthread_mutex_lock(&p->lock);
    if (rc && !b->rc) b->rc = rc;
    b->done++;
    /* a failed job hands out no more items: the ones not started count as done */
    if (b->rc && b->next < b->n) { b->done += b->n - b->next; b->next = b->n; }
    if (b->done == b->n) pthread_cond_broadcast(&p->done);
}

static void *pool_main(void *arg) {
    pool_thread *pt = arg;
    srsw_pool *p = pt->p;
    pthread_mutex_lock(&p->lock);
    for (;;) {
        uint64_t k;
        pool_job *b = job_with_item(p, pt->id, &k);
        if (b) { run_item(p, b, pt->id); continue; }
        if (p->quit) break;
        pthread_cond_wait(&p->wake, &p->lock);
    }
    pthread_mutex_unlock(&p->lock);
    return NULL;
}

int srsw_pool_create(srsw_pool **out, int workers, int caller_helps, srsw_mem *mem) {
    *out = NULL;
    if (workers <= 1) return SRSW_OK;
    int first = caller_helps ? 1 : 0;
    srsw_pool *p = mem_alloc(mem, sizeof *p + (size_t)workers * sizeof(pool_thread));
    if (!p) return SRSW_ENOMEM;
    memset(p, 0, sizeof *p);
    p->mem = mem;
    pool_thread *pts = (pool_thread *)(void *)(p + 1);
    if (pthread_mutex_init(&p->lock, NULL)) { mem_free(mem, p); return SRSW_ENOMEM; }
    pthread_cond_init(&p->wake, NULL);
    pthread_cond_init(&p->done, NULL);
    pthread_attr_t attr;
    pthread_attr_init(&attr);
    pthread_attr_setstacksize(&attr, SRSW_POOL_STACK);
    p->helps = caller_helps;
    for (int i = 0; first + i < workers && i < SRSW_MAX_THREADS; i++) {
        if (!mem_charge(mem, SRSW_POOL_STACK)) break;   /* the limit counts stacks too */
        pts[i].p = p; pts[i].id = first + i;
        if (pthread_create(&p->th[i], &attr, pool_main, &pts[i]) != 0) { mem_uncharge(mem, SRSW_POOL_STACK); break; }
        p->nthreads = i + 1;
    }
    pthread_attr_destroy(&attr);
    *out = p;
    return SRSW_OK;
}

int srsw_pool_size(const srsw_pool *p) {
    if (!p || p->nthreads == 0) return 1;
    return p->nthreads + p->helps;
}

int srsw_pool_start(srsw_pool *p, int workers, uint32_t n, int (*fn)(void *, uint32_t, int), void *arg) {
    if (!p || workers <= 1 || n == 0 || p->nthreads == 0) return 0;
    pthread_mutex_lock(&p->lock);
    int room = p->end - p->first < SRSW_POOL_JOBS;
    if (room) {
        pool_job *b = &p->jobs[p->end % SRSW_POOL_JOBS];
        int size = srsw_pool_size(p);
        *b = (pool_job){0, n, 0, 0, workers < size ? workers : size, fn, arg};
        p->end++;
        pthread_cond_broadcast(&p->wake);
    }
    pthread_mutex_unlock(&p->lock);
    return room;
}

int srsw_pool_finish(srsw_pool *p) {
    pthread_mutex_lock(&p->lock);
    pool_job *oldest = &p->jobs[p->first % SRSW_POOL_JOBS];
    while (oldest->done < oldest->n) {
        /* a caller that helps is worker 0: it takes items too, the oldest
         * job's first, then the next one's, rather than wait */
        uint64_t k;
        pool_job *b = p->helps ? job_with_item(p, 0, &k) : NULL;
        if (b) run_item(p, b, 0);
        else pthread_cond_wait(&p->done, &p->lock);
    }
    int rc = oldest->rc;
    p->first++;
    pthread_mutex_unlock(&p->lock);
    return rc;
}

int srsw_pool_run(srsw_pool *p, int workers, uint32_t n, int (*fn)(void *, uint32_t, int), void *arg) {
    /* no job is pending (parallel.h): the one started is the oldest */
    if (!srsw_pool_start(p, workers, n, fn, arg)) return srsw_parallel_for(1, n, fn, arg);
    return srsw_pool_finish(p);
}

void srsw_pool_destroy(srsw_pool *p) {
    if (!p) return;
    pthread_mutex_lock(&p->lock);
    p->quit = 1;
    pthread_cond_broadcast(&p->wake);
    pthread_mutex_unlock(&p->lock);
    for (int i = 0; i < p->nthreads; i++) { pthread_join(p->th[i], NULL); mem_uncharge(p->mem, SRSW_POOL_STACK); }
    pthread_cond_destroy(&p->wake);
    pthread_cond_destroy(&p->done);
    pthread_mutex_destroy(&p->lock);
    mem_free(p->mem, p);
}
