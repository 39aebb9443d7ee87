/* The paper's Table 1 on this machine: T (seconds for 20000 iterations) and t (seconds per
 * iteration) for its six scenes, loaded from the samples/scenes files through the scene loader,
 * next to the paper's own numbers (AMD 3 GHz, 2006; docs/performance.md has both).
 *
 *   bench_table1 [--quick] [--full] [--runs N] [--iterations N] [--scenes DIR]
 *
 * Full mode (the default) runs each scene's own iteration count (20000). --quick, or the
 * environment variable DRAPE_BENCH_QUICK=1 (which samples/bench/bench.mk sets for `make bench`),
 * runs the first 1000 iterations (1/20) and scales T by 20; the output says which. Each run rebuilds
 * the scene's world from the parsed file, so every run times the same trajectory; the table
 * prints medians over the runs and, as the in-process baseline, each scene's ns per
 * node-iteration against the cheapest scene's. T is the process's CPU time
 * (CLOCK_PROCESS_CPUTIME_ID, one thread), which a busy shared machine disturbs far less than the
 * wall clock (the paper's T was elapsed time on a machine of its own); the wall-clock median is
 * printed beside it. */
#include <drape/drape.h>
#include <drape/drape_scene.h>

#include "bench_timing.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define MAX_RUNS 31
/* --quick runs 1 / QUICK_FRACTION of each scene's iterations. */
#define QUICK_FRACTION 20

typedef struct paper_row {
    const char* file;   /* samples/scenes/<file>.json */
    const char* label;
    int32_t nodes;      /* the paper's node count */
    double T;           /* the paper's seconds for 20000 iterations */
    double t;           /* the paper's seconds per iteration */
} paper_row;

/* The paper's Table 1 (docs/performance.md). */
static const paper_row paper[] = {
    {"flag8", "flag 8x8 (Fig. 11)", 64, 6, 3.00e-4},
    {"flag", "flag 20x20 (Fig. 1a)", 400, 41, 2.05e-3},
    {"photo40", "photo 40x40 (Fig. 13)", 1600, 207, 1.03e-2},
    {"armchair", "armchair 50x50 (Fig. 1b)", 2500, 350, 1.75e-2},
    {"crumpled", "crumpled 60x60 (Fig. 1c)", 3600, 511, 2.55e-2},
    {"curtain", "curtain 100x100 (Fig. 12)", 10000, 1446, 7.23e-2},
};
#define SCENE_COUNT ((int)(sizeof paper / sizeof paper[0]))




/* The whole file, NUL-terminated, in a malloc'd block; NULL on failure. */
static char* read_text(const char* path, size_t* length)
{
    FILE* f = fopen(path, "rb");
    if (!f) return NULL;
    size_t size = 0, capacity = 4096;
    char* data = malloc(capacity);
    while (data) {
        size += fread(data + size, 1, capacity - 1 - size, f);
        if (size < capacity - 1) break;
        capacity *= 2;
        char* bigger = realloc(data, capacity);
        if (!bigger) free(data);
        data = bigger;
    }
    const int failed = ferror(f);
    fclose(f);
    if (!data || failed) {
        free(data);
        return NULL;
    }
    data[size] = 0;
    *length = size;
    return data;
}

typedef struct loaded_scene {
    char* text;
    void* workspace;
    drape_scene scene;
} loaded_scene;

static int load_scene(const char* path, loaded_scene* out)
{
    memset(out, 0, sizeof *out);
    size_t length = 0, bytes = 0;
    drape_scene_error error;
    out->text = read_text(path, &length);
    if (!out->text) {
        fprintf(stderr, "bench_table1: cannot read %s\n", path);
        return 1;
    }
    drape_scene_result r = drape_scene_workspace_size(out->text, length, &bytes, &error);
    if (r == DRAPE_SCENE_OK) {
        /* malloc's alignment covers DRAPE_SCENE_WORKSPACE_ALIGNMENT. */
        out->workspace = malloc(bytes > 0 ? bytes : 1);
        r = out->workspace ? drape_scene_parse(out->text, length, out->workspace, bytes, &out->scene, &error)
                           : DRAPE_SCENE_ERROR_OUT_OF_MEMORY;
    }
    if (r != DRAPE_SCENE_OK) {
        char line[512];
        drape_scene_format_error(&error, path, line, sizeof line);
        fprintf(stderr, "bench_table1: %s\n", line);
        return 1;
    }
    return 0;
}

typedef struct run_result {
    double seconds;
    double cpu_seconds;
    int32_t rejected;
    int32_t failed;
    int32_t max_substeps;
} run_result;

/* Builds the scene's world afresh and times `iterations` world steps at the scene's dt. */
static int run_scene(const loaded_scene* ls, int64_t iterations, run_result* out)
{
    /* The paper computed every iteration: a cloth that comes to rest must not fall asleep. */
    drape_scene awake = ls->scene;
    awake.surface_def.sleep_speed = 0;
    /* Nor did it test for self-collision, which crumpled.json turns on: Table 1 times the model. */
    awake.surface_def.self_collision = 0;
    const drape_scene* scene = &awake;
    const size_t bytes = drape_world_memory_size(&scene->world_def);
    void* memory = NULL;
    if (bytes == 0 || posix_memalign(&memory, DRAPE_MEMORY_ALIGNMENT, bytes) != 0) return 1;
    drape_world* world = NULL;
    drape_surface_id surface;
    drape_scene_error error;
    if (drape_scene_build(scene, memory, bytes, &world, &surface, &error) != DRAPE_SCENE_OK) {
        fprintf(stderr, "bench_table1: build failed: %s\n", error.message);
        free(memory);
        return 1;
    }
    drape_surface_info info;
    const double start = drape_bench_wall_seconds(), cpu_start = drape_bench_cpu_seconds();
    for (int64_t i = 0; i < iterations; ++i) {
        if (drape_world_step(world, scene->time_step) != DRAPE_OK) break;
    }
    out->cpu_seconds = drape_bench_cpu_seconds() - cpu_start;
    out->seconds = drape_bench_wall_seconds() - start;
    drape_surface_get_info(world, surface, &info);
    out->rejected = info.rejected_steps;
    out->failed = info.failed_steps;
    out->max_substeps = info.last_substeps;
    const int short_run = info.iteration != iterations;
    drape_world_destroy(world);
    free(memory);
    return short_run;
}

static int env_flag(const char* name)
{
    const char* v = getenv(name);
    return v && *v && strcmp(v, "0") != 0;
}

static void usage(void)
{
    fprintf(stderr, "usage: bench_table1 [--quick] [--full] [--runs N] [--iterations N] [--scenes DIR]\n"
                    "  DRAPE_BENCH_QUICK=1 in the environment is the same as --quick\n");
}

int main(int argc, char** argv)
{
    int quick = env_flag("DRAPE_BENCH_QUICK");
    int runs = -1;
    long long forced_iterations = 0;
    const char* dir = "samples/scenes";
    for (int a = 1; a < argc; ++a) {
        if (strcmp(argv[a], "--quick") == 0) quick = 1;
        else if (strcmp(argv[a], "--full") == 0) quick = 0;
        else if (strcmp(argv[a], "--runs") == 0 && a + 1 < argc) runs = atoi(argv[++a]);
        else if (strcmp(argv[a], "--iterations") == 0 && a + 1 < argc) forced_iterations = atoll(argv[++a]);
        else if (strcmp(argv[a], "--scenes") == 0 && a + 1 < argc) dir = argv[++a];
        else {
            usage();
            return 1;
        }
    }
    if (runs < 0) runs = quick ? 5 : 3;
    if (runs < 1 || runs > MAX_RUNS) {
        fprintf(stderr, "bench_table1: --runs must be 1..%d\n", MAX_RUNS);
        return 1;
    }

    loaded_scene scenes[SCENE_COUNT];
    for (int s = 0; s < SCENE_COUNT; ++s) {
        char path[1024];
        snprintf(path, sizeof path, "%s/%s.json", dir, paper[s].file);
        if (load_scene(path, &scenes[s]) != 0) return 1;
    }

    /* Iterations actually run per scene, and the factor that scales them to the scene's own count. */
    int64_t run_iterations[SCENE_COUNT];
    double scale[SCENE_COUNT];
    for (int s = 0; s < SCENE_COUNT; ++s) {
        const int64_t full = scenes[s].scene.iterations;
        int64_t it = forced_iterations > 0 ? (int64_t)forced_iterations : (quick ? full / QUICK_FRACTION : full);
        if (it < 1) it = 1;
        run_iterations[s] = it;
        scale[s] = (double)full / (double)it;
    }

    printf("bench_table1: the paper's Table 1 (T = s for 20000 iterations, t = s per iteration)\n");
    if (forced_iterations > 0)
        printf("mode: --iterations %lld per scene, T scaled to the scene's iteration count", forced_iterations);
    else if (quick)
        printf("mode: QUICK (DRAPE_BENCH_QUICK=1 or --quick): the first 1/%d of each run, T scaled x%d", QUICK_FRACTION,
               QUICK_FRACTION);
    else
        printf("mode: FULL: every scene's own 20000 iterations");
    printf("; median of %d runs, CPU time, one thread, drape_real = %u bytes, drape %u.%u.%u\n", runs,
           drape_real_size(), drape_version() >> 16, (drape_version() >> 8) & 255u, drape_version() & 255u);
    printf("paper: AMD 3 GHz (2006). ours: this machine, sleep off (every iteration computed). "
           "ratio = paper / ours (> 1: we are faster)\n\n");

    /* Round-robin over the scenes inside each run, so that a slow spell of the shared machine
     * spreads over all of them rather than landing on one. */
    double seconds[SCENE_COUNT][MAX_RUNS], wall[SCENE_COUNT][MAX_RUNS], busy[SCENE_COUNT][MAX_RUNS];
    int32_t rejected[SCENE_COUNT], failed[SCENE_COUNT], substeps[SCENE_COUNT];
    memset(rejected, 0, sizeof rejected);
    memset(failed, 0, sizeof failed);
    memset(substeps, 0, sizeof substeps);
    for (int r = 0; r < runs; ++r) {
        for (int s = 0; s < SCENE_COUNT; ++s) {
            run_result rr;
            if (run_scene(&scenes[s], run_iterations[s], &rr) != 0) {
                fprintf(stderr, "bench_table1: %s stopped early (a step failed)\n", paper[s].file);
                return 1;
            }
            seconds[s][r] = rr.cpu_seconds * scale[s];
            wall[s][r] = rr.seconds * scale[s];
            busy[s][r] = rr.seconds > 0 ? rr.cpu_seconds / rr.seconds : 1;
            if (rr.rejected > rejected[s]) rejected[s] = rr.rejected;
            if (rr.failed > failed[s]) failed[s] = rr.failed;
            if (rr.max_substeps > substeps[s]) substeps[s] = rr.max_substeps;
        }
    }

    double T[SCENE_COUNT], ns[SCENE_COUNT], best_ns = 0;
    for (int s = 0; s < SCENE_COUNT; ++s) {
        const drape_surface_def* d = &scenes[s].scene.surface_def;
        const double nodes = (double)d->resolution[0] * (double)d->resolution[1];
        T[s] = drape_bench_median(seconds[s], runs);
        ns[s] = T[s] / (double)scenes[s].scene.iterations / nodes * 1e9;
        if (s == 0 || ns[s] < best_ns) best_ns = ns[s];
    }
    printf("%-26s %6s %9s %7s %7s %10s %9s %11s %11s %6s %8s %8s %5s\n", "scene", "nodes", "T ours", "T paper", "paper/",
           "t ours", "t paper", "ns/node-it", "ns/node-it", "vs", "sim s /", "T ours", "cpu/");
    printf("%-26s %6s %9s %7s %7s %10s %9s %11s %11s %6s %8s %8s %5s\n", "", "", "(s)", "(s)", "ours", "(s)", "(s)", "ours",
           "paper", "best", "cpu s", "wall (s)", "wall");
    double total_ours = 0, total_paper = 0;
    for (int s = 0; s < SCENE_COUNT; ++s) {
        const drape_scene* sc = &scenes[s].scene;
        const int32_t nodes = sc->surface_def.resolution[0] * sc->surface_def.resolution[1];
        const double t = T[s] / (double)sc->iterations;
        const double simulated = (double)sc->iterations * (double)sc->time_step;
        total_ours += T[s];
        total_paper += paper[s].T;
        printf("%-26s %6d %9.3f %7.0f %7.1f %10.3e %9.2e %11.1f %11.0f %6.2f %8.2f %8.3f %5.2f\n", paper[s].label,
               (int)nodes, T[s], paper[s].T, paper[s].T / T[s], t, paper[s].t, ns[s], paper[s].t / paper[s].nodes * 1e9,
               ns[s] / best_ns, simulated / T[s], drape_bench_median(wall[s], runs), drape_bench_median(busy[s], runs));
        if (nodes != paper[s].nodes)
            printf("  note: the scene file has %d nodes, the paper's row %d\n", (int)nodes, (int)paper[s].nodes);
        if (rejected[s] || failed[s])
            printf("  note: %d steps rejected by the guard, %d failed (numbers include the retries)\n", (int)rejected[s],
                   (int)failed[s]);
        if (substeps[s] > 1) printf("  note: the last step took %d substeps\n", (int)substeps[s]);
    }
    printf("%-26s %6s %9.3f %7.0f %7.1f\n", "all six", "", total_ours, total_paper, total_paper / total_ours);
    printf("(T and t: CPU time; sim s / cpu s > 1: faster than real time; cpu/wall < 1: the process waited for a shared "
           "CPU)\n");

    for (int s = 0; s < SCENE_COUNT; ++s) {
        free(scenes[s].workspace);
        free(scenes[s].text);
    }
    return 0;
}
