/* drape vertex adapter: the attribute formats, one attribute of many vertices at a time (private). */
#ifndef DRAPE_VERTEX_ENCODE_H
#define DRAPE_VERTEX_ENCODE_H

#include <stddef.h>
#include <stdint.h>

/// One component of many vertices: value i = (factor values[i] + bias) sign, in that order of
/// operations, or constant sign where values is NULL. (bias -0.0 with factor 1 leaves values as they are.)
typedef struct vertex_stream {
    const double* values;
    double factor;
    double bias;
    double sign;
    double constant;
} vertex_stream;

/// Writes an attribute of count vertices: component c (c < components, 2 to 4) of vertex i, from
/// streams[c], in format (FLOAT32, FLOAT16, SNORM8, SNORM16, UNORM8 or UNORM16) at
/// out + i * stride + c * (the format's size), clamped to the format's range; adds the values that
/// were out of range (or NaN) to *clamped.
void drape_vx_encode_attribute(uint32_t format, const vertex_stream streams[4], uint32_t components, size_t count,
                               unsigned char* out, size_t stride, uint32_t* clamped);
/// Writes count ARGB8_U32 colours from the channel streams rgba[0..3], colour i at out + i * stride.
void drape_vx_encode_argb(const double* const rgba[4], size_t count, unsigned char* out, size_t stride,
                          uint32_t* clamped);

#endif
