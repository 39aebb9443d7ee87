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

void drape_vx_encode(uint32_t format, const double* values, double sign, size_t count, unsigned char* out,
                     size_t stride, uint32_t* clamped)
{
    uint32_t over = 0;
    switch (format) {
    case DRAPE_VERTEX_FORMAT_FLOAT32:
        for (size_t i = 0; i < count; ++i) {
            float f = (float)clamp_counted(values[i] * sign, -(double)FLT_MAX, (double)FLT_MAX, &over);
            memcpy(out + i * stride, &f, sizeof f);
        }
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
    size_t size = format == DRAPE_VERTEX_FORMAT_FLOAT32 ? 4u
                  : (format == DRAPE_VERTEX_FORMAT_SNORM8 || format == DRAPE_VERTEX_FORMAT_UNORM8) ? 1u
                                                                                                   : 2u;
    for (size_t i = 0; i < count; ++i) {
        memcpy(out + i * stride, bytes, size);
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
