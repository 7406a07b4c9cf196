// FpTopology.cpp: a test topology for DsrController (not F Prime): a 1 kHz rate group
// (Svc::ActiveRateGroup's role: call each member's schedIn once per cycle) over the
// recorded mission (firmware/data/mission.bin, first window, t = 1.450 s on), a scripted
// ground sending commands and a parameter change, and the port, telemetry and event
// sinks. Checks the component's outputs against the documented behaviour
// (docs/C-API.md; docs/CONTROLLER.md "Modes"): auto-enable once at motor_start; a
// parameter change while Active refused (busy) and applied after DISABLE, which does not
// restart the motors; SAFE, then RESET: Standby until ENABLE.
// Usage: fprime_dsr_component MISSION.BIN [CYCLES]   (default 500, 400 to 1500).
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "DsrController.hpp"

extern "C" {
#include "mission.h"
}

namespace {

struct Step {
    U32 at;
    FwOpcodeType op;
    U32 key;
    F64 value;
    Fw::CmdResponse::T expect;
};
const Step script[] = {
    {100, DsrController::OPCODE_SET_PARAM, 0x0400, 0.5, Fw::CmdResponse::EXECUTION_ERROR},  // busy
    {200, DsrController::OPCODE_DISABLE, 0, 0, Fw::CmdResponse::OK},
    {210, DsrController::OPCODE_SET_PARAM, 0x0400, 0.5, Fw::CmdResponse::OK},
    {220, DsrController::OPCODE_SET_PARAM, 0x7FFF, 1.0, Fw::CmdResponse::VALIDATION_ERROR},
    {250, DsrController::OPCODE_ENABLE, 0, 0, Fw::CmdResponse::OK},
    {300, DsrController::OPCODE_SAFE, 0, 0, Fw::CmdResponse::OK},
    {310, DsrController::OPCODE_RESET, 0, 0, Fw::CmdResponse::OK},
    {320, DsrController::OPCODE_ENABLE, 0, 0, Fw::CmdResponse::OK},
    {330, 0x999, 0, 0, Fw::CmdResponse::INVALID_OPCODE},
};
const size_t script_len = sizeof script / sizeof script[0];

U32 expected_mode(U32 cycle) {
    if (cycle >= 320) return DSR_MODE_ACTIVE;
    if (cycle >= 310) return DSR_MODE_STANDBY;
    if (cycle >= 300) return DSR_MODE_SAFE;
    if (cycle >= 250) return DSR_MODE_ACTIVE;
    if (cycle >= 200) return DSR_MODE_STANDBY;  // Disable, then a parameter load: no restart
    return mission_step_index(MISSION_WINDOWS, cycle) >= 1500 ? DSR_MODE_ACTIVE : DSR_MODE_STANDBY;
}

class Topology : public DsrController {
  public:
    Topology(const unsigned char *table) : table_(table), cycle_(0), responses_wrong_(0),
        tlm_(0), events_(0), ctl_events_(0), fatal_(false) {}
    void run(U32 cycles) {
        size_t next = 0;
        for (cycle_ = 0; cycle_ < cycles; cycle_++) {
            while (next < script_len && script[next].at == cycle_) {
                expect_ = script[next].expect;
                cmdIn(script[next].op, static_cast<U32>(next), script[next].key, script[next].value);
                next++;
            }
            schedIn_handler(0, 0);
        }
    }
    std::vector<DsrTorques> outputs;
    U32 responses_wrong() const { return responses_wrong_; }
    U32 tlm() const { return tlm_; }
    U32 events() const { return events_; }
    U32 ctl_events() const { return ctl_events_; }
    bool fatal() const { return fatal_; }

  private:
    bool sensorsIn_out(NATIVE_INT_TYPE, DsrSensors &s) {
        dsr_sensors_f64 r;
        mission_sensors_f64(table_, MISSION_WINDOWS, cycle_, &r);
        s.t = r.t;
        std::memcpy(s.q, r.q, sizeof s.q);
        std::memcpy(s.qd, r.qd, sizeof s.qd);
        s.fe = r.fe;
        return true;
    }
    void torquesOut_out(NATIVE_INT_TYPE, const DsrTorques &t) { outputs.push_back(t); }
    void cmdResponse_out(FwOpcodeType op, U32 seq, Fw::CmdResponse::T r) {
        if (r != expect_) {
            responses_wrong_++;
            std::fprintf(stderr, "command %u (opcode %#x): response %d, expected %d\n",
                         static_cast<unsigned>(seq), static_cast<unsigned>(op), r, expect_);
        }
    }
    void tlmWrite_Mode(U32) { tlm_++; }
    void tlmWrite_FunnelMu(F64) {}
    void tlmWrite_RefusedSteps(U32) {}
    void log_WARNING_HI_SensorsRefused(I32 st, U32 faults) {
        events_++;
        std::printf("EVENT WARNING_HI SensorsRefused status %d faults %#x\n", st,
                    static_cast<unsigned>(faults));
    }
    void log_WARNING_LO_ReconfigureBusy() {
        events_++;
        std::printf("EVENT WARNING_LO ReconfigureBusy (cycle %u)\n", static_cast<unsigned>(cycle_));
    }
    void log_ACTIVITY_HI_ControllerEvent(U32 id, U32 arg) {
        ctl_events_++;
        std::printf("EVENT ACTIVITY_HI ControllerEvent %#06x arg %#x\n", static_cast<unsigned>(id),
                    static_cast<unsigned>(arg));
    }
    void log_WARNING_HI_ControllerAlarm(U32 id, U32 severity, U32 arg) {
        ctl_events_++;
        std::printf("EVENT WARNING_HI ControllerAlarm %#06x severity %u arg %#x\n",
                    static_cast<unsigned>(id), static_cast<unsigned>(severity),
                    static_cast<unsigned>(arg));
    }
    void log_FATAL_InitFailed(I32 st) {
        fatal_ = true;
        std::printf("EVENT FATAL InitFailed status %d\n", st);
    }

    const unsigned char *table_;
    U32 cycle_, responses_wrong_, tlm_, events_, ctl_events_;
    bool fatal_;
    Fw::CmdResponse::T expect_;
};

}  // namespace

int main(int argc, char **argv) {
    if (argc < 2 || argc > 3) {
        std::fprintf(stderr, "usage: %s MISSION.BIN [CYCLES]\n", argv[0]);
        return 2;
    }
    const U32 cycles = argc == 3 ? static_cast<U32>(std::strtoul(argv[2], NULL, 10)) : 500;
    if (cycles < 400 || cycles > mission_windows[0][1]) {
        std::fprintf(stderr, "CYCLES: 400 to %u\n", static_cast<unsigned>(mission_windows[0][1]));
        return 2;
    }
    std::FILE *f = std::fopen(argv[1], "rb");
    std::vector<unsigned char> table(static_cast<size_t>(cycles) * MISSION_ROW_BYTES);
    if (!f || std::fread(&table[0], 1, table.size(), f) != table.size()) {
        std::fprintf(stderr, "%s: cannot read %u rows\n", argv[1], static_cast<unsigned>(cycles));
        return 1;
    }
    std::fclose(f);

    static Topology topology(&table[0]);  // static: the 16 KiB storage is a member
    if (!topology.configure(10)) return 1;
    topology.run(cycles);

    U32 wrong_mode = 0, not_zero = 0, refused = 0, active = 0;
    for (U32 k = 0; k < topology.outputs.size(); k++) {
        const DsrTorques &t = topology.outputs[k];
        bool zero = true;
        for (int i = 0; i < 7; i++) zero = zero && t.tau[i] == 0.0;
        refused += t.status != 0;
        active += t.mode == DSR_MODE_ACTIVE;
        if (t.mode != expected_mode(k) && wrong_mode++ < 5)
            std::fprintf(stderr, "cycle %u: mode %u, expected %u\n", static_cast<unsigned>(k),
                         static_cast<unsigned>(t.mode), static_cast<unsigned>(expected_mode(k)));
        not_zero += t.mode != DSR_MODE_ACTIVE && !zero;
    }
    const bool ok = !topology.fatal() && topology.outputs.size() == cycles && wrong_mode == 0 &&
                    not_zero == 0 && refused == 0 && topology.responses_wrong() == 0 &&
                    topology.tlm() == cycles / 10 && topology.events() == 1 &&
                    topology.ctl_events() > 0;
    std::printf("fprime_dsr_component: %u cycles, %u active, %u refused, %u telemetry writes, "
                "%u events, %u controller events, command responses %s, modes %s: %s\n",
                static_cast<unsigned>(cycles), static_cast<unsigned>(active),
                static_cast<unsigned>(refused), static_cast<unsigned>(topology.tlm()),
                static_cast<unsigned>(topology.events()),
                static_cast<unsigned>(topology.ctl_events()),
                topology.responses_wrong() ? "WRONG" : "as expected",
                wrong_mode || not_zero ? "WRONG" : "as documented", ok ? "OK" : "FAIL");
    return ok ? 0 : 1;
}
