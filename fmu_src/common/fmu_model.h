/*
 * fmu_model.h -- the contract between the shared FMI 2.0 co-simulation glue
 * (the .c files of fmu_src/common/) and one model (fmu_src/<model>/model.c).
 *
 * The glue owns the FMI API, the call-sequence state machine, logging,
 * FMU-state snapshots and the modelDescription generator.  A model owns one
 * plain-data struct (no pointers: it is copied byte for byte to save,
 * restore and serialize FMU state) and a table of variables whose values
 * live at byte offsets inside that struct.  The same table drives
 * fmi2Get/Set*, fmi2Reset (start values) and the generated
 * modelDescription.xml, so the XML cannot drift from the binary.
 *
 * Physics files never include this header; model.c is the adaptor.
 *
 * A model.c in short (tests/c/glue_test_model/model.c is a complete one):
 *
 *     enum { VR_MASS = 1, VR_X };                  // value references, unique per type
 *     typedef struct { double mass, x; } Data;     // plain data, no pointers
 *     static const VarDesc VARS[] = {
 *         {"osc.mass", VR_MASS, 1, VT_REAL, CAUS_PARAMETER, VAR_FIXED, "kg", NULL,
 *          "mass", offsetof(Data, mass), 1.0, NULL, 1, 1, 1e-3, 1e3},
 *         {"osc.x", VR_X, 1, VT_REAL, CAUS_OUTPUT, VAR_CONTINUOUS, "m", NULL,
 *          "position", offsetof(Data, x), 0.0, NULL, 0, 0, 0.0, 0.0},
 *     };
 *     const ModelInfo MODEL_INFO = {.modelName = "Osc", .modelIdentifier = "Osc",
 *         .variables = VARS, .nVariables = 2, .dataSize = sizeof(Data),
 *         .defaultStepSize = 1e-3, .defaultStopTime = 1.0,
 *         .initialize = init, .doStep = step};
 *
 * FMI rules the generator enforces (the build fails otherwise): parameters and
 * calculatedParameters are fixed or tunable; constants have causality output
 * or local; inputs are discrete or continuous; only Reals are continuous or
 * have units.  Start values are written for parameters, inputs and constants
 * (initial="exact"); outputs, locals and calculatedParameters are
 * initial="calculated" and carry none.
 */
#ifndef FMU_MODEL_H
#define FMU_MODEL_H

#include <stddef.h>

typedef enum { VT_REAL = 0, VT_INTEGER, VT_BOOLEAN, VT_STRING } VarType;

typedef enum {
    CAUS_PARAMETER = 0,
    CAUS_CALCULATED_PARAMETER,
    CAUS_INPUT,
    CAUS_OUTPUT,
    CAUS_LOCAL,
    CAUS_INDEPENDENT
} Causality;

typedef enum { VAR_CONSTANT = 0, VAR_FIXED, VAR_TUNABLE, VAR_DISCRETE, VAR_CONTINUOUS } Variability;

/* String variables are stored in the model struct as fixed char arrays of
 * this size (plain data).  Longer strings are rejected with fmi2Error. */
#define FMU_STRING_MAX 1024

/* One table row describes a scalar variable or, with count > 1, an array
 * exposed as name[1] .. name[count] with value references vr .. vr+count-1
 * and values at offset, offset + stride, ...  (stride = sizeof(double) for
 * Real, sizeof(int) for Integer/Boolean, FMU_STRING_MAX for String). */
typedef struct {
    const char *name;        /* Modelica-style dotted name, without [i] */
    unsigned int vr;         /* value reference of element 1 */
    int count;               /* 1 for a scalar */
    VarType type;
    Causality causality;
    Variability variability;
    const char *unit;        /* SI unit name, must appear in the unit table; NULL = none */
    const char *displayUnit; /* e.g. "deg"; NULL = none */
    const char *description;
    size_t offset;           /* offsetof(ModelData, field) */
    double start;            /* start value (Real/Integer/Boolean) */
    const char *startString; /* start value (String) */
    int hasMin, hasMax;
    double min, max;         /* declared range (validated by the model, also written to XML) */
} VarDesc;

/* Unit definitions for <UnitDefinitions>: name and SI base-unit exponents. */
typedef struct {
    const char *name;
    int kg, m, s, A, K, mol, cd, rad;
    double factor;           /* BaseUnit factor; 0 is read as 1 */
    /* optional display unit */
    const char *displayName;
    double displayFactor; /* DisplayUnit factor: display = displayFactor * value (offset 0) */
} UnitDesc;

/* Log categories (bit index = enum value). Declared in the modelDescription
 * in this order and filtered by fmi2SetDebugLogging. */
typedef enum {
    LOG_EVENTS = 0,
    LOG_WARNING,
    LOG_DISCARD,
    LOG_ERROR,
    LOG_FATAL,
    LOG_PENDING,
    LOG_ALL,
    LOG_NCATEGORIES
} LogCategory;

/* Status codes a model returns (numerically equal to fmi2Status). */
typedef enum { MS_OK = 0, MS_WARNING = 1, MS_DISCARD = 2, MS_ERROR = 3, MS_FATAL = 4 } ModelStatus;

/* Opaque handle through which a model logs (the glue's ModelInstance). */
typedef struct ModelInstance ModelInstance;

/* printf-style logging; category decides filtering, status the reported severity. */
void fmu_log(ModelInstance *inst, LogCategory cat, ModelStatus status, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 4, 5)))
#endif
    ;

/* Static description of one model, provided by model.c as `const ModelInfo MODEL_INFO`. */
typedef struct {
    const char *modelName;
    const char *modelIdentifier;
    const char *description;
    const char *author;
    const char *version;
    const VarDesc *variables;
    size_t nVariables;
    const UnitDesc *units;   /* may be NULL: the generator also knows common SI units */
    size_t nUnits;           /* (m, s, kg, rad, N, N.m, W, ..., see gen_md.c) */
    size_t dataSize;                 /* sizeof(ModelData) */
    /* File names for <SourceFiles>, NULL-terminated; may be NULL.  The CMake
     * build passes the .c files it really copies into sources/ to the generator
     * and that list wins: names here that the build does not copy are reported
     * as a warning and left out; this list is used only when gen_md is run
     * without file arguments. */
    const char *const *sourceFiles;
    double defaultStepSize;          /* DefaultExperiment stepSize */
    double defaultStopTime;

    /* Called after the glue wrote every start value into a zeroed struct
     * (instantiate and reset).  May set derived defaults and per-element
     * start values of arrays: the generator runs the same sequence and writes
     * the resulting values as start attributes, so XML and binary agree. */
    void (*setDefaults)(void *data);

    /* fmi2ExitInitializationMode: validate parameters and inputs, build
     * everything derived (e.g. modal analysis), compute outputs at startTime.
     * resourceDir is a local directory path ending in '/', or NULL. */
    ModelStatus (*initialize)(ModelInstance *inst, void *data, const char *resourceDir, double startTime);

    /* fmi2DoStep from t to t + h.  On MS_ERROR the glue restores nothing;
     * the model must leave data consistent (it may do the step on a copy). */
    ModelStatus (*doStep)(ModelInstance *inst, void *data, double t, double h);

    /* Called by the glue after fmi2Set* on an input/tunable parameter while
     * in step mode, so outputs that depend directly on inputs are refreshed.
     * May be NULL. */
    ModelStatus (*inputsChanged)(ModelInstance *inst, void *data);

    /* Validates a single value before the glue stores it (NaN, range).
     * index is the 0-based element index within the row (0 for a scalar).
     * Called for Real, Integer and Boolean values, after the glue's own
     * checks (finite, declared min/max); not for Strings.
     * Return MS_OK to accept; otherwise log a message naming the variable,
     * the value and the allowed range and return MS_ERROR.  May be NULL
     * (then only the declared min/max and NaN are checked by the glue). */
    ModelStatus (*checkValue)(ModelInstance *inst, const VarDesc *var, int index, double value);

    /* Validates a model struct restored from FMU-state bytes (fmi2DeSerializeFMUstate)
     * before the glue accepts it: every count, index and bound the model would use as an
     * array bound or loop limit (e.g. number of modes, stations, pivots, the nominal step)
     * must be checked against its capacity and against the parameters it derives from.
     * The glue has already checked the payload checksum, that every Real/Integer variable of
     * the table is finite and inside its declared [min, max], and that strings are
     * terminated.  initialized is nonzero when the state was saved after a successful
     * initialization (stepComplete, stepFailed, terminated): only then is the derived data
     * used again; before (or in the error state) initialize rebuilds it, or the instance
     * can only be read or reset.  Log the reason and return MS_ERROR to reject.  May be NULL
     * only for a model whose struct holds no such count. */
    ModelStatus (*checkState)(ModelInstance *inst, const void *data, int initialized);

    /* Direct feedthrough for <ModelStructure><Outputs dependencies>: nonzero when output
     * element outIndex of row out depends directly (at the same communication point) on
     * input element inIndex of row in, i.e. inputsChanged recomputes it from that input.
     * NULL: no output depends directly on an input (every output gets dependencies=""). */
    int (*dependsOn)(const VarDesc *out, int outIndex, const VarDesc *in, int inIndex);

    /* Nonzero when the model reads files from the FMU's resources/ folder: only then does a
     * missing or non-local resourceLocation give a warning at instantiation. */
    int usesResources;

    /* Outputs on demand.  NULL: doStep leaves every output current and the glue checks
     * them finite after each step.  Otherwise doStep may leave the outputs pending (flags
     * in the model's own data, so they travel with the FMU state) and the glue calls this
     * after a step before it hands out or overwrites a value: before fmi2Get* with each
     * output element read (variable v, element index 0-based; any type), and before fmi2Set*
     * with v = NULL and index -1 (the outputs belong to the inputs of the
     * step that made them: the model computes its pending outputs then, or keeps those
     * inputs in its data to compute them later; an FMU state keeps the flags and those
     * inputs, so a restored state computes the same outputs).  It computes what the element
     * needs (at least it; the model may compute only its group), sets *updated nonzero when
     * it did, and returns MS_ERROR (after logging the reason) when it cannot; the glue then
     * checks v finite, and either failure moves the instance to the error state and the
     * call returns fmi2Error, so no non-finite value is ever returned with fmi2OK (the
     * model checks the rest of what it computed).  After a failed step the model must
     * clear its flags (the outputs stay those last computed). */
    ModelStatus (*updateOutputs)(ModelInstance *inst, void *data, const VarDesc *v, int index,
                                 int *updated);
} ModelInfo;

/* A model calls this (from doStep) when it wants the simulation to end:
 * the step returns fmi2Discard and fmi2GetBooleanStatus(fmi2Terminated)
 * reports fmi2True. */
void fmu_request_terminate(ModelInstance *inst);

/* Nonzero when all n doubles at x are finite: integer tests of the exponent bits, which a
 * compiler vectorizes (an isfinite loop with an early exit it does not). */
int fmu_all_finite(const double *x, int n);

/* Provided by each model's model.c. */
extern const ModelInfo MODEL_INFO;

#endif
