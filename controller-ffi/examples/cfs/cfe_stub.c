/*
 * cfe_stub.c: a test world for dsr_app.c behind cfe_stub.h (not cFE). The software bus
 * delivers, per 1 ms cycle, the recorded mission's sensor packet (firmware/data/
 * mission.bin, its first window: t = 1.450 s on, so the auto-enable at 1.5 s is seen),
 * a housekeeping request every 100 cycles and a scripted ground's commands; it records
 * the packets the app publishes and checks them against the controller's documented
 * behaviour (docs/C-API.md, docs/CONTROLLER.md "Modes"):
 *   auto-enable at motor_start; SAFE -> zero torques, Enable ignored in Safe; RESET ->
 *   Standby (zero torques) until the next ENABLE; every step accepted; every command
 *   counted, the invalid one as an error.
 * Usage: cfs_dsr_app MISSION.BIN [STEPS]   (default 500, at most 1500). Exit 0 when all hold.
 */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dsr_app_msg.h"
#include "mission.h"

void DSR_APP_Main(void);

/* The ground's script: before cycle `at`, command `code` (function code, payload). */
static const struct {
    size_t at;
    uint16_t cc;
    uint32_t command;
} script[] = {
    {200, DSR_APP_MODE_CC, DSR_COMMAND_SAFE},
    {205, DSR_APP_MODE_CC, DSR_COMMAND_ENABLE}, /* ignored in Safe */
    {210, DSR_APP_MODE_CC, DSR_COMMAND_RESET},
    {250, DSR_APP_MODE_CC, 99u}, /* invalid: counted as an error */
    {260, DSR_APP_NOOP_CC, 0u},
    {300, DSR_APP_MODE_CC, DSR_COMMAND_ENABLE},
};
#define SCRIPT_LEN (sizeof script / sizeof script[0])

static struct {
    const unsigned char *table;
    size_t steps, cycle, next_script, phase; /* phase: 0 commands, 1 HK, 2 sensors */
    unsigned long ctl_events; /* the controller's events the app forwarded */
    int exiting, subscribed;
    uint32_t exit_status;
    CFE_SB_Buffer_t buf;
    DSR_APP_TorquePkt_t *torques; /* one per cycle */
    size_t torque_count, hk_count;
    DSR_APP_HkTlm_t last_hk;
} w;

int CFE_ES_RunLoop(uint32_t *run_status) {
    if (*run_status != CFE_ES_RunStatus_APP_RUN) return 0;
    if (w.cycle >= w.steps) {
        *run_status = CFE_ES_RunStatus_APP_EXIT;
        return 0;
    }
    return 1;
}

void CFE_ES_ExitApp(uint32_t run_status) {
    w.exiting = 1;
    w.exit_status = run_status;
}

CFE_Status_t CFE_SB_CreatePipe(CFE_SB_PipeId_t *pipe, uint16_t depth, const char *name) {
    (void)depth;
    (void)name;
    *pipe = 1;
    return CFE_SUCCESS;
}

CFE_Status_t CFE_SB_Subscribe(CFE_SB_MsgId_t msg_id, CFE_SB_PipeId_t pipe) {
    (void)msg_id;
    if (pipe != 1) return -1;
    w.subscribed++;
    return CFE_SUCCESS;
}

CFE_Status_t CFE_SB_ReceiveBuffer(CFE_SB_Buffer_t **buf, CFE_SB_PipeId_t pipe, int32_t timeout_ms) {
    (void)timeout_ms;
    if (pipe != 1 || w.subscribed != 3) return -3;
    memset(&w.buf, 0, sizeof w.buf);
    *buf = &w.buf;
    for (;;) {
        if (w.cycle >= w.steps) return CFE_SB_TIME_OUT;
        if (w.phase == 0) { /* the ground's commands due before this cycle */
            if (w.next_script < SCRIPT_LEN && script[w.next_script].at == w.cycle) {
                DSR_APP_ModeCmd_t *cmd = (DSR_APP_ModeCmd_t *)(void *)w.buf.bytes;
                cmd->hdr.msg_id = DSR_APP_CMD_MID;
                cmd->hdr.function_code = script[w.next_script].cc;
                cmd->hdr.length = (uint16_t)sizeof *cmd;
                cmd->command = script[w.next_script].command;
                w.next_script++;
                return CFE_SUCCESS;
            }
            w.phase = 1;
        }
        if (w.phase == 1) { /* the cycle's sensor packet */
            DSR_APP_SensorPkt_t *pkt = (DSR_APP_SensorPkt_t *)(void *)w.buf.bytes;
            pkt->hdr.msg_id = DSR_APP_SENSOR_MID;
            pkt->hdr.length = (uint16_t)sizeof *pkt;
            mission_sensors_f64(w.table, MISSION_WINDOWS, w.cycle, &pkt->sensors);
            w.phase = 2;
            return CFE_SUCCESS;
        }
        /* End of the cycle: every 100th, the scheduler's housekeeping request. */
        w.phase = 0;
        if (w.cycle++ % 100 == 99) {
            w.buf.hdr.msg_id = DSR_APP_SEND_HK_MID;
            w.buf.hdr.length = (uint16_t)sizeof w.buf.hdr;
            return CFE_SUCCESS;
        }
    }
}

CFE_Status_t CFE_SB_TransmitMsg(const CFE_MSG_Header_t *msg, int increment_sequence) {
    (void)increment_sequence;
    if (msg->msg_id == DSR_APP_TORQUE_MID && msg->length == sizeof(DSR_APP_TorquePkt_t) &&
        w.torque_count < w.steps) {
        memcpy(&w.torques[w.torque_count++], msg, sizeof(DSR_APP_TorquePkt_t));
    } else if (msg->msg_id == DSR_APP_HK_TLM_MID && msg->length == sizeof(DSR_APP_HkTlm_t)) {
        memcpy(&w.last_hk, msg, sizeof w.last_hk);
        w.hk_count++;
    } else {
        return -4;
    }
    return CFE_SUCCESS;
}

CFE_Status_t CFE_EVS_SendEvent(uint16_t event_id, uint16_t event_type, const char *fmt, ...) {
    va_list ap;
    if (event_id >= DSR_APP_CTL_EID_BASE)
        w.ctl_events++;
    printf("EVS %s %u: ",
           event_type == CFE_EVS_EventType_CRITICAL ? "CRITICAL"
           : event_type == CFE_EVS_EventType_ERROR  ? "ERROR"
                                                    : "INFO",
           (unsigned)event_id);
    va_start(ap, fmt);
    vprintf(fmt, ap);
    va_end(ap);
    printf("\n");
    return CFE_SUCCESS;
}

/* The mode each cycle must end in, from the script and the documented rules. */
static uint32_t expected_mode(size_t cycle) {
    double t = (double)mission_step_index(MISSION_WINDOWS, cycle) * MISSION_DT;
    if (cycle >= 300) return DSR_MODE_ACTIVE;
    if (cycle >= 210) return DSR_MODE_STANDBY; /* after Reset: until the Enable at 300 */
    if (cycle >= 200) return DSR_MODE_SAFE;
    return t >= 1.5 ? DSR_MODE_ACTIVE : DSR_MODE_STANDBY;
}

int main(int argc, char **argv) {
    FILE *f;
    long size;
    unsigned char *table;
    size_t k, wrong_mode = 0, not_zero = 0, refused = 0, active = 0;
    int ok;
    if (argc < 2 || argc > 3) {
        fprintf(stderr, "usage: %s MISSION.BIN [STEPS]\n", argv[0]);
        return 2;
    }
    w.steps = argc == 3 ? (size_t)strtoul(argv[2], NULL, 10) : 500;
    if (w.steps < 301 || w.steps > mission_windows[0][1]) {
        fprintf(stderr, "STEPS: 301 to %u (the script's last command is at 300)\n",
                (unsigned)mission_windows[0][1]);
        return 2;
    }
    f = fopen(argv[1], "rb");
    if (!f || fseek(f, 0, SEEK_END) != 0 || (size = ftell(f)) < 0 || fseek(f, 0, SEEK_SET) != 0 ||
        (size_t)size < w.steps * MISSION_ROW_BYTES) {
        fprintf(stderr, "%s: cannot read %lu rows\n", argv[1], (unsigned long)w.steps);
        return 1;
    }
    table = malloc((size_t)size);
    w.torques = calloc(w.steps, sizeof *w.torques);
    if (!table || !w.torques || fread(table, 1, (size_t)size, f) != (size_t)size) return 1;
    fclose(f);
    w.table = table;

    DSR_APP_Main();

    for (k = 0; k < w.torque_count; k++) {
        const DSR_APP_TorquePkt_t *p = &w.torques[k];
        size_t i;
        int zero = 1;
        for (i = 0; i < 7; i++) zero &= p->out.torques[i] == 0.0;
        refused += p->status != DSR_OK;
        active += p->out.mode == DSR_MODE_ACTIVE;
        if (p->out.mode != expected_mode(k)) {
            if (wrong_mode++ < 5)
                fprintf(stderr, "cycle %lu: mode %u, expected %u\n", (unsigned long)k,
                        (unsigned)p->out.mode, (unsigned)expected_mode(k));
        }
        not_zero += p->out.mode != DSR_MODE_ACTIVE && !zero;
    }
    ok = w.exiting && w.exit_status == CFE_ES_RunStatus_APP_EXIT && w.torque_count == w.steps &&
         wrong_mode == 0 && not_zero == 0 && refused == 0 && w.hk_count == w.steps / 100 &&
         w.last_hk.cmd_count == 5 && w.last_hk.cmd_error_count == 1 &&
         w.last_hk.steps == (w.steps / 100) * 100 && w.last_hk.mode == DSR_MODE_ACTIVE &&
         w.last_hk.ctl_steps == w.last_hk.steps && w.last_hk.events_dropped == 0 &&
         w.ctl_events > 0 && w.ctl_events <= w.last_hk.events_raised;
    printf("cfs_dsr_app: %lu cycles, %lu torque packets (%lu active, %lu refused), %lu HK "
           "(commands %u, errors %u), %lu controller events, modes %s, non-active zero "
           "torques %s: %s\n",
           (unsigned long)w.steps, (unsigned long)w.torque_count, (unsigned long)active,
           (unsigned long)refused, (unsigned long)w.hk_count, (unsigned)w.last_hk.cmd_count,
           (unsigned)w.last_hk.cmd_error_count, w.ctl_events, wrong_mode ? "WRONG" : "as documented",
           not_zero ? "NO" : "yes", ok ? "OK" : "FAIL");
    free(table);
    free(w.torques);
    return ok ? 0 : 1;
}
