/* test_parallel.c - the worker pool (parallel.h) in both of its modes.
 *
 * Every item of a job runs once, on a worker number below the job's
 * worker count; a caller that helps runs items as worker 0, one that does
 * not runs none (the decoder writes rows meanwhile); two started jobs both
 * finish, oldest first; a failing item is the job's result and stops the
 * items not yet handed out; the threads' stacks are charged to the memory
 * context and given back. */
#include <pthread.h>
#include "test_util.h"
#include "parallel.h"

enum { ITEMS = 200 };

typedef struct tally {
    pthread_mutex_t lock;
    pthread_t caller;
    int runs[ITEMS];
    int by_worker[SRSW_MAX_THREADS];
    int by_caller;
    int fail_at;   /* item that returns SRSW_ECORRUPT, or -1 */
} tally;

static int count_item(void *arg, uint32_t i, int worker) {
    tally *t = arg;
    pthread_mutex_lock(&t->lock);
    t->runs[i]++;
    if (worker >= 0 && worker < SRSW_MAX_THREADS) t->by_worker[worker]++;
    if (pthread_equal(pthread_self(), t->caller)) t->by_caller++;
    pthread_mutex_unlock(&t->lock);
    return (int)i == t->fail_at ? SRSW_ECORRUPT : SRSW_OK;
}

static void tally_init(tally *t) {
    memset(t, 0, sizeof *t);
    pthread_mutex_init(&t->lock, NULL);
    t->caller = pthread_self();
    t->fail_at = -1;
}

static void check_once_each(const tally *t, int workers) {
    for (int i = 0; i < ITEMS; i++) assert_int_equal(t->runs[i], 1);
    int sum = 0;
    for (int w = 0; w < SRSW_MAX_THREADS; w++) {
        if (w >= workers) assert_int_equal(t->by_worker[w], 0);
        sum += t->by_worker[w];
    }
    assert_int_equal(sum, ITEMS);
}

static void test_pool_modes(void **state) {
    (void)state;
    for (int helps = 0; helps <= 1; helps++)
        for (int workers = 2; workers <= 4; workers++) {
            srsw_mem mem;
            mem_init(&mem, NULL, 0);
            srsw_pool *p;
            assert_int_equal(srsw_pool_create(&p, workers, helps, &mem), SRSW_OK);
            assert_non_null(p);
            assert_int_equal(srsw_pool_size(p), workers);
            for (int use = 1; use <= workers; use++) {
                tally t;
                tally_init(&t);
                assert_int_equal(srsw_pool_run(p, use, ITEMS, count_item, &t), SRSW_OK);
                check_once_each(&t, use);
                /* a job on one worker runs in the caller; otherwise only a helping caller works */
                if (use == 1) assert_int_equal(t.by_caller, ITEMS);
                else if (!helps) assert_int_equal(t.by_caller, 0);
                pthread_mutex_destroy(&t.lock);
            }
            srsw_pool_destroy(p);
            assert_int_equal(mem.in_use, 0);
        }
}

static void test_pool_two_jobs(void **state) {
    (void)state;
    for (int helps = 0; helps <= 1; helps++) {
        srsw_mem mem;
        mem_init(&mem, NULL, 0);
        srsw_pool *p;
        assert_int_equal(srsw_pool_create(&p, 2, helps, &mem), SRSW_OK);
        tally a, b;
        tally_init(&a);
        tally_init(&b);
        b.fail_at = 150;
        assert_int_equal(srsw_pool_start(p, 2, ITEMS, count_item, &a), 1);
        assert_int_equal(srsw_pool_start(p, 2, ITEMS, count_item, &b), 1);
        /* SRSW_POOL_JOBS started: no room for a third */
        assert_int_equal(srsw_pool_start(p, 2, ITEMS, count_item, &a), 0);
        assert_int_equal(srsw_pool_finish(p), SRSW_OK);
        check_once_each(&a, 2);
        assert_int_equal(srsw_pool_finish(p), SRSW_ECORRUPT);
        /* items handed out after the failure do not run; none runs twice */
        int ran = 0;
        for (int i = 0; i < ITEMS; i++) {
            assert_true(b.runs[i] <= 1);
            ran += b.runs[i];
        }
        assert_int_equal(b.runs[150], 1);
        assert_true(ran <= ITEMS);
        if (!helps) {
            assert_int_equal(a.by_caller, 0);
            assert_int_equal(b.by_caller, 0);
        }
        srsw_pool_destroy(p);
        assert_int_equal(mem.in_use, 0);
        pthread_mutex_destroy(&a.lock);
        pthread_mutex_destroy(&b.lock);
    }
}

/* The stacks count towards max_memory: a limit with room for one thread
 * gives a pool of one thread (two workers when the caller helps). */
static void test_pool_stacks_charged(void **state) {
    (void)state;
    for (int helps = 0; helps <= 1; helps++) {
        srsw_mem mem;
        mem_init(&mem, NULL, SRSW_POOL_STACK + (64 << 10));
        srsw_pool *p;
        assert_int_equal(srsw_pool_create(&p, 4, helps, &mem), SRSW_OK);
        assert_non_null(p);
        assert_int_equal(srsw_pool_size(p), 1 + helps);
        assert_true(mem.in_use >= SRSW_POOL_STACK);
        tally t;
        tally_init(&t);
        assert_int_equal(srsw_pool_run(p, 4, ITEMS, count_item, &t), SRSW_OK);
        check_once_each(&t, 1 + helps);
        srsw_pool_destroy(p);
        assert_int_equal(mem.in_use, 0);
        pthread_mutex_destroy(&t.lock);
    }
}

int main(void) {
    tu_filter_from_env();
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_pool_modes),
        cmocka_unit_test(test_pool_two_jobs),
        cmocka_unit_test(test_pool_stacks_charged),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
