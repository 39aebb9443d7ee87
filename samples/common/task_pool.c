/* A pthread pool for drape's task callbacks: one job at a time, cut into chunks that the
 * workers and the calling thread take in turn; finish waits until every chunk is done.
 *
 * A substep's pass over a 200x200 surface lasts about half a millisecond, and waking a sleeping
 * thread through a condition variable takes tens to hundreds of microseconds on a VM. So a
 * worker spins a little (SPIN_ROUNDS loads of the job counter, with a pause) before it sleeps,
 * and finish spins the same way for the last chunk before it waits: between the passes of a
 * step nobody sleeps. The chunks themselves are handed out under the lock.
 *
 * Each worker starts on its own contiguous share of the items, the same share for every job
 * of the same size: the stress pass and the gather pass of a band then run on the same core,
 * which keeps the band's data in that core's cache. Handing the bands out first come, first
 * served moved about half of them between cores each pass, and cost as much as the second
 * thread gained on a 2-vCPU VM (1.1x to 1.3x at 200x200). */
#include "task_pool.h"

#include <pthread.h>
#include <stdlib.h>

#define MAX_THREADS 63
/* About 20 to 50 microseconds of polling. */
#define SPIN_ROUNDS 20000

static void spin_pause(void)
{
#if defined(__x86_64__) || defined(__i386__)
    __builtin_ia32_pause();
#elif defined(__aarch64__)
    __asm__ __volatile__("yield");
#endif
}

struct drape_task_pool {
    pthread_t threads[MAX_THREADS];
    int32_t thread_count;
    pthread_mutex_t lock;
    pthread_cond_t wake, done;
    drape_task_fn* task;
    void* context;
    /* Worker w owns items [next[w], last[w]) of the current job: the same share of a surface's
     * bands in every pass, so that each band's data stays in one core's cache. A worker that
     * runs out takes chunks from the back of the largest share left. */
    int32_t next[MAX_THREADS + 1], last[MAX_THREADS + 1];
    int32_t chunk, unfinished;
    uint64_t job; /* counts jobs, so that a worker sees each one once */
    int stop;
};

typedef struct worker_start {
    drape_task_pool* pool;
    uint32_t index;
} worker_start;

/* The next chunk for worker: the front of its own share, else the back of the largest other
 * share; 0 when nothing is left. Call with the lock held. */
static int take_chunk(drape_task_pool* pool, uint32_t worker, int32_t* begin, int32_t* end)
{
    const int32_t workers = pool->thread_count + 1;
    if (pool->next[worker] < pool->last[worker]) {
        *begin = pool->next[worker];
        *end = *begin + pool->chunk < pool->last[worker] ? *begin + pool->chunk : pool->last[worker];
        pool->next[worker] = *end;
        return 1;
    }
    int32_t victim = -1, most = 0;
    for (int32_t w = 0; w < workers; ++w) {
        if (pool->last[w] - pool->next[w] > most) {
            most = pool->last[w] - pool->next[w];
            victim = w;
        }
    }
    if (victim < 0) return 0;
    *end = pool->last[victim];
    *begin = *end - pool->chunk > pool->next[victim] ? *end - pool->chunk : pool->next[victim];
    pool->last[victim] = *begin;
    return 1;
}

/* Takes and runs chunks of the current job until none is left; call with the lock held. */
static void work_on_job(drape_task_pool* pool, uint32_t worker)
{
    int32_t begin, end;
    while (take_chunk(pool, worker, &begin, &end)) {
        pthread_mutex_unlock(&pool->lock);
        pool->task(begin, end, worker, pool->context);
        pthread_mutex_lock(&pool->lock);
        const int32_t left = pool->unfinished - (end - begin);
        __atomic_store_n(&pool->unfinished, left, __ATOMIC_RELEASE);
        if (left == 0) pthread_cond_broadcast(&pool->done);
    }
}

static void* worker_main(void* argument)
{
    worker_start start = *(worker_start*)argument;
    free(argument);
    drape_task_pool* pool = start.pool;
    uint64_t seen = 0;
    pthread_mutex_lock(&pool->lock);
    for (;;) {
        pthread_mutex_unlock(&pool->lock);
        for (int round = 0; round < SPIN_ROUNDS && __atomic_load_n(&pool->job, __ATOMIC_ACQUIRE) == seen; ++round)
            spin_pause();
        pthread_mutex_lock(&pool->lock);
        while (!pool->stop && pool->job == seen) pthread_cond_wait(&pool->wake, &pool->lock);
        if (pool->stop) break;
        seen = pool->job;
        work_on_job(pool, start.index);
    }
    pthread_mutex_unlock(&pool->lock);
    return NULL;
}

static void* enqueue(drape_task_fn* task, int32_t count, int32_t min_range, void* task_context, void* user)
{
    drape_task_pool* pool = (drape_task_pool*)user;
    if (count <= 0) return NULL;
    pthread_mutex_lock(&pool->lock);
    pool->task = task;
    pool->context = task_context;
    pool->unfinished = count;
    const int32_t workers = pool->thread_count + 1;
    for (int32_t w = 0; w < workers; ++w) {
        pool->next[w] = (int32_t)((int64_t)count * w / workers);
        pool->last[w] = (int32_t)((int64_t)count * (w + 1) / workers);
    }
    /* About four chunks a worker balances uneven bands without much locking. */
    int32_t chunk = count / (4 * workers);
    pool->chunk = chunk < min_range ? min_range : (chunk < 1 ? 1 : chunk);
    __atomic_store_n(&pool->job, pool->job + 1, __ATOMIC_RELEASE);
    pthread_cond_broadcast(&pool->wake);
    pthread_mutex_unlock(&pool->lock);
    return pool;
}

static void finish(void* token, void* user)
{
    drape_task_pool* pool = (drape_task_pool*)user;
    (void)token;
    pthread_mutex_lock(&pool->lock);
    work_on_job(pool, 0);
    if (pool->unfinished > 0) {
        pthread_mutex_unlock(&pool->lock);
        for (int round = 0; round < SPIN_ROUNDS && __atomic_load_n(&pool->unfinished, __ATOMIC_ACQUIRE) > 0; ++round)
            spin_pause();
        pthread_mutex_lock(&pool->lock);
    }
    while (pool->unfinished > 0) pthread_cond_wait(&pool->done, &pool->lock);
    pthread_mutex_unlock(&pool->lock);
}

drape_task_pool* drape_task_pool_create(int32_t thread_count)
{
    if (thread_count < 0 || thread_count > MAX_THREADS) return NULL;
    drape_task_pool* pool = (drape_task_pool*)calloc(1, sizeof *pool);
    if (!pool) return NULL;
    pthread_mutex_init(&pool->lock, NULL);
    pthread_cond_init(&pool->wake, NULL);
    pthread_cond_init(&pool->done, NULL);
    for (int32_t i = 0; i < thread_count; ++i) {
        worker_start* start = (worker_start*)malloc(sizeof *start);
        if (!start) break;
        start->pool = pool;
        start->index = (uint32_t)i + 1;
        if (pthread_create(&pool->threads[i], NULL, worker_main, start) != 0) {
            free(start);
            break;
        }
        pool->thread_count = i + 1;
    }
    if (pool->thread_count != thread_count) {
        drape_task_pool_destroy(pool);
        return NULL;
    }
    return pool;
}

void drape_task_pool_destroy(drape_task_pool* pool)
{
    if (!pool) return;
    pthread_mutex_lock(&pool->lock);
    pool->stop = 1;
    pthread_cond_broadcast(&pool->wake);
    pthread_mutex_unlock(&pool->lock);
    for (int32_t i = 0; i < pool->thread_count; ++i) pthread_join(pool->threads[i], NULL);
    pthread_cond_destroy(&pool->wake);
    pthread_cond_destroy(&pool->done);
    pthread_mutex_destroy(&pool->lock);
    free(pool);
}

void drape_task_pool_attach(drape_task_pool* pool, drape_world_def* def)
{
    def->enqueue_task = enqueue;
    def->finish_task = finish;
    def->task_user = pool;
    def->worker_count = (uint32_t)pool->thread_count + 1;
}
