/* drape vertex adapter: the attribute formats. Each call writes one component of many vertices,
 * so that the format is chosen once per stream and not once per value. */
#include "vertex_encode.h"

#include "drape/drape_vertex.h"
#include "vertex_half.h"

#include <float.h>
#include <string.h>

#define HALF_MAX 65504.0
/* Slack for values that are in range but for rounding (components of a unit vector). */
#define RANGE_SLACK 1e-9
#define FLOAT32_BLOCK 64

/* value clamped to [lowest, highest], NaN to 0; *clamped counts NaN and values out of range by more
 * than the slack. Free of branches, so that the loops around it vectorise. */
static inline double clamp_counted(double value, double lowest, double highest, uint32_t* clamped)
{
    int out_of_range = (value != value) | (value < lowest - RANGE_SLACK) | (value > highest + RANGE_SLACK);
    *clamped += (uint32_t)out_of_range;
    double inside = value < lowest ? lowest : value;
    inside = inside > highest ? highest : inside;
    return value != value ? 0.0 : inside;
}

/* Rounds half away from zero; |value| is small (at most 65535.5) where this is used. */
static inline int32_t round_to_int(double value)
{
    return value >= 0.0 ? (int32_t)(value + 0.5) : -(int32_t)(-value + 0.5);
}

/* FLOAT32 in blocks: the conversions first, in a loop that vectorises. A float below FLT_MAX in
 * magnitude comes from a double below it, which clamping leaves alone and does not count, so such
 * a block is stored as converted; a block that reaches FLT_MAX (or holds a NaN) is converted again
 * value by value with the clamp. values NULL stands for `constant` at every vertex. */
static void convert_float32(const double* values, double constant, double sign, size_t block, float* restrict out,
                            uint32_t* clamped)
{
    if (values != NULL) {
        for (size_t i = 0; i < block; ++i) {
            out[i] = (float)(values[i] * sign);
        }
    } else {
        float converted = (float)(constant * sign);
        for (size_t i = 0; i < block; ++i) {
            out[i] = converted;
        }
    }
    /* (bits & 0x7fffffff) >= 0x7f7fffff (FLT_MAX) sets bit 31 of the sum. */
    uint32_t reach = 0;
    for (size_t i = 0; i < block; ++i) {
        uint32_t bits;
        memcpy(&bits, &out[i], sizeof bits);
        reach |= (bits & 0x7fffffffu) + 0x00800001u;
    }
    if ((reach & 0x80000000u) != 0u) {
        for (size_t i = 0; i < block; ++i) {
            double value = values != NULL ? values[i] : constant;
            out[i] = (float)clamp_counted(value * sign, -(double)FLT_MAX, (double)FLT_MAX, clamped);
        }
    }
}

/* A FLOAT32 attribute: its components converted stream by stream, then each vertex's written with
 * one store of its components together rather than one store per component. */
static void encode_float32_attribute(const double* const values[4], const double signs[4], const double constants[4],
                                     uint32_t components, size_t count, unsigned char* out, size_t stride,
                                     uint32_t* clamped)
{
    float converted[4][FLOAT32_BLOCK];
    for (size_t begin = 0; begin < count; begin += FLOAT32_BLOCK) {
        size_t block = count - begin < FLOAT32_BLOCK ? count - begin : FLOAT32_BLOCK;
        for (uint32_t c = 0; c < components; ++c) {
            convert_float32(values[c] != NULL ? values[c] + begin : NULL, constants[c], signs[c], block,
                            converted[c], clamped);
        }
        unsigned char* at = out + begin * stride;
        if (components == 2u) {
            for (size_t i = 0; i < block; ++i) {
                float vertex[2] = {converted[0][i], converted[1][i]};
                memcpy(at + i * stride, vertex, sizeof vertex);
            }
        } else if (components == 3u) {
            for (size_t i = 0; i < block; ++i) {
                float vertex[3] = {converted[0][i], converted[1][i], converted[2][i]};
                memcpy(at + i * stride, vertex, sizeof vertex);
            }
        } else {
            for (size_t i = 0; i < block; ++i) {
                float vertex[4] = {converted[0][i], converted[1][i], converted[2][i], converted[3][i]};
                memcpy(at + i * stride, vertex, sizeof vertex);
            }
        }
    }
}

static void encode_float32(const double* values, double sign, size_t count, unsigned char* out, size_t stride,
                           uint32_t* clamped)
{
    float converted[FLOAT32_BLOCK];
    for (size_t begin = 0; begin < count; begin += FLOAT32_BLOCK) {
        size_t block = count - begin < FLOAT32_BLOCK ? count - begin : FLOAT32_BLOCK;
        convert_float32(values + begin, 0.0, sign, block, converted, clamped);
        unsigned char* at = out + begin * stride;
        for (size_t i = 0; i < block; ++i) {
            memcpy(at + i * stride, &converted[i], sizeof converted[i]);
        }
    }
}

void drape_vx_encode(uint32_t format, const double* values, double sign, size_t count, unsigned char* out,
                     size_t stride, uint32_t* clamped)
{
    uint32_t over = 0;
    switch (format) {
    case DRAPE_VERTEX_FORMAT_FLOAT32:
        encode_float32(values, sign, count, out, stride, &over);
        break;
    case DRAPE_VERTEX_FORMAT_FLOAT16:
        for (size_t i = 0; i < count; ++i) {
            uint16_t h = drape_vx_half_from_double(clamp_counted(values[i] * sign, -HALF_MAX, HALF_MAX, &over));
            memcpy(out + i * stride, &h, sizeof h);
        }
        break;
    case DRAPE_VERTEX_FORMAT_SNORM8:
        for (size_t i = 0; i < count; ++i) {
            int8_t q = (int8_t)round_to_int(127.0 * clamp_counted(values[i] * sign, -1.0, 1.0, &over));
            memcpy(out + i * stride, &q, sizeof q);
        }
        break;
    case DRAPE_VERTEX_FORMAT_SNORM16:
        for (size_t i = 0; i < count; ++i) {
            int16_t q = (int16_t)round_to_int(32767.0 * clamp_counted(values[i] * sign, -1.0, 1.0, &over));
            memcpy(out + i * stride, &q, sizeof q);
        }
        break;
    case DRAPE_VERTEX_FORMAT_UNORM8:
        for (size_t i = 0; i < count; ++i) {
            uint8_t q = (uint8_t)round_to_int(255.0 * clamp_counted(values[i] * sign, 0.0, 1.0, &over));
            memcpy(out + i * stride, &q, sizeof q);
        }
        break;
    case DRAPE_VERTEX_FORMAT_UNORM16:
        for (size_t i = 0; i < count; ++i) {
            uint16_t q = (uint16_t)round_to_int(65535.0 * clamp_counted(values[i] * sign, 0.0, 1.0, &over));
            memcpy(out + i * stride, &q, sizeof q);
        }
        break;
    default:
        break;
    }
    *clamped += over;
}

void drape_vx_encode_constant(uint32_t format, double value, size_t count, unsigned char* out, size_t stride,
                              uint32_t* clamped)
{
    unsigned char bytes[4];
    uint32_t over = 0;
    drape_vx_encode(format, &value, 1.0, 1u, bytes, 0u, &over);
    /* One loop per size, so that each copy is a plain store. */
    if (format == DRAPE_VERTEX_FORMAT_FLOAT32) {
        for (size_t i = 0; i < count; ++i) {
            memcpy(out + i * stride, bytes, 4u);
        }
    } else if (format == DRAPE_VERTEX_FORMAT_SNORM8 || format == DRAPE_VERTEX_FORMAT_UNORM8) {
        for (size_t i = 0; i < count; ++i) {
            out[i * stride] = bytes[0];
        }
    } else {
        for (size_t i = 0; i < count; ++i) {
            memcpy(out + i * stride, bytes, 2u);
        }
    }
    *clamped += over * (uint32_t)count;
}

void drape_vx_encode_argb(const double* const rgba[4], size_t count, unsigned char* out, size_t stride,
                          uint32_t* clamped)
{
    uint32_t over = 0;
    for (size_t i = 0; i < count; ++i) {
        uint32_t channel[4];
        for (int c = 0; c < 4; ++c) {
            channel[c] = (uint32_t)round_to_int(255.0 * clamp_counted(rgba[c][i], 0.0, 1.0, &over));
        }
        uint32_t packed = (channel[3] << 24) | (channel[0] << 16) | (channel[1] << 8) | channel[2];
        memcpy(out + i * stride, &packed, sizeof packed);
    }
    *clamped += over;
}

void drape_vx_encode_attribute(uint32_t format, const double* const values[4], const double signs[4],
                               const double constants[4], uint32_t components, size_t count, unsigned char* out,
                               size_t stride, uint32_t* clamped)
{
    uint32_t over = 0;
    if (format == DRAPE_VERTEX_FORMAT_FLOAT32 && components >= 2u && components <= 4u) {
        encode_float32_attribute(values, signs, constants, components, count, out, stride, &over);
        *clamped += over;
        return;
    }
    size_t size = format == DRAPE_VERTEX_FORMAT_FLOAT32 ? 4u
                  : (format == DRAPE_VERTEX_FORMAT_SNORM8 || format == DRAPE_VERTEX_FORMAT_UNORM8) ? 1u
                                                                                                   : 2u;
    for (uint32_t c = 0; c < components; ++c) {
        if (values[c] != NULL) {
            drape_vx_encode(format, values[c], signs[c], count, out + c * size, stride, &over);
        } else {
            drape_vx_encode_constant(format, constants[c] * signs[c], count, out + c * size, stride, &over);
        }
    }
    *clamped += over;
}
