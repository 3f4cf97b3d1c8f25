/*
 * monitor SYSTEM_FILE CSV [--network PATH]
 *
 * The `boundwatch monitor SYSTEM_FILE --input CSV [--network PATH]` command in C, over the C
 * interface: the same JSON lines on stdout (records, error records of rejected rows), the same
 * counts on stderr, the same exit status (2 with a message on stderr when the system file, the
 * network or the CSV header cannot be used). CSV "-" reads stdin. The loop is the caller's:
 * each line goes through bw_rows_line, each data row through bw_runtime_update into a record
 * allocated once at start-up, and each record's JSON line through bw_runtime_record_json.
 */
#define _POSIX_C_SOURCE 200809L
#include "boundwatch.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* the longest input line accepted (as the command's) */
#define MAX_LINE (1u << 20)

static int fail(const char *what, const char *message) {
    fprintf(stderr, "error: %s%s%s\n", what ? what : "", what ? ", " : "", message);
    return 2;
}

/* makes *buf hold at least `need` bytes */
static int grow(char **buf, size_t *capacity, size_t need) {
    char *grown = realloc(*buf, need);
    if (!grown) {
        return 0;
    }
    *buf = grown;
    *capacity = need;
    return 1;
}

int main(int argc, char **argv) {
    const char *system_path = NULL, *csv_path = NULL, *network_path = NULL;
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--network") == 0 && i + 1 < argc) {
            network_path = argv[++i];
        } else if (!system_path) {
            system_path = argv[i];
        } else if (!csv_path) {
            csv_path = argv[i];
        } else {
            system_path = NULL;
            break;
        }
    }
    if (!system_path || !csv_path) {
        fprintf(stderr, "usage: %s SYSTEM_FILE CSV [--network PATH]\n", argv[0]);
        return 2;
    }

    /* start-up: everything that allocates */
    bw_system *system = NULL;
    bw_gain *gain = NULL;
    bw_runtime *runtime = NULL;
    bw_rows *rows = NULL;
    if (bw_system_load(system_path, network_path, &system) != BW_OK ||
        bw_gain_design(system, &gain) != BW_OK || bw_runtime_new(system, gain, &runtime) != BW_OK ||
        bw_rows_new(runtime, &rows) != BW_OK) {
        return fail(NULL, bw_last_error());
    }
    /* the runtime keeps what it needs */
    bw_gain_free(gain);
    bw_system_free(system);

    size_t storage_bytes = 0, json_capacity = 0;
    bw_record record;
    bw_record_storage(runtime, &storage_bytes);
    void *storage = malloc(storage_bytes ? storage_bytes : 1);
    bw_runtime_json_capacity(runtime, &json_capacity);
    size_t out_capacity = json_capacity + 1;
    char *out = malloc(out_capacity);
    if (!storage || !out || bw_record_bind(runtime, &record, storage, storage_bytes) != BW_OK) {
        return fail(NULL, "out of memory");
    }
    FILE *input = strcmp(csv_path, "-") == 0 ? stdin : fopen(csv_path, "rb");
    if (!input) {
        perror(csv_path);
        return 2;
    }
    static char out_buffer[1 << 16];
    setvbuf(stdout, out_buffer, _IOFBF, sizeof out_buffer);

    /* the loop: one line in, at most one line out */
    char *line = NULL;
    size_t line_capacity = 0;
    unsigned long long records = 0, errors = 0, number = 0;
    int status = 0;
    ssize_t got;
    while ((got = getline(&line, &line_capacity, input)) != -1) {
        size_t len = (size_t)got;
        number++;
        if (len > 0 && line[len - 1] == '\n') {
            len--;
        }
        if (len > MAX_LINE) {
            char message[64];
            snprintf(message, sizeof message, "input line %llu: is longer than %u bytes", number, MAX_LINE);
            status = fail(csv_path, message);
            break;
        }
        bw_row row;
        if (bw_rows_line(rows, line, len, &row) != BW_OK) {
            /* a header the runtime cannot follow: the stream stops */
            status = fail(csv_path, bw_rows_error(rows));
            break;
        }
        const char *problem = NULL;
        if (row.kind == BW_LINE_DATA) {
            if (bw_runtime_update(runtime, row.t, row.y, row.u, row.candidate, &record) == BW_OK) {
                size_t n = 0;
                bw_status s = bw_runtime_record_json(runtime, row.t_text, row.t_len, out, out_capacity, &n);
                if (s == BW_ERR_BUFFER && grow(&out, &out_capacity, n + 1)) {
                    /* a time written with very many digits: the line is echoed as given */
                    s = bw_runtime_record_json(runtime, row.t_text, row.t_len, out, out_capacity, &n);
                }
                if (s != BW_OK) {
                    status = fail(NULL, bw_runtime_error(runtime));
                    break;
                }
                fwrite(out, 1, n, stdout);
                records++;
                continue;
            }
            /* refused by the runtime: the sample still counts */
            bw_runtime_skip(runtime, row.t);
            problem = bw_runtime_error(runtime);
        } else if (row.kind == BW_LINE_REJECTED) {
            if (row.has_t) {
                bw_runtime_skip(runtime, row.t);
            }
            problem = row.problem;
        } else {
            continue; /* a comment, a blank line, the header */
        }
        size_t n = 0;
        if (bw_error_json(row.line, problem, out, out_capacity, &n) == BW_ERR_BUFFER) {
            /* a long problem (it quotes a field or a time) */
            if (!grow(&out, &out_capacity, n + 1)) {
                status = fail(NULL, "out of memory");
                break;
            }
            bw_error_json(row.line, problem, out, out_capacity, &n);
        }
        fwrite(out, 1, n, stdout);
        errors++;
    }
    fflush(stdout);
    if (status == 0) {
        if (ferror(input)) {
            status = fail(csv_path, "read error");
        } else {
            fprintf(stderr, "%llu records, %llu rows rejected\n", records, errors);
        }
    }
    free(line);
    free(out);
    free(storage);
    if (input != stdin) {
        fclose(input);
    }
    bw_rows_free(rows);
    bw_runtime_free(runtime);
    return status;
}
