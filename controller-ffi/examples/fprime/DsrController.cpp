// DsrController.cpp: see DsrController.hpp.
#include "DsrController.hpp"

#include <cstring>

DsrController::DsrController() : m_ctl(0), m_telemetry_every(10), m_cycles(0), m_refused(0) {
    std::memset(m_storage, 0, sizeof m_storage);
    dsr_config_init(&m_params);
}

bool DsrController::configure(U32 telemetry_every) {
    dsr_config_error err;
    m_telemetry_every = telemetry_every;
    if ((dsr_version() >> 16) != DSR_VERSION_MAJOR || dsr_storage_size_f64() > sizeof m_storage ||
        dsr_storage_align_f64() > 8) {
        log_FATAL_InitFailed(DSR_E_STORAGE_TOO_SMALL);
        return false;
    }
    const dsr_status st = dsr_init_f64(m_storage, sizeof m_storage, &m_params, &err, &m_ctl);
    if (st != DSR_OK) {
        log_FATAL_InitFailed(st);
        return false;
    }
    return true;
}

void DsrController::schedIn_handler(NATIVE_INT_TYPE portNum, U32 context) {
    (void)portNum;
    (void)context;
    DsrSensors in;
    DsrTorques out;
    dsr_output_f64 o;
    std::memset(&out, 0, sizeof out);
    if (!sensorsIn_out(0, in)) {
        // No sample this cycle: zero torques (the controller's safe output).
        torquesOut_out(0, out);
        return;
    }
    dsr_sensors_f64 s;
    s.t = in.t;
    std::memcpy(s.q, in.q, sizeof s.q);
    std::memcpy(s.qd, in.qd, sizeof s.qd);
    s.fe = in.fe;
    const dsr_status st = dsr_step_f64(m_ctl, &s, &o);
    if (st >= 0) {
        std::memcpy(out.tau, o.torques, sizeof out.tau);
        out.mode = o.mode;
    }
    out.status = static_cast<U32>(st);
    if (st != DSR_OK) {
        m_refused++;
        log_WARNING_HI_SensorsRefused(st, st > 0 ? o.faults : 0u);
    }
    torquesOut_out(0, out);
    // The controller's events of this step: info as activity, the rest as warnings.
    dsr_event_f64 ev;
    while (dsr_pop_event_f64(m_ctl, &ev) == DSR_OK) {
        if (ev.severity == DSR_SEVERITY_INFO)
            log_ACTIVITY_HI_ControllerEvent(ev.id, ev.arg);
        else
            log_WARNING_HI_ControllerAlarm(ev.id, ev.severity, ev.arg);
    }
    if (m_telemetry_every != 0 && ++m_cycles % m_telemetry_every == 0) {
        dsr_telemetry_f64 tel;
        std::memset(&tel, 0, sizeof tel);
        tel.struct_size = sizeof tel;
        if (dsr_get_telemetry_f64(m_ctl, &tel) == DSR_OK) tlmWrite_FunnelMu(tel.mu);
        tlmWrite_Mode(out.mode);
        tlmWrite_RefusedSteps(m_refused);
    }
}

void DsrController::cmdIn(FwOpcodeType opCode, U32 cmdSeq, U32 arg_key, F64 arg_value) {
    uint32_t command;
    switch (opCode) {
    case OPCODE_ENABLE: command = DSR_COMMAND_ENABLE; break;
    case OPCODE_DISABLE: command = DSR_COMMAND_DISABLE; break;
    case OPCODE_RESET: command = DSR_COMMAND_RESET; break;
    case OPCODE_SAFE: command = DSR_COMMAND_SAFE; break;
    case OPCODE_SET_PARAM: parameterUpdated(arg_key, arg_value, opCode, cmdSeq); return;
    default: cmdResponse_out(opCode, cmdSeq, Fw::CmdResponse::INVALID_OPCODE); return;
    }
    cmdResponse_out(opCode, cmdSeq,
                    dsr_command_f64(m_ctl, command) == DSR_OK ? Fw::CmdResponse::OK
                                                              : Fw::CmdResponse::VALIDATION_ERROR);
}

void DsrController::parameterUpdated(U32 key, F64 value, FwOpcodeType opCode, U32 cmdSeq) {
    dsr_config next = m_params;
    dsr_config_error err;
    if (key > 0xFFFFu || dsr_config_set(&next, static_cast<uint16_t>(key), value) != DSR_OK) {
        cmdResponse_out(opCode, cmdSeq, Fw::CmdResponse::VALIDATION_ERROR);
        return;
    }
    const dsr_status st = dsr_reconfigure_f64(m_ctl, &next, &err);
    if (st == DSR_E_BUSY) {
        // Kept for the next Disable; the old table keeps flying.
        log_WARNING_LO_ReconfigureBusy();
        cmdResponse_out(opCode, cmdSeq, Fw::CmdResponse::EXECUTION_ERROR);
        return;
    }
    if (st != DSR_OK) {
        cmdResponse_out(opCode, cmdSeq, Fw::CmdResponse::VALIDATION_ERROR);
        return;
    }
    m_params = next;
    cmdResponse_out(opCode, cmdSeq, Fw::CmdResponse::OK);
}
