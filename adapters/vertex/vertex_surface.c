/* drape vertex adapter: the convenience layer that reads a live surface through the core's public
 * API (kept apart so that programs using only the array-level API do not link the core). */
#include "drape/drape_vertex.h"

#include <string.h>

static drape_result surface_fail(drape_vertex_report* report, drape_result result, const char* message)
{
    if (report != NULL) {
        memset(report, 0, sizeof *report);
        report->message = message;
    }
    return result;
}

static drape_result read_resolution(const drape_world* world, drape_surface_id surface_id, int32_t resolution[2],
                                    drape_vertex_report* report)
{
    if (world == NULL) {
        return surface_fail(report, DRAPE_ERROR_INVALID_ARGUMENT, "world is NULL");
    }
    drape_surface_info info;
    drape_result result = drape_surface_get_info(world, surface_id, &info);
    if (result != DRAPE_OK) {
        return surface_fail(report, result, "drape_surface_get_info failed: not a live surface of this world?");
    }
    resolution[0] = info.resolution[0];
    resolution[1] = info.resolution[1];
    return DRAPE_OK;
}

drape_result drape_vertex_query_surface(const drape_vertex_desc* desc, const drape_world* world,
                                        drape_surface_id surface_id, drape_vertex_sizes* sizes,
                                        drape_vertex_report* report)
{
    int32_t resolution[2];
    drape_result result = read_resolution(world, surface_id, resolution, report);
    if (result != DRAPE_OK) {
        return result;
    }
    return drape_vertex_query(desc, resolution[0], resolution[1], sizes, report);
}

drape_result drape_vertex_write_surface(const drape_vertex_desc* desc, const drape_world* world,
                                        drape_surface_id surface_id, drape_vertex_tracker* tracker,
                                        drape_real* scratch, size_t scratch_count, void* vertices,
                                        size_t capacity, drape_vertex_report* report)
{
    int32_t resolution[2];
    drape_result result = read_resolution(world, surface_id, resolution, report);
    if (result != DRAPE_OK) {
        return result;
    }
    if (scratch == NULL) {
        return surface_fail(report, DRAPE_ERROR_INVALID_ARGUMENT, "scratch is NULL");
    }
    if (resolution[0] < 2 || resolution[1] < 2) {
        return surface_fail(report, DRAPE_ERROR_INVALID_ARGUMENT, "the surface has fewer than 2 x 2 nodes");
    }
    size_t needed = 3u * (size_t)resolution[0] * (size_t)resolution[1];
    if (scratch_count < needed) {
        return surface_fail(report, DRAPE_ERROR_BUFFER_TOO_SMALL,
                            "scratch holds fewer reals than drape_vertex_query_surface's scratch_reals");
    }
    result = drape_surface_get_positions(world, surface_id, scratch, scratch_count);
    if (result != DRAPE_OK) {
        return surface_fail(report, result, "drape_surface_get_positions failed");
    }
    drape_vertex_grid grid;
    memset(&grid, 0, sizeof grid);
    grid.positions = scratch;
    grid.position_count = needed;
    grid.resolution[0] = resolution[0];
    grid.resolution[1] = resolution[1];
    if (tracker != NULL) {
        return drape_vertex_write_changed(desc, &grid, tracker, vertices, capacity, report);
    }
    return drape_vertex_write(desc, &grid, 0, resolution[1], vertices, capacity, report);
}
