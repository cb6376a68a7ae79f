/* The feedthrough test FMU (y = 2 u + bias) under names a Modelica tool writes for matrix
 * elements and derivatives, and a name with a quote and a comma: CSV headers must quote
 * them (RFC 4180). */
#include "feedthrough_fmu.c"
