/* shearcast — float RGB images. */
#ifndef SHEARCAST_IMAGE_H
#define SHEARCAST_IMAGE_H

#include <stdint.h>
#include "error.h"

#ifdef __cplusplus
extern "C" {
#endif

/* width*height pixels of 3 floats (R,G,B), row 0 at the top.  Values are
 * nominally in [0,1]; they are clamped only when converted to 8 bits. */
typedef struct sc_image {
    int width, height;
    float *px;             /* owned: 3*width*height floats */
} sc_image;

#define SC_MAX_IMAGE 16384

/* Creates a zeroed image (1..SC_MAX_IMAGE per side).  *out owned by the
 * caller. */
int sc_image_create(sc_context *ctx, int width, int height, sc_image **out);
void sc_image_destroy(sc_image **img);

/* The contract's 8-bit value: round(255*clamp(x,0,1)), halves up. */
uint8_t sc_to_u8(float x);

/* Writes 3*width*height bytes (RGB) into out. */
void sc_image_to_rgb8(const sc_image *img, uint8_t *out);

/* Peak signal-to-noise ratio in dB between the 8-bit versions of two
 * images of equal size (all channels); INFINITY when identical.  Also
 * returns, when the pointers are non-NULL, the fraction of channel values
 * that differ by more than `levels` 8-bit levels, and the largest
 * difference. */
double sc_image_psnr(const sc_image *a, const sc_image *b, int levels,
                     double *frac_over, int *max_diff);

#ifdef __cplusplus
}
#endif
#endif
