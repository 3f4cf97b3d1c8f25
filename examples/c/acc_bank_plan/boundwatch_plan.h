/* The verified bank of interval observers of acc_bank.toml (Adaptive cruise control (paper §5.2)) as constants: written by
 * `boundwatch export --format c`. 7 members: the nominal observer, then one per fault hypothesis
 * (arrays equal in value are written once, named by the first member that has them).
 * Constants: 34796 bytes; state: 16520 bytes (boundwatch_bank_buffers), on a 64-bit target.
 * Link with boundwatch_plan.c and libboundwatch_plan_c.a (include/bw_plan.h). Use:
 *   static boundwatch_bank_buffers b;  boundwatch_bank_start(&b);
 * then bw_bank_step(&boundwatch_bank, &b.state, y, BOUNDWATCH_BANK_OUTPUTS, u or NULL,
 * BOUNDWATCH_BANK_INPUTS, verdicts, alerts, BOUNDWATCH_BANK_CONSTRAINTS, &record) once per sample. */
#ifndef BOUNDWATCH_BANK_EXPORT_H
#define BOUNDWATCH_BANK_EXPORT_H

#include "bw_plan.h"

/* the dimensions and the state's buffer sizes */
#define BOUNDWATCH_BANK_STATES 6
#define BOUNDWATCH_BANK_OUTPUTS 6
#define BOUNDWATCH_BANK_INPUTS 2
#define BOUNDWATCH_BANK_CONSTRAINTS 2
#define BOUNDWATCH_BANK_UNITS 6
#define BOUNDWATCH_BANK_HYPOTHESES 7
#define BOUNDWATCH_BANK_WORK 1972
#define BOUNDWATCH_BANK_PAIRS 20
#define BOUNDWATCH_BANK_FLAGS 106
#define BOUNDWATCH_BANK_COUNTS 20
/* the memory: the constants (names excluded) and sizeof(boundwatch_bank_buffers), on a 64-bit target */
#define BOUNDWATCH_BANK_CONSTANT_BYTES 34796
#define BOUNDWATCH_BANK_STATE_BYTES 16520

#ifdef __cplusplus
extern "C" {
#endif

/* the bank (every constant the step reads) */
extern const bw_bank boundwatch_bank;
/* the constraints' names, in the order of the verdicts; the outputs'; the units', in the order of
   the record's faults, suspects and exclusions */
extern const char *const boundwatch_bank_constraint_names[BOUNDWATCH_BANK_CONSTRAINTS];
extern const char *const boundwatch_bank_output_names[BOUNDWATCH_BANK_OUTPUTS];
extern const char *const boundwatch_bank_unit_names[BOUNDWATCH_BANK_UNITS];

/* a state and its buffers, of fixed size (a static or a local) */
typedef struct boundwatch_bank_buffers {
    bw_bank_state state;
    double work[BOUNDWATCH_BANK_WORK];
    double pairs[BOUNDWATCH_BANK_PAIRS][2];
    bool flags[BOUNDWATCH_BANK_FLAGS];
    uint32_t counts[BOUNDWATCH_BANK_COUNTS];
} boundwatch_bank_buffers;

/* the state at t = 0 in `b` (checks the bank once) */
static inline bw_plan_status boundwatch_bank_start(boundwatch_bank_buffers *b) {
    return bw_bank_init(&boundwatch_bank, &b->state, b->work, BOUNDWATCH_BANK_WORK, &b->pairs[0][0],
                        BOUNDWATCH_BANK_PAIRS, b->flags, BOUNDWATCH_BANK_FLAGS, b->counts, BOUNDWATCH_BANK_COUNTS);
}

#ifdef __cplusplus
}
static_assert(sizeof(boundwatch_bank_buffers) == BOUNDWATCH_BANK_STATE_BYTES || sizeof(void *) != 8,
              "the state's size");
#else
_Static_assert(sizeof(boundwatch_bank_buffers) == BOUNDWATCH_BANK_STATE_BYTES || sizeof(void *) != 8,
               "the state's size");
#endif

#endif
