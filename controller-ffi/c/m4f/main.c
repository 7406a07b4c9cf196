/*
 * The controller on the Cortex-M4F from C: a bare-metal C main (arm-none-eabi-gcc, no C
 * library) linked with libcontroller_ffi.a built for thumbv7em-none-eabihf, run under
 * QEMU mps2-an386. Steps the recorded mission inputs (firmware/data/mission.bin, the
 * firmware harness's windows) through the C API and prints the output checksum
 * (mission.h), which .ci/c-api.sh compares with the Rust firmware's (firmware
 * src/bin/replay.rs) and the host's. Then calls every other API function once
 * (exercise_api), so that the no-panic-proof link covers the whole library.
 *
 * Built twice: -DSCALAR_f64 (software double precision) and -DSCALAR_f32 (the FPU).
 *
 * Also the replay of the other bare-metal targets (controller-ffi/c/bare/, .ci/more-targets.sh):
 * -DBOARD='"aarch64-virt"' names the board in the output, and -DBOARD_COUNTER measures
 * each step with the board's instruction counter (board_counter(), under QEMU -icount).
 */
#include <stddef.h>
#include <stdint.h>

#include "dsr_controller.h"
#include "mission.h"
#include "semihost.h"

extern const unsigned char mission_table[], mission_table_end[];

#ifndef BOARD
#define BOARD "m4f"
#endif
#ifdef BOARD_COUNTER
/* Instructions retired so far (the board's counter; QEMU -icount shift=0). */
uint64_t board_counter(void);
#endif

#ifdef PROVE_PANIC_DETECTION
/* Test-only export (feature prove-panic-detection), not in the header: a reachable panic
 * that the no-panic-proof link must refuse. */
uint32_t dsr_panic_canary(uint32_t i);
#endif

/* Caller-provided storage, in .bss. */
static union {
    double d;
    uint64_t u;
    unsigned char bytes[16384];
} storage;

static char *put_str(char *p, const char *s) {
    while (*s) *p++ = *s++;
    return p;
}

static char *put_hex(char *p, uint64_t v, int digits) {
    int i;
    for (i = digits - 1; i >= 0; i--) *p++ = "0123456789abcdef"[(v >> (4 * i)) & 0xF];
    return p;
}

static char *put_dec(char *p, uint32_t v) {
    char tmp[10];
    int n = 0;
    do {
        tmp[n++] = (char)('0' + v % 10);
        v /= 10;
    } while (v);
    while (n) *p++ = tmp[--n];
    return p;
}

/* Node storage for exercise_api (the protocol node holds an f64 controller). */
static union {
    double d;
    uint64_t u;
    unsigned char bytes[16384];
} node_storage;

static void sink(void *ctx, const uint8_t *bytes, size_t len) {
    (void)bytes;
    *(size_t *)ctx += len;
}

#if defined(SCALAR_f32)
#define SCALAR_NAME "f32"
typedef dsr_controller_f32 ctl_t;
typedef dsr_sensors_f32 sensors_t;
typedef dsr_output_f32 output_t;
#define STORAGE_SIZE dsr_storage_size_f32
#define STORAGE_ALIGN dsr_storage_align_f32
#define INIT dsr_init_f32
#define STEP dsr_step_f32
#define STEP_AT dsr_step_at_f32
#define SENSORS mission_sensors_f32
#define CHECKSUM checksum_step_f32
#define TELEMETRY dsr_telemetry_f32
#define GET_TELEMETRY dsr_get_telemetry_f32
#define COMMAND dsr_command_f32
#define RECONFIGURE dsr_reconfigure_f32
#define FAULT_COUNTS dsr_fault_counts_f32
#else
#define SCALAR_NAME "f64"
typedef dsr_controller_f64 ctl_t;
typedef dsr_sensors_f64 sensors_t;
typedef dsr_output_f64 output_t;
#define STORAGE_SIZE dsr_storage_size_f64
#define STORAGE_ALIGN dsr_storage_align_f64
#define INIT dsr_init_f64
#define STEP dsr_step_f64
#define STEP_AT dsr_step_at_f64
#define SENSORS mission_sensors_f64
#define CHECKSUM checksum_step_f64
#define TELEMETRY dsr_telemetry_f64
#define GET_TELEMETRY dsr_get_telemetry_f64
#define COMMAND dsr_command_f64
#define RECONFIGURE dsr_reconfigure_f64
#define FAULT_COUNTS dsr_fault_counts_f64
#endif

/* Calls every other function of the API once, so that the no-panic-proof link covers the
 * whole library, not only the step loop. Returns the number of unexpected results. */
static int exercise_api(ctl_t *c, dsr_config *cfg) {
    int bad = 0;
    TELEMETRY tel;
    uint32_t counts[DSR_FAULT_COUNT];
    dsr_config_error err;
    dsr_node_config ncfg;
    dsr_node_f64 *node = 0;
    dsr_node_counters nc;
    double v;
    uint16_t key;
    char name[48];
    size_t out_bytes = 0;
    static const uint8_t junk[4] = {0x00, 0x05, 0x11, 0x00};

    tel.struct_size = sizeof tel;
    {
        /* The counted step, past the recorded windows (25 s): taken or refused, not failed. */
        sensors_t s;
        output_t o;
        SENSORS(mission_table, MISSION_WINDOWS, 0, &s);
        bad += STEP_AT(c, 30000u, &s, &o) < 0;
    }
    bad += GET_TELEMETRY(c, &tel) != DSR_OK;
    bad += FAULT_COUNTS(c, counts, DSR_FAULT_COUNT) != DSR_OK;
    bad += COMMAND(c, DSR_COMMAND_DISABLE) != DSR_OK;
    bad += dsr_config_set(cfg, 0x0002, 2.0) != DSR_OK;
    bad += dsr_config_get(cfg, 0x0002, &v) != DSR_OK || v != 2.0;
    bad += dsr_config_key_at(0, &key) != DSR_OK;
    bad += dsr_config_key_name(key, name, sizeof name) != DSR_OK;
    bad += dsr_config_key_count() == 0;
    bad += RECONFIGURE(c, cfg, &err) != DSR_OK;
    bad += COMMAND(c, DSR_COMMAND_RESET) != DSR_OK;
    ncfg.watchdog_us = 5000;
    ncfg.heartbeat_every_us = 1000000;
    ncfg.telemetry_every = 10;
    ncfg.f64_frames = 1;
    ncfg.build_id = 0;
    ncfg.reserved = 0;
    bad += dsr_node_storage_size_f64() > sizeof node_storage.bytes ||
           (uintptr_t)node_storage.bytes % dsr_node_storage_align_f64() != 0;
    bad += dsr_node_init_f64(node_storage.bytes, sizeof node_storage.bytes, cfg, &ncfg, &err,
                             &node) != DSR_OK;
    /* A corrupt frame: counted by the decoder, answered by a heartbeat. */
    bad += dsr_node_on_bytes_f64(node, 1000, junk, sizeof junk, sink, &out_bytes) != DSR_OK;
    bad += dsr_node_tick_f64(node, 2000, sink, &out_bytes) != DSR_OK;
    bad += dsr_node_counters_f64(node, &nc) != DSR_OK || nc.frames_rejected == 0 || out_bytes == 0;
    return bad;
}

int main(void) {
    char line[256], *p;
    dsr_config cfg;
    dsr_config_error err;
    ctl_t *c = 0;
    size_t rows = (size_t)(mission_table_end - mission_table) / MISSION_ROW_BYTES, k;
    uint32_t counts[3] = {0, 0, 0};
    uint64_t sum = CHECKSUM_INIT;
    dsr_status st;
#ifdef BOARD_COUNTER
    uint64_t cost_max = 0, cost_sum = 0;
#endif

    if (dsr_version() >> 16 != DSR_VERSION_MAJOR || STORAGE_SIZE() > sizeof storage.bytes ||
        (uintptr_t)storage.bytes % STORAGE_ALIGN() != 0) {
        semihost_write0(BOARD ": library version or storage mismatch\n");
        return 1;
    }
#ifdef PROVE_PANIC_DETECTION
    if (dsr_panic_canary((uint32_t)rows) == 0) return 1;
#endif
    dsr_config_init(&cfg);
    /* The recorded windows jump the clock forward while driving (2.95 s -> 9.9 s, ...): the
     * time-jump limit (input_limits.time_jump, 0x0905) is lifted for this replay. */
    if (dsr_config_set(&cfg, 0x0905, 1e9) != DSR_OK) return 1;
    st = INIT(storage.bytes, sizeof storage.bytes, &cfg, &err, &c);
    if (st != DSR_OK) {
        semihost_write0(BOARD ": init refused the paper configuration\n");
        return 1;
    }
    for (k = 0; k < rows; k++) {
        sensors_t s;
        output_t o;
        SENSORS(mission_table, MISSION_WINDOWS, k, &s);
#ifdef BOARD_COUNTER
        {
            uint64_t t0 = board_counter(), dt;
            st = STEP(c, &s, &o);
            dt = board_counter() - t0;
            cost_max = dt > cost_max ? dt : cost_max;
            cost_sum += dt;
        }
#else
        st = STEP(c, &s, &o);
#endif
        if (st < 0 || st > 2) {
            semihost_write0(BOARD ": step refused the call\n");
            return 1;
        }
        counts[st]++;
        sum = CHECKSUM(sum, st, &o);
    }
    if (exercise_api(c, &cfg) != 0) {
        semihost_write0(BOARD ": an API call gave an unexpected result\n");
        return 1;
    }
    p = put_str(line, BOARD " C " SCALAR_NAME ": steps ");
    p = put_dec(p, (uint32_t)rows);
    p = put_str(p, " ok ");
    p = put_dec(p, counts[0]);
    p = put_str(p, " refused ");
    p = put_dec(p, counts[1] + counts[2]);
    p = put_str(p, " storage ");
    p = put_dec(p, (uint32_t)STORAGE_SIZE());
    p = put_str(p, "\nCHECKSUM " SCALAR_NAME " 0x");
    p = put_hex(p, sum, 16);
    p = put_str(p, "\n");
#ifdef BOARD_COUNTER
    /* Instructions of dsr_step (call included) per step, over the recorded windows. */
    p = put_str(p, "STEPCOST " BOARD " " SCALAR_NAME " max ");
    p = put_dec(p, (uint32_t)cost_max);
    p = put_str(p, " mean ");
    p = put_dec(p, (uint32_t)(rows ? cost_sum / rows : 0));
    p = put_str(p, "\n");
#endif
    *p = 0;
    semihost_write0(line);
    return 0;
}
