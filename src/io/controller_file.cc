// Controller files (see controller_file.h).
#include "poise/io/controller_file.h"

#include "file_util.h"
#include "json_util.h"
#include "poise/io/export_c.h"
#include "poise/io/frf_check_output.h"
#include "poise/io/inferential_output.h"

namespace poise {

using namespace io_detail;

namespace {

json info_json(const ControllerInfo& i) {
  json j = {{"kind", i.kind},
            {"observer", i.observer},
            {"blend_hz", i.options.blend_hz},
            {"compensate_disturbance", i.options.compensate_disturbance},
            {"compensation_hz", i.options.compensation_hz},
            {"compensation_gain", i.options.compensation_gain}};
  if (i.design) j["design"] = design_json(*i.design);
  if (i.options.acceleration_feedforward.size()) {
    j["acceleration_feedforward"] = to_json(i.options.acceleration_feedforward);
    j["a_ref_shift_s"] = i.feedforward_shift_s;
  }
  if (i.stability)
    j["stability"] = {{"stable", i.stability->stable},
                      {"max_abs_pole", i.stability->max_abs_pole},
                      {"modulus_margin", i.stability->modulus_margin},
                      {"modulus_margin_hz", i.stability->modulus_margin_hz},
                      {"modulus_margin_output", i.stability->modulus_margin_output},
                      {"modulus_margin_output_hz", i.stability->modulus_margin_output_hz}};
  if (i.frf_check) {
    j["frf"] = i.frf;
    j["frf_check"] = frf_check_json(*i.frf_check);
  }
  return j;
}

}  // namespace

void save_controller(const fs::path& path, const StateSpace& k, const ControllerInfo& info) {
  POISE_THROW_UNLESS(k.is_discrete(),
                     path.string() + ": a controller file needs a discrete system");
  const std::string e = lower_ext(path);
  if (e == ".h") return write_controller_c_header(k, path, path.stem().string());
  if (e == ".json") {
    json j;
    j["format"] = "poise.controller";
    j["version"] = 1;
    j["ts"] = k.ts();
    j["A"] = matrix_json(k.A());
    j["B"] = matrix_json(k.B());
    j["C"] = matrix_json(k.C());
    j["D"] = matrix_json(k.D());
    j["inputs"] = channels_json(k.inputs());
    j["outputs"] = channels_json(k.outputs());
    j["info"] = info_json(info);
    return write_file_atomic(path, j.dump(1) + "\n");
  }
  if (e == ".mat") {
    return write_file_atomic_with(path, [&](const fs::path& tmp) {
      MatWriter w(tmp, MatVersion::kV5);
      write_state_space(w, k);
      w.string("kind", info.kind);
      if (!info.observer.empty()) w.string("observer", info.observer);
      w.scalar("blend_hz", info.options.blend_hz);
      w.scalar("compensate_disturbance", info.options.compensate_disturbance ? 1.0 : 0.0);
      w.scalar("compensation_hz", info.options.compensation_hz);
      w.scalar("compensation_gain", info.options.compensation_gain);
      if (info.design) {
        const DofControllerShape& s = info.design->shapes[0];
        w.scalar("design_bandwidth_hz", s.bandwidth_hz);
        w.scalar("design_integrator_ratio", s.integrator_ratio);
        w.scalar("design_lead_ratio", s.lead_ratio);
        w.scalar("design_lowpass_ratio", s.lowpass_ratio);
        Matrix notch(3, 1);
        for (Index k = 0; k < 3; ++k)
          notch(k, 0) = info.design->shapes[static_cast<size_t>(k)].notch_hz;
        w.matrix("design_notch_hz", notch);
        w.scalar("design_met", info.design->ok() ? 1.0 : 0.0);
      }
      if (info.options.acceleration_feedforward.size()) {
        w.matrix("acceleration_feedforward", Matrix(info.options.acceleration_feedforward));
        w.scalar("a_ref_shift_s", info.feedforward_shift_s);
      }
      if (info.stability) {
        w.scalar("stable", info.stability->stable ? 1.0 : 0.0);
        w.scalar("max_abs_pole", info.stability->max_abs_pole);
        w.scalar("modulus_margin", info.stability->modulus_margin);
        w.scalar("modulus_margin_hz", info.stability->modulus_margin_hz);
        w.scalar("modulus_margin_output", info.stability->modulus_margin_output);
        w.scalar("modulus_margin_output_hz", info.stability->modulus_margin_output_hz);
      }
      if (info.frf_check) {
        w.string("frf", info.frf);
        w.scalar("frf_stable", info.frf_check->stable ? 1.0 : 0.0);
        w.scalar("frf_modulus_margin_input", info.frf_check->margins.modulus_margin);
        w.scalar("frf_modulus_margin_output", info.frf_check->margins.modulus_margin_output);
      }
    });
  }
  fail(path, "unknown controller format '" + e + "' (expected .json, .mat or .h)");
}

StateSpace load_controller(const fs::path& path) {
  require_readable_file(path);
  const std::string e = lower_ext(path);
  Matrix A, B, C, D;
  double ts = 0.0;
  std::vector<Channel> in, out;
  if (e == ".json") {
    const json j = parse_json_file(path);
    try {
      if (j.value("format", "") != "poise.controller")
        fail(path, "'format': expected \"poise.controller\"");
      A = json_matrix(path, j.at("A"), "A");
      B = json_matrix(path, j.at("B"), "B");
      C = json_matrix(path, j.at("C"), "C");
      D = json_matrix(path, j.at("D"), "D");
      ts = j.at("ts").get<double>();
      in = json_channels(path, j.at("inputs"), "inputs");
      out = json_channels(path, j.at("outputs"), "outputs");
    } catch (const json::exception& x) {
      fail(path, std::string("malformed controller file: ") + x.what());
    }
  } else if (e == ".mat") {
    MatReader r(path);
    A = r.matrix("A", true);
    B = r.matrix("B", true);
    C = r.matrix("C", true);
    D = r.matrix("D", true);
    ts = r.scalar("Ts", true).value_or(0.0);
    const auto in_n = r.names("input_names"), in_g = r.names("input_groups");
    const auto out_n = r.names("output_names"), out_g = r.names("output_groups");
    if (in_n.size() != in_g.size() || out_n.size() != out_g.size())
      fail(path, "expected as many channel groups as names");
    for (size_t i = 0; i < in_n.size(); ++i) in.push_back({in_n[i], in_g[i]});
    for (size_t i = 0; i < out_n.size(); ++i) out.push_back({out_n[i], out_g[i]});
  } else {
    fail(path, "unknown controller format '" + e + "' (expected .json or .mat)");
  }
  if (A.rows() == 0) {
    B.resize(0, D.cols());
    C.resize(D.rows(), 0);
  }
  if (!(ts > 0)) fail(path, "'ts': expected a discrete controller (ts > 0)");
  try {
    return StateSpace(A, B, C, D, ts, in, out);
  } catch (const InvalidArgument& x) {
    fail(path, x.what());
  }
}

}  // namespace poise
