/* libFuzzer harness for the scene loader: tokenise, validate (with the first error, and with every
 * error, which must agree), build the world when it is small, take one step. Built and run by `make fuzz` (clang, -fsanitize=fuzzer,address,undefined). */
#include "drape/drape.h"
#include "drape/drape_json.h"
#include "drape/drape_scene.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#define MAX_WORLD_BYTES ((size_t)64 << 20)
#define MAX_STEP_WORK 1000000
/* Self-collision's worst step is bounded by its work budget (SELF_WORK_PER_NODE box tests a node and
 * phase, src/self_collision.h): about a millisecond a node at -O2 and some 30 times that in this
 * build, so a self-colliding surface is stepped only when it is small enough to stay well inside
 * libFuzzer's -timeout. */
#define MAX_SELF_COLLIDING_NODES 256

int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const char* text = (const char*)data;
    drape_scene_error error;
    drape_scene scene;
    size_t bytes = 0;
    void* workspace;
    char line[512];
    if (drape_scene_workspace_size(text, size, &bytes, &error) != DRAPE_SCENE_OK) {
        drape_scene_format_error(&error, "fuzz.json", line, sizeof line);
        return 0;
    }
    workspace = malloc(bytes > 0 ? bytes : 1);
    if (workspace == NULL) {
        return 0;
    }
    {
        /* The all-errors reading agrees with the first-error one: same result, and (when it goes
         * on past a scene error) at least the one error, each located and formatted. */
        drape_scene_error errors[4];
        int32_t count = -1;
        int32_t i;
        drape_scene_result all = drape_scene_parse_all_errors(text, size, workspace, bytes, &scene, errors, 4, &count);
        drape_scene_result first = drape_scene_parse(text, size, workspace, bytes, &scene, &error);
        if (all != first || (all == DRAPE_SCENE_OK) != (count == 0) || count < 0) {
            abort();
        }
        for (i = 0; i < count && i < 4; i++) {
            drape_scene_format_error(&errors[i], "fuzz.json", line, sizeof line);
            if (all == DRAPE_SCENE_ERROR_SCENE && (errors[i].line < 1 || errors[i].path[0] == '\0')) {
                abort();
            }
        }
    }
    if (drape_scene_parse(text, size, workspace, bytes, &scene, &error) == DRAPE_SCENE_OK) {
        size_t needed = drape_world_memory_size(&scene.world_def);
        void* memory = NULL;
        if (needed > 0 && needed <= MAX_WORLD_BYTES && posix_memalign(&memory, DRAPE_MEMORY_ALIGNMENT, needed) == 0) {
            drape_world* world = NULL;
            drape_surface_id surface;
            /* Half the block first: a clean out-of-memory error, then the real build. */
            drape_scene_build(&scene, memory, needed / 2, &world, &surface, &error);
            if (drape_scene_build(&scene, memory, needed, &world, &surface, &error) == DRAPE_SCENE_OK) {
                int64_t work = (int64_t)scene.world_def.node_capacity * scene.surface_def.substeps;
                const int small = !scene.surface_def.self_collision || scene.world_def.node_capacity <= MAX_SELF_COLLIDING_NODES;
                if (work <= MAX_STEP_WORK && small) {
                    drape_world_step(world, scene.time_step);
                }
                drape_world_destroy(world);
            }
            free(memory);
        }
    } else {
        drape_scene_format_error(&error, "fuzz.json", line, sizeof line);
    }
    free(workspace);
    return 0;
}
