/* An exported plan run from C with no heap: `plan_monitor CSV` steps the plan compiled in
 * (acc_plan/boundwatch_plan.c, written by `boundwatch export examples/acc_nominal.toml --format c
 * --out examples/c/acc_plan`) over a CSV log (a header, then t, the outputs and optionally the
 * inputs per row; empty input cells: u unknown) and prints one line per sample with every
 * double as its 16 hex digits, the form of `cargo run -p boundwatch-plan-c --example
 * runtime_records -- SYSTEM_FILE CSV` for the runtime.
 *
 * `plan_monitor CSV --passes N` prints nothing but times the step instead: N passes over the
 * rows read beforehand (at most MAX_ROWS, in a static array), each from bw_plan_reset, and
 * writes the fastest and the median pass's time per sample to stderr.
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
static boundwatch_plan_buffers buffers;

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

#define MAX_FIELDS (1 + BOUNDWATCH_PLAN_OUTPUTS + BOUNDWATCH_PLAN_INPUTS)
#define MAX_ROWS 100000
#define MAX_PASSES 1000
#define U_LEN (BOUNDWATCH_PLAN_INPUTS > 0 ? BOUNDWATCH_PLAN_INPUTS : 1)

/* the rows of a timed run: y, u and whether u is known */
static double rows_y[MAX_ROWS][BOUNDWATCH_PLAN_OUTPUTS];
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
    uint8_t verdicts[BOUNDWATCH_PLAN_CONSTRAINTS];
    bool alerts[BOUNDWATCH_PLAN_CONSTRAINTS];
    bw_plan_record record;
    double sink = 0.0;
    for (int pass = 0; pass < passes; pass++) {
        if (bw_plan_reset(&boundwatch_plan, &buffers.state) != BW_PLAN_OK) return 1;
        double start = now_ns();
        for (size_t r = 0; r < rows; r++) {
            bw_plan_status status =
                bw_plan_step(&boundwatch_plan, &buffers.state, rows_y[r], BOUNDWATCH_PLAN_OUTPUTS,
                             rows_known[r] ? rows_u[r] : NULL, BOUNDWATCH_PLAN_INPUTS, verdicts, alerts,
                             BOUNDWATCH_PLAN_CONSTRAINTS, &record);
            if (status != BW_PLAN_OK) {
                fprintf(stderr, "row %zu: %s: %s\n", r, bw_plan_status_name(status), buffers.state.message);
                return 1;
            }
            sink += record.x_upper[0];
        }
        pass_ns[pass] = (now_ns() - start) / (double)rows;
    }
    qsort(pass_ns, (size_t)passes, sizeof pass_ns[0], compare);
    fprintf(stderr, "plan step from C: %.1f ns per sample (fastest of %d passes over %zu samples), median %.1f ns%s\n",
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
    bw_plan_status status = boundwatch_plan_start(&buffers);
    if (status != BW_PLAN_OK) {
        fprintf(stderr, "plan: %s: %s\n", bw_plan_status_name(status), buffers.state.message);
        return 2;
    }
    static char line[1 << 16];
    char *fields[MAX_FIELDS];
    size_t columns = 0, number = 0;
    size_t rows = 0;
    double y[BOUNDWATCH_PLAN_OUTPUTS], u[U_LEN];
    uint8_t verdicts[BOUNDWATCH_PLAN_CONSTRAINTS];
    bool alerts[BOUNDWATCH_PLAN_CONSTRAINTS];
    bw_plan_record record;
    while (fgets(line, sizeof line, in) != NULL) {
        number++;
        line[strcspn(line, "\r\n")] = '\0';
        if (line[0] == '\0' || line[0] == '#') continue;
        size_t count = split(line, fields, MAX_FIELDS);
        if (columns == 0) {
            /* the header: t, the outputs, then the inputs or nothing */
            if (count != 1 + BOUNDWATCH_PLAN_OUTPUTS && count != MAX_FIELDS) {
                fprintf(stderr, "%s:%zu: the header has %zu columns, expected %d or %d\n", argv[1], number, count,
                        1 + BOUNDWATCH_PLAN_OUTPUTS, MAX_FIELDS);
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
        for (size_t i = 0; ok && i < BOUNDWATCH_PLAN_OUTPUTS; i++) ok = parse(fields[1 + i], &y[i]);
        int known = columns == MAX_FIELDS && BOUNDWATCH_PLAN_INPUTS > 0;
        for (size_t i = 0; ok && known && i < BOUNDWATCH_PLAN_INPUTS; i++) {
            const char *f = fields[1 + BOUNDWATCH_PLAN_OUTPUTS + i];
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
        status = bw_plan_step(&boundwatch_plan, &buffers.state, y, BOUNDWATCH_PLAN_OUTPUTS, known ? u : NULL,
                              BOUNDWATCH_PLAN_INPUTS, verdicts, alerts, BOUNDWATCH_PLAN_CONSTRAINTS, &record);
        if (status != BW_PLAN_OK) {
            fprintf(stderr, "%s:%zu: %s: %s\n", argv[1], number, bw_plan_status_name(status), buffers.state.message);
            return 1;
        }
        printf("%" PRIu64, record.index);
        print_intervals("x", record.x_lower, record.x_upper, BOUNDWATCH_PLAN_STATES);
        print_intervals("x_pred", record.x_pred_lower, record.x_pred_upper, BOUNDWATCH_PLAN_STATES);
        print_intervals("y", record.y_lower, record.y_upper, BOUNDWATCH_PLAN_OUTPUTS);
        print_intervals("y_pred", record.y_pred_lower, record.y_pred_upper, BOUNDWATCH_PLAN_OUTPUTS);
        printf(" faults=");
        for (size_t i = 0; i < BOUNDWATCH_PLAN_OUTPUTS; i++) putchar(record.faults[i] ? '1' : '0');
        printf(" now=");
        for (size_t k = 0; k < BOUNDWATCH_PLAN_CONSTRAINTS; k++) putchar('0' + verdicts[k]);
        printf(" alerts=");
        for (size_t k = 0; k < BOUNDWATCH_PLAN_CONSTRAINTS; k++) putchar(alerts[k] ? '1' : '0');
        putchar('\n');
    }
    fclose(in);
    return passes > 0 ? time_passes(rows, passes) : 0;
}
