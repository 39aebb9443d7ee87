/* drape vertex adapter: the attribute formats. Each call writes one attribute of many vertices,
 * in blocks, component stream by component stream, so that the format is chosen once per block and
 * not once per value, and the arithmetic runs in loops that vectorise. */
#include "vertex_encode.h"

#include "drape/drape_vertex.h"
#include "vertex_half.h"
#include "vertex_simd.h"

#include <float.h>
#include <string.h>

#define HALF_MAX 65504.0
/* Slack for values that are in range but for rounding (components of a unit vector). */
#define RANGE_SLACK 1e-9
#define BLOCK 64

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

/* Values [begin, begin + block) of a stream. */
static void stream_values(const vertex_stream* stream, size_t begin, size_t block, double* restrict out)
{
    if (stream->values == NULL) {
        double value = stream->constant * stream->sign;
        for (size_t i = 0; i < block; ++i) {
            out[i] = value;
        }
        return;
    }
    const double* restrict in = stream->values + begin;
    double factor = stream->factor, bias = stream->bias, sign = stream->sign;
    for (size_t i = 0; i < block; ++i) {
        out[i] = (factor * in[i] + bias) * sign;
    }
}

/* FLOAT32: values [begin, begin + block) of a stream converted in one loop. A float below FLT_MAX in
 * magnitude comes from a double below it, which clamping leaves alone and does not count, so such a
 * block is kept as converted; a block that reaches FLT_MAX (or holds a NaN) is converted again value
 * by value with the clamp. */
static void convert_float32(const vertex_stream* stream, size_t begin, size_t block, float* restrict out,
                            uint32_t* clamped)
{
    /* (bits & 0x7fffffff) >= 0x7f7fffff (FLT_MAX) sets bit 31 of the sum. */
    uint32_t reach = 0;
    if (stream->values == NULL) {
        float converted = (float)(stream->constant * stream->sign);
        uint32_t bits;
        memcpy(&bits, &converted, sizeof bits);
        reach = (bits & 0x7fffffffu) + 0x00800001u;
        for (size_t i = 0; i < block; ++i) {
            out[i] = converted;
        }
    } else {
        const double* restrict in = stream->values + begin;
        double factor = stream->factor, bias = stream->bias, sign = stream->sign;
        VERTEX_SIMD("omp simd reduction(| : reach)")
        for (size_t i = 0; i < block; ++i) {
            float converted = (float)((factor * in[i] + bias) * sign);
            uint32_t bits;
            memcpy(&bits, &converted, sizeof bits);
            reach |= (bits & 0x7fffffffu) + 0x00800001u;
            out[i] = converted;
        }
    }
    if ((reach & 0x80000000u) != 0u) {
        double values[BLOCK];
        stream_values(stream, begin, block, values);
        for (size_t i = 0; i < block; ++i) {
            out[i] = (float)clamp_counted(values[i], -(double)FLT_MAX, (double)FLT_MAX, clamped);
        }
    }
}

/* A FLOAT32 attribute: its components converted stream by stream, then each vertex's written with
 * one store of its components together rather than one store per component. */
static void encode_float32(const vertex_stream streams[4], uint32_t components, size_t count, unsigned char* out,
                           size_t stride, uint32_t* clamped)
{
    float converted[4][BLOCK];
    for (size_t begin = 0; begin < count; begin += BLOCK) {
        size_t block = count - begin < BLOCK ? count - begin : BLOCK;
        for (uint32_t c = 0; c < components; ++c) {
            convert_float32(&streams[c], begin, block, converted[c], clamped);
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

/* One component of count vertices (count <= BLOCK) in a format other than FLOAT32. The count is
 * kept in a local: through the pointer, every byte stored could change it, as far as the compiler
 * knows, which keeps the loops scalar. */
static void encode_other(uint32_t format, const double* values, size_t count, unsigned char* out, size_t stride,
                         uint32_t* clamped)
{
    uint32_t over = 0;
    switch (format) {
    case DRAPE_VERTEX_FORMAT_FLOAT16:
        for (size_t i = 0; i < count; ++i) {
            uint16_t h = drape_vx_half_from_double(clamp_counted(values[i], -HALF_MAX, HALF_MAX, &over));
            memcpy(out + i * stride, &h, sizeof h);
        }
        break;
    case DRAPE_VERTEX_FORMAT_SNORM8:
        for (size_t i = 0; i < count; ++i) {
            int8_t q = (int8_t)round_to_int(127.0 * clamp_counted(values[i], -1.0, 1.0, &over));
            memcpy(out + i * stride, &q, sizeof q);
        }
        break;
    case DRAPE_VERTEX_FORMAT_SNORM16:
        for (size_t i = 0; i < count; ++i) {
            int16_t q = (int16_t)round_to_int(32767.0 * clamp_counted(values[i], -1.0, 1.0, &over));
            memcpy(out + i * stride, &q, sizeof q);
        }
        break;
    case DRAPE_VERTEX_FORMAT_UNORM8:
        for (size_t i = 0; i < count; ++i) {
            uint8_t q = (uint8_t)round_to_int(255.0 * clamp_counted(values[i], 0.0, 1.0, &over));
            memcpy(out + i * stride, &q, sizeof q);
        }
        break;
    case DRAPE_VERTEX_FORMAT_UNORM16:
        for (size_t i = 0; i < count; ++i) {
            uint16_t q = (uint16_t)round_to_int(65535.0 * clamp_counted(values[i], 0.0, 1.0, &over));
            memcpy(out + i * stride, &q, sizeof q);
        }
        break;
    default:
        break;
    }
    *clamped += over;
}

void drape_vx_encode_attribute(uint32_t format, const vertex_stream streams[4], uint32_t components, size_t count,
                               unsigned char* out, size_t stride, uint32_t* clamped)
{
    uint32_t over = 0;
    if (format == DRAPE_VERTEX_FORMAT_FLOAT32) {
        encode_float32(streams, components, count, out, stride, &over);
    } else {
        size_t size = (format == DRAPE_VERTEX_FORMAT_SNORM8 || format == DRAPE_VERTEX_FORMAT_UNORM8) ? 1u : 2u;
        double values[BLOCK];
        for (size_t begin = 0; begin < count; begin += BLOCK) {
            size_t block = count - begin < BLOCK ? count - begin : BLOCK;
            for (uint32_t c = 0; c < components; ++c) {
                unsigned char* at = out + begin * stride + c * size;
                if (streams[c].values == NULL) {
                    /* A constant: encoded once, its bytes copied (and its clamp counted) per vertex. */
                    unsigned char bytes[2];
                    uint32_t once = 0;
                    double value = streams[c].constant * streams[c].sign;
                    encode_other(format, &value, 1u, bytes, 0u, &once);
                    for (size_t i = 0; i < block; ++i) {
                        memcpy(at + i * stride, bytes, size);
                    }
                    over += once * (uint32_t)block;
                    continue;
                }
                stream_values(&streams[c], begin, block, values);
                encode_other(format, values, block, at, stride, &over);
            }
        }
    }
    *clamped += over;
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
