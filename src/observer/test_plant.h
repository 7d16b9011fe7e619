// A small standard plant and its discrete observer, shared by the observer and io tests.
#pragma once

#include <cmath>

#include "poise/core/standard_plant.h"
#include "poise/observer/observer.h"

namespace poise {

// Heave, pitch and one 120 Hz mode; two actuators, two sensors, one disturbance, one POI.
// @p feedthrough gives the POI a direct term from u (Dzu ≠ 0).
inline StandardPlant test_plant(bool feedthrough = false) {
  const double m = 12.0, J = 0.4, w = 2 * M_PI * 120.0, zeta = 0.01;
  Matrix A = Matrix::Zero(6, 6);
  A(0, 1) = 1;
  A(2, 3) = 1;
  A(4, 5) = 1;
  A(5, 4) = -w * w;
  A(5, 5) = -2 * zeta * w;
  Matrix Bu(6, 2), Bd(6, 1), Cy(2, 6), Cz(1, 6), Dzu(1, 2);
  Bu << 0, 0, 1 / m, 1 / m, 0, 0, 0.25 / J, -0.25 / J, 0, 0, 0.2, 0.2;
  Bd << 0, 1 / m, 0, 0.05 / J, 0, -0.25;
  Cy << 1, 0, 0.28, 0, 0.1, 0, 1, 0, -0.28, 0, 0.1, 0;
  Cz << 1, 0, 0.05, 0, -0.2, 0;
  Dzu << 1e-9, -2e-9;
  if (!feedthrough) Dzu.setZero();
  return StandardPlant::from_blocks(A, Bu, Bd, Cy, Cz, Matrix::Zero(2, 2), Matrix::Zero(2, 1), Dzu,
                                    Matrix::Zero(1, 1));
}

inline ObserverDesign test_observer_design() {
  ObserverTuning t;
  t.r = 1e-18;
  // With the feedthrough, so that the export's Dzu path is exercised.
  return observer(test_plant(true), DisturbanceModel::integrator(1), t, 1e-4);
}

}  // namespace poise
