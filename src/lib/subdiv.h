/* subdiv.h - reverse subdivision of one line for the 1-D signal and curve
 * path, with every rule of the first paper (Samavati & Bartels, sections
 * 9-10), open or closed, in integer arithmetic.
 *
 * A line of fine length m is split into n coarse values C (the
 * least-squares solution of P C = x) and e = m - n details E (Q E = x - P C);
 * synthesis x = P C + Q E is normative.  P and Q are stored as integer
 * weights over one denominator `den` per rule:
 *
 *   rule      closed  m (fine)   n (coarse)  den  columns of den*P, den*Q
 *   cubic     no      2n - 3     (m+3)/2     48   eq. 18 / 25 (transform.c)
 *   cubic     yes     2n         m/2         8    [1 4 6 4 1] at 2j-4, [1 -4 6 -4 1] at 2k-3 (eq. 46-47)
 *   chaikin   no      2n         m/2         3    eq. 34 / 36
 *   chaikin   yes     2n         m/2         3    [1 2 2 1] at 2j-2, [1 -2 2 -1] at 2k-2 (eq. 42)
 *   faber     no      2n - 1     (m+1)/2     2    eq. 38 / 40
 *   faber     yes     2n         m/2         2    [1 2 1] at 2j-1, [1 -2 1] at 2k
 *   dlg       yes     2n         m/2         80   5 x eq. 41 at 2j-5, 4/5 x eq. 45 at 2k-4
 *
 * Closed rules wrap row indices modulo m.  Q is scaled so that
 * ||Q||_inf = 1 (DLG's eq. 45 has 5/4: its columns are taken times 4/5).
 * A length that does not have the rule's parity repeats its last sample
 * first (sd_fit_len) and drops it after synthesis.
 *
 * Values are int64 with SD_FRAC fractional bits.  Analysis (encoder only)
 * solves the normal equations in double precision with an envelope
 * ("skyline") LDL^T: banded for open rules, banded plus full last rows for
 * closed ones (the extra full columns of the factor in eq. 44).
 *
 * Orthonormal coordinates (normative, spec 17.4): the details may be coded
 * as e'' = L_Q^T E, with Q^T Q = L_Q D_Q L_Q^T factored in SD_FB fixed
 * point by exact integer arithmetic on the same envelope.  The change is an
 * integer lifting: sd_from_ortho undoes sd_to_ortho bit for bit. */
#ifndef SRSW_SUBDIV_H
#define SRSW_SUBDIV_H

#include <stddef.h>
#include <stdint.h>
#include "common.h"

#define SD_FRAC 8
#define SD_MAX_W 4            /* nonzeros per row of P and of Q at most */
/* Decoder clamp of every transform value: keeps sums of corrupt data
 * within int64 (8 terms of weight <= 80 times 2^50 < 2^60). */
#define SD_VMAX ((int64_t)1 << 50)
#define SD_FB 20              /* fractional bits of the integer factor */
/* Values entering and leaving the coordinate change are clamped to
 * +-SD_OVMAX (files with orthonormal coordinates have depths <= 24, whose
 * details stay below 2^34): a column of L has at most 2 SD_MAX_W + 2
 * entries below 2^(SD_FB+1), so its sums stay below 2^62. */
#define SD_OVMAX ((int64_t)1 << 36)
#define SD_ORTHO_MAX_DEPTH 24

enum { SD_CUBIC = 1, SD_CHAIKIN = 2, SD_FABER = 3, SD_DLG = 4, SD_RULE_MAX = 4 };

/* Is (rule, closed) one of the table's? */
int sd_rule_valid(int rule, int closed);
/* Shortest length that splits; a shorter line is left as it is. */
uint32_t sd_min_len(int rule, int closed);
/* The length a line of m samples is split at (m, or m + 1 when the rule
 * needs the other parity). */
uint32_t sd_fit_len(int rule, int closed, uint32_t m);
/* Coarse length after one split of a line of m samples (m if it does not
 * split), and the number of details (0 if it does not split). */
uint32_t sd_coarse_len(int rule, int closed, uint32_t m);
uint32_t sd_detail_len(int rule, int closed, uint32_t m);
/* Coarse length after `levels` splits. */
uint32_t sd_axis_len(int rule, int closed, uint32_t m, uint32_t levels);

typedef struct sd_row {
    uint8_t np, nq;
    int32_t pc[SD_MAX_W], pw[SD_MAX_W];  /* columns and weights of den*P */
    int32_t qc[SD_MAX_W], qw[SD_MAX_W];  /* of den*Q */
} sd_row;

/* Envelope LDL^T of an n x n SPD matrix: row i holds the factor's
 * entries in columns first[i] .. i-1 at l[off[i] ..] (double, encoder's
 * analysis) and at li[off[i] ..] (integer, SD_FB fractional bits: the
 * coordinate change). */
typedef struct sd_ldl {
    uint32_t n;
    uint32_t *first;
    size_t *off;
    double *l, *d;
    int64_t *li;
} sd_ldl;

typedef struct sd_line {
    int rule, closed;
    uint32_t m, n, e;    /* fine (fitted) length, coarse, details */
    int32_t den;
    sd_row *rows;        /* m rows */
    sd_ldl fp, fq;       /* factors of P^T P and Q^T Q (li always, l and d with factors) */
} sd_line;

/* Tables, the integer factors and (with factors) the double
 * normal-equation factors for a fitted length m >= sd_min_len.
 * SRSW_EINVAL for a bad length or rule. */
int sd_line_build(sd_line *t, int rule, int closed, uint32_t m, int factors, srsw_mem *mem);
void sd_line_free(sd_line *t, srsw_mem *mem);

/* Synthesis (normative), stride 1: x[i] = floor((sum den*P[i][j] c[j] +
 * sum den*Q[i][k] e[k] + den/2) / den), clamped to +-SD_VMAX.  e may be
 * NULL (all details zero). */
void sd_synth(const sd_line *t, const int64_t *c, const int64_t *e, int64_t *x);
/* Analysis (encoder): C rounds the LS solution of P C = x, E that of
 * Q E = x - P C with the rounded C.  work: m + n + e doubles. */
void sd_analyze(const sd_line *t, const int64_t *x, int64_t *c, int64_t *e, double *work);
/* Coordinate change of f->n values with an integer factor (t->fq: the
 * details; t->fp: an image band's coarse direction): to_ortho (encoder)
 * replaces v by L^T v, every sum rounded; from_ortho (normative) undoes it
 * from the last entry to the first.  acc: f->n int64 values. */
void sd_to_ortho(const sd_ldl *f, int64_t *v, int64_t *acc);
void sd_from_ortho(const sd_ldl *f, int64_t *v, int64_t *acc);

/* Lines by (rule, closed, fitted length), with the analysis factors when
 * `factors`; owned by one encoder or decoder worker. */
typedef struct sd_cache { srsw_mem *mem; int factors; uint32_t count; sd_line *line[64]; } sd_cache;
void sd_cache_init(sd_cache *c, srsw_mem *mem, int factors);
void sd_cache_free(sd_cache *c);
/* The line, or NULL when out of memory or m is not a fitted length. */
const sd_line *sd_cache_get(sd_cache *c, int rule, int closed, uint32_t m);

#endif
