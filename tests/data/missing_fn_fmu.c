/* The sink FMU exported without fmi2DeSerializeFMUstate (a tool's omission): its library
 * loads, but it lacks a function FMI 2.0 requires; inspect must say so, as run refuses it. */
#define OMIT_DESERIALIZE
#include "sink_fmu.c"
