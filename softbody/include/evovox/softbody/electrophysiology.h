#pragma once
// Chapter 4's electrophysiology (Cheney 2017, 4.2.2): an action-potential model on the scale of a
// voxel. A conductive cell fires when a cell touching it (one of its 26 grid neighbours) fires,
// half a depolarization period later, unless it is in its absolute refractory period (5
// depolarization periods from its own firing); insulating cells never fire. A firing drives one
// sinusoidal contraction and expansion of a muscle cell (39 % linear amplitude) lasting the
// refractory period, so the cell is back at its rest size before it can fire again. The source of
// the waves is a pacemaker cell beating at a fixed rate, or (4.3.3) touch sensors: every
// conductive cell touching the floor fires when it is not refractory.
//
// Firings are events at exact times (a priority queue), not quantised to the integrator's step:
// a wave advances one cell per conduction delay whatever the step. Only touch sensors, which
// read the floor contact of the last step, fire at step times. SI units (s, Hz).

#include <array>
#include <cstdint>
#include <optional>
#include <queue>
#include <string>
#include <string_view>
#include <vector>

namespace evovox::softbody {

// What starts the waves.
enum class Drive {
  kPacemaker,  // one pacemaker cell beating at MembraneOptions::pacemaker_rate_hz (4.2.2)
  kTouch,      // every conductive cell touching the floor (4.3.3)
};

// Which half of a muscle's sinusoid comes first after it fires (4.3.4).
enum class FirstStroke { kContraction, kExpansion };

// "pacemaker" / "touch", "contraction" / "expansion"; the parsers throw InputError naming `field`.
std::string_view to_string(Drive drive);
std::string_view to_string(FirstStroke stroke);
Drive parse_drive(std::string_view text, const std::string& field);
FirstStroke parse_first_stroke(std::string_view text, const std::string& field);

// The phases of figure 4.3, as pictures colour them.
enum class MembranePhase {
  kResting,         // never fired, or its refractory period is over: it can fire
  kDepolarizing,    // the first depolarization period after firing
  kRepolarizing,    // the first half of the rest of the refractory period
  kHyperpolarized,  // the second half
};

struct MembraneOptions {
  // The depolarization period T_d, s. The seed's numbers follow from its 80 beats per second
  // limit (4.3.2): refractory period 1/80 s = 5 T_d, so T_d = 2.5 ms.
  double depolarization_period_s = 2.5e-3;
  // The absolute refractory period in depolarization periods (4.2.2: 5).
  double refractory_periods = 5.0;
  // The delay before a firing cell excites its neighbours, in depolarization periods (4.2.2: 1/2).
  double conduction_delay_periods = 0.5;
  Drive drive = Drive::kPacemaker;
  // The pacemaker's beats per second (4.3.2: 40, or 80, the most its refractory period allows).
  // Its first beat is at t = 0 of the tissue's clock.
  double pacemaker_rate_hz = 40.0;
  FirstStroke first_stroke = FirstStroke::kContraction;
  // A muscle cell's largest linear strain per voxel side (4.2.2: 39 %).
  double strain_amplitude = 0.39;

  double refractory_period_s() const { return refractory_periods * depolarization_period_s; }
  double conduction_delay_s() const { return conduction_delay_periods * depolarization_period_s; }
  // Positive finite periods (T_d in 1e-6..10 s), refractory >= 1 T_d, delay in (0, refractory],
  // amplitude in (0, 0.9], a pacemaker rate in (0, 1 / refractory period].
  bool IsValid(std::string* error) const;
};

// One simulated voxel's electrical role.
struct TissueCell {
  std::array<int, 3> grid{};  // its cell in the design grid (neighbours touch in the grid)
  bool conductive = false;
  bool muscle = false;
  bool pacemaker = false;  // fires on the pacemaker's beats only (not excited by neighbours)
};

class ExcitableTissue {
 public:
  // `cells`: one per simulated voxel, in the simulator's voxel order. Throws InputError for
  // invalid options, two cells on one grid cell, more than one pacemaker, a pacemaker with the
  // touch drive, or none with the pacemaker drive.
  ExcitableTissue(std::vector<TissueCell> cells, MembraneOptions options);

  // Fires, in time order, everything due at or before `time_s` on the tissue's clock (0 when
  // actuation starts; call with non-decreasing times): pacemaker beats, excitations passed on
  // by firing cells, and with the touch drive every conductive cell with touching[cell] != 0
  // that is not refractory (at time_s). `touching` may be empty with the pacemaker drive.
  void advance_to(double time_s, const std::vector<std::uint8_t>& touching = {});

  // Each cell's actuation strain at `time_s` (after advance_to(time_s)): during a muscle cell's
  // refractory period after firing at t_f, -+amplitude sin(2 pi (t - t_f) / refractory period)
  // (minus for contraction first), otherwise 0. `out` is resized to the cell count.
  void strains(double time_s, std::vector<double>& out);

  MembranePhase phase(std::size_t cell, double time_s) const;
  std::size_t cell_count() const { return cells_.size(); }
  const TissueCell& cell(std::size_t i) const { return cells_[i]; }
  const MembraneOptions& options() const { return options_; }
  // Firing record: how often a cell fired, and when first and last (nullopt: never).
  long firings(std::size_t cell) const { return firings_[cell]; }
  std::optional<double> first_firing_s(std::size_t cell) const;
  std::optional<double> last_firing_s(std::size_t cell) const;
  long total_firings() const { return total_firings_; }
  long pacemaker_beats() const { return beats_; }
  std::size_t conductive_cells() const;

 private:
  struct Event {
    double time_s;
    std::uint32_t cell;
    bool operator>(const Event& o) const { return time_s > o.time_s || (time_s == o.time_s && cell > o.cell); }
  };
  bool refractory_at(std::size_t cell, double time_s) const;
  void fire(std::size_t cell, double time_s);

  std::vector<TissueCell> cells_;
  MembraneOptions options_;
  double refractory_s_ = 0.0, delay_s_ = 0.0, tolerance_s_ = 0.0;
  // Conductive, non-pacemaker neighbours of each cell (compressed rows).
  std::vector<std::uint32_t> neighbour_begin_, neighbours_;
  std::optional<std::uint32_t> pacemaker_;
  long beats_ = 0;  // beats fired so far: the next is at beats_ / rate
  std::priority_queue<Event, std::vector<Event>, std::greater<Event>> pending_;
  std::vector<long> firings_;
  std::vector<double> first_s_, last_s_;  // valid where firings_ > 0
  long total_firings_ = 0;
  std::vector<std::uint32_t> active_;  // muscle cells within their actuation after a firing
  std::vector<std::uint8_t> is_active_;
  double clock_s_ = 0.0;
};

}  // namespace evovox::softbody
