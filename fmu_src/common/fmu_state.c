/*
 * fmu_state.c -- fmi2Get/Set/Free/Serialize/DeSerialize FMU state.
 *
 * An FMU state is one calloc'ed block of plain bytes, identical to its
 * serialized form: a fixed header (magic, format version, total size, GUID
 * hash, model data size, glue state and times) followed by a copy of the
 * model's plain-data struct.  Serializing is a memcpy; deserializing checks
 * every header field before any byte is used, so foreign or truncated input
 * gives fmi2Error and never a crash.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fmu_glue.h"

#define STATE_MAGIC 0x53465246u /* "FRFS" little-endian */
#define STATE_VERSION 1u

typedef struct {
    uint32_t magic;
    uint32_t version;
    uint64_t size;      /* header + data */
    uint64_t guidHash;
    uint64_t dataSize;
    int32_t state;
    int32_t terminateRequested;
    int32_t stopTimeDefined;
    int32_t reserved;
    double time, startTime, stopTime, lastSuccessfulTime;
} StateHeader;

int fmu_state_allowed(ModelInstance *inst, const char *fname);

#define ERR(inst, ...) fmu_log((inst), LOG_ERROR, MS_ERROR, __VA_ARGS__)

static size_t state_size(const ModelInstance *inst)
{
    return sizeof(StateHeader) + inst->info->dataSize;
}

static void capture(const ModelInstance *inst, unsigned char *block)
{
    StateHeader h;
    memset(&h, 0, sizeof h);
    h.magic = STATE_MAGIC;
    h.version = STATE_VERSION;
    h.size = state_size(inst);
    h.guidHash = fmu_guid_hash(inst->info);
    h.dataSize = inst->info->dataSize;
    h.state = (int32_t)inst->state;
    h.terminateRequested = inst->terminateRequested;
    h.stopTimeDefined = inst->stopTimeDefined;
    h.time = inst->time;
    h.startTime = inst->startTime;
    h.stopTime = inst->stopTime;
    h.lastSuccessfulTime = inst->lastSuccessfulTime;
    memcpy(block, &h, sizeof h);
    memcpy(block + sizeof h, inst->data, inst->info->dataSize);
}

/* Checks bytes claimed to be a state of this FMU; logs the reason if not. */
static int valid_block(ModelInstance *inst, const char *fname, const unsigned char *b, size_t n)
{
    StateHeader h;
    if (!b || n < sizeof h) {
        ERR(inst, "%s: %zu bytes are too few for an FMU state (header alone is %zu)", fname,
            b ? n : (size_t)0, sizeof h);
        return 0;
    }
    memcpy(&h, b, sizeof h);
    const char *why = NULL;
    if (h.magic != STATE_MAGIC) why = "not an FMU state of this kind (bad magic)";
    else if (h.version != STATE_VERSION) why = "unsupported state format version";
    else if (h.guidHash != fmu_guid_hash(inst->info)) why = "saved by a different model (GUID differs)";
    else if (h.dataSize != inst->info->dataSize || h.size != state_size(inst))
        why = "size does not match this binary";
    else if (h.size > n) why = "truncated";
    else if (h.state < 0 || h.state >= ST_NSTATES || h.state == ST_FATAL) why = "invalid glue state";
    else if (!isfinite(h.time) || !isfinite(h.lastSuccessfulTime)) why = "invalid time";
    if (why) {
        ERR(inst, "%s: rejected %zu bytes: %s", fname, n, why);
        return 0;
    }
    return 1;
}

static void restore(ModelInstance *inst, const unsigned char *block)
{
    StateHeader h;
    memcpy(&h, block, sizeof h);
    memcpy(inst->data, block + sizeof h, inst->info->dataSize);
    inst->state = (GlueState)h.state;
    inst->terminateRequested = h.terminateRequested != 0;
    inst->stopTimeDefined = h.stopTimeDefined != 0;
    inst->time = h.time;
    inst->startTime = h.startTime;
    inst->stopTime = h.stopTime;
    inst->lastSuccessfulTime = h.lastSuccessfulTime;
    /* never trust string bytes to be terminated */
    for (size_t k = 0; k < inst->info->nVariables; k++) {
        const VarDesc *v = &inst->info->variables[k];
        if (v->type != VT_STRING) continue;
        for (int i = 0; i < v->count; i++) ((char *)fmu_addr(inst->data, v, i))[FMU_STRING_MAX - 1] = '\0';
    }
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    ModelInstance *inst = (ModelInstance *)c;
    if (!fmu_state_allowed(inst, "fmi2GetFMUstate")) return fmi2Error;
    if (!FMUstate) {
        ERR(inst, "fmi2GetFMUstate: FMUstate is NULL");
        return fmi2Error;
    }
    /* reuse a block previously returned by this FMU (all have the same size) */
    unsigned char *block = (unsigned char *)*FMUstate;
    if (!block) block = (unsigned char *)calloc(1, state_size(inst));
    if (!block) {
        ERR(inst, "fmi2GetFMUstate: out of memory");
        return fmi2Error;
    }
    capture(inst, block);
    *FMUstate = block;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate)
{
    ModelInstance *inst = (ModelInstance *)c;
    if (!fmu_state_allowed(inst, "fmi2SetFMUstate")) return fmi2Error;
    if (!FMUstate) {
        ERR(inst, "fmi2SetFMUstate: FMUstate is NULL");
        return fmi2Error;
    }
    if (!valid_block(inst, "fmi2SetFMUstate", (const unsigned char *)FMUstate, state_size(inst)))
        return fmi2Error;
    restore(inst, (const unsigned char *)FMUstate);
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    ModelInstance *inst = (ModelInstance *)c;
    if (!fmu_state_allowed(inst, "fmi2FreeFMUstate")) return fmi2Error;
    if (!FMUstate) return fmi2OK;
    free(*FMUstate);
    *FMUstate = NULL;
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size)
{
    ModelInstance *inst = (ModelInstance *)c;
    if (!fmu_state_allowed(inst, "fmi2SerializedFMUstateSize")) return fmi2Error;
    if (!FMUstate || !size) {
        ERR(inst, "fmi2SerializedFMUstateSize: NULL argument");
        return fmi2Error;
    }
    *size = state_size(inst);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[],
                                 size_t size)
{
    ModelInstance *inst = (ModelInstance *)c;
    if (!fmu_state_allowed(inst, "fmi2SerializeFMUstate")) return fmi2Error;
    if (!FMUstate || !serializedState) {
        ERR(inst, "fmi2SerializeFMUstate: NULL argument");
        return fmi2Error;
    }
    if (size < state_size(inst)) {
        ERR(inst, "fmi2SerializeFMUstate: buffer of %zu bytes is smaller than the state (%zu)", size,
            state_size(inst));
        return fmi2Error;
    }
    if (!valid_block(inst, "fmi2SerializeFMUstate", (const unsigned char *)FMUstate, state_size(inst)))
        return fmi2Error;
    memcpy(serializedState, FMUstate, state_size(inst));
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate)
{
    ModelInstance *inst = (ModelInstance *)c;
    if (!fmu_state_allowed(inst, "fmi2DeSerializeFMUstate")) return fmi2Error;
    if (!FMUstate) {
        ERR(inst, "fmi2DeSerializeFMUstate: FMUstate is NULL");
        return fmi2Error;
    }
    if (!valid_block(inst, "fmi2DeSerializeFMUstate", (const unsigned char *)serializedState, size))
        return fmi2Error;
    if (size != state_size(inst)) {
        ERR(inst, "fmi2DeSerializeFMUstate: %zu bytes given, a state has %zu", size, state_size(inst));
        return fmi2Error;
    }
    unsigned char *block = (unsigned char *)calloc(1, size);
    if (!block) {
        ERR(inst, "fmi2DeSerializeFMUstate: out of memory");
        return fmi2Error;
    }
    memcpy(block, serializedState, size);
    /* a fresh block: *FMUstate may hold anything on entry, it is not touched */
    *FMUstate = block;
    return fmi2OK;
}
