/* drape: cloth as an elastic Cosserat surface, for games.
 * The core ABI. C99, dependency-free; the world lives in a block of memory the caller owns.
 * Units: metres, kilograms and seconds throughout (forces in newtons, energies in joules); the
 * model itself has no scale, but the defaults (gravity 9.8) and the vertex presets assume them.
 * docs/model.md describes the model, docs/README.md lists the documentation.
 * MIT licence: see LICENSE. */
#ifndef DRAPE_H
#define DRAPE_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/// Library version as numbers; DRAPE_VERSION packs them as (major << 16) | (minor << 8) | patch.
#define DRAPE_VERSION_MAJOR 0
#define DRAPE_VERSION_MINOR 4
#define DRAPE_VERSION_PATCH 0
#define DRAPE_VERSION ((DRAPE_VERSION_MAJOR << 16) | (DRAPE_VERSION_MINOR << 8) | DRAPE_VERSION_PATCH)

/// DRAPE_API marks exported symbols: dllexport while building a Windows DLL (DRAPE_BUILD_SHARED),
/// dllimport when using one (DRAPE_SHARED), default visibility elsewhere (the build hides the rest).
#if defined(_WIN32) && defined(DRAPE_BUILD_SHARED)
#define DRAPE_API __declspec(dllexport)
#elif defined(_WIN32) && defined(DRAPE_SHARED)
#define DRAPE_API __declspec(dllimport)
#elif defined(__GNUC__) || defined(__clang__)
#define DRAPE_API __attribute__((visibility("default")))
#else
#define DRAPE_API
#endif

/* Precision. The default build computes in float. Defining DRAPE_DOUBLE (for the library and
 * for every file that includes this header) computes in double and renames every exported
 * symbol with a _f64 suffix, so that a program built for one precision fails to link against
 * the other. */
#ifdef DRAPE_DOUBLE
/// The scalar type of every position, velocity, force and parameter: double in this build.
typedef double drape_real;
#define drape_version drape_version_f64
#define drape_real_size drape_real_size_f64
#define drape_cpu_has_avx2 drape_cpu_has_avx2_f64
#define drape_result_string drape_result_string_f64
#define drape_message_string drape_message_string_f64
#define drape_default_world_def drape_default_world_def_f64
#define drape_default_surface_def drape_default_surface_def_f64
#define drape_surface_def_use_game_preset drape_surface_def_use_game_preset_f64
#define drape_default_material drape_default_material_f64
#define drape_default_pin_def drape_default_pin_def_f64
#define drape_default_force_def drape_default_force_def_f64
#define drape_world_memory_size drape_world_memory_size_f64
#define drape_world_create drape_world_create_f64
#define drape_world_destroy drape_world_destroy_f64
#define drape_world_step drape_world_step_f64
#define drape_world_set_gravity drape_world_set_gravity_f64
#define drape_world_set_fluid drape_world_set_fluid_f64
#define drape_world_get_counters drape_world_get_counters_f64
#define drape_world_last_message drape_world_last_message_f64
#define drape_world_def_problem drape_world_def_problem_f64
#define drape_surface_create drape_surface_create_f64
#define drape_surface_destroy drape_surface_destroy_f64
#define drape_surface_is_valid drape_surface_is_valid_f64
#define drape_surface_get_info drape_surface_get_info_f64
#define drape_surface_get_positions drape_surface_get_positions_f64
#define drape_surface_get_rest_positions drape_surface_get_rest_positions_f64
#define drape_surface_get_velocities drape_surface_get_velocities_f64
#define drape_surface_get_normals drape_surface_get_normals_f64
#define drape_surface_get_internal_forces drape_surface_get_internal_forces_f64
#define drape_surface_set_positions drape_surface_set_positions_f64
#define drape_surface_set_velocities drape_surface_set_velocities_f64
#define drape_surface_get_energy drape_surface_get_energy_f64
#define drape_surface_add_pin drape_surface_add_pin_f64
#define drape_surface_add_force drape_surface_add_force_f64
#define drape_surface_clear_constraints drape_surface_clear_constraints_f64
#define drape_surface_stable_time_step drape_surface_stable_time_step_f64
#define drape_surface_teleport drape_surface_teleport_f64
#define drape_surface_wake drape_surface_wake_f64
#define drape_default_collider_def drape_default_collider_def_f64
#define drape_collider_create drape_collider_create_f64
#define drape_collider_destroy drape_collider_destroy_f64
#define drape_collider_is_valid drape_collider_is_valid_f64
#define drape_collider_set_pose drape_collider_set_pose_f64
#define drape_collider_get_geometry drape_collider_get_geometry_f64
#define drape_world_get_colliders drape_world_get_colliders_f64
#define drape_surface_set_pin_targets drape_surface_set_pin_targets_f64
#define drape_material_set_stiffness drape_material_set_stiffness_f64
#else
/// The scalar type of every position, velocity, force and parameter: float in this build.
typedef float drape_real;
#endif

/// Every fallible call returns one of these; DRAPE_OK is zero.
typedef enum drape_result {
    DRAPE_OK = 0,
    DRAPE_ERROR_INVALID_ARGUMENT = 1, ///< a null pointer, a value out of range or a non-finite number
    DRAPE_ERROR_INVALID_DEF = 2,      ///< a def that did not come from its drape_default_* function
    DRAPE_ERROR_INVALID_HANDLE = 3,   ///< a null, stale, destroyed or foreign handle
    DRAPE_ERROR_OUT_OF_MEMORY = 4,    ///< the caller's block (or a capacity of the world def) is exhausted
    DRAPE_ERROR_BUFFER_TOO_SMALL = 5, ///< a caller array is shorter than the size query said
    DRAPE_ERROR_MISALIGNED = 6,       ///< the memory block is not aligned to DRAPE_MEMORY_ALIGNMENT
    DRAPE_ERROR_UNSTABLE = 7,         ///< a step produced non-finite values; the state was kept as it was
    DRAPE_ERROR_BUSY = 8,             ///< the world is stepping: a callback called back into it (0.3)
    DRAPE_ERROR_OVERFLOW = 9          ///< the answer would not be finite in drape_real; nothing was written (0.3)
} drape_result;

/// Names a result ("ok", "invalid argument", ...); never returns NULL.
DRAPE_API const char* drape_result_string(drape_result result);

/// The run-time version, DRAPE_VERSION of the library actually linked.
DRAPE_API uint32_t drape_version(void);

/// sizeof(drape_real) of the library actually linked: 4 or 8.
DRAPE_API uint32_t drape_real_size(void);
/// 1 if the CPU and the operating system support AVX2 (x86 only: cpuid and xgetbv, read at each
/// call); else 0. DRAPE_VECTORS_AUTO runs the kernels' AVX2 copies when this build has them and this is 1.
DRAPE_API int32_t drape_cpu_has_avx2(void);

/// Log severities passed to the log callback.
#define DRAPE_LOG_ERROR 0
#define DRAPE_LOG_WARNING 1
#define DRAPE_LOG_INFO 2

/// Every message the core logs, as X(id, number, text). The numbers are stable: new messages get
/// new numbers (not always in order: numbers are handed out in blocks), none is renumbered or reused, so a program (or a test) can match
/// the id and leave the wording free to improve. (Added in 0.3.)
#define DRAPE_MESSAGES(X) \
    X(DRAPE_MESSAGE_NONE, 0, "no message") \
    X(DRAPE_MESSAGE_NULL_ARGUMENT, 1, "a required pointer argument is NULL") \
    X(DRAPE_MESSAGE_DEF_NOT_DEFAULTED, 2, "the def was not made by its drape_default_* function") \
    X(DRAPE_MESSAGE_MEMORY_MISALIGNED, 3, "memory is not aligned to DRAPE_MEMORY_ALIGNMENT") \
    X(DRAPE_MESSAGE_MEMORY_TOO_SMALL, 4, "the memory block is smaller than drape_world_memory_size()") \
    X(DRAPE_MESSAGE_WORLD_SURFACE_CAPACITY, 5, "surface_capacity must be between 1 and 65534") \
    X(DRAPE_MESSAGE_WORLD_NODE_CAPACITY, 6, "node_capacity must be between 9 and 2^24") \
    X(DRAPE_MESSAGE_WORLD_CONSTRAINT_CAPACITY, 7, "constraint_capacity must be at most 2^24") \
    X(DRAPE_MESSAGE_WORLD_TASK_CALLBACKS, 8, "enqueue_task and finish_task must be set together") \
    X(DRAPE_MESSAGE_WORLD_WORKER_COUNT, 9, "worker_count must be at least 1") \
    X(DRAPE_MESSAGE_WORLD_VECTOR_INSTRUCTIONS, 10, "vector_instructions must be DRAPE_VECTORS_AUTO or DRAPE_VECTORS_BASELINE") \
    X(DRAPE_MESSAGE_GRAVITY_NOT_FINITE, 11, "gravity must be finite") \
    X(DRAPE_MESSAGE_FLUID_VELOCITY_NOT_FINITE, 12, "fluid_velocity must be finite") \
    X(DRAPE_MESSAGE_FLUID_VISCOSITY, 13, "fluid_viscosity must be finite and >= 0") \
    X(DRAPE_MESSAGE_SURFACE_RESOLUTION_SMALL, 14, "resolution must be at least 3 x 3") \
    X(DRAPE_MESSAGE_SURFACE_RESOLUTION_LARGE, 15, "resolution must be at most 65536 a side") \
    X(DRAPE_MESSAGE_SURFACE_SIZE, 16, "size must be finite and > 0") \
    X(DRAPE_MESSAGE_SURFACE_PLACEMENT_NOT_FINITE, 17, "origin and axes must be finite") \
    X(DRAPE_MESSAGE_SURFACE_AXES, 18, "axis1 and axis2 must be orthonormal") \
    X(DRAPE_MESSAGE_MATERIAL_DENSITY, 19, "material density must be finite and > 0") \
    X(DRAPE_MESSAGE_MATERIAL_DAMPING, 20, "material damping must be finite and >= 0") \
    X(DRAPE_MESSAGE_MATERIAL_NOT_FINITE, 21, "material tensors must be finite") \
    X(DRAPE_MESSAGE_MATERIAL_NEGATIVE, 22, "material metric and curvature must be >= 0") \
    X(DRAPE_MESSAGE_SURFACE_BOUNDARY, 23, "boundary must be DRAPE_BOUNDARY_INWARD or DRAPE_BOUNDARY_ZEROED") \
    X(DRAPE_MESSAGE_SURFACE_INTEGRATOR, 24, "integrator must be one of the DRAPE_INTEGRATOR_* values") \
    X(DRAPE_MESSAGE_SOLVER_TOLERANCE, 25, "solver_tolerance must lie in (0, 1)") \
    X(DRAPE_MESSAGE_SOLVER_ITERATIONS, 26, "solver_iterations must be between 1 and 100000") \
    X(DRAPE_MESSAGE_SUBSTEPS, 27, "substeps must be between 1 and 100000, or DRAPE_SUBSTEPS_AUTO") \
    X(DRAPE_MESSAGE_MAX_SUBSTEPS, 28, "max_substeps must be between 1 and 100000") \
    X(DRAPE_MESSAGE_MAX_SPEED, 29, "max_speed must be finite and >= 0") \
    X(DRAPE_MESSAGE_SLEEP_SPEED, 30, "sleep_speed must be finite and >= 0") \
    X(DRAPE_MESSAGE_GRID_SPACING, 31, "grid spacing must lie in [DRAPE_MIN_SPACING, DRAPE_MAX_SPACING]") \
    X(DRAPE_MESSAGE_SURFACE_CAPACITY_USED, 32, "the world's surface capacity is used up") \
    X(DRAPE_MESSAGE_NODE_CAPACITY_USED, 33, "the world's node capacity is used up") \
    X(DRAPE_MESSAGE_CONSTRAINT_CAPACITY_USED, 34, "the world's constraint capacity is used up") \
    X(DRAPE_MESSAGE_MEMORY_FULL, 35, "the memory block is full") \
    X(DRAPE_MESSAGE_HANDLE_NULL_OR_FOREIGN, 36, "the handle is null or from another world") \
    X(DRAPE_MESSAGE_HANDLE_STALE, 37, "the handle names a destroyed surface") \
    X(DRAPE_MESSAGE_ARRAY_TOO_SHORT, 38, "the array holds fewer than 3 node_count reals") \
    X(DRAPE_MESSAGE_ARRAY_NOT_FINITE, 39, "the array holds a NaN or an infinity") \
    X(DRAPE_MESSAGE_NODE_OUTSIDE_GRID, 40, "the node lies outside the grid") \
    X(DRAPE_MESSAGE_CONSTRAINT_INTERVAL, 41, "the interval must have 0 <= from <= until, or until DRAPE_FOREVER") \
    X(DRAPE_MESSAGE_PIN_HAS_TARGET, 42, "has_target must be 0 or 1") \
    X(DRAPE_MESSAGE_CONSTRAINT_NOT_FINITE, 43, "the target or force holds a NaN or an infinity") \
    X(DRAPE_MESSAGE_TELEPORT_NOT_FINITE, 44, "rotation and translation must be finite") \
    X(DRAPE_MESSAGE_TELEPORT_NOT_ORTHONORMAL, 45, "rotation is not orthonormal") \
    X(DRAPE_MESSAGE_TELEPORT_REFLECTION, 46, "rotation is a reflection") \
    X(DRAPE_MESSAGE_TELEPORT_OVERFLOW, 47, "the moved surface would not be finite") \
    X(DRAPE_MESSAGE_TIME_STEP, 48, "dt must be finite and > 0") \
    X(DRAPE_MESSAGE_ENVIRONMENT, 49, "the viscosity must be finite and >= 0 and the velocity finite") \
    X(DRAPE_MESSAGE_UNSTABLE, 50, "a surface stayed unstable at its max_substeps; its last good state is kept") \
    X(DRAPE_MESSAGE_WORLD_BUSY, 100, "the world is stepping: its callbacks may not call into it") \
    X(DRAPE_MESSAGE_COORDINATE_RANGE, 101, "a position lies farther than DRAPE_MAX_COORDINATE from the world origin") \
    X(DRAPE_MESSAGE_VELOCITY_RANGE, 102, "a velocity exceeds DRAPE_MAX_VELOCITY") \
    X(DRAPE_MESSAGE_ACCELERATION_RANGE, 103, "gravity exceeds DRAPE_MAX_ACCELERATION") \
    X(DRAPE_MESSAGE_FORCE_RANGE, 104, "a point force exceeds DRAPE_MAX_FORCE") \
    X(DRAPE_MESSAGE_OVERFLOW, 105, "the answer would not be finite in drape_real; nothing was written") \
    X(DRAPE_MESSAGE_OVERSTRETCHED, 130, "a step stretched a grid edge past the surface's strain_limit (counted in overstretched_steps; with strain_retry it is undone and retried with 4 times the substeps)") \
    X(DRAPE_MESSAGE_OVERSTRETCHED_FAILED, 131, "a step stretched a grid edge past the surface's strain_limit even at max_substeps; its last good state is kept") \
    X(DRAPE_MESSAGE_TETHERS_UNANCHORED, 133, "tethers are on but no pin of the surface is active: they hold nothing (said once a surface)") \
    X(DRAPE_MESSAGE_STARTS_INSIDE, 135, "nodes began a step inside a collider: they are taken out at 1 m/s with no velocity given, over the next steps (counted in inside_steps; said once a surface)") \
    X(DRAPE_MESSAGE_LONG_SUBSTEP, 134, "a substep of more than 0.1 s: backward Euler damps and shortens motion that long past recognition; step once a frame (said once a surface)") \
    X(DRAPE_MESSAGE_STRAIN_LIMIT, 132, "strain_limit must be finite and >= 0, and strain_retry 0 or 1") \
    X(DRAPE_MESSAGE_IMPLICIT_UNCONVERGED, 51, "an implicit step stopped before Newton reached newton_tolerance (counted in unconverged_steps)") \
    X(DRAPE_MESSAGE_SEMI_IMPLICIT_UNCONVERGED, 52, "a semi-implicit substep stopped before CG reached solver_tolerance (counted in unconverged_steps)") \
    X(DRAPE_MESSAGE_NEWTON_TOLERANCE, 53, "newton_tolerance must lie in (0, 1)") \
    X(DRAPE_MESSAGE_NEWTON_ITERATIONS, 54, "newton_iterations must be between 1 and 1000") \
    X(DRAPE_MESSAGE_WORLD_COLLIDER_CAPACITY, 60, "collider_capacity must be at most 4096") \
    X(DRAPE_MESSAGE_COLLIDER_CAPACITY_USED, 61, "the world's collider capacity is used up") \
    X(DRAPE_MESSAGE_COLLIDER_SHAPE, 62, "shape must be one of the DRAPE_COLLIDER_* values") \
    X(DRAPE_MESSAGE_COLLIDER_NOT_FINITE, 63, "the collider's geometry holds a NaN or an infinity, or reaches farther than DRAPE_MAX_COORDINATE from the world origin") \
    X(DRAPE_MESSAGE_COLLIDER_RADIUS, 64, "radius must be finite and > 0") \
    X(DRAPE_MESSAGE_COLLIDER_NORMAL, 65, "the plane's normal must be a unit vector") \
    X(DRAPE_MESSAGE_COLLIDER_SEGMENT, 66, "the capsule's ends a and b must differ") \
    X(DRAPE_MESSAGE_COLLIDER_BOX, 67, "half_extents must be > 0 and the axes orthonormal") \
    X(DRAPE_MESSAGE_COLLIDER_FRICTION, 68, "friction must be finite and >= 0, or DRAPE_FRICTION_MATERIAL") \
    X(DRAPE_MESSAGE_COLLIDER_HANDLE, 69, "the collider handle is null, stale or from another world") \
    X(DRAPE_MESSAGE_COLLIDER_POSE, 90, "the pose's rotation must be orthonormal (within DRAPE_ROTATION_TOLERANCE) and right-handed, its translation finite") \
    X(DRAPE_MESSAGE_MATERIAL_CONTACT, 91, "material thickness must be finite, > 0 and at most DRAPE_MAX_THICKNESS, friction finite and >= 0") \
    X(DRAPE_MESSAGE_PIN_RANGE, 70, "first_pin and count must name pins the surface has") \
    X(DRAPE_MESSAGE_PIN_TARGETS_NOT_FINITE, 71, "the pin targets hold a NaN or an infinity") \
    X(DRAPE_MESSAGE_MATERIAL_STIFFNESS, 72, "stretch and bending stiffness must be finite and >= 0") \
    X(DRAPE_MESSAGE_SURFACE_TETHERS, 73, "tethers must be 0 or 1") \
    X(DRAPE_MESSAGE_TETHERS_NEWTON, 74, "tethers with the implicit integrator need newton_iterations >= 2 (one Newton step cannot hold them)") \
    X(DRAPE_MESSAGE_SELF_COLLISION, 120, "self_collision must be 0 or 1") \
    X(DRAPE_MESSAGE_SELF_COLLISION_OVERLOADED, 121, "a step's self-collision ran out of its work budget (counted in self_overloaded_steps)") \
    X(DRAPE_MESSAGE_SURFACE_GEOMETRY, 170, "geometry must be DRAPE_GEOMETRY_PAPER or DRAPE_GEOMETRY_CENTRED") \
    X(DRAPE_MESSAGE_IMPLICIT_SCHEME, 171, "implicit_scheme must be one of the DRAPE_IMPLICIT_* values") \
    X(DRAPE_MESSAGE_WORLD_NOT_LIVE, 150, "the world is NULL, destroyed, or not a block made by drape_world_create") \
    X(DRAPE_MESSAGE_MATERIAL_TOO_STIFF, 160, "material metric past what drape_real resolves: each entry at most DRAPE_MAX_STIFFNESS_RATIO x density x DRAPE_REFERENCE_GRAVITY x the smaller spacing / epsilon") \
    X(DRAPE_MESSAGE_STEP_OUT_OF_RANGE, 161, "a step left a velocity past DRAPE_MAX_VELOCITY or a position farther than DRAPE_MAX_COORDINATE from the origin, even at max_substeps; its last good state is kept")

/// The id of each message of DRAPE_MESSAGES.
#define DRAPE_MESSAGE_ENUM_ENTRY(id, number, text) id = number,
typedef enum drape_message { DRAPE_MESSAGES(DRAPE_MESSAGE_ENUM_ENTRY) } drape_message;
#undef DRAPE_MESSAGE_ENUM_ENTRY

/// The text of a message id ("unknown message" for an id outside DRAPE_MESSAGES); never NULL.
DRAPE_API const char* drape_message_string(int32_t message);

/// Optional log callback: severity, the message's stable id (a drape_message), one line of text
/// without newline (the calling function's name, then the message's text), and the def's user
/// pointer. Match the id, not the text. (The id was added in 0.3.)
typedef void drape_log_fn(int32_t severity, int32_t message, const char* text, void* user);

/// Task callbacks (optional): enqueue runs task(begin, end, worker, task_context) over [0, count)
/// in chunks of at least min_range, possibly on other threads, and returns a handle for finish.
typedef void drape_task_fn(int32_t begin, int32_t end, uint32_t worker, void* task_context);
/// Runs or schedules a task over [0, count); returns a token passed to finish (NULL if run already).
typedef void* drape_enqueue_task_fn(drape_task_fn* task, int32_t count, int32_t min_range,
                                    void* task_context, void* user);
/// Waits until the task behind the token from enqueue has finished.
typedef void drape_finish_task_fn(void* token, void* user);

/// Steps below sleep_speed after which a surface falls asleep.
#define DRAPE_SLEEP_STEPS 60

/// Alignment the caller's memory block must have.
#define DRAPE_MEMORY_ALIGNMENT 16

/// Limits of what the API takes (0.3). Positions, pin targets, origins and translations are in
/// metres within DRAPE_MAX_COORDINATE of the world origin (10 000 km: far beyond any game world,
/// well inside what a step can square without overflow); velocities up to DRAPE_MAX_VELOCITY m/s;
/// accelerations (gravity) up to DRAPE_MAX_ACCELERATION m/s^2; point forces up to DRAPE_MAX_FORCE N;
/// grid spacing within [DRAPE_MIN_SPACING, DRAPE_MAX_SPACING] m, where float still resolves the
/// motion of a step (at 1e6 m a side float's 2 m steps swallow a cloth's motion). Larger values are
/// refused with DRAPE_ERROR_INVALID_ARGUMENT; the scene loader applies the same limits.
#define DRAPE_MAX_COORDINATE 1e7
#define DRAPE_MAX_VELOCITY 1e5
#define DRAPE_MAX_ACCELERATION 1e5
#define DRAPE_MAX_FORCE 1e9
#define DRAPE_MIN_SPACING 1e-4
#define DRAPE_MAX_SPACING 1e2
/// Largest material thickness in metres (0.4): a collider pushes cloth this far from itself.
#define DRAPE_MAX_THICKNESS 1e2
/// The stiffness drape_real resolves (0.4): each metric entry Phi of a surface is at most DRAPE_MAX_STIFFNESS_RATIO x
/// density x DRAPE_REFERENCE_GRAVITY x h / epsilon (h the smaller grid spacing, epsilon FLT_EPSILON or DBL_EPSILON of
/// drape_real): stiffer, the strain gravity makes over a cell is below what the real resolves, and a free sheet did not
/// fall (docs/robustness.md). The default sheet (0.2 kg/m^2, 20 x 20 nodes on 1 m) takes Phi up to 1.4e7 J/m^2 in float.
#define DRAPE_MAX_STIFFNESS_RATIO 16
/// The gravity DRAPE_MAX_STIFFNESS_RATIO is measured against, in m/s^2 (whatever the world's gravity).
#define DRAPE_REFERENCE_GRAVITY 9.8
/// How far a collider pose's rotation may be from orthonormal: every entry of R R^T - I within this
/// (a float rotation built from sines and cosines is within 1e-6; a scale of 1 + 5e-6 or a shear of
/// 1e-5 is refused). (0.3)
#define DRAPE_ROTATION_TOLERANCE 1e-5

/// "Until the end of the run" for the until field of pins and forces.
#define DRAPE_FOREVER (-1)

/// Border conventions of the difference operators (docs/model.md, "Difference operators and borders").
#define DRAPE_BOUNDARY_INWARD 0 ///< stencils always taken towards the inside of the grid (the paper's)
#define DRAPE_BOUNDARY_ZEROED 1 ///< derivatives whose stencil leaves the grid are zero (Wu and Melo's)
#define DRAPE_GEOMETRY_PAPER 0   ///< the paper's one-sided differences for a1, a2 and D12 (the default)
#define DRAPE_GEOMETRY_CENTRED 1 ///< estimates symmetric on the grid: folds without a staircase (docs/model.md)

/// substeps value that lets the stability estimate choose the number of substeps each step.
#define DRAPE_SUBSTEPS_AUTO (-1)

/// Vector instructions of the force kernels (drape_world_def.vector_instructions). Both choices
/// give bit-identical results; AUTO is faster where the CPU has more than the build targets.
/// (Added in 0.2, with drape_world_counters.avx2_kernels and drape_cpu_has_avx2.)
#define DRAPE_VECTORS_AUTO 0     ///< the widest the CPU offers of those the build carries (x86: AVX2, found by cpuid)
#define DRAPE_VECTORS_BASELINE 1 ///< only those of the build's target (SSE2 on x86-64 by default)

/// Time integrators.
#define DRAPE_INTEGRATOR_EULER 0  ///< the paper's eqs. 17-19: v += a dt, then r += v dt
#define DRAPE_INTEGRATOR_VERLET 1 ///< the paper's eq. 20, started second order
#define DRAPE_INTEGRATOR_SEMI_IMPLICIT 2 ///< Wu and Melo's: the stiffness linear in r(t + dt) implicit, solved by CG
/// Backward Euler of the whole model by Newton with a line search and multigrid-preconditioned CG;
/// stable at a frame step with stiff material (docs/implicit.md). (Added in 0.3.)
#define DRAPE_INTEGRATOR_IMPLICIT 3

/// Time schemes of the implicit integrator (drape_surface_def.implicit_scheme; docs/implicit.md,
/// "Time schemes"). (Added in 0.6.)
#define DRAPE_IMPLICIT_BACKWARD_EULER 0 ///< backward Euler (default): first order, damps a swing at a frame step
#define DRAPE_IMPLICIT_BDF2 1           ///< BDF2 (second order) in the same Newton solve; its first step, and any after
                                        ///< a change of step or of the state from outside, is backward Euler
#define DRAPE_IMPLICIT_PROJECTED 2      ///< backward Euler, then an energy-momentum projection of the velocities that gives
                                        ///< back what the step lost (less damping), never above its start
#define DRAPE_IMPLICIT_BDF2_PROJECTED 3 ///< BDF2, then the same projection

/// Phases of a custom effect's callback within each substep.
#define DRAPE_EFFECT_PHASE_FORCES 0    ///< after the built-in forces: add to fx, fy, fz
#define DRAPE_EFFECT_PHASE_CONSTRAIN 1 ///< after the update, before the pins: move x, y, z (and v)

/// What a custom effect sees and may change: the surface's arrays (node i = k + m l).
typedef struct drape_effect_state {
    int32_t resolution[2];   ///< m, n
    int32_t node_count;
    int32_t phase;           ///< DRAPE_EFFECT_PHASE_FORCES or DRAPE_EFFECT_PHASE_CONSTRAIN
    int64_t iteration;       ///< the surface's iteration being computed
    drape_real time_step;    ///< the substep h
    drape_real *x, *y, *z;   ///< positions
    drape_real *vx, *vy, *vz; ///< velocities
    drape_real *wx, *wy, *wz; ///< Verlet's half-step velocities (r(t) - r(t - h)) / h, to change with v; NULL with Euler
    drape_real *fx, *fy, *fz; ///< forces of the substep (add to them in the forces phase)
    const drape_real* inverse_mass; ///< 1 / (mu A) per node
    double work_bound;       ///< set by the callback: an upper bound of the energy it adds this substep (the guard allows for it)
    double origin[3];        ///< the surface's local frame: x, y, z above are relative to it (world = origin + x) (0.3)
} drape_effect_state;

/// A custom effect (wind field, collider): called on the stepping thread twice a substep. It may
/// change its surface's arrays; it may not call into the world (such calls return DRAPE_ERROR_BUSY).
typedef void drape_effect_fn(drape_effect_state* state, void* user);

/// A world: its capacities, environment and callbacks. Get one from drape_default_world_def().
typedef struct drape_world_def {
    uint32_t surface_capacity;    ///< surfaces alive at once
    uint32_t node_capacity;       ///< grid nodes summed over the live surfaces
    uint32_t constraint_capacity; ///< pin and force records (one per node each) summed over surfaces
    drape_real gravity[3];        ///< acceleration of gravity in m/s^2; default (0, -9.8, 0)
    drape_real fluid_viscosity;   ///< nu of the viscous fluid in kg/(m^2 s), >= 0; 0 (default) turns the fluid off
    drape_real fluid_velocity[3]; ///< velocity u of the fluid (the wind) in m/s; default 0
    drape_log_fn* log;            ///< optional; called for each error a call returns (from a worker thread
                                  ///< when the error happens inside a task)
    void* log_user;               ///< passed to log
    drape_enqueue_task_fn* enqueue_task; ///< optional; NULL runs everything on the calling thread
    drape_finish_task_fn* finish_task;   ///< required with enqueue_task
    void* task_user;              ///< passed to enqueue_task and finish_task
    uint32_t worker_count;        ///< distinct worker indices the task callbacks may pass, >= 1
    int32_t vector_instructions;  ///< DRAPE_VECTORS_AUTO (default) or DRAPE_VECTORS_BASELINE
    uint32_t internal_value;      ///< set by drape_default_world_def(); do not touch
    uint32_t collider_capacity;   ///< colliders alive at once, <= 4096 (default 16)
} drape_world_def;

/// Material of the paper's eq. 3: mass and damping densities and the tensors Phi, Psi, Theta.
typedef struct drape_material {
    drape_real density;      ///< mu, mass per rest area in kg/m^2, > 0
    drape_real damping;      ///< gamma, damping per rest area in kg/(m^2 s), >= 0
    drape_real metric[3];    ///< Phi as [11, 12, 22] in J/m^2, >= 0: resistance to metric change
    drape_real curvature[3]; ///< Psi as [11, 12, 22] in J, >= 0: resistance to curvature change
    drape_real coupling[3];  ///< Theta as [11, 12, 22] in J/m, any sign: couples metric and curvature
    drape_real thickness;    ///< collision distance in m, > 0 (default 0.01): to colliders, and between the layers of
                             ///< a self-colliding surface (there at most half the smaller grid spacing)
    drape_real friction;     ///< Coulomb coefficient against colliders and between layers, >= 0 (default 0.3)
} drape_material;

/// A rectangular surface. Get one from drape_default_surface_def().
typedef struct drape_surface_def {
    int32_t resolution[2];  ///< m x n nodes along x1 and x2, each >= 3
    drape_real size[2];     ///< rest width along axis1 and height along axis2 in metres, > 0
    drape_real origin[3];   ///< rest position of node C1 = [0, 0], in metres
    drape_real axis1[3];    ///< unit direction of x1 (k); orthogonal to axis2
    drape_real axis2[3];    ///< unit direction of x2 (l)
    drape_material material;
    int32_t boundary;       ///< DRAPE_BOUNDARY_INWARD (default) or DRAPE_BOUNDARY_ZEROED
    int32_t integrator;     ///< DRAPE_INTEGRATOR_EULER (default), _VERLET, _SEMI_IMPLICIT or _IMPLICIT
    int32_t substeps;       ///< whole substeps per world step, >= 1 (default 1), or DRAPE_SUBSTEPS_AUTO
    int32_t max_substeps;   ///< ceiling for "auto" and for the guard's retries (default 64)
    drape_real max_speed;   ///< optional speed clamp for every node in m/s; 0 (default) turns it off
    drape_real sleep_speed; ///< a surface whose nodes all stay below this speed (m/s) for DRAPE_SLEEP_STEPS steps, with
                            ///< no constraint about to start or end, sleeps until something changes; 0 never sleeps
    drape_real solver_tolerance; ///< semi-implicit and implicit: CG stops at this relative residual, in (0, 1) (default 1e-4)
    int32_t solver_iterations;   ///< semi-implicit: CG iterations at most per substep; implicit: per Newton step (default 50)
    drape_effect_fn* effect; ///< optional custom effect, called each substep
    void* effect_user;      ///< passed to effect
    void* user_data;        ///< yours; returned by drape_surface_get_info
    int32_t tethers;        ///< 1: each free node stays within its rest geodesic distance (along the grid) of its
                            ///< nearest active pin, a one-sided limit (every integrator); 0 (default) off. (0.3)
    uint32_t internal_value; ///< set by drape_default_surface_def(); do not touch
    /* 0.3 */
    drape_real newton_tolerance; ///< implicit only: Newton stops when |grad| <= this times its scale, in (0, 1) (default 1e-2)
    int32_t newton_iterations;   ///< implicit only: Newton steps at most per substep, 1 to 1000 (default 10); 1 with
                                 ///< solver_tolerance 0.5 is a game's budget (docs/implicit.md, "Few Newton steps");
                                 ///< with tethers at least 2
    int32_t self_collision; ///< 1: the surface does not pass through itself (docs/self-collision.md): after every step
                            ///< no two of its triangles that share no node intersect, and nodes keep about
                            ///< material.thickness from the triangles around other nodes; 0 (default): off, free. (0.3)
    /* 0.4 */
    drape_real strain_limit; ///< a step of "implicit" or "semi-implicit" (whose energy the guard cannot judge) that
                             ///< leaves a grid edge stretched or shrunk past |length / rest - 1| = this, further
                             ///< than at its start, is counted in overstretched_steps and logged
                             ///< (docs/characters.md, "Blow-ups"); default 2 (the paper's soft flag reaches 0.74), the
                             ///< game preset 0.5; 0 turns the check off. (0.4)
    int32_t strain_retry;    ///< 1: such a step is also undone and retried with 4 times the substeps, and fails
                             ///< (DRAPE_ERROR_UNSTABLE, the state kept) at max_substeps; 0 (default; 1 in the game
                             ///< preset): it is kept, counted and logged. (0.4)
    /* 0.5 */
    int32_t geometry;        ///< DRAPE_GEOMETRY_PAPER (default) or DRAPE_GEOMETRY_CENTRED: how a1, a2, the metric and the
                             ///< curvature are estimated on the grid (docs/model.md, "Centred geometry"). (0.5)
    /* 0.6 */
    int32_t implicit_scheme; ///< implicit only: DRAPE_IMPLICIT_BACKWARD_EULER (default), _BDF2, _PROJECTED or
                             ///< _BDF2_PROJECTED (docs/implicit.md, "Time schemes"). (0.6)
} drape_surface_def;

/// A pin: holds one node at its rest position (or at target) during iterations [from, until).
typedef struct drape_pin_def {
    int32_t node[2];      ///< [k, l]
    int64_t from;         ///< first iteration held (iterations count this surface's world steps)
    int64_t until;        ///< first iteration released, or DRAPE_FOREVER
    int32_t has_target;   ///< 0: hold at rest; 1: hold at target
    drape_real target[3]; ///< where the node is held when has_target is 1, in metres
    uint32_t internal_value; ///< set by drape_default_pin_def(); do not touch
} drape_pin_def;

/// A point force: adds force to one node during iterations [from, until).
typedef struct drape_force_def {
    int32_t node[2];      ///< [k, l]
    int64_t from;         ///< first iteration it acts
    int64_t until;        ///< first iteration it no longer acts, or DRAPE_FOREVER
    drape_real force[3];  ///< in newtons
    uint32_t internal_value; ///< set by drape_default_force_def(); do not touch
} drape_force_def;

/// A surface handle: slot index + 1, a generation and the owning world's tag. All zero is null.
/// (0.3: generation and world_tag widened to 32 bits.) A slot whose generation would wrap is
/// retired, so a stale handle never names a live surface. A world created again in the same block
/// continues its dead predecessor's generations, so the old handles stay dead (unless the block
/// was overwritten in between: then the core cannot tell; when a block's generations run out they
/// start again under a new tag). world_tag comes from the block's
/// address: worlds alive at once have different tags unless their blocks lie a multiple of
/// 64 GiB apart (the tag keeps 32 bits of the address).
typedef struct drape_surface_id {
    uint32_t index1;
    uint32_t generation;
    uint32_t world_tag;
} drape_surface_id;

/// What a surface is, for size queries: node i = k + m l of every array is node [k, l].
typedef struct drape_surface_info {
    int32_t resolution[2];  ///< m, n
    int32_t node_count;     ///< m n: arrays of positions hold 3 node_count reals
    int32_t boundary;
    int32_t integrator;
    int32_t substeps;
    int32_t pin_count;
    int32_t force_count;
    int32_t degenerate_nodes; ///< nodes whose normal was undefined at the last force evaluation
    int32_t last_substeps;  ///< substeps the last step took (after "auto" and the guard's retries)
    int32_t rejected_steps; ///< steps the guard undid and retried, since creation
    int32_t failed_steps;   ///< steps the guard gave up on (DRAPE_ERROR_UNSTABLE), since creation
    int32_t asleep;         ///< 1 while the surface sleeps (its steps cost next to nothing)
    int64_t iteration;      ///< world steps this surface has taken
    drape_real spacing[2];  ///< h1, h2 in metres
    void* user_data;
    int32_t solver_iterations; ///< semi-implicit: CG iterations of the last substep; implicit: summed over its Newton steps
    drape_real solver_residual; ///< semi-implicit and implicit: relative residual CG reached in its last solve
    double origin[3];       ///< the surface's local frame in world coordinates: the core steps positions relative to
                            ///< it, so that a cloth far from the world origin behaves as at the origin (0.3)
    /* 0.3 */
    int32_t newton_iterations;  ///< implicit: Newton steps of the last substep
    drape_real newton_residual; ///< implicit: decrement / scale reached in the last substep (docs/implicit.md)
    int32_t unconverged_steps;  ///< substeps whose solver stopped short of its tolerance, since creation (logged)
    int32_t needed_substeps; ///< after a step that failed (DRAPE_ERROR_UNSTABLE): the substeps the stability estimate
                             ///< asked for at its dt (-1 if it had none), else 0. (0.3)
    int64_t solver_iterations_total; ///< semi-implicit and implicit: CG iterations summed over every step. (0.3)
    int32_t tethered_nodes;  ///< nodes under a tether (tethers on and a pin active), from the last recomputation. (0.3)
    int32_t self_contacts;   ///< self-collision: node-triangle and edge-edge contacts of the last step (0 when off). (0.3)
    int32_t self_rollbacks;  ///< self-collision: nodes the fail-safe put back to their start of the last step. (0.3)
    int32_t self_overloaded_steps; ///< self-collision: steps that ran out of its work budget (docs/self-collision.md),
                                   ///< since creation; each is logged. (0.3)
    int32_t energy_limited_steps;  ///< implicit: substeps that would have gained energy (unconverged, or moved by the
                                   ///< tethers' projection) and gave it back from their velocities (docs/implicit.md,
                                   ///< "Few Newton steps"), since creation. (0.3)
    drape_real max_strain;         ///< the largest |length / rest - 1| over the grid's edges now (one pass over them). (0.4)
    int32_t overstretched_steps;   ///< steps the strain limit undid (each retried, or failed at max_substeps), since
                                   ///< creation; each is logged (DRAPE_MESSAGE_OVERSTRETCHED). (0.4)
    int32_t inside_steps;          ///< steps in which nodes began a substep inside a collider and were taken out of it
                                   ///< gradually (DRAPE_MESSAGE_STARTS_INSIDE), since creation. (0.4)
} drape_surface_info;

/// Energies of a surface in joules: kinetic, internal (the Cosserat energy E) and gravity (-sum m g . r).
typedef struct drape_energy {
    double kinetic;
    double internal;
    double gravity;
} drape_energy;

/// Counters of a world, for tests and tools.
typedef struct drape_world_counters {
    uint32_t surface_count;
    uint32_t node_count;
    uint32_t constraint_count;
    size_t bytes_used;
    size_t bytes_capacity;
    uint32_t avx2_kernels; ///< 1 if the force kernels run their AVX2 copy (chosen at creation)
} drape_world_counters;

/// The opaque world; it lives inside the caller's memory block.
typedef struct drape_world drape_world;

/// Defaults: 16 surfaces, 16384 nodes, 1024 constraints, 16 colliders, gravity (0, -9.8, 0), no fluid.
DRAPE_API drape_world_def drape_default_world_def(void);
/// Defaults: a 20 x 20 flat sheet of 1 m x 1 m in the x-y plane, the default material, inward borders, Euler,
/// 1 substep (at most 64), sleep below 0.02 m/s, no speed clamp, no custom effect; for the semi-implicit
/// scheme CG to a relative residual of 1e-4 in at most 50 iterations.
DRAPE_API drape_surface_def drape_default_surface_def(void);
/// The "game" preset (docs/characters.md): sets def's integration settings to what drape recommends for cloth on
/// characters at one step a frame (implicit, 1 substep, CG to 5 %, strain_limit 0.5, max_substeps 16) and leaves
/// its grid, material and effects as they are; NULL is DRAPE_ERROR_INVALID_ARGUMENT. (0.4)
DRAPE_API drape_result drape_surface_def_use_game_preset(drape_surface_def* def);
/// Defaults: density 0.2 kg/m^2, damping 0, metric 2000 J/m^2, curvature 0.5 J, coupling 0, thickness 0.01 m, friction 0.3.
DRAPE_API drape_material drape_default_material(void);
/// Defaults: node [0, 0], held at rest for the whole run.
DRAPE_API drape_pin_def drape_default_pin_def(void);
/// Defaults: node [0, 0], zero force for the whole run.
DRAPE_API drape_force_def drape_default_force_def(void);

/// Bytes of memory a world with these capacities needs; 0 if the def is invalid.
DRAPE_API size_t drape_world_memory_size(const drape_world_def* def);
/// Builds a world inside memory (aligned to DRAPE_MEMORY_ALIGNMENT, bytes long); nothing is made on error.
/// The block must stay where it is while the world lives: the world holds pointers into it. A copy
/// of the block elsewhere is not a world (every call on it returns DRAPE_ERROR_INVALID_ARGUMENT).
DRAPE_API drape_result drape_world_create(const drape_world_def* def, void* memory, size_t bytes,
                                          drape_world** out_world);
/// Ends a world: its handles become invalid and the caller may reuse the memory.
DRAPE_API drape_result drape_world_destroy(drape_world* world);
/// Advances every surface by dt seconds (each in its own substeps) and counts one iteration.
/// Per surface: a surface whose step fails (DRAPE_ERROR_UNSTABLE) keeps exactly the state it had
/// before the call, pinned nodes included, and does not count the iteration; the other surfaces
/// advance. The result is the first failure in slot order, or DRAPE_OK. After a failure every
/// collider keeps the pose it had and the pose set for the step, so the step can be tried again. While
/// it runs, the world's callbacks may not call into this world: every call but drape_surface_is_valid,
/// drape_collider_is_valid, drape_surface_get_info and drape_world_get_counters returns
/// DRAPE_ERROR_BUSY and changes nothing (collider queries included: mid-step, the pose is neither).
DRAPE_API drape_result drape_world_step(drape_world* world, drape_real dt);
/// Sets the gravity acceleration of every surface.
DRAPE_API drape_result drape_world_set_gravity(drape_world* world, const drape_real gravity[3]);
/// Sets the viscous fluid (viscosity >= 0, 0 turns it off) and its velocity.
DRAPE_API drape_result drape_world_set_fluid(drape_world* world, drape_real viscosity,
                                             const drape_real velocity[3]);
/// Fills counters with the world's use of its capacities.
DRAPE_API drape_result drape_world_get_counters(const drape_world* world, drape_world_counters* counters);
/// Why the world's most recent failed call failed, with or without a log callback: writes its message id (a
/// drape_message) to *message unless message is NULL and returns "function: text", the line the log callback got.
/// DRAPE_MESSAGE_NONE and "no message" before any failure; DRAPE_MESSAGE_WORLD_NOT_LIVE for a NULL or dead world.
/// Kept until the next failure on this world (a success does not clear it); the text lives in the world's block.
/// Not recorded: failures of calls made from the world's callbacks while it steps (their DRAPE_ERROR_BUSY is the
/// reason; the step records its own failure when it returns) and warnings (the log and drape_surface_info count
/// those). A failing call writes the record, so failing calls on one world from several threads race. (0.3)
DRAPE_API const char* drape_world_last_message(const drape_world* world, int32_t* message);
/// Before a world exists: what drape_world_create would refuse in def, as a message id (DRAPE_MESSAGE_NONE when
/// the def is fine; DRAPE_MESSAGE_NULL_ARGUMENT, DRAPE_MESSAGE_DEF_NOT_DEFAULTED or a capacity's message). The memory
/// block's problems are told by drape_world_create's result alone: DRAPE_ERROR_MISALIGNED, DRAPE_ERROR_OUT_OF_MEMORY
/// (smaller than drape_world_memory_size, which is 0 for a def this refuses). (0.3)
DRAPE_API int32_t drape_world_def_problem(const drape_world_def* def);

/// Creates a surface at rest in its initial shape S0; nothing is made on error.
DRAPE_API drape_result drape_surface_create(drape_world* world, const drape_surface_def* def,
                                            drape_surface_id* out_surface);
/// Destroys a surface and gives its memory back to the world.
DRAPE_API drape_result drape_surface_destroy(drape_world* world, drape_surface_id surface);
/// 1 if the handle names a live surface of this world, else 0.
DRAPE_API int32_t drape_surface_is_valid(const drape_world* world, drape_surface_id surface);
/// The size query: resolution, node count and state counters.
DRAPE_API drape_result drape_surface_get_info(const drape_world* world, drape_surface_id surface,
                                              drape_surface_info* info);
/// Copies positions in metres as x, y, z per node into xyz (capacity reals long, at least 3 node_count).
DRAPE_API drape_result drape_surface_get_positions(const drape_world* world, drape_surface_id surface,
                                                   drape_real* xyz, size_t capacity);
/// Copies the rest positions (the initial surface S0) like drape_surface_get_positions.
DRAPE_API drape_result drape_surface_get_rest_positions(const drape_world* world, drape_surface_id surface,
                                                        drape_real* xyz, size_t capacity);
/// Copies velocities (m/s) like drape_surface_get_positions.
DRAPE_API drape_result drape_surface_get_velocities(const drape_world* world, drape_surface_id surface,
                                                    drape_real* xyz, size_t capacity);
/// Copies the model's unit normals n = unit(a1 x a2); (0, 0, 0) where a node is degenerate.
DRAPE_API drape_result drape_surface_get_normals(drape_world* world, drape_surface_id surface,
                                                 drape_real* xyz, size_t capacity);
/// Computes the internal force -dE/dr (newtons) at the current positions into xyz.
DRAPE_API drape_result drape_surface_get_internal_forces(drape_world* world, drape_surface_id surface,
                                                         drape_real* xyz, size_t capacity);
/// Replaces the positions (3 node_count finite reals); velocities are kept.
DRAPE_API drape_result drape_surface_set_positions(drape_world* world, drape_surface_id surface,
                                                   const drape_real* xyz, size_t count);
/// Replaces the velocities (3 node_count finite reals).
DRAPE_API drape_result drape_surface_set_velocities(drape_world* world, drape_surface_id surface,
                                                    const drape_real* xyz, size_t count);
/// Computes the kinetic, internal and gravity energies of the current state.
DRAPE_API drape_result drape_surface_get_energy(drape_world* world, drape_surface_id surface,
                                                drape_energy* energy);
/// Adds a pin record; uses one unit of the world's constraint capacity.
DRAPE_API drape_result drape_surface_add_pin(drape_world* world, drape_surface_id surface,
                                             const drape_pin_def* pin);
/// Adds a point-force record; uses one unit of the world's constraint capacity.
DRAPE_API drape_result drape_surface_add_force(drape_world* world, drape_surface_id surface,
                                               const drape_force_def* force);
/// The stable explicit time step of the current state in seconds: 2 / omega_max from a bound on the
/// tangent stiffness over the node masses, reduced for damping and the fluid (docs/model.md, "Stability").
/// 1e30 for a surface without stiffness; DRAPE_ERROR_OVERFLOW (nothing written) where the bound overflows drape_real.
DRAPE_API drape_result drape_surface_stable_time_step(drape_world* world, drape_surface_id surface,
                                                      drape_real* time_step);
/// Moves the surface, its rest shape and its pin targets rigidly: r -> R r + t (t in metres), R a 3x3
/// row-major rotation; velocities are rotated (keep_velocity 1) or cleared (0).
DRAPE_API drape_result drape_surface_teleport(drape_world* world, drape_surface_id surface,
                                              const drape_real rotation[9], const drape_real translation[3],
                                              int32_t keep_velocity);
/// Wakes a sleeping surface (any change through the API wakes it too).
DRAPE_API drape_result drape_surface_wake(drape_world* world, drape_surface_id surface);
/// Removes every pin and force of the surface.
DRAPE_API drape_result drape_surface_clear_constraints(drape_world* world, drape_surface_id surface);

/* ---- colliders ---- */

/// Collider shapes (drape_collider_def.shape).
#define DRAPE_COLLIDER_PLANE 0   ///< point and unit normal; the normal points to the free side
#define DRAPE_COLLIDER_SPHERE 1  ///< center and radius
#define DRAPE_COLLIDER_CAPSULE 2 ///< segment a-b and radius
#define DRAPE_COLLIDER_BOX 3     ///< center, half_extents along three orthonormal axes

/// friction value of a collider that takes each surface's material friction.
#define DRAPE_FRICTION_MATERIAL (-1)

/// A rigid collider, in world coordinates at its reference pose. Get one from drape_default_collider_def().
typedef struct drape_collider_def {
    int32_t shape;            ///< DRAPE_COLLIDER_*
    drape_real point[3];      ///< plane: a point of the plane
    drape_real normal[3];     ///< plane: unit normal, towards the free side
    drape_real center[3];     ///< sphere and box: the center
    drape_real a[3], b[3];    ///< capsule: the ends of its segment (distinct)
    drape_real radius;        ///< sphere and capsule: > 0
    drape_real half_extents[3]; ///< box: > 0 along each axis
    drape_real axes[9];       ///< box: three orthonormal axes, one a row (default the world axes)
    drape_real friction;      ///< Coulomb coefficient >= 0, or DRAPE_FRICTION_MATERIAL (default)
    uint32_t internal_value;  ///< set by drape_default_collider_def(); do not touch
} drape_collider_def;

/// A collider handle: slot index + 1, a generation and the owning world's tag (as a surface's). All zero is null.
typedef struct drape_collider_id {
    uint32_t index1;
    uint32_t generation;
    uint32_t world_tag;
} drape_collider_id;

/// Defaults: a sphere of radius 0.5 at the origin (plane normal +y, capsule from the origin to
/// (0, 1, 0), box half extents 0.5 on the world axes), friction DRAPE_FRICTION_MATERIAL.
DRAPE_API drape_collider_def drape_default_collider_def(void);
/// Creates a collider at its reference pose (identity); uses one unit of collider_capacity.
/// Every surface keeps material.thickness from it (docs/scenes.md, environment.colliders, states the contract).
DRAPE_API drape_result drape_collider_create(drape_world* world, const drape_collider_def* def,
                                             drape_collider_id* out_collider);
/// Destroys a collider; its handle becomes stale.
DRAPE_API drape_result drape_collider_destroy(drape_world* world, drape_collider_id collider);
/// 1 if the handle names a live collider of this world, else 0.
DRAPE_API int32_t drape_collider_is_valid(const drape_world* world, drape_collider_id collider);
/// Sets the pose the collider has at the end of the next drape_world_step: x -> R x + t applied
/// to the def's geometry (R row-major, right-handed, orthonormal within DRAPE_ROTATION_TOLERANCE;
/// NULL for the identity); the placed centre, point or capsule ends must lie within
/// DRAPE_MAX_COORDINATE. Over that step its centre moves from the previous pose on a straight line and
/// it turns about the centre at a constant rate on the shortest arc (half a turn in one step is fine),
/// dragging cloth by friction. Before the first step after its creation, the pose is where it starts.
DRAPE_API drape_result drape_collider_set_pose(drape_world* world, drape_collider_id collider,
                                               const drape_real rotation[9], const drape_real translation[3]);
/// The collider's geometry at its current pose, in world coordinates, as a def (for drawing).
DRAPE_API drape_result drape_collider_get_geometry(const drape_world* world, drape_collider_id collider,
                                                   drape_collider_def* geometry);
/// Writes the handles of the live colliders in slot order (creation order in a world that never
/// destroyed one) into ids, up to capacity; *count gets the number of live colliders.
DRAPE_API drape_result drape_world_get_colliders(const drape_world* world, drape_collider_id* ids,
                                                 size_t capacity, size_t* count);
/// Moving attachments: gives pins first_pin .. first_pin + count - 1 (numbered from 0 in the order
/// drape_surface_add_pin added them, so a pin's number is info.pin_count before its add) the targets
/// xyz (3 count finite reals, world coordinates), for the end of the next drape_world_step. That step
/// carries each node along the straight line from where its pin held it to the target, through its
/// substeps, with the line's velocity (target - start) / dt; a still pin is held with velocity 0. Call it
/// once a frame before the step; a failed step keeps the targets and leaves every node as it was. (0.3)
DRAPE_API drape_result drape_surface_set_pin_targets(drape_world* world, drape_surface_id surface, int32_t first_pin,
                                                     int32_t count, const drape_real* xyz);
/// Materials in physical units: sets metric (Phi) from the membrane stiffness Y (N/m, a uniaxial stretch without
/// lateral contraction: Phi = Y / 8 in every entry, whose 12 entry gives an isotropic sheet's shear modulus Y / 2)
/// and curvature (Psi) from the bending stiffness D (N m: Psi = D / 2); docs/materials.md derives both and lists
/// fabrics. Both finite and >= 0, else DRAPE_ERROR_INVALID_ARGUMENT and nothing changes. (0.3)
DRAPE_API drape_result drape_material_set_stiffness(drape_material* material, drape_real stretch_stiffness,
                                                    drape_real bending_stiffness);

#ifdef __cplusplus
}
#endif

#endif
