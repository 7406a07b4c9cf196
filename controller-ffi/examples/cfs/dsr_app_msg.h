/*
 * dsr_app_msg.h: the DSR_APP's message ids and packets (its interface on the software
 * bus), as a cFS application's *_msg.h and *_msgids.h are.
 */
#ifndef DSR_APP_MSG_H
#define DSR_APP_MSG_H

#include "cfe_stub.h"
#include "dsr_controller.h"

#define DSR_APP_CMD_MID 0x1880u       /* ground commands */
#define DSR_APP_SEND_HK_MID 0x1881u   /* housekeeping request (scheduler) */
#define DSR_APP_SENSOR_MID 0x1882u    /* sensor packet, 1 kHz (the wake-up) */
#define DSR_APP_TORQUE_MID 0x0882u    /* torques out */
#define DSR_APP_HK_TLM_MID 0x0883u    /* housekeeping out */

/* Command function codes: the header's DSR_COMMAND_* plus the cFS no-op. */
#define DSR_APP_NOOP_CC 0u
#define DSR_APP_MODE_CC 1u /* payload: uint32_t DSR_COMMAND_* */

typedef struct {
    CFE_MSG_Header_t hdr;
    uint32_t command; /* DSR_COMMAND_* */
} DSR_APP_ModeCmd_t;

typedef struct {
    CFE_MSG_Header_t hdr;
    dsr_sensors_f64 sensors;
} DSR_APP_SensorPkt_t;

typedef struct {
    CFE_MSG_Header_t hdr;
    int32_t status; /* dsr_status of the step */
    dsr_output_f64 out;
} DSR_APP_TorquePkt_t;

typedef struct {
    CFE_MSG_Header_t hdr;
    uint32_t cmd_count, cmd_error_count;
    uint32_t steps, refused_steps;
    uint32_t mode; /* DSR_MODE_* of the last step */
    uint32_t fault_counts[DSR_FAULT_COUNT];
    /* From dsr_get_housekeeping_f64: the controller's own record. */
    uint32_t stage, latched, events_raised, events_dropped;
    uint64_t ctl_steps, ctl_refused;
    double t;
    double mu, fe, fd;
} DSR_APP_HkTlm_t;

/* The controller's events go out as this app's events DSR_APP_CTL_EID_BASE + DSR_EVENT_*. */
#define DSR_APP_CTL_EID_BASE 0x1000u

#endif
