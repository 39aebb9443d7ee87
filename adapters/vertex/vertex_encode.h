/* drape vertex adapter: the attribute formats, one component stream at a time (private). */
#ifndef DRAPE_VERTEX_ENCODE_H
#define DRAPE_VERTEX_ENCODE_H

#include <stddef.h>
#include <stdint.h>

/// Writes count values (values[i] * sign, sign +1 or -1) in format (any DRAPE_VERTEX_FORMAT_* of one
/// component: FLOAT32, FLOAT16, SNORM8, SNORM16, UNORM8, UNORM16), value i at out + i * stride,
/// clamped to the format's range; adds the values that were out of range (or NaN) to *clamped.
void drape_vx_encode(uint32_t format, const double* values, double sign, size_t count, unsigned char* out,
                     size_t stride, uint32_t* clamped);
/// As drape_vx_encode() with every value equal to value.
void drape_vx_encode_constant(uint32_t format, double value, size_t count, unsigned char* out, size_t stride,
                              uint32_t* clamped);
/// Writes an attribute of count vertices, component c of vertex i (c < components, 2 to 4) in format
/// at out + i * stride + c * (its size): values[c][i] * signs[c], or constants[c] * signs[c] where
/// values[c] is NULL; clamped as drape_vx_encode() does.
void drape_vx_encode_attribute(uint32_t format, const double* const values[4], const double signs[4],
                               const double constants[4], uint32_t components, size_t count, unsigned char* out,
                               size_t stride, uint32_t* clamped);
/// Writes count ARGB8_U32 colours from the channel streams rgba[0..3], colour i at out + i * stride.
void drape_vx_encode_argb(const double* const rgba[4], size_t count, unsigned char* out, size_t stride,
                          uint32_t* clamped);

#endif
