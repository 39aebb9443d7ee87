/* The internal assertions (src/check.h): each case breaks one invariant on purpose, in a child
 * process, and expects the core to trap there instead of going on with corrupt memory. The
 * default build and the sanitizer build compile the core without NDEBUG, so the checks are on;
 * a build with ASSERTS=0 (core compiled with -DNDEBUG) skips this suite. */
#define _POSIX_C_SOURCE 200809L
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmocka.h>

#include "support.h"

#include "../src/constraints.h"
#include "../src/memory.h"

/* Runs breach in a child; returns the signal that ended it, or 0 if it returned normally. */
static int signal_of(void (*breach)(void))
{
    fflush(NULL);
    const pid_t child = fork();
    assert_true(child >= 0);
    if (child == 0) {
        /* CMocka catches these signals to report a failed test; the child must die of them. */
        const int caught[] = {SIGILL, SIGTRAP, SIGSEGV, SIGBUS, SIGFPE, SIGABRT};
        for (size_t i = 0; i < sizeof caught / sizeof caught[0]; ++i) signal(caught[i], SIG_DFL);
        alarm(30); /* a breach the core misses must not hang the suite */
        breach();
        _exit(0);
    }
    int status = 0;
    assert_int_equal(waitpid(child, &status, 0), child);
    return WIFSIGNALED(status) ? WTERMSIG(status) : 0;
}

static void expect_trap(void (*breach)(void))
{
#ifdef DRAPE_NO_ASSERTS
    (void)breach;
    skip();
#else
    const int signal_number = signal_of(breach);
    print_message("  the core trapped with signal %d\n", signal_number);
    assert_true(signal_number == SIGILL || signal_number == SIGTRAP); /* __builtin_trap: ud2, brk */
#endif
}

static void relocate_nothing(void* context, uint32_t owner, unsigned char* payload)
{
    (void)context;
    (void)owner;
    (void)payload;
}

static void pool_with_two_blocks(memory_pool* pool, unsigned char** a, unsigned char** b)
{
    static void* pool_memory = NULL;
    if (!pool_memory) assert_int_equal(posix_memalign(&pool_memory, MEMORY_ALIGN, 4096), 0);
    memset(pool_memory, 0, 4096);
    drape_memory_pool_init(pool, pool_memory, 4096, relocate_nothing, NULL);
    *a = drape_memory_pool_alloc(pool, 100, 1);
    *b = drape_memory_pool_alloc(pool, 200, 2);
    assert_non_null(*a);
    assert_non_null(*b);
}

static void free_twice(void)
{
    memory_pool pool;
    unsigned char *a, *b;
    pool_with_two_blocks(&pool, &a, &b);
    drape_memory_pool_free(&pool, a);
    drape_memory_pool_free(&pool, a);
}

static void free_after_a_scribbled_header(void)
{
    memory_pool pool;
    unsigned char *a, *b;
    pool_with_two_blocks(&pool, &a, &b);
    memset(b - 8, 0x5a, 8); /* a buffer overrun from block a reaches into block b's header */
    drape_memory_pool_free(&pool, a);
}

static void free_a_pointer_the_pool_never_gave(void)
{
    memory_pool pool;
    unsigned char *a, *b;
    pool_with_two_blocks(&pool, &a, &b);
    drape_memory_pool_free(&pool, b + 16);
}

static void pool_free_list_breaches_trap(void** state)
{
    (void)state;
    /* The unbroken case runs clean, so the traps below are the breaches' doing. */
    memory_pool pool;
    unsigned char *a, *b;
    pool_with_two_blocks(&pool, &a, &b);
    drape_memory_pool_free(&pool, a);
    drape_memory_pool_free(&pool, b);
    assert_int_equal(pool.top, 0);
    assert_int_equal(pool.live_bytes, 0);
    expect_trap(free_twice);
    expect_trap(free_after_a_scribbled_header);
    expect_trap(free_a_pointer_the_pool_never_gave);
}

static void release_a_list_that_loops(void)
{
    constraint_record records[4];
    constraint_store store;
    constraint_list list = {0, 0, 0};
    drape_constraints_init(&store, records, 4);
    constraint_record* first = drape_constraints_append(&store, &list);
    drape_constraints_append(&store, &list);
    first->next = list.head; /* a stray write links the list back onto itself */
    drape_constraints_release(&store, &list);
}

static void release_a_list_twice(void)
{
    constraint_record records[4];
    constraint_store store;
    constraint_list list = {0, 0, 0};
    drape_constraints_init(&store, records, 4);
    drape_constraints_append(&store, &list);
    const constraint_list copy = list; /* a stale copy of the list, released after the list itself */
    drape_constraints_release(&store, &list);
    constraint_list stale = copy;
    drape_constraints_release(&store, &stale);
}

static void constraint_list_breaches_trap(void** state)
{
    (void)state;
    constraint_record records[4];
    constraint_store store;
    constraint_list list = {0, 0, 0};
    drape_constraints_init(&store, records, 4);
    for (int i = 0; i < 4; ++i) assert_non_null(drape_constraints_append(&store, &list));
    assert_null(drape_constraints_append(&store, &list));
    assert_int_equal(list.count, 4);
    drape_constraints_release(&store, &list);
    assert_int_equal(store.used, 0);
    expect_trap(release_a_list_that_loops);
    expect_trap(release_a_list_twice);
}

/* A task system that hands the core one band more than it asked for. */
static void* overreaching_enqueue(drape_task_fn* task, int32_t count, int32_t min_range, void* context, void* user)
{
    (void)min_range;
    (void)user;
    task(0, count + 1, 0, context);
    return NULL;
}

static void finish_nothing(void* token, void* user)
{
    (void)token;
    (void)user;
}

static void step_with_an_overreaching_task_system(void)
{
    drape_world_def def = drape_default_world_def();
    def.enqueue_task = overreaching_enqueue;
    def.finish_task = finish_nothing;
    test_world tw;
    if (test_world_make(&tw, &def) != 0) _exit(2);
    drape_surface_def sdef = drape_default_surface_def();
    sdef.resolution[0] = 8;
    sdef.resolution[1] = 80; /* 5 bands: shared out band by band */
    drape_surface_id id;
    if (drape_surface_create(tw.world, &sdef, &id) != DRAPE_OK) _exit(2);
    drape_world_step(tw.world, 1e-4f);
    _exit(0);
}

static void band_range_breach_traps(void** state)
{
    (void)state;
    expect_trap(step_with_an_overreaching_task_system);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(pool_free_list_breaches_trap),
        cmocka_unit_test(constraint_list_breaches_trap),
        cmocka_unit_test(band_range_breach_traps),
    };
    return cmocka_run_group_tests_name("asserts", tests, NULL, NULL);
}
