// FpStub.hpp: the few F Prime types and port shapes a component uses (nasa/fprime:
// Fw/Types/BasicTypes.hpp, Fw/Cmd/CmdResponse, the Svc::Sched port of a rate group),
// so that DsrController reads as an F Prime component. Not F Prime: in a real build the
// autocoded DsrControllerComponentAc base class replaces DsrControllerComponentBase and
// this file goes.
#ifndef FP_STUB_HPP
#define FP_STUB_HPP

#include <cstdint>

typedef uint8_t U8;
typedef uint32_t U32;
typedef int32_t I32;
typedef double F64;
typedef int NATIVE_INT_TYPE;
typedef unsigned int NATIVE_UINT_TYPE;
typedef U32 FwOpcodeType;

namespace Fw {
struct CmdResponse {
    enum T { OK = 0, INVALID_OPCODE = 1, VALIDATION_ERROR = 2, EXECUTION_ERROR = 4 };
};
}  // namespace Fw

namespace Svc {
// The rate group's view of a member: schedIn(portNum, context) once per cycle.
class SchedPort {
  public:
    virtual ~SchedPort() {}
    virtual void schedIn_handler(NATIVE_INT_TYPE portNum, U32 context) = 0;
};
}  // namespace Svc

// The component's sensor and torque types (its .fpp `struct`s).
struct DsrSensors {
    F64 t;
    F64 q[9];
    F64 qd[9];
    F64 fe;
};
struct DsrTorques {
    F64 tau[7];
    U32 mode;
    U32 status;
};

// What the autocoder generates for the component's ports, commands, telemetry and
// events: pure virtual here, implemented by the test topology (FpTopology.cpp).
class DsrControllerComponentBase : public Svc::SchedPort {
  public:
    virtual ~DsrControllerComponentBase() {}
    // Input port (guarded get of the latest sensor sample).
    virtual bool sensorsIn_out(NATIVE_INT_TYPE portNum, DsrSensors &s) = 0;
    // Output port.
    virtual void torquesOut_out(NATIVE_INT_TYPE portNum, const DsrTorques &t) = 0;
    virtual void cmdResponse_out(FwOpcodeType opCode, U32 cmdSeq, Fw::CmdResponse::T response) = 0;
    virtual void tlmWrite_Mode(U32 mode) = 0;
    virtual void tlmWrite_FunnelMu(F64 mu) = 0;
    virtual void tlmWrite_RefusedSteps(U32 n) = 0;
    virtual void log_WARNING_HI_SensorsRefused(I32 status, U32 faults) = 0;
    virtual void log_WARNING_LO_ReconfigureBusy() = 0;
    virtual void log_FATAL_InitFailed(I32 status) = 0;
    // The controller's own events (dsr_pop_event_f64), by severity class.
    virtual void log_ACTIVITY_HI_ControllerEvent(U32 id, U32 arg) = 0;
    virtual void log_WARNING_HI_ControllerAlarm(U32 id, U32 severity, U32 arg) = 0;
};

#endif
