#include "evovox/softbody/electrophysiology.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <map>
#include <numbers>

#include "evovox/materials/input_error.h"

namespace evovox::softbody {

std::string_view to_string(Drive drive) { return drive == Drive::kPacemaker ? "pacemaker" : "touch"; }
std::string_view to_string(FirstStroke stroke) {
  return stroke == FirstStroke::kContraction ? "contraction" : "expansion";
}

Drive parse_drive(std::string_view text, const std::string& field) {
  if (text == "pacemaker") return Drive::kPacemaker;
  if (text == "touch") return Drive::kTouch;
  throw InputError(field + " = '" + std::string(text) + "' (allowed: pacemaker, touch)");
}

FirstStroke parse_first_stroke(std::string_view text, const std::string& field) {
  if (text == "contraction") return FirstStroke::kContraction;
  if (text == "expansion") return FirstStroke::kExpansion;
  throw InputError(field + " = '" + std::string(text) + "' (allowed: contraction, expansion)");
}

bool MembraneOptions::IsValid(std::string* error) const {
  const auto fail = [error](const std::string& message) {
    if (error) *error = message;
    return false;
  };
  if (!(depolarization_period_s >= 1e-6 && depolarization_period_s <= 10.0)) {
    return fail("depolarization_period_s must lie in 1e-6..10 s");
  }
  if (!(refractory_periods >= 1.0 && refractory_periods <= 1000.0)) {
    return fail("refractory_periods must lie in 1..1000 depolarization periods");
  }
  if (!(conduction_delay_periods > 0.0 && conduction_delay_periods <= refractory_periods)) {
    return fail("conduction_delay_periods must lie in (0, refractory_periods]");
  }
  if (!(strain_amplitude > 0.0 && strain_amplitude <= 0.9)) return fail("strain_amplitude must lie in (0, 0.9]");
  // The pacemaker is a cell too: it cannot beat again before its refractory period is over
  // (the seed's 80 beats per second limit, 4.3.2).
  const double fastest = 1.0 / refractory_period_s();
  if (!(pacemaker_rate_hz > 0.0 && pacemaker_rate_hz <= fastest * (1.0 + 1e-9))) {
    return fail("pacemaker_rate_hz = " + std::to_string(pacemaker_rate_hz) + " must lie in (0, " +
                std::to_string(fastest) + "] (one beat per refractory period of " +
                std::to_string(refractory_period_s()) + " s at most)");
  }
  return true;
}

ExcitableTissue::ExcitableTissue(std::vector<TissueCell> cells, MembraneOptions options)
    : cells_(std::move(cells)), options_(options) {
  std::string error;
  if (!options_.IsValid(&error)) throw InputError("electrophysiology: " + error);
  refractory_s_ = options_.refractory_period_s();
  delay_s_ = options_.conduction_delay_s();
  // Event times are sums of a few delays and beats: a cell excited exactly as its refractory
  // period ends (80 beats per second) must count as recovered despite rounding.
  tolerance_s_ = 1e-9 * refractory_s_;
  const std::size_t n = cells_.size();
  std::map<std::array<int, 3>, std::uint32_t> at;
  for (std::size_t i = 0; i < n; ++i) {
    if (!at.emplace(cells_[i].grid, static_cast<std::uint32_t>(i)).second) {
      throw InputError("electrophysiology: two cells on grid cell (" + std::to_string(cells_[i].grid[0]) + ", " +
                       std::to_string(cells_[i].grid[1]) + ", " + std::to_string(cells_[i].grid[2]) + ")");
    }
    if (cells_[i].pacemaker) {
      if (pacemaker_) throw InputError("electrophysiology: more than one pacemaker cell");
      pacemaker_ = static_cast<std::uint32_t>(i);
    }
  }
  if (options_.drive == Drive::kPacemaker && !pacemaker_) {
    throw InputError("electrophysiology: the pacemaker drive needs a pacemaker cell");
  }
  if (options_.drive == Drive::kTouch && pacemaker_) {
    throw InputError("electrophysiology: the touch drive has no pacemaker cell");
  }
  // The Moore neighbourhood: cells whose grid positions differ by at most one along each axis.
  neighbour_begin_.assign(n + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    neighbour_begin_[i] = static_cast<std::uint32_t>(neighbours_.size());
    if (!cells_[i].conductive && !cells_[i].pacemaker) continue;  // an insulator passes nothing on
    const auto& g = cells_[i].grid;
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          if (dx == 0 && dy == 0 && dz == 0) continue;
          const auto found = at.find({g[0] + dx, g[1] + dy, g[2] + dz});
          if (found == at.end()) continue;
          const TissueCell& other = cells_[found->second];
          if (other.conductive && !other.pacemaker) neighbours_.push_back(found->second);
        }
  }
  neighbour_begin_[n] = static_cast<std::uint32_t>(neighbours_.size());
  firings_.assign(n, 0);
  first_s_.assign(n, 0.0);
  last_s_.assign(n, 0.0);
  is_active_.assign(n, 0);
}

std::optional<double> ExcitableTissue::first_firing_s(std::size_t cell) const {
  if (firings_[cell] == 0) return std::nullopt;
  return first_s_[cell];
}

std::optional<double> ExcitableTissue::last_firing_s(std::size_t cell) const {
  if (firings_[cell] == 0) return std::nullopt;
  return last_s_[cell];
}

std::size_t ExcitableTissue::conductive_cells() const {
  return static_cast<std::size_t>(
      std::count_if(cells_.begin(), cells_.end(), [](const TissueCell& c) { return c.conductive; }));
}

bool ExcitableTissue::refractory_at(std::size_t cell, double time_s) const {
  return firings_[cell] > 0 && time_s < last_s_[cell] + refractory_s_ - tolerance_s_;
}

void ExcitableTissue::fire(std::size_t cell, double time_s) {
  assert(!refractory_at(cell, time_s));
  if (firings_[cell] == 0) first_s_[cell] = time_s;
  last_s_[cell] = time_s;
  ++firings_[cell];
  ++total_firings_;
  if (cells_[cell].muscle && !is_active_[cell]) {
    is_active_[cell] = 1;
    active_.push_back(static_cast<std::uint32_t>(cell));
  }
  for (std::uint32_t k = neighbour_begin_[cell]; k < neighbour_begin_[cell + 1]; ++k) {
    const std::uint32_t next = neighbours_[k];
    // Only a neighbour still able to fire then needs the event.
    if (!refractory_at(next, time_s + delay_s_)) pending_.push({time_s + delay_s_, next});
  }
}

void ExcitableTissue::advance_to(double time_s, const std::vector<std::uint8_t>& touching) {
  assert(time_s + tolerance_s_ >= clock_s_);
  clock_s_ = std::max(clock_s_, time_s);
  const double beat_s = 1.0 / options_.pacemaker_rate_hz;
  while (true) {
    const bool beat_due = pacemaker_ && static_cast<double>(beats_) * beat_s <= time_s + tolerance_s_;
    const bool event_due = !pending_.empty() && pending_.top().time_s <= time_s + tolerance_s_;
    if (!beat_due && !event_due) break;
    const double beat_time = static_cast<double>(beats_) * beat_s;
    if (beat_due && (!event_due || beat_time <= pending_.top().time_s)) {
      ++beats_;
      fire(*pacemaker_, beat_time);  // its own clock: never refractory on a beat (rate <= 1 / refractory)
      continue;
    }
    const Event e = pending_.top();
    pending_.pop();
    if (!refractory_at(e.cell, e.time_s)) fire(e.cell, e.time_s);
  }
  if (options_.drive == Drive::kTouch && !touching.empty()) {
    if (touching.size() != cells_.size()) {
      throw InputError("electrophysiology: " + std::to_string(touching.size()) + " contact flags for " +
                       std::to_string(cells_.size()) + " cells");
    }
    for (std::size_t i = 0; i < cells_.size(); ++i) {
      if (touching[i] && cells_[i].conductive && !refractory_at(i, time_s)) fire(i, time_s);
    }
  }
}

void ExcitableTissue::strains(double time_s, std::vector<double>& out) {
  out.assign(cells_.size(), 0.0);
  const double sign = options_.first_stroke == FirstStroke::kContraction ? -1.0 : 1.0;
  const double omega = 2.0 * std::numbers::pi / refractory_s_;
  std::size_t kept = 0;
  for (const std::uint32_t c : active_) {
    const double since = time_s - last_s_[c];
    if (since >= refractory_s_) {
      is_active_[c] = 0;  // back at its rest size
      continue;
    }
    out[c] = sign * options_.strain_amplitude * std::sin(omega * std::max(0.0, since));
    active_[kept++] = c;
  }
  active_.resize(kept);
}

MembranePhase ExcitableTissue::phase(std::size_t cell, double time_s) const {
  if (firings_[cell] == 0) return MembranePhase::kResting;
  const double since = time_s - last_s_[cell];
  if (since < 0.0 || since >= refractory_s_) return MembranePhase::kResting;
  const double depolarization = options_.depolarization_period_s;
  if (since < depolarization) return MembranePhase::kDepolarizing;
  if (since < depolarization + 0.5 * (refractory_s_ - depolarization)) return MembranePhase::kRepolarizing;
  return MembranePhase::kHyperpolarized;
}

}  // namespace evovox::softbody
