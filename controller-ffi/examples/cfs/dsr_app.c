/*
 * dsr_app.c: the controller as a cFS application (docs/C-API.md, "Embedding in NASA
 * cFS"), in the pattern of nasa/sample_app: init (events, pipe, subscriptions, the
 * configuration table, the controller in static storage), then a run loop that pends on
 * the pipe with a bounded wait and dispatches on the message id. Built against
 * cfe_stub.h here; against cfe.h in a cFS build.
 */
#include <string.h>

#include "dsr_app_msg.h"

#define DSR_APP_PIPE_DEPTH 32
#define DSR_APP_TIMEOUT_MS 10 /* bounded wait: CFE_ES_RunLoop is checked at least this often */

/* Event ids. */
enum {
    DSR_APP_INIT_EID = 1,
    DSR_APP_INIT_ERR_EID,
    DSR_APP_CMD_EID,
    DSR_APP_CMD_ERR_EID,
    DSR_APP_STEP_REFUSED_EID,
    DSR_APP_STEP_ERR_EID,
    DSR_APP_PIPE_ERR_EID
};

/* The application's global data, as cFS apps keep it (one instance; the library itself
 * has no global state). The controller's storage is static and aligned. */
static struct {
    uint32_t run_status;
    CFE_SB_PipeId_t pipe;
    dsr_config table; /* the configuration table image (CFE_TBL in a cFS build) */
    union {
        double align;
        unsigned char bytes[16384];
    } storage;
    dsr_controller_f64 *ctl;
    DSR_APP_HkTlm_t hk;
    uint32_t refused_events; /* filtered: the first few refusals only */
} g;

static void send_hk(void) {
    dsr_telemetry_f64 tel;
    dsr_housekeeping_f64 hk;
    memset(&hk, 0, sizeof hk);
    hk.struct_size = (uint32_t)sizeof hk;
    if (dsr_get_housekeeping_f64(g.ctl, &hk) == DSR_OK) {
        g.hk.stage = hk.stage;
        g.hk.latched = hk.latched;
        g.hk.events_raised = hk.events_raised;
        g.hk.events_dropped = hk.events_dropped;
        g.hk.ctl_steps = hk.steps;
        g.hk.ctl_refused = hk.refused;
        g.hk.t = hk.t;
    }
    memset(&tel, 0, sizeof tel);
    tel.struct_size = (uint32_t)sizeof tel;
    if (dsr_get_telemetry_f64(g.ctl, &tel) == DSR_OK) {
        g.hk.mu = tel.mu;
        g.hk.fe = tel.fe;
        g.hk.fd = tel.fd;
    }
    (void)dsr_fault_counts_f64(g.ctl, g.hk.fault_counts, DSR_FAULT_COUNT);
    g.hk.hdr.msg_id = DSR_APP_HK_TLM_MID;
    g.hk.hdr.length = (uint16_t)sizeof g.hk;
    (void)CFE_SB_TransmitMsg(&g.hk.hdr, 1);
}

static void process_command(const CFE_SB_Buffer_t *buf) {
    const DSR_APP_ModeCmd_t *cmd = (const DSR_APP_ModeCmd_t *)(const void *)buf;
    switch (buf->hdr.function_code) {
    case DSR_APP_NOOP_CC:
        g.hk.cmd_count++;
        (void)CFE_EVS_SendEvent(DSR_APP_CMD_EID, CFE_EVS_EventType_INFORMATION, "no-op");
        return;
    case DSR_APP_MODE_CC:
        if (buf->hdr.length >= sizeof *cmd && dsr_command_f64(g.ctl, cmd->command) == DSR_OK) {
            g.hk.cmd_count++;
            (void)CFE_EVS_SendEvent(DSR_APP_CMD_EID, CFE_EVS_EventType_INFORMATION,
                                    "mode command %u", (unsigned)cmd->command);
            return;
        }
        break;
    default:
        break;
    }
    g.hk.cmd_error_count++;
    (void)CFE_EVS_SendEvent(DSR_APP_CMD_ERR_EID, CFE_EVS_EventType_ERROR,
                            "invalid command: code %u, length %u",
                            (unsigned)buf->hdr.function_code, (unsigned)buf->hdr.length);
}

/* The controller's events since the last step, as this app's events (cFE EVS types). */
static void forward_events(void) {
    dsr_event_f64 ev;
    while (dsr_pop_event_f64(g.ctl, &ev) == DSR_OK) {
        uint16_t type = ev.severity == DSR_SEVERITY_INFO       ? CFE_EVS_EventType_INFORMATION
                        : ev.severity == DSR_SEVERITY_CRITICAL ? CFE_EVS_EventType_CRITICAL
                                                               : CFE_EVS_EventType_ERROR;
        (void)CFE_EVS_SendEvent((uint16_t)(DSR_APP_CTL_EID_BASE + ev.id), type,
                                "controller event %#06x arg %#x at step %lu (t = %.3f s)",
                                (unsigned)ev.id, (unsigned)ev.arg, (unsigned long)ev.step,
                                ev.t);
    }
}

static void process_sensors(const CFE_SB_Buffer_t *buf) {
    const DSR_APP_SensorPkt_t *pkt = (const DSR_APP_SensorPkt_t *)(const void *)buf;
    DSR_APP_TorquePkt_t tp;
    dsr_status st;
    memset(&tp, 0, sizeof tp);
    if (buf->hdr.length < sizeof *pkt) {
        g.hk.cmd_error_count++;
        return; /* the previous torques stay commanded by the actuator app's own timeout */
    }
    st = dsr_step_f64(g.ctl, &pkt->sensors, &tp.out);
    g.hk.steps++;
    if (st < 0) {
        /* A programming error: nothing computed; command zero torques. */
        memset(tp.out.torques, 0, sizeof tp.out.torques);
        (void)CFE_EVS_SendEvent(DSR_APP_STEP_ERR_EID, CFE_EVS_EventType_ERROR, "step: status %d",
                                (int)st);
    } else if (st > 0) {
        g.hk.refused_steps++;
        if (g.refused_events++ < 4)
            (void)CFE_EVS_SendEvent(DSR_APP_STEP_REFUSED_EID, CFE_EVS_EventType_ERROR,
                                    "sensors refused (status %d, faults %#x): safe output",
                                    (int)st, (unsigned)tp.out.faults);
    }
    g.hk.mode = tp.out.mode;
    forward_events();
    tp.status = st;
    tp.hdr.msg_id = DSR_APP_TORQUE_MID;
    tp.hdr.length = (uint16_t)sizeof tp;
    (void)CFE_SB_TransmitMsg(&tp.hdr, 1);
}

static CFE_Status_t app_init(void) {
    dsr_config_error err;
    dsr_status st;
    g.run_status = CFE_ES_RunStatus_APP_RUN;
    if ((dsr_version() >> 16) != DSR_VERSION_MAJOR) {
        (void)CFE_EVS_SendEvent(DSR_APP_INIT_ERR_EID, CFE_EVS_EventType_ERROR,
                                "library %#x, header %#x", (unsigned)dsr_version(),
                                (unsigned)DSR_VERSION);
        return -1;
    }
    if (CFE_SB_CreatePipe(&g.pipe, DSR_APP_PIPE_DEPTH, "DSR_APP_PIPE") != CFE_SUCCESS ||
        CFE_SB_Subscribe(DSR_APP_CMD_MID, g.pipe) != CFE_SUCCESS ||
        CFE_SB_Subscribe(DSR_APP_SEND_HK_MID, g.pipe) != CFE_SUCCESS ||
        CFE_SB_Subscribe(DSR_APP_SENSOR_MID, g.pipe) != CFE_SUCCESS)
        return -1;
    /* The table: the paper's configuration (CFE_TBL_Load of a dsr_config image here). */
    (void)dsr_config_init(&g.table);
    if (dsr_storage_size_f64() > sizeof g.storage.bytes ||
        ((uintptr_t)g.storage.bytes % dsr_storage_align_f64()) != 0) {
        (void)CFE_EVS_SendEvent(DSR_APP_INIT_ERR_EID, CFE_EVS_EventType_ERROR,
                                "storage: %u B needed", (unsigned)dsr_storage_size_f64());
        return -1;
    }
    st = dsr_init_f64(g.storage.bytes, sizeof g.storage.bytes, &g.table, &err, &g.ctl);
    if (st != DSR_OK) {
        (void)CFE_EVS_SendEvent(DSR_APP_INIT_ERR_EID, CFE_EVS_EventType_ERROR,
                                "table refused: status %d, field %s", (int)st, err.field);
        return st;
    }
    (void)CFE_EVS_SendEvent(DSR_APP_INIT_EID, CFE_EVS_EventType_INFORMATION,
                            "DSR_APP initialized, library %#x, storage %u B",
                            (unsigned)dsr_version(), (unsigned)dsr_storage_size_f64());
    return CFE_SUCCESS;
}

void DSR_APP_Main(void);
void DSR_APP_Main(void) {
    CFE_SB_Buffer_t *buf;
    CFE_Status_t st;
    if (app_init() != CFE_SUCCESS) g.run_status = CFE_ES_RunStatus_APP_ERROR;
    while (CFE_ES_RunLoop(&g.run_status)) {
        st = CFE_SB_ReceiveBuffer(&buf, g.pipe, DSR_APP_TIMEOUT_MS);
        if (st == CFE_SB_TIME_OUT) continue;
        if (st != CFE_SUCCESS) {
            (void)CFE_EVS_SendEvent(DSR_APP_PIPE_ERR_EID, CFE_EVS_EventType_ERROR,
                                    "pipe read error %d", (int)st);
            g.run_status = CFE_ES_RunStatus_APP_ERROR;
            continue;
        }
        switch (buf->hdr.msg_id) {
        case DSR_APP_SENSOR_MID: process_sensors(buf); break;
        case DSR_APP_CMD_MID: process_command(buf); break;
        case DSR_APP_SEND_HK_MID: send_hk(); break;
        default:
            g.hk.cmd_error_count++;
            break;
        }
    }
    CFE_ES_ExitApp(g.run_status);
}
