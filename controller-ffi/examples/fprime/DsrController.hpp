// DsrController.hpp: the controller as a passive F Prime component (docs/C-API.md,
// "Embedding in F Prime"): a member of a 1 kHz rate group, the storage a member,
// commands ENABLE/DISABLE/RESET/SAFE, telemetry every N cycles, events per status class.
#ifndef DSR_CONTROLLER_HPP
#define DSR_CONTROLLER_HPP

#include "FpStub.hpp"
#include "dsr_controller.h"

class DsrController : public DsrControllerComponentBase {
  public:
    // Opcodes of the component's commands (its .fpp).
    enum { OPCODE_ENABLE = 0x100, OPCODE_DISABLE, OPCODE_RESET, OPCODE_SAFE, OPCODE_SET_PARAM };

    DsrController();
    // configure(): the parameters, then the controller into the member storage.
    bool configure(U32 telemetry_every);
    // Rate group member: one control cycle.
    void schedIn_handler(NATIVE_INT_TYPE portNum, U32 context);
    // Command dispatch (the autocoded cmdIn handler calls the *_cmdHandler functions).
    void cmdIn(FwOpcodeType opCode, U32 cmdSeq, U32 arg_key, F64 arg_value);
    // A parameter changed: dsr_config_set, then dsr_reconfigure_f64.
    void parameterUpdated(U32 key, F64 value, FwOpcodeType opCode, U32 cmdSeq);

  private:
    alignas(8) U8 m_storage[16384];
    dsr_config m_params;
    dsr_controller_f64 *m_ctl;
    U32 m_telemetry_every, m_cycles, m_refused;
};

#endif
