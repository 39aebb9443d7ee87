/* Helpers shared by the CMocka suites: a world in a malloc'd block, and small array tools. */
#ifndef DRAPE_TEST_SUPPORT_H
#define DRAPE_TEST_SUPPORT_H

#include <drape/drape.h>

#include <math.h>
#include <stdio.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

/// 0 when DRAPE_TEST_THREADS=0 asks the suites to leave out their runs with the thread pool
/// (tests/dist/check_targets.sh sets it under qemu-user, where the pool's spinning threads crawl:
/// one such test took minutes there); else 1. The runs without threads are checked either way.
static inline int test_threads_wanted(void)
{
    const char* value = getenv("DRAPE_TEST_THREADS");
    return !(value != NULL && strcmp(value, "0") == 0);
}

/// 1 in the sanitizer build (make SANITIZE=1 test runs the suites with DRAPE_BUILD=build/sanitize),
/// where the long runs take ten to thirty times as long: they shorten themselves there, since
/// repeating the same steps finds no further memory or undefined-behaviour error.
static inline int test_sanitized(void)
{
    const char* build = getenv("DRAPE_BUILD");
    return build != NULL && strstr(build, "sanitize") != NULL;
}

/// A world and the block it lives in.
typedef struct test_world {
    drape_world* world;
    void* memory;
    size_t bytes;
} test_world;

/// Makes a world for def in a fresh aligned block of exactly drape_world_memory_size bytes.
static inline int test_world_make(test_world* tw, const drape_world_def* def)
{
    tw->bytes = drape_world_memory_size(def);
    tw->memory = NULL;
    tw->world = NULL;
    if (tw->bytes == 0) return -1;
    if (posix_memalign(&tw->memory, DRAPE_MEMORY_ALIGNMENT, tw->bytes) != 0) return -1;
    return drape_world_create(def, tw->memory, tw->bytes, &tw->world) == DRAPE_OK ? 0 : -1;
}

/// Ends the world and frees its block.
static inline void test_world_free(test_world* tw)
{
    if (tw->world) drape_world_destroy(tw->world);
    free(tw->memory);
    tw->world = NULL;
    tw->memory = NULL;
}

/// A deterministic pseudo-random number in [-1, 1) (xorshift64*), from and advancing *state.
static inline double test_random(uint64_t* state)
{
    uint64_t x = *state;
    x ^= x >> 12;
    x ^= x << 25;
    x ^= x >> 27;
    *state = x;
    return (double)((x * 0x2545F4914F6CDD1Dull) >> 11) / 4503599627370496.0 - 1.0;
}

/// Largest absolute value of count reals.
static inline double test_max_abs(const drape_real* v, size_t count)
{
    double best = 0;
    for (size_t i = 0; i < count; ++i) best = fabs((double)v[i]) > best ? fabs((double)v[i]) : best;
    return best;
}

/// The bytes of a file in a fresh malloc'd block, or NULL if it cannot be read. With terminate
/// the block has one more byte, a '\0'; without, it is exactly the file's size (at least 1 byte),
/// so that AddressSanitizer catches any read past the text.
static inline char* test_read_file(const char* path, size_t* length, int terminate)
{
    *length = 0;
    FILE* f = fopen(path, "rb");
    if (!f) return NULL;
    char* data = NULL;
    long size = -1;
    if (fseek(f, 0, SEEK_END) == 0) size = ftell(f);
    if (size >= 0 && fseek(f, 0, SEEK_SET) == 0) data = (char*)malloc((size_t)size + (terminate ? 1 : 0) + (size == 0));
    if (data && fread(data, 1, (size_t)size, f) != (size_t)size) {
        free(data);
        data = NULL;
    }
    fclose(f);
    if (!data) return NULL;
    if (terminate) data[size] = '\0';
    *length = (size_t)size;
    return data;
}

#endif
