// evovox modal-fit: natural frequencies, damping ratios and modal constants from a measured
// frequency response (tasks/resonance/modal_fit.h), written as a table `calibrate` reads.

#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "commands.h"
#include "enum_option.h"
#include "point_option.h"
#include "evovox/materials/atomic_file.h"
#include "evovox/materials/input_error.h"
#include "evovox/resonance/measured_frf.h"
#include "evovox/resonance/modal_fit.h"
#include "evovox/resonance/mode_correlation.h"

namespace evovox::cli {
namespace {

struct ModalFitSettings {
  std::vector<std::string> frfs;
  std::vector<std::string> response_at;  // X,Y[,Z]:DIR, one per response
  std::optional<resonance::FrfQuantity> quantity;
  std::vector<double> band_hz;
  resonance::ModalFitOptions options;
  std::vector<int> mode_numbers;
  std::string out;
  std::string model_out;
  std::string shapes_out;
  bool json = false;
};

nlohmann::json optional_number(const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(nullptr); }

std::string number_text(double v) {
  char buffer[40];
  std::snprintf(buffer, sizeof buffer, "%.17g", v);
  return buffer;
}

int run_modal_fit(ModalFitSettings& s) {
  // 1. The options, checked before the file is read.
  if (!s.band_hz.empty()) {
    if (s.band_hz.size() != 2) throw InputError("--band: LOW:HIGH in Hz (HIGH may be inf)");
    s.options.low_hz = s.band_hz[0];
    s.options.high_hz = s.band_hz[1];
  }
  std::string error;
  if (!s.options.IsValid(&error)) throw InputError(error);
  for (std::size_t i = 0; i < s.mode_numbers.size(); ++i) {
    if (s.mode_numbers[i] < 1 || s.mode_numbers[i] > 1000 || (i > 0 && s.mode_numbers[i] <= s.mode_numbers[i - 1])) {
      throw InputError("--mode-numbers: the model's mode number of each fitted mode, lowest first (allowed: ascending "
                       "whole numbers 1..1000)");
    }
  }
  if (!s.mode_numbers.empty() && s.options.mode_count > 0 && static_cast<int>(s.mode_numbers.size()) != s.options.mode_count) {
    throw InputError("--mode-numbers names " + std::to_string(s.mode_numbers.size()) + " modes and --modes asks for " +
                     std::to_string(s.options.mode_count) + " (allowed: one number per fitted mode)");
  }
  const std::vector<resonance::MeasurementPoint> points = parse_measurement_points(s.response_at, "--response-at");
  if (!points.empty() && points.size() != s.frfs.size()) {
    throw InputError("--response-at is given " + std::to_string(points.size()) + " times for " + std::to_string(s.frfs.size()) +
                     " responses (allowed: one point per response file, in their order)");
  }
  if (!s.shapes_out.empty() && points.empty()) {
    throw InputError("--shapes: give the point and direction of each response with --response-at X,Y[,Z]:DIR, one per file "
                     "in their order (a shape is a value at each point)");
  }
  if (!s.shapes_out.empty() && s.frfs.size() < 2) {
    throw InputError("--shapes: one response has no shape; fit the responses at two or more points together");
  }
  if (!s.out.empty()) prepare_output_file(s.out, "--out");
  if (!s.model_out.empty()) prepare_output_file(s.model_out, "--write-model");
  if (!s.shapes_out.empty()) prepare_output_file(s.shapes_out, "--shapes");

  // 2. The measurements and the fit.
  std::vector<resonance::MeasuredFrf> frfs;
  for (const std::string& file : s.frfs) frfs.push_back(resonance::load_measured_frf(file, s.quantity));
  const resonance::FrfQuantity quantity = frfs.front().quantity;
  const bool several = frfs.size() > 1;
  const std::string files = several ? s.frfs.front() + " and " + std::to_string(frfs.size() - 1) + " more" : s.frfs.front();
  const resonance::ModalFitSummary r = resonance::fit_modes(frfs, s.options);
  if (r.status == resonance::ModalFitStatus::kNoPeaks || r.status == resonance::ModalFitStatus::kFailed) {
    std::fprintf(stderr, "evovox: modal fit %s: %s: %s\n", std::string(core::name_of(r.status)).c_str(), files.c_str(),
                 r.message.c_str());
    return kExitComputationFailed;
  }
  if (!s.mode_numbers.empty() && s.mode_numbers.size() != r.modes.size()) {
    // Known only now: how many peaks stood out.
    throw InputError("--mode-numbers names " + std::to_string(s.mode_numbers.size()) + " modes, the fit found " +
                     std::to_string(r.modes.size()) + " in " + files + " (allowed: one number per fitted mode; --modes N " +
                     "fits the N most prominent peaks)");
  }

  // 3. The table for calibrate (with one response, each mode's modal constant in it; with
  // several, those are the shapes), the shapes, the model beside the measurement, the report.
  if (!s.out.empty()) {
    std::ostringstream csv;
    csv << (s.mode_numbers.empty() ? "peak" : "peak,mode") << ",frequency_hz,frequency_se_hz,damping_ratio,damping_ratio_se"
        << (several ? "" : ",modal_constant_real_per_kg,modal_constant_imag_per_kg") << ",peak_hz,prominence\n";
    for (std::size_t i = 0; i < r.modes.size(); ++i) {
      const resonance::IdentifiedMode& m = r.modes[i];
      csv << i + 1;
      if (!s.mode_numbers.empty()) csv << "," << s.mode_numbers[i];
      csv << "," << number_text(m.frequency_hz) << "," << (m.frequency_se_hz ? number_text(*m.frequency_se_hz) : "nan") << ","
          << number_text(m.damping_ratio) << "," << (m.damping_ratio_se ? number_text(*m.damping_ratio_se) : "nan") << ",";
      if (!several) {
        csv << number_text(m.responses[0].modal_constant.real()) << "," << number_text(m.responses[0].modal_constant.imag())
            << ",";
      }
      csv << number_text(m.peak_hz) << "," << number_text(m.prominence) << "\n";
    }
    write_file_atomically(s.out, csv.str());
  }
  if (!s.shapes_out.empty()) {
    std::ostringstream csv;
    csv << (s.mode_numbers.empty() ? "peak" : "peak,mode")
        << ",frequency_hz,damping_ratio,response,x_m,y_m,z_m,direction,modal_constant_real_per_kg,"
           "modal_constant_imag_per_kg\n";
    for (std::size_t i = 0; i < r.modes.size(); ++i) {
      const resonance::IdentifiedMode& m = r.modes[i];
      for (std::size_t j = 0; j < frfs.size(); ++j) {
        csv << i + 1;
        if (!s.mode_numbers.empty()) csv << "," << s.mode_numbers[i];
        const resonance::MeasurementPoint& p = points[j];
        csv << "," << number_text(m.frequency_hz) << "," << number_text(m.damping_ratio) << "," << j + 1 << ","
            << number_text(p.position_m[0]) << "," << number_text(p.position_m[1]) << ","
            << number_text(p.position_m[2]) << "," << "xyz"[p.direction] << ","
            << number_text(m.responses[j].modal_constant.real()) << "," << number_text(m.responses[j].modal_constant.imag())
            << "\n";
      }
    }
    write_file_atomically(s.shapes_out, csv.str());
  }
  if (!s.model_out.empty()) {
    std::ostringstream csv;
    csv << (several ? "response," : "") << "frequency_hz,measured_real,measured_imag,model_real,model_imag,relative_error\n";
    for (std::size_t j = 0; j < frfs.size(); ++j) {
      const resonance::MeasuredFrf& frf = frfs[j];
      for (std::size_t k = 0; k < frf.frequency_hz.size(); ++k) {
        const double hz = frf.frequency_hz[k];
        if (hz <= 0.0) continue;
        const std::complex<double> model = resonance::modal_model_value(r.modes, quantity, hz, j);
        const double magnitude = std::abs(frf.value[k]);
        if (several) csv << j + 1 << ",";
        csv << number_text(hz) << "," << number_text(frf.value[k].real()) << "," << number_text(frf.value[k].imag()) << ","
            << number_text(model.real()) << "," << number_text(model.imag()) << ","
            << (magnitude > 0.0 ? number_text(std::abs(model - frf.value[k]) / magnitude) : "nan") << "\n";
      }
    }
    write_file_atomically(s.model_out, csv.str());
  }
  nlohmann::json modes = nlohmann::json::array();
  for (std::size_t i = 0; i < r.modes.size(); ++i) {
    const resonance::IdentifiedMode& m = r.modes[i];
    nlohmann::json responses = nlohmann::json::array();
    for (std::size_t j = 0; j < m.responses.size(); ++j) {
      const resonance::ModalResidue& a = m.responses[j];
      responses.push_back({{"file", s.frfs[j]},
                           {"modal_constant_per_kg", {a.modal_constant.real(), a.modal_constant.imag()}},
                           {"background_m_per_n", {a.background_m_per_n.real(), a.background_m_per_n.imag()}},
                           {"background_slope_m_per_n", {a.background_slope_m_per_n.real(), a.background_slope_m_per_n.imag()}}});
    }
    nlohmann::json mode{{"peak", i + 1},
                        {"mode", s.mode_numbers.empty() ? nlohmann::json(nullptr) : nlohmann::json(s.mode_numbers[i])},
                        {"frequency_hz", m.frequency_hz},
                        {"frequency_se_hz", optional_number(m.frequency_se_hz)},
                        {"damping_ratio", m.damping_ratio},
                        {"damping_ratio_se", optional_number(m.damping_ratio_se)},
                        {"peak_hz", m.peak_hz},
                        {"prominence", m.prominence},
                        {"window_hz", {m.window_low_hz, m.window_high_hz}},
                        {"window_rms_relative_residual", m.window_rms_relative_residual},
                        {"responses", responses}};
    if (!several) {  // the one response's terms beside the mode, as a single fit reads
      for (const char* key : {"modal_constant_per_kg", "background_m_per_n", "background_slope_m_per_n"}) mode[key] = responses[0][key];
    }
    modes.push_back(mode);
  }
  // Several responses: how alike the fitted modes' shapes are over the points (a check of the
  // test itself: near 1, the points cannot tell two modes apart, and pairing by shape will not).
  std::optional<resonance::AutoMac> measured_mac;
  if (several && r.modes.size() > 1) {
    Eigen::MatrixXcd shapes(static_cast<Eigen::Index>(frfs.size()), static_cast<Eigen::Index>(r.modes.size()));
    for (std::size_t i = 0; i < r.modes.size(); ++i)
      for (std::size_t j = 0; j < frfs.size(); ++j) {
        shapes(static_cast<Eigen::Index>(j), static_cast<Eigen::Index>(i)) = r.modes[i].responses[j].modal_constant;
      }
    measured_mac = resonance::auto_mac(shapes);
  }
  nlohmann::json doc{
      {"status", std::string(core::name_of(r.status))},
      {"message", r.message},
      {"file", s.frfs.front()},
      {"files", s.frfs},
      {"quantity", std::string(core::name_of(quantity))},
      {"unit", std::string(resonance::unit_of(quantity))},
      {"band_hz", {r.low_hz, r.high_hz}},
      {"points", r.points},
      {"peaks_found", r.peaks_found},
      {"rejected_peaks_hz", r.rejected_peaks_hz},
      {"modes", modes},
      {"window_half_widths", s.options.window_half_widths},
      {"background_terms", s.options.background_terms},
      {"rms_relative_residual", r.rms_relative_residual},
      {"initial_rms_relative_residual", r.initial_rms_relative_residual},
      {"iterations", r.iterations},
      {"seconds", r.seconds},
      {"covariance", r.covariance_note},
      {"table", s.out.empty() ? nlohmann::json(nullptr) : nlohmann::json(s.out)},
      {"shapes", s.shapes_out.empty() ? nlohmann::json(nullptr) : nlohmann::json(s.shapes_out)}};
  if (measured_mac) {
    nlohmann::json rows = nlohmann::json::array();
    for (Eigen::Index i = 0; i < measured_mac->mac.rows(); ++i) {
      nlohmann::json row = nlohmann::json::array();
      for (Eigen::Index k = 0; k < measured_mac->mac.cols(); ++k) row.push_back(measured_mac->mac(i, k));
      rows.push_back(row);
    }
    doc["auto_mac"] = {{"mac", rows}, {"largest", measured_mac->largest}, {"most_alike_modes", measured_mac->most_alike_modes}};
  }
  if (s.json) {
    std::cout << doc.dump(2) << "\n";
  } else {
    std::printf("modal fit %s after %d iterations, %.2f s (%s)\n", std::string(core::name_of(r.status)).c_str(), r.iterations,
                r.seconds, r.message.c_str());
    std::printf("%s: %s (%s), %zu points in %.6g-%.6g Hz, %zu peaks standing out by %.3g\n", files.c_str(),
                std::string(core::name_of(quantity)).c_str(), std::string(resonance::unit_of(quantity)).c_str(), r.points,
                r.low_hz, r.high_hz, r.peaks_found, s.options.min_prominence);
    if (several) std::printf("%zu responses fitted together: one frequency and damping per mode, a modal constant in each\n", frfs.size());
    std::printf("%4s %5s  %14s %11s  %10s %10s  %14s  %10s\n", "peak", "mode", "frequency (Hz)", "std. error", "damping",
                "std. error", "peak at (Hz)", "window res");
    for (std::size_t i = 0; i < r.modes.size(); ++i) {
      const resonance::IdentifiedMode& m = r.modes[i];
      char fse[32] = "-", zse[32] = "-", mode[16] = "-";
      if (m.frequency_se_hz) std::snprintf(fse, sizeof fse, "%.3g", *m.frequency_se_hz);
      if (m.damping_ratio_se) std::snprintf(zse, sizeof zse, "%.3g", *m.damping_ratio_se);
      if (!s.mode_numbers.empty()) std::snprintf(mode, sizeof mode, "%d", s.mode_numbers[i]);
      std::printf("%4zu %5s  %14.4f %11s  %10.6f %10s  %14.4f  %10.3g\n", i + 1, mode, m.frequency_hz, fse, m.damping_ratio,
                  zse, m.peak_hz, m.window_rms_relative_residual);
    }
    for (const double hz : r.rejected_peaks_hz) {
      std::printf("peak at %.4f Hz dropped: its mode explained less than a tenth of the response there (a hump between "
                  "anti-resonances, not a resonance)\n", hz);
    }
    std::printf("relative residual (rms over the points): %.3g (at the starting values %.3g); window res: the same over "
                "each mode's window\n", r.rms_relative_residual,
                r.initial_rms_relative_residual);
    std::printf("standard errors: %s\n", r.covariance_note.c_str());
    if (measured_mac) {
      std::printf("auto-MAC of the fitted modes over the %zu responses: modes %d and %d most alike (MAC %.3f; near 1 "
                  "the points cannot tell them apart)\n",
                  frfs.size(), measured_mac->most_alike_modes[0], measured_mac->most_alike_modes[1], measured_mac->largest);
    }
    if (!s.out.empty()) {
      std::printf("table: %s%s\n", s.out.c_str(),
                  s.mode_numbers.empty() ? " (give --mode-numbers, or add a mode column, before calibrate reads it)"
                                         : " (calibrate --measured reads it)");
    }
    if (!s.shapes_out.empty()) {
      std::printf("shapes: %s (calibrate --shapes pairs them with the model's modes)\n", s.shapes_out.c_str());
    }
  }
  return r.status == resonance::ModalFitStatus::kConverged ? kExitSuccess : kExitComputationFailed;
}

}  // namespace

Action register_modal_fit_command(CLI::App& app) {
  auto s = std::make_shared<ModalFitSettings>();
  CLI::App* cmd = app.add_subcommand(
      "modal-fit", "Natural frequencies, damping ratios and modal constants from a measured frequency response (hammer or shaker test)");
  cmd->add_option("frf", s->frfs,
                  "Measured frequency responses (CSV with a header: frequency_hz and real/imag or magnitude/phase columns; "
                  "evovox modes --frf writes one); several: the responses at several points, fitted together")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--response-at", s->response_at,
                  "X,Y[,Z]:DIR: where each response was measured (metres) and along which direction (x, y, z); once per "
                  "file, in their order")
      ->take_all()
      ->expected(1)
      ->allow_extra_args(false);
  add_enum_option(*cmd, "--quantity", s->quantity,
                  "What the response is per newton: receptance (m/N), mobility (m/(s N)) or accelerance (m/(s^2 N))",
                  "read off the column names as evovox writes them");
  cmd->add_option("--band", s->band_hz, "LOW:HIGH in Hz: the part of the response to fit (default: all of it)")
      ->delimiter(':')
      ->expected(2);
  cmd->add_option("--modes", s->options.mode_count, "Fit the N most prominent peaks (0: every peak that stands out)")
      ->capture_default_str();
  cmd->add_option("--min-prominence", s->options.min_prominence,
                  "How far a peak must stand out from the valleys beside it (a ratio of magnitudes, > 1)")
      ->capture_default_str();
  cmd->add_option("--window", s->options.window_half_widths,
                  "Fit the points within this many half-power half-widths of each peak")
      ->capture_default_str();
  cmd->add_flag("!--no-background", s->options.background_terms,
                "Fit the modes alone, without each window's background (the modes outside the fit)");
  cmd->add_option("--max-iterations", s->options.max_iterations, "Iterations of the least-squares solver")->capture_default_str();
  cmd->add_option("--mode-numbers", s->mode_numbers,
                  "The model's mode number of each fitted mode, lowest first (comma separated): written as the table's "
                  "mode column, which calibrate needs")
      ->delimiter(',');
  cmd->add_option("--out", s->out, "The fitted modes as a CSV table (calibrate --measured reads it once it has a mode column)");
  cmd->add_option("--shapes", s->shapes_out,
                  "Each mode's modal constants at the points of --response-at (CSV): its shape, for calibrate --shapes");
  cmd->add_option("--write-model", s->model_out,
                  "The fitted model's response beside the measured one, point by point (CSV), to plot the fit");
  cmd->add_flag("--json", s->json, "Machine-readable report");
  return [s]() { return run_modal_fit(*s); };
}

}  // namespace evovox::cli
