// Writes the seed corpus of every fuzz target with the project's own writers: small but
// complete files of each kind (a record of 3 periods of 32 samples, its FRF, a two-state model,
// its observer, a multisine, the default configuration; a record with two references). Usage:
// fuzz_make_seeds DIR; writes DIR/<reader>/seed<ext> (the corpus kept in fuzz/corpus/ was made so).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

#include "poise/core/standard_plant.h"
#include "poise/ident/fit.h"
#include "poise/ident/frf_estimate.h"
#include "poise/ident/multisine.h"
#include "poise/io/atomic_file.h"
#include "poise/io/config.h"
#include "poise/io/excitation_file.h"
#include "poise/io/observer_file.h"
#include "poise/io/position_model_file.h"
#include "poise/io/records.h"
#include "poise/io/uff.h"
#include "poise/observer/observer.h"
#include "poise/pipeline/moving.h"

namespace fs = std::filesystem;
using namespace poise;

namespace {

// Experiment @p e of a 2-actuator, 1-disturbance, 2-sensor, 1-POI system: 3 periods of 32.
TimeRecord record(Index e) {
  const Index N = 32, P = 3, L = N * P;
  TimeRecord r;
  r.fs_hz = 1000.0;
  r.period = N;
  r.excited = e;
  r.r.resize(L, 1);
  for (Index n = 0; n < L; ++n)
    r.r(n, 0) = std::cos(2 * M_PI * 2 * n / N) + 0.5 * std::sin(2 * M_PI * 5 * n / N + 0.3);
  Matrix w = Matrix::Constant(L, 3, 0.0);
  for (Index n = 0; n < L; ++n)
    for (Index j = 0; j < 3; ++j) w(n, j) = 1e-3 * std::sin(0.7 * n + j);
  w.col(e) += r.r.col(0);
  r.u = w.leftCols(2);
  r.d = w.rightCols(1);
  r.y.resize(L, 2);
  r.y.col(0) = 0.8 * w.col(0) + 0.1 * w.col(2);
  r.y.col(1) = 0.3 * w.col(1) - 0.2 * w.col(2);
  r.z = 0.5 * r.y.col(0) + 0.05 * w.col(2);
  r.u_channels = {{"u1", "u"}, {"u2", "u"}};
  r.d_channels = {{"d1", "d"}};
  r.y_channels = {{"y1", "y"}, {"y2", "y"}};
  r.z_channels = {{"z1", "z"}};
  return r;
}

// A rigid double integrator per actuator direction, seen by both sensors.
StandardPlant model() {
  Matrix A = Matrix::Zero(4, 4), B = Matrix::Zero(4, 3), C = Matrix::Zero(3, 4);
  A(0, 1) = A(2, 3) = 1.0;
  B(1, 0) = 1.0;
  B(3, 1) = 1.0;
  B(1, 2) = B(3, 2) = 0.5;
  C(0, 0) = 1.0;
  C(1, 2) = 1.0;
  C(2, 0) = C(2, 2) = 0.5;
  const Matrix D = Matrix::Zero(3, 3);
  return StandardPlant(StateSpace(A, B, C, D, 0.0, {{"u1", "u"}, {"u2", "u"}, {"d1", "d"}},
                                  {{"y1", "y"}, {"y2", "y"}, {"z1", "z"}}));
}

fs::path dir_of(const fs::path& root, const char* reader) {
  fs::create_directories(root / reader);
  return root / reader;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: fuzz_make_seeds DIR\n");
    return 2;
  }
  const fs::path root = argv[1];
  const TimeRecord r0 = record(0);
  write_time_record_mat(dir_of(root, "mat_record") / "seed.mat", r0);
  write_time_record_csv(dir_of(root, "csv_record") / "seed.csv", r0);
  // Two references in one record (the multi-reference LPM's input): r 96 × 2, named.
  TimeRecord r2 = r0;
  r2.period = 0;
  r2.excited.reset();
  r2.r.conservativeResize(Eigen::NoChange, 2);
  for (Index n = 0; n < r2.r.rows(); ++n) r2.r(n, 1) = std::sin(0.37 * static_cast<double>(n));
  r2.r_channels = {{"shaker_a", "r"}, {"shaker_b", "r"}};
  write_time_record_mat(dir_of(root, "mat_record") / "seed_references.mat", r2);
  write_time_record_csv(dir_of(root, "csv_record") / "seed_references.csv", r2);
  FrfOptions fo;
  fo.transient_periods = 0;
  const FrfEstimate frf = estimate_frf({record(0), record(1), record(2)}, fo);
  save_frf_json(dir_of(root, "frf_json") / "seed.json", frf);
  save_frf_mat(dir_of(root, "frf_mat") / "seed.mat", frf);
  save_frf_uff(dir_of(root, "frf_uff") / "seed.uff", frf);
  UffWriteOptions uo;
  uo.binary = true;
  save_frf_uff(dir_of(root, "frf_uff") / "seed_binary.uff", frf, uo);
  uo.binary = false;
  uo.single_precision = true;
  uo.kinds = std::vector<OutputKind>(3, OutputKind::kAcceleration);
  save_frf_uff(dir_of(root, "frf_uff") / "seed_single_acceleration.uff", frf, uo);
  const StandardPlant p = model();
  FitReport rep;
  rep.sensor_noise_m = Vector::Constant(2, 1e-9);
  rep.rigid_rank = 2;
  save_model_json(dir_of(root, "model_json") / "seed.json", p, &rep);
  save_model_mat(dir_of(root, "model_mat") / "seed.mat", p, &rep);
  ObserverTuning t;
  t.r = 1e-18;
  const ObserverDesign d = observer(p, DisturbanceModel::integrator(1), t, 1e-3);
  save_observer_json(dir_of(root, "observer_json") / "seed.json", d, observer_channels(p));
  save_observer_mat(dir_of(root, "observer_mat") / "seed.mat", d, observer_channels(p));
  // A position-dependent model with one rigid mode and one flexible mode over two positions
  // per axis, and its scheduled observer on a 2 × 2 grid.
  PositionModelParts pp;
  pp.rigid_rank = 1;
  pp.freq_hz = Vector::Constant(1, 80.0);
  pp.damping = Vector::Constant(1, 0.02);
  pp.Cy = (Matrix(2, 2) << 1.0, 0.2, 1.0, -0.2).finished();
  pp.Bu = (Matrix(2, 2) << 0.1, 0.1, 0.3, -0.3).finished();
  pp.Dyu = Matrix::Zero(2, 2);
  pp.degree_x = 1;
  pp.degree_y = 1;
  pp.coefficients = Matrix::Zero(4, 9);  // c_z (2), D_zu (2), b_d (2), D_yd (2), D_zd
  pp.coefficients.row(0) << 1.0, 0.1, 0.0, 0.0, 0.1, 0.2, 0.0, 0.0, 0.0;
  pp.coefficients.row(1) << 0.0, 0.05, 0.0, 0.0, 0.0, 0.05, 0.0, 0.0, 0.0;
  pp.scaling = {0.0, 0.1, 0.0, 0.1};
  pp.positions = (Matrix(4, 2) << -0.1, -0.1, 0.1, -0.1, -0.1, 0.1, 0.1, 0.1).finished();
  pp.identified_parameters = Matrix::Zero(4, 9);
  pp.shared_fit.sensor_noise_m = Vector::Constant(2, 1e-9);
  const PositionModel pm = PositionModel::from_parts(pp);
  save_position_model_json(dir_of(root, "position_model_json") / "seed.json", pm);
  save_position_model_mat(dir_of(root, "position_model_mat") / "seed.mat", pm);
  const ScheduledObserverDesign sd =
      design_position_schedule(pm, 0.2, DisturbanceModel::integrator(1), t, 1e-3);
  const ObserverChannels sch = observer_channels(pm.plant_at(0.0, 0.0));
  save_scheduled_observer_json(dir_of(root, "scheduled_observer_json") / "seed.json", sd, sch);
  save_scheduled_observer_mat(dir_of(root, "scheduled_observer_mat") / "seed.mat", sd, sch);
  MultisineSpec ms;
  ms.fs_hz = 1000.0;
  ms.f0_hz = 20.0;
  ms.f_min_hz = 20.0;
  ms.f_max_hz = 200.0;
  save_excitation_json(dir_of(root, "excitation_json") / "seed.json", design_multisine(ms));
  write_file_atomic(dir_of(root, "config") / "seed.toml", config_to_toml(DemoOptions{}));
  return 0;
}
