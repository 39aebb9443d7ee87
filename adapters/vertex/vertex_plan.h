/* drape vertex adapter: a desc resolved for one grid, shared by the adapter's files (private). */
#ifndef DRAPE_VERTEX_PLAN_H
#define DRAPE_VERTEX_PLAN_H

#include "drape/drape_vertex.h"

/// The attributes of a layout, in the order of drape_vertex_layout.
enum { ATTR_POSITION, ATTR_NORMAL, ATTR_TANGENT, ATTR_UV, ATTR_COLOR, ATTR_COUNT };

/// One attribute of a checked layout; format NONE when it is left out.
typedef struct vertex_attr {
    uint32_t format;
    uint32_t offset;
    uint32_t components;
    uint32_t bytes;
} vertex_attr;

/// A desc resolved for one grid: everything the row writer needs, checked once.
typedef struct vertex_plan {
    int32_t m;
    int32_t n;
    uint32_t stride;
    uint32_t copies;
    vertex_attr attr[ATTR_COUNT];
    int32_t axis[3];
    double axis_sign[3];
    double unit_scale;
    double tangent_direction;
    double handedness;
    double uv_scale[2];
    double uv_offset[2];
    int32_t uv_top_left;
    int32_t diagonal;
    int32_t needs_frame;
    double color[4];
    uint32_t index_size;
    uint32_t base_vertex;
    uint32_t front_ccw;
} vertex_plan;

/// What a write counted, for the report.
typedef struct vertex_counts {
    uint32_t nonfinite;
    uint32_t clamped;
    uint32_t fallbacks;
} vertex_counts;

/// 1 when grid quad (qk, ql) is split along [qk, ql]-[qk+1, ql+1], 0 when along the other diagonal.
static inline int drape_vx_quad_forward(int32_t diagonal, int32_t qk, int32_t ql)
{
    if (diagonal == DRAPE_VERTEX_DIAGONAL_ALTERNATE) {
        return ((qk + ql) & 1) == 0;
    }
    return diagonal == DRAPE_VERTEX_DIAGONAL_FORWARD;
}

/// Writes the vertices of grid rows [row_begin, row_end) (already checked against the plan and the
/// buffer) into vertices, the whole buffer; colors may be NULL. Adds to counts.
void drape_vx_write_rows(const vertex_plan* plan, const drape_real* positions, const drape_real* colors,
                         int32_t row_begin, int32_t row_end, unsigned char* vertices, vertex_counts* counts);

#endif
