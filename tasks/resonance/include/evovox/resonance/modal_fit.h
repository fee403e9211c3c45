#pragma once
// Modal parameters from a measured frequency response (experimental modal analysis, the step
// between a hammer test and `calibrate`): the natural frequency, damping ratio and modal
// constant of each resonance the response shows, by fitting the modal model
//
//   H(omega) = sum_r A_r / (omega_r^2 - omega^2 + 2 i zeta_r omega_r omega) + B_g(omega)
//
// (viscous modal damping, the form of fem/modal_damping.h; the measured quantity is (i omega)^n H,
// measured_frf.h) by Ceres' trust-region least squares, every mode at once (close modes pull on
// each other), to the points near the peaks: within a window of `window_half_widths` half-power
// half-widths of each. B_g, one per window, is a complex background linear in frequency
// across it: the modes the fit leaves out (above and below the band, too weak to stand out)
// change slowly near a resonance, so a line describes them there; far from the resonances no
// few terms would (their sum has a mode's shape of its own), and points there would bias the
// modes that are fitted: on the slender cantilever's exact response (four modes in the band,
// eight above, tests/test_modal_fit.cpp), a fit of every point with a constant and a mass line
// for the modes left out put the frequencies 2.6e-5 to 3.3e-4 off; the windows put modes 1-3
// within 3e-7 and mode 4, whose 3 % damping widens its window into mode 5's tail, 2e-5.
//
// Each point counts by its error relative to the size of the response there, so a weak mode
// counts as much as a strong one.
//
// Why a fit and not the peaks: a peak of |H| lies off the natural frequency by an amount that
// grows with damping, the quantity (accelerance peaks sit above) and the neighbouring modes'
// tails; on the default run's tuned beam with 2 % damping the accelerance's peaks were up to
// 1.2 % high (docs/tuning.md, "Under the hammer"), and frequencies scale as sqrt(E).
//
// Starting values come from the peaks of |measured|: each local maximum standing out from its
// surroundings by `min_prominence`, its frequency by a parabola through the three points at the
// top (in log magnitude), its damping from the half-power bandwidth, its modal constant from the
// height of the peak. Modes closer than about a half-power bandwidth make one peak and are
// fitted as one mode.

#include <complex>
#include <cstddef>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "evovox/core/enum_names.h"
#include "evovox/resonance/measured_frf.h"

namespace evovox::resonance {

// How the standard errors of a fit of several responses are computed (one response: always
// Ceres' dense SVD of the Jacobian).
enum class FitCovariance {
  // From the Jacobian's block structure: each response's own parameters (its modal constants
  // and backgrounds) eliminated by a QR of their columns, then the modes' frequencies and
  // damping ratios by an SVD of what remains of theirs. The same covariance as Ceres' (the
  // Schur complement of the responses' blocks), without its QR of the whole Jacobian.
  kResponseBlocks,
  kCeres,  // Ceres' covariance, sparse QR of the whole Jacobian: the reference the other is tested against
};

struct ModalFitOptions {
  // The band fitted (Hz), inclusive; points outside it, at 0 Hz or with a zero value are not used.
  double low_hz = 0.0;
  double high_hz = std::numeric_limits<double>::infinity();
  // How many modes to fit: 0 fits every peak of at least `min_prominence`; N > 0 the N most
  // prominent peaks (refused when fewer stand out).
  int mode_count = 0;
  // A peak's prominence is its magnitude over the higher of the two lowest magnitudes that
  // separate it from a higher point on either side (or from the band's end): 1.25 is about 2 dB,
  // above the local maxima a percent of noise makes (tests/test_modal_fit.cpp, eight seeds). A
  // mode too weak to make a local maximum of its own is found at no prominence (the tuned beam's
  // modes 3 and 6 struck along y, 180 and 1 700 times weaker than mode 2). Allowed: > 1.
  double min_prominence = 1.25;
  // The points fitted: those within this many half-power half-widths (zeta_r f_r, from the
  // starting values) of a peak, and at least four either side of its top. 3 keeps each mode's
  // response down to about a third of its height; wider windows let more of the modes outside
  // the fit in, narrower ones less of the measurement. Allowed: 1..1000.
  double window_half_widths = 3.0;
  // Fit a background B_g in each window (false: the modes fitted are the whole response).
  bool background_terms = true;
  int max_iterations = 100;  // from the peaks' starting values a fit takes 5-15
  FitCovariance covariance = FitCovariance::kResponseBlocks;

  // The band ordered and non-negative, a count in 0..kMaxFittedModes, a prominence above 1 and
  // finite, a window in range, iterations in 1..10 000; the message names the command's option
  // (--band, --modes, --min-prominence, --window, --max-iterations).
  bool IsValid(std::string* error) const;
};

inline constexpr int kMaxFittedModes = 50;

// A mode's part in one of the responses fitted (one accelerometer position, say).
struct ModalResidue {
  // A_r, in receptance units times (rad/s)^2, i.e. 1/kg: phi_r(j) phi_r(k) of M-normalised shapes
  // (response j, force k) for a real (proportionally damped) mode, so real; its phase says how
  // far from real the mode is. Across the responses of one force, A_r is the mode's shape at
  // the response points times phi_r(k).
  std::complex<double> modal_constant;
  // The background of the mode's window in this response, receptance (m/N):
  // B(f) = background + (f - centre) / (high - low) * background_slope.
  std::complex<double> background_m_per_n;
  std::complex<double> background_slope_m_per_n;
};

struct IdentifiedMode {
  double frequency_hz = 0.0;   // the undamped natural frequency omega_r / (2 pi)
  double damping_ratio = 0.0;  // zeta_r
  // One standard error each, from the covariance (ModalFitOptions::covariance) times the
  // residual variance; absent when it could not be computed (a rank-deficient fit: two modes on
  // one peak, say).
  std::optional<double> frequency_se_hz;
  std::optional<double> damping_ratio_se;
  // The starting values: the top of the peak and its prominence.
  double peak_hz = 0.0;
  double prominence = 0.0;
  // The window of points that fitted it (Hz), the same in every response.
  double window_low_hz = 0.0, window_high_hz = 0.0;
  // The relative residual over the window's points (rms, every response; as
  // ModalFitSummary::rms_relative_residual over all windows).
  double window_rms_relative_residual = 0.0;
  std::vector<ModalResidue> responses;  // one per response fitted, in their order
};

// kNoPeaks: no point of the band stands out by min_prominence (or fewer than mode_count do): no
// fit was tried. kNotConverged: the iterations ran out; the values are where it stopped.
enum class ModalFitStatus { kConverged, kNotConverged, kNoPeaks, kFailed };

struct ModalFitSummary {
  ModalFitStatus status = ModalFitStatus::kFailed;
  std::string message;  // Ceres' words, or why no fit was made
  std::vector<IdentifiedMode> modes;  // ascending in frequency
  std::size_t points = 0;        // fitted: in the windows, summed over the responses
  std::size_t peaks_found = 0;   // standing out by min_prominence, before mode_count chose
  // Peaks (Hz) whose mode, once fitted, explained less than a tenth of the response at its own
  // frequency, or ended critically damped: humps between anti-resonances (where the tails of
  // modes of opposite sign cancel on both sides), not resonances; dropped, the rest fitted again
  // (in at most three rounds; the third drops them without a refit).
  std::vector<double> rejected_peaks_hz;
  double low_hz = 0.0, high_hz = 0.0;  // the band's points, from the lowest to the highest
  // sqrt(mean |model - measured|^2 / size^2) over the points fitted (of every response), size
  // the larger of the measured magnitude and the sum of the modes' magnitudes there: the fit's
  // relative error.
  double rms_relative_residual = 0.0;
  double initial_rms_relative_residual = 0.0;  // at the starting values
  int iterations = 0;
  double seconds = 0.0;
  std::string covariance_note;
};

// Throws InputError when the options are invalid (with the reason), the band holds fewer than
// kMinFrfPoints usable points, or the fit would exceed its bounds of memory (5e7 Jacobian
// entries) or work (1e9 operations an iteration); a fit that cannot be made is a status.
ModalFitSummary fit_modes(const MeasuredFrf& frf, const ModalFitOptions& options);

// Several responses of one test at once (a global fit): the response at several points to the
// same force (a roving accelerometer), or at one point to a force moved from point to point (a
// roving hammer; reciprocity makes the two the same). Every mode has one frequency and damping
// ratio in all of them and a modal constant, and background, in each; across the responses
// the modal constants are the mode's shape at the points measured. The peaks are those of the
// sum of the responses' magnitudes, each relative to its largest, so a mode at a node of one
// point shows in the others; a peak is dropped as weak only when its mode is weak (under a
// tenth of the response at its own frequency) in every response. The responses must share the
// quantity and the frequencies (one analyser set-up); InputError naming the file otherwise.
// One response gives what fit_modes(frf, options) gives.
ModalFitSummary fit_modes(const std::vector<MeasuredFrf>& frfs, const ModalFitOptions& options);

// The model's value in `response` (index into the modes' responses), in `quantity`, at
// `frequency_hz` (> 0): every mode's term, and the background of the window that holds the
// frequency (of several, the one whose centre is nearest in half-widths; none outside every
// window). What the fit compares with each point.
std::complex<double> modal_model_value(const std::vector<IdentifiedMode>& modes, FrfQuantity quantity, double frequency_hz,
                                       std::size_t response = 0);

}  // namespace evovox::resonance

template <>
struct evovox::core::EnumNames<evovox::resonance::ModalFitStatus> {
  using S = evovox::resonance::ModalFitStatus;
  static constexpr std::array<std::pair<S, std::string_view>, 4> pairs{
      {{S::kConverged, "converged"}, {S::kNotConverged, "not_converged"}, {S::kNoPeaks, "no_peaks"}, {S::kFailed, "failed"}}};
};
