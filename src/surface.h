/* A surface: one rectangular grid of nodes, its rest geometry, its state and its effects.
 * Every per-node quantity is a separate array (structure of arrays), node i = k + m l.
 *
 * Where a surface lives. Its header and arrays are one block of the world's pool
 * (src/memory.h). drape_surface_create may compact the pool, which moves every other surface:
 * a surface pointer (and any array pointer into it) is valid only until the next
 * drape_surface_create of its world. Keep handles, resolve them again (drape_world_resolve).
 *
 * What each array holds, and when. The state (x y z, v, w), the rest geometry (r, g0, b0) and
 * inv_mass always mean what their names say. The others are shared by phases that never overlap:
 * - fx fy fz: during a substep, the force on each node (model, then effects, then a custom
 *   effect); between steps, undefined. drape_stable_time_step uses fx as scratch for its bound
 *   of the stiffness rate, and the semi-implicit freeze accumulates the stiffness diagonal in
 *   fx fy fz before the force pass overwrites them; drape_surface_get_internal_forces leaves
 *   the internal force there.
 * - nx ny nz: the normals of the last stress pass (0 where degenerate); the fluid reads them in
 *   the same substep; drape_surface_get_normals refreshes them.
 * - stress: between the stress pass and the gather pass of one force evaluation, dE/d(a1) ...
 *   dE/d(D22 r). The semi-implicit scheme reuses them between its gather pass and the next stress
 *   pass for its frozen coefficients: p1, p2 = a1, a2; q11 = n; q12 = its tangent terms;
 *   q22 = the inverse diagonal of its preconditioner (src/semi_implicit.c).
 * - backup: the state at the start of the current step (the guard's copy), valid from the
 *   step's first substep until it is accepted or restored.
 * - solver: the semi-implicit scheme's CG vectors, within one substep only; the implicit scheme's
 *   Newton increment dx (0..2) and CG search direction (6..8), within one Newton step.
 * - implicit (implicit surfaces only, src/implicit.h): within one substep, the accepted Newton
 *   iterate, the constant external forces, the gradient of the incremental potential, and per
 *   multigrid level the frozen coefficients, inverse diagonal blocks and V-cycle vectors; level 0's
 *   b is the CG residual, its u the preconditioned residual. Undefined between steps. During the
 *   implicit substep fx fy fz hold the internal force of the last gather (and, between
 *   drape_implicit_begin and _finish, the custom effect's forces); nx ny nz keep the normals at t
 *   (the fluid's), since the Newton passes do not store normals.
 * - self: the self-collision pass (src/self_collision.c), between substeps and after the accepted
 *   step, borrows arrays that are free then: stress arrays (p1, p2, q11, q12, q22: the patch and cell
 *   boxes, the nodes' weights, the contact flags; see surface_self_scratch) and the solver arrays (the
 *   pair list). So a self-colliding surface takes no byte more than any other and
 *   drape_layout_bytes needs no term for it. The pass also reads backup[0..2] as the positions at
 *   the start of the step.
 * - band_scratch: per band, 9 m reals. During the gather pass, its three vector rows; after
 *   drape_guard_sum_band, the band's guard sums (past the first row); the getters that run a
 *   stress pass between steps (normals, energy) use it as the stress pass's scratch. */
#ifndef DRAPE_SURFACE_H
#define DRAPE_SURFACE_H

#include "constraints.h"
#include "real.h"

/// Effects a surface runs; a step composes only those present.
enum surface_effect {
    EFFECT_CURVATURE = 1u << 0, ///< Psi or Theta non-zero: the normal and second differences
    EFFECT_GRAVITY = 1u << 1,
    EFFECT_DAMPING = 1u << 2,
    EFFECT_FLUID = 1u << 3,
    EFFECT_PINS = 1u << 4,
    EFFECT_FORCES = 1u << 5,
    EFFECT_CUSTOM = 1u << 6,
    EFFECT_CONTACT = 1u << 7, ///< the world has colliders (src/contact.h)
    EFFECT_TETHERS = 1u << 8, ///< def.tethers and at least one pin
    EFFECT_SELF_COLLISION = 1u << 9, ///< def.self_collision: the passes between substeps and after the step (src/self_collision.h)
    EFFECT_CONTACT_EDGES = 1u << 10  ///< set by the step: a collider thin enough to pass between nodes (src/contact_edges.h)
};

/// Material coefficients as the kernels use them: dW/deps and dW/dkappa per component.
typedef struct surface_coefficients {
    drape_real phi[3], psi[3], theta[3]; ///< [11, 12, 22]; the 12 entries already count twice
} surface_coefficients;

/// Stress arrays of the force kernel: dE/d(a1), dE/d(a2), dE/d(D11 r), dE/d(D12 r), dE/d(D22 r),
/// each already divided by its stencil's spacing, so that the gather pass only adds.
typedef struct surface_stress {
    drape_real *p1[3], *p2[3], *q11[3], *q12[3], *q22[3];
} surface_stress;

/// Scratch of the self-collision pass: aliases of stress and solver arrays (see the phase list above).
/// Cells are indexed like nodes; the broad phase's hierarchy has at most count / 2 nodes.
typedef struct surface_self_scratch {
    drape_real* box[6];      ///< per cell [k, l]: min x y z, max x y z of its quad's nodes over the step
    drape_real* normal[6];   ///< per cell: unit normals of its two triangles at the end (0: none or degenerate)
    drape_real* weight;      ///< per node: inverse mass, 0 for a held (pinned) node
    int32_t* flag;           ///< per cell: 1 if it took part in a contact this pass
    drape_real* node_box[6]; ///< per hierarchy node: its box
    drape_real* node_axis[3]; ///< per hierarchy node: its normal cone's axis
    drape_real* node_cone;   ///< per hierarchy node: the cone's half-angle; then per node its flag (0 or 1)
} surface_self_scratch;

typedef struct surface {
    int32_t m, n, count;
    int32_t boundary, integrator, substeps, max_substeps;
    int32_t geometry;        ///< DRAPE_GEOMETRY_PAPER or _CENTRED (src/geometry_centred.c)
    drape_real max_speed;    ///< 0: no clamp
    drape_real sleep_speed;  ///< 0: never sleeps
    int32_t asleep, calm_steps;
    drape_effect_fn* effect;
    void* effect_user;
    uint32_t effects_own;    ///< effects the surface itself asks for (material, constraints)
    int32_t verlet_started;  ///< 0 until the first step of a half-step scheme (Verlet) has set w
    int64_t iteration;
    drape_real h1, h2, inv_h1, inv_h2;
    drape_material material;
    surface_coefficients coefficients;
    int32_t degenerate_nodes;
    int32_t last_substeps, rejected_steps, failed_steps;
    int32_t needed_substeps;     ///< after a failed step: the substeps the stability estimate asked for
    int32_t self_overloaded;     ///< 1 once a self-collision pass of the current step ran out of its budget (here, in
                                 ///< a padding hole: a header 16 bytes longer moved every array by 16 bytes, off
                                 ///< the alignment the vector loads had, and the armchair scene ran 2 % slower)
    int64_t solver_iterations_total; ///< CG iterations summed over the surface's steps
    int32_t pins_moving;         ///< 1 when a pin target was set since the last accepted step
    int32_t tethers;             ///< the def's tethers (src/tethers.h)
    int32_t tethers_dirty;       ///< 1 when pins were added or removed since the tethers were computed
    int32_t tethered_nodes;      ///< nodes with a tether after the last computation
    int32_t boost_substeps, boost_steps_left; ///< the guard's raised substeps and how long they last
    int32_t backup_verlet_started;
    drape_real solver_tolerance;        ///< semi-implicit: relative residual at which CG stops
    int32_t solver_iterations;          ///< semi-implicit: CG iterations at most per substep
    int32_t solver_last_iterations;     ///< of the last substep
    drape_real solver_last_residual;    ///< of the last substep
    drape_real newton_tolerance;        ///< implicit: relative gradient norm at which Newton stops
    int32_t newton_iterations;          ///< implicit: Newton steps at most per substep
    int32_t implicit_scheme;            ///< implicit: DRAPE_IMPLICIT_* (time scheme, energy projection)
    int32_t newton_last_iterations;     ///< implicit: of the last substep
    drape_real newton_last_residual;    ///< implicit: of the last substep
    int32_t unconverged_steps;          ///< implicit and semi-implicit substeps that stopped short of their tolerance
    int32_t energy_limited_steps;       ///< implicit: substeps whose energy gain was given back (src/implicit.c)
    int32_t overstretched_steps;        ///< steps the strain limit undid (src/stability.c)
    int32_t inside_steps;               ///< steps in which a node began a substep inside a collider (src/contact.h)
    double release_calm;                ///< seconds left in which the surface is calmed after such a step
    double release_kinetic;             ///< the kinetic energy when the release began (the calm's allowance)
    drape_real strain_limit;            ///< 0: no strain check
    int32_t strain_retry;               ///< 1: a step past the strain limit is undone and retried
    const struct drape_scheme* scheme;  ///< the integrator's scheme (src/scheme.h): its traits and hooks
    struct implicit_state* implicit;    ///< the implicit solver's arrays (src/implicit.h); NULL for the other schemes
    constraint_list pins, forces; ///< records in the world's constraint store (src/constraints.h)
    void* user_data;
    double origin[3];            ///< world position of the surface's local frame (see surface_to_local)
    int32_t self_collision;      ///< def.self_collision
    drape_real self_distance;    ///< self-collision distance: min(thickness, half the smaller spacing)
    int32_t self_contacts, self_rollbacks; ///< of the last step (drape_surface_info)
    int32_t self_overloaded_steps; ///< steps whose self-collision ran out of its work budget, since creation
    int32_t self_passes;         ///< self-collision passes between the substeps of the current step

    /* per node */
    drape_real *x, *y, *z;       ///< positions r
    drape_real *vx, *vy, *vz;    ///< velocities v
    drape_real *wx, *wy, *wz;    ///< Verlet's half-step velocity (r(t) - r(t - h)) / h
    drape_real *rx, *ry, *rz;    ///< rest positions S0
    drape_real *g0[3], *b0[3];   ///< rest metric and curvature [11, 12, 22]
    drape_real *fx, *fy, *fz;    ///< force accumulator
    drape_real *nx, *ny, *nz;    ///< unit normals of the last force evaluation (0 where degenerate)
    drape_real *inv_mass;
    surface_stress stress;
    surface_self_scratch self;   ///< aliases of stress and solver arrays, for the self-collision pass
    drape_real* backup[9];       ///< x y z, v, previous r at the start of the step (the guard's)
    drape_real* solver[9];       ///< semi-implicit CG: dv, residual, search direction (x y z each); the stress
                                 ///< arrays hold its frozen coefficients between the gather and the next stress pass
    /* per column k and per row l */
    drape_real *area1, *w1, *w11; ///< dual-cell length along x1, weights of D1 and D11 (1, or 0 where zeroed)
    drape_real *area2, *w2, *w22;
    /* row bands: the unit of work the task callbacks share out (SURFACE_BAND_ROWS rows each) */
    int32_t band_count;
    drape_result last_result;    ///< of the last step
    int32_t last_failure;        ///< the drape_message of the last step's failure (DRAPE_ERROR_UNSTABLE), for the world's record
    int32_t warned;              ///< SURFACE_WARNED_* bits: warnings given once
    drape_real* band_scratch;    ///< 9 m reals a band: the gather pass's three vector rows
    double* band_energy;         ///< per band, summed in band order so threads do not change it
    /* tethers (only with def.tethers; NULL otherwise; src/tethers.h) */
    int32_t* tether_anchor;      ///< per node: the pinned node it is tethered to, -1 for none
    drape_real* tether_limit;    ///< per node: its rest geodesic distance to the anchor
    double* tether_distance;     ///< the search's scratch: tentative distances
    int32_t *tether_heap, *tether_slot; ///< the search's scratch: the heap and each node's place in it
    double* tether_work;         ///< per band: the energy the corrections added over the current step
    int32_t* band_degenerate;
    int32_t* band_inside;        ///< per band: nodes that began a substep of the current step inside a collider (src/contact.h)
} surface;

/// Warnings said once a surface (surface.warned).
#define SURFACE_WARNED_TETHERS 1
#define SURFACE_WARNED_LONG_SUBSTEP 2
#define SURFACE_WARNED_INSIDE 4

/// Local coordinates. Every position the arrays hold (x y z, the rest positions r, pin targets,
/// and whatever else the core keeps of a surface in space) is relative to s->origin, kept in
/// double; the API's world coordinates are origin + local. Convert each world-space input once,
/// where it enters (a pin target, a collider's pose), and each output where it leaves (world =
/// origin + local, added in double and rounded once: src/surface.c).
static inline void surface_to_local(const surface* s, const drape_real world[3], drape_real local[3])
{
    for (int a = 0; a < 3; ++a) local[a] = (drape_real)((double)world[a] - s->origin[a]);
}


/// Rows of one band of work. Fixed, so that the result never depends on the thread count.
#define SURFACE_BAND_ROWS 16

/// Bytes of the arrays and header of an m x n surface with this integrator (its scheme may add
/// arrays of its own: the implicit solver's) and, with tethers, the tethers' arrays.
size_t drape_layout_bytes(int32_t m, int32_t n, int32_t integrator, int32_t tethers);
/// Upper bound of drape_layout_bytes over all shapes: fixed part + per node part times node count.
size_t drape_layout_bytes_fixed(void);
size_t drape_layout_bytes_per_node(void);

/// Points the arrays of the surface header at memory into the block that starts with it.
void drape_layout_arrays(surface* s);

/// Fills a freshly laid-out surface from a validated def: rest state, masses, weights.
void drape_layout_init(surface* s, const drape_surface_def* def);

/// Wakes the surface: any change of its state or constraints calls this.
static inline void surface_wake_up(surface* s)
{
    s->asleep = 0;
    s->calm_steps = 0;
}

/// Recomputes effects_own from material and constraint counts.
void drape_layout_update_effects(surface* s);

#endif
