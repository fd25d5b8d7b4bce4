/*
 * metrics.c - image quality metrics for the rsw benchmark (benchmark-only).
 *
 *   metrics [--ssim gauss|8x8] REF.png DEC.png
 *       one line: w= h= c= bd= psnr= psnr_y= ssim= maxerr= mse=
 *                 psnr_cb= psnr_cr= psnr_611=
 *         psnr    over all channels (alpha included), peak 2^bd-1
 *         psnr_y  on BT.601 luma Y = .299R+.587G+.114B (= psnr for gray)
 *         ssim    on luma, Gaussian 11x11 sigma 1.5 (default) or 8x8 windows
 *                 with step 4; K1 = 0.01, K2 = 0.03, L = peak
 *         maxerr  max absolute sample difference (all channels)
 *         psnr_cb, psnr_cr  on BT.601 full-range chroma (double precision,
 *                 alpha ignored, peak 2^bd-1):
 *                 Cb = -.168736R - .331264G + .5B, Cr = .5R - .418688G - .081312B
 *                 ("na" for gray / gray+alpha)
 *         psnr_611 (6 psnr_y + psnr_cb + psnr_cr) / 8, the video-coding
 *                 YCbCr 6:1:1 weighting (= psnr_y for gray), with psnr_cb
 *                 and psnr_cr capped at 6 bd + 12 dB (60 dB at 8 bits, the
 *                 libvmaf ceiling): an RGB image of gray content decoded
 *                 gray has no chroma error at all (psnr_cb = inf), and
 *                 then psnr_611 = .75 psnr_y + 15 at 8 bits (an affine map
 *                 of psnr_y: the same BD-rate as on psnr_y when both
 *                 codecs keep it gray); "inf" when psnr_y is
 *       The keys before psnr_cb keep their order (consumers match
 *       " maxerr=N " and the first fields by position).
 *   metrics --seam T REF.png DEC.png
 *       PSNR (all channels) over the 4-pixel strips along interior tile
 *       edges of a T x T tiling (2 pixels each side of every edge), and over
 *       the rest: psnr= psnr_seam= psnr_interior= seam_frac= maxerr_seam=
 *
 * Reads 8/16-bit gray, gray+alpha, RGB, RGBA PNG with libpng (PNM too).  When
 * DEC differs from REF in channels or bit depth it is converted to REF's
 * layout (RGB->gray by luma, dropped/added opaque alpha, rescaled samples)
 * and a note goes to stderr.  PSNR of identical images prints "inf".
 * Exit status: 0 ok, 2 bad input / size mismatch.
 */
#include <math.h>

#include "pngio.h"

static double peak_of(uint32_t bd) { return (double)((1u << bd) - 1u); }

static int conform(const bimg *ref, bimg *dec) {
    if (ref->w != dec->w || ref->h != dec->h) {
        fprintf(stderr, "metrics: size mismatch %ux%u vs %ux%u\n", ref->w, ref->h, dec->w, dec->h);
        return -1;
    }
    size_t np = (size_t)ref->w * ref->h;
    if (dec->bd != ref->bd) {
        fprintf(stderr, "metrics: note: decoded bit depth %u rescaled to %u\n", dec->bd, ref->bd);
        double s = peak_of(ref->bd) / peak_of(dec->bd);
        for (size_t i = 0; i < np * dec->c; i++) dec->px[i] = (uint16_t)floor(dec->px[i] * s + 0.5);
        dec->bd = ref->bd;
    }
    if (dec->c != ref->c) {
        fprintf(stderr, "metrics: note: decoded channels %u converted to %u\n", dec->c, ref->c);
        bimg t;
        if (bimg_alloc(&t, ref->w, ref->h, ref->c, ref->bd)) return -1;
        uint16_t opaque = (uint16_t)peak_of(ref->bd);
        for (size_t i = 0; i < np; i++) {
            const uint16_t *s = dec->px + i * dec->c;
            uint16_t *d = t.px + i * t.c;
            int sc = dec->c >= 3, sa = (dec->c == 2 || dec->c == 4);
            double g;
            if (sc) {
                if (s[0] == s[1] && s[1] == s[2]) g = s[0];
                else g = floor(0.299 * s[0] + 0.587 * s[1] + 0.114 * s[2] + 0.5);
            } else g = s[0];
            uint16_t a = sa ? s[dec->c - 1] : opaque;
            if (t.c <= 2) {
                d[0] = (uint16_t)g;
                if (t.c == 2) d[1] = a;
            } else {
                if (sc) { d[0] = s[0]; d[1] = s[1]; d[2] = s[2]; }
                else d[0] = d[1] = d[2] = s[0];
                if (t.c == 4) d[3] = a;
            }
        }
        bimg_free(dec);
        *dec = t;
    }
    return 0;
}

static void luma(const bimg *im, float *y) {
    size_t np = (size_t)im->w * im->h;
    for (size_t i = 0; i < np; i++) {
        const uint16_t *s = im->px + i * im->c;
        y[i] = im->c >= 3 ? (float)(0.299 * s[0] + 0.587 * s[1] + 0.114 * s[2]) : (float)s[0];
    }
}

static double psnr_of(double mse, double peak) {
    if (mse <= 0) return INFINITY;
    return 10.0 * log10(peak * peak / mse);
}

static void print_db(const char *k, double v) {
    if (isinf(v)) printf(" %s=inf", k);
    else printf(" %s=%.4f", k, v);
}

/* Separable filter of a w x h float plane with kernel k[n] ('valid' output
 * of size (w-n+1) x (h-n+1)). */
static void filt(const float *in, int w, int h, const double *k, int n, float *tmp, float *out) {
    int ow = w - n + 1, oh = h - n + 1;
    for (int y = 0; y < h; y++)
        for (int x = 0; x < ow; x++) {
            double s = 0;
            const float *p = in + (size_t)y * w + x;
            for (int i = 0; i < n; i++) s += k[i] * p[i];
            tmp[(size_t)y * ow + x] = (float)s;
        }
    for (int y = 0; y < oh; y++)
        for (int x = 0; x < ow; x++) {
            double s = 0;
            for (int i = 0; i < n; i++) s += k[i] * tmp[(size_t)(y + i) * ow + x];
            out[(size_t)y * ow + x] = (float)s;
        }
}

static double ssim_gauss(const float *a, const float *b, int w, int h, double L) {
    int n = 11;
    double k[11], ks = 0;
    if (w < n || h < n) n = (w < h ? w : h);
    for (int i = 0; i < n; i++) { double d = i - (n - 1) / 2.0; k[i] = exp(-d * d / (2 * 1.5 * 1.5)); ks += k[i]; }
    for (int i = 0; i < n; i++) k[i] /= ks;
    size_t np = (size_t)w * h;
    int ow = w - n + 1, oh = h - n + 1;
    size_t on = (size_t)ow * oh;
    float *aa = malloc(np * sizeof(float)), *bb = malloc(np * sizeof(float)), *ab = malloc(np * sizeof(float));
    float *tmp = malloc((size_t)ow * h * sizeof(float));
    float *m1 = malloc(on * sizeof(float)), *m2 = malloc(on * sizeof(float));
    float *s11 = malloc(on * sizeof(float)), *s22 = malloc(on * sizeof(float)), *s12 = malloc(on * sizeof(float));
    if (!aa || !bb || !ab || !tmp || !m1 || !m2 || !s11 || !s22 || !s12) { fprintf(stderr, "metrics: out of memory\n"); exit(2); }
    for (size_t i = 0; i < np; i++) { aa[i] = a[i] * a[i]; bb[i] = b[i] * b[i]; ab[i] = a[i] * b[i]; }
    filt(a, w, h, k, n, tmp, m1);
    filt(b, w, h, k, n, tmp, m2);
    filt(aa, w, h, k, n, tmp, s11);
    filt(bb, w, h, k, n, tmp, s22);
    filt(ab, w, h, k, n, tmp, s12);
    double C1 = (0.01 * L) * (0.01 * L), C2 = (0.03 * L) * (0.03 * L), sum = 0;
    for (size_t i = 0; i < on; i++) {
        double u1 = m1[i], u2 = m2[i];
        double v1 = s11[i] - u1 * u1, v2 = s22[i] - u2 * u2, c12 = s12[i] - u1 * u2;
        sum += ((2 * u1 * u2 + C1) * (2 * c12 + C2)) / ((u1 * u1 + u2 * u2 + C1) * (v1 + v2 + C2));
    }
    free(aa); free(bb); free(ab); free(tmp); free(m1); free(m2); free(s11); free(s22); free(s12);
    return sum / (double)on;
}

static double ssim_8x8(const float *a, const float *b, int w, int h, double L) {
    double C1 = (0.01 * L) * (0.01 * L), C2 = (0.03 * L) * (0.03 * L), sum = 0;
    long cnt = 0;
    int bw = w < 8 ? w : 8, bh = h < 8 ? h : 8;
    for (int y0 = 0; y0 + bh <= h; y0 += 4)
        for (int x0 = 0; x0 + bw <= w; x0 += 4) {
            double sa = 0, sb = 0, saa = 0, sbb = 0, sab = 0;
            for (int y = y0; y < y0 + bh; y++)
                for (int x = x0; x < x0 + bw; x++) {
                    double p = a[(size_t)y * w + x], q = b[(size_t)y * w + x];
                    sa += p; sb += q; saa += p * p; sbb += q * q; sab += p * q;
                }
            double n = bw * bh, u1 = sa / n, u2 = sb / n;
            double v1 = saa / n - u1 * u1, v2 = sbb / n - u2 * u2, c12 = sab / n - u1 * u2;
            sum += ((2 * u1 * u2 + C1) * (2 * c12 + C2)) / ((u1 * u1 + u2 * u2 + C1) * (v1 + v2 + C2));
            cnt++;
        }
    return cnt ? sum / cnt : 1.0;
}

/* v lies in the 4-sample strip [b-2, b+1] around an interior tile edge b = k*T. */
static int near_edge(uint32_t v, uint32_t T, uint32_t size) {
    uint32_t r = v % T;
    if (r <= 1 && v - r >= T) return 1;
    if (T >= 2 && r >= T - 2 && v - r + T < size) return 1;
    return 0;
}

static int usage(void) {
    fprintf(stderr, "usage: metrics [--ssim gauss|8x8] REF.png DEC.png\n"
                    "       metrics --seam TILE REF.png DEC.png\n");
    return 2;
}

int main(int argc, char **argv) {
    const char *mode = "gauss";
    long seam = 0;
    int i = 1;
    for (; i < argc && argv[i][0] == '-' && argv[i][1] == '-'; i++) {
        if (!strcmp(argv[i], "--ssim") && i + 1 < argc) mode = argv[++i];
        else if (!strcmp(argv[i], "--seam") && i + 1 < argc) seam = strtol(argv[++i], NULL, 10);
        else return usage();
    }
    if (argc - i != 2) return usage();
    bimg ref, dec;
    if (img_read(argv[i], &ref)) return 2;
    if (img_read(argv[i + 1], &dec)) return 2;
    if (conform(&ref, &dec)) return 2;
    size_t np = (size_t)ref.w * ref.h, ns = np * ref.c;
    double peak = peak_of(ref.bd);

    if (seam > 0) {
        double se_s = 0, se_i = 0, se_a = 0;
        size_t n_s = 0, n_i = 0;
        long me_s = 0;
        for (uint32_t y = 0; y < ref.h; y++) {
            int ey = near_edge(y, (uint32_t)seam, ref.h);
            for (uint32_t x = 0; x < ref.w; x++) {
                int ex = near_edge(x, (uint32_t)seam, ref.w);
                int on = ex || ey;
                for (uint32_t c = 0; c < ref.c; c++) {
                    size_t k = ((size_t)y * ref.w + x) * ref.c + c;
                    long d = (long)ref.px[k] - (long)dec.px[k];
                    double e = (double)d * d;
                    se_a += e;
                    if (on) { se_s += e; n_s++; if (labs(d) > me_s) me_s = labs(d); }
                    else { se_i += e; n_i++; }
                }
            }
        }
        printf("tile=%ld", seam);
        print_db("psnr", psnr_of(se_a / ns, peak));
        print_db("psnr_seam", n_s ? psnr_of(se_s / n_s, peak) : NAN);
        print_db("psnr_interior", n_i ? psnr_of(se_i / n_i, peak) : NAN);
        printf(" seam_frac=%.4f maxerr_seam=%ld\n", (double)n_s / ns, me_s);
        return 0;
    }

    double se = 0;
    long maxe = 0;
    for (size_t k = 0; k < ns; k++) {
        long d = (long)ref.px[k] - (long)dec.px[k];
        se += (double)d * d;
        if (labs(d) > maxe) maxe = labs(d);
    }
    float *ya = malloc(np * sizeof(float)), *yb = malloc(np * sizeof(float));
    if (!ya || !yb) { fprintf(stderr, "metrics: out of memory\n"); return 2; }
    luma(&ref, ya);
    luma(&dec, yb);
    double sey = 0;
    for (size_t k = 0; k < np; k++) { double d = (double)ya[k] - yb[k]; sey += d * d; }
    /* BT.601 full-range chroma of the RGB samples (offsets cancel) */
    double secb = 0, secr = 0;
    int colour = ref.c >= 3;
    if (colour)
        for (size_t i = 0; i < np; i++) {
            const uint16_t *a = ref.px + i * ref.c, *b = dec.px + i * ref.c;
            double dr = (double)a[0] - b[0], dg = (double)a[1] - b[1], db = (double)a[2] - b[2];
            /* = -.168736 dr - .331264 dg + .5 db and .5 dr - .418688 dg - .081312 db
             * (each row sums to 0), written so that dr = dg = db gives exactly 0 */
            double dcb = 0.5 * (db - dg) - 0.168736 * (dr - dg);
            double dcr = 0.5 * (dr - dg) - 0.081312 * (db - dg);
            secb += dcb * dcb;
            secr += dcr * dcr;
        }
    double ssim = !strcmp(mode, "8x8") ? ssim_8x8(ya, yb, (int)ref.w, (int)ref.h, peak)
                                       : ssim_gauss(ya, yb, (int)ref.w, (int)ref.h, peak);
    printf("w=%u h=%u c=%u bd=%u", ref.w, ref.h, ref.c, ref.bd);
    print_db("psnr", psnr_of(se / ns, peak));
    double py = psnr_of(sey / np, peak);
    print_db("psnr_y", py);
    printf(" ssim=%.6f maxerr=%ld mse=%.6g", ssim, maxe, se / ns);
    if (colour) {
        double pcb = psnr_of(secb / np, peak), pcr = psnr_of(secr / np, peak);
        print_db("psnr_cb", pcb);
        print_db("psnr_cr", pcr);
        double cap = 6.0 * ref.bd + 12.0; /* chroma ceiling in psnr_611 (libvmaf's) */
        print_db("psnr_611", (6 * py + fmin(pcb, cap) + fmin(pcr, cap)) / 8);
    } else {
        printf(" psnr_cb=na psnr_cr=na");
        print_db("psnr_611", py);
    }
    printf("\n");
    free(ya); free(yb);
    bimg_free(&ref); bimg_free(&dec);
    return 0;
}
