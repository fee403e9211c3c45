#pragma once
// Calibration from measured mode shapes: the measured modes are paired with the model's by their
// shapes (mode_correlation.h) instead of numbered by hand, and the materials fitted to the pairs
// (calibration.h). Pairing by frequency goes wrong when the materials are off by several per
// cent (modes of different kinds move by different amounts); pairing by shape does not need
// the frequencies to be near. A fit moves the model's frequencies, and a mode can move past
// another, so the pairs are made again with the calibrated model and, while they change, the
// fit is made again from them.

#include <optional>
#include <string>

#include "evovox/resonance/calibration.h"
#include "evovox/resonance/mode_correlation.h"

namespace evovox::resonance {

struct ShapeCalibrationOptions {
  ModeCorrelationOptions correlation;  // when a measured and a model mode are the same mode
  // How many of the model's modes to pair with: at least as many as the measured modes (more
  // lets a measured mode pair with a model mode above the others), at most 1000. Unset: twice
  // the measured modes.
  std::optional<int> model_modes;
  // Fits at most, each from the pairs of the model the last one calibrated (the first from the
  // nominal model's). 1 fits the nominal pairs and only reports whether the calibrated model
  // pairs the same way. Allowed 1..20.
  int max_fits = 3;
  // Where the force acted (a roving accelerometer) or the response was read (a roving hammer),
  // when the shapes' modal constants are absolute (receptances in m/N from a calibrated hammer
  // and accelerometer): each pair's constants are then fitted too (CalibrationSetup::
  // measured_constants), which weighs the part, so E and density of every material may be
  // fitted without a measured mass. Unset: the constants' scale is not used.
  std::optional<MeasurementPoint> reference;

  // The messages name the options: --min-mac, --model-modes, --max-fits.
  bool IsValid(std::size_t measured_modes, const std::string& origin, std::string* error) const;
  int model_mode_count(std::size_t measured_modes) const;
};

enum class ShapeCalibrationStatus {
  kCalibrated,    // the calibrated model's pairs are those fitted; see result.status for the fit
  kPairsMoving,   // after max_fits fits the calibrated model still pairs differently
  kTooFewPairs,   // fewer pairs than parameters to fit: no fit (the correlation says why)
  kFitFailed,     // the fit itself failed (result.message says why)
  kSolveFailed,   // a modal solve for the correlation failed
};

struct ShapeCalibration {
  ShapeCalibrationStatus status = ShapeCalibrationStatus::kSolveFailed;
  std::string message;
  CalibrationResult result;       // the last fit
  std::vector<ModePair> fitted;   // the pairs it fitted (result.modes are their model modes)
  ModeCorrelation nominal;        // with the nominal library: the first pairs
  ModeCorrelation calibrated;     // with the last fit's library (the nominal one when no fit)
  int rounds = 0;                 // fits made
};

// `setup`'s measured frequencies and modes are ignored: they are the pairs'. Throws InputError
// for invalid options or setup, or points that do not lie on the part.
ShapeCalibration calibrate_with_shapes(CalibrationSetup setup, const MeasuredShapes& shapes,
                                       const CalibrationOptions& options, const ShapeCalibrationOptions& pairing);

}  // namespace evovox::resonance

template <>
struct evovox::core::EnumNames<evovox::resonance::ShapeCalibrationStatus> {
  using S = evovox::resonance::ShapeCalibrationStatus;
  static constexpr std::array<std::pair<S, std::string_view>, 5> pairs{{{S::kCalibrated, "calibrated"},
                                                                        {S::kPairsMoving, "pairs_moving"},
                                                                        {S::kTooFewPairs, "too_few_pairs"},
                                                                        {S::kFitFailed, "fit_failed"},
                                                                        {S::kSolveFailed, "solve_failed"}}};
};
