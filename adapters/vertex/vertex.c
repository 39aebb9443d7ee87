/* drape vertex adapter: layouts and conventions, the checked write entry points, indices and change
 * tracking. Works on plain position arrays; vertex_rows.c writes the vertices, vertex_surface.c reads
 * a surface. */
#include "drape/drape_vertex.h"
#include "vertex_plan.h"

#include <math.h>
#include <string.h>

#define VERTEX_DESC_MAGIC 0x76657274u
#define MAX_GRID_VERTICES 0x7fffffffu

static void report_reset(drape_vertex_report* report)
{
    if (report != NULL) {
        memset(report, 0, sizeof *report);
        report->message = "";
    }
}

static drape_result fail(drape_vertex_report* report, drape_result result, const char* message)
{
    report_reset(report);
    if (report != NULL) {
        report->message = message;
    }
    return result;
}

drape_vertex_desc drape_vertex_default_desc(void)
{
    drape_vertex_desc desc;
    memset(&desc, 0, sizeof desc);
    desc.layout.stride = 32;
    desc.layout.position.format = DRAPE_VERTEX_FORMAT_FLOAT32;
    desc.layout.position.offset = 0;
    desc.layout.normal.format = DRAPE_VERTEX_FORMAT_FLOAT32;
    desc.layout.normal.offset = 12;
    desc.layout.uv.format = DRAPE_VERTEX_FORMAT_FLOAT32;
    desc.layout.uv.offset = 24;
    (void)drape_vertex_get_preset(DRAPE_VERTEX_PRESET_DRAPE, &desc.convention);
    desc.diagonal = DRAPE_VERTEX_DIAGONAL_FORWARD;
    desc.two_sided = 0;
    desc.index_size = 4;
    desc.base_vertex = 0;
    desc.uv_scale[0] = 1;
    desc.uv_scale[1] = 1;
    desc.color[0] = 1;
    desc.color[1] = 1;
    desc.color[2] = 1;
    desc.color[3] = 1;
    desc.internal_value = VERTEX_DESC_MAGIC;
    return desc;
}

static void set_convention(drape_vertex_convention* convention, int32_t x, int32_t y, int32_t z,
                           drape_real unit_scale, int32_t front_face, int32_t uv_origin)
{
    convention->axes[0] = x;
    convention->axes[1] = y;
    convention->axes[2] = z;
    convention->unit_scale = unit_scale;
    convention->front_face = front_face;
    convention->uv_origin = uv_origin;
}

drape_result drape_vertex_get_preset(int32_t preset, drape_vertex_convention* convention)
{
    if (convention == NULL) {
        return DRAPE_ERROR_INVALID_ARGUMENT;
    }
    switch (preset) {
    case DRAPE_VERTEX_PRESET_DRAPE:
        set_convention(convention, 1, 2, 3, 1, DRAPE_VERTEX_FRONT_CCW, DRAPE_VERTEX_UV_BOTTOM_LEFT);
        return DRAPE_OK;
    case DRAPE_VERTEX_PRESET_UNITY:
        /* Unity: left-handed, y up, z forward, 1 unit = 1 m. Front faces are clockwise: "a triangle is
         * front facing if its vertices appear clockwise ... in a left-handed coordinate system"
         * (docs.unity3d.com/ScriptReference/Experimental.Rendering.RayTracingInstanceTriangleCullingConfig-frontTriangleCounterClockwise.html).
         * UV [0,0] is the bottom-left corner of the texture (docs.unity3d.com/ScriptReference/Mesh-uv.html).
         * Tangent w: "binormal = cross(normal, tangent) * tangent.w" (docs.unity3d.com/ScriptReference/Mesh-tangents.html).
         * drape x right, y up, z towards the viewer: Unity's z (forward, away from the viewer) is -z. */
        set_convention(convention, 1, 2, -3, 1, DRAPE_VERTEX_FRONT_CW, DRAPE_VERTEX_UV_BOTTOM_LEFT);
        return DRAPE_OK;
    case DRAPE_VERTEX_PRESET_UNREAL:
        /* Unreal: left-handed, z up, x forward, y right, centimetres (dev.epicgames.com/documentation/
         * en-us/unreal-engine/coordinate-system-and-spaces-in-unreal-engine). Winding: Epic documents its
         * renderer's convention as "cross product of consecutive face vertices opposes the stored normal
         * direction" (dev.epicgames.com/documentation/unreal-engine/API/Plugins/RigLogicModule/EFaceWindingOrder),
         * which in Unreal's left-handed axes appears counter-clockwise from the front; the engine's own
         * UKismetProceduralMeshLibrary::GenerateBoxMesh winds its faces that way. UV origin top-left as in
         * Direct3D (V grows downwards: michailmavronas.blogspot.com "UV's in UE4"). Forward x = -drape z,
         * right y = drape x, up z = drape y. */
        set_convention(convention, -3, 1, 2, 100, DRAPE_VERTEX_FRONT_CCW, DRAPE_VERTEX_UV_TOP_LEFT);
        return DRAPE_OK;
    case DRAPE_VERTEX_PRESET_GODOT:
        /* Godot: "right-handed, Y-is-up coordinate system, with the -Z axis as the camera's forward
         * direction. This is the same as OpenGL" (docs.godotengine.org/en/stable/tutorials/assets_pipeline/
         * importing_3d_scenes/model_export_considerations.html), 1 unit = 1 m. "Godot uses clockwise winding
         * order for front faces of triangle primitive modes" (docs.godotengine.org/en/stable/classes/
         * class_arraymesh.html). UV origin top-left, v down (godot-shaders-guide.vercel.app/guide/05-uv-maps;
         * Godot 4 follows Vulkan's convention). */
        set_convention(convention, 1, 2, 3, 1, DRAPE_VERTEX_FRONT_CW, DRAPE_VERTEX_UV_TOP_LEFT);
        return DRAPE_OK;
    case DRAPE_VERTEX_PRESET_OPENGL:
        /* OpenGL: "By default, counterclockwise polygons are taken to be front-facing" (glFrontFace,
         * docs.gl/gl3/glFrontFace); texture coordinate t = 0 is the first (bottom) row of the image;
         * right-handed eye space, y up, camera looking along -z. */
        set_convention(convention, 1, 2, 3, 1, DRAPE_VERTEX_FRONT_CCW, DRAPE_VERTEX_UV_BOTTOM_LEFT);
        return DRAPE_OK;
    case DRAPE_VERTEX_PRESET_VULKAN:
        /* Vulkan: texel (0, 0) is the first texel in memory, the top-left of an image loaded top row
         * first (Vulkan specification, "Texel Coordinate Systems"; rerun.io/docs/reference/types/
         * components/texcoord2d: "same convention as in Vulkan/Metal/DX12 ... unlike OpenGL"). Assumes the
         * usual y-flipped viewport (negative height) and VK_FRONT_FACE_COUNTER_CLOCKWISE, which keep
         * OpenGL's right-handed, y-up, counter-clockwise picture. */
        set_convention(convention, 1, 2, 3, 1, DRAPE_VERTEX_FRONT_CCW, DRAPE_VERTEX_UV_TOP_LEFT);
        return DRAPE_OK;
    default:
        return DRAPE_ERROR_INVALID_ARGUMENT;
    }
}

static uint32_t format_component_bytes(uint32_t format)
{
    switch (format) {
    case DRAPE_VERTEX_FORMAT_FLOAT32: return 4;
    case DRAPE_VERTEX_FORMAT_FLOAT16: return 2;
    case DRAPE_VERTEX_FORMAT_SNORM8: return 1;
    case DRAPE_VERTEX_FORMAT_SNORM16: return 2;
    case DRAPE_VERTEX_FORMAT_UNORM8: return 1;
    case DRAPE_VERTEX_FORMAT_UNORM16: return 2;
    default: return 0;
    }
}

static const char* const attribute_bad_format[ATTR_COUNT] = {
    "layout.position: the format must be FLOAT32 or FLOAT16",
    "layout.normal: the format must be FLOAT32, FLOAT16, SNORM8 or SNORM16",
    "layout.tangent: the format must be FLOAT32, FLOAT16, SNORM8 or SNORM16",
    "layout.uv: the format must be FLOAT32, FLOAT16 or UNORM16",
    "layout.color: the format must be FLOAT32, FLOAT16, UNORM8, UNORM16 or ARGB8_U32",
};
static const char* const attribute_bad_components[ATTR_COUNT] = {
    "layout.position: components must be 0 (3), 3 or 4",
    "layout.normal: components must be 0 (3), 3 or 4",
    "layout.tangent: components must be 0 (4), 3 or 4",
    "layout.uv: components must be 0 (2) or 2",
    "layout.color: components must be 0 (4), 3 or 4 (ARGB8_U32: 0 or 4)",
};
static const char* const attribute_past_stride[ATTR_COUNT] = {
    "layout.position: offset + size extends past the stride",
    "layout.normal: offset + size extends past the stride",
    "layout.tangent: offset + size extends past the stride",
    "layout.uv: offset + size extends past the stride",
    "layout.color: offset + size extends past the stride",
};
static const char* const attribute_overlap[ATTR_COUNT] = {
    "layout.position overlaps another attribute",
    "layout.normal overlaps an earlier attribute (position)",
    "layout.tangent overlaps an earlier attribute (position or normal)",
    "layout.uv overlaps an earlier attribute (position, normal or tangent)",
    "layout.color overlaps an earlier attribute (position, normal, tangent or uv)",
};

static int format_allowed(int kind, uint32_t format)
{
    switch (kind) {
    case ATTR_POSITION:
        return format == DRAPE_VERTEX_FORMAT_FLOAT32 || format == DRAPE_VERTEX_FORMAT_FLOAT16;
    case ATTR_NORMAL:
    case ATTR_TANGENT:
        return format == DRAPE_VERTEX_FORMAT_FLOAT32 || format == DRAPE_VERTEX_FORMAT_FLOAT16 ||
               format == DRAPE_VERTEX_FORMAT_SNORM8 || format == DRAPE_VERTEX_FORMAT_SNORM16;
    case ATTR_UV:
        return format == DRAPE_VERTEX_FORMAT_FLOAT32 || format == DRAPE_VERTEX_FORMAT_FLOAT16 ||
               format == DRAPE_VERTEX_FORMAT_UNORM16;
    default:
        return format == DRAPE_VERTEX_FORMAT_FLOAT32 || format == DRAPE_VERTEX_FORMAT_FLOAT16 ||
               format == DRAPE_VERTEX_FORMAT_UNORM8 || format == DRAPE_VERTEX_FORMAT_UNORM16 ||
               format == DRAPE_VERTEX_FORMAT_ARGB8_U32;
    }
}

static const char* resolve_attribute(int kind, const drape_vertex_attribute* in, uint32_t stride,
                                     vertex_attr* out)
{
    static const uint32_t natural[ATTR_COUNT] = {3, 3, 4, 2, 4};
    memset(out, 0, sizeof *out);
    if (in->format == DRAPE_VERTEX_FORMAT_NONE) {
        return NULL;
    }
    if (!format_allowed(kind, in->format)) {
        return attribute_bad_format[kind];
    }
    uint32_t components = in->components == 0u ? natural[kind] : in->components;
    int components_ok;
    if (kind == ATTR_UV) {
        components_ok = components == 2u;
    } else if (in->format == DRAPE_VERTEX_FORMAT_ARGB8_U32) {
        components_ok = components == 4u;
    } else {
        components_ok = components == 3u || components == 4u;
    }
    if (!components_ok) {
        return attribute_bad_components[kind];
    }
    uint32_t bytes = in->format == DRAPE_VERTEX_FORMAT_ARGB8_U32 ? 4u
                                                                : components * format_component_bytes(in->format);
    if ((uint64_t)in->offset + bytes > (uint64_t)stride) {
        return attribute_past_stride[kind];
    }
    out->format = in->format;
    out->offset = in->offset;
    out->components = components;
    out->bytes = bytes;
    return NULL;
}

static int real_finite(drape_real value)
{
    return isfinite((double)value) != 0;
}

/* Checks desc for an m x n grid and resolves it into plan. Returns DRAPE_OK or fails with a message. */
static drape_result build_plan(const drape_vertex_desc* desc, int32_t m, int32_t n, vertex_plan* plan,
                               drape_vertex_report* report)
{
    if (desc == NULL) {
        return fail(report, DRAPE_ERROR_INVALID_ARGUMENT, "desc is NULL");
    }
    if (desc->internal_value != VERTEX_DESC_MAGIC) {
        return fail(report, DRAPE_ERROR_INVALID_DEF, "desc did not come from drape_vertex_default_desc()");
    }
    memset(plan, 0, sizeof *plan);
    const drape_vertex_layout* layout = &desc->layout;
    if (layout->stride == 0u) {
        return fail(report, DRAPE_ERROR_INVALID_ARGUMENT, "layout.stride must be > 0");
    }
    const drape_vertex_attribute* inputs[ATTR_COUNT] = {&layout->position, &layout->normal, &layout->tangent,
                                                        &layout->uv, &layout->color};
    uint32_t present = 0;
    for (int kind = 0; kind < ATTR_COUNT; ++kind) {
        const char* problem = resolve_attribute(kind, inputs[kind], layout->stride, &plan->attr[kind]);
        if (problem != NULL) {
            return fail(report, DRAPE_ERROR_INVALID_ARGUMENT, problem);
        }
        if (plan->attr[kind].format == DRAPE_VERTEX_FORMAT_NONE) {
            continue;
        }
        present += 1u;
        for (int earlier = 0; earlier < kind; ++earlier) {
            const vertex_attr* a = &plan->attr[earlier];
            const vertex_attr* b = &plan->attr[kind];
            if (a->format != DRAPE_VERTEX_FORMAT_NONE && a->offset < b->offset + b->bytes &&
                b->offset < a->offset + a->bytes) {
                return fail(report, DRAPE_ERROR_INVALID_ARGUMENT, attribute_overlap[kind]);
            }
        }
    }
    if (present == 0u) {
        return fail(report, DRAPE_ERROR_INVALID_ARGUMENT, "layout: no attribute has a format");
    }

    const drape_vertex_convention* convention = &desc->convention;
    uint32_t seen = 0;
    for (int i = 0; i < 3; ++i) {
        int32_t axis = convention->axes[i];
        int32_t magnitude = axis < 0 ? -axis : axis;
        if (magnitude < 1 || magnitude > 3 || (seen & (1u << magnitude)) != 0u) {
            return fail(report, DRAPE_ERROR_INVALID_ARGUMENT,
                        "convention.axes must be a signed permutation of 1, 2, 3 (x, y, z)");
        }
        seen |= 1u << magnitude;
        plan->axis[i] = magnitude - 1;
        plan->axis_sign[i] = axis < 0 ? -1.0 : 1.0;
    }
    if (!real_finite(convention->unit_scale) || !(convention->unit_scale > 0)) {
        return fail(report, DRAPE_ERROR_INVALID_ARGUMENT, "convention.unit_scale must be finite and > 0");
    }
    if (convention->front_face != DRAPE_VERTEX_FRONT_CCW && convention->front_face != DRAPE_VERTEX_FRONT_CW) {
        return fail(report, DRAPE_ERROR_INVALID_ARGUMENT,
                    "convention.front_face must be DRAPE_VERTEX_FRONT_CCW or DRAPE_VERTEX_FRONT_CW");
    }
    if (convention->uv_origin != DRAPE_VERTEX_UV_BOTTOM_LEFT && convention->uv_origin != DRAPE_VERTEX_UV_TOP_LEFT) {
        return fail(report, DRAPE_ERROR_INVALID_ARGUMENT,
                    "convention.uv_origin must be DRAPE_VERTEX_UV_BOTTOM_LEFT or DRAPE_VERTEX_UV_TOP_LEFT");
    }
    if (desc->diagonal != DRAPE_VERTEX_DIAGONAL_FORWARD && desc->diagonal != DRAPE_VERTEX_DIAGONAL_BACKWARD &&
        desc->diagonal != DRAPE_VERTEX_DIAGONAL_ALTERNATE) {
        return fail(report, DRAPE_ERROR_INVALID_ARGUMENT, "diagonal must be a DRAPE_VERTEX_DIAGONAL_* value");
    }
    if (desc->two_sided != 0 && desc->two_sided != 1) {
        return fail(report, DRAPE_ERROR_INVALID_ARGUMENT, "two_sided must be 0 or 1");
    }
    if (desc->index_size != 2u && desc->index_size != 4u) {
        return fail(report, DRAPE_ERROR_INVALID_ARGUMENT, "index_size must be 2 (uint16) or 4 (uint32)");
    }
    for (int c = 0; c < 2; ++c) {
        if (!real_finite(desc->uv_scale[c]) || desc->uv_scale[c] == 0 || !real_finite(desc->uv_offset[c])) {
            return fail(report, DRAPE_ERROR_INVALID_ARGUMENT, "uv_scale must be finite and non-zero, uv_offset finite");
        }
        plan->uv_scale[c] = (double)desc->uv_scale[c];
        plan->uv_offset[c] = (double)desc->uv_offset[c];
        double lowest = fmin(plan->uv_offset[c], plan->uv_offset[c] + plan->uv_scale[c]);
        double highest = fmax(plan->uv_offset[c], plan->uv_offset[c] + plan->uv_scale[c]);
        if (plan->attr[ATTR_UV].format == DRAPE_VERTEX_FORMAT_UNORM16 && (lowest < 0.0 || highest > 1.0)) {
            return fail(report, DRAPE_ERROR_INVALID_ARGUMENT,
                        "layout.uv is UNORM16 but uv_offset and uv_scale reach outside [0, 1]");
        }
    }
    for (int c = 0; c < 4; ++c) {
        if (!real_finite(desc->color[c])) {
            return fail(report, DRAPE_ERROR_INVALID_ARGUMENT, "color must be finite");
        }
        plan->color[c] = (double)desc->color[c];
    }
    if (m < 2 || n < 2) {
        return fail(report, DRAPE_ERROR_INVALID_ARGUMENT, "the grid needs at least 2 x 2 nodes");
    }
    uint32_t copies = desc->two_sided ? 2u : 1u;
    uint64_t vertex_count = (uint64_t)m * (uint64_t)n * copies;
    if (vertex_count > MAX_GRID_VERTICES || vertex_count > SIZE_MAX / layout->stride) {
        return fail(report, DRAPE_ERROR_INVALID_ARGUMENT, "the grid has too many vertices");
    }
    uint64_t last_index = (uint64_t)desc->base_vertex + vertex_count - 1u;
    if (desc->index_size == 2u && last_index > 0xffffu) {
        return fail(report, DRAPE_ERROR_INVALID_ARGUMENT,
                    "16-bit indices cannot address more than 65536 vertices (base_vertex included); "
                    "use index_size 4");
    }
    if (last_index > 0xffffffffu) {
        return fail(report, DRAPE_ERROR_INVALID_ARGUMENT, "base_vertex + vertex count exceeds 32-bit indices");
    }
    uint64_t index_count = 6u * (uint64_t)(m - 1) * (uint64_t)(n - 1) * copies;
    if (index_count > 0xffffffffu || index_count > SIZE_MAX / desc->index_size) {
        return fail(report, DRAPE_ERROR_INVALID_ARGUMENT, "the grid has too many triangles");
    }

    double determinant = plan->axis_sign[0] * plan->axis_sign[1] * plan->axis_sign[2];
    /* A cyclic permutation of the axes keeps handedness, a swap of two flips it. */
    if ((plan->axis[0] + 1) % 3 != plan->axis[1]) {
        determinant = -determinant;
    }
    plan->m = m;
    plan->n = n;
    plan->stride = layout->stride;
    plan->copies = copies;
    plan->unit_scale = (double)convention->unit_scale;
    plan->uv_top_left = convention->uv_origin == DRAPE_VERTEX_UV_TOP_LEFT;
    /* The tangent follows increasing u; the bitangent cross(normal, tangent) w must follow increasing v. */
    plan->tangent_direction = plan->uv_scale[0] > 0.0 ? 1.0 : -1.0;
    double v_direction = (plan->uv_scale[1] > 0.0 ? 1.0 : -1.0) * (plan->uv_top_left ? -1.0 : 1.0);
    plan->handedness = determinant * plan->tangent_direction * v_direction;
    plan->diagonal = desc->diagonal;
    plan->needs_frame = plan->attr[ATTR_NORMAL].format != DRAPE_VERTEX_FORMAT_NONE ||
                        plan->attr[ATTR_TANGENT].format != DRAPE_VERTEX_FORMAT_NONE;
    plan->index_size = desc->index_size;
    plan->base_vertex = desc->base_vertex;
    plan->front_ccw = convention->front_face == DRAPE_VERTEX_FRONT_CCW;
    return DRAPE_OK;
}

drape_result drape_vertex_validate(const drape_vertex_desc* desc, int32_t m, int32_t n, drape_vertex_report* report)
{
    vertex_plan plan;
    report_reset(report);
    return build_plan(desc, m, n, &plan, report);
}

drape_result drape_vertex_query(const drape_vertex_desc* desc, int32_t m, int32_t n, drape_vertex_sizes* sizes,
                                drape_vertex_report* report)
{
    vertex_plan plan;
    report_reset(report);
    if (sizes == NULL) {
        return fail(report, DRAPE_ERROR_INVALID_ARGUMENT, "sizes is NULL");
    }
    memset(sizes, 0, sizeof *sizes);
    drape_result result = build_plan(desc, m, n, &plan, report);
    if (result != DRAPE_OK) {
        return result;
    }
    uint32_t nodes = (uint32_t)m * (uint32_t)n;
    sizes->vertex_count = nodes * plan.copies;
    sizes->triangle_count = 2u * (uint32_t)(m - 1) * (uint32_t)(n - 1) * plan.copies;
    sizes->index_count = 3u * sizes->triangle_count;
    sizes->vertex_bytes = (size_t)sizes->vertex_count * plan.stride;
    sizes->index_bytes = (size_t)sizes->index_count * plan.index_size;
    sizes->scratch_reals = 3u * (size_t)nodes;
    return DRAPE_OK;
}

static drape_result check_grid(const drape_vertex_grid* grid, drape_vertex_report* report)
{
    if (grid == NULL || grid->positions == NULL) {
        return fail(report, DRAPE_ERROR_INVALID_ARGUMENT, "grid or grid->positions is NULL");
    }
    int32_t m = grid->resolution[0];
    int32_t n = grid->resolution[1];
    if (m < 2 || n < 2) {
        return fail(report, DRAPE_ERROR_INVALID_ARGUMENT, "the grid needs at least 2 x 2 nodes");
    }
    uint64_t nodes = (uint64_t)m * (uint64_t)n;
    if (nodes > MAX_GRID_VERTICES || (uint64_t)grid->position_count < 3u * nodes) {
        return fail(report, DRAPE_ERROR_BUFFER_TOO_SMALL, "grid->position_count is less than 3 m n");
    }
    if (grid->colors != NULL && (uint64_t)grid->color_count < 4u * nodes) {
        return fail(report, DRAPE_ERROR_BUFFER_TOO_SMALL, "grid->color_count is less than 4 m n");
    }
    return DRAPE_OK;
}

/* Writes rows [row_begin, row_end) after every check; fills the report. */
static drape_result write_checked(const vertex_plan* plan, const drape_vertex_grid* grid, int32_t row_begin,
                                  int32_t row_end, void* vertices, size_t capacity, drape_vertex_report* report)
{
    if (row_begin < 0 || row_end > plan->n || row_begin > row_end) {
        return fail(report, DRAPE_ERROR_INVALID_ARGUMENT, "the row range must satisfy 0 <= begin <= end <= n");
    }
    if (vertices == NULL) {
        return fail(report, DRAPE_ERROR_INVALID_ARGUMENT, "vertices is NULL");
    }
    size_t first_vertex = (size_t)row_begin * (size_t)plan->m * plan->copies;
    size_t end_vertex = (size_t)row_end * (size_t)plan->m * plan->copies;
    if (end_vertex * plan->stride > capacity) {
        return fail(report, DRAPE_ERROR_BUFFER_TOO_SMALL,
                    "the vertex buffer is smaller than the rows to write need (see drape_vertex_query)");
    }
    vertex_counts counts = {0u, 0u, 0u};
    drape_vx_write_rows(plan, grid->positions, grid->colors, row_begin, row_end, (unsigned char*)vertices, &counts);
    report_reset(report);
    if (report != NULL) {
        report->vertices_written = (uint32_t)(end_vertex - first_vertex);
        report->first_vertex = (uint32_t)first_vertex;
        report->first_byte = first_vertex * plan->stride;
        report->byte_count = (end_vertex - first_vertex) * plan->stride;
        report->rows_written[0] = row_begin;
        report->rows_written[1] = row_end;
        report->nonfinite_replaced = counts.nonfinite;
        report->clamped_values = counts.clamped;
        report->fallback_frames = counts.fallbacks;
    }
    return DRAPE_OK;
}

/* The common start of every write: a cleared report, a checked grid and its plan. */
static drape_result plan_for_grid(const drape_vertex_desc* desc, const drape_vertex_grid* grid, vertex_plan* plan,
                                  drape_vertex_report* report)
{
    report_reset(report);
    drape_result result = check_grid(grid, report);
    if (result != DRAPE_OK) {
        return result;
    }
    return build_plan(desc, grid->resolution[0], grid->resolution[1], plan, report);
}

drape_result drape_vertex_write(const drape_vertex_desc* desc, const drape_vertex_grid* grid, int32_t row_begin,
                                int32_t row_end, void* vertices, size_t capacity, drape_vertex_report* report)
{
    vertex_plan plan;
    drape_result result = plan_for_grid(desc, grid, &plan, report);
    if (result != DRAPE_OK) {
        return result;
    }
    return write_checked(&plan, grid, row_begin, row_end, vertices, capacity, report);
}

/* ---- Indices -------------------------------------------------------------------------------- */

static void put_index(unsigned char* out, size_t slot, uint32_t index_size, uint32_t value)
{
    if (index_size == 2u) {
        uint16_t narrow = (uint16_t)value;
        memcpy(out + 2u * slot, &narrow, sizeof narrow);
    } else {
        memcpy(out + 4u * slot, &value, sizeof value);
    }
}

drape_result drape_vertex_write_indices(const drape_vertex_desc* desc, int32_t m, int32_t n, void* indices,
                                        size_t capacity, drape_vertex_report* report)
{
    vertex_plan plan;
    report_reset(report);
    drape_result result = build_plan(desc, m, n, &plan, report);
    if (result != DRAPE_OK) {
        return result;
    }
    if (indices == NULL) {
        return fail(report, DRAPE_ERROR_INVALID_ARGUMENT, "indices is NULL");
    }
    size_t index_count = 6u * (size_t)(m - 1) * (size_t)(n - 1) * plan.copies;
    if (index_count * plan.index_size > capacity) {
        return fail(report, DRAPE_ERROR_BUFFER_TOO_SMALL,
                    "the index buffer is smaller than drape_vertex_query's index_bytes");
    }
    unsigned char* out = (unsigned char*)indices;
    size_t slot = 0;
    for (uint32_t copy = 0; copy < plan.copies; ++copy) {
        /* Drape order (area vector along a1 x a2) is counter-clockwise seen from the front. A back copy
         * is seen from the other side, so its triangles take the opposite order. */
        int keep_order = (plan.front_ccw != 0u) == (copy == 0u);
        for (int32_t ql = 0; ql < n - 1; ++ql) {
            for (int32_t qk = 0; qk < m - 1; ++qk) {
                uint32_t i00 = (uint32_t)qk + (uint32_t)m * (uint32_t)ql;
                uint32_t i10 = i00 + 1u;
                uint32_t i01 = i00 + (uint32_t)m;
                uint32_t i11 = i01 + 1u;
                uint32_t triangles[6];
                if (drape_vx_quad_forward(plan.diagonal, qk, ql)) {
                    uint32_t t[6] = {i00, i10, i11, i00, i11, i01};
                    memcpy(triangles, t, sizeof t);
                } else {
                    uint32_t t[6] = {i00, i10, i01, i10, i11, i01};
                    memcpy(triangles, t, sizeof t);
                }
                for (int tri = 0; tri < 2; ++tri) {
                    uint32_t a = triangles[3 * tri];
                    uint32_t b = keep_order ? triangles[3 * tri + 1] : triangles[3 * tri + 2];
                    uint32_t c = keep_order ? triangles[3 * tri + 2] : triangles[3 * tri + 1];
                    uint32_t corners[3] = {a, b, c};
                    for (int j = 0; j < 3; ++j) {
                        uint32_t vertex = corners[j] * plan.copies + copy + plan.base_vertex;
                        put_index(out, slot++, plan.index_size, vertex);
                    }
                }
            }
        }
    }
    return DRAPE_OK;
}

/* ---- Change tracking ------------------------------------------------------------------------ */

/* One step of an xor-multiply hash: for a single changed word the state stays different to the end,
 * because every later step is a bijection of the state. */
static uint64_t hash_step(uint64_t hash, uint64_t word)
{
    return (hash ^ word) * UINT64_C(0x100000001b3);
}

static uint64_t hash_finish(uint64_t hash)
{
    hash ^= hash >> 33;
    hash *= UINT64_C(0xff51afd7ed558ccd);
    hash ^= hash >> 33;
    hash *= UINT64_C(0xc4ceb9fe1a85ec53);
    hash ^= hash >> 33;
    return hash;
}

static uint64_t real_bits(drape_real value)
{
#ifdef DRAPE_DOUBLE
    uint64_t bits;
#else
    uint32_t bits;
#endif
    memcpy(&bits, &value, sizeof bits);
    return (uint64_t)bits;
}

/* Words i of an array go to lane i % 4; four independent chains run about four times as fast as
 * one. A single changed word still changes the result: its lane's state stays different, and each
 * step is a bijection of either of its arguments when the other is fixed, so the combination of the
 * lanes does too. */
static void hash_lanes(uint64_t lane[4], const drape_real* words, size_t count)
{
    size_t i = 0;
    for (; i + 4u <= count; i += 4u) {
        lane[0] = hash_step(lane[0], real_bits(words[i]));
        lane[1] = hash_step(lane[1], real_bits(words[i + 1u]));
        lane[2] = hash_step(lane[2], real_bits(words[i + 2u]));
        lane[3] = hash_step(lane[3], real_bits(words[i + 3u]));
    }
    for (; i < count; ++i) {
        lane[i % 4u] = hash_step(lane[i % 4u], real_bits(words[i]));
    }
}

static uint64_t hash_row(const drape_vertex_grid* grid, int32_t l)
{
    int32_t m = grid->resolution[0];
    uint64_t seed = UINT64_C(0xcbf29ce484222325) ^ (uint64_t)(uint32_t)l;
    uint64_t lane[4] = {seed, seed ^ UINT64_C(0x100000000), seed ^ UINT64_C(0x200000000),
                        seed ^ UINT64_C(0x300000000)};
    hash_lanes(lane, grid->positions + 3u * (size_t)m * (size_t)l, 3u * (size_t)m);
    if (grid->colors != NULL) {
        hash_lanes(lane, grid->colors + 4u * (size_t)m * (size_t)l, 4u * (size_t)m);
    }
    uint64_t hash = hash_step(hash_step(hash_step(lane[0], lane[1]), lane[2]), lane[3]);
    return hash_finish(hash);
}

static uint64_t hash_attribute(uint64_t hash, const drape_vertex_attribute* a)
{
    hash = hash_step(hash, a->format);
    hash = hash_step(hash, a->offset);
    return hash_step(hash, a->components);
}

static uint64_t hash_desc(const drape_vertex_desc* desc, const drape_vertex_grid* grid)
{
    const drape_vertex_layout* layout = &desc->layout;
    const drape_vertex_convention* convention = &desc->convention;
    uint64_t hash = UINT64_C(0xcbf29ce484222325);
    hash = hash_step(hash, layout->stride);
    hash = hash_attribute(hash, &layout->position);
    hash = hash_attribute(hash, &layout->normal);
    hash = hash_attribute(hash, &layout->tangent);
    hash = hash_attribute(hash, &layout->uv);
    hash = hash_attribute(hash, &layout->color);
    for (int i = 0; i < 3; ++i) {
        hash = hash_step(hash, (uint64_t)(uint32_t)convention->axes[i]);
    }
    hash = hash_step(hash, real_bits(convention->unit_scale));
    hash = hash_step(hash, (uint64_t)(uint32_t)convention->front_face);
    hash = hash_step(hash, (uint64_t)(uint32_t)convention->uv_origin);
    hash = hash_step(hash, (uint64_t)(uint32_t)desc->diagonal);
    hash = hash_step(hash, (uint64_t)(uint32_t)desc->two_sided);
    for (int c = 0; c < 2; ++c) {
        hash = hash_step(hash, real_bits(desc->uv_scale[c]));
        hash = hash_step(hash, real_bits(desc->uv_offset[c]));
    }
    for (int c = 0; c < 4; ++c) {
        hash = hash_step(hash, real_bits(desc->color[c]));
    }
    hash = hash_step(hash, (uint64_t)(uint32_t)grid->resolution[0]);
    hash = hash_step(hash, (uint64_t)(uint32_t)grid->resolution[1]);
    hash = hash_step(hash, grid->colors != NULL ? 1u : 0u);
    return hash_finish(hash);
}

drape_result drape_vertex_tracker_init(drape_vertex_tracker* tracker, uint64_t* row_hashes, size_t row_capacity)
{
    if (tracker == NULL || (row_hashes == NULL && row_capacity > 0u)) {
        return DRAPE_ERROR_INVALID_ARGUMENT;
    }
    if (row_capacity > 0xffffffffu) {
        return DRAPE_ERROR_INVALID_ARGUMENT;
    }
    tracker->row_hashes = row_hashes;
    tracker->row_capacity = (uint32_t)row_capacity;
    tracker->valid = 0;
    tracker->desc_hash = 0;
    return DRAPE_OK;
}

drape_result drape_vertex_write_changed(const drape_vertex_desc* desc, const drape_vertex_grid* grid,
                                        drape_vertex_tracker* tracker, void* vertices, size_t capacity,
                                        drape_vertex_report* report)
{
    vertex_plan plan;
    drape_result result = plan_for_grid(desc, grid, &plan, report);
    if (result != DRAPE_OK) {
        return result;
    }
    if (tracker == NULL || tracker->row_hashes == NULL || tracker->row_capacity < (uint32_t)plan.n) {
        return fail(report, DRAPE_ERROR_INVALID_ARGUMENT,
                    "tracker is NULL or holds fewer row hashes than the grid has rows");
    }
    uint64_t desc_hash = hash_desc(desc, grid);
    int everything = tracker->valid != 1u || tracker->desc_hash != desc_hash;
    int32_t lowest = plan.n;
    int32_t highest = -1;
    for (int32_t l = 0; l < plan.n; ++l) {
        if (everything || hash_row(grid, l) != tracker->row_hashes[l]) {
            if (lowest > l) {
                lowest = l;
            }
            highest = l;
        }
    }
    if (highest < 0) {
        if (vertices == NULL) {
            return fail(report, DRAPE_ERROR_INVALID_ARGUMENT, "vertices is NULL");
        }
        report_reset(report);
        if (report != NULL) {
            report->unchanged = 1;
        }
        return DRAPE_OK;
    }
    /* A row's normals and tangents depend on the rows on either side of it. */
    int32_t row_begin = lowest > 0 ? lowest - 1 : 0;
    int32_t row_end = highest + 2 < plan.n ? highest + 2 : plan.n;
    result = write_checked(&plan, grid, row_begin, row_end, vertices, capacity, report);
    if (result != DRAPE_OK) {
        return result;
    }
    for (int32_t l = lowest; l <= highest; ++l) {
        tracker->row_hashes[l] = hash_row(grid, l);
    }
    tracker->desc_hash = desc_hash;
    tracker->valid = 1u;
    return DRAPE_OK;
}
