// The one copy of the Eigen factorization routines that include/poise/core/eigen_instances.h
// declares: every other file calls these. Compiled on its own, never in a unity batch, so the
// macro below is seen before the header.
#define POISE_EIGEN_INSTANTIATE
#include "poise/core/eigen_instances.h"
