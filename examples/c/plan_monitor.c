/* An exported plan run from C with no heap: `plan_monitor CSV` steps the plan compiled in
 * (acc_plan/boundwatch_plan.c, written by `boundwatch export examples/acc_nominal.toml --format c
 * --out examples/c/acc_plan`) over a CSV log (a header, then t, the outputs and optionally the
 * inputs per row; empty input cells: u unknown) and prints one line per sample with every
 * double as its 16 hex digits, the form of `cargo run -p boundwatch-plan-c --example
 * runtime_records -- SYSTEM_FILE CSV` for the runtime.
 *
 * Compiled against a bank's export (acc_bank_plan/, `boundwatch export examples/acc_bank.toml
 * --format c --out examples/c/acc_bank_plan`: the Makefile's plan_bank_monitor) it steps the bank
 * of interval observers with bw_bank_step and prints the bank's record (the estimate verdicts
 * use, the tolerant interval, faults, suspects and exclusions per unit, refuted hypotheses and
 * their intervals), again the form of runtime_records for that file.
 *
 * `plan_monitor CSV --passes N` prints nothing but times the step instead: N passes over the
 * rows read beforehand (at most MAX_ROWS, in a static array), each from a reset, and writes the
 * fastest and the median pass's time per sample to stderr.
 *
 * The plan's step uses no allocator: the Makefile links this program with malloc, calloc,
 * realloc and free wrapped (-Wl,--wrap=...) into the functions below, which abort. */
#define _POSIX_C_SOURCE 200809L
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "boundwatch_plan.h"

#ifdef BOUNDWATCH_BANK_EXPORT_H
/* a bank's export: bw_bank_* over boundwatch_bank */
#define WHAT "bank"
#define STATES BOUNDWATCH_BANK_STATES
#define OUTPUTS BOUNDWATCH_BANK_OUTPUTS
#define INPUTS BOUNDWATCH_BANK_INPUTS
#define CONSTRAINTS BOUNDWATCH_BANK_CONSTRAINTS
typedef boundwatch_bank_buffers buffers_t;
typedef bw_bank_record record_t;
#define START(b) boundwatch_bank_start(b)
#define RESET(b) bw_bank_reset(&boundwatch_bank, &(b)->state)
#define STEP(b, y, u, verdicts, alerts, record) \
    bw_bank_step(&boundwatch_bank, &(b)->state, y, OUTPUTS, u, INPUTS, verdicts, alerts, CONSTRAINTS, record)
#else
/* a plan's export: bw_plan_* over boundwatch_plan */
#define WHAT "plan"
#define STATES BOUNDWATCH_PLAN_STATES
#define OUTPUTS BOUNDWATCH_PLAN_OUTPUTS
#define INPUTS BOUNDWATCH_PLAN_INPUTS
#define CONSTRAINTS BOUNDWATCH_PLAN_CONSTRAINTS
typedef boundwatch_plan_buffers buffers_t;
typedef bw_plan_record record_t;
#define START(b) boundwatch_plan_start(b)
#define RESET(b) bw_plan_reset(&boundwatch_plan, &(b)->state)
#define STEP(b, y, u, verdicts, alerts, record) \
    bw_plan_step(&boundwatch_plan, &(b)->state, y, OUTPUTS, u, INPUTS, verdicts, alerts, CONSTRAINTS, record)
#endif

void *__wrap_malloc(size_t size);
void *__wrap_calloc(size_t count, size_t size);
void *__wrap_realloc(void *p, size_t size);
void __wrap_free(void *p);

static void no_heap(const char *what) {
    fprintf(stderr, "plan_monitor: %s called: the plan must not allocate\n", what);
    abort();
}
void *__wrap_malloc(size_t size) { (void)size; no_heap("malloc"); return NULL; }
void *__wrap_calloc(size_t count, size_t size) { (void)count; (void)size; no_heap("calloc"); return NULL; }
void *__wrap_realloc(void *p, size_t size) { (void)p; (void)size; no_heap("realloc"); return NULL; }
void __wrap_free(void *p) { if (p != NULL) no_heap("free"); }

/* the state and its buffers: a static of known size */
static buffers_t buffers;

static void print_bits(double v) {
    uint64_t bits;
    memcpy(&bits, &v, sizeof bits);
    printf("%016" PRIx64, bits);
}

static void print_intervals(const char *name, const double *lower, const double *upper, size_t len) {
    printf(" %s=", name);
    for (size_t i = 0; i < len; i++) {
        if (i > 0) putchar(',');
        print_bits(lower[i]);
        putchar(':');
        print_bits(upper[i]);
    }
}

static void print_flags(const char *name, const bool *flags, size_t len) {
    printf(" %s=", name);
    for (size_t i = 0; i < len; i++) putchar(flags[i] ? '1' : '0');
}

/* one record, as runtime_records prints it */
static void print_record(const record_t *record, const uint8_t *verdicts, const bool *alerts) {
    printf("%" PRIu64, record->index);
    print_intervals("x", record->x_lower, record->x_upper, STATES);
    print_intervals("x_pred", record->x_pred_lower, record->x_pred_upper, STATES);
    print_intervals("y", record->y_lower, record->y_upper, OUTPUTS);
    print_intervals("y_pred", record->y_pred_lower, record->y_pred_upper, OUTPUTS);
#ifdef BOUNDWATCH_BANK_EXPORT_H
    print_intervals("x_tolerant", record->x_tolerant_lower, record->x_tolerant_upper, STATES);
    print_flags("faults", record->faults, BOUNDWATCH_BANK_UNITS);
    print_flags("suspects", record->suspects, BOUNDWATCH_BANK_UNITS);
    print_flags("excluded", record->excluded, BOUNDWATCH_BANK_UNITS);
    print_flags("refuted", record->refuted, BOUNDWATCH_BANK_HYPOTHESES);
    printf(" assumption=%d degraded=%d", record->assumption_refuted, record->degraded);
#else
    print_flags("faults", record->faults, OUTPUTS);
#endif
    printf(" now=");
    for (size_t k = 0; k < CONSTRAINTS; k++) putchar('0' + verdicts[k]);
    print_flags("alerts", alerts, CONSTRAINTS);
#ifdef BOUNDWATCH_BANK_EXPORT_H
    for (size_t h = 0; h < BOUNDWATCH_BANK_HYPOTHESES; h++) {
        char name[32];
        snprintf(name, sizeof name, "h%zu", h);
        print_intervals(name, record->hypothesis_lower + h * STATES, record->hypothesis_upper + h * STATES, STATES);
    }
#endif
    putchar('\n');
}

/* splits `line` at commas into at most `max` fields (in place); returns their number */
static size_t split(char *line, char **fields, size_t max) {
    size_t count = 0;
    char *at = line;
    for (;;) {
        if (count < max) fields[count] = at;
        count++;
        char *comma = strchr(at, ',');
        if (comma == NULL) break;
        *comma = '\0';
        at = comma + 1;
    }
    return count;
}

/* a number field (surrounding blanks allowed); 0 when it is not one */
static int parse(const char *field, double *out) {
    char *end;
    *out = strtod(field, &end);
    if (end == field) return 0;
    while (*end == ' ' || *end == '\t') end++;
    return *end == '\0';
}

#define MAX_FIELDS (1 + OUTPUTS + INPUTS)
#define MAX_ROWS 100000
#define MAX_PASSES 1000
#define U_LEN (INPUTS > 0 ? INPUTS : 1)

/* the rows of a timed run: y, u and whether u is known */
static double rows_y[MAX_ROWS][OUTPUTS];
static double rows_u[MAX_ROWS][U_LEN];
static bool rows_known[MAX_ROWS];
static double pass_ns[MAX_PASSES];

static double now_ns(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e9 + (double)ts.tv_nsec;
}

static int compare(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* N passes over the rows kept; the time per sample of the fastest and the median pass */
static int time_passes(size_t rows, int passes) {
    uint8_t verdicts[CONSTRAINTS];
    bool alerts[CONSTRAINTS];
    record_t record;
    double sink = 0.0;
    for (int pass = 0; pass < passes; pass++) {
        if (RESET(&buffers) != BW_PLAN_OK) return 1;
        double start = now_ns();
        for (size_t r = 0; r < rows; r++) {
            bw_plan_status status = STEP(&buffers, rows_y[r], rows_known[r] ? rows_u[r] : NULL, verdicts, alerts, &record);
            if (status != BW_PLAN_OK) {
                fprintf(stderr, "row %zu: %s: %s\n", r, bw_plan_status_name(status), buffers.state.message);
                return 1;
            }
            sink += record.x_upper[0];
        }
        pass_ns[pass] = (now_ns() - start) / (double)rows;
    }
    qsort(pass_ns, (size_t)passes, sizeof pass_ns[0], compare);
    fprintf(stderr, WHAT " step from C: %.1f ns per sample (fastest of %d passes over %zu samples), median %.1f ns%s\n",
            pass_ns[0], passes, rows, pass_ns[passes / 2], sink == 0.0 ? " " : "");
    return 0;
}

int main(int argc, char **argv) {
    int passes = 0;
    if (argc == 4 && strcmp(argv[2], "--passes") == 0) {
        passes = atoi(argv[3]);
        if (passes < 1 || passes > MAX_PASSES) {
            fprintf(stderr, "--passes: between 1 and %d\n", MAX_PASSES);
            return 2;
        }
    } else if (argc != 2) {
        fprintf(stderr, "usage: %s CSV [--passes N]\n", argv[0]);
        return 2;
    }
    FILE *in = fopen(argv[1], "r");
    if (in == NULL) {
        perror(argv[1]);
        return 2;
    }
    bw_plan_status status = START(&buffers);
    if (status != BW_PLAN_OK) {
        fprintf(stderr, WHAT ": %s: %s\n", bw_plan_status_name(status), buffers.state.message);
        return 2;
    }
    static char line[1 << 16];
    char *fields[MAX_FIELDS];
    size_t columns = 0, number = 0;
    size_t rows = 0;
    double y[OUTPUTS], u[U_LEN];
    uint8_t verdicts[CONSTRAINTS];
    bool alerts[CONSTRAINTS];
    record_t record;
    while (fgets(line, sizeof line, in) != NULL) {
        number++;
        line[strcspn(line, "\r\n")] = '\0';
        if (line[0] == '\0' || line[0] == '#') continue;
        size_t count = split(line, fields, MAX_FIELDS);
        if (columns == 0) {
            /* the header: t, the outputs, then the inputs or nothing */
            if (count != 1 + OUTPUTS && count != MAX_FIELDS) {
                fprintf(stderr, "%s:%zu: the header has %zu columns, expected %d or %d\n", argv[1], number, count,
                        1 + OUTPUTS, MAX_FIELDS);
                return 2;
            }
            columns = count;
            continue;
        }
        if (count != columns) {
            fprintf(stderr, "%s:%zu: %zu fields, expected %zu\n", argv[1], number, count, columns);
            return 1;
        }
        double t;
        int ok = parse(fields[0], &t);
        for (size_t i = 0; ok && i < OUTPUTS; i++) ok = parse(fields[1 + i], &y[i]);
        int known = columns == MAX_FIELDS && INPUTS > 0;
        for (size_t i = 0; ok && known && i < INPUTS; i++) {
            const char *f = fields[1 + OUTPUTS + i];
            if (f[strspn(f, " \t")] == '\0') known = 0;
            else ok = parse(f, &u[i]);
        }
        if (!ok) {
            fprintf(stderr, "%s:%zu: a field is not a number\n", argv[1], number);
            return 1;
        }
        if (passes > 0) {
            if (rows == MAX_ROWS) {
                fprintf(stderr, "%s: more than %d rows to time\n", argv[1], MAX_ROWS);
                return 2;
            }
            memcpy(rows_y[rows], y, sizeof y);
            memcpy(rows_u[rows], u, sizeof u);
            rows_known[rows++] = known;
            continue;
        }
        status = STEP(&buffers, y, known ? u : NULL, verdicts, alerts, &record);
        if (status != BW_PLAN_OK) {
            fprintf(stderr, "%s:%zu: %s: %s\n", argv[1], number, bw_plan_status_name(status), buffers.state.message);
            return 1;
        }
        print_record(&record, verdicts, alerts);
    }
    fclose(in);
    return passes > 0 ? time_passes(rows, passes) : 0;
}
