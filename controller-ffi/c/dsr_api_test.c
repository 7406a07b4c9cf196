/*
 * dsr_api_test: every status code of the C API provoked from C, through the header as a
 * C99 integrator compiles it. Exit 0 when every check holds; each failure is printed.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "dsr_controller.h"

static int failures, checks;

#define CHECK(cond)                                                           \
    do {                                                                      \
        checks++;                                                             \
        if (!(cond)) {                                                        \
            failures++;                                                       \
            fprintf(stderr, "%s:%d: FAILED: %s\n", __FILE__, __LINE__, #cond); \
        }                                                                     \
    } while (0)

static union {
    double d;
    unsigned char bytes[16384];
} storage;

static union {
    double d;
    unsigned char bytes[16384];
} storage32;

static void valid_sensors(dsr_sensors_f64 *s, double t) {
    /* The paper's capture configuration (controller::mission), at rest:
     * [0.3 m, 0.3 m, 10, 120, -60, -60, 60, 60, 60 deg]. */
    static const double d = 3.14159265358979323846 / 180.0;
    const double q[9] = {0.3, 0.3, 10 * d, 120 * d, -60 * d, -60 * d, 60 * d, 60 * d, 60 * d};
    memset(s, 0, sizeof *s);
    s->t = t;
    memcpy(s->q, q, sizeof q);
}

int main(void) {
    dsr_config cfg;
    dsr_config_error err;
    dsr_controller_f64 *c = NULL;
    dsr_controller_f32 *c32 = NULL;
    dsr_sensors_f64 s;
    dsr_output_f64 o;
    dsr_telemetry_f64 tel;
    double v;
    uint16_t key;
    char name[32];
    uint32_t counts[DSR_FAULT_COUNT];
    size_t size = dsr_storage_size_f64(), align = dsr_storage_align_f64();

    CHECK(dsr_version() == DSR_VERSION);
    {
        /* The build identity: static, complete, and the library's own version. */
        const dsr_build_identity *id = dsr_build_info();
        CHECK(id != NULL && id == dsr_build_info());
        CHECK(id->struct_size == sizeof *id && id->version == DSR_VERSION);
        CHECK(id->precisions == (DSR_PRECISION_F64 | DSR_PRECISION_F32));
        CHECK(id->commit != NULL && (strlen(id->commit) == 40u || !strcmp(id->commit, "unknown")));
        CHECK(id->target != NULL && strlen(id->target) > 0u);
        CHECK(id->math != NULL && !strncmp(id->math, "libm ", 5));
        CHECK(id->profile != NULL && (!strcmp(id->profile, "release") || !strcmp(id->profile, "debug")));
        printf("library %s, %s, %s, %s\n", id->commit, id->target, id->math, id->profile);
    }
    CHECK(size <= sizeof storage.bytes && align >= 8);

    /* Configuration: keys and values. */
    CHECK(dsr_config_init(NULL) == DSR_E_NULL);
    CHECK(dsr_config_init(&cfg) == DSR_OK && cfg.count == 0);
    CHECK(dsr_config_set(&cfg, 0x7FFF, 1.0) == DSR_E_UNKNOWN_KEY);
    CHECK(dsr_config_key_at(0, &key) == DSR_OK);
    CHECK(dsr_config_key_at(dsr_config_key_count(), &key) == DSR_E_INVALID_ARGUMENT);
    CHECK(dsr_config_key_name(0x0400, name, sizeof name) == DSR_OK && !strcmp(name, "funnel.mu0"));
    CHECK(dsr_config_get(&cfg, 0x0400, &v) == DSR_OK && v == 0.5);
    CHECK(dsr_config_set(&cfg, 0x0400, NAN) == DSR_E_NON_FINITE_VALUE);
    CHECK(dsr_config_set(&cfg, 0x0400, 0.4) == DSR_OK && cfg.count == 1);
    CHECK(dsr_config_set(&cfg, 0x0400, 0.45) == DSR_OK && cfg.count == 1);
    CHECK(dsr_config_get(&cfg, 0x0400, &v) == DSR_OK && v == 0.45);
    CHECK(dsr_config_init(&cfg) == DSR_OK);

    /* Init: null, misaligned, too small, invalid config (mu0 <= mu_inf). */
    CHECK(dsr_init_f64(NULL, size, &cfg, &err, &c) == DSR_E_NULL);
    CHECK(dsr_init_f64(storage.bytes, size, NULL, &err, &c) == DSR_E_NULL);
    CHECK(dsr_init_f64(storage.bytes, size, &cfg, &err, NULL) == DSR_E_NULL);
    CHECK(dsr_init_f64(storage.bytes + 4, size, &cfg, &err, &c) == DSR_E_MISALIGNED);
    CHECK(dsr_init_f64(storage.bytes, size - 1, &cfg, &err, &c) == DSR_E_STORAGE_TOO_SMALL);
    CHECK(dsr_config_set(&cfg, 0x0400, 0.001) == DSR_OK);
    CHECK(dsr_init_f64(storage.bytes, size, &cfg, &err, &c) == DSR_E_INVALID_CONFIG);
    CHECK(err.reason == DSR_CONFIG_REASON_INCONSISTENT && strstr(err.field, "funnel") != NULL);
    cfg.struct_size = 4;
    CHECK(dsr_init_f64(storage.bytes, size, &cfg, &err, &c) == DSR_E_STRUCT_SIZE);
    CHECK(dsr_config_init(&cfg) == DSR_OK);

    /* Not initialised: a zeroed storage is not a controller. */
    memset(storage.bytes, 0, sizeof storage.bytes);
    valid_sensors(&s, 0.0);
    CHECK(dsr_step_f64((dsr_controller_f64 *)(void *)storage.bytes, &s, &o) == DSR_E_NOT_INITIALIZED);

    CHECK(dsr_init_f64(storage.bytes, size, &cfg, &err, &c) == DSR_OK && c != NULL);
    /* An f64 controller is not an f32 one. */
    {
        dsr_sensors_f32 s32;
        dsr_output_f32 o32;
        memset(&s32, 0, sizeof s32);
        c32 = (dsr_controller_f32 *)(void *)c;
        CHECK(dsr_step_f32(c32, &s32, &o32) == DSR_E_NOT_INITIALIZED);
    }

    /* Step: null arguments, a valid step, NaN, time not advancing. */
    CHECK(dsr_step_f64(NULL, &s, &o) == DSR_E_NULL);
    CHECK(dsr_step_f64(c, NULL, &o) == DSR_E_NULL);
    CHECK(dsr_step_f64(c, &s, NULL) == DSR_E_NULL);
    CHECK(dsr_step_f64(c, &s, &o) == DSR_OK && o.mode == DSR_MODE_STANDBY && o.stage == DSR_STAGE_STABILIZE);
    valid_sensors(&s, 0.001);
    s.q[4] = NAN;
    memset(&o, 0xFF, sizeof o);
    CHECK(dsr_step_f64(c, &s, &o) == DSR_STEP_INPUT_NON_FINITE);
    CHECK((o.faults & DSR_FAULT_INPUT_NON_FINITE) && o.torques[0] == 0.0 && o.torques[6] == 0.0);
    valid_sensors(&s, 0.0);
    CHECK(dsr_step_f64(c, &s, &o) == DSR_STEP_REFUSED && (o.faults & DSR_FAULT_TIME_NOT_MONOTONIC));
    CHECK(dsr_fault_counts_f64(c, counts, DSR_FAULT_COUNT) == DSR_OK && counts[0] == 1 && counts[2] == 1);

    /* Telemetry: versioned struct size. */
    tel.struct_size = 8;
    CHECK(dsr_get_telemetry_f64(c, &tel) == DSR_E_STRUCT_SIZE);
    tel.struct_size = sizeof tel;
    CHECK(dsr_get_telemetry_f64(c, &tel) == DSR_OK && tel.struct_size == DSR_TELEMETRY_F64_V1_SIZE);

    /* Housekeeping and events (1.3): three steps so far, two refused; the queue holds the
     * first latch of INPUT_NON_FINITE and of TIME_NOT_MONOTONIC, oldest first, stamped with
     * the step count and the last taken step's time. */
    {
        dsr_housekeeping_f64 hk;
        dsr_event_f64 ev;
        hk.struct_size = 8;
        CHECK(dsr_get_housekeeping_f64(c, &hk) == DSR_E_STRUCT_SIZE);
        hk.struct_size = sizeof hk;
        CHECK(dsr_get_housekeeping_f64(c, &hk) == DSR_OK &&
              hk.struct_size == DSR_HOUSEKEEPING_F64_V1_SIZE);
        CHECK(hk.steps == 3u && hk.refused == 2u && hk.mode == DSR_MODE_STANDBY && hk.t == 0.0);
        CHECK(hk.latched == (DSR_FAULT_INPUT_NON_FINITE | DSR_FAULT_TIME_NOT_MONOTONIC));
        CHECK(hk.faults == DSR_FAULT_TIME_NOT_MONOTONIC && hk.refused_in_row == 2u);
        CHECK(hk.events_pending == 2u && hk.events_raised == 2u && hk.events_dropped == 0u);
        CHECK(dsr_pop_event_f64(c, NULL) == DSR_E_NULL);
        CHECK(dsr_pop_event_f64(c, &ev) == DSR_OK && ev.id == DSR_EVENT_FAULT_BASE + 0u &&
              ev.severity == DSR_SEVERITY_ERROR && ev.step == 2u && ev.t == 0.0 &&
              ev.arg == DSR_FAULT_INPUT_NON_FINITE);
        CHECK(dsr_pop_event_f64(c, &ev) == DSR_OK && ev.id == DSR_EVENT_FAULT_BASE + 2u &&
              ev.step == 3u);
        memset(&ev, 0xAB, sizeof ev);
        CHECK(dsr_pop_event_f64(c, &ev) == DSR_NO_EVENT && ev.id == 0xABABABABu);
    }

    /* Commands and reconfiguration. */
    CHECK(dsr_command_f64(c, 99) == DSR_E_INVALID_ARGUMENT);
    CHECK(dsr_command_f64(c, DSR_COMMAND_ENABLE) == DSR_OK);
    valid_sensors(&s, 1.6); /* past motor_start: Enable takes effect */
    CHECK(dsr_step_f64(c, &s, &o) == DSR_OK && o.mode == DSR_MODE_ACTIVE);
    CHECK(dsr_reconfigure_f64(c, &cfg, &err) == DSR_E_BUSY);
    CHECK(dsr_command_f64(c, DSR_COMMAND_DISABLE) == DSR_OK);
    CHECK(dsr_reconfigure_f64(c, &cfg, &err) == DSR_OK);
    CHECK(dsr_command_f64(c, DSR_COMMAND_SAFE) == DSR_OK);
    valid_sensors(&s, 1.7);
    CHECK(dsr_step_f64(c, &s, &o) == DSR_OK && o.mode == DSR_MODE_SAFE && o.torques[3] == 0.0);
    {
        /* The commands' trail ends: Disable (Active -> Standby), the configuration
         * loaded, Safe taken, the mode to Safe (critical), SAFE_MODE latched. */
        dsr_event_f64 ev;
        dsr_event_f64 last[5];
        memset(last, 0, sizeof last);
        while (dsr_pop_event_f64(c, &ev) == DSR_OK) {
            memmove(last, last + 1, sizeof last - sizeof last[0]);
            last[4] = ev;
        }
        CHECK(last[0].id == DSR_EVENT_MODE_CHANGED &&
              last[0].arg == (DSR_MODE_ACTIVE | DSR_MODE_STANDBY << 8));
        CHECK(last[1].id == DSR_EVENT_CONFIG_LOADED && last[2].id == DSR_EVENT_COMMAND_ACCEPTED &&
              last[2].arg == DSR_COMMAND_SAFE);
        CHECK(last[3].id == DSR_EVENT_MODE_CHANGED && last[3].severity == DSR_SEVERITY_CRITICAL &&
              last[3].arg == (DSR_MODE_STANDBY | DSR_MODE_SAFE << 8));
        CHECK(last[4].id == DSR_EVENT_FAULT_BASE + 8u && last[4].severity == DSR_SEVERITY_CRITICAL);
    }

    /* Safe mode is left only on command: Enable is ignored in Safe; after Reset, and after
     * Disable then a configuration load, the controller stays in Standby (zero torques)
     * past motor_start until an explicit Enable. Auto-enable acts once, from the initial
     * Standby, which a configuration load before the start does not end. */
    CHECK(dsr_command_f64(c, DSR_COMMAND_ENABLE) == DSR_OK);
    valid_sensors(&s, 1.701);
    CHECK(dsr_step_f64(c, &s, &o) == DSR_OK && o.mode == DSR_MODE_SAFE);
    CHECK(dsr_command_f64(c, DSR_COMMAND_RESET) == DSR_OK);
    {
        int standby = 1, k;
        for (k = 0; k < 300; k++) {
            valid_sensors(&s, 1.702 + 0.001 * k);
            standby &= dsr_step_f64(c, &s, &o) == DSR_OK && o.mode == DSR_MODE_STANDBY &&
                       o.torques[0] == 0.0 && o.torques[6] == 0.0;
        }
        CHECK(standby);
    }
    CHECK(dsr_command_f64(c, DSR_COMMAND_ENABLE) == DSR_OK);
    valid_sensors(&s, 2.1);
    CHECK(dsr_step_f64(c, &s, &o) == DSR_OK && o.mode == DSR_MODE_ACTIVE);
    CHECK(dsr_command_f64(c, DSR_COMMAND_DISABLE) == DSR_OK);
    CHECK(dsr_reconfigure_f64(c, &cfg, &err) == DSR_OK);
    valid_sensors(&s, 2.2);
    CHECK(dsr_step_f64(c, &s, &o) == DSR_OK && o.mode == DSR_MODE_STANDBY);
    CHECK(dsr_command_f64(c, DSR_COMMAND_ENABLE) == DSR_OK);
    valid_sensors(&s, 2.201);
    CHECK(dsr_step_f64(c, &s, &o) == DSR_OK && o.mode == DSR_MODE_ACTIVE);
    /* A fresh controller, its table loaded before the start: auto-enable at motor_start. */
    CHECK(dsr_init_f64(storage.bytes, sizeof storage.bytes, &cfg, &err, &c) == DSR_OK);
    CHECK(dsr_reconfigure_f64(c, &cfg, &err) == DSR_OK);
    valid_sensors(&s, 1.5);
    CHECK(dsr_step_f64(c, &s, &o) == DSR_OK && o.mode == DSR_MODE_ACTIVE);

    /* Time plausibility (issue 19): driving since 1.5 s, at 1.6 s the clock jumps to 24 s,
     * to 1e300 s, then goes back to 1.0 s: each step refused with zero torques, the mode
     * kept; the next plausible frame (1.601 s) is controlled, its torques within the bound
     * that the undisturbed steps before it set. */
    {
        static const double jumps[3] = {24.0, 1e300, 1.0};
        static const uint32_t bits[3] = {DSR_FAULT_TIME_JUMP, DSR_FAULT_TIME_JUMP,
                                         DSR_FAULT_TIME_NOT_MONOTONIC};
        double peak = 0.0;
        int active = 1, k, i;
        for (k = 1; k <= 100; k++) {
            valid_sensors(&s, 1.5 + 0.001 * k);
            active &= dsr_step_f64(c, &s, &o) == DSR_OK && o.mode == DSR_MODE_ACTIVE;
            for (i = 0; i < 7; i++) {
                double a = o.torques[i] < 0.0 ? -o.torques[i] : o.torques[i];
                peak = a > peak ? a : peak;
            }
        }
        CHECK(active && peak > 0.0);
        for (k = 0; k < 3; k++) {
            valid_sensors(&s, jumps[k]);
            memset(&o, 0xFF, sizeof o);
            CHECK(dsr_step_f64(c, &s, &o) == DSR_STEP_REFUSED && (o.faults & bits[k]));
            CHECK(o.mode == DSR_MODE_ACTIVE && o.torques[0] == 0.0 && o.torques[3] == 0.0 &&
                  o.torques[6] == 0.0);
        }
        CHECK(dsr_fault_counts_f64(c, counts, DSR_FAULT_COUNT) == DSR_OK && counts[11] == 2);
        valid_sensors(&s, 1.601);
        CHECK(dsr_step_f64(c, &s, &o) == DSR_OK && o.mode == DSR_MODE_ACTIVE);
        for (i = 0; i < 7; i++) {
            CHECK(o.torques[i] <= 2.0 * peak && -o.torques[i] <= 2.0 * peak);
        }
    }

    /* The counted step (since 1.3): time k * dt, sensors->t not read (NaN here), the time
     * checks on integers. Driving: a missed cycle (1602 -> 1604) is flagged
     * DSR_FAULT_OFF_PERIOD, counted and taken (DSR_OK, torques); a count that does not
     * advance, or advances more than time_jump (20) while Active, is refused. */
    {
        uint32_t off;
        valid_sensors(&s, NAN);
        CHECK(dsr_fault_counts_f64(c, counts, DSR_FAULT_COUNT) == DSR_OK);
        off = counts[14];
        CHECK(dsr_step_at_f64(c, 1602u, &s, &o) == DSR_OK && o.faults == 0u);
        CHECK(dsr_step_at_f64(c, 1604u, &s, &o) == DSR_OK && o.faults == DSR_FAULT_OFF_PERIOD);
        CHECK(o.mode == DSR_MODE_ACTIVE && o.torques[3] != 0.0);
        CHECK(dsr_step_at_f64(c, 1604u, &s, &o) == DSR_STEP_REFUSED &&
              (o.faults & DSR_FAULT_TIME_NOT_MONOTONIC));
        CHECK(dsr_step_at_f64(c, 1625u, &s, &o) == DSR_STEP_REFUSED &&
              (o.faults & DSR_FAULT_TIME_JUMP) && o.torques[3] == 0.0);
        CHECK(dsr_step_at_f64(c, 1605u, &s, &o) == DSR_OK && o.faults == 0u);
        CHECK(dsr_step_at_f64(NULL, 1606u, &s, &o) == DSR_E_NULL);
        CHECK(dsr_fault_counts_f64(c, counts, DSR_FAULT_COUNT) == DSR_OK && counts[14] == off + 1u);
    }

    /* No precision cliff in float: from k = 16,384,000 (t = 16,384 s, where one period is
     * below the resolution of a float time) 3,000 counted steps, none refused or off
     * period; the same through dsr_step_f32 with t = k * dt refuses about half. */
    {
        dsr_controller_f32 *f = NULL;
        dsr_sensors_f32 s32;
        dsr_output_f32 o32;
        const uint64_t k0 = 16384000u;
        uint64_t k;
        int i, taken = 1, refused = 0;
        CHECK(dsr_config_init(&cfg) == DSR_OK);
        CHECK(dsr_storage_size_f32() <= sizeof storage32.bytes);
        CHECK(dsr_init_f32(storage32.bytes, sizeof storage32.bytes, &cfg, &err, &f) == DSR_OK);
        valid_sensors(&s, 0.0);
        memset(&s32, 0, sizeof s32);
        for (i = 0; i < 9; i++) s32.q[i] = (float)s.q[i];
        for (k = k0; k < k0 + 3000u; k++) {
            taken &= dsr_step_at_f32(f, k, &s32, &o32) == DSR_OK && o32.mode != DSR_MODE_SAFE &&
                     !(o32.faults & DSR_FAULT_OFF_PERIOD);
        }
        CHECK(taken && o32.mode == DSR_MODE_ACTIVE);
        CHECK(dsr_init_f32(storage32.bytes, sizeof storage32.bytes, &cfg, &err, &f) == DSR_OK);
        for (k = k0; k < k0 + 3000u; k++) {
            s32.t = (float)k * 0.001f;
            refused += dsr_step_f32(f, &s32, &o32) == DSR_STEP_REFUSED;
        }
        CHECK(refused > 1000 && o32.mode != DSR_MODE_SAFE);
        printf("dsr_api_test: f32 at 16,384 s, 3000 steps: counted 0 refused, float time %d refused\n",
               refused);
    }

    /* The flight sensor suite (1.4): encoders, gyro and star tracker instead of the full
     * state; the navigation's estimate with its deviations; `fresh` bits checked. Held at
     * the capture configuration, the estimate is the encoders' reading (no offset known
     * yet) and the attitude the star tracker's. */
    {
        dsr_controller_f64 *n = NULL;
        dsr_measurements_f64 m;
        dsr_navigation_f64 nav;
        uint64_t k;
        int i, ok = 1;
        CHECK(dsr_config_init(&cfg) == DSR_OK);
        /* Beyond the star tracker's delay ring: refused at init, the key named. */
        CHECK(dsr_config_set(&cfg, DSR_KEY_NAV_STAR_LATENCY, 256.0) == DSR_OK);
        CHECK(dsr_init_f64(storage.bytes, size, &cfg, &err, &n) == DSR_E_INVALID_CONFIG &&
              !strcmp(err.field, "nav.star_latency"));
        CHECK(dsr_config_set(&cfg, DSR_KEY_NAV_STAR_LATENCY, 0.0) == DSR_OK);
        CHECK(dsr_init_f64(storage.bytes, size, &cfg, &err, &n) == DSR_OK);
        valid_sensors(&s, 0.0);
        memset(&m, 0, sizeof m);
        m.star = s.q[2];
        for (i = 0; i < 6; i++) m.encoders[i] = s.q[3 + i];
        m.fresh = DSR_FRESH_ALL & ~DSR_FRESH_CAMERA;
        CHECK(dsr_step_flight_at_f64(n, 0u, NULL, &o) == DSR_E_NULL);
        m.fresh = 0x0400u;
        CHECK(dsr_step_flight_at_f64(n, 0u, &m, &o) == DSR_E_OUT_OF_RANGE);
        m.fresh = DSR_FRESH_ALL & ~DSR_FRESH_CAMERA;
        for (k = 0u; k < 100u; k++) ok &= dsr_step_flight_at_f64(n, k, &m, &o) == DSR_OK;
        CHECK(ok && o.mode == DSR_MODE_STANDBY);
        nav.struct_size = 8;
        CHECK(dsr_get_navigation_f64(n, &nav) == DSR_E_STRUCT_SIZE);
        nav.struct_size = sizeof nav;
        CHECK(dsr_get_navigation_f64(n, &nav) == DSR_OK &&
              nav.struct_size == DSR_NAVIGATION_F64_V1_SIZE);
        /* The paper's capture configuration is not closed (its rounded mount angles leave
         * 1.8 mm): the closure reads part of it as offsets and moves the joints a little;
         * the closed-loop flight through this function is tests/flight.rs. */
        for (i = 0; i < 6; i++) ok &= fabs(nav.joints[i] - s.q[3 + i]) < 0.05;
        CHECK(ok && fabs(nav.attitude[0] - s.q[2]) < 1e-12);
        CHECK(nav.offset_std[0] > 0.0 && nav.attitude_std[0] > 0.0);
    }

    printf("dsr_api_test: %d checks, %d failed\n", checks, failures);
    return failures ? 1 : 0;
}
