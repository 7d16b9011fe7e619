/// @file
/// The identification layer in one include: multisine design, closed-loop FRF estimation with
/// covariance (periodic and Local Polynomial Method), and the structured P1/P2 model fits.
/// Experiments on the virtual stage are in poise/lab/experiment.h.
#pragma once

#include "poise/ident/fit.h"
#include "poise/ident/frf_estimate.h"
#include "poise/ident/multisine.h"
