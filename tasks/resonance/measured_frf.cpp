#include "evovox/resonance/measured_frf.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "evovox/materials/atomic_file.h"
#include "evovox/materials/input_error.h"
#include "evovox/materials/text_table.h"
#include "text_fields.h"

namespace evovox::resonance {

int power_of_i_omega(FrfQuantity quantity) {
  switch (quantity) {
    case FrfQuantity::kReceptance:
      return 0;
    case FrfQuantity::kMobility:
      return 1;
    case FrfQuantity::kAccelerance:
      return 2;
  }
  return 0;
}

std::string_view unit_of(FrfQuantity quantity) {
  switch (quantity) {
    case FrfQuantity::kReceptance:
      return "m/N";
    case FrfQuantity::kMobility:
      return "m/(s N)";
    case FrfQuantity::kAccelerance:
      return "m/(s^2 N)";
  }
  return "";
}

namespace {

using detail::lower_case;

bool starts_with(const std::string& name, const std::string& prefix) { return name.rfind(prefix, 0) == 0; }

std::string list_of(const std::vector<std::string>& names, const std::vector<int>& columns) {
  std::string listed;
  for (int c : columns) listed += (listed.empty() ? "'" : ", '") + names[c] + "'";
  return listed;
}

// The one column among `names` that `matches`; -1 when none; InputError when several.
template <typename Match>
int one_column(const std::vector<std::string>& names, Match matches, const std::string& what, const std::string& where) {
  std::vector<int> found;
  for (int c = 0; c < static_cast<int>(names.size()); ++c) {
    if (matches(lower_case(names[c]))) found.push_back(c);
  }
  if (found.size() > 1) {
    throw InputError(where + "columns " + list_of(names, found) + " could each be the " + what +
                     " (allowed: exactly one; rename the others)");
  }
  return found.empty() ? -1 : found.front();
}

// evovox's own column names carry the unit: real_m_per_n, magnitude_m_per_s2_per_n, ...
std::optional<FrfQuantity> quantity_from_name(const std::string& name) {
  const std::string n = lower_case(name);
  const auto ends = [&](const std::string& tail) { return n.size() >= tail.size() && n.compare(n.size() - tail.size(), tail.size(), tail) == 0; };
  if (ends("_m_per_s2_per_n")) return FrfQuantity::kAccelerance;
  if (ends("_m_per_s_per_n")) return FrfQuantity::kMobility;
  if (ends("_m_per_n")) return FrfQuantity::kReceptance;
  return std::nullopt;
}

}  // namespace

MeasuredFrf parse_measured_frf(const std::string& text, const std::string& origin, std::optional<FrfQuantity> quantity) {
  const std::vector<TextRow> rows = split_text_rows(text, FieldSeparators::kCommasElseWhiteSpace);
  const auto at_line = [&](int line) { return origin + ": line " + std::to_string(line) + ": "; };
  if (rows.empty()) throw InputError(origin + ": no rows (expected a header line, then one row per frequency)");
  double number = 0.0;
  const TextRow& header = rows.front();
  if (std::any_of(header.fields.begin(), header.fields.end(), [&](const std::string& f) { return parse_number_field(f, &number); })) {
    throw InputError(at_line(header.line) + "expected a header naming the columns (e.g. frequency_hz,real,imag or "
                     "frequency_hz,magnitude,phase_deg), found a number");
  }
  const std::vector<std::string>& names = header.fields;
  const std::string where = at_line(header.line);

  // 1. Which column is which.
  const std::vector<int> frequencies = detail::frequency_columns(names);
  if (frequencies.empty()) {
    throw InputError(where + "no frequency column (allowed: one named frequency_hz, or one whose name says Hz or freq)");
  }
  if (frequencies.size() > 1) {
    throw InputError(where + "columns " + list_of(names, frequencies) +
                     " could each be the frequency (allowed: exactly one; rename the others, or name one frequency_hz)");
  }
  const int frequency = frequencies.front();
  const auto is_real = [](const std::string& n) { return n == "re" || starts_with(n, "re_") || starts_with(n, "real"); };
  const auto is_imag = [](const std::string& n) { return n == "im" || starts_with(n, "im_") || starts_with(n, "imag"); };
  const int real = one_column(names, is_real, "real part", where);
  const int imag = one_column(names, is_imag, "imaginary part", where);
  int magnitude = -1, phase = -1;
  double phase_scale = 1.0;
  if (real < 0 || imag < 0) {
    if (real >= 0 || imag >= 0) {
      throw InputError(where + "column '" + names[std::max(real, imag)] + "' has no " + (real >= 0 ? "imaginary" : "real") +
                       " partner (allowed: a real and an imaginary column, or a magnitude and a phase column)");
    }
    magnitude = one_column(names, [](const std::string& n) { return starts_with(n, "mag") || starts_with(n, "abs"); },
                           "magnitude", where);
    phase = one_column(names, [](const std::string& n) { return starts_with(n, "phase"); }, "phase", where);
    if (magnitude < 0 || phase < 0) {
      throw InputError(where + "no response columns (allowed: real and imag, e.g. real_m_per_n,imag_m_per_n, or "
                       "magnitude and phase, e.g. magnitude,phase_deg)");
    }
    const std::string p = lower_case(names[phase]);
    if (p.find("deg") != std::string::npos) {
      phase_scale = std::numbers::pi / 180.0;
    } else if (p.find("rad") == std::string::npos) {
      throw InputError(where + "column '" + names[phase] + "': the name does not say whether the phase is in degrees or "
                       "radians (allowed: a name containing deg or rad, e.g. phase_deg)");
    }
  }
  const int value_column = real >= 0 ? real : magnitude;

  // 2. What it is the response of.
  MeasuredFrf frf;
  frf.origin = origin;
  if (quantity) {
    frf.quantity = *quantity;
  } else if (const auto named = quantity_from_name(names[value_column])) {
    frf.quantity = *named;
  } else {
    throw InputError(where + "column '" + names[value_column] + "' does not say whether it is a receptance, a mobility or "
                     "an accelerance: give --quantity (or name it as evovox does: ..._m_per_n, ..._m_per_s_per_n, "
                     "..._m_per_s2_per_n)");
  }

  // 3. The rows.
  for (std::size_t r = 1; r < rows.size(); ++r) {
    const TextRow& row = rows[r];
    if (row.fields.size() != names.size()) {
      throw InputError(at_line(row.line) + std::to_string(row.fields.size()) + " fields, the header names " +
                       std::to_string(names.size()));
    }
    const auto field = [&](int c) {
      double v = 0.0;
      if (!parse_number_field(row.fields[c], &v) || !std::isfinite(v)) {
        throw InputError(at_line(row.line) + "column '" + names[c] + "': '" + row.fields[c] + "' is not a finite number");
      }
      return v;
    };
    const double f = field(frequency);
    if (f < 0.0) throw InputError(at_line(row.line) + "column '" + names[frequency] + "': " + row.fields[frequency] + " Hz is negative (allowed: >= 0)");
    if (!frf.frequency_hz.empty() && f <= frf.frequency_hz.back()) {
      throw InputError(at_line(row.line) + "column '" + names[frequency] + "': " + row.fields[frequency] +
                       " Hz does not follow the previous row's frequency (allowed: strictly ascending)");
    }
    std::complex<double> v;
    if (real >= 0) {
      v = {field(real), field(imag)};
    } else {
      const double m = field(magnitude);
      if (m < 0.0) throw InputError(at_line(row.line) + "column '" + names[magnitude] + "': " + row.fields[magnitude] + " is negative (allowed: a magnitude >= 0)");
      v = std::polar(m, field(phase) * phase_scale);
    }
    frf.frequency_hz.push_back(f);
    frf.value.push_back(v);
  }
  if (frf.frequency_hz.size() < kMinFrfPoints) {
    throw InputError(origin + ": " + std::to_string(frf.frequency_hz.size()) + " rows of data (allowed: at least " +
                     std::to_string(kMinFrfPoints) + ", on a grid fine enough to resolve each peak)");
  }
  return frf;
}

MeasuredFrf load_measured_frf(const std::filesystem::path& path, std::optional<FrfQuantity> quantity) {
  return parse_measured_frf(read_text_file(path), path.string(), quantity);
}

}  // namespace evovox::resonance
