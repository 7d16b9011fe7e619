/* Runs the observer of the C header `poise export --c obs.h --prefix obs` writes over a record,
   for tests/octave/run_tests.m: reads N samples of u (N x OBS_NU) and y (N x OBS_NY), row by
   row, as doubles from IN, and writes z_hat, d_hat and the state of every sample, row by row,
   to OUT. Usage: observer_driver N IN OUT */
#include <stdio.h>
#include <stdlib.h>

#include "obs.h"

int main(int argc, char** argv) {
  double state[OBS_N] = {0}, u_prev[OBS_NU] = {0}, u[OBS_NU], y[OBS_NY];
  double z_hat[OBS_NZ + 1], d_hat[OBS_ND + 1];
  long n, k;
  int i;
  FILE *in, *out;
  if (argc != 4) return 2;
  n = atol(argv[1]);
  in = fopen(argv[2], "rb");
  out = fopen(argv[3], "wb");
  if (!in || !out) return 2;
  for (k = 0; k < n; ++k) {
    if (fread(u, sizeof(double), OBS_NU, in) != OBS_NU) return 3;
    if (fread(y, sizeof(double), OBS_NY, in) != OBS_NY) return 3;
    obs_step(state, u_prev, y, z_hat, d_hat);
    fwrite(z_hat, sizeof(double), OBS_NZ, out);
    fwrite(d_hat, sizeof(double), OBS_ND, out);
    fwrite(state, sizeof(double), OBS_N, out);
    for (i = 0; i < OBS_NU; ++i) u_prev[i] = u[i];
  }
  fclose(in);
  return fclose(out) == 0 ? 0 : 4;
}
