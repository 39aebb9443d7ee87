/* Step cost per node: how it scales with the grid, and what each effect costs.
 *
 *   bench_scaling [--quick] [--full] [--runs N] [--sizes 8,16,...] [--effects-sizes 100,500]
 *
 * 1. The full model ("euler", dt 0.001; metric, curvature, coupling, damping, viscous fluid with
 *    wind, the top row pinned, point forces on the middle row, gravity) on N x N grids from 8 x 8
 *    to 1000 x 1000: ns per node-step, the ratio to the cheapest size (the target is within 2x)
 *    and the GFLOP/s that the flop count of one node-step (FLOPS_PER_NODE_STEP below) gives,
 *    against the vector peak read from /proc/cpuinfo.
 * 2. By effect set, cumulative: gravity + metric, + curvature, + coupling, + damping, + fluid,
 *    + pins, + point forces; each effect's own cost is the difference from the set before.
 * 3. "An effect absent from the scene costs nothing": gravity + metric with every other
 *    effect's parameter written as zero (Psi, Theta, gamma and the fluid's viscosity 0, the wind
 *    still set) against the same surface without them; and, apart, what constraint records that
 *    do nothing cost (a zero point force on every node of a row, a pin row whose interval is
 *    empty).
 *
 * The grid spacing is fixed (h = 0.1 on every size, the sheet grows with N), so one material is
 * stable at dt = 0.001 on every grid: density 0.2, Phi 30 (the explicit limit of the metric term,
 * about h sqrt(mu / (8 Phi)) = 2.9e-3 s, leaves a margin near 3, like the paper's scenes at the
 * same spacing), Psi 0.05, Theta 0.02, gamma 0.2. Every timed segment starts from rest (the reset
 * is not timed) and lasts at most 500 steps, so no size runs long enough to drift far from the
 * regime it measures; every guard rejection (drape_surface_info.rejected_steps) is reported.
 * Medians of several runs; the configurations are measured round-robin inside each run, so a
 * slow spell of the shared machine spreads over all of them. Times are the process's CPU time
 * (CLOCK_PROCESS_CPUTIME_ID; one thread), which a busy shared machine disturbs far less than the
 * wall clock.
 * DRAPE_BENCH_QUICK=1 (set by samples/bench/bench.mk for `make bench`) or --quick does fewer
 * node-steps per sample. */
#include <drape/drape.h>

#include "bench_timing.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

/* Floating-point operations of one node-step of the full model at the source level (each add,
 * multiply, divide, square root and negation counted once; comparisons, selects and
 * multiplications by a literal 1 not), counted by hand at commit 75a3c26 in src/model.c and
 * src/geometry.h (stress 300 with the energy, gather 69), src/effects.c (gravity 7, damping 7,
 * fluid 16), src/scheme_explicit.c (Euler 13) and the guard in src/stability.c (two passes of 26):
 * see the README, "Flops per node-step". Recount when the kernels gain or lose operations. */
#define FLOPS_PER_NODE_STEP 464.0
/* The same count without the guard's two passes over the state. */
#define FLOPS_PER_NODE_STEP_KERNEL 412.0

#define MAX_RUNS 31
#define MAX_SIZES 16
#define SEGMENT_STEPS 500
#define SPACING 0.1f
#define DT 0.001f

enum {
    E_CURVATURE = 1 << 0,
    E_COUPLING = 1 << 1,
    E_DAMPING = 1 << 2,
    E_FLUID = 1 << 3,
    E_PINS = 1 << 4,
    E_FORCES = 1 << 5,
    E_ZERO_PARAMETERS = 1 << 6, /* the parameters of absent effects written as zero, wind set */
    E_IDLE_RECORDS = 1 << 7,    /* zero forces on a row, a pin row with an empty interval */
    E_FULL = E_CURVATURE | E_COUPLING | E_DAMPING | E_FLUID | E_PINS | E_FORCES
};

typedef struct config {
    const char* name;
    uint32_t effects;
} config;



static double median(const double* v, int count)
{
    double sorted[MAX_RUNS];
    memcpy(sorted, v, sizeof(double) * (size_t)count);
    return drape_bench_median(sorted, count);
}

/* One configuration, built once and sampled round-robin with the others. */
typedef struct bench_case {
    int32_t size;
    uint32_t effects;
    void* memory;
    drape_world* world;
    drape_surface_id id;
    drape_real* rest;
    drape_real* zero;
    double samples[MAX_RUNS];
    double median;
    int32_t rejected, failed;
} bench_case;

static void case_close(bench_case* c)
{
    if (c->world) drape_world_destroy(c->world);
    free(c->memory);
    free(c->rest);
    free(c->zero);
    c->world = NULL;
    c->memory = c->rest = c->zero = NULL;
}

static int case_open(bench_case* c, int32_t size, uint32_t effects)
{
    memset(c, 0, sizeof *c);
    c->size = size;
    c->effects = effects;
    const int32_t nodes = size * size;
    drape_world_def wdef = drape_default_world_def();
    wdef.surface_capacity = 1;
    wdef.node_capacity = (uint32_t)nodes;
    wdef.constraint_capacity = (uint32_t)(4 * size + 16);
    if (effects & E_FLUID) wdef.fluid_viscosity = 0.2f;
    if (effects & (E_FLUID | E_ZERO_PARAMETERS)) {
        wdef.fluid_velocity[0] = 2;
        wdef.fluid_velocity[2] = 1;
    }
    const size_t bytes = drape_world_memory_size(&wdef);
    if (bytes == 0 || posix_memalign(&c->memory, DRAPE_MEMORY_ALIGNMENT, bytes) != 0) return 1;
    if (drape_world_create(&wdef, c->memory, bytes, &c->world) != DRAPE_OK) {
        c->world = NULL;
        case_close(c);
        return 1;
    }
    drape_surface_def def = drape_default_surface_def();
    def.resolution[0] = def.resolution[1] = size;
    def.size[0] = def.size[1] = SPACING * (drape_real)(size - 1);
    def.integrator = DRAPE_INTEGRATOR_EULER;
    def.substeps = 1;
    def.sleep_speed = 0; /* measure the steps, not the sleep */
    drape_material* mat = &def.material;
    mat->density = 0.2f;
    mat->damping = (effects & E_DAMPING) ? 0.2f : 0;
    for (int e = 0; e < 3; ++e) {
        mat->metric[e] = 30;
        mat->curvature[e] = (effects & E_CURVATURE) ? 0.05f : 0;
        mat->coupling[e] = (effects & E_COUPLING) ? 0.02f : 0;
    }
    int failed = drape_surface_create(c->world, &def, &c->id) != DRAPE_OK;
    for (int32_t k = 0; k < size && !failed; ++k) {
        if (effects & E_PINS) {
            drape_pin_def pin = drape_default_pin_def();
            pin.node[0] = k;
            pin.node[1] = size - 1;
            failed |= drape_surface_add_pin(c->world, c->id, &pin) != DRAPE_OK;
        }
        if (effects & E_FORCES) {
            drape_force_def force = drape_default_force_def();
            force.node[0] = k;
            force.node[1] = size / 2;
            force.force[2] = 0.005f;
            failed |= drape_surface_add_force(c->world, c->id, &force) != DRAPE_OK;
        }
        if (effects & E_IDLE_RECORDS) {
            drape_force_def force = drape_default_force_def(); /* zero force, whole run */
            force.node[0] = k;
            force.node[1] = size / 2;
            failed |= drape_surface_add_force(c->world, c->id, &force) != DRAPE_OK;
            drape_pin_def pin = drape_default_pin_def();
            pin.node[0] = k;
            pin.node[1] = size - 1;
            pin.until = 0; /* [0, 0): never held */
            failed |= drape_surface_add_pin(c->world, c->id, &pin) != DRAPE_OK;
        }
    }
    c->rest = malloc(sizeof(drape_real) * 3 * (size_t)nodes);
    c->zero = calloc(3 * (size_t)nodes, sizeof(drape_real));
    failed |= !c->rest || !c->zero;
    if (!failed) failed |= drape_surface_get_rest_positions(c->world, c->id, c->rest, 3 * (size_t)nodes) != DRAPE_OK;
    if (failed) case_close(c);
    return failed;
}

/* One sample: at least 5 steps and about node_steps node-steps, in segments that start from
 * rest (the reset is not timed); returns ns per node-step, or a negative number on failure. */
static double case_sample(bench_case* c, long node_steps)
{
    const int32_t nodes = c->size * c->size;
    long steps = node_steps / nodes;
    if (steps < 5) steps = 5;
    double elapsed = 0;
    int failed = 0;
    for (long done = 0; done < steps && !failed;) {
        const long segment = steps - done < SEGMENT_STEPS ? steps - done : SEGMENT_STEPS;
        failed |= drape_surface_set_positions(c->world, c->id, c->rest, 3 * (size_t)nodes) != DRAPE_OK;
        failed |= drape_surface_set_velocities(c->world, c->id, c->zero, 3 * (size_t)nodes) != DRAPE_OK;
        const double start = drape_bench_cpu_seconds();
        for (long i = 0; i < segment && !failed; ++i) failed |= drape_world_step(c->world, DT) != DRAPE_OK;
        elapsed += drape_bench_cpu_seconds() - start;
        done += segment;
    }
    drape_surface_info info;
    if (drape_surface_get_info(c->world, c->id, &info) == DRAPE_OK) {
        c->rejected = info.rejected_steps;
        c->failed = info.failed_steps;
    }
    return failed ? -1 : elapsed * 1e9 / ((double)steps * (double)nodes);
}

/* Builds every case, samples them round-robin `runs` times, keeps the medians, frees them. */
static int measure_cases(bench_case* cases, const int32_t* sizes, const uint32_t* effects, int count, int runs,
                         long node_steps)
{
    for (int j = 0; j < count; ++j) {
        if (case_open(&cases[j], sizes[j], effects[j]) != 0) {
            fprintf(stderr, "bench_scaling: cannot build %dx%d (effects 0x%x)\n", (int)sizes[j], (int)sizes[j],
                    (unsigned)effects[j]);
            for (int i = 0; i < j; ++i) case_close(&cases[i]);
            return 1;
        }
    }
    int failed = 0;
    for (int r = 0; r < runs && !failed; ++r) {
        for (int j = 0; j < count && !failed; ++j) {
            cases[j].samples[r] = case_sample(&cases[j], node_steps);
            if (cases[j].samples[r] < 0) {
                fprintf(stderr, "bench_scaling: %dx%d (effects 0x%x): a step failed\n", (int)cases[j].size,
                        (int)cases[j].size, (unsigned)cases[j].effects);
                failed = 1;
            }
        }
    }
    for (int j = 0; j < count; ++j) {
        if (!failed) cases[j].median = median(cases[j].samples, runs);
        case_close(&cases[j]);
    }
    return failed;
}

static const char* guard_note(const bench_case* j)
{
    static char note[96];
    if (j->rejected == 0 && j->failed == 0) return "";
    snprintf(note, sizeof note, "  REJECTED STEPS: %d (failed %d)", (int)j->rejected, (int)j->failed);
    return note;
}

/* The vector peak of one core from /proc/cpuinfo: MHz of the first processor, and whether it
 * has AVX2 (8 float lanes) or only SSE (4); two vector adds or multiplies per cycle, no FMA. */
typedef struct machine {
    double mhz;
    int cores;
    int avx2, fma, avx512;
    char model[128];
} machine;

static void read_machine(machine* m)
{
    memset(m, 0, sizeof *m);
    FILE* f = fopen("/proc/cpuinfo", "r");
    if (!f) return;
    char line[8192];
    while (fgets(line, sizeof line, f)) {
        if (strncmp(line, "processor", 9) == 0) m->cores += 1;
        else if (m->mhz == 0 && strncmp(line, "cpu MHz", 7) == 0) {
            const char* colon = strchr(line, ':');
            if (colon) m->mhz = atof(colon + 1);
        } else if (m->model[0] == 0 && strncmp(line, "model name", 10) == 0) {
            const char* colon = strchr(line, ':');
            if (colon) {
                snprintf(m->model, sizeof m->model, "%s", colon + 2);
                m->model[strcspn(m->model, "\n")] = 0;
            }
        } else if (strncmp(line, "flags", 5) == 0 && m->cores <= 1) {
            m->avx2 = strstr(line, " avx2") != NULL;
            m->fma = strstr(line, " fma") != NULL;
            m->avx512 = strstr(line, " avx512f") != NULL;
        }
    }
    fclose(f);
}

static int parse_sizes(const char* text, int32_t* sizes)
{
    int count = 0;
    while (*text && count < MAX_SIZES) {
        char* end = NULL;
        const long v = strtol(text, &end, 10);
        if (end == text || v < 3 || v > 4096) return -1;
        sizes[count++] = (int32_t)v;
        text = *end == ',' ? end + 1 : end;
        if (*end && *end != ',') return -1;
    }
    return count;
}

/* A small SVG chart: ns per node-step against the grid side (log scale), with the target line
 * at twice the best size's cost. */
static int write_svg(const char* path, const int32_t* sizes, const bench_case* jobs, int count, double best)
{
    FILE* f = fopen(path, "w");
    if (!f) return -1;
    const double width = 640, height = 360, left = 70, right = 20, top = 30, bottom = 50;
    double top_ns = 2.2 * best;
    for (int s = 0; s < count; ++s) top_ns = jobs[s].median * 1.1 > top_ns ? jobs[s].median * 1.1 : top_ns;
    const double lo = log((double)sizes[0]), hi = log((double)sizes[count - 1]);
#define X(side) (left + (width - left - right) * (log((double)(side)) - lo) / (hi - lo > 0 ? hi - lo : 1))
#define Y(ns) (height - bottom - (height - top - bottom) * (ns) / top_ns)
    fprintf(f, "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%.0f\" height=\"%.0f\" font-family=\"sans-serif\" font-size=\"12\">\n", width, height);
    fprintf(f, "<rect width=\"100%%\" height=\"100%%\" fill=\"white\"/>\n");
    fprintf(f, "<text x=\"%.0f\" y=\"18\">drape: ns per node-step of the full model by grid size (euler, one thread)</text>\n", left);
    fprintf(f, "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"black\"/>\n", left, Y(0), width - right, Y(0));
    fprintf(f, "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"black\"/>\n", left, Y(0), left, Y(top_ns));
    fprintf(f, "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"#c33\" stroke-dasharray=\"6 4\"/>\n", left,
            Y(2 * best), width - right, Y(2 * best));
    fprintf(f, "<text x=\"%.1f\" y=\"%.1f\" fill=\"#c33\">2 x best (target)</text>\n", width - right - 110, Y(2 * best) - 4);
    for (int t = 0; t <= 4; ++t) {
        const double ns = top_ns * t / 4;
        fprintf(f, "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"end\">%.0f</text>\n", left - 6, Y(ns) + 4, ns);
    }
    fprintf(f, "<polyline fill=\"none\" stroke=\"#1f5fa8\" stroke-width=\"2\" points=\"");
    for (int s = 0; s < count; ++s) fprintf(f, "%.1f,%.1f ", X(sizes[s]), Y(jobs[s].median));
    fprintf(f, "\"/>\n");
    for (int s = 0; s < count; ++s) {
        fprintf(f, "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"3.5\" fill=\"#1f5fa8\"/>\n", X(sizes[s]), Y(jobs[s].median));
        fprintf(f, "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"middle\">%dx%d</text>\n", X(sizes[s]), height - bottom + 18,
                (int)sizes[s], (int)sizes[s]);
    }
    fprintf(f, "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"middle\">grid (log scale)</text>\n", (left + width - right) / 2,
            height - 10);
    fprintf(f, "<text x=\"14\" y=\"%.1f\" transform=\"rotate(-90 14 %.1f)\" text-anchor=\"middle\">ns per node-step</text>\n",
            (top + height - bottom) / 2, (top + height - bottom) / 2);
    fprintf(f, "</svg>\n");
#undef X
#undef Y
    return fclose(f) == 0 ? 0 : -1;
}

static int env_flag(const char* name)
{
    const char* v = getenv(name);
    return v && *v && strcmp(v, "0") != 0;
}

int main(int argc, char** argv)
{
    int quick = env_flag("DRAPE_BENCH_QUICK"), runs = -1;
    int32_t sizes[MAX_SIZES] = {8, 16, 32, 64, 128, 256, 512, 1000};
    int size_count = 8;
    int32_t effect_sizes[MAX_SIZES] = {100, 500};
    int effect_size_count = 2;
    const char* svg_path = NULL;
    for (int a = 1; a < argc; ++a) {
        if (strcmp(argv[a], "--quick") == 0) quick = 1;
        else if (strcmp(argv[a], "--full") == 0) quick = 0;
        else if (strcmp(argv[a], "--runs") == 0 && a + 1 < argc) runs = atoi(argv[++a]);
        else if (strcmp(argv[a], "--sizes") == 0 && a + 1 < argc) size_count = parse_sizes(argv[++a], sizes);
        else if (strcmp(argv[a], "--effects-sizes") == 0 && a + 1 < argc)
            effect_size_count = parse_sizes(argv[++a], effect_sizes);
        else if (strcmp(argv[a], "--svg") == 0 && a + 1 < argc) svg_path = argv[++a];
        else {
            fprintf(stderr, "usage: bench_scaling [--quick] [--full] [--runs N] [--sizes 8,16,...] "
                            "[--effects-sizes 100,500] [--svg FILE]\n  DRAPE_BENCH_QUICK=1 is the same as --quick\n");
            return 1;
        }
    }
    if (size_count < 0 || effect_size_count < 0) {
        fprintf(stderr, "bench_scaling: sizes are comma-separated integers 3..4096\n");
        return 1;
    }
    if (runs < 0) runs = 5;
    if (runs < 1 || runs > MAX_RUNS) {
        fprintf(stderr, "bench_scaling: --runs must be 1..%d\n", MAX_RUNS);
        return 1;
    }
    const long node_steps = quick ? 600000L : 4000000L, effect_node_steps = quick ? 300000L : 4000000L;

    machine mc;
    read_machine(&mc);
    const int lanes = mc.avx2 ? 8 : 4;
    const double peak_core = 2.0 * lanes * mc.mhz * 1e-3; /* GFLOP/s */
    /* The library is built with the same code-generation flags as this program (ARCH), and it
     * adds an AVX2 copy of its kernels to an x86 build without AVX2, chosen at run time. */
    const int avx2_kernels = drape_bench_avx2_kernels() == 1;
#if defined(__AVX512F__)
    const int build_lanes = 16;
    const char* build_isa = "AVX-512 (ARCH)";
#elif defined(__AVX2__)
    const int build_lanes = 8;
    const char* build_isa = "AVX2 (ARCH)";
#elif defined(__AVX__)
    const int build_lanes = 8;
    const char* build_isa = "AVX (ARCH)";
#else
    const int build_lanes = avx2_kernels ? 8 : 4;
    const char* build_isa = avx2_kernels ? "AVX2, the kernels' copy chosen at run time (rows of 16 nodes or more; the "
                                           "build's baseline is SSE2)"
                                         : "the build's baseline (SSE2 on x86-64)";
#endif

    printf("bench_scaling: ns per node-step (CPU time), median of %d runs of %ld node-steps each (%ld by effect set)%s; "
           "euler, dt %.4g, h %.2g, one thread, drape_real = %u bytes\n",
           runs, node_steps, effect_node_steps, quick ? " (QUICK)" : "", (double)DT, (double)SPACING, drape_real_size());
    printf("machine: %s, %d logical CPUs, %.0f MHz (/proc/cpuinfo)%s%s%s\n", mc.model[0] ? mc.model : "unknown",
           mc.cores, mc.mhz, mc.avx2 ? ", avx2" : "", mc.fma ? ", fma" : "", mc.avx512 ? ", avx512f" : "");
    printf("peak assumed: %s without FMA contraction = 2 x %d float ops per cycle per core = %.1f GFLOP/s per core "
           "(%.1f for %d cores)\n",
           mc.avx2 ? "AVX2" : "SSE", lanes, peak_core, peak_core * mc.cores, mc.cores);
    printf("this build's vectors: %s, %d float lanes: its own peak is %.1f GFLOP/s per core\n\n", build_isa, build_lanes,
           2.0 * build_lanes * mc.mhz * 1e-3);

    /* 1. sizes */
    static bench_case jobs[MAX_SIZES];
    uint32_t full_effects[MAX_SIZES];
    for (int s = 0; s < size_count; ++s) full_effects[s] = E_FULL;
    if (measure_cases(jobs, sizes, full_effects, size_count, runs, node_steps) != 0) return 1;
    double best = 0;
    for (int s = 0; s < size_count; ++s)
        if (s == 0 || jobs[s].median < best) best = jobs[s].median;
    if (svg_path && write_svg(svg_path, sizes, jobs, size_count, best) != 0)
        fprintf(stderr, "bench_scaling: cannot write %s\n", svg_path);
    printf("1. full model by grid size (target: every size within 2x of the best)\n");
    printf("%11s %8s %12s %8s %8s %9s %7s\n", "grid", "nodes", "ns/node-step", "vs best", "target", "GFLOP/s",
           "% peak");
    for (int s = 0; s < size_count; ++s) {
        const double ns = jobs[s].median, gflops = FLOPS_PER_NODE_STEP / ns;
        printf("%5dx%-5d %8d %12.1f %8.2f %8s %9.2f %6.1f%%%s\n", (int)sizes[s], (int)sizes[s],
               (int)(sizes[s] * sizes[s]), ns, ns / best, ns / best <= 2 ? "ok" : "OVER 2x", gflops,
               100 * gflops / peak_core, guard_note(&jobs[s]));
    }
    printf("(GFLOP/s = %.0f flops per node-step, the hand count of the full model with the guard, / ns per "
           "node-step; %.0f without the guard)\n\n",
           FLOPS_PER_NODE_STEP, FLOPS_PER_NODE_STEP_KERNEL);

    /* 2. and 3. effects */
    static const config sets[] = {
        {"gravity + metric", 0},
        {"+ curvature (Psi)", E_CURVATURE},
        {"+ coupling (Theta)", E_CURVATURE | E_COUPLING},
        {"+ damping", E_CURVATURE | E_COUPLING | E_DAMPING},
        {"+ fluid (nu, wind)", E_CURVATURE | E_COUPLING | E_DAMPING | E_FLUID},
        {"+ pins (top row)", E_CURVATURE | E_COUPLING | E_DAMPING | E_FLUID | E_PINS},
        {"+ point forces (a row)", E_FULL},
        {"metric, zero-valued rest", E_ZERO_PARAMETERS},
        {"metric + idle records", E_IDLE_RECORDS},
    };
    const int set_count = (int)(sizeof sets / sizeof sets[0]);
    const int cumulative = 7;
    for (int z = 0; z < effect_size_count; ++z) {
        const int32_t size = effect_sizes[z];
        int32_t set_sizes[MAX_SIZES];
        uint32_t set_effects[MAX_SIZES];
        for (int c = 0; c < set_count; ++c) {
            set_sizes[c] = size;
            set_effects[c] = sets[c].effects;
        }
        if (measure_cases(jobs, set_sizes, set_effects, set_count, runs, effect_node_steps) != 0) return 1;
        const double full = jobs[cumulative - 1].median, lean = jobs[0].median;
        printf("2. by effect set, %dx%d (cumulative; each effect's own cost = difference from the line above)\n",
               (int)size, (int)size);
        printf("%-26s %12s %11s %10s\n", "effects", "ns/node-step", "own cost", "% of full");
        for (int c = 0; c < cumulative; ++c) {
            const double own = c == 0 ? jobs[c].median : jobs[c].median - jobs[c - 1].median;
            printf("%-26s %12.1f %11.1f %9.1f%%%s\n", sets[c].name, jobs[c].median, own, 100 * own / full,
                   guard_note(&jobs[c]));
        }
        printf("3. absent effects, %dx%d: baseline gravity + metric = %.1f ns/node-step\n", (int)size, (int)size, lean);
        printf("   Psi = Theta = gamma = nu = 0 written out, wind (2, 0, 1) set: %.1f ns/node-step, ratio %.3f "
               "(1 = costs nothing)%s\n",
               jobs[7].median, jobs[7].median / lean, guard_note(&jobs[7]));
        printf("   plus %d zero point forces and %d pins with an empty interval: %.1f ns/node-step, ratio %.3f, "
               "%+.1f ns per record-step%s\n\n",
               (int)size, (int)size, jobs[8].median, jobs[8].median / lean,
               (jobs[8].median - lean) * (double)size * (double)size / (2.0 * size), guard_note(&jobs[8]));
    }
    return 0;
}
