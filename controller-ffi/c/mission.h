/*
 * mission.h: the recorded mission inputs and the output checksum, shared by the host
 * programs and the Cortex-M4F program (header-only, C99, freestanding: no C library).
 *
 * Input table (firmware/data/mission.bin, firmware/tools/mission_table.py): per 1 ms
 * step 19 little-endian float: q[9], qd[9], fe. Time is not stored:
 *   layout WINDOWS (mission.bin): the firmware harness's four windows, row i of window w
 *     at t = (start_w + i) * 1 ms; the controller runs on through them (time jumps);
 *   layout ALL (mission_table.py --all): row k at t = k * 1 ms, the whole mission.
 */
#ifndef DSR_MISSION_H
#define DSR_MISSION_H

#include <stddef.h>
#include <stdint.h>

#include "dsr_controller.h"

#define MISSION_ROW_FLOATS 19
#define MISSION_ROW_BYTES (MISSION_ROW_FLOATS * 4)
#define MISSION_DT 1e-3

enum mission_layout { MISSION_WINDOWS = 0, MISSION_ALL = 1 };

/* (first step, steps): must match WINDOWS in firmware/src/bin/stepcost.rs. */
static const uint32_t mission_windows[4][2] = {
    {1450, 1500}, {9900, 500}, {14900, 500}, {24500, 500}};

/* Step index (t / 1 ms) of row `row`. */
static inline uint32_t mission_step_index(enum mission_layout layout, size_t row) {
    size_t w;
    if (layout == MISSION_ALL) return (uint32_t)row;
    for (w = 0; w < 4; w++) {
        if (row < mission_windows[w][1]) return mission_windows[w][0] + (uint32_t)row;
        row -= mission_windows[w][1];
    }
    return 0xFFFFFFFFu; /* past the table */
}

static inline float mission_float(const unsigned char *row, size_t i) {
    uint32_t bits = (uint32_t)row[4 * i] | ((uint32_t)row[4 * i + 1] << 8) |
                    ((uint32_t)row[4 * i + 2] << 16) | ((uint32_t)row[4 * i + 3] << 24);
    union {
        uint32_t u;
        float f;
    } x;
    x.u = bits;
    return x.f;
}

/* Sensor frame of row `row` (f64: the recorded float values widened exactly). */
static inline void mission_sensors_f64(const unsigned char *table, enum mission_layout layout,
                                size_t row, dsr_sensors_f64 *s) {
    const unsigned char *r = table + row * MISSION_ROW_BYTES;
    size_t i;
    s->t = (double)mission_step_index(layout, row) * MISSION_DT;
    for (i = 0; i < 9; i++) s->q[i] = (double)mission_float(r, i);
    for (i = 0; i < 9; i++) s->qd[i] = (double)mission_float(r, 9 + i);
    s->fe = (double)mission_float(r, 18);
}

static inline void mission_sensors_f32(const unsigned char *table, enum mission_layout layout,
                                size_t row, dsr_sensors_f32 *s) {
    const unsigned char *r = table + row * MISSION_ROW_BYTES;
    size_t i;
    /* Rounded from the f64 time, as the Rust harness does. */
    s->t = (float)((double)mission_step_index(layout, row) * MISSION_DT);
    for (i = 0; i < 9; i++) s->q[i] = mission_float(r, i);
    for (i = 0; i < 9; i++) s->qd[i] = mission_float(r, 9 + i);
    s->fe = mission_float(r, 18);
}

/*
 * Output checksum: FNV-1a 64 over, per step, the bytes (little-endian) of: the status
 * code (int32), torques[7] (raw IEEE bits: 8 bytes each for f64, 4 for f32), faults,
 * mode, stage (uint32). The Rust side computes the same (controller-ffi/tests, firmware
 * src/bin/replay.rs).
 */
#define CHECKSUM_INIT 0xcbf29ce484222325ull

static inline uint64_t checksum_bytes(uint64_t h, const void *p, size_t n) {
    const unsigned char *b = (const unsigned char *)p;
    size_t i;
    for (i = 0; i < n; i++) {
        h ^= b[i];
        h *= 0x100000001b3ull;
    }
    return h;
}

static inline uint64_t checksum_u32(uint64_t h, uint32_t v) {
    unsigned char b[4];
    b[0] = (unsigned char)v;
    b[1] = (unsigned char)(v >> 8);
    b[2] = (unsigned char)(v >> 16);
    b[3] = (unsigned char)(v >> 24);
    return checksum_bytes(h, b, 4);
}

static inline uint64_t checksum_step_f64(uint64_t h, int32_t status, const dsr_output_f64 *o) {
    size_t i;
    h = checksum_u32(h, (uint32_t)status);
    for (i = 0; i < 7; i++) {
        union {
            double d;
            uint64_t u;
        } x;
        uint64_t bits;
        x.d = o->torques[i];
        bits = x.u;
        h = checksum_u32(h, (uint32_t)bits);
        h = checksum_u32(h, (uint32_t)(bits >> 32));
    }
    h = checksum_u32(h, o->faults);
    h = checksum_u32(h, o->mode);
    return checksum_u32(h, o->stage);
}

static inline uint64_t checksum_step_f32(uint64_t h, int32_t status, const dsr_output_f32 *o) {
    size_t i;
    h = checksum_u32(h, (uint32_t)status);
    for (i = 0; i < 7; i++) {
        union {
            float f;
            uint32_t u;
        } x;
        x.f = o->torques[i];
        h = checksum_u32(h, x.u);
    }
    h = checksum_u32(h, o->faults);
    h = checksum_u32(h, o->mode);
    return checksum_u32(h, o->stage);
}

#endif
