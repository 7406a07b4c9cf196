/*
 * The controller on the Cortex-M4F from C: a bare-metal C main (arm-none-eabi-gcc, no C
 * library) linked with libcontroller_ffi.a built for thumbv7em-none-eabihf, run under
 * QEMU mps2-an386. Steps the recorded mission inputs (firmware/data/mission.bin, the
 * firmware harness's windows) through the C API and prints the output checksum
 * (mission.h), which .ci/c-api.sh compares with the Rust firmware's (firmware
 * src/bin/replay.rs) and the host's.
 *
 * Built twice: -DSCALAR_f64 (software double precision) and -DSCALAR_f32 (the FPU).
 */
#include <stddef.h>
#include <stdint.h>

#include "dsr_controller.h"
#include "mission.h"
#include "semihost.h"

extern const unsigned char mission_table[], mission_table_end[];

/* Caller-provided storage, in .bss. */
static union {
    double d;
    uint64_t u;
    unsigned char bytes[8192];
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

#if defined(SCALAR_f32)
#define SCALAR_NAME "f32"
typedef dsr_controller_f32 ctl_t;
typedef dsr_sensors_f32 sensors_t;
typedef dsr_output_f32 output_t;
#define STORAGE_SIZE dsr_storage_size_f32
#define STORAGE_ALIGN dsr_storage_align_f32
#define INIT dsr_init_f32
#define STEP dsr_step_f32
#define SENSORS mission_sensors_f32
#define CHECKSUM checksum_step_f32
#else
#define SCALAR_NAME "f64"
typedef dsr_controller_f64 ctl_t;
typedef dsr_sensors_f64 sensors_t;
typedef dsr_output_f64 output_t;
#define STORAGE_SIZE dsr_storage_size_f64
#define STORAGE_ALIGN dsr_storage_align_f64
#define INIT dsr_init_f64
#define STEP dsr_step_f64
#define SENSORS mission_sensors_f64
#define CHECKSUM checksum_step_f64
#endif

int main(void) {
    char line[160], *p;
    dsr_config cfg;
    dsr_config_error err;
    ctl_t *c = 0;
    size_t rows = (size_t)(mission_table_end - mission_table) / MISSION_ROW_BYTES, k;
    uint32_t counts[3] = {0, 0, 0};
    uint64_t sum = CHECKSUM_INIT;
    dsr_status st;

    if (dsr_version() >> 16 != DSR_VERSION_MAJOR || STORAGE_SIZE() > sizeof storage.bytes ||
        (uintptr_t)storage.bytes % STORAGE_ALIGN() != 0) {
        semihost_write0("m4f: library version or storage mismatch\n");
        return 1;
    }
    dsr_config_init(&cfg);
    st = INIT(storage.bytes, sizeof storage.bytes, &cfg, &err, &c);
    if (st != DSR_OK) {
        semihost_write0("m4f: init refused the paper configuration\n");
        return 1;
    }
    for (k = 0; k < rows; k++) {
        sensors_t s;
        output_t o;
        SENSORS(mission_table, MISSION_WINDOWS, k, &s);
        st = STEP(c, &s, &o);
        if (st < 0 || st > 2) {
            semihost_write0("m4f: step refused the call\n");
            return 1;
        }
        counts[st]++;
        sum = CHECKSUM(sum, st, &o);
    }
    p = put_str(line, "m4f C " SCALAR_NAME ": steps ");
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
    *p = 0;
    semihost_write0(line);
    return 0;
}
