/*
 * dsr_node: the controller node (docs/PROTOCOL.md section 15) as a C program: the
 * controller and the protocol node linked from libcontroller_ffi.a, the I/O, the clock
 * and the process in C. Speaks the framed protocol on stdin/stdout, so that
 *
 *   CONTROLLER_NODE=controller-ffi/c/build/dsr_node sim-host run --link pipe
 *
 * flies the mission with it. Arguments as the Rust `controller-node` takes them from
 * `--link pipe`: --stdio [--watchdog-ms MS] [--telemetry-every N] [--heartbeat-ms MS]
 * [--f32-only]. Logs go to stderr only.
 */
#define _POSIX_C_SOURCE 200809L

#include <errno.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "dsr_controller.h"

static union {
    double d;
    uint64_t u;
    unsigned char bytes[16384];
} storage;

/* Outgoing frames of one batch, written with one write(2) (a pipe write of <= 4096
 * bytes is atomic). */
struct outbuf {
    unsigned char data[65536];
    size_t len;
    int overflow;
};

static void on_frame(void *ctx, const uint8_t *bytes, size_t len) {
    struct outbuf *o = (struct outbuf *)ctx;
    if (o->len + len > sizeof o->data) {
        o->overflow = 1;
        return;
    }
    memcpy(o->data + o->len, bytes, len);
    o->len += len;
}

static int flush(struct outbuf *o) {
    size_t done = 0;
    while (done < o->len) {
        ssize_t n = write(STDOUT_FILENO, o->data + done, o->len - done);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) return -1;
        done += (size_t)n;
    }
    o->len = 0;
    return 0;
}

static uint64_t now_us(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (uint64_t)ts.tv_sec * 1000000u + (uint64_t)ts.tv_nsec / 1000u;
}

int main(int argc, char **argv) {
    static struct outbuf out;
    dsr_config cfg;
    dsr_config_error err;
    dsr_node_config ncfg;
    dsr_node_f64 *node = NULL;
    dsr_node_counters c;
    dsr_status st;
    int i, stdio = 0;
    unsigned char buf[4096];

    ncfg.watchdog_us = 5000;
    ncfg.heartbeat_every_us = 1000000;
    ncfg.telemetry_every = 10;
    ncfg.f64_frames = 1;
    ncfg.build_id = 0x43000000u; /* "C" */
    ncfg.reserved = 0;
    for (i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--stdio")) {
            stdio = 1;
        } else if (!strcmp(argv[i], "--watchdog-ms") && i + 1 < argc) {
            ncfg.watchdog_us = (uint64_t)(strtod(argv[++i], NULL) * 1000.0 + 0.5);
        } else if (!strcmp(argv[i], "--heartbeat-ms") && i + 1 < argc) {
            ncfg.heartbeat_every_us = (uint64_t)(strtod(argv[++i], NULL) * 1000.0 + 0.5);
        } else if (!strcmp(argv[i], "--telemetry-every") && i + 1 < argc) {
            ncfg.telemetry_every = (uint32_t)strtoul(argv[++i], NULL, 10);
        } else if (!strcmp(argv[i], "--f32-only")) {
            ncfg.f64_frames = 0;
        } else {
            fprintf(stderr, "dsr_node: unknown argument `%s`\n", argv[i]);
            return 2;
        }
    }
    if (!stdio) {
        fprintf(stderr, "usage: dsr_node --stdio [--watchdog-ms MS] [--telemetry-every N] "
                        "[--heartbeat-ms MS] [--f32-only]\n");
        return 2;
    }
    dsr_config_init(&cfg);
    if (dsr_node_storage_size_f64() > sizeof storage.bytes ||
        (uintptr_t)storage.bytes % dsr_node_storage_align_f64()) {
        fprintf(stderr, "dsr_node: static storage too small or misaligned\n");
        return 1;
    }
    st = dsr_node_init_f64(storage.bytes, sizeof storage.bytes, &cfg, &ncfg, &err, &node);
    if (st != DSR_OK) {
        fprintf(stderr, "dsr_node: init status %d (%s)\n", (int)st, err.field);
        return 1;
    }
    fprintf(stderr, "dsr_node: C node, library %#x, %lu B of node state, watchdog %lu us\n",
            (unsigned)dsr_version(), (unsigned long)dsr_node_storage_size_f64(),
            (unsigned long)ncfg.watchdog_us);

    for (;;) {
        struct pollfd p;
        int r;
        p.fd = STDIN_FILENO;
        p.events = POLLIN;
        p.revents = 0;
        r = poll(&p, 1, 1); /* 1 ms: the tick period when nothing arrives */
        if (r < 0 && errno != EINTR) break;
        if (r > 0) {
            ssize_t n = read(STDIN_FILENO, buf, sizeof buf);
            if (n < 0 && errno == EINTR) continue;
            if (n <= 0) break; /* host closed the pipe */
            st = dsr_node_on_bytes_f64(node, now_us(), buf, (size_t)n, on_frame, &out);
        } else {
            st = dsr_node_tick_f64(node, now_us(), on_frame, &out);
        }
        if (st != DSR_OK || out.overflow) {
            fprintf(stderr, "dsr_node: status %d, overflow %d\n", (int)st, out.overflow);
            return 1;
        }
        if (out.len && flush(&out) != 0) {
            fprintf(stderr, "dsr_node: write: %s\n", strerror(errno));
            return 1;
        }
    }
    dsr_node_counters_f64(node, &c);
    fprintf(stderr,
            "dsr_node: done: %u steps, %u repeats, %u watchdog trips, %u commits; rx %u "
            "frames ok, %u rejected\n",
            (unsigned)c.steps, (unsigned)c.repeats, (unsigned)c.watchdog_trips,
            (unsigned)c.commits, (unsigned)c.frames_ok, (unsigned)c.frames_rejected);
    return 0;
}
