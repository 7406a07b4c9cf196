/*
 * cfe_stub.h: the few cFE services a cFS application uses, as declarations shaped like
 * cFE's (nasa/cFE: cfe_es.h, cfe_sb.h, cfe_evs.h), so that dsr_app.c reads as a cFS
 * application. The definitions (cfe_stub.c) are a test world, not cFE: a software bus
 * that delivers the recorded mission's sensor packets and a scripted ground's commands,
 * and records what the application publishes. On a real cFS build, drop these two files
 * and include cfe.h.
 */
#ifndef CFE_STUB_H
#define CFE_STUB_H

#include <stddef.h>
#include <stdint.h>

typedef int32_t CFE_Status_t;
typedef uint32_t CFE_SB_MsgId_t;
typedef uint32_t CFE_SB_PipeId_t;

#define CFE_SUCCESS ((CFE_Status_t)0)
#define CFE_SB_TIME_OUT ((CFE_Status_t)-1)
#define CFE_SB_NO_MESSAGE ((CFE_Status_t)-2)
#define CFE_ES_RunStatus_APP_RUN 1u
#define CFE_ES_RunStatus_APP_EXIT 2u
#define CFE_ES_RunStatus_APP_ERROR 3u
#define CFE_EVS_EventType_INFORMATION 2u
#define CFE_EVS_EventType_ERROR 3u
#define CFE_EVS_EventType_CRITICAL 4u

/* The message header every packet starts with (cFE: CCSDS primary + secondary). */
typedef struct {
    CFE_SB_MsgId_t msg_id;
    uint16_t function_code; /* commands */
    uint16_t length;        /* bytes, header included */
} CFE_MSG_Header_t;

/* A received buffer: the header, then the payload. */
typedef union {
    CFE_MSG_Header_t hdr;
    long double align;
    unsigned char bytes[512];
} CFE_SB_Buffer_t;

int CFE_ES_RunLoop(uint32_t *run_status);
void CFE_ES_ExitApp(uint32_t run_status);
CFE_Status_t CFE_SB_CreatePipe(CFE_SB_PipeId_t *pipe, uint16_t depth, const char *name);
CFE_Status_t CFE_SB_Subscribe(CFE_SB_MsgId_t msg_id, CFE_SB_PipeId_t pipe);
/* Waits at most timeout_ms for the next message on the pipe. */
CFE_Status_t CFE_SB_ReceiveBuffer(CFE_SB_Buffer_t **buf, CFE_SB_PipeId_t pipe, int32_t timeout_ms);
CFE_Status_t CFE_SB_TransmitMsg(const CFE_MSG_Header_t *msg, int increment_sequence);
CFE_Status_t CFE_EVS_SendEvent(uint16_t event_id, uint16_t event_type, const char *fmt, ...);

#endif
