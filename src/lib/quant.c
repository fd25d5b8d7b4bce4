/* quant.c - step codes (encoder side). */
#include <math.h>
#include "quant.h"

uint16_t q_step_code(double step) {
    if (!(step > 1.0)) step = 1.0;
    for (unsigned ex = 0; ex <= Q_MAX_EXP; ex++) {
        double base = ldexp(2048.0, (int)ex) / 2048.0; /* step for mantissa 0 */
        if (step < base * 2.0 || ex == Q_MAX_EXP) {
            double man = ceil((step / base - 1.0) * 2048.0);
            if (man < 0) man = 0;
            if (man > 2047) {
                if (ex == Q_MAX_EXP) man = 2047;
                else { ex++; man = 0; }
            }
            return (uint16_t)((ex << 11) | (unsigned)man);
        }
    }
    return (uint16_t)((Q_MAX_EXP << 11) | 2047);
}
