#pragma once
// A frequency response measured on a part (a hammer or shaker test exported by the analyser),
// or computed by `evovox modes --frf`: complex values on a grid of frequencies, and what they
// are the response of.

#include <complex>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "evovox/core/enum_names.h"

namespace evovox::resonance {

// What the response is, per newton of force: displacement (receptance, m/N), velocity
// (mobility, m/(s N)) or acceleration (accelerance, m/(s^2 N), what an accelerometer gives).
// They differ by powers of i omega: mobility = i omega receptance, accelerance = -omega^2 receptance.
enum class FrfQuantity { kReceptance, kMobility, kAccelerance };
// The power n of (i omega) that turns a receptance into this quantity: 0, 1, 2.
int power_of_i_omega(FrfQuantity quantity);
std::string_view unit_of(FrfQuantity quantity);  // "m/N", "m/(s N)", "m/(s^2 N)"

struct MeasuredFrf {
  std::vector<double> frequency_hz;              // strictly ascending, >= 0, finite
  std::vector<std::complex<double>> value;       // in the quantity's unit, finite
  FrfQuantity quantity = FrfQuantity::kReceptance;
  std::string origin;                            // the file, for messages
};

// Reads a table with a header line (CSV or white space; '#' starts a comment):
// - the frequency is the column named frequency_hz, else the only column whose name says
//   Hz or freq;
// - the value is a real and an imaginary part (columns whose names start with "real"/"re_"/"re"
//   and "imag"/"im_"/"im"), else a magnitude and a phase ("mag"/"abs" and "phase"; the phase in
//   degrees when the name says "deg", radians when it says "rad");
// - the quantity is `quantity` when given, else read off the value column's unit as evovox
//   writes it (m_per_n, m_per_s_per_n, m_per_s2_per_n).
// Throws InputError naming the file, the line and the column when a column cannot be told, a
// field is not a finite number, the frequencies are negative or not strictly ascending, or
// there are fewer than kMinFrfPoints rows.
inline constexpr std::size_t kMinFrfPoints = 8;
MeasuredFrf load_measured_frf(const std::filesystem::path& path, std::optional<FrfQuantity> quantity);
// The same from text (`origin` names it in messages).
MeasuredFrf parse_measured_frf(const std::string& text, const std::string& origin, std::optional<FrfQuantity> quantity);

}  // namespace evovox::resonance

template <>
struct evovox::core::EnumNames<evovox::resonance::FrfQuantity> {
  using Q = evovox::resonance::FrfQuantity;
  static constexpr std::array<std::pair<Q, std::string_view>, 3> pairs{
      {{Q::kReceptance, "receptance"}, {Q::kMobility, "mobility"}, {Q::kAccelerance, "accelerance"}}};
};
