/* The vertex adapter: byte-exact engine layouts, float16, presets and orientation, indices,
 * non-finite input, partial and change-tracked writes, a real surface and the OBJ export. */
#include <float.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>

#include <cmocka.h>

#include <drape/drape_vertex.h>

#include "flag.h"
#include "obj_export.h"
#include "support.h"

#define CANARY 0xcdu

static const int32_t all_presets[] = {DRAPE_VERTEX_PRESET_DRAPE, DRAPE_VERTEX_PRESET_UNITY,
                                      DRAPE_VERTEX_PRESET_UNREAL, DRAPE_VERTEX_PRESET_GODOT,
                                      DRAPE_VERTEX_PRESET_OPENGL, DRAPE_VERTEX_PRESET_VULKAN};
#define PRESET_COUNT ((int)(sizeof all_presets / sizeof all_presets[0]))

/* ---- Helpers -------------------------------------------------------------------------------- */

/* A gently waving sheet: node [k, l] at (0.1 k, 0.1 l, z) with z a product of sines. */
static drape_real* wavy_positions(int32_t m, int32_t n)
{
    drape_real* p = (drape_real*)malloc(3u * (size_t)m * (size_t)n * sizeof(drape_real));
    assert_non_null(p);
    for (int32_t l = 0; l < n; ++l) {
        for (int32_t k = 0; k < m; ++k) {
            size_t i = 3u * ((size_t)k + (size_t)m * (size_t)l);
            p[i] = (drape_real)(0.1 * k);
            p[i + 1] = (drape_real)(0.1 * l);
            p[i + 2] = (drape_real)(0.04 * sin(0.9 * k) * cos(0.7 * l));
        }
    }
    return p;
}

/* A flat sheet in drape's x-y plane with spacing (hx, hy): its normal is +z. */
static drape_real* flat_positions(int32_t m, int32_t n, double hx, double hy)
{
    drape_real* p = (drape_real*)malloc(3u * (size_t)m * (size_t)n * sizeof(drape_real));
    assert_non_null(p);
    for (int32_t l = 0; l < n; ++l) {
        for (int32_t k = 0; k < m; ++k) {
            size_t i = 3u * ((size_t)k + (size_t)m * (size_t)l);
            p[i] = (drape_real)(hx * k);
            p[i + 1] = (drape_real)(hy * l);
            p[i + 2] = 0;
        }
    }
    return p;
}

static drape_vertex_grid make_grid(const drape_real* positions, int32_t m, int32_t n)
{
    drape_vertex_grid grid;
    memset(&grid, 0, sizeof grid);
    grid.positions = positions;
    grid.position_count = 3u * (size_t)m * (size_t)n;
    grid.resolution[0] = m;
    grid.resolution[1] = n;
    return grid;
}

static void set_attr(drape_vertex_attribute* a, uint32_t format, uint32_t offset, uint32_t components)
{
    a->format = format;
    a->offset = offset;
    a->components = components;
}

/* position, normal, tangent (4) and uv as float32: Unity's default stream order, 48 bytes. */
static drape_vertex_desc full_float_desc(int32_t preset)
{
    drape_vertex_desc desc = drape_vertex_default_desc();
    desc.layout.stride = 48;
    set_attr(&desc.layout.position, DRAPE_VERTEX_FORMAT_FLOAT32, 0, 3);
    set_attr(&desc.layout.normal, DRAPE_VERTEX_FORMAT_FLOAT32, 12, 3);
    set_attr(&desc.layout.tangent, DRAPE_VERTEX_FORMAT_FLOAT32, 24, 4);
    set_attr(&desc.layout.uv, DRAPE_VERTEX_FORMAT_FLOAT32, 40, 2);
    assert_int_equal(drape_vertex_get_preset(preset, &desc.convention), DRAPE_OK);
    return desc;
}

static float read_f32(const unsigned char* p)
{
    float f;
    memcpy(&f, p, sizeof f);
    return f;
}

static void read_vec(const unsigned char* vertex, uint32_t offset, int count, double* out)
{
    for (int c = 0; c < count; ++c) {
        out[c] = (double)read_f32(vertex + offset + 4u * (uint32_t)c);
    }
}

static void vsub(const double a[3], const double b[3], double out[3])
{
    for (int c = 0; c < 3; ++c) out[c] = a[c] - b[c];
}

static void vcross(const double a[3], const double b[3], double out[3])
{
    out[0] = a[1] * b[2] - a[2] * b[1];
    out[1] = a[2] * b[0] - a[0] * b[2];
    out[2] = a[0] * b[1] - a[1] * b[0];
}

static double vdot(const double a[3], const double b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

/* Determinant of the signed permutation matrix of a convention, computed as a 3 x 3 determinant. */
static double axes_determinant(const int32_t axes[3])
{
    double a[3][3] = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}};
    for (int i = 0; i < 3; ++i) {
        int32_t j = axes[i] < 0 ? -axes[i] : axes[i];
        a[i][j - 1] = axes[i] < 0 ? -1.0 : 1.0;
    }
    return a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0]) +
           a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
}

static unsigned char* canary_buffer(size_t bytes)
{
    unsigned char* b = (unsigned char*)malloc(bytes);
    assert_non_null(b);
    memset(b, (int)CANARY, bytes);
    return b;
}

/* ---- float16 -------------------------------------------------------------------------------- */

/* A half's value computed from its fields with ldexp, independently of the adapter. The bit
 * pattern 0x7c00 (infinity) is given the value 65536, the next step after 65504, for rounding. */
static double half_reference_value(uint32_t bits)
{
    uint32_t e = (bits >> 10) & 0x1fu;
    uint32_t f = bits & 0x3ffu;
    double v = e == 0 ? ldexp((double)f, -24) : ldexp((double)(1024u + f), (int)e - 25);
    return (bits & 0x8000u) ? -v : v;
}

/* Nearest half to |x| <= 65536 by binary search over the ordered positive bit patterns, ties to even. */
static uint16_t half_reference_round(double x)
{
    double a = fabs(x);
    uint32_t lo = 0, hi = 0x7c00u;
    while (hi - lo > 1u) {
        uint32_t mid = (lo + hi) / 2u;
        if (half_reference_value(mid) <= a) lo = mid;
        else hi = mid;
    }
    double below = a - half_reference_value(lo);
    double above = half_reference_value(hi) - a;
    uint32_t pick = below < above ? lo : (above < below ? hi : ((lo & 1u) ? hi : lo));
    if (half_reference_value(lo) == a) pick = lo;
    return (uint16_t)(pick | (x < 0 ? 0x8000u : 0u));
}

static void half_round_trips_all_65536(void** state)
{
    (void)state;
    for (uint32_t h = 0; h < 65536u; ++h) {
        float f = drape_vertex_half_to_float((uint16_t)h);
        uint32_t e = (h >> 10) & 0x1fu;
        if (e != 0x1fu) {
            assert_true((double)f == half_reference_value(h));
        } else {
            assert_true((h & 0x3ffu) ? isnan(f) : isinf(f));
        }
        assert_int_equal(drape_vertex_float_to_half(f), h);
    }
}

static void float_to_half_rounds_to_nearest_even(void** state)
{
    (void)state;
    /* Every gap between consecutive positive halves: the exact midpoint (a tie), the floats just
     * either side of it, and the ends. Floats have 13 more mantissa bits, so all are exact. */
    for (uint32_t h = 0; h < 0x7c00u; ++h) {
        double lo = half_reference_value(h);
        double hi = half_reference_value(h + 1u);
        float mid = (float)((lo + hi) / 2.0);
        assert_true((double)mid == (lo + hi) / 2.0);
        float probes[5] = {(float)lo, nextafterf(mid, 0.0f), mid, nextafterf(mid, 1e9f), (float)hi};
        int probe_count = h + 1u == 0x7c00u ? 4 : 5;
        for (int i = 0; i < probe_count; ++i) {
            uint16_t expected = half_reference_round((double)probes[i]);
            assert_int_equal(drape_vertex_float_to_half(probes[i]), expected);
            assert_int_equal(drape_vertex_float_to_half(-probes[i]), expected | 0x8000u);
        }
        uint16_t tie = drape_vertex_float_to_half(mid);
        assert_int_equal(tie & 1u, 0u);
    }
    /* Pseudo-random floats across the finite range. */
    uint64_t seed = 0x9e3779b97f4a7c15ull;
    for (int i = 0; i < 200000; ++i) {
        double r = (test_random(&seed) + 1.0) / 2.0;
        float x = (float)ldexp(1.0 + r, (int)(test_random(&seed) * 20.0) - 6);
        if (fabs((double)x) >= 65520.0) continue;
        assert_int_equal(drape_vertex_float_to_half(x), half_reference_round((double)x));
    }
    assert_int_equal(drape_vertex_float_to_half(65519.996f), 0x7bffu);
    assert_int_equal(drape_vertex_float_to_half(65520.0f), 0x7c00u);
    assert_int_equal(drape_vertex_float_to_half(1e30f), 0x7c00u);
    assert_int_equal(drape_vertex_float_to_half(-INFINITY), 0xfc00u);
    assert_int_equal(drape_vertex_float_to_half((float)ldexp(1.0, -25)), 0x0000u);
    assert_int_equal(drape_vertex_float_to_half(nextafterf((float)ldexp(1.0, -25), 1.0f)), 0x0001u);
    assert_int_equal(drape_vertex_float_to_half(1e-30f), 0x0000u);
    assert_true(isnan(drape_vertex_half_to_float(drape_vertex_float_to_half(NAN))));
}

/* ---- Validation ----------------------------------------------------------------------------- */

static void bad_descs_are_refused_with_a_message(void** state)
{
    (void)state;
    drape_vertex_report report;
    drape_vertex_desc zero;
    memset(&zero, 0, sizeof zero);
    assert_int_equal(drape_vertex_validate(&zero, 4, 4, &report), DRAPE_ERROR_INVALID_DEF);
    assert_true(strlen(report.message) > 0);
    assert_int_equal(drape_vertex_validate(NULL, 4, 4, &report), DRAPE_ERROR_INVALID_ARGUMENT);

    drape_vertex_desc ok = drape_vertex_default_desc();
    assert_int_equal(drape_vertex_validate(&ok, 4, 4, &report), DRAPE_OK);
    assert_string_equal(report.message, "");
    assert_int_equal(drape_vertex_validate(&ok, 1, 4, &report), DRAPE_ERROR_INVALID_ARGUMENT);

    drape_vertex_desc d = ok;
    d.layout.stride = 30; /* uv at 24 no longer fits */
    assert_int_equal(drape_vertex_validate(&d, 4, 4, &report), DRAPE_ERROR_INVALID_ARGUMENT);
    assert_non_null(strstr(report.message, "layout.uv"));
    d = ok;
    d.layout.normal.offset = 8; /* overlaps the position */
    assert_int_equal(drape_vertex_validate(&d, 4, 4, &report), DRAPE_ERROR_INVALID_ARGUMENT);
    assert_non_null(strstr(report.message, "overlaps"));
    d = ok;
    d.layout.position.format = DRAPE_VERTEX_FORMAT_SNORM8;
    assert_int_equal(drape_vertex_validate(&d, 4, 4, &report), DRAPE_ERROR_INVALID_ARGUMENT);
    assert_non_null(strstr(report.message, "layout.position"));
    d = ok;
    d.layout.uv.components = 3;
    assert_int_equal(drape_vertex_validate(&d, 4, 4, &report), DRAPE_ERROR_INVALID_ARGUMENT);
    d = ok;
    d.layout.uv.format = DRAPE_VERTEX_FORMAT_UNORM16;
    d.uv_scale[0] = 2; /* tiling beyond [0, 1] cannot be stored as unorm */
    assert_int_equal(drape_vertex_validate(&d, 4, 4, &report), DRAPE_ERROR_INVALID_ARGUMENT);
    assert_non_null(strstr(report.message, "UNORM16"));
    d = ok;
    d.convention.axes[1] = 1; /* x twice */
    assert_int_equal(drape_vertex_validate(&d, 4, 4, &report), DRAPE_ERROR_INVALID_ARGUMENT);
    assert_non_null(strstr(report.message, "axes"));
    d = ok;
    d.convention.unit_scale = (drape_real)NAN;
    assert_int_equal(drape_vertex_validate(&d, 4, 4, &report), DRAPE_ERROR_INVALID_ARGUMENT);
    d = ok;
    d.layout.position.format = 0;
    d.layout.normal.format = 0;
    d.layout.uv.format = 0;
    assert_int_equal(drape_vertex_validate(&d, 4, 4, &report), DRAPE_ERROR_INVALID_ARGUMENT);

    drape_vertex_convention convention;
    assert_int_equal(drape_vertex_get_preset(99, &convention), DRAPE_ERROR_INVALID_ARGUMENT);
    assert_int_equal(drape_vertex_get_preset(DRAPE_VERTEX_PRESET_UNITY, NULL), DRAPE_ERROR_INVALID_ARGUMENT);
}

static void sixteen_bit_indices_stop_at_65536_vertices(void** state)
{
    (void)state;
    drape_vertex_report report;
    drape_vertex_sizes sizes;
    drape_vertex_desc d = drape_vertex_default_desc();
    d.index_size = 2;
    assert_int_equal(drape_vertex_query(&d, 256, 256, &sizes, &report), DRAPE_OK);
    assert_int_equal(sizes.vertex_count, 65536);
    assert_int_equal(sizes.index_bytes, 2u * 6u * 255u * 255u);
    assert_int_equal(drape_vertex_query(&d, 257, 256, &sizes, &report), DRAPE_ERROR_INVALID_ARGUMENT);
    assert_non_null(strstr(report.message, "16-bit"));
    assert_int_equal(sizes.vertex_count, 0);
    d.two_sided = 1;
    assert_int_equal(drape_vertex_query(&d, 181, 181, &sizes, &report), DRAPE_OK);
    assert_int_equal(drape_vertex_query(&d, 182, 182, &sizes, &report), DRAPE_ERROR_INVALID_ARGUMENT);
    d.two_sided = 0;
    d.base_vertex = 1;
    assert_int_equal(drape_vertex_query(&d, 256, 256, &sizes, &report), DRAPE_ERROR_INVALID_ARGUMENT);
    d.index_size = 4;
    assert_int_equal(drape_vertex_query(&d, 1000, 1000, &sizes, &report), DRAPE_OK);
    d.index_size = 3;
    assert_int_equal(drape_vertex_query(&d, 4, 4, &sizes, &report), DRAPE_ERROR_INVALID_ARGUMENT);
}

/* ---- Byte-exact engine structs -------------------------------------------------------------- */

/* Irrlicht's video::S3DVertex: vector3df Pos, vector3df Normal, SColor Color (u32 A8R8G8B8),
 * vector2df TCoords: 36 bytes. */
typedef struct irr_s3dvertex {
    float pos[3];
    float normal[3];
    uint32_t color;
    float tcoords[2];
} irr_s3dvertex;

/* Irrlicht's S3DVertex2TCoords adds a second UV set that our layout leaves alone. */
typedef struct irr_s3dvertex2 {
    irr_s3dvertex base;
    float tcoords2[2];
} irr_s3dvertex2;

static drape_vertex_desc irrlicht_desc(uint32_t stride)
{
    drape_vertex_desc d = drape_vertex_default_desc();
    d.layout.stride = stride;
    set_attr(&d.layout.position, DRAPE_VERTEX_FORMAT_FLOAT32, (uint32_t)offsetof(irr_s3dvertex, pos), 0);
    set_attr(&d.layout.normal, DRAPE_VERTEX_FORMAT_FLOAT32, (uint32_t)offsetof(irr_s3dvertex, normal), 0);
    set_attr(&d.layout.color, DRAPE_VERTEX_FORMAT_ARGB8_U32, (uint32_t)offsetof(irr_s3dvertex, color), 0);
    set_attr(&d.layout.uv, DRAPE_VERTEX_FORMAT_FLOAT32, (uint32_t)offsetof(irr_s3dvertex, tcoords), 0);
    /* Irrlicht is left-handed with y up and Direct3D-style texture coordinates. */
    d.convention.axes[0] = 1;
    d.convention.axes[1] = 2;
    d.convention.axes[2] = -3;
    d.convention.front_face = DRAPE_VERTEX_FRONT_CW;
    d.convention.uv_origin = DRAPE_VERTEX_UV_TOP_LEFT;
    d.color[0] = 1.0f;
    d.color[1] = 0.5f;
    d.color[2] = 0.25f;
    d.color[3] = 1.0f;
    return d;
}

static void irrlicht_s3dvertex_is_written_byte_exact(void** state)
{
    (void)state;
    assert_int_equal(sizeof(irr_s3dvertex), 36);
    const int32_t m = 5, n = 3;
    drape_real* p = flat_positions(m, n, 0.25, 0.5);
    drape_vertex_grid grid = make_grid(p, m, n);
    drape_vertex_desc d = irrlicht_desc(36);
    drape_vertex_sizes sizes;
    drape_vertex_report report;
    assert_int_equal(drape_vertex_query(&d, m, n, &sizes, &report), DRAPE_OK);
    assert_int_equal(sizes.vertex_bytes, 36u * 15u);

    irr_s3dvertex expected[15];
    memset(expected, 0, sizeof expected);
    for (int32_t l = 0; l < n; ++l) {
        for (int32_t k = 0; k < m; ++k) {
            irr_s3dvertex* v = &expected[k + m * l];
            v->pos[0] = 0.25f * (float)k;
            v->pos[1] = 0.5f * (float)l;
            v->pos[2] = 0.0f;
            v->normal[2] = -1.0f; /* drape +z is Irrlicht -z */
            v->color = 0xffff8040u; /* round(255 * (1, 0.5, 0.25, 1)) as ARGB */
            v->tcoords[0] = 0.25f * (float)k;
            v->tcoords[1] = 1.0f - 0.5f * (float)l; /* top-left origin: row 0 is the image's bottom */
        }
    }
    unsigned char* buffer = canary_buffer(sizeof expected);
    assert_int_equal(drape_vertex_write(&d, &grid, 0, n, buffer, sizes.vertex_bytes, &report), DRAPE_OK);
    assert_int_equal(report.vertices_written, 15);
    assert_memory_equal(buffer, expected, sizeof expected);

    /* Too small by one byte: refused, nothing written. */
    memset(buffer, (int)CANARY, sizeof expected);
    assert_int_equal(drape_vertex_write(&d, &grid, 0, n, buffer, sizes.vertex_bytes - 1u, &report),
                     DRAPE_ERROR_BUFFER_TOO_SMALL);
    assert_true(strlen(report.message) > 0);
    for (size_t i = 0; i < sizeof expected; ++i) assert_int_equal(buffer[i], CANARY);
    free(buffer);

    /* Per-node colours, as A8R8G8B8 and as RGBA bytes; out-of-range channels are clamped and counted. */
    drape_real colors[4 * 15];
    for (int i = 0; i < 15; ++i) {
        colors[4 * i] = (drape_real)i / 14.0f;
        colors[4 * i + 1] = 1.0f - (drape_real)i / 14.0f;
        colors[4 * i + 2] = i == 3 ? 2.0f : 0.0f;
        colors[4 * i + 3] = 0.5f;
    }
    drape_vertex_grid colored = grid;
    colored.colors = colors;
    colored.color_count = 4u * 15u;
    irr_s3dvertex with_colors[15];
    assert_int_equal(drape_vertex_write(&d, &colored, 0, n, with_colors, sizeof with_colors, &report), DRAPE_OK);
    assert_int_equal(report.clamped_values, 1);
    for (int i = 0; i < 15; ++i) {
        uint32_t r = (uint32_t)lround(255.0 * (double)colors[4 * i]);
        uint32_t g = (uint32_t)lround(255.0 * (double)colors[4 * i + 1]);
        uint32_t bl = i == 3 ? 255u : 0u;
        assert_int_equal(with_colors[i].color, (128u << 24) | (r << 16) | (g << 8) | bl);
    }
    drape_vertex_desc bytes_desc = d;
    set_attr(&bytes_desc.layout.color, DRAPE_VERTEX_FORMAT_UNORM8, (uint32_t)offsetof(irr_s3dvertex, color), 4);
    assert_int_equal(drape_vertex_write(&bytes_desc, &colored, 0, n, with_colors, sizeof with_colors, &report),
                     DRAPE_OK);
    unsigned char rgba[4];
    memcpy(rgba, &with_colors[3].color, 4);
    assert_int_equal(rgba[0], (unsigned)lround(255.0 * (double)colors[12]));
    assert_int_equal(rgba[1], (unsigned)lround(255.0 * (double)colors[13]));
    assert_int_equal(rgba[2], 255u);
    assert_int_equal(rgba[3], 128u);
    colored.color_count -= 1u;
    assert_int_equal(drape_vertex_write(&d, &colored, 0, n, with_colors, sizeof with_colors, &report),
                     DRAPE_ERROR_BUFFER_TOO_SMALL);

    /* S3DVertex2TCoords: the second UV set (a gap in our layout) keeps its bytes. */
    drape_vertex_desc d2 = irrlicht_desc((uint32_t)sizeof(irr_s3dvertex2));
    irr_s3dvertex2 big[15];
    memset(big, (int)CANARY, sizeof big);
    assert_int_equal(drape_vertex_write(&d2, &grid, 0, n, big, sizeof big, &report), DRAPE_OK);
    for (int i = 0; i < 15; ++i) {
        assert_memory_equal(&big[i].base, &expected[i], sizeof expected[i]);
        const unsigned char* gap = (const unsigned char*)big[i].tcoords2;
        for (size_t b = 0; b < sizeof big[i].tcoords2; ++b) assert_int_equal(gap[b], CANARY);
    }
    free(p);
}

/* A Unity mesh stream in the default attribute order (position, normal, tangent, uv0), float32. */
typedef struct unity_vertex {
    float position[3];
    float normal[3];
    float tangent[4];
    float uv[2];
} unity_vertex;

/* The same stream compressed (VertexAttributeFormat SNorm8 normal and tangent, Float16 uv) inside a
 * 32-byte stride whose last 8 bytes belong to someone else. */
typedef struct unity_packed_vertex {
    float position[3];
    int8_t normal[4];
    int8_t tangent[4];
    uint16_t uv[2];
    unsigned char other[8];
} unity_packed_vertex;

static void unity_streams_are_written_byte_exact(void** state)
{
    (void)state;
    assert_int_equal(sizeof(unity_vertex), 48);
    assert_int_equal(sizeof(unity_packed_vertex), 32);
    const int32_t m = 3, n = 5;
    drape_real* p = flat_positions(m, n, 0.5, 0.25);
    drape_vertex_grid grid = make_grid(p, m, n);
    drape_vertex_report report;

    drape_vertex_desc d = full_float_desc(DRAPE_VERTEX_PRESET_UNITY);
    unity_vertex expected[15];
    memset(expected, 0, sizeof expected);
    for (int32_t i = 0; i < m * n; ++i) {
        int32_t k = i % m, l = i / m;
        expected[i].position[0] = 0.5f * (float)k;
        expected[i].position[1] = 0.25f * (float)l;
        expected[i].normal[2] = -1.0f;
        expected[i].tangent[0] = 1.0f;
        /* Unity's binormal is cross(normal, tangent) w = cross(-z, +x) w = -y w; v grows along +y
         * (bottom-left origin), so w = -1. */
        expected[i].tangent[3] = -1.0f;
        expected[i].uv[0] = 0.5f * (float)k;
        expected[i].uv[1] = 0.25f * (float)l;
    }
    unity_vertex written[15];
    memset(written, (int)CANARY, sizeof written);
    assert_int_equal(drape_vertex_write(&d, &grid, 0, n, written, sizeof written, &report), DRAPE_OK);
    assert_memory_equal(written, expected, sizeof expected);

    drape_vertex_desc packed = d;
    packed.layout.stride = 32;
    set_attr(&packed.layout.position, DRAPE_VERTEX_FORMAT_FLOAT32, 0, 3);
    set_attr(&packed.layout.normal, DRAPE_VERTEX_FORMAT_SNORM8, 12, 4);
    set_attr(&packed.layout.tangent, DRAPE_VERTEX_FORMAT_SNORM8, 16, 4);
    set_attr(&packed.layout.uv, DRAPE_VERTEX_FORMAT_FLOAT16, 20, 2);
    unity_packed_vertex expected_packed[15];
    memset(expected_packed, (int)CANARY, sizeof expected_packed);
    static const uint16_t quarter_halves[5] = {0x0000u, 0x3400u, 0x3800u, 0x3a00u, 0x3c00u}; /* 0, .25, .5, .75, 1 */
    for (int32_t i = 0; i < m * n; ++i) {
        int32_t k = i % m, l = i / m;
        memcpy(expected_packed[i].position, expected[i].position, sizeof expected[i].position);
        int8_t normal[4] = {0, 0, -127, 0};
        int8_t tangent[4] = {127, 0, 0, -127};
        memcpy(expected_packed[i].normal, normal, 4);
        memcpy(expected_packed[i].tangent, tangent, 4);
        expected_packed[i].uv[0] = quarter_halves[2 * k];
        expected_packed[i].uv[1] = quarter_halves[l];
    }
    unity_packed_vertex written_packed[15];
    memset(written_packed, (int)CANARY, sizeof written_packed);
    assert_int_equal(drape_vertex_write(&packed, &grid, 0, n, written_packed, sizeof written_packed, &report),
                     DRAPE_OK);
    assert_memory_equal(written_packed, expected_packed, sizeof expected_packed);
    free(p);
}

/* ---- Orientation, presets, indices ---------------------------------------------------------- */

static void check_orientation(int32_t preset, int32_t diagonal, int32_t two_sided, drape_real u_scale, drape_real v_scale)
{
    const int32_t m = 9, n = 7;
    drape_real* p = wavy_positions(m, n);
    drape_vertex_grid grid = make_grid(p, m, n);
    drape_vertex_desc d = full_float_desc(preset);
    d.diagonal = diagonal;
    d.two_sided = two_sided;
    d.uv_scale[0] = u_scale;
    d.uv_scale[1] = v_scale;
    d.uv_offset[0] = u_scale < 0 ? 1 : 0;
    drape_vertex_sizes sizes;
    drape_vertex_report report;
    assert_int_equal(drape_vertex_query(&d, m, n, &sizes, &report), DRAPE_OK);
    unsigned char* vertices = canary_buffer(sizes.vertex_bytes);
    uint32_t* indices = (uint32_t*)malloc(sizes.index_bytes);
    assert_non_null(indices);
    assert_int_equal(drape_vertex_write(&d, &grid, 0, n, vertices, sizes.vertex_bytes, &report), DRAPE_OK);
    assert_int_equal(report.fallback_frames, 0);
    assert_int_equal(drape_vertex_write_indices(&d, m, n, indices, sizes.index_bytes, &report), DRAPE_OK);
    assert_int_equal(sizes.triangle_count, 2u * (uint32_t)((m - 1) * (n - 1)) * (two_sided ? 2u : 1u));

    /* The engine's front normal of triangle (a, b, c): the right-hand cross product (b - a) x (c - a)
     * points to the viewer when the triangle appears counter-clockwise in a right-handed frame; a
     * left-handed frame (negative determinant) or clockwise front faces each flip that. */
    double front_sign = (d.convention.front_face == DRAPE_VERTEX_FRONT_CCW ? 1.0 : -1.0) *
                        axes_determinant(d.convention.axes);
    double* geometric = (double*)malloc(3u * sizes.triangle_count * sizeof(double));
    double* summed = (double*)calloc(3u * sizes.vertex_count, sizeof(double));
    assert_non_null(geometric);
    assert_non_null(summed);
    uint32_t half = sizes.triangle_count / 2u;
    for (uint32_t t = 0; t < sizes.triangle_count; ++t) {
        double pos[3][3], nrm[3][3];
        for (int j = 0; j < 3; ++j) {
            uint32_t v = indices[3 * t + (uint32_t)j];
            assert_true(v < sizes.vertex_count);
            read_vec(vertices + (size_t)v * 48u, 0, 3, pos[j]);
            read_vec(vertices + (size_t)v * 48u, 12, 3, nrm[j]);
            if (two_sided) assert_int_equal(v & 1u, t < half ? 0u : 1u);
        }
        double e0[3], e1[3], g[3];
        vsub(pos[1], pos[0], e0);
        vsub(pos[2], pos[0], e1);
        vcross(e0, e1, g);
        for (int c = 0; c < 3; ++c) g[c] *= front_sign;
        for (int j = 0; j < 3; ++j) {
            assert_true(vdot(g, nrm[j]) > 0.0);
            for (int c = 0; c < 3; ++c) summed[3u * indices[3 * t + (uint32_t)j] + (uint32_t)c] += g[c];
        }
        memcpy(geometric + 3u * t, g, sizeof g);
        if (two_sided && t >= half) {
            /* Triangle t of the back half is triangle t - half of the front half, facing the other way. */
            assert_true(vdot(geometric + 3u * (t - half), g) < 0.0);
        }
    }
    free(geometric);
    /* Each vertex normal is the area-weighted mean of the emitted triangles around it. */
    for (uint32_t v = 0; v < sizes.vertex_count; ++v) {
        double N[3];
        read_vec(vertices + (size_t)v * 48u, 12, 3, N);
        double* S = summed + 3u * v;
        assert_true(vdot(N, S) / sqrt(vdot(S, S)) > 1.0 - 1e-6);
    }
    free(summed);

    /* Tangents follow increasing u, and cross(normal, tangent) w follows increasing v. */
    for (int32_t l = 0; l < n; ++l) {
        for (int32_t k = 0; k < m; ++k) {
            uint32_t copies = two_sided ? 2u : 1u;
            for (uint32_t copy = 0; copy < copies; ++copy) {
                size_t here = ((size_t)k + (size_t)m * (size_t)l) * copies + copy;
                size_t next_k = ((size_t)(k < m - 1 ? k + 1 : k - 1) + (size_t)m * (size_t)l) * copies + copy;
                size_t next_l = ((size_t)k + (size_t)m * (size_t)(l < n - 1 ? l + 1 : l - 1)) * copies + copy;
                double P[3], N[3], T[4], UV[2], Pk[3], Pl[3], UVk[2], UVl[2];
                read_vec(vertices + here * 48u, 0, 3, P);
                read_vec(vertices + here * 48u, 12, 3, N);
                read_vec(vertices + here * 48u, 24, 4, T);
                read_vec(vertices + here * 48u, 40, 2, UV);
                read_vec(vertices + next_k * 48u, 0, 3, Pk);
                read_vec(vertices + next_k * 48u, 40, 2, UVk);
                read_vec(vertices + next_l * 48u, 0, 3, Pl);
                read_vec(vertices + next_l * 48u, 40, 2, UVl);
                assert_true(T[3] == 1.0 || T[3] == -1.0);
                double dk[3], dl[3], B[3];
                vsub(Pk, P, dk);
                vsub(Pl, P, dl);
                vcross(N, T, B);
                for (int c = 0; c < 3; ++c) B[c] *= T[3];
                assert_true(vdot(T, dk) * (UVk[0] - UV[0]) > 0.0);
                assert_true(vdot(B, dl) * (UVl[1] - UV[1]) > 0.0);
                assert_true(fabs(vdot(T, N)) < 1e-5);
            }
        }
    }
    free(indices);
    free(vertices);
    free(p);
}

static void every_preset_faces_its_vertex_normals(void** state)
{
    (void)state;
    for (int i = 0; i < PRESET_COUNT; ++i) {
        for (int32_t diagonal = 0; diagonal <= DRAPE_VERTEX_DIAGONAL_ALTERNATE; ++diagonal) {
            check_orientation(all_presets[i], diagonal, 0, 1, 1);
            check_orientation(all_presets[i], diagonal, 1, 1, 1);
        }
        /* Mirrored and tiled texture coordinates: the tangent and its sign follow the emitted UVs. */
        check_orientation(all_presets[i], DRAPE_VERTEX_DIAGONAL_FORWARD, 1, -1, 3);
        check_orientation(all_presets[i], DRAPE_VERTEX_DIAGONAL_BACKWARD, 0, 2, -0.5f);
    }
}

/* What each engine documents, on a flat sheet facing drape's viewer (+z): the sign of the plain
 * right-hand cross product (b - a) x (c - a) of a front triangle against its normal, in the engine's
 * own coordinates. Unity's procedural quad example (normals -Vector3.forward, triangles 0, 2, 1) has
 * it along the normal; Unreal's GenerateBoxMesh (+Z face 0, 1, 3 with normal +Z) against it; Godot's
 * ArrayMesh tutorial (front face (0,0,0), (1,0,0), (0,0,1) seen from +y) against it; OpenGL along it. */
static void presets_match_the_engines_documented_conventions(void** state)
{
    (void)state;
    static const double cross_sign[] = {1.0, 1.0, -1.0, -1.0, 1.0, 1.0};
    static const double unit_scale[] = {1.0, 1.0, 100.0, 1.0, 1.0, 1.0};
    static const int top_left[] = {0, 0, 1, 1, 0, 1};
    /* Engine coordinates of drape's (1, 2, 3) metres. */
    static const double moved[][3] = {{1, 2, 3}, {1, 2, -3}, {-300, 100, 200}, {1, 2, 3}, {1, 2, 3}, {1, 2, 3}};
    const int32_t m = 3, n = 3;
    drape_real* p = flat_positions(m, n, 1.0, 1.0);
    drape_vertex_grid grid = make_grid(p, m, n);
    for (int i = 0; i < PRESET_COUNT; ++i) {
        drape_vertex_desc d = full_float_desc(all_presets[i]);
        drape_vertex_report report;
        unsigned char vertices[9 * 48];
        uint32_t indices[24];
        assert_int_equal(drape_vertex_write(&d, &grid, 0, n, vertices, sizeof vertices, &report), DRAPE_OK);
        assert_int_equal(drape_vertex_write_indices(&d, m, n, indices, sizeof indices, &report), DRAPE_OK);
        double a[3], b[3], c[3], normal[3], e0[3], e1[3], g[3], uv0[2];
        read_vec(vertices + indices[0] * 48u, 0, 3, a);
        read_vec(vertices + indices[1] * 48u, 0, 3, b);
        read_vec(vertices + indices[2] * 48u, 0, 3, c);
        read_vec(vertices + indices[0] * 48u, 12, 3, normal);
        vsub(b, a, e0);
        vsub(c, a, e1);
        vcross(e0, e1, g);
        assert_true(vdot(g, normal) * cross_sign[i] > 0.0);
        read_vec(vertices, 40, 2, uv0); /* node [0, 0] */
        assert_true(uv0[0] == 0.0 && uv0[1] == (top_left[i] ? 1.0 : 0.0));
        assert_true((double)d.convention.unit_scale == unit_scale[i]);

        drape_real one[12] = {1, 2, 3, 1, 2, 3, 1, 2, 3, 1, 2, 3};
        drape_vertex_grid single = make_grid(one, 2, 2);
        assert_int_equal(drape_vertex_write(&d, &single, 0, 2, vertices, sizeof vertices, &report), DRAPE_OK);
        double e[3];
        read_vec(vertices, 0, 3, e);
        for (int j = 0; j < 3; ++j) assert_true(fabs(e[j] - moved[i][j]) < 1e-4);
    }
    free(p);
}

static void index_patterns_and_sixteen_bit_agree(void** state)
{
    (void)state;
    const int32_t m = 4, n = 3;
    drape_vertex_desc d = drape_vertex_default_desc();
    drape_vertex_report report;
    uint32_t forward[36], backward[36], alternate[36], big_copy[36];
    uint16_t narrow[36];
    d.diagonal = DRAPE_VERTEX_DIAGONAL_FORWARD;
    assert_int_equal(drape_vertex_write_indices(&d, m, n, forward, sizeof forward, &report), DRAPE_OK);
    /* First quad, forward diagonal [0,0]-[1,1], counter-clockwise in drape space. */
    assert_int_equal(forward[0], 0);
    assert_int_equal(forward[1], 1);
    assert_int_equal(forward[2], 5);
    assert_int_equal(forward[3], 0);
    assert_int_equal(forward[4], 5);
    assert_int_equal(forward[5], 4);
    d.diagonal = DRAPE_VERTEX_DIAGONAL_BACKWARD;
    assert_int_equal(drape_vertex_write_indices(&d, m, n, backward, sizeof backward, &report), DRAPE_OK);
    assert_int_equal(backward[2], 4);
    assert_int_equal(backward[3], 1);
    d.diagonal = DRAPE_VERTEX_DIAGONAL_ALTERNATE;
    assert_int_equal(drape_vertex_write_indices(&d, m, n, alternate, sizeof alternate, &report), DRAPE_OK);
    assert_memory_equal(alternate, forward, 6 * sizeof(uint32_t));          /* quad (0, 0): even */
    assert_memory_equal(alternate + 6, backward + 6, 6 * sizeof(uint32_t)); /* quad (1, 0): odd */
    d.index_size = 2;
    d.base_vertex = 100;
    assert_int_equal(drape_vertex_write_indices(&d, m, n, narrow, sizeof narrow, &report), DRAPE_OK);
    for (int i = 0; i < 36; ++i) big_copy[i] = (uint32_t)narrow[i] - 100u;
    assert_memory_equal(big_copy, alternate, sizeof alternate);
    assert_int_equal(drape_vertex_write_indices(&d, m, n, narrow, sizeof narrow - 1u, &report),
                     DRAPE_ERROR_BUFFER_TOO_SMALL);
    d.convention.front_face = DRAPE_VERTEX_FRONT_CW;
    d.base_vertex = 0;
    assert_int_equal(drape_vertex_write_indices(&d, m, n, narrow, sizeof narrow, &report), DRAPE_OK);
    assert_int_equal(narrow[0], alternate[0]);
    assert_int_equal(narrow[1], alternate[2]);
    assert_int_equal(narrow[2], alternate[1]);
}

/* ---- Non-finite input ----------------------------------------------------------------------- */

static void check_all_finite(const unsigned char* vertices, size_t count, const drape_vertex_layout* layout)
{
    const drape_vertex_attribute* attrs[5] = {&layout->position, &layout->normal, &layout->tangent, &layout->uv,
                                              &layout->color};
    static const uint32_t natural[5] = {3, 3, 4, 2, 4};
    for (size_t v = 0; v < count; ++v) {
        const unsigned char* vertex = vertices + v * layout->stride;
        for (int a = 0; a < 5; ++a) {
            uint32_t comps = attrs[a]->components ? attrs[a]->components : natural[a];
            for (uint32_t c = 0; c < comps; ++c) {
                if (attrs[a]->format == DRAPE_VERTEX_FORMAT_FLOAT32) {
                    assert_true(isfinite(read_f32(vertex + attrs[a]->offset + 4u * c)));
                } else if (attrs[a]->format == DRAPE_VERTEX_FORMAT_FLOAT16) {
                    uint16_t h;
                    memcpy(&h, vertex + attrs[a]->offset + 2u * c, 2);
                    assert_true((h & 0x7c00u) != 0x7c00u);
                }
            }
        }
    }
}

static void non_finite_positions_never_reach_the_buffer(void** state)
{
    (void)state;
    const int32_t m = 6, n = 5;
    drape_real* p = wavy_positions(m, n);
    drape_real* colors = (drape_real*)malloc(4u * (size_t)(m * n) * sizeof(drape_real));
    assert_non_null(colors);
    for (int i = 0; i < 4 * m * n; ++i) colors[i] = 0.5f;
    p[3 * 7 + 1] = (drape_real)NAN;
    p[3 * 8 + 0] = (drape_real)INFINITY;
    p[3 * 8 + 2] = (drape_real)-INFINITY;
    p[3 * 20 + 2] = (drape_real)NAN;
    p[3 * 29 + 0] = (drape_real)3e38; /* finite, but overflows float once Unreal scales it to cm */
    colors[4 * 3 + 1] = (drape_real)NAN;
    drape_vertex_grid grid = make_grid(p, m, n);
    grid.colors = colors;
    grid.color_count = 4u * (size_t)(m * n);

    drape_vertex_desc layouts[3];
    layouts[0] = full_float_desc(DRAPE_VERTEX_PRESET_UNREAL);
    layouts[0].layout.stride = 64;
    set_attr(&layouts[0].layout.color, DRAPE_VERTEX_FORMAT_FLOAT32, 48, 4);
    layouts[1] = layouts[0];
    layouts[1].layout.stride = 32;
    set_attr(&layouts[1].layout.position, DRAPE_VERTEX_FORMAT_FLOAT16, 0, 4);
    set_attr(&layouts[1].layout.normal, DRAPE_VERTEX_FORMAT_FLOAT16, 8, 4);
    set_attr(&layouts[1].layout.tangent, DRAPE_VERTEX_FORMAT_FLOAT16, 16, 4);
    set_attr(&layouts[1].layout.uv, DRAPE_VERTEX_FORMAT_FLOAT16, 24, 2);
    set_attr(&layouts[1].layout.color, DRAPE_VERTEX_FORMAT_UNORM8, 28, 4);
    layouts[2] = layouts[1];
    (void)drape_vertex_get_preset(DRAPE_VERTEX_PRESET_UNITY, &layouts[2].convention);
    set_attr(&layouts[2].layout.normal, DRAPE_VERTEX_FORMAT_SNORM16, 8, 4);
    set_attr(&layouts[2].layout.tangent, DRAPE_VERTEX_FORMAT_SNORM8, 16, 4);
    set_attr(&layouts[2].layout.uv, DRAPE_VERTEX_FORMAT_UNORM16, 20, 2);
    set_attr(&layouts[2].layout.color, DRAPE_VERTEX_FORMAT_UNORM16, 24, 4);
    for (int i = 0; i < 3; ++i) {
        drape_vertex_sizes sizes;
        drape_vertex_report report;
        for (int two = 0; two <= 1; ++two) {
            layouts[i].two_sided = two;
            assert_int_equal(drape_vertex_query(&layouts[i], m, n, &sizes, &report), DRAPE_OK);
            unsigned char* vertices = canary_buffer(sizes.vertex_bytes);
            assert_int_equal(drape_vertex_write(&layouts[i], &grid, 0, n, vertices, sizes.vertex_bytes, &report),
                             DRAPE_OK);
            assert_int_equal(report.nonfinite_replaced, 5); /* four position reals and one colour */
            assert_true(report.clamped_values > 0);         /* the 3e38 node (and float16 overflow) */
            check_all_finite(vertices, sizes.vertex_count, &layouts[i].layout);
            free(vertices);
        }
    }
    free(colors);
    free(p);
}

static void degenerate_surfaces_get_finite_unit_frames(void** state)
{
    (void)state;
    const int32_t m = 4, n = 4;
    drape_real* p = flat_positions(m, n, 0.0, 0.0); /* every node at the origin */
    drape_vertex_grid grid = make_grid(p, m, n);
    drape_vertex_desc d = full_float_desc(DRAPE_VERTEX_PRESET_GODOT);
    drape_vertex_report report;
    unsigned char vertices[16 * 48];
    assert_int_equal(drape_vertex_write(&d, &grid, 0, n, vertices, sizeof vertices, &report), DRAPE_OK);
    assert_int_equal(report.fallback_frames, 16);
    for (int collinear = 0; collinear <= 1; ++collinear) {
        for (int v = 0; v < 16; ++v) {
            double N[3], T[4];
            read_vec(vertices + v * 48, 12, 3, N);
            read_vec(vertices + v * 48, 24, 4, T);
            assert_true(fabs(vdot(N, N) - 1.0) < 1e-6);
            assert_true(fabs(vdot(T, T) - 1.0) < 1e-6);
            assert_true(fabs(vdot(N, T)) < 1e-6);
        }
        free(p);
        p = flat_positions(m, n, 0.1, 0.0); /* every row on the same line */
        grid = make_grid(p, m, n);
        assert_int_equal(drape_vertex_write(&d, &grid, 0, n, vertices, sizeof vertices, &report), DRAPE_OK);
        assert_int_equal(report.fallback_frames, 16);
    }
    free(p);
}

/* ---- Partial and change-tracked writes ------------------------------------------------------ */

static void row_ranges_write_only_their_rows(void** state)
{
    (void)state;
    const int32_t m = 8, n = 10;
    drape_real* p = wavy_positions(m, n);
    drape_vertex_grid grid = make_grid(p, m, n);
    drape_vertex_desc d = full_float_desc(DRAPE_VERTEX_PRESET_UNITY);
    d.two_sided = 1;
    drape_vertex_sizes sizes;
    drape_vertex_report report;
    assert_int_equal(drape_vertex_query(&d, m, n, &sizes, &report), DRAPE_OK);
    unsigned char* full = canary_buffer(sizes.vertex_bytes);
    unsigned char* part = canary_buffer(sizes.vertex_bytes);
    assert_int_equal(drape_vertex_write(&d, &grid, 0, n, full, sizes.vertex_bytes, &report), DRAPE_OK);
    assert_int_equal(drape_vertex_write(&d, &grid, 2, 4, part, sizes.vertex_bytes, &report), DRAPE_OK);
    size_t row_bytes = 2u * (size_t)m * 48u;
    assert_int_equal(report.first_byte, 2u * row_bytes);
    assert_int_equal(report.byte_count, 2u * row_bytes);
    assert_int_equal(report.first_vertex, 2u * 2u * (uint32_t)m);
    assert_int_equal(report.vertices_written, 2u * 2u * (uint32_t)m);
    for (size_t b = 0; b < sizes.vertex_bytes; ++b) {
        if (b >= report.first_byte && b < report.first_byte + report.byte_count) assert_int_equal(part[b], full[b]);
        else assert_int_equal(part[b], CANARY);
    }
    /* A buffer that ends right after row 4 is enough for rows [2, 4). */
    memset(part, (int)CANARY, sizes.vertex_bytes);
    assert_int_equal(drape_vertex_write(&d, &grid, 2, 4, part, 4u * row_bytes, &report), DRAPE_OK);
    assert_int_equal(drape_vertex_write(&d, &grid, 2, 5, part, 4u * row_bytes, &report),
                     DRAPE_ERROR_BUFFER_TOO_SMALL);
    assert_int_equal(drape_vertex_write(&d, &grid, 3, 2, part, sizes.vertex_bytes, &report),
                     DRAPE_ERROR_INVALID_ARGUMENT);
    assert_int_equal(drape_vertex_write(&d, &grid, 0, n + 1, part, sizes.vertex_bytes, &report),
                     DRAPE_ERROR_INVALID_ARGUMENT);
    grid.position_count -= 1u;
    assert_int_equal(drape_vertex_write(&d, &grid, 0, n, part, sizes.vertex_bytes, &report),
                     DRAPE_ERROR_BUFFER_TOO_SMALL);
    free(part);
    free(full);
    free(p);
}

static void tracker_writes_moved_rows_and_nothing_when_still(void** state)
{
    (void)state;
    const int32_t m = 8, n = 10;
    drape_real* p = wavy_positions(m, n);
    drape_vertex_grid grid = make_grid(p, m, n);
    drape_vertex_desc d = full_float_desc(DRAPE_VERTEX_PRESET_UNITY);
    drape_vertex_sizes sizes;
    drape_vertex_report report;
    assert_int_equal(drape_vertex_query(&d, m, n, &sizes, &report), DRAPE_OK);
    uint64_t hashes[10];
    drape_vertex_tracker tracker;
    assert_int_equal(drape_vertex_tracker_init(&tracker, hashes, 9), DRAPE_OK);
    unsigned char* buffer = canary_buffer(sizes.vertex_bytes);
    unsigned char* before = canary_buffer(sizes.vertex_bytes);
    unsigned char* fresh = canary_buffer(sizes.vertex_bytes);
    assert_int_equal(drape_vertex_write_changed(&d, &grid, &tracker, buffer, sizes.vertex_bytes, &report),
                     DRAPE_ERROR_INVALID_ARGUMENT); /* 9 row hashes for 10 rows */
    assert_int_equal(drape_vertex_tracker_init(&tracker, hashes, 10), DRAPE_OK);

    assert_int_equal(drape_vertex_write_changed(&d, &grid, &tracker, buffer, sizes.vertex_bytes, &report), DRAPE_OK);
    assert_int_equal(report.unchanged, 0);
    assert_int_equal(report.rows_written[0], 0);
    assert_int_equal(report.rows_written[1], n);
    assert_int_equal(report.vertices_written, (uint32_t)(m * n));

    /* Nothing moved: nothing is written, and the report says so. */
    memcpy(before, buffer, sizes.vertex_bytes);
    memset(buffer, 0x5a, sizes.vertex_bytes);
    assert_int_equal(drape_vertex_write_changed(&d, &grid, &tracker, buffer, sizes.vertex_bytes, &report), DRAPE_OK);
    assert_int_equal(report.unchanged, 1);
    assert_int_equal(report.vertices_written, 0);
    assert_int_equal(report.byte_count, 0);
    for (size_t b = 0; b < sizes.vertex_bytes; ++b) assert_int_equal(buffer[b], 0x5a);
    memcpy(buffer, before, sizes.vertex_bytes);

    static const int32_t moved_rows[3] = {5, 0, 9};
    static const int32_t expect_begin[3] = {4, 0, 8};
    static const int32_t expect_end[3] = {7, 2, 10};
    for (int i = 0; i < 3; ++i) {
        p[3 * (3 + m * moved_rows[i]) + 2] += 0.05f;
        memcpy(before, buffer, sizes.vertex_bytes);
        assert_int_equal(drape_vertex_write_changed(&d, &grid, &tracker, buffer, sizes.vertex_bytes, &report),
                         DRAPE_OK);
        assert_int_equal(report.unchanged, 0);
        assert_int_equal(report.rows_written[0], expect_begin[i]);
        assert_int_equal(report.rows_written[1], expect_end[i]);
        assert_int_equal(report.first_byte, (size_t)expect_begin[i] * (size_t)m * 48u);
        assert_int_equal(report.byte_count, (size_t)(expect_end[i] - expect_begin[i]) * (size_t)m * 48u);
        for (size_t b = 0; b < sizes.vertex_bytes; ++b) {
            if (b < report.first_byte || b >= report.first_byte + report.byte_count) {
                assert_int_equal(buffer[b], before[b]);
            }
        }
        assert_memory_not_equal(buffer + report.first_byte, before + report.first_byte, report.byte_count);
        assert_int_equal(drape_vertex_write(&d, &grid, 0, n, fresh, sizes.vertex_bytes, &report), DRAPE_OK);
        assert_memory_equal(buffer, fresh, sizes.vertex_bytes);
    }

    /* A different desc rewrites everything; so does an invalidated tracker. */
    d.uv_scale[0] = 2;
    assert_int_equal(drape_vertex_write_changed(&d, &grid, &tracker, buffer, sizes.vertex_bytes, &report), DRAPE_OK);
    assert_int_equal(report.rows_written[1] - report.rows_written[0], n);
    tracker.valid = 0;
    assert_int_equal(drape_vertex_write_changed(&d, &grid, &tracker, buffer, sizes.vertex_bytes, &report), DRAPE_OK);
    assert_int_equal(report.vertices_written, (uint32_t)(m * n));
    /* A failed write leaves the tracker as it was: the next call still writes the moved row. */
    p[3 * (1 + m * 2)] += 0.01f;
    assert_int_equal(drape_vertex_write_changed(&d, &grid, &tracker, buffer, 10, &report),
                     DRAPE_ERROR_BUFFER_TOO_SMALL);
    assert_int_equal(drape_vertex_write_changed(&d, &grid, &tracker, buffer, sizes.vertex_bytes, &report), DRAPE_OK);
    assert_int_equal(report.rows_written[0], 1);
    assert_int_equal(report.rows_written[1], 4);
    free(fresh);
    free(before);
    free(buffer);
    free(p);
}

/* ---- Through a real surface ----------------------------------------------------------------- */

static void a_stepped_surface_writes_like_its_positions(void** state)
{
    (void)state;
    drape_world_def wdef = drape_default_world_def();
    test_world tw;
    assert_int_equal(test_world_make(&tw, &wdef), 0);
    drape_surface_def sdef = flag_def(0.1f);
    drape_surface_id id;
    assert_int_equal(drape_surface_create(tw.world, &sdef, &id), DRAPE_OK);
    assert_int_equal(flag_pin_mast(tw.world, id), DRAPE_OK);
    for (int i = 0; i < 50; ++i) assert_int_equal(drape_world_step(tw.world, 0.001f), DRAPE_OK);

    drape_vertex_desc d = full_float_desc(DRAPE_VERTEX_PRESET_UNITY);
    drape_vertex_sizes sizes;
    drape_vertex_report report;
    assert_int_equal(drape_vertex_query_surface(&d, tw.world, id, &sizes, &report), DRAPE_OK);
    assert_int_equal(sizes.vertex_count, 400);
    assert_int_equal(sizes.scratch_reals, 1200);
    drape_real* scratch = (drape_real*)malloc(sizes.scratch_reals * sizeof(drape_real));
    drape_real* positions = (drape_real*)malloc(sizes.scratch_reals * sizeof(drape_real));
    unsigned char* from_surface = canary_buffer(sizes.vertex_bytes);
    unsigned char* from_array = canary_buffer(sizes.vertex_bytes);
    assert_non_null(scratch);
    assert_non_null(positions);
    assert_int_equal(drape_vertex_write_surface(&d, tw.world, id, NULL, scratch, sizes.scratch_reals - 1u,
                                                from_surface, sizes.vertex_bytes, &report),
                     DRAPE_ERROR_BUFFER_TOO_SMALL);
    assert_int_equal(drape_vertex_write_surface(&d, tw.world, id, NULL, scratch, sizes.scratch_reals, from_surface,
                                                sizes.vertex_bytes, &report),
                     DRAPE_OK);
    assert_int_equal(report.vertices_written, 400);
    assert_int_equal(drape_surface_get_positions(tw.world, id, positions, sizes.scratch_reals), DRAPE_OK);
    drape_vertex_grid grid = make_grid(positions, 20, 20);
    assert_int_equal(drape_vertex_write(&d, &grid, 0, 20, from_array, sizes.vertex_bytes, &report), DRAPE_OK);
    assert_memory_equal(from_surface, from_array, sizes.vertex_bytes);

    /* The simulated normals agree with the model's own normals of the sheet. */
    drape_real* model_normals = (drape_real*)malloc(sizes.scratch_reals * sizeof(drape_real));
    assert_non_null(model_normals);
    assert_int_equal(drape_surface_get_normals(tw.world, id, model_normals, sizes.scratch_reals), DRAPE_OK);
    for (int i = 0; i < 400; ++i) {
        double N[3];
        read_vec(from_surface + (size_t)i * 48u, 12, 3, N);
        double model[3] = {(double)model_normals[3 * i], (double)model_normals[3 * i + 1],
                           -(double)model_normals[3 * i + 2]}; /* Unity's z is drape's -z */
        assert_true(vdot(N, model) > 0.5);
    }
    free(model_normals);

    uint64_t hashes[20];
    drape_vertex_tracker tracker;
    assert_int_equal(drape_vertex_tracker_init(&tracker, hashes, 20), DRAPE_OK);
    assert_int_equal(drape_vertex_write_surface(&d, tw.world, id, &tracker, scratch, sizes.scratch_reals,
                                                from_surface, sizes.vertex_bytes, &report),
                     DRAPE_OK);
    assert_int_equal(report.vertices_written, 400);
    assert_int_equal(drape_vertex_write_surface(&d, tw.world, id, &tracker, scratch, sizes.scratch_reals,
                                                from_surface, sizes.vertex_bytes, &report),
                     DRAPE_OK);
    assert_int_equal(report.unchanged, 1);
    assert_int_equal(drape_world_step(tw.world, 0.001f), DRAPE_OK);
    assert_int_equal(drape_vertex_write_surface(&d, tw.world, id, &tracker, scratch, sizes.scratch_reals,
                                                from_surface, sizes.vertex_bytes, &report),
                     DRAPE_OK);
    assert_int_equal(report.unchanged, 0);
    assert_true(report.vertices_written > 0);

    /* OBJ export of the same surface: counts, a vertex and a face read back. */
    char path[512];
    const char* build = getenv("DRAPE_BUILD");
    snprintf(path, sizeof path, "%s/test_vertex_flag.obj", build != NULL ? build : "/tmp");
    char error[256] = "";
    assert_int_equal(drape_sample_write_obj(path, tw.world, id, error, sizeof error), 0);
    FILE* file = fopen(path, "r");
    assert_non_null(file);
    char line[256];
    int v = 0, vt = 0, vn = 0, f = 0;
    double first[3] = {0, 0, 0};
    assert_int_equal(drape_surface_get_positions(tw.world, id, positions, sizes.scratch_reals), DRAPE_OK);
    while (fgets(line, sizeof line, file) != NULL) {
        if (strncmp(line, "v ", 2) == 0) {
            if (v == 0) assert_int_equal(sscanf(line + 2, "%lf %lf %lf", &first[0], &first[1], &first[2]), 3);
            ++v;
        } else if (strncmp(line, "vt ", 3) == 0) {
            ++vt;
        } else if (strncmp(line, "vn ", 3) == 0) {
            ++vn;
        } else if (strncmp(line, "f ", 2) == 0) {
            unsigned a[3], b[3], c[3];
            assert_int_equal(sscanf(line + 2, "%u/%u/%u %u/%u/%u %u/%u/%u", &a[0], &a[1], &a[2], &b[0], &b[1],
                                    &b[2], &c[0], &c[1], &c[2]),
                             9);
            assert_true(a[0] >= 1 && a[0] <= 400 && b[0] >= 1 && b[0] <= 400 && c[0] >= 1 && c[0] <= 400);
            ++f;
        }
    }
    fclose(file);
    remove(path);
    assert_int_equal(v, 400);
    assert_int_equal(vt, 400);
    assert_int_equal(vn, 400);
    assert_int_equal(f, 2 * 19 * 19);
    for (int c = 0; c < 3; ++c) assert_true(fabs(first[c] - (double)positions[c]) < 1e-6);
    assert_int_not_equal(drape_sample_write_obj("/nonexistent-directory/x.obj", tw.world, id, error, sizeof error), 0);
    assert_non_null(strstr(error, "/nonexistent-directory/x.obj"));

    /* A destroyed surface is an error with a message, never a crash. */
    assert_int_equal(drape_surface_destroy(tw.world, id), DRAPE_OK);
    assert_int_not_equal(drape_vertex_write_surface(&d, tw.world, id, NULL, scratch, sizes.scratch_reals,
                                                    from_surface, sizes.vertex_bytes, &report),
                         DRAPE_OK);
    assert_true(strlen(report.message) > 0);
    assert_int_not_equal(drape_sample_write_obj(path, tw.world, id, error, sizeof error), 0);
    free(from_array);
    free(from_surface);
    free(positions);
    free(scratch);
    test_world_free(&tw);
}

/* ---- Wide grids ---------------------------------------------------------------------------- */

/* A rumpled sheet of m x n nodes from test_random() (plain arithmetic, the same on every IEEE
 * machine), with a few degenerate places: two coincident nodes, a collapsed stretch of a row, a NaN
 * and an infinity. */
static drape_real* rumpled_positions(int32_t m, int32_t n, uint64_t seed)
{
    drape_real* p = (drape_real*)malloc(3u * (size_t)m * (size_t)n * sizeof(drape_real));
    assert_non_null(p);
    uint64_t state = seed;
    for (int32_t l = 0; l < n; ++l) {
        for (int32_t k = 0; k < m; ++k) {
            size_t i = 3u * ((size_t)k + (size_t)m * (size_t)l);
            p[i] = (drape_real)(0.05 * k + 0.01 * test_random(&state));
            p[i + 1] = (drape_real)(0.04 * l + 0.01 * test_random(&state));
            p[i + 2] = (drape_real)(0.03 * test_random(&state));
        }
    }
    size_t a = 3u * (size_t)(m / 2 + m * (n / 2));
    memcpy(&p[a + 3u], &p[a], 3u * sizeof(drape_real));
    for (int32_t k = 60; k < 70 && k < m; ++k) {
        memcpy(&p[3u * ((size_t)k + (size_t)m * 3u)], &p[3u * (60u + (size_t)m * 3u)], 3u * sizeof(drape_real));
    }
    p[3u * (size_t)(m - 2 + m * 5) + 1u] = (drape_real)NAN;
    p[3u * (size_t)(1 + m * (n - 2))] = (drape_real)INFINITY;
    return p;
}

/* The adapter works on wide rows in pieces; a node's vertex depends only on its neighbours, so the
 * columns of a window of a wide grid must come out byte for byte as in the whole grid (but for the
 * UVs, which depend on the grid's width, and the window's own border columns). */
static void wide_grids_write_like_their_column_windows(void** state)
{
    (void)state;
    const int32_t m = 200, n = 9, first = 50, width = 100;
    drape_real* p = rumpled_positions(m, n, 7u);
    drape_real* window = (drape_real*)malloc(3u * (size_t)width * (size_t)n * sizeof(drape_real));
    assert_non_null(window);
    for (int32_t l = 0; l < n; ++l) {
        memcpy(&window[3u * (size_t)width * (size_t)l], &p[3u * ((size_t)first + (size_t)m * (size_t)l)],
               3u * (size_t)width * sizeof(drape_real));
    }
    for (int32_t diagonal = 0; diagonal < 3; ++diagonal) {
        drape_vertex_desc d = full_float_desc(DRAPE_VERTEX_PRESET_UNREAL);
        d.layout.uv.format = DRAPE_VERTEX_FORMAT_NONE;
        d.diagonal = diagonal;
        d.two_sided = 1;
        drape_vertex_grid whole = make_grid(p, m, n);
        drape_vertex_grid part = make_grid(window, width, n);
        drape_vertex_report report;
        unsigned char* whole_vertices = canary_buffer(2u * (size_t)m * (size_t)n * 48u);
        unsigned char* part_vertices = canary_buffer(2u * (size_t)width * (size_t)n * 48u);
        assert_int_equal(drape_vertex_write(&d, &whole, 0, n, whole_vertices, 2u * (size_t)m * (size_t)n * 48u,
                                            &report), DRAPE_OK);
        assert_true(report.fallback_frames > 0);
        assert_int_equal(drape_vertex_write(&d, &part, 1, n - 1, part_vertices,
                                            2u * (size_t)width * (size_t)n * 48u, &report), DRAPE_OK);
        for (int32_t l = 1; l < n - 1; ++l) {
            for (int32_t k = 1; k < width - 1; ++k) {
                size_t in_part = 2u * ((size_t)k + (size_t)width * (size_t)l) * 48u;
                size_t in_whole = 2u * ((size_t)(first + k) + (size_t)m * (size_t)l) * 48u;
                assert_memory_equal(part_vertices + in_part, whole_vertices + in_whole, 2u * 48u);
            }
        }
        free(part_vertices);
        free(whole_vertices);
    }
    free(window);
    free(p);
}

/* FNV-1a over bytes, continuing from hash. */
static uint64_t fnv1a(uint64_t hash, const unsigned char* bytes, size_t count)
{
    for (size_t i = 0; i < count; ++i) {
        hash = (hash ^ bytes[i]) * UINT64_C(0x100000001b3);
    }
    return hash;
}

/* The bytes and counts of whole-buffer writes of a 150 x 70 rumpled grid in three layouts, against
 * digests recorded from the adapter's earlier, node-by-node implementation (before it was
 * restructured for speed): the outputs must not change by a single byte. Only where double
 * arithmetic is IEEE binary64 (no x87 excess precision), since the digests are of exact bytes. */
static void wide_grids_keep_their_recorded_bytes(void** state)
{
    (void)state;
#if defined(FLT_EVAL_METHOD) && FLT_EVAL_METHOD == 0
    const int32_t m = 150, n = 70;
    drape_real* p = rumpled_positions(m, n, 11u);
    drape_real* colors = (drape_real*)malloc(4u * (size_t)m * (size_t)n * sizeof(drape_real));
    assert_non_null(colors);
    uint64_t random = 5u;
    for (size_t i = 0; i < 4u * (size_t)m * (size_t)n; ++i) {
        colors[i] = (drape_real)(0.6 * test_random(&random) + 0.5); /* some below 0, some above 1 */
    }
    drape_vertex_desc descs[3];
    descs[0] = full_float_desc(DRAPE_VERTEX_PRESET_UNITY);
    descs[0].two_sided = 1;
    descs[0].diagonal = DRAPE_VERTEX_DIAGONAL_ALTERNATE;
    descs[1] = drape_vertex_default_desc();
    descs[1].layout.stride = 40;
    set_attr(&descs[1].layout.position, DRAPE_VERTEX_FORMAT_FLOAT16, 0, 4);
    set_attr(&descs[1].layout.normal, DRAPE_VERTEX_FORMAT_SNORM8, 10, 4);
    set_attr(&descs[1].layout.tangent, DRAPE_VERTEX_FORMAT_SNORM16, 16, 4);
    set_attr(&descs[1].layout.uv, DRAPE_VERTEX_FORMAT_UNORM16, 26, 2);
    set_attr(&descs[1].layout.color, DRAPE_VERTEX_FORMAT_UNORM8, 32, 4);
    assert_int_equal(drape_vertex_get_preset(DRAPE_VERTEX_PRESET_UNREAL, &descs[1].convention), DRAPE_OK);
    descs[1].diagonal = DRAPE_VERTEX_DIAGONAL_BACKWARD;
    descs[2] = drape_vertex_default_desc();
    descs[2].layout.stride = 52;
    set_attr(&descs[2].layout.position, DRAPE_VERTEX_FORMAT_FLOAT32, 4, 3);
    set_attr(&descs[2].layout.normal, DRAPE_VERTEX_FORMAT_FLOAT16, 16, 3);
    set_attr(&descs[2].layout.tangent, DRAPE_VERTEX_FORMAT_FLOAT32, 24, 3);
    set_attr(&descs[2].layout.uv, DRAPE_VERTEX_FORMAT_FLOAT16, 36, 2);
    set_attr(&descs[2].layout.color, DRAPE_VERTEX_FORMAT_ARGB8_U32, 44, 0);
    assert_int_equal(drape_vertex_get_preset(DRAPE_VERTEX_PRESET_GODOT, &descs[2].convention), DRAPE_OK);
    descs[2].uv_scale[0] = -2;
    descs[2].uv_offset[1] = (drape_real)0.25;
    /* Recorded from the earlier implementation; print the new ones with -DDRAPE_PRINT_DIGESTS. */
    static const uint64_t recorded[3] = {UINT64_C(0x44a9c55a403dc917), UINT64_C(0x3b776f5b8c175dd2),
                                         UINT64_C(0xa1d1e72563081d52)};
    for (int c = 0; c < 3; ++c) {
        drape_vertex_grid grid = make_grid(p, m, n);
        if (c > 0) {
            grid.colors = colors;
            grid.color_count = 4u * (size_t)m * (size_t)n;
        }
        drape_vertex_sizes sizes;
        drape_vertex_report report;
        assert_int_equal(drape_vertex_query(&descs[c], m, n, &sizes, &report), DRAPE_OK);
        unsigned char* vertices = canary_buffer(sizes.vertex_bytes);
        assert_int_equal(drape_vertex_write(&descs[c], &grid, 0, n, vertices, sizes.vertex_bytes, &report), DRAPE_OK);
        uint32_t counts[3] = {report.nonfinite_replaced, report.clamped_values, report.fallback_frames};
        uint64_t digest = fnv1a(UINT64_C(0xcbf29ce484222325), vertices, sizes.vertex_bytes);
        digest = fnv1a(digest, (const unsigned char*)counts, sizeof counts);
        assert_true(counts[0] > 0 && counts[2] > 0);
#ifdef DRAPE_PRINT_DIGESTS
        printf("layout %d: digest 0x%016llx (nonfinite %u, clamped %u, fallbacks %u)\n", c,
               (unsigned long long)digest, counts[0], counts[1], counts[2]);
        (void)recorded;
#else
        assert_true(digest == recorded[c]);
#endif
        free(vertices);
    }
    free(colors);
    free(p);
#endif
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(half_round_trips_all_65536),
        cmocka_unit_test(float_to_half_rounds_to_nearest_even),
        cmocka_unit_test(bad_descs_are_refused_with_a_message),
        cmocka_unit_test(sixteen_bit_indices_stop_at_65536_vertices),
        cmocka_unit_test(irrlicht_s3dvertex_is_written_byte_exact),
        cmocka_unit_test(unity_streams_are_written_byte_exact),
        cmocka_unit_test(every_preset_faces_its_vertex_normals),
        cmocka_unit_test(presets_match_the_engines_documented_conventions),
        cmocka_unit_test(index_patterns_and_sixteen_bit_agree),
        cmocka_unit_test(non_finite_positions_never_reach_the_buffer),
        cmocka_unit_test(degenerate_surfaces_get_finite_unit_frames),
        cmocka_unit_test(row_ranges_write_only_their_rows),
        cmocka_unit_test(tracker_writes_moved_rows_and_nothing_when_still),
        cmocka_unit_test(a_stepped_surface_writes_like_its_positions),
        cmocka_unit_test(wide_grids_write_like_their_column_windows),
        cmocka_unit_test(wide_grids_keep_their_recorded_bytes),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
