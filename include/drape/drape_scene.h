/* drape: the scene loader for drape-scene/1 files (docs/scenes.md documents every key).
 * It allocates nothing: a size query tells the workspace the caller provides, the parsed scene
 * says how large a world it needs, and the world is built in the caller's block through the
 * public core API. MIT licence: see LICENSE. */
#ifndef DRAPE_SCENE_H
#define DRAPE_SCENE_H

#include "drape.h"

#ifdef __cplusplus
extern "C" {
#endif

#ifdef DRAPE_DOUBLE
#define drape_scene_workspace_size drape_scene_workspace_size_f64
#define drape_scene_parse drape_scene_parse_f64
#define drape_scene_parse_all_errors drape_scene_parse_all_errors_f64
#define drape_scene_build drape_scene_build_f64
#define drape_scene_format_error drape_scene_format_error_f64
#define drape_scene_result_string drape_scene_result_string_f64
#define drape_scene_move_colliders drape_scene_move_colliders_f64
#define drape_scene_apply_motion drape_scene_apply_motion_f64
#endif

/// Results of the scene loader; DRAPE_SCENE_OK is zero.
typedef enum drape_scene_result {
    DRAPE_SCENE_OK = 0,
    DRAPE_SCENE_ERROR_INVALID_ARGUMENT = 1, ///< a null pointer or a misaligned workspace
    DRAPE_SCENE_ERROR_SYNTAX = 2,           ///< the text is not JSON (RFC 8259)
    DRAPE_SCENE_ERROR_SCENE = 3,            ///< well-formed JSON that is not a valid drape-scene/1 scene
    DRAPE_SCENE_ERROR_BUFFER_TOO_SMALL = 4, ///< the workspace is smaller than drape_scene_workspace_size said
    DRAPE_SCENE_ERROR_OUT_OF_MEMORY = 5,    ///< the memory block is too small for the scene's world
    DRAPE_SCENE_ERROR_CORE = 6              ///< the core refused the scene (core_result says why)
} drape_scene_result;

/// The format string a scene file must carry in its "format" key.
#define DRAPE_SCENE_FORMAT "drape-scene/1"
/// Nesting depth the loader accepts (deeper texts are JSON errors).
#define DRAPE_SCENE_MAX_DEPTH 32
/// Scene errors drape-run lists for one file (a good capacity for drape_scene_parse_all_errors).
#define DRAPE_SCENE_MAX_ERRORS 20
/// Colliders a scene file may list (environment.colliders).
#define DRAPE_SCENE_MAX_COLLIDERS 256
/// Alignment the workspace must have.
#define DRAPE_SCENE_WORKSPACE_ALIGNMENT 8

/// Where and why a scene was rejected.
typedef struct drape_scene_error {
    drape_scene_result result; ///< the result the failing call returned
    int32_t core_result;       ///< the drape_result of the core call that failed, or DRAPE_OK
    int32_t line;              ///< 1-based line of the offending value (0 when no place applies)
    int32_t column;            ///< 1-based column in Unicode code points
    char path[128];            ///< key path such as "surface.resolution[0]"; "" for JSON syntax errors
    char message[256];         ///< what is wrong, e.g. "expected an integer >= 3, got -3"
} drape_scene_error;

/// A parsed and validated scene: defs ready for the core plus the run's parameters.
typedef struct drape_scene {
    drape_world_def world_def;     ///< capacities sized for this scene (one surface), gravity and fluid
    drape_surface_def surface_def; ///< the surface with its material and integration settings
    drape_real time_step;          ///< seconds per iteration (simulation.time_step)
    int64_t iterations;            ///< iterations of a run (simulation.iterations)
    int64_t frame_every;           ///< iterations per frame (simulation.frame_every)
    int32_t pin_count;             ///< pin records after node sets are expanded (one per node)
    int32_t force_count;           ///< force records after node sets are expanded
    const void* internal_items;    ///< the constraint items, inside the workspace; do not touch
    int32_t internal_item_count;   ///< do not touch
    int32_t resolution_line;       ///< where the file gives surface.resolution (1 when absent), for messages
    int32_t resolution_column;     ///< its column
    int32_t time_step_line;        ///< where the file gives simulation.time_step (1 when absent), for messages
    int32_t time_step_column;      ///< its column
    int32_t collider_count;        ///< colliders of environment.colliders
    const void* internal_colliders; ///< the colliders, inside the workspace; do not touch
    const void* internal_keys;     ///< the motion keyframes of colliders and pins, inside the workspace; do not touch
    int32_t moving_pin_count;      ///< pin records whose pins have "motion" keys (drape_scene_apply_motion moves them)
} drape_scene;

/// Size query: tokenises the text and gives the workspace bytes drape_scene_parse needs.
/// Returns DRAPE_SCENE_ERROR_SYNTAX (with line and column in error) if the text is not JSON.
DRAPE_API drape_scene_result drape_scene_workspace_size(const char* text, size_t length, size_t* bytes,
                                                        drape_scene_error* error);

/// Parses and validates a scene into scene, using workspace (aligned to DRAPE_SCENE_WORKSPACE_ALIGNMENT);
/// the workspace must outlive the scene, the text need not. error (may be NULL) gets the first problem.
DRAPE_API drape_scene_result drape_scene_parse(const char* text, size_t length, void* workspace,
                                               size_t workspace_bytes, drape_scene* scene,
                                               drape_scene_error* error);

/// Like drape_scene_parse, but reads on after a scene error: errors[0..capacity) get the first problems
/// found, sorted by line and column, and *error_count how many there were (it may exceed capacity).
/// A JSON syntax error still stops at the first (there is no tree to read): then *error_count is 1.
DRAPE_API drape_scene_result drape_scene_parse_all_errors(const char* text, size_t length, void* workspace,
                                                          size_t workspace_bytes, drape_scene* scene,
                                                          drape_scene_error* errors, int32_t capacity,
                                                          int32_t* error_count);

/// Builds the scene's world in memory (drape_world_memory_size(&scene->world_def) bytes, aligned to
/// DRAPE_MEMORY_ALIGNMENT) with its surface, pins and forces; nothing is left behind on error.
DRAPE_API drape_scene_result drape_scene_build(const drape_scene* scene, void* memory, size_t bytes,
                                               drape_world** out_world, drape_surface_id* out_surface,
                                               drape_scene_error* error);

/// Sets the pose of each collider of the scene's world (built by drape_scene_build) that has a
/// "motion" to its offset at time seconds; call it before each drape_world_step with the time the
/// step ends at, so that the colliders move along their keyframes with their velocity.
DRAPE_API drape_scene_result drape_scene_move_colliders(const drape_scene* scene, drape_world* world, double time);
/// Moves the scene's pins that have "motion" keys to where their motion is at time seconds (the end of the
/// step about to be taken, (iteration + 1) time_step), through drape_surface_set_pin_targets; call it before
/// each drape_world_step of a scene with moving_pin_count > 0. The keys stay in the workspace, not in the core.
DRAPE_API drape_scene_result drape_scene_apply_motion(const drape_scene* scene, drape_world* world,
                                                      drape_surface_id surface, double time, drape_scene_error* error);

/// Writes "file:line:column: path: message" (or "file:line:column: message" when path is empty,
/// "file: message" when there is no line) into out; returns the length it needed, like snprintf.
DRAPE_API size_t drape_scene_format_error(const drape_scene_error* error, const char* file, char* out,
                                          size_t capacity);

/// Names a result ("ok", "JSON syntax error", ...); never returns NULL.
DRAPE_API const char* drape_scene_result_string(drape_scene_result result);

#ifdef __cplusplus
}
#endif

#endif
