/* The verified monitor of acc_nominal.toml (Adaptive cruise control (paper §5.2)) as constants: written by `boundwatch export --format c`.
 * Constants: 12176 bytes; state: 2288 bytes (boundwatch_plan_buffers), on a 64-bit target.
 * Link with boundwatch_plan.c and libboundwatch_plan_c.a (include/bw_plan.h). Use:
 *   static boundwatch_plan_buffers b;  boundwatch_plan_start(&b);
 * then bw_plan_step(&boundwatch_plan, &b.state, y, BOUNDWATCH_PLAN_OUTPUTS, u or NULL,
 * BOUNDWATCH_PLAN_INPUTS, verdicts, alerts, BOUNDWATCH_PLAN_CONSTRAINTS, &record) once per sample. */
#ifndef BOUNDWATCH_PLAN_EXPORT_H
#define BOUNDWATCH_PLAN_EXPORT_H

#include "bw_plan.h"

/* the dimensions and the state's buffer sizes */
#define BOUNDWATCH_PLAN_STATES 6
#define BOUNDWATCH_PLAN_OUTPUTS 6
#define BOUNDWATCH_PLAN_INPUTS 2
#define BOUNDWATCH_PLAN_CONSTRAINTS 2
#define BOUNDWATCH_PLAN_WORK 220
#define BOUNDWATCH_PLAN_PAIRS 20
/* the memory: the constants (names excluded) and sizeof(boundwatch_plan_buffers), on a 64-bit target */
#define BOUNDWATCH_PLAN_CONSTANT_BYTES 12176
#define BOUNDWATCH_PLAN_STATE_BYTES 2288

#ifdef __cplusplus
extern "C" {
#endif

/* the plan (every constant the step reads) */
extern const bw_plan boundwatch_plan;
/* the constraints' names, in the order of the verdicts; the outputs', in the order of the faults */
extern const char *const boundwatch_plan_constraint_names[BOUNDWATCH_PLAN_CONSTRAINTS];
extern const char *const boundwatch_plan_output_names[BOUNDWATCH_PLAN_OUTPUTS];

/* a state and its buffers, of fixed size (a static or a local) */
typedef struct boundwatch_plan_buffers {
    bw_plan_state state;
    double work[BOUNDWATCH_PLAN_WORK];
    double pairs[BOUNDWATCH_PLAN_PAIRS][2];
    bool faults[BOUNDWATCH_PLAN_OUTPUTS];
} boundwatch_plan_buffers;

/* the state at t = 0 in `b` (checks the plan once) */
static inline bw_plan_status boundwatch_plan_start(boundwatch_plan_buffers *b) {
    return bw_plan_init(&boundwatch_plan, &b->state, b->work, BOUNDWATCH_PLAN_WORK, &b->pairs[0][0],
                        BOUNDWATCH_PLAN_PAIRS, b->faults, BOUNDWATCH_PLAN_OUTPUTS);
}

#ifdef __cplusplus
}
static_assert(sizeof(boundwatch_plan_buffers) == BOUNDWATCH_PLAN_STATE_BYTES || sizeof(void *) != 8,
              "the state's size");
#else
_Static_assert(sizeof(boundwatch_plan_buffers) == BOUNDWATCH_PLAN_STATE_BYTES || sizeof(void *) != 8,
               "the state's size");
#endif

#endif
