/*
 * fmu_glue.h -- internals shared by the FMI glue (fmu_glue.c, fmu_state.c,
 * fmu_common.c) and the modelDescription generator (gen_md.c).  Models do
 * not include this file; they only see fmu_model.h.
 */
#ifndef FMU_GLUE_H
#define FMU_GLUE_H

#include <stdint.h>

#include "fmi2Functions.h"
#include "fmu_model.h"

/* Call-sequence states of an FMI 2.0 co-simulation slave. */
typedef enum {
    ST_INSTANTIATED = 0,
    ST_INIT_MODE,
    ST_STEP_COMPLETE,
    ST_STEP_FAILED,
    ST_TERMINATED,
    ST_ERROR,
    ST_FATAL,
    ST_NSTATES
} GlueState;

struct ModelInstance {
    char *instanceName;
    fmi2CallbackLogger logger;
    fmi2ComponentEnvironment env;
    int loggingOn;
    unsigned char categoryOn[LOG_NCATEGORIES];
    GlueState state;
    double time;
    double startTime;
    double stopTime;
    double lastSuccessfulTime;
    int stopTimeDefined;
    int terminateRequested;
    char *resourceDir; /* NULL or a directory path ending in '/' */
    const ModelInfo *info;
    void *data;        /* info->dataSize bytes */
    /* FMU states handed out by fmi2GetFMUstate / fmi2DeSerializeFMUstate and not yet freed:
     * a pointer from anywhere else is refused, and fmi2FreeInstance frees what is left */
    void **states;
    size_t nStates, capStates;
    /* index in info->variables of the last variable a value reference was found in (the
     * lookup tries it first: a master reads and sets the same variables at every step) */
    size_t lookupHint;
};

/* Frees every FMU state still held by the instance (fmi2FreeInstance). */
void fmu_free_states(ModelInstance *inst);

/* 64-bit checksum of n bytes (word-wise splitmix over position and value, summed): any
 * change of a single 8-byte word changes it; documented in docs/ARCHITECTURE.md so tools can
 * recompute it. Detects corruption, not deliberate forgery (counts are validated anyway). */
uint64_t fmu_checksum(const void *p, size_t n);

/* Checks that every Real output and calculatedParameter is finite; otherwise logs
 * "fname: output NAME = VALUE is not finite" and returns 0. */
int fmu_outputs_finite(ModelInstance *inst, const char *fname);

/* Outputs on demand (ModelInfo.updateOutputs): before element i of v is read after a step,
 * has the model compute it if pending and checks v finite; v == NULL: before an input is
 * set.  On failure the instance goes to the error state and fmi2Error is returned.  fmi2OK
 * when nothing was pending or the model has no hook. */
fmi2Status fmu_refresh_outputs(ModelInstance *inst, const char *fname, const VarDesc *v, int i);

/* GUID: a 128-bit hash of the model identifier and the variable table
 * (names, value references, counts, types, causalities, variabilities),
 * written as {8-4-4-4-12} hex.  Same function in the binary and gen_md. */
#define FMU_GUID_LEN 39
void fmu_guid(const ModelInfo *mi, char out[FMU_GUID_LEN]);
uint64_t fmu_guid_hash(const ModelInfo *mi);

const char *fmu_category_name(LogCategory cat);
const char *fmu_state_name(GlueState st);
const char *fmu_type_name(VarType t);
const char *fmu_causality_name(Causality c);
const char *fmu_variability_name(Variability v);

/* Byte size of one element of a row, and the address of element i. */
size_t fmu_stride(VarType t);
void *fmu_addr(void *data, const VarDesc *v, int i);

/* Zero the data, write every start value, call setDefaults. */
void fmu_apply_defaults(const ModelInfo *mi, void *data);

/* Decode an FMI resourceLocation URI into a malloc'ed directory path
 * ending in '/', or NULL when absent, not a file URI or not a directory. */
char *fmu_resource_dir(const char *uri);

#endif
