/* colour.h - reversible YCoCg-R colour transform on integer samples. */
#ifndef SRSW_COLOUR_H
#define SRSW_COLOUR_H
#include <stdint.h>

static inline void ycocg_forward(int32_t r, int32_t g, int32_t b, int32_t *y, int32_t *co, int32_t *cg) {
    *co = r - b;
    int32_t t = b + (*co >> 1);
    *cg = g - t;
    *y = t + (*cg >> 1);
}

static inline void ycocg_inverse(int32_t y, int32_t co, int32_t cg, int32_t *r, int32_t *g, int32_t *b) {
    int32_t t = y - (cg >> 1);
    *g = cg + t;
    *b = t - (co >> 1);
    *r = *b + co;
}
#endif
