/*
 * dsr_flight_loop: the controller in a C flight loop on a POSIX host.
 *
 *   dsr_flight_loop [--f32] [--rate HZ] [--rt PRIO] [--layout windows|all] [--out FILE]
 *                   [--set KEY=VALUE]... INPUT.bin
 *
 * Steps the recorded inputs (mission.h) through the C API. With --rate HZ (default
 * 1000) each step is released on an absolute CLOCK_MONOTONIC deadline with
 * clock_nanosleep(TIMER_ABSTIME), as a rate-monotonic flight task would be, and the
 * program reports the step latency percentiles, the release jitter and the deadline
 * misses; --rate 0 steps back to back (replay). --out writes every step's status,
 * output and telemetry (records below) for comparison with the Rust controller.
 * --rt PRIO runs the loop as a real-time task would: SCHED_FIFO at PRIO and mlockall
 * (needs CAP_SYS_NICE / root; refused otherwise, and said so).
 * --set overrides a configuration key (hex or decimal, docs/PROTOCOL.md key table).
 * Prints the output checksum (mission.h) last.
 *
 * Record (--out), native little-endian, per step: int32 status, then the raw
 * dsr_output_f64 (88 bytes) and dsr_telemetry_f64 (328 bytes), or their f32 versions
 * (52 and 168 bytes).
 */
#define _POSIX_C_SOURCE 200809L

#include <errno.h>
#include <sched.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <time.h>

#include "dsr_controller.h"
#include "mission.h"

/* Caller-provided storage: static, sized generously and checked against the library at
 * start-up (a flight build would size it from dsr_storage_size_*() once, at design time). */
static union {
    double d;
    uint64_t u;
    unsigned char bytes[16384];
} storage;

static int64_t now_ns(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}

static void add_ns(struct timespec *t, long ns) {
    t->tv_nsec += ns;
    while (t->tv_nsec >= 1000000000L) {
        t->tv_nsec -= 1000000000L;
        t->tv_sec += 1;
    }
}

static int cmp_i64(const void *a, const void *b) {
    int64_t x = *(const int64_t *)a, y = *(const int64_t *)b;
    return (x > y) - (x < y);
}

static double percentile_us(const int64_t *sorted, size_t n, double p) {
    size_t i;
    if (n == 0) return 0.0;
    i = (size_t)(p / 100.0 * (double)(n - 1) + 0.5);
    return (double)sorted[i] / 1000.0;
}

static void report(const char *what, int64_t *v, size_t n) {
    qsort(v, n, sizeof v[0], cmp_i64);
    printf("%-22s p50 %8.1f  p90 %8.1f  p99 %8.1f  p99.9 %8.1f  max %8.1f us\n", what,
           percentile_us(v, n, 50), percentile_us(v, n, 90), percentile_us(v, n, 99),
           percentile_us(v, n, 99.9), n ? (double)v[n - 1] / 1000.0 : 0.0);
}

static int usage(void) {
    fprintf(stderr,
            "usage: dsr_flight_loop [--f32] [--rate HZ] [--rt PRIO] [--layout windows|all] "
            "[--out FILE] [--set KEY=VALUE]... INPUT.bin\n");
    return 2;
}

int main(int argc, char **argv) {
    int f32 = 0, i;
    long rate = 1000, rt = 0;
    enum mission_layout layout = MISSION_WINDOWS;
    const char *input = NULL, *out_path = NULL;
    dsr_config cfg;
    dsr_config_error err;
    int time_jump_set = 0;
    FILE *f, *out = NULL;
    unsigned char *table;
    long size;
    size_t rows, k;
    int64_t *latency = NULL, *jitter = NULL;
    size_t misses = 0, counts[3] = {0, 0, 0}, other = 0;
    uint64_t sum = CHECKSUM_INIT;
    dsr_controller_f64 *c64 = NULL;
    dsr_controller_f32 *c32 = NULL;
    dsr_status st;
    struct timespec next;
    long period_ns;

    if (dsr_version() >> 16 != DSR_VERSION_MAJOR) {
        fprintf(stderr, "library version %#x, header %#x: major differs\n",
                (unsigned)dsr_version(), (unsigned)DSR_VERSION);
        return 3;
    }
    dsr_config_init(&cfg);
    for (i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--f32")) {
            f32 = 1;
        } else if (!strcmp(argv[i], "--rate") && i + 1 < argc) {
            rate = strtol(argv[++i], NULL, 10);
        } else if (!strcmp(argv[i], "--rt") && i + 1 < argc) {
            rt = strtol(argv[++i], NULL, 10);
        } else if (!strcmp(argv[i], "--layout") && i + 1 < argc) {
            i++;
            if (!strcmp(argv[i], "all")) layout = MISSION_ALL;
            else if (!strcmp(argv[i], "windows")) layout = MISSION_WINDOWS;
            else return usage();
        } else if (!strcmp(argv[i], "--out") && i + 1 < argc) {
            out_path = argv[++i];
        } else if (!strcmp(argv[i], "--set") && i + 1 < argc) {
            char *eq;
            unsigned long key = strtoul(argv[++i], &eq, 0);
            if (*eq != '=' || key > 0xFFFF) return usage();
            time_jump_set |= key == 0x0905;
            st = dsr_config_set(&cfg, (uint16_t)key, strtod(eq + 1, NULL));
            if (st != DSR_OK) {
                fprintf(stderr, "--set %s: status %d\n", argv[i], (int)st);
                return 2;
            }
        } else if (argv[i][0] == '-' || input) {
            return usage();
        } else {
            input = argv[i];
        }
    }
    if (!input || rate < 0 || rate > 100000) return usage();

    f = fopen(input, "rb");
    if (!f || fseek(f, 0, SEEK_END) != 0 || (size = ftell(f)) < 0 || fseek(f, 0, SEEK_SET) != 0) {
        fprintf(stderr, "%s: %s\n", input, strerror(errno));
        return 1;
    }
    rows = (size_t)size / MISSION_ROW_BYTES;
    table = malloc((size_t)size + 1);
    latency = malloc((rows + 1) * sizeof *latency);
    jitter = malloc((rows + 1) * sizeof *jitter);
    if (!table || !latency || !jitter || fread(table, 1, (size_t)size, f) != (size_t)size) {
        fprintf(stderr, "%s: cannot read\n", input);
        return 1;
    }
    fclose(f);
    /* The recorded windows jump the clock forward while driving (2.95 s -> 9.9 s, ...): the
     * time-jump limit (input_limits.time_jump, 0x0905) is lifted for them unless --set. */
    if (layout == MISSION_WINDOWS && !time_jump_set && dsr_config_set(&cfg, 0x0905, 1e9) != DSR_OK) {
        return 2;
    }
    if (layout == MISSION_WINDOWS && mission_step_index(layout, rows - 1) == 0xFFFFFFFFu) {
        fprintf(stderr, "%s: %lu rows, more than the windows layout holds\n", input,
                (unsigned long)rows);
        return 1;
    }
    if (out_path && !(out = fopen(out_path, "wb"))) {
        fprintf(stderr, "%s: %s\n", out_path, strerror(errno));
        return 1;
    }

    /* Init: storage size and alignment checked against the library. */
    if ((f32 ? dsr_storage_size_f32() : dsr_storage_size_f64()) > sizeof storage.bytes ||
        (uintptr_t)storage.bytes % (f32 ? dsr_storage_align_f32() : dsr_storage_align_f64())) {
        fprintf(stderr, "static storage too small or misaligned for this library\n");
        return 1;
    }
    st = f32 ? dsr_init_f32(storage.bytes, sizeof storage.bytes, &cfg, &err, &c32)
             : dsr_init_f64(storage.bytes, sizeof storage.bytes, &cfg, &err, &c64);
    if (st != DSR_OK) {
        fprintf(stderr, "init: status %d, field `%s`, reason %u\n", (int)st, err.field,
                (unsigned)err.reason);
        return 1;
    }
    printf("dsr_flight_loop: %s, %lu steps from %s, %s, library %#x, storage %lu B\n",
           f32 ? "f32" : "f64", (unsigned long)rows, input,
           rate ? "timed" : "back to back", (unsigned)dsr_version(),
           (unsigned long)(f32 ? dsr_storage_size_f32() : dsr_storage_size_f64()));
    if (rate) printf("rate %ld Hz on clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME)\n", rate);
    if (rt > 0) {
        struct sched_param sp;
        memset(&sp, 0, sizeof sp);
        sp.sched_priority = (int)rt;
        if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0 || sched_setscheduler(0, SCHED_FIFO, &sp) != 0) {
            fprintf(stderr, "--rt %ld: %s\n", rt, strerror(errno));
            return 1;
        }
        printf("SCHED_FIFO priority %ld, memory locked\n", rt);
    }

    period_ns = rate ? 1000000000L / rate : 0;
    clock_gettime(CLOCK_MONOTONIC, &next);
    add_ns(&next, 1000000L);
    for (k = 0; k < rows; k++) {
        int64_t release = (int64_t)next.tv_sec * 1000000000 + next.tv_nsec, t0, t1;
        if (rate) {
            while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, NULL) == EINTR) {
            }
        }
        if (f32) {
            dsr_sensors_f32 s;
            dsr_output_f32 o;
            dsr_telemetry_f32 tel;
            mission_sensors_f32(table, layout, k, &s);
            t0 = now_ns();
            st = dsr_step_f32(c32, &s, &o);
            t1 = now_ns();
            sum = checksum_step_f32(sum, st, &o);
            tel.struct_size = sizeof tel;
            if (out && (dsr_get_telemetry_f32(c32, &tel) != DSR_OK ||
                        fwrite(&st, 4, 1, out) != 1 || fwrite(&o, sizeof o, 1, out) != 1 ||
                        fwrite(&tel, sizeof tel, 1, out) != 1)) {
                fprintf(stderr, "write failed\n");
                return 1;
            }
        } else {
            dsr_sensors_f64 s;
            dsr_output_f64 o;
            dsr_telemetry_f64 tel;
            mission_sensors_f64(table, layout, k, &s);
            t0 = now_ns();
            st = dsr_step_f64(c64, &s, &o);
            t1 = now_ns();
            sum = checksum_step_f64(sum, st, &o);
            tel.struct_size = sizeof tel;
            if (out && (dsr_get_telemetry_f64(c64, &tel) != DSR_OK ||
                        fwrite(&st, 4, 1, out) != 1 || fwrite(&o, sizeof o, 1, out) != 1 ||
                        fwrite(&tel, sizeof tel, 1, out) != 1)) {
                fprintf(stderr, "write failed\n");
                return 1;
            }
        }
        if (st >= 0 && st <= 2) counts[st]++;
        else other++;
        latency[k] = t1 - t0;
        jitter[k] = rate ? t0 - release : 0;
        if (rate) {
            add_ns(&next, period_ns);
            /* Missed: the step ended after the next release. The loop does not skip
             * releases (the next step runs at once), as a flight task that must not
             * drop sensor frames would do. */
            if (t1 > (int64_t)next.tv_sec * 1000000000 + next.tv_nsec) misses++;
        }
    }
    if (out) fclose(out);
    printf("status: %lu ok, %lu input non-finite, %lu refused, %lu other\n",
           (unsigned long)counts[0], (unsigned long)counts[1], (unsigned long)counts[2],
           (unsigned long)other);
    report("step latency", latency, rows);
    if (rate) {
        report("release jitter", jitter, rows);
        printf("deadline misses: %lu of %lu (period %.1f us)\n", (unsigned long)misses,
               (unsigned long)rows, (double)period_ns / 1000.0);
    }
    printf("CHECKSUM %s 0x%016llx\n", f32 ? "f32" : "f64", (unsigned long long)sum);
    free(table);
    free(latency);
    free(jitter);
    return other ? 1 : 0;
}
