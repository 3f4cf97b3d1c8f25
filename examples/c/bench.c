/*
 * bench SYSTEM_FILE CSV [--network PATH] [--passes N]
 *
 * Times bw_runtime_update from C over a log parsed beforehand (bw_rows_line, outside the
 * timing): each pass runs a fresh runtime over every data row; the time per sample is reported
 * for the fastest and the median pass, without and with the record's JSON line
 * (bw_runtime_record_json). Rows the runtime refuses are counted and skipped as the monitor
 * does.
 */
#define _POSIX_C_SOURCE 200809L
#include "boundwatch.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static double now_ns(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e9 + (double)ts.tv_nsec;
}

static int compare(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static int die(const char *message) {
    fprintf(stderr, "error: %s\n", message);
    return 2;
}

typedef struct {
    size_t samples;
    double *t;
    double *values; /* per sample: y, then u, then the candidate (stride values_per_sample) */
    unsigned char *has_u, *has_candidate;
    char (*t_text)[32];
} log_t;

int main(int argc, char **argv) {
    const char *system_path = NULL, *csv_path = NULL, *network_path = NULL;
    int passes = 20;
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--network") == 0 && i + 1 < argc) {
            network_path = argv[++i];
        } else if (strcmp(argv[i], "--passes") == 0 && i + 1 < argc) {
            passes = atoi(argv[++i]);
        } else if (!system_path) {
            system_path = argv[i];
        } else if (!csv_path) {
            csv_path = argv[i];
        }
    }
    if (!system_path || !csv_path || passes < 1) {
        fprintf(stderr, "usage: %s SYSTEM_FILE CSV [--network PATH] [--passes N]\n", argv[0]);
        return 2;
    }
    bw_system *system = NULL;
    bw_gain *gain = NULL;
    bw_runtime *runtime = NULL;
    bw_rows *rows = NULL;
    if (bw_system_load(system_path, network_path, &system) != BW_OK || bw_gain_design(system, &gain) != BW_OK ||
        bw_runtime_new(system, gain, &runtime) != BW_OK || bw_rows_new(runtime, &rows) != BW_OK) {
        return die(bw_last_error());
    }
    bw_dims dims;
    bw_runtime_dims(runtime, &dims);
    size_t stride = dims.outputs + dims.inputs + dims.commands;

    /* the log, parsed once */
    FILE *input = fopen(csv_path, "rb");
    if (!input) {
        perror(csv_path);
        return 2;
    }
    log_t log = {0};
    size_t capacity = 0;
    char *line = NULL;
    size_t line_capacity = 0;
    ssize_t got;
    while ((got = getline(&line, &line_capacity, input)) != -1) {
        size_t len = (size_t)got;
        if (len > 0 && line[len - 1] == '\n') {
            len--;
        }
        bw_row row;
        if (bw_rows_line(rows, line, len, &row) != BW_OK) {
            return die(bw_rows_error(rows));
        }
        if (row.kind != BW_LINE_DATA) {
            continue;
        }
        if (log.samples == capacity) {
            capacity = capacity ? 2 * capacity : 1024;
            log.t = realloc(log.t, capacity * sizeof *log.t);
            log.values = realloc(log.values, capacity * stride * sizeof *log.values);
            log.has_u = realloc(log.has_u, capacity);
            log.has_candidate = realloc(log.has_candidate, capacity);
            log.t_text = realloc(log.t_text, capacity * sizeof *log.t_text);
            if (!log.t || !log.values || !log.has_u || !log.has_candidate || !log.t_text) {
                return die("out of memory");
            }
        }
        size_t k = log.samples++;
        double *v = log.values + k * stride;
        log.t[k] = row.t;
        memcpy(v, row.y, dims.outputs * sizeof *v);
        log.has_u[k] = row.u != NULL;
        if (row.u) {
            memcpy(v + dims.outputs, row.u, dims.inputs * sizeof *v);
        }
        log.has_candidate[k] = row.candidate != NULL;
        if (row.candidate) {
            memcpy(v + dims.outputs + dims.inputs, row.candidate, dims.commands * sizeof *v);
        }
        size_t t_len = row.t_len < 31 ? row.t_len : 31;
        memcpy(log.t_text[k], row.t_text, t_len);
        log.t_text[k][t_len] = '\0';
    }
    free(line);
    fclose(input);
    bw_rows_free(rows);
    if (log.samples == 0) {
        return die("the log has no data rows");
    }

    size_t storage_bytes = 0, json_capacity = 0;
    bw_record record;
    bw_record_storage(runtime, &storage_bytes);
    void *storage = malloc(storage_bytes ? storage_bytes : 1);
    bw_runtime_json_capacity(runtime, &json_capacity);
    char *json = malloc(json_capacity + 1);
    double *per_pass = malloc((size_t)passes * sizeof *per_pass);
    if (!storage || !json || !per_pass || bw_record_bind(runtime, &record, storage, storage_bytes) != BW_OK) {
        return die("out of memory");
    }
    bw_runtime_free(runtime);

    for (int with_json = 0; with_json <= 1; with_json++) {
        size_t refused = 0;
        double checksum = 0.0;
        for (int pass = 0; pass < passes; pass++) {
            if (bw_runtime_new(system, gain, &runtime) != BW_OK) {
                return die(bw_last_error());
            }
            refused = 0;
            double start = now_ns();
            for (size_t k = 0; k < log.samples; k++) {
                const double *v = log.values + k * stride;
                const double *u = log.has_u[k] ? v + dims.outputs : NULL;
                const double *candidate = log.has_candidate[k] ? v + dims.outputs + dims.inputs : NULL;
                if (bw_runtime_update(runtime, log.t[k], v, u, candidate, &record) != BW_OK) {
                    bw_runtime_skip(runtime, log.t[k]);
                    refused++;
                    continue;
                }
                if (with_json) {
                    size_t n = 0;
                    bw_runtime_record_json(runtime, log.t_text[k], strlen(log.t_text[k]), json, json_capacity + 1, &n);
                    checksum += (double)n;
                }
                checksum += record.x_upper[0];
            }
            per_pass[pass] = (now_ns() - start) / (double)log.samples;
            bw_runtime_free(runtime);
        }
        qsort(per_pass, (size_t)passes, sizeof *per_pass, compare);
        printf("%s: %zu samples (%zu refused) x %d passes: %.1f ns/sample fastest pass, %.1f ns/sample median "
               "(checksum %.6g)\n",
               with_json ? "bw_runtime_update + bw_runtime_record_json" : "bw_runtime_update", log.samples, refused,
               passes, per_pass[0], per_pass[passes / 2], checksum);
    }
    bw_gain_free(gain);
    bw_system_free(system);
    free(per_pass);
    free(json);
    free(storage);
    free(log.t);
    free(log.values);
    free(log.has_u);
    free(log.has_candidate);
    free(log.t_text);
    return 0;
}
