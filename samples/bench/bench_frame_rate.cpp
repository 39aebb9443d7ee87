/* What accuracy costs at game rates (issue 15, item 6): drape's integrators at the steps a game
 * would use, against Bullet's btSoftBody in the same run when libbullet-dev is installed.
 *
 *   bench_frame_rate [--quick] [--runs N] [--seconds S] [--svg FILE] [--only TEXT] [--configs TEXT]
 *                    [--newton-tolerance T] [--solver-tolerance T] [--newton-iterations N] [--solver-iterations N]
 *                    [--scheme S]
 *
 * (--only runs the scenes whose name contains TEXT, --configs the drape rows whose name contains
 * TEXT besides the reference; the implicit settings replace those of every implicit row, --scheme S
 * their implicit_scheme, DRAPE_IMPLICIT_*: 0 backward Euler, 1 BDF2, 2 projected, 3 BDF2 projected.)
 *
 * Scenes: the hanging square (1.5 m, density 0.2, metric 1000, curvature 0.001, undamped) hung
 * from the two corners of one edge and released horizontal, so that it swings down, at 32 x 32,
 * 64 x 64 and 100 x 100; and the 48 x 48 cape (1 x 1.2 m, the same material) hanging from its top
 * row, which a walking shoulder carries (samples/scenes/cape_walk.json's keys: drape through
 * drape_surface_set_pin_targets, Bullet by moving its massless top row). Per configuration, over S simulated seconds (default 2):
 * CPU ms per simulated second (median of N runs), mean and 99th-percentile edge strain
 * |length / rest - 1| over the grid edges, sampled at 10 Hz; energy drift (total energy at the
 * end minus at the start, over the gravity swing M g side / 2; drape only); and the swing: the
 * rms distance of the free edge's middle node from its path in the reference run (drape "euler"
 * with "auto" substeps, the explicit stability limit), over the same samples, in mm. */
#include <drape/drape.h>

#include "cape_walk.h"

#ifdef DRAPE_HAVE_BULLET
#include <BulletSoftBody/btSoftBody.h>
#include <BulletSoftBody/btSoftBodyHelpers.h>
#include <BulletSoftBody/btSoftBodyRigidBodyCollisionConfiguration.h>
#include <BulletSoftBody/btSoftRigidDynamicsWorld.h>
#include <btBulletDynamicsCommon.h>

#include "bullet_world.h"
#endif

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <time.h>
#include <vector>

namespace {

const double kHz = 60.0;

double now_seconds()
{
    timespec t;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

double median(std::vector<double> v)
{
    std::sort(v.begin(), v.end());
    const size_t n = v.size();
    return n == 0 ? 0 : (n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]));
}

struct Scene {
    const char* name;
    int m, n;
    double width, height;
    bool cape; ///< hangs from its top row (vertical); else the square released horizontal from two corners
};

struct Samples {
    std::vector<double> strains;  ///< every edge at every sample
    std::vector<double> track;    ///< x y z of the free edge's middle node at every sample
    double energy_drift = 0;
    double drift_max = -1e300; ///< the highest energy drift of the samples (drape only)
    bool has_energy = false;
    bool failed = false;
};

void sample_strains(const std::vector<double>& x, const std::vector<double>& rest, int m, int n, Samples* out)
{
    auto edge = [&](int a, int b) {
        double len = 0, len0 = 0;
        for (int c = 0; c < 3; ++c) {
            const double d = x[3 * a + c] - x[3 * b + c], d0 = rest[3 * a + c] - rest[3 * b + c];
            len += d * d;
            len0 += d0 * d0;
        }
        out->strains.push_back(std::fabs(std::sqrt(len) / std::sqrt(len0) - 1));
    };
    for (int l = 0; l < n; ++l)
        for (int k = 0; k < m; ++k) {
            if (k + 1 < m) edge(k + m * l, k + 1 + m * l);
            if (l + 1 < n) edge(k + m * l, k + m * (l + 1));
        }
}

/* The free edge's middle node, l = n - 1 (the square's pins and the cape's top row are at l = 0). */
int tracked_node(const Scene& sc) { return sc.m / 2 + sc.m * (sc.n - 1); }

/* ---- drape ---- */

struct DrapeConfig {
    const char* name;
    int32_t integrator;
    int32_t substeps; ///< or DRAPE_SUBSTEPS_AUTO
    bool tethers;
    float newton_tolerance;    ///< implicit: 0 keeps the default (1e-2)
    int32_t newton_iterations; ///< implicit: 0 keeps the default (10)
    float solver_tolerance;    ///< implicit: 0 keeps the study's 0.05
    int32_t scheme;            ///< implicit: DRAPE_IMPLICIT_* (0: backward Euler)
};

/* Implicit's settings from the command line, for every implicit row (0: the row's own). */
struct ImplicitOverride {
    double newton_tolerance = 0, solver_tolerance = 0;
    int newton_iterations = 0, solver_iterations = 0;
    int scheme = -1; ///< --scheme: DRAPE_IMPLICIT_* for every implicit row (-1: the row's own)
};
ImplicitOverride g_implicit;

double run_drape(const Scene& sc, const DrapeConfig& cfg, double seconds, Samples* out)
{
    drape_world_def wdef = drape_default_world_def();
    wdef.node_capacity = (uint32_t)(sc.m * sc.n);
    wdef.constraint_capacity = (uint32_t)(sc.m + 4);
    const size_t bytes = drape_world_memory_size(&wdef);
    void* memory = nullptr;
    if (posix_memalign(&memory, DRAPE_MEMORY_ALIGNMENT, bytes) != 0) return -1;
    drape_world* world = nullptr;
    drape_world_create(&wdef, memory, bytes, &world);
    drape_surface_def def = drape_default_surface_def();
    def.resolution[0] = sc.m;
    def.resolution[1] = sc.n;
    def.size[0] = (drape_real)sc.width;
    def.size[1] = (drape_real)sc.height;
    def.material.density = 0.2f;
    def.material.damping = 0;
    for (int a = 0; a < 3; ++a) {
        def.material.metric[a] = 1000;
        def.material.curvature[a] = 0.001f;
        def.material.coupling[a] = 0;
    }
    if (sc.cape) {
        def.origin[0] = (drape_real)(-sc.width / 2);
        def.origin[1] = (drape_real)sc.height;
        def.axis2[1] = -1; /* l runs down from the top row */
    } else {
        def.axis2[1] = 0;
        def.axis2[2] = 1;
    }
    def.integrator = cfg.integrator;
    def.substeps = cfg.substeps;
    def.max_substeps = 100000;
    def.sleep_speed = 0;
    /* Inexact Newton: CG to 5 % a Newton step (docs/implicit.md). */
    if (cfg.integrator == DRAPE_INTEGRATOR_IMPLICIT) {
        def.solver_tolerance = cfg.solver_tolerance > 0 ? cfg.solver_tolerance : 0.05f;
        if (cfg.newton_tolerance > 0) def.newton_tolerance = cfg.newton_tolerance;
        if (cfg.newton_iterations > 0) def.newton_iterations = cfg.newton_iterations;
        if (g_implicit.newton_tolerance > 0) def.newton_tolerance = (drape_real)g_implicit.newton_tolerance;
        if (g_implicit.solver_tolerance > 0) def.solver_tolerance = (drape_real)g_implicit.solver_tolerance;
        if (g_implicit.newton_iterations > 0) def.newton_iterations = g_implicit.newton_iterations;
        if (g_implicit.solver_iterations > 0) def.solver_iterations = g_implicit.solver_iterations;
        def.implicit_scheme = g_implicit.scheme >= 0 ? g_implicit.scheme : cfg.scheme;
    }
    def.tethers = cfg.tethers ? 1 : 0;
    drape_surface_id id;
    drape_surface_create(world, &def, &id);
    drape_pin_def pin = drape_default_pin_def();
    if (sc.cape) {
        for (int k = 0; k < sc.m; ++k) {
            pin.node[0] = k;
            drape_surface_add_pin(world, id, &pin);
        }
    } else {
        drape_surface_add_pin(world, id, &pin);
        pin.node[0] = sc.m - 1;
        drape_surface_add_pin(world, id, &pin);
    }
    const size_t count = 3 * (size_t)sc.m * (size_t)sc.n;
    std::vector<drape_real> r(count), r0(count);
    std::vector<double> x(count), rest(count);
    drape_surface_get_rest_positions(world, id, r0.data(), count);
    for (size_t i = 0; i < count; ++i) rest[i] = (double)r0[i];
    drape_energy e0;
    drape_surface_get_energy(world, id, &e0);
    const long steps = (long)std::lround(seconds * kHz);
    double busy = 0;
    std::vector<drape_real> targets(3 * (size_t)sc.m);
    for (long step = 1; step <= steps; ++step) {
        if (sc.cape) {
            /* The walking shoulder carries the top row (samples/scenes/cape_walk.json's keys). */
            double offset[3];
            cape_walk_offset((double)step / kHz, offset);
            for (int k = 0; k < sc.m; ++k)
                for (int c = 0; c < 3; ++c) targets[3 * (size_t)k + c] = (drape_real)(rest[3 * (size_t)k + c] + offset[c]);
        }
        const double start = now_seconds();
        if (sc.cape) drape_surface_set_pin_targets(world, id, 0, sc.m, targets.data());
        const drape_result result = drape_world_step(world, (drape_real)(1 / kHz));
        busy += now_seconds() - start;
        if (result != DRAPE_OK) {
            out->failed = true;
            break;
        }
        if (step % 6 == 0) {
            drape_surface_get_positions(world, id, r.data(), count);
            for (size_t i = 0; i < count; ++i) x[i] = (double)r[i];
            sample_strains(x, rest, sc.m, sc.n, out);
            const int node = tracked_node(sc);
            for (int c = 0; c < 3; ++c) out->track.push_back(x[3 * node + c]);
            drape_energy e;
            drape_surface_get_energy(world, id, &e);
            const double swing = 0.2 * sc.width * sc.height * 9.8 * sc.height / 2;
            out->drift_max = std::max(out->drift_max, ((e.kinetic + e.internal + e.gravity) - (e0.kinetic + e0.internal + e0.gravity)) / swing);
        }
    }
    drape_energy e1;
    drape_surface_get_energy(world, id, &e1);
    const double swing = 0.2 * sc.width * sc.height * 9.8 * (sc.cape ? sc.height : sc.height) / 2;
    out->energy_drift = ((e1.kinetic + e1.internal + e1.gravity) - (e0.kinetic + e0.internal + e0.gravity)) / swing;
    out->has_energy = true;
    drape_world_destroy(world);
    free(memory);
    return busy;
}

#ifdef DRAPE_HAVE_BULLET
/* ---- Bullet ---- */

double run_bullet(const Scene& sc, int piterations, double seconds, Samples* out)
{
    BulletWorld bw(-9.8f);
    btSoftRigidDynamicsWorld* world = bw.world;
    btSoftBodyWorldInfo& info = bw.info();
    const btScalar w = (btScalar)sc.width, hgt = (btScalar)sc.height;
    btSoftBody* cloth;
    /* Bullet numbers CreatePatch's nodes like drape's, k + m l, l from corner00 to corner01. */
    if (sc.cape) {
        cloth = btSoftBodyHelpers::CreatePatch(info, btVector3(-w / 2, hgt, 0), btVector3(w / 2, hgt, 0),
                                               btVector3(-w / 2, 0, 0), btVector3(w / 2, 0, 0), sc.m, sc.n, 0, true);
        for (int k = 0; k < sc.m; ++k) cloth->setMass(k, 0);
    } else {
        cloth = btSoftBodyHelpers::CreatePatch(info, btVector3(0, 0, 0), btVector3(w, 0, 0), btVector3(0, 0, hgt),
                                               btVector3(w, 0, hgt), sc.m, sc.n, 1 + 2, true);
    }
    cloth->setTotalMass((btScalar)(0.2 * sc.width * sc.height), false);
    if (sc.cape)
        for (int k = 0; k < sc.m; ++k) cloth->setMass(k, 0);
    cloth->m_cfg.piterations = piterations;
    cloth->generateBendingConstraints(2, cloth->m_materials[0]);
    world->addSoftBody(cloth);
    const size_t count = 3 * (size_t)sc.m * (size_t)sc.n;
    std::vector<double> x(count), rest(count);
    for (int i = 0; i < sc.m * sc.n; ++i)
        for (int c = 0; c < 3; ++c) rest[3 * i + c] = (double)cloth->m_nodes[i].m_x[c];
    const long steps = (long)std::lround(seconds * kHz);
    const btScalar h = (btScalar)(1 / kHz);
    double busy = 0;
    for (long step = 1; step <= steps; ++step) {
        const double start = now_seconds();
        if (sc.cape) {
            /* The top row's nodes have no mass: Bullet moves them where they are put, at the
             * velocity that gets them there over the step. */
            double offset[3];
            cape_walk_offset((double)step / kHz, offset);
            for (int k = 0; k < sc.m; ++k) {
                btSoftBody::Node& node = cloth->m_nodes[k];
                const btVector3 target((btScalar)(rest[3 * k] + offset[0]), (btScalar)(rest[3 * k + 1] + offset[1]),
                                       (btScalar)(rest[3 * k + 2] + offset[2]));
                node.m_v = (target - node.m_x) / h;
                node.m_q = node.m_x;
                node.m_x = target;
            }
        }
        world->stepSimulation(h, 1, h);
        busy += now_seconds() - start;
        if (step % 6 == 0) {
            for (int i = 0; i < sc.m * sc.n; ++i)
                for (int c = 0; c < 3; ++c) x[3 * i + c] = (double)cloth->m_nodes[i].m_x[c];
            sample_strains(x, rest, sc.m, sc.n, out);
            const int node = tracked_node(sc);
            for (int c = 0; c < 3; ++c) out->track.push_back(x[3 * node + c]);
        }
    }
    world->removeSoftBody(cloth);
    delete cloth;
    return busy;
}
#endif

double percentile(std::vector<double> v, double p)
{
    if (v.empty()) return 0;
    std::sort(v.begin(), v.end());
    return v[(size_t)std::floor(p * (double)(v.size() - 1))];
}

double mean(const std::vector<double>& v)
{
    double s = 0;
    for (double x : v) s += x;
    return v.empty() ? 0 : s / (double)v.size();
}

double track_error_mm(const std::vector<double>& a, const std::vector<double>& ref)
{
    const size_t n = std::min(a.size(), ref.size());
    double s = 0;
    for (size_t i = 0; i < n; i += 3) {
        double d = 0;
        for (int c = 0; c < 3; ++c) d += (a[i + c] - ref[i + c]) * (a[i + c] - ref[i + c]);
        s += d;
    }
    return n ? 1000 * std::sqrt(s / (double)(n / 3)) : 0;
}

struct Row {
    std::string scene, config;
    double ms_per_s, mean_strain, p99_strain, drift, track_mm, drift_max;
    bool has_energy, failed;
};

} // namespace

int main(int argc, char** argv)
{
    int runs = 3;
    double seconds = 2;
    const char* svg = nullptr;
    const char* only = nullptr;
    const char* only_config = nullptr;
    bool quick = getenv("DRAPE_BENCH_QUICK") && strcmp(getenv("DRAPE_BENCH_QUICK"), "0") != 0;
    for (int a = 1; a < argc; ++a) {
        if (strcmp(argv[a], "--quick") == 0) quick = true;
        else if (strcmp(argv[a], "--runs") == 0 && a + 1 < argc) runs = atoi(argv[++a]);
        else if (strcmp(argv[a], "--seconds") == 0 && a + 1 < argc) seconds = atof(argv[++a]);
        else if (strcmp(argv[a], "--svg") == 0 && a + 1 < argc) svg = argv[++a];
        else if (strcmp(argv[a], "--only") == 0 && a + 1 < argc) only = argv[++a];
        else if (strcmp(argv[a], "--newton-tolerance") == 0 && a + 1 < argc) g_implicit.newton_tolerance = atof(argv[++a]);
        else if (strcmp(argv[a], "--solver-tolerance") == 0 && a + 1 < argc) g_implicit.solver_tolerance = atof(argv[++a]);
        else if (strcmp(argv[a], "--newton-iterations") == 0 && a + 1 < argc) g_implicit.newton_iterations = atoi(argv[++a]);
        else if (strcmp(argv[a], "--solver-iterations") == 0 && a + 1 < argc) g_implicit.solver_iterations = atoi(argv[++a]);
        else if (strcmp(argv[a], "--configs") == 0 && a + 1 < argc) only_config = argv[++a];
        else if (strcmp(argv[a], "--scheme") == 0 && a + 1 < argc) g_implicit.scheme = atoi(argv[++a]);
        else {
            fprintf(stderr, "bench_frame_rate: unknown argument %s\n", argv[a]);
            return 2;
        }
    }
    if (quick) {
        runs = 1;
        seconds = 1;
    }
    const Scene scenes[] = {{"square 32x32", 32, 32, 1.5, 1.5, false},
                            {"square 64x64", 64, 64, 1.5, 1.5, false},
                            {"square 100x100", 100, 100, 1.5, 1.5, false},
                            {"cape 48x48", 48, 48, 1.0, 1.2, true}};
    /* The game budget: one Newton step a frame (two with tethers, which need them), CG to 50 %
     * (docs/frame-rate.md). */
    /* The routes to a lively game step ([lively], docs/frame-rate.md): BDF2, the energy-momentum
     * projection (Dinev et al. 2018) after backward Euler or BDF2, and small steps (one Newton step a
     * substep). "n1 cg X": one Newton step a frame, CG to X. */
    const int32_t BE = DRAPE_IMPLICIT_BACKWARD_EULER, BDF2 = DRAPE_IMPLICIT_BDF2, PROJ = DRAPE_IMPLICIT_PROJECTED,
                  BDF2P = DRAPE_IMPLICIT_BDF2_PROJECTED;
    const DrapeConfig configs[] = {
        {"drape euler, auto substeps (reference)", DRAPE_INTEGRATOR_EULER, DRAPE_SUBSTEPS_AUTO, false, 0, 0, 0, BE},
        {"drape implicit, 1 step a frame", DRAPE_INTEGRATOR_IMPLICIT, 1, false, 0, 0, 0, BE},
        {"drape implicit, game budget", DRAPE_INTEGRATOR_IMPLICIT, 1, false, 0, 1, 0.5f, BE},
        {"drape implicit, 2 substeps", DRAPE_INTEGRATOR_IMPLICIT, 2, false, 0, 0, 0, BE},
        {"drape implicit, tethers", DRAPE_INTEGRATOR_IMPLICIT, 1, true, 0, 0, 0, BE},
        {"drape implicit, tethers, newton 0.1", DRAPE_INTEGRATOR_IMPLICIT, 1, true, 0.1f, 0, 0, BE},
        {"drape implicit, tethers, game budget", DRAPE_INTEGRATOR_IMPLICIT, 1, true, 0, 2, 0.5f, BE},
        {"drape semi-implicit, 1 step a frame", DRAPE_INTEGRATOR_SEMI_IMPLICIT, 1, false, 0, 0, 0, BE},
        {"lively: BDF2, 1 step a frame", DRAPE_INTEGRATOR_IMPLICIT, 1, false, 0, 0, 0, BDF2},
        {"lively: BDF2, game budget", DRAPE_INTEGRATOR_IMPLICIT, 1, false, 0, 1, 0.5f, BDF2},
        {"lively: BDF2, n1 cg 0.1", DRAPE_INTEGRATOR_IMPLICIT, 1, false, 0, 1, 0.1f, BDF2},
        {"lively: projected, 1 step a frame", DRAPE_INTEGRATOR_IMPLICIT, 1, false, 0, 0, 0, PROJ},
        {"lively: projected, game budget", DRAPE_INTEGRATOR_IMPLICIT, 1, false, 0, 1, 0.5f, PROJ},
        {"lively: projected, n1 cg 0.1", DRAPE_INTEGRATOR_IMPLICIT, 1, false, 0, 1, 0.1f, PROJ},
        {"lively: BDF2 projected, n1 cg 0.1", DRAPE_INTEGRATOR_IMPLICIT, 1, false, 0, 1, 0.1f, BDF2P},
        {"lively: BDF2 projected, n2 cg 0.05", DRAPE_INTEGRATOR_IMPLICIT, 1, false, 0, 2, 0.05f, BDF2P},
        {"lively: small steps, 3 substeps n1 cg 0.5", DRAPE_INTEGRATOR_IMPLICIT, 3, false, 0, 1, 0.5f, BE},
        {"lively: small steps projected, 3 substeps n1 cg 0.5", DRAPE_INTEGRATOR_IMPLICIT, 3, false, 0, 1, 0.5f, PROJ}};
    std::vector<Row> rows;
    printf("frame-rate study: %g simulated s at 60 Hz, CPU times median of %d runs\n", seconds, runs);
    printf("%-16s %-52s %10s %9s %9s %9s %9s %9s\n", "scene", "configuration", "ms/sim s", "mean %", "p99 %", "drift", "path mm",
           "max drift");
    for (const Scene& sc : scenes) {
        if (only && !strstr(sc.name, only)) continue;
        Samples reference;
        std::vector<double> ref_times;
        for (const DrapeConfig& cfg : configs) {
            /* The reference always runs: the path error is measured against it. */
            if (only_config && cfg.integrator != DRAPE_INTEGRATOR_EULER && !strstr(cfg.name, only_config)) continue;
            std::vector<double> times;
            Samples kept;
            /* The reference is run once (it is the slow one); the others runs times. */
            const int n = cfg.integrator == DRAPE_INTEGRATOR_EULER ? 1 : runs;
            for (int run = 0; run < n; ++run) {
                Samples s;
                times.push_back(run_drape(sc, cfg, seconds, &s));
                if (run == 0) kept = s;
            }
            if (cfg.integrator == DRAPE_INTEGRATOR_EULER) reference = kept;
            Row row{sc.name, cfg.name, 1000 * median(times) / seconds, 100 * mean(kept.strains), 100 * percentile(kept.strains, 0.99),
                    kept.energy_drift, track_error_mm(kept.track, reference.track), kept.drift_max, true, kept.failed};
            rows.push_back(row);
        }
#ifdef DRAPE_HAVE_BULLET
        for (int it : {1, 10}) {
            std::vector<double> times;
            Samples kept;
            for (int run = 0; run < runs; ++run) {
                Samples s;
                times.push_back(run_bullet(sc, it, seconds, &s));
                if (run == 0) kept = s;
            }
            char name[64];
            snprintf(name, sizeof name, "Bullet btSoftBody, %d iteration%s, bending", it, it == 1 ? "" : "s");
            rows.push_back(Row{sc.name, name, 1000 * median(times) / seconds, 100 * mean(kept.strains),
                               100 * percentile(kept.strains, 0.99), 0, track_error_mm(kept.track, reference.track), 0, false, false});
        }
#endif
        for (const Row& r : rows) {
            if (r.scene != sc.name) continue;
            char drift[32], drift_max[32];
            if (r.has_energy) snprintf(drift, sizeof drift, "%+.3f", r.drift);
            else snprintf(drift, sizeof drift, "n/a");
            if (r.has_energy) snprintf(drift_max, sizeof drift_max, "%+.4f", r.drift_max);
            else snprintf(drift_max, sizeof drift_max, "n/a");
            printf("%-16s %-52s %10.1f %9.3f %9.3f %9s %9.1f %9s%s\n", r.scene.c_str(), r.config.c_str(), r.ms_per_s, r.mean_strain,
                   r.p99_strain, drift, r.track_mm, drift_max, r.failed ? "  FAILED" : "");
        }
        fflush(stdout);
    }
    /* Ratios the issues ask for: drape implicit, without and with tethers, against Bullet with 10
     * iterations, same scene, same run. */
    for (const Scene& sc : scenes) {
        double bullet10 = 0;
        for (const Row& r : rows)
            if (r.scene == sc.name && r.config.find("10 iterations") != std::string::npos) bullet10 = r.ms_per_s;
        const char* compared[][2] = {{"drape implicit, 1 step a frame", "implicit"},
                                     {"drape implicit, game budget", "implicit, game budget"},
                                     {"drape implicit, tethers", "implicit with tethers"},
                                     {"drape implicit, tethers, game budget", "implicit with tethers, game budget"}};
        for (const auto& c : compared)
            for (const Row& r : rows)
                if (bullet10 > 0 && r.scene == sc.name && r.config == c[0])
                    printf("%-16s %s / Bullet (10 iterations) cost: %.2f\n", sc.name, c[1], r.ms_per_s / bullet10);
        for (const Row& r : rows)
            if (bullet10 > 0 && r.scene == sc.name && r.config.compare(0, 7, "lively:") == 0)
                printf("%-16s %s / Bullet (10 iterations) cost: %.3f\n", sc.name, r.config.c_str(), r.ms_per_s / bullet10);
    }
    if (svg) {
        /* Cost (log x) against mean strain (log y), one marker per configuration and scene. */
        FILE* f = fopen(svg, "w");
        if (!f) return 1;
        const double W = 720, H = 440, L = 70, R = 250, T = 30, B = 50;
        auto px = [&](double ms) { return L + (std::log10(std::max(ms, 1.0)) - 0) / 5.0 * (W - L - R); };
        /* Off the top (a blown-up run) is drawn at the top edge. */
        auto py = [&](double pct) { return T + (1 - (std::log10(std::min(std::max(pct, 1e-4), 100.0)) + 4) / 6.0) * (H - T - B); };
        fprintf(f, "<svg xmlns='http://www.w3.org/2000/svg' width='%g' height='%g' font-family='sans-serif' font-size='11'>\n", W, H);
        fprintf(f, "<rect width='100%%' height='100%%' fill='white'/>\n");
        fprintf(f, "<text x='%g' y='18' font-size='13'>Cost against stretch at 60 Hz (hanging square, cape)</text>\n", L);
        for (int d = 0; d <= 5; ++d)
            fprintf(f, "<line x1='%g' y1='%g' x2='%g' y2='%g' stroke='#ddd'/><text x='%g' y='%g' text-anchor='middle'>%g</text>\n", px(std::pow(10, d)),
                    T, px(std::pow(10, d)), H - B, px(std::pow(10, d)), H - B + 14, std::pow(10, d));
        for (int d = -4; d <= 2; ++d)
            fprintf(f, "<line x1='%g' y1='%g' x2='%g' y2='%g' stroke='#ddd'/><text x='%g' y='%g' text-anchor='end'>%g%%</text>\n", L, py(std::pow(10, d)),
                    W - R, py(std::pow(10, d)), L - 4, py(std::pow(10, d)) + 4, std::pow(10, d));
        fprintf(f, "<text x='%g' y='%g' text-anchor='middle'>CPU ms per simulated second (log)</text>\n", (L + W - R) / 2, H - 12);
        fprintf(f, "<text x='14' y='%g' transform='rotate(-90 14 %g)' text-anchor='middle'>mean edge strain (log)</text>\n", (T + H - B) / 2,
                (T + H - B) / 2);
        const char* colours[] = {"#1f77b4", "#d62728", "#ff7f0e", "#9467bd", "#2ca02c",
                                 "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf"};
        const char* shapes[] = {"square 32x32", "square 64x64", "square 100x100", "cape 48x48"};
        std::vector<std::string> names;
        for (const Row& r : rows)
            if (std::find(names.begin(), names.end(), r.config) == names.end()) names.push_back(r.config);
        for (const Row& r : rows) {
            const size_t c = (size_t)(std::find(names.begin(), names.end(), r.config) - names.begin());
            int s = 0;
            for (int i = 0; i < 4; ++i)
                if (r.scene == shapes[i]) s = i;
            const double x = px(r.ms_per_s), y = py(r.mean_strain), size = 3 + 1.5 * s;
            fprintf(f, "<circle cx='%.1f' cy='%.1f' r='%.1f' fill='%s' fill-opacity='0.7'><title>%s, %s</title></circle>\n", x, y, size,
                    colours[c % 10], r.scene.c_str(), r.config.c_str());
        }
        for (size_t c = 0; c < names.size(); ++c)
            fprintf(f, "<circle cx='%g' cy='%g' r='5' fill='%s'/><text x='%g' y='%g'>%s</text>\n", W - R + 12, T + 20 + 18 * (double)c,
                    colours[c % 10], W - R + 22, T + 24 + 18 * (double)c, names[c].c_str());
        fprintf(f, "<text x='%g' y='%g'>marker size: 32, 64, 100, cape</text>\n", W - R + 12, T + 20 + 18 * (double)names.size());
        fprintf(f, "</svg>\n");
        fclose(f);
    }
    return 0;
}
