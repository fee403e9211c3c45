// The evovox command as a user runs it: exit codes, errors and machine-readable output.

#include <gtest/gtest.h>

#include "support/cli.h"
#include "support/files.h"
#include "evovox/materials/material_library.h"
#include "evovox/materials/voxel_layout.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <numbers>
#include <sstream>
#include <iterator>

#include <nlohmann/json.hpp>

#include "evovox/materials/vxa.h"

namespace {

using evovox::test::CliRun;

CliRun run(const std::string& arguments) { return evovox::test::run_cli(arguments); }

// paper-two as a part printed with it might be: the stiff material 5 % stiffer.
void write_printed_library(const std::filesystem::path& file) {
  std::ofstream(file) << R"({"name": "printed", "materials": [
      {"name": "soft", "youngs_modulus_pa": 1.0e9, "poisson_ratio": 0.3, "density_kg_per_m3": 1000.0},
      {"name": "stiff", "youngs_modulus_pa": 1.05e10, "poisson_ratio": 0.3, "density_kg_per_m3": 1000.0}]})";
}

// A misspelt option is named as such, whatever else the command line holds: before the check,
// the value after an unknown option was read as a run directory ("Directory does not exist:
// bar") and a missing required option was reported instead of the misspelt one.
TEST(Cli, UnknownOptionsAreNamedWithTheNearestOnes) {
  using evovox::test::expect_refused;
  expect_refused("stats a b --foo bar", "--foo is not an option of `evovox stats` (all of its options: evovox stats --help)");
  expect_refused("report run --out page.html", "--out is not an option of `evovox report`");
  expect_refused("simulate robot.vxa --cycle=3", "--cycle is not an option of `evovox simulate`; did you mean --cycles?");
  expect_refused("tune --generation 3", "did you mean --generations?");
  expect_refused("tune --seeds 3", "did you mean --seed?");
  // Known options in either form pass; after a lone "--" nothing is read as an option.
  const auto known = evovox::test::run_cli("modes --shape=4x2 --modes 2");
  EXPECT_EQ(known.exit_code, 0) << known.output;
  const auto after = evovox::test::run_cli("modes --shape 4x2 -- --x");
  EXPECT_EQ(after.exit_code, 2) << after.output;
  EXPECT_EQ(after.output.find("is not an option of"), std::string::npos) << after.output;
}

// A value given to a flag is left over; CLI11 said only that it "was not expected".
TEST(Cli, AValueAfterAFlagIsSaidToBeOne) {
  using evovox::test::expect_refused;
  expect_refused("modes --shape 4x2 --json out.json",
                 "--json takes no value, so 'out.json' was not expected (--json: Machine-readable output; evovox modes --help)");
  expect_refused("tune --quiet run1", "--quiet takes no value, so 'run1' was not expected");
  // Other leftovers keep CLI11's message.
  const auto stray = evovox::test::run_cli("modes --shape 4x2 stray");
  EXPECT_EQ(stray.exit_code, 2) << stray.output;
  EXPECT_NE(stray.output.find("The following argument was not expected: stray"), std::string::npos) << stray.output;
  EXPECT_EQ(stray.output.find("takes no value"), std::string::npos) << stray.output;
}

TEST(Cli, ModesOnTheDefaultBeam) {
  const CliRun r = run("modes --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto doc = nlohmann::json::parse(r.output);
  EXPECT_EQ(doc["status"], "converged");
  EXPECT_EQ(doc["nodes"], 1301);
  EXPECT_EQ(doc["elements"], 400);
  ASSERT_EQ(doc["frequencies_hz"].size(), 10u);
  // All-stiff 40x10 beam of 1 mm voxels (checked against ccx in test_calculix at nu = 0).
  EXPECT_NEAR(doc["frequencies_hz"][0].get<double>(), 3056.6, 1.0);
  // What the solve used: AMD in 2-D; in 3-D the better of AMD and METIS (METIS on 20x6x3).
  EXPECT_EQ(doc["factorization"]["ordering"], "amd");
  EXPECT_GT(doc["factorization"]["factor_nonzeros"].get<long>(), doc["free_dofs"].get<long>());
  const auto solid = nlohmann::json::parse(run("modes --shape 20x6x3 --json").output);
  EXPECT_EQ(solid["factorization"]["ordering"], "metis");
  EXPECT_NE(run("modes --shape 20x6x3").output.find("(metis ordering, "), std::string::npos);
}

// --effective-mass: each mode's share of the free mass per rigid motion, in the table and in
// JSON; the 3-D beam's first bending share is the one ccx gives (test_calculix checks every mode).
TEST(Cli, ModesGiveEffectiveMassesOnRequest) {
  const CliRun r = run("modes --shape 20x4x2 --modes 6 --effective-mass --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto doc = nlohmann::json::parse(r.output);
  const auto& mass = doc["effective_mass"];
  EXPECT_EQ(mass["motions"], nlohmann::json({"x", "y", "z", "rx", "ry", "rz"}));
  ASSERT_EQ(mass["fractions"].size(), 6u);
  EXPECT_NEAR(mass["fractions"][0][2].get<double>(), 0.61655, 1e-4);  // ccx: 0.9766136e-4 of 1.584e-4 kg
  EXPECT_NEAR(mass["totals"][0].get<double>(), 1.584e-4, 1e-9);
  for (int j = 0; j < 6; ++j) {
    double sum = 0.0;
    for (int i = 0; i < 6; ++i) {
      const double f = mass["fractions"][i][j].get<double>();
      EXPECT_NEAR(f, mass["effective_masses"][i][j].get<double>() / mass["totals"][j].get<double>(), 1e-12);
      sum += f;
    }
    EXPECT_NEAR(mass["fraction_sums"][j].get<double>(), sum, 1e-12);
    EXPECT_LE(sum, 1.0);
  }
  EXPECT_FALSE(nlohmann::json::parse(run("modes --shape 20x4x2 --modes 6 --json").output).contains("effective_mass"));

  const CliRun table = run("modes --shape 40x4 --modes 6 --effective-mass");
  ASSERT_EQ(table.exit_code, 0) << table.output;
  EXPECT_NE(table.output.find("effective modal mass"), std::string::npos) << table.output;
  // 2-D: the plane's three motions; the first mode is the first bending mode (61.6 % of y).
  EXPECT_NE(table.output.find("         x         y        rz"), std::string::npos) << table.output;
  EXPECT_NE(table.output.find("   1     0.000    61.5"), std::string::npos) << table.output;
}

// --frf: the base-excited transmissibility as CSV, peaking at the first natural frequency (a
// point of the grid), 1 at rest; options that need it, a free part and a point off the part refused.
TEST(Cli, ModesWriteTheTransmissibilityUnderBaseExcitation) {
  const auto dir = evovox::test::fresh_directory("cli-frf");
  const std::string csv = (dir / "frf.csv").string();
  const CliRun r = run("modes --shape 40x4 --modes 5 --frf " + csv + " --frf-points 200 --damping 0.05 --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto doc = nlohmann::json::parse(r.output);
  const double f1 = doc["frequencies_hz"][0].get<double>();
  EXPECT_DOUBLE_EQ(doc["frf"]["peak"]["frequency_hz"].get<double>(), f1);
  // 1 / (2 zeta) = 10 times the first mode's share of the tip's motion (about 1.5).
  EXPECT_NEAR(doc["frf"]["peak"]["magnitude"].get<double>(), 15.5, 1.0);
  EXPECT_EQ(doc["frf"]["node_m"], nlohmann::json({0.04, 0.002, 0.0}));
  EXPECT_FALSE(doc.contains("effective_mass"));
  std::istringstream lines(evovox::test::read_file(csv));
  std::string line;
  std::getline(lines, line);
  EXPECT_EQ(line, "frequency_hz,magnitude,phase_deg,real,imag");
  std::getline(lines, line);
  EXPECT_EQ(line, "0,1,0.000000,1,0");
  int rows = 1;
  while (std::getline(lines, line)) ++rows;
  EXPECT_EQ(rows, 200 + 4);  // and the four natural frequencies below the top of the range

  using evovox::test::expect_refused;
  expect_refused("modes --damping 0.1", "--damping: describes the frequency response that --frf FILE writes");
  expect_refused("modes --clamp none --skip-rigid --frf " + csv, "no supports to move");
  expect_refused("modes --frf " + csv + " --response-at 0.5,0.5",
                 "from the part's nearest node (allowed: within one voxel edge");
  expect_refused("modes --frf " + csv + " --base-motion z", "--base-motion = 'z': allowed x, y");
  expect_refused("modes --frf " + csv + " --frf-range 10:5", "--frf-range: LOW:HIGH in Hz with 0 <= LOW < HIGH");
  expect_refused("modes --frf " + csv + " --frf-range 0:inf", "--frf-range: LOW:HIGH in Hz with 0 <= LOW < HIGH");
  expect_refused("modes --frf " + csv + " --damping nan", "--damping: the damping ratio is nan, allowed [0, 1)");
  expect_refused("modes --frf " + csv + " --damping 0.01,0.02",
                 "--damping: 2 damping ratios for 10 modes (allowed: one for every mode, or one for all) (--modes 10)");
  expect_refused("modes --frf " + csv + " --modes 2 --damping 0.01,1", "--damping: the damping ratio of mode 2 is 1.000000");
  expect_refused("modes --frf " + csv + " --rayleigh -1,0", "--rayleigh: the Rayleigh coefficients are alpha -1.000000 1/s");
  expect_refused("modes --frf " + csv + " --rayleigh 1,1e300", "allowed 0 .. 1e30 each");
  expect_refused("modes --frf " + csv + " --rayleigh 1,0 --damping 0.1", "--rayleigh: sets the damping as --damping does");
  expect_refused("modes --rayleigh 1,0", "--rayleigh: describes the frequency response that --frf FILE writes");
  // Each mode's ratio as used: given per mode, or from Rayleigh's alpha and beta.
  const CliRun per_mode = run("modes --shape 40x4 --modes 3 --frf " + csv + " --damping 0.01,0.02,0.03 --json");
  ASSERT_EQ(per_mode.exit_code, 0) << per_mode.output;
  const auto per_mode_doc = nlohmann::json::parse(per_mode.output);
  EXPECT_EQ(per_mode_doc["frf"]["damping"]["model"], "per_mode");
  EXPECT_EQ(per_mode_doc["frf"]["damping"]["ratios"], nlohmann::json({0.01, 0.02, 0.03}));
  EXPECT_TRUE(per_mode_doc["frf"]["damping_ratio"].is_null());
  const CliRun rayleigh = run("modes --shape 40x4 --modes 3 --frf " + csv + " --rayleigh 100,1e-7 --json");
  ASSERT_EQ(rayleigh.exit_code, 0) << rayleigh.output;
  const auto rayleigh_doc = nlohmann::json::parse(rayleigh.output);
  EXPECT_EQ(rayleigh_doc["frf"]["damping"]["model"], "rayleigh");
  for (int i = 0; i < 3; ++i) {
    const double omega = 2.0 * std::numbers::pi * rayleigh_doc["frequencies_hz"][i].get<double>();
    EXPECT_NEAR(rayleigh_doc["frf"]["damping"]["ratios"][i].get<double>(), 100.0 / (2.0 * omega) + 1e-7 * omega / 2.0, 1e-12);
  }
  expect_refused("modes --frf " + csv + " --response-at nan,0", "--response-at: coordinates are finite numbers (metres)");

  // With --write-ccx, the same excitation for CalculiX (test_calculix runs such decks): 3-D only.
  const std::string deck = (dir / "base.inp").string();
  const CliRun solid = run("modes --shape 10x3x2 --modes 6 --frf " + csv + " --base-motion z --write-ccx " + deck);
  ASSERT_EQ(solid.exit_code, 0) << solid.output;
  const std::string text = evovox::test::read_file(deck);
  EXPECT_NE(text.find("*STEADY STATE DYNAMICS"), std::string::npos);
  EXPECT_NE(text.find("*BASE MOTION, DOF=3, AMPLITUDE=UNIT, TYPE=DISPLACEMENT"), std::string::npos);
  EXPECT_NE(text.find("*MODAL DAMPING\n1, 6, 0.02"), std::string::npos);
  expect_refused("modes --frf " + csv + " --write-ccx " + deck, "ccx's plane elements (expanded to bricks) do not move");
}

// --frf with --force-at: the receptance to a point force (a hammer test), the accelerance's
// peak at the first natural frequency; the static compliance at 0 Hz; a free part allowed (its
// grid starts above 0 Hz, its accelerance there the rigid mass line); what does not fit refused.
TEST(Cli, ModesWriteTheReceptanceToAPointForce) {
  const auto dir = evovox::test::fresh_directory("cli-frf-force");
  const std::string csv = (dir / "force.csv").string();
  const CliRun r = run("modes --shape 40x4 --modes 5 --frf " + csv + " --force-at 0.04,0.002 --frf-points 200 --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto doc = nlohmann::json::parse(r.output);
  EXPECT_EQ(doc["frf"]["excitation"], "force");
  EXPECT_EQ(doc["frf"]["force_node_m"], nlohmann::json({0.04, 0.002, 0.0}));
  EXPECT_EQ(doc["frf"]["node_m"], nlohmann::json({0.04, 0.002, 0.0}));
  EXPECT_DOUBLE_EQ(doc["frf"]["peak"]["frequency_hz"].get<double>(), doc["frequencies_hz"][0].get<double>());
  std::istringstream lines(evovox::test::read_file(csv));
  std::string line;
  std::getline(lines, line);
  EXPECT_EQ(line, "frequency_hz,magnitude_m_per_n,phase_deg,real_m_per_n,imag_m_per_n,accelerance_m_per_s2_per_n");
  std::getline(lines, line);
  // At rest the tip's static compliance: L^3 / (3 E I) = 0.04^3 / (3 * 1e10 * 0.001 * 0.004^3 / 12)
  // = 4.0e-4 m/N for the all-stiff beam, a little more with shear (measured 4.018e-4).
  const double statics = std::stod(line.substr(2, line.find(',', 2) - 2));
  EXPECT_NEAR(statics / 4.0e-4, 1.0, 0.01) << line;
  EXPECT_EQ(line.substr(0, 2), "0,");

  // Free: three rigid modes, no point at 0 Hz; along x through the middle, far below the first
  // elastic mode, the accelerance is 1/m (40 x 4 x 1 mm^3 of paper-two's 1000 kg/m^3).
  const CliRun free = run("modes --shape 40x4 --clamp none --modes 6 --frf " + csv +
                          " --force-at 0.02,0.002 --force-direction x --frf-points 100 --frf-range 0:10");
  ASSERT_EQ(free.exit_code, 0) << free.output;
  std::istringstream free_lines(evovox::test::read_file(csv));
  std::getline(free_lines, line);
  std::getline(free_lines, line);
  EXPECT_EQ(line.substr(0, 4), "0.1,") << line;
  const double accelerance = std::stod(line.substr(line.rfind(',') + 1));
  EXPECT_NEAR(accelerance * 1000.0 * 0.04 * 0.004 * 0.001, 1.0, 1e-6) << line;

  using evovox::test::expect_refused;
  expect_refused("modes --force-at 0.04,0.002", "--force-at: describes the frequency response that --frf FILE writes");
  expect_refused("modes --frf " + csv + " --force-at 0.04,0.002 --base-motion x",
                 "--base-motion: moves the supports, and --force-at drives the part with a force instead");
  expect_refused("modes --frf " + csv + " --force-direction x", "--force-direction: is the direction of the force");
  expect_refused("modes --frf " + csv + " --force-at 0,0.002", "--force-at: the nearest node (0, 0.002, 0) m is clamped");
  expect_refused("modes --frf " + csv + " --force-at 0.04,0.002 --response-at 0,0",
                 "--response-at: the nearest node (0, 0, 0) m is clamped");
  expect_refused("modes --frf " + csv + " --force-at 0.04,0.002 --force-direction z", "--force-direction = 'z': allowed x, y");
  expect_refused("modes --frf " + csv + " --force-at 0.5,0.002", "--force-at 0.5,0.002 lies");
  expect_refused("modes --frf " + csv + " --force-at 0.04,0.002,0", "--force-at: 2 coordinates (metres) for a 2-D part");
  expect_refused("modes --clamp none --modes 3 --frf " + csv + " --force-at 0.04,0.002",
                 "every mode computed is a rigid-body mode");
  expect_refused("modes --clamp none --skip-rigid --frf " + csv + " --force-at 0.04,0.002",
                 "--skip-rigid: leaves out the rigid-body modes, and a free part's response to a force needs them");

  // With --write-ccx, the same force for CalculiX (test_calculix runs such decks): 3-D and clamped.
  const std::string deck = (dir / "force.inp").string();
  const CliRun solid = run("modes --shape 10x3x2 --modes 6 --frf " + csv + " --force-at 0.01,0.0015,0.001 --write-ccx " + deck);
  ASSERT_EQ(solid.exit_code, 0) << solid.output;
  const std::string text = evovox::test::read_file(deck);
  EXPECT_NE(text.find("*STEADY STATE DYNAMICS"), std::string::npos);
  EXPECT_NE(text.find("*CLOAD, AMPLITUDE=UNIT\n"), std::string::npos);
  EXPECT_EQ(text.find("*BASE MOTION"), std::string::npos);
  expect_refused("modes --frf " + csv + " --force-at 0.04,0.002 --write-ccx " + deck,
                 "ccx's steady-state dynamics of plane elements (expanded to bricks) misreads a point force");
  expect_refused("modes --shape 10x3x2 --clamp none --modes 9 --frf " + csv + " --force-at 0.01,0.0015,0.001 --write-ccx " +
                     deck,
                 "answers a free part (rigid-body modes) with NaN");
}

// A roving test from one solve: one --frf file per --response-at point, each the file a run for
// that point alone writes, to the byte; the JSON lists every response.
TEST(Cli, ModesFrfWritesARovingTestFromOneSolve) {
  const auto dir = evovox::test::fresh_directory("cli-frf-roving");
  const std::string a = (dir / "a.csv").string(), b = (dir / "b.csv").string(), alone = (dir / "alone.csv").string();
  const std::string common = "modes --shape 40x4 --modes 5 --force-at 0.04,0.002 --frf-points 300";
  const CliRun both = run(common + " --frf " + a + " --response-at 0.02,0.004 --frf " + b + " --response-at 0.03,0 --json");
  ASSERT_EQ(both.exit_code, 0) << both.output;
  const auto doc = nlohmann::json::parse(both.output);
  ASSERT_EQ(doc["frf"]["responses"].size(), 2u) << doc["frf"].dump(1);
  EXPECT_EQ(doc["frf"]["responses"][0]["file"], a);
  EXPECT_EQ(doc["frf"]["responses"][1]["node_m"], nlohmann::json({0.03, 0.0, 0.0}));
  EXPECT_EQ(doc["frf"]["node_m"], doc["frf"]["responses"][0]["node_m"]);
  EXPECT_EQ(doc["frf"]["peak"], doc["frf"]["responses"][0]["peak"]);
  for (const auto& [file, at] : {std::pair{a, "0.02,0.004"}, std::pair{b, "0.03,0"}}) {
    ASSERT_EQ(run(common + " --frf " + alone + " --response-at " + at).exit_code, 0);
    EXPECT_EQ(evovox::test::read_file(file), evovox::test::read_file(alone)) << at;
  }
  EXPECT_NE(evovox::test::read_file(a), evovox::test::read_file(b));

  using evovox::test::expect_refused;
  expect_refused(common + " --frf " + a + " --frf " + b + " --response-at 0.02,0.004",
                 "--response-at is given 1 times for 2 --frf files (allowed: one point per file");
  expect_refused(common + " --frf " + a + " --frf " + b, "--response-at is given 0 times for 2 --frf files");
  expect_refused(common + " --frf " + a + " --response-at 0.02,0.004 --frf " + a + " --response-at 0.03,0",
                 "--frf " + a + " is given twice");
  expect_refused(common + " --frf " + a + " --response-at 0.02,0.004 --frf " + b + " --response-at 0,0",
                 "--response-at: the nearest node (0, 0, 0) m is clamped");
  expect_refused("modes --shape 10x3x2 --modes 6 --force-at 0.01,0.0015,0.001 --frf " + a + " --response-at 0.01,0,0 --frf " +
                     b + " --response-at 0.005,0,0 --write-ccx " + (dir / "deck.inp").string(),
                 "--write-ccx with --frf: the deck computes the response of one point, and 2 are asked for");
  std::filesystem::remove_all(dir);
}

// modal-fit: a hammer test of a "printed" part (stiff material 5 % stiffer than paper-two), its
// receptance fitted for the modes it shows, written as calibrate's table once each peak has its
// mode number, and calibrate gives the printed modulus back; what does not fit refused, with no
// table written.
TEST(Cli, ModalFitTurnsAHammerTestIntoCalibratesTable) {
  const auto dir = evovox::test::fresh_directory("cli-modal-fit");
  const std::string layout = std::string(EVOVOX_SOURCE_DIR) + "/data/layouts/checker-40x10.json";
  write_printed_library(dir / "printed.json");
  const std::string hammer = (dir / "hammer.csv").string(), table = (dir / "fitted.csv").string();
  const CliRun measured = run("modes --layout " + layout + " --materials " + (dir / "printed.json").string() +
                              " --modes 6 --json --frf " + hammer +
                              " --force-at 0.04,0.01 --response-at 0.04,0.01 --frf-range 0:40000 --frf-points 8001");
  ASSERT_EQ(measured.exit_code, 0) << measured.output;
  const auto truth = nlohmann::json::parse(measured.output)["frequencies_hz"];

  // Struck along y, the part shows its bending modes 1, 2, 4 and 5 (3 is the extension mode).
  const CliRun fit = run("modal-fit " + hammer + " --json --out " + table);
  ASSERT_EQ(fit.exit_code, 0) << fit.output;
  const auto doc = nlohmann::json::parse(fit.output);
  EXPECT_EQ(doc["status"], "converged");
  EXPECT_EQ(doc["quantity"], "receptance");
  ASSERT_EQ(doc["modes"].size(), 4u) << doc.dump(1);
  const int shown[] = {1, 2, 4, 5};
  for (std::size_t i = 0; i < 4; ++i) {
    const auto& m = doc["modes"][i];
    // Mode 5 is nearest mode 6, which the response does not show: its window's background.
    EXPECT_NEAR(m["frequency_hz"].get<double>() / truth[shown[i] - 1].get<double>(), 1.0, i < 3 ? 1e-6 : 3e-5) << i;
    EXPECT_NEAR(m["damping_ratio"].get<double>(), 0.02, 1e-5) << i;
    EXPECT_TRUE(m["mode"].is_null());
  }
  // Peaks are not modes: calibrate refuses the table until each peak says which mode it is.
  const std::string calibrate = "calibrate --layout " + layout + " --materials paper-two --fit E --fit-materials stiff --json --out " +
                                (dir / "calibrated.json").string() + " --measured " + table;
  evovox::test::expect_refused(calibrate, "numbers the peaks a test showed, not the model's modes");
  ASSERT_EQ(run("modal-fit " + hammer + " --mode-numbers 1,2,4,5 --out " + table).exit_code, 0);
  const CliRun calibrated = run(calibrate);
  ASSERT_EQ(calibrated.exit_code, 0) << calibrated.output;
  EXPECT_NEAR(nlohmann::json::parse(calibrated.output)["parameters"][0]["estimate"].get<double>() / 1.05e10, 1.0, 1e-4);

  // The model beside the measurement; the accelerance read as such when --quantity says so.
  const std::string model = (dir / "model.csv").string();
  ASSERT_EQ(run("modal-fit " + hammer + " --write-model " + model).exit_code, 0);
  EXPECT_EQ(evovox::test::read_file(model).substr(0, 72),
            "frequency_hz,measured_real,measured_imag,model_real,model_imag,relative_");
  const CliRun band = run("modal-fit " + hammer + " --band 5000:25000 --json");
  ASSERT_EQ(band.exit_code, 0) << band.output;
  EXPECT_EQ(nlohmann::json::parse(band.output)["modes"].size(), 2u);

  using evovox::test::expect_refused;
  std::filesystem::remove(table);
  expect_refused("modal-fit " + hammer + " --mode-numbers 1,2 --out " + table, "--mode-numbers names 2 modes, the fit found 4");
  expect_refused("modal-fit " + hammer + " --mode-numbers 2,1", "--mode-numbers: the model's mode number of each fitted mode");
  expect_refused("modal-fit " + hammer + " --band 5:1", "--band 5:1: allowed a low frequency >= 0 Hz below the high one");
  expect_refused("modal-fit " + hammer + " --min-prominence 0.5", "--min-prominence 0.5: allowed a finite ratio above 1");
  expect_refused("modal-fit " + hammer + " --window 0.5", "--window 0.5: allowed 1..1000");
  EXPECT_FALSE(std::filesystem::exists(table));
  std::ofstream(dir / "unnamed.csv") << "f_hz,re,im\n1,1,1\n2,1,1\n3,1,1\n4,1,1\n5,1,1\n6,1,1\n7,1,1\n8,1,1\n";
  expect_refused("modal-fit " + (dir / "unnamed.csv").string(), "give --quantity");
  const CliRun between = run("modal-fit " + hammer + " --band 35000:40000");
  EXPECT_EQ(between.exit_code, 1) << between.output;  // no resonance there: a status, not bad input
  EXPECT_NE(between.output.find("modal fit no_peaks: " + hammer + ": "), std::string::npos) << between.output;
  std::filesystem::remove_all(dir);
}

// modes --mac-at: pre-test analysis. Two points at the free end cannot tell the bending modes
// apart; four along the top edge and one along x at the end tell every mode apart but the two
// extension modes (only the one x point sees them); points off the part are refused before the solve.
TEST(Cli, ModesMacAtSaysWhichModesAPlannedTestCanTellApart) {
  const CliRun end = run("modes --modes 6 --json --mac-at 0.04,0:y --mac-at 0.04,0.01:y");
  ASSERT_EQ(end.exit_code, 0) << end.output;
  const auto a = nlohmann::json::parse(end.output)["auto_mac"];
  EXPECT_GT(a["largest"].get<double>(), 0.999);
  ASSERT_EQ(a["mac"].size(), 6u);
  EXPECT_NEAR(a["mac"][0][0].get<double>(), 1.0, 1e-12);
  EXPECT_GT(a["mac"][0][1].get<double>(), 0.999);  // bending modes 1 and 2 look the same there
  const CliRun edge = run("modes --modes 6 --json --mac-at 0.01,0.01:y --mac-at 0.02,0.01:y --mac-at 0.03,0.01:y "
                          "--mac-at 0.04,0.01:y --mac-at 0.04,0.005:x");
  ASSERT_EQ(edge.exit_code, 0) << edge.output;
  const auto b = nlohmann::json::parse(edge.output)["auto_mac"];
  EXPECT_EQ(b["most_alike_modes"], nlohmann::json::array({3, 6}));
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) {
      const bool extension_pair = (i == 2 && j == 5) || (i == 5 && j == 2);
      if (i != j && !extension_pair) {
        EXPECT_LT(b["mac"][i][j].get<double>(), 0.2) << i << "," << j;
      }
    }
  const CliRun text = run("modes --modes 3 --mac-at 0.02,0.01:y --mac-at 0.04,0.01:y");
  EXPECT_NE(text.output.find("auto-MAC at the 2 --mac-at points"), std::string::npos) << text.output;
  using evovox::test::expect_refused;
  expect_refused("modes --mac-at 0.2,0.01:y --mac-at 0.04,0.01:y",
                 "--mac-at: the point (0.2, 0.01, 0) m along y lies 0.16 m from the part's nearest node");
  expect_refused("modes --mac-at 0.02,0.01:z --mac-at 0.04,0.01:y", "measured along z, and a 2-D part moves in x and y");
  expect_refused("modes --mac-at 0.02,0.01:y", "--mac-at: one point has no shape");
  expect_refused("modes --mac-at 0.02:y --mac-at 0.04,0.01:y", "--mac-at '0.02:y': allowed X,Y[,Z]:DIR");
  expect_refused("modes --mac-at 0.02,0.01:y --mac-at 0.04,0.01:y --mac-at 0.02,0.01:y",
                 "--mac-at '0.02,0.01:y' is given twice");
}

// modal-fit of several points (a roving accelerometer) writes the modes' shapes; calibrate
// --shapes pairs them with the model's modes by MAC, with no mode numbers from the user, and gives
// the printed modulus back; options that do not go together are refused.
TEST(Cli, ModalFitOfSeveralPointsPairsByShapeForCalibrate) {
  const auto dir = evovox::test::fresh_directory("cli-modal-shapes");
  const std::string layout = std::string(EVOVOX_SOURCE_DIR) + "/data/layouts/checker-40x10.json";
  write_printed_library(dir / "printed.json");
  std::string files, points;
  for (int k = 1; k <= 4; ++k) {
    const std::string at = std::to_string(0.01 * k).substr(0, 4) + ",0.01";
    const std::string file = (dir / ("p" + std::to_string(k) + ".csv")).string();
    const CliRun measured = run("modes --layout " + layout + " --materials " + (dir / "printed.json").string() +
                                " --modes 6 --frf " + file + " --force-at 0.04,0.01 --response-at " + at +
                                " --frf-range 0:40000 --frf-points 8001");
    ASSERT_EQ(measured.exit_code, 0) << measured.output;
    files += " " + file;
    points += " --response-at " + at + ":y";
  }
  const std::string shapes = (dir / "shapes.csv").string();
  const CliRun fit = run("modal-fit" + files + points + " --shapes " + shapes + " --json");
  ASSERT_EQ(fit.exit_code, 0) << fit.output;
  const auto doc = nlohmann::json::parse(fit.output);
  ASSERT_EQ(doc["modes"].size(), 4u);
  EXPECT_EQ(doc["files"].size(), 4u);
  EXPECT_EQ(doc["modes"][0]["responses"].size(), 4u);
  // Four points along the top edge tell the four bending modes apart.
  ASSERT_TRUE(doc.contains("auto_mac")) << doc.dump(1);
  EXPECT_EQ(doc["auto_mac"]["mac"].size(), 4u);
  EXPECT_LT(doc["auto_mac"]["largest"].get<double>(), 0.5);
  EXPECT_EQ(evovox::test::read_file(shapes).rfind("peak,frequency_hz,damping_ratio,response,x_m,y_m,z_m,direction,", 0), 0u);
  const CliRun calibrated = run("calibrate --layout " + layout + " --materials paper-two --fit E --fit-materials stiff --json " +
                                "--out " + (dir / "calibrated.json").string() + " --shapes " + shapes);
  ASSERT_EQ(calibrated.exit_code, 0) << calibrated.output;
  const auto report = nlohmann::json::parse(calibrated.output);
  EXPECT_NEAR(report["parameters"][0]["estimate"].get<double>() / 1.05e10, 1.0, 1e-4);
  // Struck along y the part shows its bending modes 1, 2, 4 and 5, and the shapes say which.
  const auto& pairs = report["pairing"]["nominal"]["pairs"];
  ASSERT_EQ(pairs.size(), 4u) << report.dump(1);
  const int shown[] = {1, 2, 4, 5};
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(pairs[i]["mode"], shown[i]);
    EXPECT_GT(pairs[i]["mac"].get<double>(), 0.99);
  }
  EXPECT_EQ(report["pairing"]["status"], "calibrated");

  using evovox::test::expect_refused;
  const std::string first = (dir / "p1.csv").string();
  expect_refused("modal-fit" + files + " --shapes " + shapes, "--shapes: give the point and direction of each response");
  expect_refused("modal-fit" + files + " --response-at 0.01,0.01:y --shapes " + shapes,
                 "--response-at is given 1 times for 4 responses");
  expect_refused("modal-fit " + first + " --response-at 0.01,0.01 --shapes " + shapes, "--response-at '0.01,0.01': allowed X,Y[,Z]:DIR");
  expect_refused("modal-fit " + first + " --response-at 0.01,0.01:y --shapes " + shapes, "--shapes: one response has no shape");
  expect_refused("modal-fit " + first + " " + first + " --response-at 0.01,0.01:y --response-at 0.01,0.01:y",
                 "--response-at '0.01,0.01:y' is given twice");
  const std::string calibrate = "calibrate --layout " + layout + " --materials paper-two --fit E";
  expect_refused(calibrate, "give the measured modes either as frequencies (--measured FILE) or as shapes");
  expect_refused(calibrate + " --shapes " + shapes + " --measured " + shapes, "not both and not neither");
  expect_refused(calibrate + " --measured " + shapes + " --min-mac 0.8", "--min-mac: pairs measured mode shapes");
  expect_refused(calibrate + " --shapes " + shapes + " --min-mac 0", "--min-mac 0: allowed a MAC in (0, 1]");
  expect_refused(calibrate + " --shapes " + shapes + " --model-modes 2", "--model-modes 2: allowed 4");
  expect_refused(calibrate + " --shapes " + shapes + " --max-fits 0", "--max-fits 0: allowed 1 to 20");
  expect_refused(calibrate + " --measured " + shapes + " --max-fits 2", "--max-fits: pairs measured mode shapes");
  // Options wrong whatever the pairs are bad input, not a pairing status.
  expect_refused("calibrate --layout " + layout + " --materials paper-two --fit E,density --shapes " + shapes,
                 "give the part's measured mass with --mass");
  std::filesystem::remove_all(dir);
}

// The printed skins beam of docs/tuning.md ("Pairing by shape": soft E 12 % above paper-two's,
// stiff 7 % below, densities as nominal), struck at the free corner along y; its ten-point
// roving test (one modes run, 8 001 frequencies) fitted with --window 1.5 into shapes.csv.
class SkinsRovingTest : public ::testing::Test {
 protected:
  void SetUp() override {
    // One directory per test: ctest runs the tests of this fixture side by side.
    dir = evovox::test::fresh_directory(std::string("cli-skins-roving-") +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::ofstream(dir / "printed.json") << R"({"name": "printed", "materials": [
      {"name": "soft", "youngs_modulus_pa": 1.12e9, "poisson_ratio": 0.3, "density_kg_per_m3": 1000.0},
      {"name": "stiff", "youngs_modulus_pa": 9.3e9, "poisson_ratio": 0.3, "density_kg_per_m3": 1000.0}]})";
    nlohmann::json rows = nlohmann::json::array();  // stiff skins in rows 0, 1, 8 and 9, soft between
    for (int y = 0; y < 10; ++y) rows.push_back(std::string(40, y < 2 || y > 7 ? '2' : '1'));
    const nlohmann::json skins = {{"size", {40, 10, 1}}, {"voxel_size_m", 0.001}, {"materials", "paper-two"},
                                  {"layers", nlohmann::json::array({rows})}};
    std::ofstream(dir / "skins.json") << skins.dump();
    layout = (dir / "skins.json").string();
    std::string files, points, simulated;
    for (int k = 1; k <= 10; ++k) {
      char at[32], name[16];
      std::snprintf(at, sizeof at, "%g,0.01", 0.004 * k);
      std::snprintf(name, sizeof name, "p%d.csv", k);
      const std::string file = (dir / name).string();
      simulated += " --frf " + file + " --response-at " + at;
      files += " " + file;
      points += std::string(" --response-at ") + at + ":y";
    }
    const CliRun measured = run("modes --layout " + layout + " --materials " + (dir / "printed.json").string() +
                                " --modes 12 --force-at 0.04,0.01 --frf-range 0:50000 --frf-points 8001" + simulated);
    ASSERT_EQ(measured.exit_code, 0) << measured.output;
    shapes = (dir / "shapes.csv").string();
    const CliRun fit = run("modal-fit" + files + points + " --shapes " + shapes + " --window 1.5");
    ASSERT_EQ(fit.exit_code, 0) << fit.output;
  }
  void TearDown() override { std::filesystem::remove_all(dir); }

  std::filesystem::path dir;
  std::string layout, shapes;
};

// The measured mode 8 looks like the nominal model's mode 8 at MAC 0.9937 and like the
// calibrated model's at 0.9953. At a threshold between the two the first fit pairs four modes
// and the calibrated model five: with one fit allowed the pairs are still moving, so no library
// is written and the command fails; with the default three it pairs again.
TEST_F(SkinsRovingTest, CalibrateWritesNoLibraryWhileThePairsStillMove) {
  const std::string library = (dir / "calibrated.json").string();
  const std::string calibrate = "calibrate --layout " + layout + " --materials paper-two --fit E --min-mac 0.9945 --json --shapes " +
                                shapes + " --out " + library;
  const CliRun once = run(calibrate + " --max-fits 1");
  EXPECT_EQ(once.exit_code, 1) << once.output;
  // The report on stdout, and on stderr which file's modes did not settle (no braces in it).
  const std::string said = "evovox: calibration pairs_moving: " + shapes + ": after 1 fit";
  EXPECT_NE(once.output.find(said), std::string::npos) << once.output;
  const std::size_t open = once.output.find('{'), close = once.output.rfind('}');
  ASSERT_NE(close, std::string::npos) << once.output;
  const auto moving = nlohmann::json::parse(once.output.substr(open, close - open + 1));
  EXPECT_EQ(moving["pairing"]["status"], "pairs_moving") << moving["pairing"].dump(1);
  EXPECT_EQ(moving["pairing"]["nominal"]["pairs"].size(), 4u);
  EXPECT_EQ(moving["pairing"]["calibrated"]["pairs"].size(), 5u);
  EXPECT_TRUE(moving["calibrated_library"].is_null());
  EXPECT_FALSE(std::filesystem::exists(library));
  const CliRun again = run(calibrate);
  ASSERT_EQ(again.exit_code, 0) << again.output;
  const auto settled = nlohmann::json::parse(again.output);
  EXPECT_EQ(settled["pairing"]["status"], "calibrated");
  EXPECT_EQ(settled["pairing"]["fits"], 2);
  EXPECT_EQ(settled["pairing"]["max_fits"], 3);
  EXPECT_TRUE(std::filesystem::exists(library));
}

// The receptances are in m/N, so the shapes' modal constants are absolute: with the hammer's
// point as the reference they weigh the part, and E and density of both materials come back
// without --mass (densities within 0.5 % of the printed 1000 kg/m^3 and within two standard
// errors, moduli within 0.1 %; measured 0.21-0.25 % and 0.01-0.04 %).
TEST_F(SkinsRovingTest, CalibrateWeighsThePartFromAbsoluteConstants) {
  const std::string calibrate = "calibrate --layout " + layout + " --materials paper-two --shapes " + shapes +
                                " --out " + (dir / "weighed.json").string();
  const CliRun weighed = run(calibrate + " --fit E,density --reference-at 0.04,0.01:y --json");
  ASSERT_EQ(weighed.exit_code, 0) << weighed.output;
  const auto report = nlohmann::json::parse(weighed.output);
  const std::map<std::string, double> printed{{"soft E", 1.12e9}, {"soft density", 1000.0}, {"stiff E", 9.3e9},
                                              {"stiff density", 1000.0}};
  ASSERT_EQ(report["parameters"].size(), 4u);
  for (const auto& p : report["parameters"]) {
    const std::string name = p["material"].get<std::string>() + " " + p["field"].get<std::string>();
    const double tolerance = p["field"] == "density" ? 5e-3 : 1e-3;
    EXPECT_NEAR(p["estimate"].get<double>() / printed.at(name), 1.0, tolerance) << name;
    ASSERT_TRUE(p["standard_error"].is_number()) << name;
    EXPECT_LT(std::abs(p["estimate"].get<double>() - printed.at(name)), 2.0 * p["standard_error"].get<double>()) << name;
  }
  for (const auto& m : report["modes"]) EXPECT_NEAR(m["constant_ratio"].get<double>(), 1.0, 0.01) << m.dump();
  EXPECT_NE(report["covariance"].get<std::string>().find("scatter of the 5 modes' log ratios (standard error of their median"),
            std::string::npos);

  using evovox::test::expect_refused;
  expect_refused(calibrate + " --fit E,density", "give the part's measured mass with --mass (or, with --shapes");
  expect_refused(calibrate + " --fit E --reference-at 0.04,0.01:y", "--reference-at: the modal constants weigh the part");
  expect_refused(calibrate + " --fit E,density --mass 0.0004 --reference-at 0.04,0.01:y", "both weigh the part; give one");
  expect_refused(calibrate + " --fit E,density --reference-at 0.04,0.01", "--reference-at '0.04,0.01': allowed X,Y[,Z]:DIR");
  expect_refused(calibrate + " --fit E,density --reference-at 0.9,0.01:y", "--reference-at: the point (0.9, 0.01, 0) m");
  expect_refused(calibrate + " --fit E,density --reference-at 0,0.01:y",
                 "model mode 1 does not move the reference or the points (a node)");
  expect_refused(calibrate + " --fit E,density --reference-at 0.04,0.01:x",
                 "have the opposite sign to the model's phi(point) phi(reference)");
  expect_refused("calibrate --layout " + layout + " --materials paper-two --measured " + shapes +
                     " --reference-at 0.04,0.01:y",
                 "--reference-at: pairs measured mode shapes");
}

// A graded layout's masses follow the density rule: half-way between two densities, the totals
// are the mean of the two ungraded parts'.
TEST(Cli, EffectiveMassesOfAGradedLayoutWeighItsDensities) {
  const auto dir = evovox::test::fresh_directory("cli-effective-mass-graded");
  std::ofstream(dir / "lib.json") << R"({"name": "densities", "materials": [
    {"name": "light", "youngs_modulus_pa": 1e9, "poisson_ratio": 0.3, "density_kg_per_m3": 800},
    {"name": "heavy", "youngs_modulus_pa": 1e10, "poisson_ratio": 0.3, "density_kg_per_m3": 2500}]})";
  std::ofstream(dir / "half.json") << R"({"size": [6, 2, 1], "voxel_size_m": 0.001,
    "layers": [["111111", "111111"]], "grading": {"to": 2, "fractions": [0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5]}})";
  const std::string common = " --modes 4 --effective-mass --json --materials " + (dir / "lib.json").string();
  const auto half = nlohmann::json::parse(run("modes --layout " + (dir / "half.json").string() + common).output);
  const auto light = nlohmann::json::parse(run("modes --shape 6x2 --fill light" + common).output);
  const auto heavy = nlohmann::json::parse(run("modes --shape 6x2 --fill heavy" + common).output);
  ASSERT_TRUE(half.contains("graded")) << half.dump();
  for (int j = 0; j < 3; ++j) {
    const double mean = 0.5 * (light["effective_mass"]["totals"][j].get<double>() + heavy["effective_mass"]["totals"][j].get<double>());
    EXPECT_NEAR(half["effective_mass"]["totals"][j].get<double>() / mean, 1.0, 1e-12) << j;
  }
  EXPECT_NEAR(heavy["effective_mass"]["totals"][0].get<double>() / light["effective_mass"]["totals"][0].get<double>(),
              2500.0 / 800.0, 1e-12);
}

TEST(Cli, SoftFillIsSlowerBySqrtTen) {
  const auto stiff = nlohmann::json::parse(run("modes --json --fill stiff").output);
  const auto soft = nlohmann::json::parse(run("modes --json --fill soft").output);
  for (int i = 0; i < 10; ++i) {
    EXPECT_NEAR(stiff["frequencies_hz"][i].get<double>() / soft["frequencies_hz"][i].get<double>(), std::sqrt(10.0), 1e-6);
  }
}

TEST(Cli, LayoutFileAnd3dShape) {
  const auto dir = std::filesystem::temp_directory_path() / "evovox_cli_test";
  std::filesystem::create_directories(dir);
  {
    std::ofstream out(dir / "l.json");
    out << R"({"size": [4, 2, 1], "voxel_size_m": 0.002, "layers": [["1212", "2121"]]})";
  }
  const CliRun r = run("modes --layout " + (dir / "l.json").string() + " --modes 3 --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(nlohmann::json::parse(r.output)["frequencies_hz"].size(), 3u);
  const CliRun three = run("modes --shape 6x3x2 --modes 4");
  EXPECT_EQ(three.exit_code, 0) << three.output;
  EXPECT_NE(three.output.find("H20"), std::string::npos);
  std::filesystem::remove_all(dir);
}

TEST(Cli, BadUsageExitsWithTwoAndSaysWhy) {
  const CliRun unknown_material = run("modes --fill gold");
  EXPECT_EQ(unknown_material.exit_code, 2);
  EXPECT_NE(unknown_material.output.find("--fill = 'gold'"), std::string::npos) << unknown_material.output;

  const CliRun bad_shape = run("modes --shape 40by10");
  EXPECT_EQ(bad_shape.exit_code, 2);
  EXPECT_NE(bad_shape.output.find("--shape"), std::string::npos) << bad_shape.output;

  const CliRun bad_face = run("modes --clamp left");
  EXPECT_EQ(bad_face.exit_code, 2);
  EXPECT_NE(bad_face.output.find("x-min"), std::string::npos) << bad_face.output;

  const CliRun no_file = run("modes --layout /nonexistent.json");
  EXPECT_EQ(no_file.exit_code, 2);

  const CliRun bad_library = run("modes --materials nowhere");
  EXPECT_EQ(bad_library.exit_code, 2);
  EXPECT_NE(bad_library.output.find("unknown material library"), std::string::npos) << bad_library.output;

  // Signs and finiteness say what is allowed (CLI11's own checks wrote DBL_MAX out in full and
  // refused 0 as "not in range 0.000000 to ...").
  for (const auto& [command, expected] : std::vector<std::pair<std::string, std::string>>{
           {"modes --voxel-size 0", "--voxel-size: Value 0 is outside the allowed range (a finite number > 0)"},
           {"modes --voxel-size 1e400", "a finite number > 0"},
           {"modes --voxel-size abc", "--voxel-size: 'abc' is not a number"},
           {"tune --max-memory -1", "--max-memory: Value -1 is outside the allowed range (a finite number >= 0)"}}) {
    const CliRun r = run(command);
    EXPECT_EQ(r.exit_code, 2) << command << "\n" << r.output;
    EXPECT_NE(r.output.find(expected), std::string::npos) << command << "\n" << r.output;
    EXPECT_EQ(r.output.find("179769"), std::string::npos) << r.output;
  }
  const CliRun shape_and_layout = run("modes --layout " + std::string(EVOVOX_SOURCE_DIR) + "/data/layouts/checker-40x10.json --fill soft");
  EXPECT_EQ(shape_and_layout.exit_code, 2);  // --fill was ignored
  EXPECT_NE(shape_and_layout.output.find("--fill: describes a filled built-in shape"), std::string::npos) << shape_and_layout.output;
  EXPECT_EQ(run("modes --modes 0").exit_code, 2);
  EXPECT_EQ(run("frobnicate").exit_code, 2);
  EXPECT_EQ(run("modes --help").exit_code, 0);
}

TEST(Cli, FreeFreeWithSkippedRigidModes) {
  const CliRun r = run("modes --clamp none --skip-rigid --json --modes 4");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto doc = nlohmann::json::parse(r.output);
  for (const auto& rigid : doc["rigid_body"]) EXPECT_FALSE(rigid.get<bool>());
  EXPECT_GT(doc["frequencies_hz"][0].get<double>(), 1000.0);
}

namespace fs = std::filesystem;

fs::path fresh_dir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / name;
  fs::remove_all(dir);
  return dir;
}

// Whole files, through the shared fixture.
std::string file_text(const fs::path& path) { return evovox::test::read_file(path); }

// generations.csv without the work counters (evaluations, cache hits), which depend on how warm
// the cache was, not on the result.
std::string result_columns(const fs::path& csv) {
  std::istringstream in(file_text(csv));
  std::string line, out;
  while (std::getline(in, line)) {
    std::istringstream fields(line);
    std::string cell;
    int column = 0;
    while (std::getline(fields, cell, ',')) {
      if (column != 5 && column != 6) out += cell + ",";
      ++column;
    }
    out += "\n";
  }
  return out;
}

const std::string kSmallTune = "tune --shape 12x3 --modes 4 --population 8 --quiet ";

TEST(CliTune, WritesTheRunDirectory) {
  const fs::path dir = fresh_dir("evovox_cli_tune");
  const CliRun r = run(kSmallTune + "--generations 6 --out " + dir.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* name : {"config.json", "generations.csv", "best.json", "best.png", "summary.json", "checkpoint.json",
                           "best_layout.json", "best_genome.dot"}) {
    EXPECT_TRUE(fs::exists(dir / name)) << name;
  }
  const auto summary = nlohmann::json::parse(file_text(dir / "summary.json"));
  ASSERT_EQ(summary["modes"].size(), 4u);
  for (const auto& m : summary["modes"]) {
    const double target = m["target_hz"], achieved = m["achieved_hz"], error = m["relative_error"];
    EXPECT_NEAR(error, (achieved - target) / target, 1e-12);
  }
  // A second run into the same directory would overwrite a run: refused.
  const CliRun again = run(kSmallTune + "--generations 6 --out " + dir.string());
  EXPECT_EQ(again.exit_code, 2);
  EXPECT_NE(again.output.find("--resume"), std::string::npos) << again.output;
  fs::remove_all(dir);
}

TEST(CliTune, ResumeReachesTheUninterruptedResultWhateverTheThreads) {
  const fs::path straight = fresh_dir("evovox_cli_straight");
  const fs::path resumed = fresh_dir("evovox_cli_resumed");
  ASSERT_EQ(run(kSmallTune + "--generations 14 --threads 2 --out " + straight.string()).exit_code, 0);
  ASSERT_EQ(run(kSmallTune + "--generations 5 --threads 1 --checkpoint-every 2 --out " + resumed.string()).exit_code, 0);
  // Resumed twice: the second resume reads the first one's checkpoint, whose counts continue
  // the run's (they once restarted from zero, and the second resume refused the checkpoint).
  const CliRun first = run("tune --resume " + resumed.string() + " --generations 9 --quiet");
  ASSERT_EQ(first.exit_code, 0) << first.output;
  const CliRun r = run("tune --resume " + resumed.string() + " --generations 14 --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(nlohmann::json::parse(file_text(straight / "best.json"))["genome"],
            nlohmann::json::parse(file_text(resumed / "best.json"))["genome"]);
  EXPECT_EQ(result_columns(straight / "generations.csv"), result_columns(resumed / "generations.csv"));
  const auto history = nlohmann::json::parse(file_text(resumed / "checkpoint.json"))["history"];
  for (std::size_t g = 1; g < history.size(); ++g) {
    EXPECT_GT(history[g]["evaluations"].get<long>(), history[g - 1]["evaluations"].get<long>()) << "generation " << g;
  }
  fs::remove_all(straight);
  fs::remove_all(resumed);
}

TEST(CliTune, DirectEncodingAndChosenInputsRunAndResume) {
  const fs::path direct = fresh_dir("evovox_cli_direct");
  ASSERT_EQ(run(kSmallTune + "--encoding direct --generations 4 --out " + direct.string()).exit_code, 0);
  EXPECT_EQ(nlohmann::json::parse(file_text(direct / "best.json"))["genome"]["encoding"], "direct");
  EXPECT_FALSE(fs::exists(direct / "best_genome.dot"));  // no network to draw
  ASSERT_EQ(run("tune --resume " + direct.string() + " --generations 6 --quiet").exit_code, 0);
  EXPECT_EQ(nlohmann::json::parse(file_text(direct / "summary.json"))["generations"], 6);
  const fs::path chosen = fresh_dir("evovox_cli_inputs");
  ASSERT_EQ(run(kSmallTune + "--inputs x y bias --generations 2 --out " + chosen.string()).exit_code, 0);
  const auto genome = nlohmann::json::parse(file_text(chosen / "best.json"))["genome"];
  EXPECT_EQ(genome["inputs"], 3);
  fs::remove_all(direct);
  fs::remove_all(chosen);
}

TEST(CliTune, ALayoutEnvelopeBringsItsLibraryUnlessMaterialsIsGiven) {
  const fs::path dir = fresh_dir("evovox_cli_layout_library");
  const std::string checker = std::string(EVOVOX_SOURCE_DIR) + "/data/layouts/checker-40x10.json";
  // The shipped layout records no library; exported with --materials it records paper-ten.
  ASSERT_EQ(run("export " + checker + " --materials paper-ten --format json --out " + (dir / "ten").string()).exit_code, 0);
  const CliRun tuned = run("tune --layout " + (dir / "ten.json").string() +
                           " --modes 3 --population 6 --generations 2 --quiet --out " + (dir / "run").string());
  ASSERT_EQ(tuned.exit_code, 0) << tuned.output;
  const auto config = nlohmann::json::parse(file_text(dir / "run" / "config.json"));
  EXPECT_EQ(config["materials"], "paper-ten");
  EXPECT_NE(file_text(dir / "run" / "best_layout.json").find("\"materials\": \"paper-ten\""), std::string::npos);
  // modes reads the saved layout with its own library and finds the run's frequencies.
  const CliRun modes = run("modes --layout " + (dir / "run" / "best_layout.json").string() + " --modes 3 --json");
  ASSERT_EQ(modes.exit_code, 0) << modes.output;
  const auto summary = nlohmann::json::parse(file_text(dir / "run" / "summary.json"));
  EXPECT_NEAR(nlohmann::json::parse(modes.output)["frequencies_hz"][0].get<double>() /
                  summary["modes"][0]["achieved_hz"].get<double>(),
              1.0, 1e-6);
  // --materials still wins.
  const CliRun two = run("tune --layout " + (dir / "ten.json").string() +
                         " --materials paper-two --modes 3 --population 6 --generations 2 --quiet --out " +
                         (dir / "two").string());
  ASSERT_EQ(two.exit_code, 0) << two.output;
  EXPECT_EQ(nlohmann::json::parse(file_text(dir / "two" / "config.json"))["materials"], "paper-two");
  fs::remove_all(dir);
}

TEST(CliTune, ConfigFileWithCommandLineOverride) {
  const fs::path dir = fresh_dir("evovox_cli_config");
  fs::create_directories(dir);
  std::ofstream(dir / "settings.json") << R"({"shape": "10x2", "modes": 3, "population": 6, "generations": 50})";
  const CliRun r = run("tune --quiet --config " + (dir / "settings.json").string() + " --generations 3 --out " +
                       (dir / "run").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto config = nlohmann::json::parse(file_text(dir / "run" / "config.json"));
  EXPECT_EQ(config["generations"], 3);  // the command line wins
  EXPECT_EQ(config["shape"], "10x2");   // the file fills the rest
  std::ofstream(dir / "settings.toml") << "shape = \"10x2\"\nmodes = 3\npopulation = 6\nclamp = [\"x-min\"]\n";
  const CliRun toml = run("tune --quiet --config " + (dir / "settings.toml").string() + " --generations 2 --out " +
                          (dir / "run3").string());
  ASSERT_EQ(toml.exit_code, 0) << toml.output;
  const auto toml_config = nlohmann::json::parse(file_text(dir / "run3" / "config.json"));
  EXPECT_EQ(toml_config["shape"], "10x2");
  EXPECT_EQ(toml_config["modes"], 3);
  std::ofstream(dir / "bad.toml") << "modes = three\n";
  const CliRun bad_toml = run("tune --quiet --config " + (dir / "bad.toml").string() + " --out " + (dir / "run4").string());
  EXPECT_EQ(bad_toml.exit_code, 2);
  EXPECT_NE(bad_toml.output.find("'modes' = 'three' is not a number"), std::string::npos) << bad_toml.output;
  std::ofstream(dir / "bad.json") << R"({"generation": 5})";
  const CliRun bad = run("tune --quiet --config " + (dir / "bad.json").string() + " --out " + (dir / "run2").string());
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.output.find("unknown setting 'generation'; did you mean generations?"), std::string::npos) << bad.output;
  std::ofstream(dir / "typo.toml") << "generatoins = 5\n";
  const CliRun typo = run("tune --quiet --config " + (dir / "typo.toml").string() + " --out " + (dir / "run5").string());
  EXPECT_EQ(typo.exit_code, 2);
  EXPECT_NE(typo.output.find("unknown setting 'generatoins'; did you mean generations?"), std::string::npos) << typo.output;
  fs::remove_all(dir);
}

// NEAT's survival threshold from the command line: saved in config.json, taken again on resume,
// a different run from the default's; values and combinations that could not apply refused.
TEST(CliTune, SurvivalFractionIsSavedResumedAndRefusedWhereItCannotApply) {
  const fs::path straight = fresh_dir("evovox_cli_survival");
  const fs::path resumed = fresh_dir("evovox_cli_survival_resumed");
  const fs::path plain = fresh_dir("evovox_cli_survival_plain");
  ASSERT_EQ(run(kSmallTune + "--survival-fraction 0.2 --generations 10 --out " + straight.string()).exit_code, 0);
  ASSERT_EQ(run(kSmallTune + "--survival-fraction 0.2 --generations 4 --checkpoint-every 2 --out " + resumed.string()).exit_code, 0);
  ASSERT_EQ(run("tune --resume " + resumed.string() + " --generations 10 --quiet").exit_code, 0);
  ASSERT_EQ(run(kSmallTune + "--generations 10 --out " + plain.string()).exit_code, 0);
  EXPECT_EQ(nlohmann::json::parse(file_text(resumed / "config.json"))["survival_fraction"], 0.2);
  EXPECT_EQ(nlohmann::json::parse(file_text(plain / "config.json"))["survival_fraction"], 1.0);
  EXPECT_EQ(result_columns(straight / "generations.csv"), result_columns(resumed / "generations.csv"));
  EXPECT_NE(result_columns(straight / "generations.csv"), result_columns(plain / "generations.csv"));
  const std::string out = " --quiet --out " + (straight / "refused").string();
  const std::vector<std::pair<std::string, std::string>> cases{
      {"tune --survival-fraction 0", "survival_fraction = 0.0 is outside the allowed range (0, 1]"},
      {"tune --survival-fraction 1.5", "survival_fraction = 1.5 is outside the allowed range (0, 1]"},
      {"tune --survival-fraction 0.2 --selection random", "selection = random draws parents without ranking them"},
      {"tune --survival-fraction 0.2 --encoding direct", "encoding must be cppn, not direct"},
      {"tune --method gradient --survival-fraction 0.2", "--survival-fraction: applies to CPPN-NEAT"},
      {"robot --engine es --survival-fraction 0.5", "survival_fraction applies to engine = neat's species"},
      {"robot --survival-fraction 0.2 --selection random", "selection = random draws parents without ranking them"},
  };
  for (const auto& [command, expected] : cases) {
    const CliRun r = run(command + out);
    EXPECT_EQ(r.exit_code, 2) << command << "\n" << r.output;
    EXPECT_NE(r.output.find(expected), std::string::npos) << command << "\n" << r.output;
  }
  EXPECT_FALSE(fs::exists(straight / "refused"));
  fs::remove_all(straight);
  fs::remove_all(resumed);
  fs::remove_all(plain);
}

TEST(CliTune, BadInputIsRefusedWithItsReason) {
  const fs::path dir = fresh_dir("evovox_cli_bad");
  fs::create_directories(dir);
  std::ofstream(dir / "unsorted.csv") << "300\n200\n100\n50\n";
  const CliRun unsorted = run(kSmallTune + "--targets " + (dir / "unsorted.csv").string() + " --out " + (dir / "a").string());
  EXPECT_EQ(unsorted.exit_code, 2);
  EXPECT_NE(unsorted.output.find("ascending"), std::string::npos) << unsorted.output;
  std::ofstream(dir / "few.csv") << "100 200\n";
  const CliRun few = run(kSmallTune + "--targets " + (dir / "few.csv").string() + " --out " + (dir / "b").string());
  EXPECT_EQ(few.exit_code, 2);
  EXPECT_NE(few.output.find("2 target frequencies given, 4 modes requested"), std::string::npos) << few.output;
  std::ofstream(dir / "high.csv") << "1e9 2e9 3e9 4e9\n";
  const CliRun high = run(kSmallTune + "--generations 1 --targets " + (dir / "high.csv").string() + " --out " +
                          (dir / "c").string());
  EXPECT_EQ(high.exit_code, 0) << high.output;
  EXPECT_NE(high.output.find("lies outside"), std::string::npos) << high.output;  // a warning with the bounds
  EXPECT_EQ(run(kSmallTune + "--materials gold --out " + (dir / "d").string()).exit_code, 2);
  const CliRun inputs = run(kSmallTune + "--inputs x q --out " + (dir / "g").string());
  EXPECT_EQ(inputs.exit_code, 2);
  EXPECT_NE(inputs.output.find("'q' is not a CPPN input"), std::string::npos) << inputs.output;
  EXPECT_EQ(run("tune --shape 0x3 --quiet --out " + (dir / "e").string()).exit_code, 2);
  // A corrupt checkpoint is reported, and the files already there are left alone.
  ASSERT_EQ(run(kSmallTune + "--generations 2 --out " + (dir / "f").string()).exit_code, 0);
  const std::string summary_before = file_text(dir / "f" / "summary.json");
  std::ofstream(dir / "f" / "checkpoint.json") << "{ not json";
  const CliRun corrupt = run("tune --resume " + (dir / "f").string() + " --generations 4 --quiet");
  EXPECT_EQ(corrupt.exit_code, 2);
  EXPECT_NE(corrupt.output.find("corrupt checkpoint"), std::string::npos) << corrupt.output;
  EXPECT_EQ(file_text(dir / "f" / "summary.json"), summary_before);
  fs::remove_all(dir);
}

// ---- Gradient design ------------------------------------------------------------------------

const std::string kSmallDesign = "tune --shape 12x3 --modes 4 --budget 240 --starts 2 --quiet ";

TEST(CliDesign, GradientRunWritesAPrintableLayoutAndItsContinuousOptimum) {
  const fs::path dir = fresh_dir("evovox_cli_gradient");
  const CliRun r = run(kSmallDesign + "--method gradient --out " + dir.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* name : {"config.json", "checkpoint.json", "best.json", "best_layout.json", "best.png", "best.vtu",
                           "summary.json", "continuous.json", "continuous.png"}) {
    EXPECT_TRUE(fs::exists(dir / name)) << name;
  }
  const auto summary = nlohmann::json::parse(file_text(dir / "summary.json"));
  EXPECT_EQ(summary["task"], "resonance");
  EXPECT_EQ(summary["method"], "gradient");
  EXPECT_EQ(summary["optimizer"], "mma");
  EXPECT_EQ(summary["polish"], "pairs");
  EXPECT_EQ(nlohmann::json::parse(file_text(dir / "config.json"))["polish_share"], 0.25);
  EXPECT_LE(summary["evaluations"].get<long>(), 240);
  const auto& reach = summary["reachability"];
  EXPECT_NEAR(reach["lost_to_printability"].get<double>(),
              reach["printable_loss"].get<double>() - reach["best_continuous_loss"].get<double>(), 1e-15);
  EXPECT_NEAR(1.0 / summary["best_fitness"].get<double>(), reach["printable_loss"].get<double>(),
              1e-12 * reach["printable_loss"].get<double>());
  // The printable layout vibrates at the recorded frequencies and uses library materials only.
  const CliRun solve = run("modes --modes 4 --json --layout " + (dir / "best_layout.json").string());
  ASSERT_EQ(solve.exit_code, 0) << solve.output;
  const auto solved = nlohmann::json::parse(solve.output);
  for (std::size_t i = 0; i < 4; ++i) {
    const double recorded = summary["modes"][i]["achieved_hz"].get<double>();
    EXPECT_NEAR(solved["frequencies_hz"][i].get<double>(), recorded, 1e-7 * recorded) << "mode " << i + 1;
  }
  const auto continuous = nlohmann::json::parse(file_text(dir / "continuous.json"));
  EXPECT_EQ(continuous["fractions"].size(), 36u);
  // The continuous optimum as a graded layout: `modes` solves it graded, at the frequencies the
  // run recorded for it (read as discrete, its voxels are all the soft material).
  const fs::path graded_file = dir / "continuous_layout.json";
  const CliRun graded = run("modes --modes 4 --json --layout " + graded_file.string());
  ASSERT_EQ(graded.exit_code, 0) << graded.output;
  const auto graded_doc = nlohmann::json::parse(graded.output);
  EXPECT_GT(graded_doc["graded"]["graded_voxels"].get<int>(), 0);
  for (std::size_t i = 0; i < 4; ++i) {
    const double target = summary["modes"][i]["target_hz"].get<double>();
    const double expected = target * (1 + reach["continuous_objectives"]["error_mode_" + std::to_string(i + 1)].get<double>());
    EXPECT_NEAR(graded_doc["frequencies_hz"][i].get<double>(), expected, 1e-7 * expected) << "mode " << i + 1;
  }
  const CliRun deck = run("modes --modes 4 --layout " + graded_file.string() + " --write-ccx " + (dir / "g.inp").string());
  EXPECT_EQ(deck.exit_code, 2);
  EXPECT_NE(deck.output.find("--write-ccx: writes one material per voxel"), std::string::npos) << deck.output;
  EXPECT_FALSE(fs::exists(dir / "g.inp"));
  // With every fraction 0 the file is its discrete layout again, and a CalculiX deck may be written.
  {
    auto zero = nlohmann::json::parse(file_text(graded_file));
    for (auto& f : zero["grading"]["fractions"]) f = 0.0;
    std::ofstream(dir / "zero.json") << zero.dump();
  }
  const CliRun discrete = run("modes --modes 4 --json --layout " + (dir / "zero.json").string() + " --write-ccx " +
                              (dir / "z.inp").string());
  ASSERT_EQ(discrete.exit_code, 0) << discrete.output;
  EXPECT_FALSE(nlohmann::json::parse(discrete.output).contains("graded"));
  EXPECT_TRUE(fs::exists(dir / "z.inp"));
  // Commands with one material per voxel refuse the graded file instead of reading another part.
  for (const std::string& command :
       {"simulate " + graded_file.string(), "calibrate --layout " + graded_file.string() + " --measured " +
                                                (dir / "zero.json").string() + " --fit E --out " + (dir / "c.json").string(),
        kSmallDesign + "--method gradient --match shape --match-reference " + graded_file.string() + " --out " +
            (dir / "ref").string()}) {
    const CliRun refused = run(command);
    EXPECT_EQ(refused.exit_code, 2) << command << "\n" << refused.output;
    EXPECT_NE(refused.output.find(graded_file.string() + ": field 'grading' grades "), std::string::npos)
        << command << "\n" << refused.output;
  }
  EXPECT_FALSE(fs::exists(dir / "c.json"));
  // export keeps the grading: the VTU's mode shapes are the graded part's, the JSON still grades;
  // a picture or a VoxCad file (one material per voxel) is refused.
  const CliRun exported = run("export " + graded_file.string() + " --format vtu,json --modes 2 --out " +
                              (dir / "exported").string());
  ASSERT_EQ(exported.exit_code, 0) << exported.output;
  const std::string vtu = file_text(dir / "exported.vtu");
  const std::size_t at = vtu.find("Name=\"frequencies_hz\"");
  ASSERT_NE(at, std::string::npos);
  std::istringstream values(vtu.substr(vtu.find('>', at) + 1));
  for (std::size_t i = 0; i < 2; ++i) {
    double hz = 0;
    values >> hz;
    const double expected = graded_doc["frequencies_hz"][i].get<double>();
    EXPECT_NEAR(hz, expected, 1e-7 * expected) << "mode " << i + 1;
  }
  EXPECT_EQ(nlohmann::json::parse(file_text(dir / "exported.json"))["grading"],
            nlohmann::json::parse(file_text(graded_file))["grading"]);
  for (const char* format : {"png", "vxa"}) {
    const CliRun picture = run("export " + graded_file.string() + " --format " + format + " --out " + (dir / "p").string());
    EXPECT_EQ(picture.exit_code, 2) << picture.output;
    EXPECT_NE(picture.output.find(std::string("--format ") + format + " holds one material per voxel"), std::string::npos)
        << picture.output;
  }
  // The same run again with one thread, and one resumed from its checkpoint, end identically.
  const fs::path again = fresh_dir("evovox_cli_gradient_again");
  // (Not quiet: the mode table shows the continuous optimum's error beside the printable one.)
  const std::string loud = kSmallDesign.substr(0, kSmallDesign.find("--quiet"));
  const CliRun shown = run(loud + "--method gradient --threads 1 --out " + again.string());
  ASSERT_EQ(shown.exit_code, 0) << shown.output;
  ASSERT_NE(shown.output.find("error  graded err\n"), std::string::npos) << shown.output;
  for (int mode = 1; mode <= 4; ++mode) {
    char graded[32];
    std::snprintf(graded, sizeof graded, "%.3f%%\n",
                  100 * reach["continuous_objectives"]["error_mode_" + std::to_string(mode)].get<double>());
    const std::size_t row = shown.output.find("\n   " + std::to_string(mode) + "  ", shown.output.find("graded err"));
    ASSERT_NE(row, std::string::npos) << shown.output;
    EXPECT_EQ(shown.output.find(graded, row), shown.output.find('\n', row + 1) - std::strlen(graded) + 1)
        << mode << shown.output;
  }
  EXPECT_EQ(nlohmann::json::parse(file_text(again / "best.json"))["genome"],
            nlohmann::json::parse(file_text(dir / "best.json"))["genome"]);
  const CliRun resumed = run("tune --resume " + dir.string() + " --quiet");
  ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
  EXPECT_EQ(nlohmann::json::parse(file_text(again / "best.json"))["genome"],
            nlohmann::json::parse(file_text(dir / "best.json"))["genome"]);
  // Runs of different methods compare with stats.
  const fs::path neat = fresh_dir("evovox_cli_gradient_neat");
  ASSERT_EQ(run(kSmallTune + "--generations 3 --out " + neat.string()).exit_code, 0);
  const CliRun stats = run("stats " + dir.string() + " " + neat.string() + " --out " + (neat / "stats").string());
  EXPECT_EQ(stats.exit_code, 0) << stats.output;
  // ... and beside the objectives, what each run reached and spent: its fitness and its solves.
  const auto design_summary = nlohmann::json::parse(file_text(dir / "summary.json"));
  const auto neat_summary = nlohmann::json::parse(file_text(neat / "summary.json"));
  std::map<std::string, std::pair<double, double>> medians;  // stats.csv row name -> (median a, median b)
  std::istringstream csv(file_text(neat / "stats" / "stats.csv"));
  for (std::string line; std::getline(csv, line);) {
    std::vector<std::string> cells;
    std::istringstream fields(line);
    for (std::string cell; std::getline(fields, cell, ',');) cells.push_back(cell);
    if (cells.size() == 11u && cells[0] != "metric" && cells[0] != "mode") {
      medians[cells[0]] = {std::stod(cells[1]), std::stod(cells[4])};
    }
  }
  ASSERT_TRUE(medians.count("evaluations") && medians.count("fitness")) << file_text(neat / "stats" / "stats.csv");
  EXPECT_DOUBLE_EQ(medians["evaluations"].first, design_summary["evaluations"].get<double>());
  EXPECT_DOUBLE_EQ(medians["evaluations"].second, neat_summary["evaluations"].get<double>());
  EXPECT_NEAR(medians["fitness"].first, design_summary["best_fitness"].get<double>(),
              1e-9 * design_summary["best_fitness"].get<double>());
  EXPECT_NEAR(medians["fitness"].second, neat_summary["best_fitness"].get<double>(),
              1e-9 * neat_summary["best_fitness"].get<double>());
  EXPECT_NE(stats.output.find("| evaluations | "), std::string::npos) << stats.output;
  for (const fs::path& d : {dir, again, neat}) fs::remove_all(d);
}

TEST(CliDesign, OptionsOfAnotherMethodAreRefusedNotIgnored) {
  // Each would have been ignored without a word (--budget 100 on a NEAT run ran its 1000
  // generations), or, for budgets too small, overrun (--budget 10: 124 solves).
  const std::string out = " --out " + fresh_dir("evovox_cli_other_method").string();
  std::vector<std::pair<std::string, std::string>> cases{
      {"tune --budget 100", "--budget: applies to the gradient methods"},
      {"tune --starts 8", "--starts: applies to the gradient methods"},
      {"tune --method gradient --generations 5", "--generations: applies to CPPN-NEAT"},
      {"tune --method lsq --population 8", "--population: applies to CPPN-NEAT"},
      {"tune --method gradient --hybrid-share 0.3", "--hybrid-share: applies to --method hybrid"},
      {"tune --method lsq --optimizer ccsaq", "--optimizer: applies to --method gradient and hybrid"},
      {"tune --method gradient --inputs x y bias", "--inputs: sets how CPPN-NEAT's networks make layouts"},
      {"tune --method lsq --decoder ordered", "--decoder: sets how CPPN-NEAT's networks make layouts"},
      {"tune --encoding direct --inputs x y bias", "--inputs: are the CPPN's inputs, and --encoding direct has no CPPN"},
      {"tune --method hybrid --encoding direct", "encoding = direct with method = hybrid: a hybrid run's first part is CPPN-NEAT"},
      {"tune --method gradient --budget 100", "budget = 100 modal solves is below the 169 that 4 start(s) need"},
      {"tune --method hybrid --budget 350", "leaves the gradient method as few as 146 after CPPN-NEAT's share"},
      // and options the problem's other settings leave unused
      {"tune --layout " + std::string(EVOVOX_SOURCE_DIR) + "/data/layouts/checker-40x10.json --shape 3x3",
       "--shape: the envelope is --layout"},
      {"tune --targets " + std::string(EVOVOX_SOURCE_DIR) + "/tests/fuzz-corpus/targets/targets.csv --modes 3 --profile-seed 5",
       "--profile-seed: generates targets, and --targets"},
      {"profile --resolution 8", "--resolution: sets how an --envelope mesh is voxelised, and none is given"},
      {"profile --check-budget 300", "--check-budget: sets the design of --check, which is not given"},
      {"profile --weights quadratic", "--weights: applies to the design of --check FILE, which is not given"},
      {"profile --max-stiff-fraction 0.3", "--max-stiff-fraction: applies to the design of --check FILE"},
      {"profile --check " + std::string(EVOVOX_SOURCE_DIR) + "/tests/fuzz-corpus/targets/targets.csv --modes 3 --inputs x y",
       "--inputs: sets CPPN-NEAT's layouts"},
      {"serve --kind beams --port 0", "--kind: sets the interactive session of --interactive DIR, which is not given"},
      {"voxelize " + std::string(EVOVOX_SOURCE_DIR) + "/data/parts/blade.stl --resolution 10 --voxel-size 0.002",
       "--resolution: --voxel-size sets the grid instead; give one of them"},
  };
  // A resumed interactive session keeps the settings it was started with: others are refused.
  const fs::path session = fresh_dir("evovox_cli_session");
  fs::create_directories(session);
  std::ofstream(session / "session.json") << R"({"format": "evovox-session", "options": {"kind": "shapes", "designs": 15,
      "grid": [12, 12, 12], "voxel_size_m": 0.004, "seed": 1, "goal": "", "dwell_limit_s": 1.5}})";
  cases.push_back({"serve --interactive " + session.string() + " --kind beams --port 0",
                   "--kind: the session in " + session.string() + " was started with shapes and resumes with its own settings"});
  cases.push_back({"serve --interactive " + session.string() + " --grid 8x8x8 --port 0", "--grid: the session in"});
  for (const auto& [command, expected] : cases) {
    const CliRun r = run(command + (command.rfind("tune", 0) == 0 ? " --quiet" + out : std::string()));
    EXPECT_EQ(r.exit_code, 2) << command << "\n" << r.output;
    EXPECT_NE(r.output.find(expected), std::string::npos) << command << "\n" << r.output;
  }
}

TEST(CliRobot, OptionsOfAnotherTaskAreRefusedNotIgnored) {
  // Each was ignored without a word: a walking robot "in" an 8x8x5 cage, an electro robot
  // "driven" at 3 Hz, a single run "nudged".
  const std::string robot = (fs::path(EVOVOX_SOURCE_DIR) / "docs/evidence/robots/best-seed-4.vxa").string();
  const std::string out = " --quiet --out " + fresh_dir("evovox_cli_other_task").string();
  const std::vector<std::pair<std::string, std::string>> cases{
      {"robot --cage 8x8x5" + out, "--cage: applies to the cage tasks (--task cage-reach or cage-move), not --task locomotion"},
      {"robot --task cage-move --pacemaker top-corner" + out, "--pacemaker: applies to --task electro, not --task cage-move"},
      {"robot --task electro --frequency 3" + out, "--frequency: applies to robots whose muscles are driven at a frequency"},
      {"robot --task electro --cycles 3" + out, "--cycles: counts the cycles of a driving frequency"},
      {"simulate " + robot + " --task electro --cycles 3", "--cycles: counts the cycles of a driving frequency"},
      {"robot --task cage-move --penalty actuated" + out, "--penalty: divides a walking robot's displacement"},
      {"robot --task electro --penalty voxels" + out, "--penalty: divides a walking robot's displacement"},
      {"robot --task cage-reach --step-tolerance 0.02" + out, "--step-tolerance: checks a walking robot's displacement"},
      {"simulate " + robot + " --aperture 3", "--aperture: applies to the cage tasks"},
      {"simulate " + robot + " --jitter 0.01", "--jitter: nudges the members of --ensemble, which is not given"},
      {"simulate " + robot + " --frame-rate 10", "--frame-rate: sets the rate of --frames, which is not given"},
  };
  for (const auto& [command, expected] : cases) {
    const CliRun r = run(command);
    EXPECT_EQ(r.exit_code, 2) << command << "\n" << r.output;
    EXPECT_NE(r.output.find(expected), std::string::npos) << command << "\n" << r.output;
  }
}

TEST(CliDesign, HybridLeastSquaresBandsAndLimits) {
  const fs::path dir = fresh_dir("evovox_cli_hybrid");
  const CliRun hybrid = run(kSmallDesign + "--method hybrid --population 8 --out " + (dir / "h").string());
  ASSERT_EQ(hybrid.exit_code, 0) << hybrid.output;
  const auto h = nlohmann::json::parse(file_text(dir / "h" / "summary.json"));
  EXPECT_EQ(h["method"], "hybrid");
  // NEAT's share and the gradient method's rest together within the budget (kSmallDesign: 240).
  EXPECT_LE(h["evaluations"].get<long>(), 240) << h.dump();
  EXPECT_EQ(h["hybrid"]["gradient_budget"].get<long>(), 240 - h["hybrid"]["neat_solves"].get<long>());
  // Never worse than the evolved layout it started from.
  EXPECT_LE(h["reachability"]["printable_loss"].get<double>(), h["hybrid"]["neat_best_loss"].get<double>());
  // Resumed from its checkpoint (NEAT stage and every start finished) it ends the same.
  const std::string genome = nlohmann::json::parse(file_text(dir / "h" / "best.json"))["genome"].dump();
  const CliRun resumed = run("tune --resume " + (dir / "h").string() + " --quiet --threads 1");
  ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
  EXPECT_EQ(nlohmann::json::parse(file_text(dir / "h" / "best.json"))["genome"].dump(), genome);
  const CliRun lsq = run(kSmallDesign + "--method lsq --out " + (dir / "l").string());
  ASSERT_EQ(lsq.exit_code, 0) << lsq.output;
  EXPECT_EQ(nlohmann::json::parse(file_text(dir / "l" / "summary.json"))["optimizer"], "lsq");
  // A corrupt checkpoint is refused with its name, and the finished run's files stay.
  const std::string summary_before = file_text(dir / "l" / "summary.json");
  std::ofstream(dir / "l" / "checkpoint.json") << "{ not json";
  const CliRun corrupt = run("tune --resume " + (dir / "l").string() + " --quiet");
  EXPECT_EQ(corrupt.exit_code, 2);
  EXPECT_NE(corrupt.output.find("corrupt checkpoint"), std::string::npos) << corrupt.output;
  EXPECT_EQ(file_text(dir / "l" / "summary.json"), summary_before);
  const CliRun limited = run(kSmallDesign + "--method gradient --max-stiff-fraction 0.3 --out " + (dir / "m").string());
  ASSERT_EQ(limited.exit_code, 0) << limited.output;
  const auto layout = nlohmann::json::parse(file_text(dir / "m" / "best_layout.json"));
  int stiff = 0;
  for (const auto& layer : layout["layers"]) {
    for (const auto& row : layer) {
      const std::string text = row.get<std::string>();
      stiff += static_cast<int>(std::count(text.begin(), text.end(), '2'));
    }
  }
  EXPECT_LE(stiff, 10) << layout.dump();  // 30 % of 36 voxels
  // Bad input: a band upside down, a limit out of range, least squares with a limit.
  const CliRun band = run(kSmallDesign + "--method gradient --avoid 5000:3000 --out " + (dir / "b").string());
  EXPECT_EQ(band.exit_code, 2);
  EXPECT_NE(band.output.find("LOW:HIGH"), std::string::npos) << band.output;
  EXPECT_EQ(run(kSmallDesign + "--max-stiff-fraction 1.5 --out " + (dir / "c").string()).exit_code, 2);
  const CliRun polish = run(kSmallDesign + "--method gradient --polish triples --out " + (dir / "p").string());
  EXPECT_EQ(polish.exit_code, 2);
  EXPECT_NE(polish.output.find("pairs"), std::string::npos) << polish.output;  // the allowed names
  EXPECT_EQ(run(kSmallDesign + "--method gradient --polish-share 0.9 --out " + (dir / "p").string()).exit_code, 2);
  // A config file bypasses the option's range: the settings' own check names the field.
  std::ofstream(dir / "share.json") << R"({"method": "gradient", "polish_share": 0.85})";
  const CliRun share = run(kSmallDesign + "--config " + (dir / "share.json").string() + " --out " + (dir / "p").string());
  EXPECT_EQ(share.exit_code, 2);
  EXPECT_NE(share.output.find("polish_share"), std::string::npos) << share.output;
  // Mode tracking by shape runs, and its reference must fit the envelope.
  const CliRun shape = run(kSmallDesign + "--method gradient --match shape --out " + (dir / "s").string());
  ASSERT_EQ(shape.exit_code, 0) << shape.output;
  const CliRun wrong_reference =
      run(kSmallDesign + "--method gradient --match shape --match-reference " + (fs::path(EVOVOX_SOURCE_DIR) / "data/layouts/checker-40x10.json").string() +
          " --out " + (dir / "r").string());
  EXPECT_EQ(wrong_reference.exit_code, 2);
  EXPECT_NE(wrong_reference.output.find("not the envelope's"), std::string::npos) << wrong_reference.output;
  const CliRun lsq_limit = run(kSmallDesign + "--method lsq --max-stiff-fraction 0.5 --out " + (dir / "d").string());
  EXPECT_EQ(lsq_limit.exit_code, 2);
  EXPECT_NE(lsq_limit.output.find("lsq"), std::string::npos) << lsq_limit.output;
  fs::remove_all(dir);
}

TEST(CliDesign, EveryMethodReportsItsResultAgainstTheBandsAndLimits) {
  // A band no layout can leave (every mode of the part lies in it) must be reported as broken,
  // over all --band-modes modes, not only the targets'; a clear band by its nearest mode.
  const fs::path dir = fs::temp_directory_path() / "evovox_cli_limits";
  fs::remove_all(dir);
  const std::string problem = "tune --shape 12x3 --modes 4 --avoid 1:10000000 --avoid 20000000:30000000 --band-modes 6 "
                              "--max-stiff-fraction 0.5 ";
  for (const std::string method : {"evolution", "gradient"}) {
    const std::string options = method == "evolution" ? "--population 8 --generations 3 " : "--budget 240 --starts 2 ";
    const CliRun r = run(problem + options + "--method " + method + " --out " + (dir / method).string());
    ASSERT_EQ(r.exit_code, 0) << r.output;
    EXPECT_NE(r.output.find("band 1-1e+07 Hz: NOT met: modes 1 ("), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("band 2e+07-3e+07 Hz: clear over the lowest 6 modes (nearest: mode 6"), std::string::npos)
        << r.output;
    EXPECT_NE(r.output.find("modes above 6 were not checked"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("(at most 0.5000: met)"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("warning: " + (dir / method).string() +
                            ": the result does not meet its limits: 6 modes inside the band 1-1e+07 Hz"),
              std::string::npos)
        << r.output;
    const CliRun quiet = run(problem + options + "--quiet --method " + method + " --out " + (dir / (method + "-q")).string());
    EXPECT_NE(quiet.output.find("the result does not meet its limits"), std::string::npos) << quiet.output;
    const auto summary = nlohmann::json::parse(file_text(dir / method / "summary.json"));
    const auto& limits = method == "evolution" ? summary["limits"] : summary["reachability"]["limits"];
    EXPECT_EQ(limits["bands"][0]["modes_inside"].size(), 6u) << limits.dump();
    EXPECT_FALSE(limits["met"].get<bool>());
    EXPECT_LE(limits["stiff_fraction"].get<double>(), 0.5);
    if (method == "gradient") {
      EXPECT_EQ(summary["reachability"]["modes_in_avoided_bands"], nlohmann::json({1, 2, 3, 4, 5, 6}));
    }
  }
  // Without bands or limits nothing is printed about them.
  const CliRun plain = run("tune --shape 12x3 --modes 4 --budget 240 --starts 2 --method gradient --out " +
                           (dir / "plain").string());
  ASSERT_EQ(plain.exit_code, 0) << plain.output;
  EXPECT_EQ(plain.output.find("limits:"), std::string::npos) << plain.output;
  EXPECT_EQ(plain.output.find("does not meet its limits"), std::string::npos) << plain.output;
  fs::remove_all(dir);
}

TEST(CliDesign, ProfileCheckAndCalibrateAsAUserRunsThem) {
  const fs::path dir = fresh_dir("evovox_cli_check");
  fs::create_directories(dir);
  // Targets inside the bounds, and targets far outside them.
  std::ofstream(dir / "reachable.csv") << "1500 8000 12000 17000\n";
  std::ofstream(dir / "far.csv") << "100 200 300 9000000\n";
  const CliRun check = run("profile --shape 12x3 --modes 4 --check-budget 120 --json --check " + (dir / "far.csv").string());
  ASSERT_EQ(check.exit_code, 0) << check.output;
  const auto report = nlohmann::json::parse(check.output.substr(check.output.find('{')));
  EXPECT_LE(report["modal_solves"].get<long>(), 120);
  EXPECT_FALSE(report["targets_outside_bounds"].empty());
  EXPECT_NE(std::find(report["modes_out_of_reach"].begin(), report["modes_out_of_reach"].end(), 4),
            report["modes_out_of_reach"].end());
  const CliRun text = run("profile --shape 12x3 --modes 4 --check-budget 120 --check " + (dir / "reachable.csv").string());
  ASSERT_EQ(text.exit_code, 0) << text.output;
  EXPECT_NE(text.output.find("graded err"), std::string::npos) << text.output;
  // A target inside a band to avoid is a contradiction the user is told of before any design.
  const CliRun conflict = run("profile --shape 12x3 --modes 4 --avoid 7000:9000 --targets " + (dir / "reachable.csv").string());
  ASSERT_EQ(conflict.exit_code, 0) << conflict.output;
  EXPECT_NE(conflict.output.find("warning: target 2 = 8000 Hz lies inside the avoided band 7000-9000 Hz"), std::string::npos)
      << conflict.output;
  const CliRun banded = run("profile --shape 12x3 --modes 4 --check-budget 120 --json --avoid 7000:9000 --check " +
                            (dir / "reachable.csv").string());
  ASSERT_EQ(banded.exit_code, 0) << banded.output;
  const auto banded_report = nlohmann::json::parse(banded.output.substr(banded.output.find('{')));
  EXPECT_EQ(banded_report["targets_in_avoided_bands"].size(), 1u) << banded_report.dump();
  EXPECT_EQ(banded_report["limits"]["bands"].size(), 1u);

  // Calibrate a "printed" 12x3 part whose stiff material is 5 % stiffer than paper-two says.
  ASSERT_EQ(run(kSmallDesign + "--method gradient --out " + (dir / "part").string()).exit_code, 0);
  const fs::path layout = dir / "part" / "best_layout.json";
  write_printed_library(dir / "printed.json");
  const CliRun measured = run("modes --modes 4 --json --layout " + layout.string() + " --materials " + (dir / "printed.json").string());
  ASSERT_EQ(measured.exit_code, 0) << measured.output;
  {
    std::ofstream out(dir / "measured.txt");
    out.precision(17);
    const auto solved = nlohmann::json::parse(measured.output);
    for (const auto& f : solved["frequencies_hz"]) out << f.get<double>() << "\n";
  }
  const CliRun fit = run("calibrate --json --layout " + layout.string() + " --measured " + (dir / "measured.txt").string() +
                         " --fit E --fit-materials stiff --out " + (dir / "calibrated.json").string());
  ASSERT_EQ(fit.exit_code, 0) << fit.output;
  const auto doc = nlohmann::json::parse(fit.output);
  EXPECT_EQ(doc["status"], "converged");
  EXPECT_NEAR(doc["parameters"][0]["estimate"].get<double>() / 1.05e10, 1.0, 1e-4);
  // The calibrated library is a material file every command accepts.
  const CliRun again = run("modes --modes 4 --json --layout " + layout.string() + " --materials " + (dir / "calibrated.json").string());
  ASSERT_EQ(again.exit_code, 0) << again.output;
  EXPECT_NEAR(nlohmann::json::parse(again.output)["frequencies_hz"][0].get<double>(),
              nlohmann::json::parse(measured.output)["frequencies_hz"][0].get<double>(), 1e-3);
  // A test that showed modes 1, 2 and 4 only: a mode column names them, and the report too.
  {
    std::ofstream out(dir / "shown.csv");
    out.precision(17);
    const auto solved = nlohmann::json::parse(measured.output);
    out << "mode,frequency_hz\n";
    for (const int mode : {1, 2, 4}) out << mode << "," << solved["frequencies_hz"][mode - 1].get<double>() << "\n";
  }
  const CliRun shown = run("calibrate --json --layout " + layout.string() + " --measured " + (dir / "shown.csv").string() +
                           " --fit E --fit-materials stiff --out " + (dir / "shown.json").string());
  ASSERT_EQ(shown.exit_code, 0) << shown.output;
  const auto shown_doc = nlohmann::json::parse(shown.output);
  EXPECT_NEAR(shown_doc["parameters"][0]["estimate"].get<double>() / 1.05e10, 1.0, 1e-4);
  ASSERT_EQ(shown_doc["modes"].size(), 3u);
  EXPECT_EQ(shown_doc["modes"][2]["mode"], 4);
  const CliRun shown_text = run("calibrate --layout " + layout.string() + " --measured " + (dir / "shown.csv").string() +
                                " --fit E --fit-materials stiff --out " + (dir / "shown.json").string());
  EXPECT_NE(shown_text.output.find("\n   4  "), std::string::npos) << shown_text.output;
  // Bad input: both fields of every material without the mass, too few frequencies.
  const CliRun both = run("calibrate --layout " + layout.string() + " --measured " + (dir / "measured.txt").string() +
                          " --fit E,density --out " + (dir / "x.json").string());
  EXPECT_EQ(both.exit_code, 2);
  EXPECT_NE(both.output.find("--mass"), std::string::npos) << both.output;
  std::ofstream(dir / "one.txt") << "1500\n";
  const CliRun few = run("calibrate --layout " + layout.string() + " --measured " + (dir / "one.txt").string() +
                         " --fit E,poisson --out " + (dir / "y.json").string());
  EXPECT_EQ(few.exit_code, 2);
  EXPECT_NE(few.output.find("at least as many measurements"), std::string::npos) << few.output;
  EXPECT_FALSE(fs::exists(dir / "y.json"));
  // Measured 30 times below the model: E would need 1/900 of nominal, beyond the factor 100 a
  // fit allows. Exit 1 (a computation that did not find a fit), and no library to misuse.
  {
    std::ofstream out(dir / "low.txt");
    const auto solved = nlohmann::json::parse(measured.output);
    for (const auto& f : solved["frequencies_hz"]) out << f.get<double>() / 30.0 << "\n";
  }
  const CliRun low = run("calibrate --json --layout " + layout.string() + " --measured " + (dir / "low.txt").string() +
                         " --fit E --fit-materials stiff --out " + (dir / "z.json").string());
  EXPECT_EQ(low.exit_code, 1) << low.output;
  const auto at_bound = nlohmann::json::parse(low.output);
  EXPECT_EQ(at_bound["status"], "at_bound");
  EXPECT_EQ(at_bound["parameters"][0]["at_bound"], "lower");
  EXPECT_TRUE(at_bound["calibrated_library"].is_null());
  EXPECT_NE(at_bound["message"].get<std::string>().find("the measurements (--measured " + (dir / "low.txt").string() +
                                                        ") lie beyond"),
            std::string::npos)
      << at_bound["message"];
  EXPECT_FALSE(fs::exists(dir / "z.json"));
  fs::remove_all(dir);
}

TEST(CliProfileAndStats, ProfileBoundsAndAComparison) {
  const CliRun profile = run("profile --shape 12x3 --modes 4 --json");
  ASSERT_EQ(profile.exit_code, 0) << profile.output;
  const auto doc = nlohmann::json::parse(profile.output);
  for (int i = 0; i < 4; ++i) {
    EXPECT_LT(doc["soft_hz"][i].get<double>(), doc["stiff_hz"][i].get<double>());
  }
  const fs::path dir = fresh_dir("evovox_cli_stats");
  ASSERT_EQ(run(kSmallTune + "--generations 3 --runs 3 --out " + (dir / "optimized").string()).exit_code, 0);
  ASSERT_EQ(run(kSmallTune + "--generations 3 --runs 3 --selection random --out " + (dir / "control").string()).exit_code, 0);
  const CliRun stats = run("stats " + (dir / "optimized").string() + " " + (dir / "control").string() + " --out " +
                           (dir / "stats").string());
  ASSERT_EQ(stats.exit_code, 0) << stats.output;
  EXPECT_NE(stats.output.find("| mode |"), std::string::npos);
  for (const char* name : {"stats.md", "stats.csv", "fitness.png"}) EXPECT_TRUE(fs::exists(dir / "stats" / name)) << name;
  EXPECT_EQ(run("stats " + (dir / "optimized").string()).exit_code, 2);

  // The seed's measure for the control: each run's best layout of its last generation. Its
  // recorded errors must give back its recorded fitness (linear weights), and it cannot beat
  // the run's best-ever layout.
  for (const char* treatment : {"optimized", "control"}) {
    for (const auto& entry : fs::directory_iterator(dir / treatment)) {
      const auto summary = nlohmann::json::parse(file_text(entry.path() / "summary.json"));
      ASSERT_TRUE(summary.contains("final_generation")) << entry.path();
      const auto& last = summary["final_generation"];
      EXPECT_EQ(last["generation"].get<int>(), 2);
      const auto& modes = last["modes"];
      const double n = static_cast<double>(modes.size());
      double weighted = 0.0;
      for (std::size_t i = 0; i < modes.size(); ++i) {
        const double e = modes[i]["relative_error"].get<double>();
        weighted += (n - static_cast<double>(i)) / n * e * e;
      }
      EXPECT_NEAR(1.0 / weighted, last["best_fitness"].get<double>(), 1e-9 * last["best_fitness"].get<double>());
      EXPECT_LE(last["best_fitness"].get<double>(), summary["best_fitness"].get<double>());
      // The saved final layout vibrates at the recorded frequencies.
      ASSERT_TRUE(fs::exists(entry.path() / "final.png")) << entry.path();
      const CliRun solve = run("modes --modes 4 --json --layout " + (entry.path() / "final_layout.json").string());
      ASSERT_EQ(solve.exit_code, 0) << solve.output;
      const auto solved = nlohmann::json::parse(solve.output);
      for (std::size_t i = 0; i < modes.size(); ++i) {
        const double recorded = modes[i]["achieved_hz"].get<double>();
        EXPECT_NEAR(solved["frequencies_hz"][i].get<double>(), recorded, 1e-7 * recorded) << "mode " << i + 1;
      }
    }
  }
  const CliRun final_stats = run("stats " + (dir / "optimized").string() + " " + (dir / "control").string() +
                                 " --layout final --no-plot --out " + (dir / "final").string());
  ASSERT_EQ(final_stats.exit_code, 0) << final_stats.output;
  EXPECT_NE(final_stats.output.find("best layout of its last generation"), std::string::npos) << final_stats.output;
  EXPECT_EQ(run("stats " + (dir / "optimized").string() + " " + (dir / "control").string() + " --layout newest").exit_code,
            2);
  // --require keeps the runs whose compared individual has the measurement non-zero (every
  // valid layout has a first frequency) and refuses a measurement the task does not make.
  const CliRun kept = run("stats " + (dir / "optimized").string() + " " + (dir / "control").string() +
                          " --require frequency_mode_1 --no-plot --out " + (dir / "kept").string());
  ASSERT_EQ(kept.exit_code, 0) << kept.output;
  EXPECT_NE(kept.output.find("left out 0 of optimized, 0 of control"), std::string::npos) << kept.output;
  const CliRun unknown = run("stats " + (dir / "optimized").string() + " " + (dir / "control").string() +
                             " --require spans_full_face --no-plot --out " + (dir / "unknown").string());
  EXPECT_EQ(unknown.exit_code, 2);
  EXPECT_NE(unknown.output.find("--require spans_full_face"), std::string::npos) << unknown.output;
  fs::remove_all(dir);
}

namespace {

// A walking run's files as `robot` writes them, with chosen values: its best displacement at
// generations 0..2 (the last is the run's best ever), its champion at half the step and at the
// step its search found converged (none when unset).
void write_walking_run(const fs::path& dir, const std::vector<double>& best_by_generation, double half_step,
                       bool half_step_completed = true, std::optional<double> converged_step = std::nullopt) {
  fs::create_directories(dir);
  std::ofstream csv(dir / "generations.csv");
  csv << "generation,best_fitness,median_fitness,species,best_ever_fitness,evaluations,cache_hits,"
         "best_displacement_voxels,generation_best_displacement_voxels\n";
  for (std::size_t g = 0; g < best_by_generation.size(); ++g) {
    const double b = best_by_generation[g];
    csv << g << "," << b << "," << b / 2 << ",1," << b << ",10,0," << b << "," << b << "\n";
  }
  const double best = best_by_generation.back();
  const nlohmann::json summary = {
      {"task", "locomotion"},
      {"fitness_scale", "linear"},
      {"objectives",
       {{{"goal", "maximize"}, {"label", "displacement"}, {"name", "displacement_voxels"}, {"series", ""},
         {"series_index", 0}, {"unit", "voxel lengths"}}}},
      {"best_displacement_voxels", best},
      {"best_measurements", {{"voxels", 20.0}}},
      {"best_time_step_check",
       {{"completed", half_step_completed}, {"displacement_voxels", best}, {"half_step_displacement_voxels", half_step},
        {"relative_change", std::abs(best - half_step) / half_step}, {"time_step_s", 1e-4}}},
      {"best_step_convergence",
       {{"converged", converged_step.has_value()},
        {"displacement_voxels", converged_step.value_or(best)},
        {"message", converged_step ? "converged: from 5e-05 s" : "no step converged in 5 halvings"}}}};
  std::ofstream(dir / "summary.json") << summary.dump(2) << "\n";
}

// Median of the first treatment, of the second, and the one-sided p-value, from stats.csv.
std::vector<double> stats_row(const fs::path& out) {
  std::istringstream csv(file_text(out / "stats.csv"));
  std::string header, row, cell;
  std::getline(csv, header);
  std::getline(csv, row);
  std::vector<std::string> cells;
  std::istringstream fields(row);
  while (std::getline(fields, cell, ',')) cells.push_back(cell);
  EXPECT_EQ(cells.size(), 11u) << row;
  if (cells.size() != 11u) return {};
  return {std::stod(cells[1]), std::stod(cells[4]), std::stod(cells[8])};
}

}  // namespace

TEST(CliStats, AnEarlierGenerationTheHalfStepAndTheConvergedStep) {
  // Treatment a is ahead at the end, behind at generation 1, far behind at half the step and
  // somewhat behind at the converged step: the four ways of comparing give four different
  // answers, so each reads its own numbers.
  const fs::path dir = fresh_dir("evovox_cli_stats_looks");
  const std::vector<std::vector<double>> a = {{0.5, 1, 10}, {0.5, 2, 11}, {0.5, 3, 12}};
  const std::vector<std::vector<double>> b = {{0.5, 4, 7}, {0.5, 5, 8}, {0.5, 6, 9}};
  for (int k = 0; k < 3; ++k) {
    write_walking_run(dir / "a" / ("seed-" + std::to_string(k + 1)), a[k], 0.5 + 0.1 * k, true, 3.0 + k);
    write_walking_run(dir / "b" / ("seed-" + std::to_string(k + 1)), b[k], 20.0 + k, true, 4.5 + k);
  }
  const std::string both = "stats " + (dir / "a").string() + " " + (dir / "b").string() + " --no-plot";
  // stats with `options`: it must succeed and say what it compared; its row of stats.csv.
  int outputs = 0;
  const auto compare = [&](const std::string& options, const std::string& says) {
    const fs::path out = dir / ("stats-" + std::to_string(++outputs));
    const CliRun r = run(both + options + " --out " + out.string());
    EXPECT_EQ(r.exit_code, 0) << r.output;
    EXPECT_NE(r.output.find(says), std::string::npos) << r.output;
    return stats_row(out);
  };
  std::vector<double> r = compare("", "of each run's best individual ever evaluated;");
  ASSERT_EQ(r.size(), 3u);
  EXPECT_DOUBLE_EQ(r[0], 11.0);
  EXPECT_DOUBLE_EQ(r[1], 8.0);
  EXPECT_NEAR(r[2], 1.0 / 20.0, 1e-12);  // exact: 1 of the C(6, 3) orderings puts all of a above b
  r = compare(" --generation 1", "up to generation 1");
  ASSERT_EQ(r.size(), 3u);
  EXPECT_DOUBLE_EQ(r[0], 2.0);
  EXPECT_DOUBLE_EQ(r[1], 5.0);
  EXPECT_GT(r[2], 0.9);
  r = compare(" --at-half-step", "re-measured at half the time step");
  ASSERT_EQ(r.size(), 3u);
  EXPECT_DOUBLE_EQ(r[0], 0.6);
  EXPECT_DOUBLE_EQ(r[1], 21.0);
  r = compare(" --at-converged-step", "at the step its run's search found converged");
  ASSERT_EQ(r.size(), 3u);
  EXPECT_DOUBLE_EQ(r[0], 4.0);
  EXPECT_DOUBLE_EQ(r[1], 5.5);

  // Bad requests: a generation the runs do not have, two ways at once, a check that failed.
  const CliRun beyond = run(both + " --generation 3 --out " + (dir / "beyond").string());
  EXPECT_EQ(beyond.exit_code, 2);
  EXPECT_NE(beyond.output.find("generations.csv: --generation 3: no such generation (the run has 0 .. 2)"),
            std::string::npos)
      << beyond.output;
  for (const char* pair : {" --generation 1 --at-half-step", " --at-half-step --at-converged-step"}) {
    const CliRun two = run(both + pair + " --out " + (dir / "two").string());
    EXPECT_EQ(two.exit_code, 2);
    EXPECT_NE(two.output.find("give one of them"), std::string::npos) << two.output;
  }
  EXPECT_EQ(run(both + " --generation -1").exit_code, 2);
  write_walking_run(dir / "b" / "seed-4", {0.5, 1, 2}, 1.0, false);
  const CliRun failed = run(both + " --at-half-step --out " + (dir / "failed").string());
  EXPECT_EQ(failed.exit_code, 2);
  EXPECT_NE(failed.output.find("seed-4/summary.json: --at-half-step: the champion's half-step simulation did not complete"),
            std::string::npos)
      << failed.output;
  const CliRun unconverged = run(both + " --at-converged-step --out " + (dir / "unconverged").string());
  EXPECT_EQ(unconverged.exit_code, 2);
  EXPECT_NE(unconverged.output.find("seed-4/summary.json: --at-converged-step: the champion has no converged step "
                                    "(no step converged in 5 halvings)"),
            std::string::npos)
      << unconverged.output;
  fs::remove(dir / "b" / "seed-4" / "summary.json");
  write_walking_run(dir / "b" / "seed-4", {0.5, 1, 2}, 1.0);
  auto old = nlohmann::json::parse(file_text(dir / "b" / "seed-4" / "summary.json"));
  old.erase("best_step_convergence");  // a run made before the search
  std::ofstream(dir / "b" / "seed-4" / "summary.json") << old.dump();
  const CliRun before = run(both + " --at-converged-step --out " + (dir / "before").string());
  EXPECT_EQ(before.exit_code, 2);
  EXPECT_NE(before.output.find("--at-converged-step: not a walking run with a step search"), std::string::npos)
      << before.output;
  fs::remove_all(dir);
}

// ---- Exports, voxelisation and envelopes from meshes -----------------------------------------

TEST(CliExport, OptionsOfAFormatNotWrittenAreRefused) {
  // Each was ignored without a word: slices' resolution on an STL, mode shapes on a picture.
  const fs::path dir = fresh_dir("evovox_cli_export_options");
  const std::string layout = std::string(EVOVOX_SOURCE_DIR) + "/data/layouts/checker-40x10.json";
  const std::vector<std::pair<std::string, std::string>> cases{
      {"--format stl --dpi-x 300", "--dpi-x: applies to --format slices, which is not among the formats written (stl)"},
      {"--format png --modes 3", "--modes: applies to --format vtu, which is not among the formats written (png)"},
      {"--format 3mf --ascii", "--ascii: applies to --format stl"},
      {"--format vtu,json --unit m", "--unit: applies to --format stl or 3mf, which is not among the formats written (vtu,json)"},
  };
  for (const auto& [options, expected] : cases) {
    const CliRun r = run("export " + layout + " " + options + " --out " + (dir / "x").string());
    EXPECT_EQ(r.exit_code, 2) << options << "\n" << r.output;
    EXPECT_NE(r.output.find(expected), std::string::npos) << options << "\n" << r.output;
  }
  EXPECT_FALSE(fs::exists(dir / "x.png"));  // refused before anything is written
  fs::remove_all(dir);
}

TEST(CliExport, PrintableBodiesPassTheCheck) {
  const fs::path dir = fresh_dir("evovox_cli_export");
  const std::string layout = std::string(EVOVOX_SOURCE_DIR) + "/data/layouts/checker-40x10.json";
  const CliRun r = run("export " + layout + " --format stl,3mf,png,json --check --out " + (dir / "beam").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* name : {"beam_soft.stl", "beam_stiff.stl", "beam.3mf", "beam.png", "beam.json"}) {
    EXPECT_TRUE(fs::exists(dir / name)) << name;
  }
  EXPECT_EQ(r.output.find("FAILED"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("closed, manifold, 0 self-intersections"), std::string::npos) << r.output;

  const CliRun vtu = run("export " + layout + " --format vtu --modes 3 --out " + (dir / "beam").string());
  ASSERT_EQ(vtu.exit_code, 0) << vtu.output;
  EXPECT_TRUE(fs::exists(dir / "beam.vtu"));
  int pictures = 0;
  for (const auto& entry : fs::directory_iterator(dir / "beam_modes")) pictures += entry.path().extension() == ".png";
  EXPECT_EQ(pictures, 3);

  // VoxCad round trip: layout -> .vxa -> layout.
  ASSERT_EQ(run("export " + layout + " --format vxa --out " + (dir / "beam").string()).exit_code, 0);
  const CliRun back = run("export " + (dir / "beam.vxa").string() + " --format json --out " + (dir / "back").string());
  ASSERT_EQ(back.exit_code, 0) << back.output;
  // The same layout, now recording the palette it came with (the VoxCad file's two materials).
  nlohmann::json back_json = nlohmann::json::parse(file_text(dir / "back.json"));
  ASSERT_TRUE(back_json.contains("materials")) << back_json.dump();
  EXPECT_EQ(back_json["materials"]["materials"].size(), 2u);
  back_json.erase("materials");
  EXPECT_EQ(back_json, nlohmann::json::parse(file_text(layout)));

  const CliRun bad = run("export " + layout + " --format step");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.output.find("allowed: stl, 3mf"), std::string::npos) << bad.output;
  fs::remove_all(dir);
}

TEST(CliVoxelize, BladeBecomesAnEnvelopeAndOpenMeshesAreRefused) {
  const fs::path dir = fresh_dir("evovox_cli_voxelize");
  const std::string blade = std::string(EVOVOX_SOURCE_DIR) + "/data/parts/blade.stl";
  const CliRun r = run("voxelize " + blade + " --resolution 20 --out " + (dir / "blade.json").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("20x7x3 grid"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("1 piece"), std::string::npos) << r.output;
  EXPECT_TRUE(fs::exists(dir / "blade.json"));

  // The blade without its last triangle: open.
  {
    std::ifstream in(blade);
    std::stringstream text;
    text << in.rdbuf();
    std::string stl = text.str();
    const std::size_t last = stl.rfind("  facet normal");
    stl.erase(last, stl.rfind("endsolid") - last);
    std::ofstream(dir / "open.stl") << stl;
  }
  const CliRun open = run("voxelize " + (dir / "open.stl").string());
  EXPECT_EQ(open.exit_code, 2);
  EXPECT_NE(open.output.find("open.stl"), std::string::npos) << open.output;
  EXPECT_NE(open.output.find("open (it has border edges)"), std::string::npos) << open.output;
  fs::remove_all(dir);
}

// A 3-D part's models are ordered by METIS (8x4x3: METIS's factor is the smaller), one model per
// thread: a run on two threads must be the run on one, for NEAT and for the gradient method's
// starts (and orderings found at the same time are those found alone: FillOrderings in
// test_cholesky).
TEST(Cli, SolidPartRunsAreTheSameOnOneThreadAndTwo) {
  const fs::path dir = fresh_dir("evovox_cli_solid_threads");
  const std::string neat = "tune --shape 8x4x3 --modes 4 --generations 3 --population 8 --quiet --out ";
  const std::string gradient = "tune --method gradient --shape 8x4x3 --modes 4 --starts 2 --budget 120 --quiet --out ";
  for (const std::string& job : {neat, gradient}) {
    const fs::path one = dir / "one", two = dir / "two";
    ASSERT_EQ(run(job + one.string() + " --threads 1").exit_code, 0) << job;
    ASSERT_EQ(run(job + two.string() + " --threads 2").exit_code, 0) << job;
    EXPECT_EQ(file_text(one / "best_layout.json"), file_text(two / "best_layout.json")) << job;
    EXPECT_EQ(file_text(one / "best.json"), file_text(two / "best.json")) << job;
    fs::remove_all(one);
    fs::remove_all(two);
  }
  EXPECT_EQ(nlohmann::json::parse(run("modes --shape 8x4x3 --json").output)["factorization"]["ordering"], "metis");
  fs::remove_all(dir);
}

TEST(CliVoxelize, TuneInsideAVoxelisedPartWithABoxClamp) {
  const fs::path dir = fresh_dir("evovox_cli_envelope");
  const std::string blade = std::string(EVOVOX_SOURCE_DIR) + "/data/parts/blade.stl";
  // The root 3 mm of the blade, in the mesh's frame (metres).
  const std::string tune = "tune --envelope " + blade + " --resolution 20 --clamp box:-0.001,-0.02,-0.02,0.003,0.02,0.02 " +
                           "--modes 3 --generations 2 --population 6 --threads 2 --quiet --out ";
  const CliRun r = run(tune + (dir / "run").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* name : {"envelope.json", "best.png", "best.vtu", "best_layout.json"}) {
    EXPECT_TRUE(fs::exists(dir / "run" / name)) << name;
  }
  int pictures = 0;
  for (const auto& entry : fs::directory_iterator(dir / "run" / "best_modes")) pictures += entry.path().extension() == ".png";
  EXPECT_EQ(pictures, 3);
  const auto config = nlohmann::json::parse(file_text(dir / "run" / "config.json"));
  EXPECT_EQ(config["resolution"], 20);
  // The best layout keeps the part's shape: the same occupied voxels as the envelope.
  const auto envelope = nlohmann::json::parse(file_text(dir / "run" / "envelope.json"));
  const auto best = nlohmann::json::parse(file_text(dir / "run" / "best_layout.json"));
  EXPECT_EQ(envelope["size"], best["size"]);

  const CliRun missed = run("tune --envelope " + blade + " --resolution 20 --clamp box:1,1,1,2,2,2 --quiet --out " +
                            (dir / "missed").string());
  EXPECT_EQ(missed.exit_code, 2);
  EXPECT_NE(missed.output.find("--clamp box:1,1,1,2,2,2: touches no node of the mesh, whose nodes span x "),
            std::string::npos)
      << missed.output;
  const CliRun malformed = run("tune --clamp box:1,2,3 --quiet --out " + (dir / "malformed").string());
  EXPECT_EQ(malformed.exit_code, 2);
  EXPECT_NE(malformed.output.find("box:X0,Y0,Z0,X1,Y1,Z1"), std::string::npos) << malformed.output;
  fs::remove_all(dir);
}

// ---- Soft robots -----------------------------------------------------------------------------

TEST(CliRobot, EvolvesSimulatesAndRoundTripsThroughVoxCad) {
  const fs::path dir = fresh_dir("evovox_cli_robot");
  const std::string small = "robot --shape 4x4x4 --population 6 --cycles 3 --settle 0.2 --threads 2 --quiet ";
  const CliRun r = run(small + "--generations 3 --out " + (dir / "run").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* name : {"config.json", "generations.csv", "best.json", "best_robot.json", "best_robot.vxa", "best.png",
                           "best_trajectory.csv", "summary.json", "checkpoint.json"}) {
    EXPECT_TRUE(fs::exists(dir / "run" / name)) << name;
  }
  const auto summary = nlohmann::json::parse(file_text(dir / "run" / "summary.json"));
  EXPECT_GT(summary["best_displacement_voxels"].get<double>(), 0.0);

  // The best robot, simulated again from the layout and from the VoxCad file, moves as far: each
  // carries the run's 3 cycles and 0.2 s of settling (the robot file's record, the .vxa's
  // settling and stop time), which are not simulate's defaults.
  const std::string sim = " --cycles 3 --settle 0.2 --json";
  const CliRun from_json = run("simulate " + (dir / "run" / "best_robot.json").string() + " --json");
  const CliRun from_vxa = run("simulate " + (dir / "run" / "best_robot.vxa").string() + " --json --trajectory " +
                              (dir / "traj.csv").string() + " --frames " + (dir / "frames.csv").string());
  ASSERT_EQ(from_json.exit_code, 0) << from_json.output;
  ASSERT_EQ(from_vxa.exit_code, 0) << from_vxa.output;
  const auto a = nlohmann::json::parse(from_json.output);
  const auto b = nlohmann::json::parse(from_vxa.output);
  EXPECT_EQ(a["status"], "completed");
  EXPECT_DOUBLE_EQ(a["displacement_voxels"].get<double>(), b["displacement_voxels"].get<double>());
  EXPECT_DOUBLE_EQ(a["displacement_voxels"].get<double>(), summary["best_displacement_voxels"].get<double>());
  EXPECT_NE(file_text(dir / "traj.csv").find("time_s,com_x_m"), std::string::npos);
  // The run checked its best robot at half the step: what `simulate --dt-fraction` at half the
  // model's fraction gives.
  {
    const auto check = summary["best_time_step_check"];
    ASSERT_TRUE(check.is_object()) << summary.dump();
    EXPECT_TRUE(check["completed"].get<bool>());
    EXPECT_DOUBLE_EQ(check["time_step_s"].get<double>(), a["time_step_s"].get<double>());
    EXPECT_DOUBLE_EQ(check["displacement_voxels"].get<double>(), a["displacement_voxels"].get<double>());
    const CliRun half = run("simulate " + (dir / "run" / "best_robot.json").string() + sim + " --dt-fraction 0.225");
    ASSERT_EQ(half.exit_code, 0) << half.output;
    const auto h = nlohmann::json::parse(half.output);
    EXPECT_NEAR(h["time_step_s"].get<double>(), 0.5 * a["time_step_s"].get<double>(), 1e-15);
    const double fine = check["half_step_displacement_voxels"].get<double>();
    EXPECT_NEAR(fine, h["displacement_voxels"].get<double>(), 1e-9 * fine);
    EXPECT_NEAR(check["relative_change"].get<double>(),
                std::abs(a["displacement_voxels"].get<double>() - fine) / std::abs(fine), 1e-12);
    const CliRun loud = run("robot --shape 3x3x3 --population 4 --cycles 1 --settle 0.1 --generations 1 --threads 2 --out " +
                            (dir / "loud").string());
    EXPECT_NE(loud.output.find("at half of it the best robot moves"), std::string::npos) << loud.output;
    EXPECT_TRUE(loud.output.find("at a converged step") != std::string::npos ||
                loud.output.find("time-step search: no step converged") != std::string::npos)
        << loud.output;
  }
  // ... and searched for the step at which its distance has converged: the search `simulate
  // --converge 0.02` makes, step for step, with the check as its first halving.
  {
    const auto search = summary["best_step_convergence"];
    ASSERT_TRUE(search.is_object()) << summary.dump();
    const CliRun converge = run("simulate " + (dir / "run" / "best_robot.json").string() + " --json --converge 0.02");
    ASSERT_TRUE(converge.exit_code == 0 || converge.exit_code == 1) << converge.output;  // 1: no step found
    const auto c = nlohmann::json::parse(converge.output)["time_step_convergence"];
    EXPECT_EQ(search["converged"], c["converged"]);
    EXPECT_EQ(search["chosen_trial"], c["chosen_trial"]);
    EXPECT_EQ(search["tolerance"].get<double>(), 0.02);
    ASSERT_EQ(search["trials"].size(), c["trials"].size());
    ASSERT_GE(search["trials"].size(), 2u);
    for (std::size_t i = 0; i < c["trials"].size(); ++i) {
      const double d = c["trials"][i]["displacement_voxels"].get<double>();
      EXPECT_NEAR(search["trials"][i]["displacement_voxels"].get<double>(), d, 1e-9 * std::abs(d)) << i;
    }
    const auto& check = summary["best_time_step_check"];
    EXPECT_EQ(search["trials"][0]["displacement_voxels"], check["displacement_voxels"]);
    EXPECT_EQ(search["trials"][1]["displacement_voxels"], check["half_step_displacement_voxels"]);
    const std::size_t chosen = search["chosen_trial"].get<std::size_t>();
    EXPECT_EQ(search["displacement_voxels"], search["trials"][chosen]["displacement_voxels"]);
  }
  // The .vxa's environment applies: half the actuation frequency, twice the actuated time.
  {
    std::string vxa = file_text(dir / "run" / "best_robot.vxa");
    const std::size_t at = vxa.find("<TempPeriod>");
    ASSERT_NE(at, std::string::npos);
    vxa.replace(at, vxa.find("</TempPeriod>") - at, "<TempPeriod>0.5");
    std::ofstream(dir / "slow.vxa") << vxa;
  }
  const CliRun slow = run("simulate " + (dir / "slow.vxa").string() + " --cycles 3 --settle 0.2 --json");
  ASSERT_EQ(slow.exit_code, 0) << slow.output;
  EXPECT_NEAR(nlohmann::json::parse(slow.output)["simulated_time_s"].get<double>(), 0.2 + 3 * 0.5, 1e-3);
  // Without --cycles the file's stop time (0.2 + 3 x 0.25 s) holds 1.5 cycles of the slower
  // period: simulated for the nearest whole number, and said so.
  const CliRun stopped = run("simulate " + (dir / "slow.vxa").string());
  ASSERT_EQ(stopped.exit_code, 0) << stopped.output;
  EXPECT_NE(stopped.output.find("the .vxa stops at 0.95 s, 1.5 cycles of 2 Hz after 0.2 s of settling: simulated for 2 "
                                "whole cycles (to 1.2 s)"),
            std::string::npos)
      << stopped.output;
  {
    // A stop time beyond any cycle count (or short of one cycle) is refused, naming the element.
    std::string vxa = file_text(dir / "slow.vxa");
    const std::size_t at = vxa.find("<StopConditionValue>");
    ASSERT_NE(at, std::string::npos);
    vxa.replace(at, vxa.find("</StopConditionValue>") - at, "<StopConditionValue>1e300");
    std::ofstream(dir / "endless.vxa") << vxa;
    const CliRun endless = run("simulate " + (dir / "endless.vxa").string());
    EXPECT_EQ(endless.exit_code, 2);
    EXPECT_NE(endless.output.find("its StopConditionValue 1e+300 s holds"), std::string::npos) << endless.output;
    EXPECT_NE(endless.output.find("give --cycles"), std::string::npos) << endless.output;
  }
  EXPECT_NEAR(a["simulated_time_s"].get<double>(), 0.2 + 3 * 0.25, 1e-3);
  EXPECT_NE(file_text(dir / "frames.csv").find("frame,time_s,voxel"), std::string::npos);

  // Interrupted after 2 generations and resumed to 3: the same result as straight through.
  ASSERT_EQ(run(small + "--generations 2 --out " + (dir / "resumed").string()).exit_code, 0);
  ASSERT_EQ(run("robot --resume " + (dir / "resumed").string() + " --generations 3 --quiet").exit_code, 0);
  EXPECT_EQ(result_columns(dir / "resumed" / "generations.csv"), result_columns(dir / "run" / "generations.csv"));
  EXPECT_EQ(file_text(dir / "resumed" / "best.json"), file_text(dir / "run" / "best.json"));

  // Robot runs compare with `evovox stats` like tuning runs.
  const CliRun stats = run("stats " + (dir / "run").string() + " " + (dir / "resumed").string() + " --no-plot --out " +
                           (dir / "stats").string());
  ASSERT_EQ(stats.exit_code, 0) << stats.output;
  EXPECT_NE(stats.output.find("best displacement (voxel lengths)"), std::string::npos) << stats.output;

  // The saved robot names its palette, so it exports to VoxCad without --materials and the
  // VoxCad file simulates as far.
  const CliRun exported = run("export " + (dir / "run" / "best_robot.json").string() + " --format vxa,json --out " +
                              (dir / "exported").string());
  ASSERT_EQ(exported.exit_code, 0) << exported.output;
  EXPECT_NE(file_text(dir / "run" / "best_robot.json").find("\"materials\": \"soft-robot\""), std::string::npos);
  EXPECT_EQ(file_text(dir / "exported.json"), file_text(dir / "run" / "best_robot.json"));
  // A .vxa's environment has no place in a layout file: its conversion says so.
  const CliRun to_json = run("export " + (dir / "run" / "best_robot.vxa").string() + " --format json --out " +
                             (dir / "from-vxa").string());
  ASSERT_EQ(to_json.exit_code, 0) << to_json.output;
  EXPECT_NE(to_json.output.find("the .vxa's environment (stop time, step fraction, damping, actuation, clock) is not part "
                                "of a layout file"),
            std::string::npos)
      << to_json.output;
  const CliRun from_export = run("simulate " + (dir / "exported.vxa").string() + " --json");
  ASSERT_EQ(from_export.exit_code, 0) << from_export.output;
  EXPECT_DOUBLE_EQ(nlohmann::json::parse(from_export.output)["displacement_voxels"].get<double>(),
                   a["displacement_voxels"].get<double>());
  // The run files name the task's objective.
  EXPECT_EQ(summary["task"], "locomotion");
  EXPECT_EQ(summary["objectives"][0]["name"], "displacement_voxels");
  EXPECT_EQ(summary["objectives"][0]["goal"], "maximize");
  EXPECT_NE(file_text(dir / "run" / "generations.csv").find(",best_displacement_voxels,generation_best_displacement_voxels\n"),
            std::string::npos);

  // Settings from a TOML file, the command line winning; config.json records them by name.
  std::ofstream(dir / "robot.toml") << "shape = \"3x3x3\"\npopulation = 4\ncycles = 2\nsettle_s = 0.1\n"
                                       "penalty = \"voxels\"\ngenerations = 5\n";
  const CliRun configured = run("robot --config " + (dir / "robot.toml").string() + " --generations 1 --quiet --out " +
                                (dir / "configured").string());
  ASSERT_EQ(configured.exit_code, 0) << configured.output;
  const auto config = nlohmann::json::parse(file_text(dir / "configured" / "config.json"));
  EXPECT_EQ(config["shape"], "3x3x3");
  EXPECT_EQ(config["penalty"], "voxels");
  EXPECT_EQ(config["generations"], 1);
  EXPECT_EQ(config["task"], "locomotion");
  std::ofstream(dir / "bad.toml") << "penalty = \"weight\"\n";
  const CliRun bad_config = run("robot --config " + (dir / "bad.toml").string() + " --quiet --out " + (dir / "x").string());
  EXPECT_EQ(bad_config.exit_code, 2);
  EXPECT_NE(bad_config.output.find("field 'penalty' = 'weight' (allowed: none, voxels, actuated, links)"), std::string::npos)
      << bad_config.output;

  const CliRun bad = run("robot --shape 4xx4 --quiet --out " + (dir / "bad").string());
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
  EXPECT_NE(bad.output.find("--shape"), std::string::npos) << bad.output;
  const CliRun missing = run("simulate " + (dir / "nothing.json").string());
  EXPECT_EQ(missing.exit_code, 2);
  fs::remove_all(dir);
}

TEST(CliRobot, EvolvesRobotsThatGetOutOfACageAndResumes) {
  const fs::path dir = fresh_dir("evovox_cli_cage");
  const std::string job = "robot --task cage-move --selection pareto --shape 4x4x3 --cage 8x8x5 --aperture 4 "
                          "--population 4 --cycles 2 --settle 0.05 --threads 2 --quiet";
  const CliRun r = run(job + " --generations 2 --out " + dir.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto config = nlohmann::json::parse(file_text(dir / "config.json"));
  EXPECT_EQ(config["task"], "cage-move");
  EXPECT_EQ(config["cage"], "8x8x5");
  EXPECT_EQ(config["aperture"], 4);
  EXPECT_EQ(config["selection"], "pareto");
  EXPECT_EQ(nlohmann::json::parse(file_text(dir / "summary.json"))["selection"], "pareto");
  const auto cage = nlohmann::json::parse(file_text(dir / "best_cage.json"));
  EXPECT_EQ(cage["task"], "cage-move");
  EXPECT_EQ(cage["cage_layout"]["size"], nlohmann::json::parse("[8, 8, 5]"));
  EXPECT_EQ(cage["final_positions_m"].size(), cage["voxels"].get<std::size_t>());
  EXPECT_TRUE(fs::exists(dir / "best_in_cage.png"));
  // The scene for VoxCad: the cage's four walls clamped, surface voxels colliding.
  const evovox::VxaDocument vxa = evovox::load_vxa_file(dir / "best_in_cage.vxa");
  EXPECT_EQ(vxa.environment.fixed_boxes.size(), 4u);
  EXPECT_TRUE(vxa.environment.self_collision);
  EXPECT_EQ(vxa.layout.size().nx, 8);
  const auto best = nlohmann::json::parse(file_text(dir / "best.json"));
  EXPECT_EQ(best["fitness"].get<double>(), cage["voxels_outside"].get<double>());
  EXPECT_NE(file_text(dir / "generations.csv").find("voxels_outside"), std::string::npos);
  const CliRun resumed = run("robot --resume " + dir.string() + " --generations 3 --quiet");
  ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
  EXPECT_EQ(nlohmann::json::parse(file_text(dir / "summary.json"))["generations"], 3);
  // Multi-objective NEAT needs NEAT.
  const CliRun direct = run("robot --selection pareto --encoding direct --out " + (dir / "y").string());
  EXPECT_EQ(direct.exit_code, 2);
  EXPECT_NE(direct.output.find("pareto"), std::string::npos) << direct.output;
  // A grid too large for the cage is refused before anything runs, naming the limit.
  const CliRun big = run("robot --task cage-reach --shape 6x6x3 --cage 8x8x5 --aperture 4 --out " + (dir / "x").string());
  EXPECT_EQ(big.exit_code, 2);
  EXPECT_NE(big.output.find("at most 4"), std::string::npos) << big.output;
  fs::remove_all(dir);
}

TEST(CliRobot, AnEvolvedGaitGoesAsFarAsInVoxelyze) {
  // docs/evidence/robots/best-seed-4.vxa (its 12 cycles from t = 0, 46 % of its link-steps in
  // Voxelyze's large-angle frame): nudged 16-member ensembles at 0.45 of the step. Voxelyze
  // itself (scripts/voxelyze-reference/driver.cpp, best-seed-4.txt, 32 members, the same nudge):
  // mean 14.94 voxel lengths, sd 0.08. The mid frame gave 13.79: 7.7 % short.
  const std::string vxa = std::string(EVOVOX_SOURCE_DIR) + "/docs/evidence/robots/best-seed-4.vxa";
  const CliRun r = run("simulate " + vxa + " --dt-fraction 0.45 --ensemble 16 --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto ensemble = nlohmann::json::parse(r.output)["ensemble"];
  EXPECT_NEAR(ensemble["mean_voxels"].get<double>() / 14.94, 1.0, 0.02) << r.output;
  EXPECT_LT(ensemble["standard_deviation_voxels"].get<double>(), 0.3);
  // The report names the model; a .vxa evovox wrote before physics revision 2 replays in the
  // model it was made with (its 8.3219 voxel lengths, docs/soft-robots.md).
  EXPECT_NE(run("simulate " + vxa).output.find("physics: voxelyze\n"), std::string::npos);
  const CliRun old = run("simulate " + std::string(EVOVOX_SOURCE_DIR) + "/docs/evidence/robots/voxelyze-mid-frame/best-seed-4.vxa");
  EXPECT_NE(old.output.find("physics: voxelyze-mid-frame\n"), std::string::npos) << old.output;
  EXPECT_NE(old.output.find("displacement: 8.3219 voxel lengths"), std::string::npos) << old.output;
  // So does a robot file whose simulation record has no physics_revision; with revision 2 its
  // voxelyze is Voxelyze's frames; another revision is refused, naming the field.
  const fs::path dir = fs::temp_directory_path() / "evovox_cli_revision";
  fs::remove_all(dir);
  fs::create_directories(dir);
  auto robot = nlohmann::json::parse(file_text(std::string(EVOVOX_SOURCE_DIR) + "/tests/fuzz-corpus/layout/robot-with-record.json"));
  ASSERT_EQ(robot["simulation"]["physics"], "voxelyze");
  const auto simulate_with = [&](const nlohmann::json& doc) {
    std::ofstream(dir / "robot.json") << doc.dump();
    return run("simulate " + (dir / "robot.json").string());
  };
  EXPECT_NE(simulate_with(robot).output.find("physics: voxelyze-mid-frame\n"), std::string::npos);
  robot["simulation"]["physics_revision"] = 2;
  EXPECT_NE(simulate_with(robot).output.find("physics: voxelyze\n"), std::string::npos);
  robot["simulation"]["physics_revision"] = 1;
  const CliRun refused = simulate_with(robot);
  EXPECT_EQ(refused.exit_code, 2);
  EXPECT_NE(refused.output.find("simulation/physics_revision' = 1"), std::string::npos) << refused.output;
  fs::remove_all(dir);
}

// The champions evolved with --step-tolerance 0.02 replay their run's distance and change by
// less than 2 % at half the step, as the run measured: NEAT's (docs/evidence/robots/step-tolerance/,
// the .vxa of the seeds with soft robots: 1, 4, 5) and engine es's (docs/evidence/es/step-tolerance/,
// best_robot.json with its per-voxel phases, seeds 1-5).
struct Champion {
  std::string evidence;     // under docs/evidence/
  std::string robot;        // the best robot's file there
  std::string generations;  // its run's generations.csv there
};

class StepToleranceChampion : public ::testing::TestWithParam<Champion> {};

TEST_P(StepToleranceChampion, ReplaysItsDistanceAndIsWithinTwoPercentAtHalfTheStep) {
  const fs::path evidence = fs::path(EVOVOX_SOURCE_DIR) / "docs/evidence" / GetParam().evidence;
  // The run's best displacement: the last row's best_displacement_voxels (column 8).
  std::istringstream rows(file_text(evidence / GetParam().generations));
  std::string line, last;
  while (std::getline(rows, line)) {
    if (!line.empty()) last = line;
  }
  std::vector<std::string> cells;
  std::istringstream cell_stream(last);
  for (std::string cell; std::getline(cell_stream, cell, ',');) cells.push_back(cell);
  ASSERT_GE(cells.size(), 8u) << last;
  const double recorded = std::stod(cells[7]);
  const std::string robot = (evidence / GetParam().robot).string();
  const CliRun full = run("simulate " + robot + " --json");
  const CliRun half = run("simulate " + robot + " --dt-fraction 0.225 --json");
  ASSERT_EQ(full.exit_code, 0) << full.output;
  ASSERT_EQ(half.exit_code, 0) << half.output;
  const double d = nlohmann::json::parse(full.output)["displacement_voxels"].get<double>();
  const double h = nlohmann::json::parse(half.output)["displacement_voxels"].get<double>();
  EXPECT_NEAR(d, recorded, 1e-6 * recorded);
  EXPECT_LT(std::abs(d - h) / h, 0.02) << d << " at the step, " << h << " at half of it";
}

std::vector<Champion> step_tolerance_champions() {
  std::vector<Champion> all;
  for (const char* seed : {"1", "4", "5"}) {
    all.push_back({"robots/step-tolerance", std::string("best-seed-") + seed + ".vxa",
                   std::string("generations-seed-") + seed + ".csv"});
  }
  for (const char* seed : {"1", "2", "3", "4", "5"}) {
    all.push_back({"es/step-tolerance", std::string("checked-best-seed-") + seed + ".json",
                   std::string("checked-generations-seed-") + seed + ".csv"});
  }
  return all;
}

INSTANTIATE_TEST_SUITE_P(Seeds, StepToleranceChampion, ::testing::ValuesIn(step_tolerance_champions()),
                         [](const ::testing::TestParamInfo<Champion>& info) {
                           std::string name = info.param.evidence + "_" + info.param.robot;
                           for (char& c : name) {
                             if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                           }
                           return name;
                         });

TEST(CliRobot, SimulatesACagedRobotAsTheCageTaskScoresIt) {
  // The best soft robot of the section 3.4 evidence (docs/soft-robots.md): 81 voxels, 5 of them
  // outside its 9 x 9 x 6 cage after 20 cycles at 4 Hz, in the model the evidence was made with
  // (voxelyze-mid-frame; the file records no model, so it is named here).
  const std::string evidence = std::string(EVOVOX_SOURCE_DIR) + "/docs/evidence/cage/";
  const std::string robot =
      evidence + "soft-seed-3-robot.json --physics voxelyze-mid-frame --materials " + evidence + "cage-soft.json";
  const CliRun caged = run("simulate " + robot + " --task cage-move --cage 9x9x6 --aperture 4 --cycles 20 --json");
  ASSERT_EQ(caged.exit_code, 0) << caged.output;
  const auto c = nlohmann::json::parse(caged.output);
  EXPECT_EQ(c["voxels"], 81);
  EXPECT_EQ(c["voxels_outside"], 5);
  EXPECT_TRUE(c["spans_full_face"].get<bool>());
  EXPECT_GT(c["reach_voxels"].get<double>(), 4.5);  // the cage's half-width
  // Without --cycles a cage replay measures the cage task's 20 cycles, as the run did.
  const CliRun defaults = run("simulate " + robot + " --task cage-move --cage 9x9x6 --aperture 4 --json");
  ASSERT_EQ(defaults.exit_code, 0) << defaults.output;
  EXPECT_EQ(nlohmann::json::parse(defaults.output)["voxels_outside"], 5);
  EXPECT_EQ(nlohmann::json::parse(defaults.output)["steps"], c["steps"]);
  // The same robot without its cage: the same steps (walls change the forces, not the step).
  const CliRun open = run("simulate " + robot + " --cycles 20 --json");
  ASSERT_EQ(open.exit_code, 0) << open.output;
  EXPECT_EQ(nlohmann::json::parse(open.output)["steps"], c["steps"]);
  const CliRun text = run("simulate " + robot + " --task cage-reach --cage 9x9x6 --aperture 4 --cycles 20");
  EXPECT_NE(text.output.find("5 voxels outside the cage (reach is the fitness)"), std::string::npos) << text.output;
  // A robot too large for the cage is refused, naming the file, the cage and the limit.
  const CliRun small = run("simulate " + robot + " --task cage-move --cage 6x6x4 --aperture 2");
  EXPECT_EQ(small.exit_code, 2);
  EXPECT_NE(small.output.find("--cage 6x6x4"), std::string::npos) << small.output;
  EXPECT_NE(small.output.find("at most 2"), std::string::npos) << small.output;
}

TEST(CliRobot, EvolvesElectrophysiologicalRobotsWithTheTaskDefaultsAndResumes) {
  const fs::path dir = fresh_dir("evovox_cli_electro");
  const std::string job = "robot --task electro --shape 4x4x4 --population 4 --evaluation-time 0.1 --threads 2 --quiet";
  const CliRun r = run(job + " --generations 2 --out " + dir.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  // The task's defaults, recorded: 1 mm voxels, the electro palette, its decoder, 0.05 s settling.
  const auto config = nlohmann::json::parse(file_text(dir / "config.json"));
  EXPECT_EQ(config["task"], "electro");
  EXPECT_EQ(config["voxel_size_m"], 0.001);
  EXPECT_EQ(config["materials"], "electro");
  EXPECT_EQ(config["decoder"], "two-traits");
  EXPECT_EQ(config["settle_s"], 0.05);
  EXPECT_EQ(config["pacemaker"], "centre");
  const auto electro = nlohmann::json::parse(file_text(dir / "best_electro.json"));
  EXPECT_EQ(electro["pacemaker_cell"], nlohmann::json::parse("[2, 2, 2]"));
  EXPECT_EQ(electro["pacemaker_beats"], 4);  // 0.1 s at 40 per second
  const auto best = nlohmann::json::parse(file_text(dir / "best.json"));
  EXPECT_NEAR(best["fitness"].get<double>(),
              electro["displacement_voxels"].get<double>() * (1.0 - electro["conductive_cells"].get<double>() / 64.0),
              1e-9);
  // The frames: one row per voxel and frame, with the membrane phases of figure 4.3.
  const std::string frames = file_text(dir / "best_frames.csv");
  EXPECT_EQ(frames.rfind("frame,time_s,voxel,grid_x,grid_y,grid_z,x_m,y_m,z_m,phase\n", 0), 0u);
  EXPECT_NE(frames.find(",depolarizing\n"), std::string::npos);
  EXPECT_TRUE(fs::exists(dir / "best_membrane.png"));
  EXPECT_NE(file_text(dir / "generations.csv").find("conductive_cells"), std::string::npos);
  // `simulate --task electro` replays the best robot as the run scored it, and so does a plain
  // `simulate`, from the file's record of the run's settings; a robot of chapter 4's cells
  // without that record and without --task is refused rather than heated.
  const std::string robot = (dir / "best_robot.json").string();
  const CliRun replay = run("simulate " + robot + " --task electro --evaluation-time 0.1 --json");
  ASSERT_EQ(replay.exit_code, 0) << replay.output;
  EXPECT_NEAR(nlohmann::json::parse(replay.output)["displacement_voxels"].get<double>(),
              electro["displacement_voxels"].get<double>(), 1e-9);
  const CliRun recorded = run("simulate " + robot + " --json");
  ASSERT_EQ(recorded.exit_code, 0) << recorded.output;
  const auto recorded_doc = nlohmann::json::parse(recorded.output);
  EXPECT_NEAR(recorded_doc["displacement_voxels"].get<double>(), electro["displacement_voxels"].get<double>(), 1e-9);
  EXPECT_NE(std::find(recorded_doc["settings_from_file"].begin(), recorded_doc["settings_from_file"].end(),
                      "--evaluation-time"),
            recorded_doc["settings_from_file"].end())
      << recorded.output;
  {
    auto bare = nlohmann::json::parse(file_text(dir / "best_robot.json"));
    bare.erase("simulation");
    std::ofstream(dir / "bare_robot.json") << bare.dump();
  }
  const CliRun heated = run("simulate " + (dir / "bare_robot.json").string());
  EXPECT_EQ(heated.exit_code, 2);
  EXPECT_NE(heated.output.find("--task electro"), std::string::npos) << heated.output;
  // VoxCad has no membrane model: a .vxa of the robot would heat its cells, another robot.
  const CliRun vxa = run("export " + robot + " --format vxa --out " + (dir / "as-vxa").string());
  EXPECT_EQ(vxa.exit_code, 2);
  EXPECT_NE(vxa.output.find("its run's task is electro"), std::string::npos) << vxa.output;
  EXPECT_FALSE(fs::exists(dir / "as-vxa.vxa"));
  const CliRun resumed = run("robot --resume " + dir.string() + " --generations 3 --quiet");
  ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
  EXPECT_EQ(nlohmann::json::parse(file_text(dir / "summary.json"))["generations"], 3);
  // Bad treatments are refused before anything runs, naming the setting and the allowed range.
  const auto refused = [&](const std::string& options, const std::string& says) {
    const CliRun bad = run("robot --task electro --shape 4x4x4 " + options + " --out " + (dir / "x").string());
    EXPECT_EQ(bad.exit_code, 2) << options;
    EXPECT_NE(bad.output.find(says), std::string::npos) << options << ": " << bad.output;
    EXPECT_FALSE(fs::exists(dir / "x")) << options;
  };
  refused("--pacemaker 4,4,4", "outside the 4x4x4 grid");
  refused("--pacemaker-rate 100", "pacemaker_rate_hz");
  refused("--decoder presence", "two-traits");
  refused("--materials soft-robot", "lacks chapter 4's cells");
  fs::remove_all(dir);
}

// Runs the robot command `job` (without --generations and --out) for `whole` generations into
// dir/whole and for `part` into dir/part, resumes dir/part to `whole`, and expects the same best
// robot: a resumed run is the run it would have been.
void expect_robot_resumes_exactly(const std::string& job, const fs::path& dir, int whole, int part) {
  const CliRun full = run(job + " --generations " + std::to_string(whole) + " --out " + (dir / "whole").string());
  ASSERT_EQ(full.exit_code, 0) << full.output;
  const CliRun first = run(job + " --generations " + std::to_string(part) + " --out " + (dir / "part").string());
  ASSERT_EQ(first.exit_code, 0) << first.output;
  const CliRun resumed =
      run("robot --resume " + (dir / "part").string() + " --generations " + std::to_string(whole) + " --quiet");
  ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
  EXPECT_EQ(file_text(dir / "whole" / "best_robot.json"), file_text(dir / "part" / "best_robot.json"));
}

TEST(CliRobot, EvolvesBodiesAndControllersWithProtectionAndResumesExactly) {
  const fs::path dir = fresh_dir("evovox_cli_es");
  const std::string job = "robot --engine es --protect morphology --change-threshold 0.2 --shape 4x4x4 --population 8 "
                          "--min-fill 0.1 --min-muscle 0.05 --cycles 2 --settle 0.1 --threads 2 --quiet";
  expect_robot_resumes_exactly(job, dir, 4, 2);
  if (::testing::Test::HasFatalFailure()) return;
  // The best robot carries its controller, and `simulate` replays it to the same displacement.
  const auto robot = nlohmann::json::parse(file_text(dir / "whole" / "best_robot.json"));
  ASSERT_TRUE(robot.contains("control"));
  EXPECT_EQ(robot["control"]["phase_offsets_rad"].size(), 64u);
  const double hz = robot["control"]["frequency_hz"].get<double>();
  EXPECT_GE(hz, 5.0);
  EXPECT_LE(hz, 10.0);
  EXPECT_FALSE(fs::exists(dir / "whole" / "best_robot.vxa"));  // VoxCad has no per-voxel phases
  const std::string ages = file_text(dir / "whole" / "ages.csv");
  EXPECT_EQ(ages.rfind("generation,best_body_age,generations_since_improvement\n0,0,0\n", 0), 0u) << ages;
  EXPECT_EQ(ages, file_text(dir / "part" / "ages.csv"));
  const CliRun replay = run("simulate " + (dir / "whole" / "best_robot.json").string() + " --cycles 2 --settle 0.1 --json");
  ASSERT_EQ(replay.exit_code, 0) << replay.output;
  const auto best = nlohmann::json::parse(file_text(dir / "whole" / "best.json"));
  EXPECT_NEAR(nlohmann::json::parse(replay.output)["displacement_voxels"].get<double>(), best["fitness"].get<double>(),
              1e-9);
  // ... and so does a plain `simulate`: the file records the run's --cycles 2 --settle 0.1 (the
  // engine's default is 20 cycles, simulate's 10). The command line still wins over the record.
  const CliRun plain = run("simulate " + (dir / "whole" / "best_robot.json").string() + " --json");
  ASSERT_EQ(plain.exit_code, 0) << plain.output;
  const auto plain_doc = nlohmann::json::parse(plain.output);
  EXPECT_NEAR(plain_doc["displacement_voxels"].get<double>(), best["fitness"].get<double>(), 1e-9);
  const auto& taken = plain_doc["settings_from_file"];
  for (const char* option : {"--cycles", "--settle", "--frequency", "--physics", "--task"}) {
    EXPECT_NE(std::find(taken.begin(), taken.end(), option), taken.end()) << option << plain.output;
  }
  const CliRun longer = run("simulate " + (dir / "whole" / "best_robot.json").string() + " --cycles 4 --json");
  ASSERT_EQ(longer.exit_code, 0) << longer.output;
  const auto longer_doc = nlohmann::json::parse(longer.output);
  EXPECT_GT(longer_doc["simulated_time_s"].get<double>(), plain_doc["simulated_time_s"].get<double>());
  const auto& kept = longer_doc["settings_from_file"];
  EXPECT_EQ(std::find(kept.begin(), kept.end(), "--cycles"), kept.end()) << longer.output;
  // A damaged record is refused, naming the file and the field.
  for (const auto& [field, value] : std::vector<std::pair<std::string, nlohmann::json>>{
           {"cycles", 0}, {"physics", "rigid"}, {"task", 3}, {"settle_s", -1.0}}) {
    auto damaged = nlohmann::json::parse(file_text(dir / "whole" / "best_robot.json"));
    damaged["simulation"][field] = value;
    std::ofstream(dir / "damaged.json") << damaged.dump();
    const CliRun refused = run("simulate " + (dir / "damaged.json").string());
    EXPECT_EQ(refused.exit_code, 2) << field << refused.output;
    EXPECT_NE(refused.output.find("damaged.json: field 'simulation/" + field + "'"), std::string::npos)
        << field << refused.output;
  }
  // The engine's settings belong to it, and it walks robots only.
  const CliRun cage = run("robot --engine es --task cage-move --shape 4x4x3 --cage 8x8x5 --aperture 4 --out " +
                          (dir / "x").string());
  EXPECT_EQ(cage.exit_code, 2);
  EXPECT_NE(cage.output.find("task must be locomotion"), std::string::npos) << cage.output;
  const CliRun odd = run("robot --engine es --population 7 --out " + (dir / "x").string());
  EXPECT_EQ(odd.exit_code, 2);
  EXPECT_NE(odd.output.find("even population"), std::string::npos) << odd.output;
  const CliRun neat = run("robot --protect morphology --out " + (dir / "x").string());
  EXPECT_EQ(neat.exit_code, 2);
  EXPECT_NE(neat.output.find("belong to engine = es"), std::string::npos) << neat.output;
  fs::remove_all(dir);
}

// --step-tolerance: every robot is also simulated at half its step, and the fitness of one that
// changes by more than the tolerance is divided by change / tolerance; the run records the
// setting, resumes exactly with it, and a bad value in a config file names the field.
TEST(CliRobot, StepToleranceScoresEachRobotAtHalfItsStepAndResumesExactly) {
  const fs::path dir = fresh_dir("evovox_cli_step_tolerance");
  const std::string job =
      "robot --shape 3x3x3 --population 6 --cycles 2 --settle 0.1 --threads 2 --quiet --step-tolerance 0.05";
  expect_robot_resumes_exactly(job, dir, 3, 2);
  if (::testing::Test::HasFatalFailure()) return;
  const auto config = nlohmann::json::parse(file_text(dir / "part" / "config.json"));
  EXPECT_EQ(config["step_tolerance"].get<double>(), 0.05) << config.dump();

  // The best robot's fitness is its displacement, divided by change / 0.05 beyond 5 %: the same
  // two simulations the run's own check of its best robot reports.
  const auto best = nlohmann::json::parse(file_text(dir / "whole" / "best.json"));
  const auto summary = nlohmann::json::parse(file_text(dir / "whole" / "summary.json"));
  const auto& check = summary["best_time_step_check"];
  ASSERT_TRUE(check["completed"].get<bool>()) << summary.dump();
  const double change = check["relative_change"].get<double>();
  EXPECT_NEAR(best["step_change_on_halving"].get<double>(), change, 1e-12) << best.dump();
  const double distance = best["displacement_voxels"].get<double>();
  EXPECT_DOUBLE_EQ(distance, check["displacement_voxels"].get<double>());
  EXPECT_NEAR(best["fitness"].get<double>(), change > 0.05 ? distance * 0.05 / change : distance, 1e-12 * distance);

  // Without the setting robots score by distance alone; config.json says it was unset.
  const CliRun plain = run("robot --shape 3x3x3 --population 6 --cycles 2 --settle 0.1 --threads 2 --quiet "
                           "--generations 1 --out " + (dir / "plain").string());
  ASSERT_EQ(plain.exit_code, 0) << plain.output;
  EXPECT_TRUE(nlohmann::json::parse(file_text(dir / "plain" / "config.json"))["step_tolerance"].is_null());
  EXPECT_FALSE(nlohmann::json::parse(file_text(dir / "plain" / "best.json")).contains("step_change_on_halving"));

  const CliRun pareto = run("robot --step-tolerance 0.02 --selection pareto --out " + (dir / "x").string());
  EXPECT_EQ(pareto.exit_code, 2) << pareto.output;
  EXPECT_NE(pareto.output.find("selection = pareto also ranks on the displacement"), std::string::npos) << pareto.output;
  for (const double bad : {0.0, 1.5}) {
    std::ofstream(dir / "bad.json") << nlohmann::json{{"step_tolerance", bad}, {"generations", 1}}.dump();
    const CliRun refused = run("robot --config " + (dir / "bad.json").string() + " --out " + (dir / "x").string());
    EXPECT_EQ(refused.exit_code, 2) << refused.output;
    EXPECT_NE(refused.output.find("step_tolerance"), std::string::npos) << refused.output;
    EXPECT_NE(refused.output.find("(0, 1]"), std::string::npos) << refused.output;
  }
  fs::remove_all(dir);
}

TEST(CliRobot, EngineEsTakesChapterSixSetupByDefault) {
  const fs::path dir = fresh_dir("evovox_cli_es_defaults");
  const std::string job = "robot --engine es --shape 3x3x3 --settle 0.05 --threads 2 --quiet";
  const CliRun r = run(job + " --generations 1 --out " + (dir / "es").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  // 25 parents + 25 mutants over 20 cycles; robots under 10 % of the grid filled or 5 % of it
  // muscle refused (5.3.3, 6.2.3), recorded as used.
  const auto config = nlohmann::json::parse(file_text(dir / "es" / "config.json"));
  EXPECT_EQ(config["population"], 50);
  EXPECT_EQ(config["cycles"], 20);
  EXPECT_EQ(config["min_fill"], 0.1);
  EXPECT_EQ(config["min_muscle_grid"], 0.05);
  EXPECT_EQ(nlohmann::json::parse(file_text(dir / "es" / "summary.json"))["population"], 50);
  const evovox::VoxelLayout best = evovox::VoxelLayout::load_file(dir / "es" / "best_robot.json");
  const auto voxels = std::count_if(best.materials().begin(), best.materials().end(), [](evovox::MaterialIndex m) { return m != 0; });
  const auto muscle = std::count(best.materials().begin(), best.materials().end(), evovox::MaterialIndex{1});
  EXPECT_GE(voxels, 3);  // 10 % of 27
  EXPECT_GE(muscle, 2);  // 5 % of 27
  // Its controller (a phase per voxel) has no place in a .vxa: refused, not dropped.
  const CliRun vxa = run("export " + (dir / "es" / "best_robot.json").string() + " --format vxa --out " +
                         (dir / "es-vxa").string());
  EXPECT_EQ(vxa.exit_code, 2);
  EXPECT_NE(vxa.output.find("the robot has its own controller (a phase per voxel), which a VoxCad .vxa"),
            std::string::npos)
      << vxa.output;
  EXPECT_FALSE(fs::exists(dir / "es-vxa.vxa"));
  // A run saved before the grid's muscle rule existed resumes without it: the same robots as a
  // run made without it from the start.
  const CliRun before = run(job + " --min-muscle-grid 0 --generations 2 --out " + (dir / "before").string());
  ASSERT_EQ(before.exit_code, 0) << before.output;
  const CliRun first = run(job + " --min-muscle-grid 0 --generations 1 --out " + (dir / "old").string());
  ASSERT_EQ(first.exit_code, 0) << first.output;
  nlohmann::json saved = nlohmann::json::parse(file_text(dir / "old" / "config.json"));
  saved.erase("min_muscle_grid");
  std::ofstream(dir / "old" / "config.json") << saved.dump(2);
  const CliRun resumed = run("robot --resume " + (dir / "old").string() + " --generations 2 --quiet");
  ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
  EXPECT_EQ(nlohmann::json::parse(file_text(dir / "old" / "config.json"))["min_muscle_grid"], 0.0);
  EXPECT_EQ(file_text(dir / "old" / "best_robot.json"), file_text(dir / "before" / "best_robot.json"));
  // Chapter 2's NEAT keeps its 30 robots and 10 cycles; a cage run measures 20 cycles (3.3.1).
  const CliRun cage = run("robot --task cage-move --shape 4x4x3 --cage 8x8x5 --aperture 4 --population 2 --generations 1 "
                          "--settle 0.05 --threads 2 --quiet --out " + (dir / "cage").string());
  ASSERT_EQ(cage.exit_code, 0) << cage.output;
  EXPECT_EQ(nlohmann::json::parse(file_text(dir / "cage" / "config.json"))["cycles"], 20);
  const CliRun bad = run("robot --engine es --min-muscle-grid 1.5 --out " + (dir / "x").string());
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.output.find("--min-muscle-grid"), std::string::npos) << bad.output;
  fs::remove_all(dir);
}

TEST(CliRobot, EvolvesClosedLoopControllersAndResumesExactly) {
  const fs::path dir = fresh_dir("evovox_cli_closed_loop");
  const std::string job = "robot --engine es --controller closed-loop --protect control --shape 4x4x4 --population 6 "
                          "--min-fill 0.1 --min-muscle 0.05 --cycles 3 --settle 0.1 --threads 2 --quiet";
  expect_robot_resumes_exactly(job, dir, 3, 1);
  if (::testing::Test::HasFatalFailure()) return;
  EXPECT_EQ(file_text(dir / "whole" / "ages.csv"), file_text(dir / "part" / "ages.csv"));
  const auto config = nlohmann::json::parse(file_text(dir / "whole" / "config.json"));
  EXPECT_EQ(config.at("controller"), "closed-loop") << config.dump();
  // The best robot carries one network per voxel; `simulate` replays it to the same displacement.
  const auto robot = nlohmann::json::parse(file_text(dir / "whole" / "best_robot.json"));
  ASSERT_TRUE(robot.contains("closed_loop")) << robot.dump();
  EXPECT_FALSE(robot.contains("control"));
  EXPECT_EQ(robot["closed_loop"]["synapses"].size(), 64u);
  EXPECT_EQ(robot["closed_loop"]["clock_frequency_hz"].get<double>(), 10.0);
  EXPECT_FALSE(fs::exists(dir / "whole" / "best_robot.vxa"));  // VoxCad has no neural controllers
  const CliRun replay = run("simulate " + (dir / "whole" / "best_robot.json").string() + " --cycles 3 --settle 0.1 --json");
  ASSERT_EQ(replay.exit_code, 0) << replay.output;
  const auto best = nlohmann::json::parse(file_text(dir / "whole" / "best.json"));
  EXPECT_NEAR(nlohmann::json::parse(replay.output)["displacement_voxels"].get<double>(), best["fitness"].get<double>(),
              1e-9);
  // A controller is the es engine's; a name outside the list is refused.
  const CliRun neat = run("robot --controller closed-loop --out " + (dir / "x").string());
  EXPECT_EQ(neat.exit_code, 2);
  EXPECT_NE(neat.output.find("controller, protect"), std::string::npos) << neat.output;
  const CliRun bad = run("robot --engine es --controller spinal --out " + (dir / "x").string());
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.output.find("closed-loop"), std::string::npos) << bad.output;
  EXPECT_FALSE(fs::exists(dir / "x"));
  fs::remove_all(dir);
}

// `simulate --ensemble`: of two evolved robots (docs/evidence/robots/voxelyze), at a step a
// quarter of the corrected model's default, seed 5's gait shrugs off a 1 mm/s nudge and seed 2's
// tips differently each time (a spread of 5 %, as wide as its single runs' scatter over time
// steps from 1/2 to 1/128 of the default: docs/soft-robots.md).
TEST(CliRobot, EnsembleTellsAStableGaitFromAnUnstableOne) {
  const std::string robots = std::string(EVOVOX_SOURCE_DIR) + "/docs/evidence/robots/voxelyze-mid-frame/";
  const std::string options = " --physics voxelyze-corrected --dt-fraction 0.05625 --ensemble 8 --threads 2";
  const CliRun stable = run("simulate " + robots + "best-seed-5.vxa" + options + " --json");
  const CliRun unstable = run("simulate " + robots + "best-seed-2.vxa" + options);
  ASSERT_EQ(stable.exit_code, 0) << stable.output;
  ASSERT_EQ(unstable.exit_code, 0) << unstable.output;
  const auto e = nlohmann::json::parse(stable.output)["ensemble"];
  EXPECT_EQ(e["members"], 8);
  EXPECT_EQ(e["velocity_jitter_m_per_s"], 1e-3);
  EXPECT_EQ(e["displacements_voxels"].size(), 8u);
  EXPECT_LT(e["relative_spread"].get<double>(), 0.005) << stable.output;
  EXPECT_EQ(stable.output.find("unstable"), std::string::npos);
  EXPECT_NE(unstable.output.find("ensemble: 8 runs nudged by up to 0.001 m/s per voxel"), std::string::npos)
      << unstable.output;
  EXPECT_NE(unstable.output.find("unstable gait: one run's displacement is a sample"), std::string::npos) << unstable.output;
  // An electro robot is not simulated as an ensemble (its model is another task's).
  const CliRun electro = run("simulate " + robots + "best-seed-5.vxa --task electro --ensemble 4");
  EXPECT_EQ(electro.exit_code, 2);
  EXPECT_NE(electro.output.find("--ensemble: simulates locomotion robots only"), std::string::npos) << electro.output;
}

// An output that cannot be written is refused before the work it would hold (a simulation, a
// solve, a fit), naming the option; a missing directory is created, as --out's are.
TEST(Cli, OutputPathsAreCheckedBeforeTheWork) {
  const fs::path dir = fs::temp_directory_path() / "evovox_cli_outputs";
  fs::remove_all(dir);
  fs::create_directories(dir / "taken");
  const std::string robot = std::string(EVOVOX_SOURCE_DIR) + "/docs/evidence/robots/voxelyze-mid-frame/best-seed-5.vxa";
  const std::string taken = (dir / "taken").string();
  struct Case {
    std::string command, option;
  };
  const std::vector<Case> cases = {
      {"simulate " + robot + " --ensemble 64 --trajectory " + taken, "--trajectory"},
      {"simulate " + robot + " --frames " + taken, "--frames"},
      {"modes --shape 40x10x4 --vtu " + taken, "--vtu"},
      {"modes --write-ccx " + taken, "--write-ccx"},
      {"report " + taken + " --html " + taken, "--html"},
      {"calibrate --layout " + std::string(EVOVOX_SOURCE_DIR) + "/data/layouts/checker-40x10.json --materials paper-two --measured " +
           (dir / "measured.txt").string() + " --fit E --out " + taken,
       "--out"},
  };
  std::ofstream(dir / "measured.txt") << "1000 6000 9000\n";
  for (const Case& c : cases) {
    const CliRun r = run(c.command);
    EXPECT_EQ(r.exit_code, 2) << c.command << "\n" << r.output;
    EXPECT_NE(r.output.find(c.option + " " + taken + ": is a directory"), std::string::npos) << r.output;
    EXPECT_EQ(r.output.find("displacement"), std::string::npos) << "simulated before refusing: " << r.output;
  }
  // A layout without a library names the option that gives one (no silent default).
  const CliRun unnamed = run("calibrate --layout " + std::string(EVOVOX_SOURCE_DIR) + "/data/layouts/checker-40x10.json --measured " +
                             (dir / "measured.txt").string() + " --fit E --out " + (dir / "lib.json").string());
  EXPECT_EQ(unnamed.exit_code, 2);
  EXPECT_NE(unnamed.output.find("records no material library; name the part's nominal materials with --materials"),
            std::string::npos)
      << unnamed.output;
  std::ofstream(dir / "file") << "x";
  const CliRun under_a_file = run("simulate " + robot + " --cycles 1 --trajectory " + (dir / "file" / "t.csv").string());
  EXPECT_EQ(under_a_file.exit_code, 2);
  EXPECT_NE(under_a_file.output.find("--trajectory " + (dir / "file" / "t.csv").string() + ": cannot create the directory"),
            std::string::npos)
      << under_a_file.output;
  const CliRun created = run("simulate " + robot + " --cycles 1 --trajectory " + (dir / "new" / "t.csv").string());
  ASSERT_EQ(created.exit_code, 0) << created.output;
  EXPECT_TRUE(fs::is_regular_file(dir / "new" / "t.csv"));
  fs::remove_all(dir);
}

// `simulate --converge`: seed 3's sliding gait (docs/soft-robots.md) agrees on its first halving
// from the .vxa's 0.45, then changes by 3 % at the next; two agreeing halvings in a row find 1/4
// of the file's step, and the result is simulated there. Seed 2 tips: from the corrected model's
// 0.225, 0.8 % then 8 % on halving, so no step is found in two halvings, and the exit code says so.
TEST(CliRobot, ConvergeChoosesAStepOrSaysThereIsNone) {
  const std::string robots = std::string(EVOVOX_SOURCE_DIR) + "/docs/evidence/robots/voxelyze-mid-frame/";
  const CliRun sliding = run("simulate " + robots + "best-seed-3.vxa --physics voxelyze-corrected --converge 0.02 --json");
  ASSERT_EQ(sliding.exit_code, 0) << sliding.output;
  const auto out = nlohmann::json::parse(sliding.output);
  const auto c = out["time_step_convergence"];
  EXPECT_TRUE(c["converged"].get<bool>());
  EXPECT_EQ(c["chosen_trial"], 2);
  ASSERT_EQ(c["trials"].size(), 5u);
  EXPECT_LT(c["trials"][0]["change_on_halving"].get<double>(), 0.02);
  EXPECT_GT(c["trials"][1]["change_on_halving"].get<double>(), 0.02);
  EXPECT_NEAR(c["time_step_s"].get<double>() / c["trials"][0]["time_step_s"].get<double>(), 0.25, 1e-12);
  EXPECT_EQ(out["time_step_s"], c["time_step_s"]);
  EXPECT_EQ(out["displacement_voxels"], c["trials"][2]["displacement_voxels"]);
  const CliRun tipping = run("simulate " + robots +
                             "best-seed-2.vxa --physics voxelyze-corrected --dt-fraction 0.225 --converge 0.02 "
                             "--max-halvings 2");
  EXPECT_EQ(tipping.exit_code, 1) << tipping.output;
  EXPECT_NE(tipping.output.find("--converge: no step converged in 2 halvings"), std::string::npos) << tipping.output;
  EXPECT_NE(tipping.output.find("time-step search:"), std::string::npos) << tipping.output;
  // With --ensemble the search compares the ensembles' means and reports the one at the chosen
  // step, not simulated again (seed 5 is stable: it agrees from the file's step).
  const CliRun averaged = run("simulate " + robots +
                              "best-seed-5.vxa --physics voxelyze-corrected --converge 0.02 --max-halvings 2 "
                              "--ensemble 3 --json");
  ASSERT_EQ(averaged.exit_code, 0) << averaged.output;
  const auto a = nlohmann::json::parse(averaged.output);
  const auto ac = a["time_step_convergence"];
  EXPECT_EQ(ac["compared"], "ensemble mean");
  ASSERT_TRUE(ac["converged"].get<bool>());
  EXPECT_EQ(ac["chosen_trial"], 0);
  const auto& chosen = ac["trials"][ac["chosen_trial"].get<std::size_t>()];
  EXPECT_EQ(chosen["compared_voxels"], chosen["ensemble_mean_voxels"]);
  EXPECT_EQ(a["ensemble"]["mean_voxels"], chosen["ensemble_mean_voxels"]);
  EXPECT_EQ(a["ensemble"]["members"], 3);
  EXPECT_EQ(a["displacement_voxels"], chosen["displacement_voxels"]);
  EXPECT_EQ(c["compared"], "single run");
  // Settings of the search without the search, an impossible one, or another task are refused.
  const std::string robot = robots + "best-seed-5.vxa";
  using evovox::test::expect_refused;
  expect_refused("simulate " + robot + " --max-halvings 3", "--converge, which is not given");
  expect_refused("simulate " + robot + " --converge 0.02 --max-halvings 2 --agreeing-halvings 3",
                 "agreeing_halvings must lie in 1..max_halvings (2)");
  expect_refused("simulate " + robot + " --task cage-reach --converge 0.02",
                 "--converge: searches the step of locomotion robots only");
  expect_refused("simulate " + robot + " --converge 0", "--converge");
}

TEST(CliRobot, SimulatesAnyBodyInTheChosenModel) {
  const fs::path dir = fresh_dir("evovox_cli_simulate_any");
  fs::create_directories(dir);
  // A passive block (no muscle): simulation takes it, and says where it came to rest.
  evovox::VoxelLayout block(evovox::GridSize{4, 4, 4}, 0.01, evovox::MaterialIndex{2});
  block.set_library(std::make_shared<const evovox::MaterialLibrary>(evovox::MaterialLibrary::builtin("soft-robot")));
  block.save_file(dir / "block.json");
  const std::string path = (dir / "block.json").string();
  const CliRun text = run("simulate " + path + " --cycles 1");
  ASSERT_EQ(text.exit_code, 0) << text.output;
  EXPECT_NE(text.output.find("settled centre of mass: ("), std::string::npos) << text.output;
  const CliRun voxelyze = run("simulate " + path + " --cycles 1 --json");
  const CliRun classic = run("simulate " + path + " --cycles 1 --json --physics classic");
  ASSERT_EQ(voxelyze.exit_code, 0) << voxelyze.output;
  ASSERT_EQ(classic.exit_code, 0) << classic.output;
  const auto v = nlohmann::json::parse(voxelyze.output);
  const auto c = nlohmann::json::parse(classic.output);
  EXPECT_EQ(v["physics"], "voxelyze");
  EXPECT_EQ(c["physics"], "classic");
  EXPECT_TRUE(v["valid_robot"].get<bool>());
  // Voxelyze's sag of this block (nu 0.35, ../shared/reference/voxelyze/README.md): 0.93 mm.
  EXPECT_NEAR(0.02 - v["settled_centre_of_mass_m"][2].get<double>(), 0.93e-3, 0.05e-3) << voxelyze.output;
  EXPECT_NE(v["settled_centre_of_mass_m"][2], c["settled_centre_of_mass_m"][2]);
  const CliRun unknown = run("simulate " + path + " --physics verlet");
  EXPECT_EQ(unknown.exit_code, 2);
  EXPECT_NE(unknown.output.find("allowed: voxelyze, voxelyze-mid-frame, voxelyze-corrected, classic"), std::string::npos) << unknown.output;
  // A halved step is one option away, and the step used is reported.
  const CliRun fine = run("simulate " + path + " --cycles 1 --json --dt-fraction 0.225");
  ASSERT_EQ(fine.exit_code, 0) << fine.output;
  EXPECT_NEAR(nlohmann::json::parse(fine.output)["time_step_s"].get<double>() / v["time_step_s"].get<double>(), 0.5, 1e-12);

  // A run made before the physics setting existed resumes in the model it was made with.
  const std::string small = "robot --shape 3x3x3 --population 4 --cycles 1 --settle 0.1 --threads 2 --quiet ";
  ASSERT_EQ(run(small + "--generations 1 --out " + (dir / "old").string()).exit_code, 0);
  auto config = nlohmann::json::parse(file_text(dir / "old" / "config.json"));
  EXPECT_EQ(config["physics"], "voxelyze");
  config.erase("physics");
  std::ofstream(dir / "old" / "config.json") << config.dump(2);
  ASSERT_EQ(run("robot --resume " + (dir / "old").string() + " --generations 2 --quiet").exit_code, 0);
  EXPECT_EQ(nlohmann::json::parse(file_text(dir / "old" / "config.json"))["physics"], "classic");
  fs::remove_all(dir);
}

}  // namespace

namespace {

// A layout file for the export tests: nx x ny x nz voxels of `voxel_m`, the polyjet library's
// first two materials in a checkerboard.
std::filesystem::path checker_layout(const std::filesystem::path& dir, int nx, int ny, int nz, double voxel_m) {
  nlohmann::json doc{{"format", "evovox-layout"}, {"version", 1}, {"size", {nx, ny, nz}}, {"voxel_size_m", voxel_m},
                     {"materials", "polyjet"}};
  std::filesystem::create_directories(dir);
  nlohmann::json layers = nlohmann::json::array();
  for (int z = 0; z < nz; ++z) {
    nlohmann::json rows = nlohmann::json::array();
    for (int y = 0; y < ny; ++y) {
      std::string row;
      for (int x = 0; x < nx; ++x) row += ((x + y + z) % 2 == 0) ? '1' : '3';
      rows.push_back(row);
    }
    layers.push_back(rows);
  }
  doc["layers"] = layers;
  const std::filesystem::path path = dir / "checker.json";
  std::ofstream(path) << doc.dump();
  return path;
}

}  // namespace

TEST(CliExport, SlicesForAPolyJetPrinterWithTheirManifest) {
  const fs::path dir = fresh_dir("evovox_cli_slices");
  const fs::path layout = checker_layout(dir, 4, 3, 2, 1e-3);
  const CliRun r = run("export " + layout.string() + " --format slices --printer polyjet --dpi-x 600 --dpi-y 300 --layer 0.05mm --out " +
                       (dir / "slices").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto manifest = nlohmann::json::parse(file_text(dir / "slices" / "manifest.json"));
  EXPECT_EQ(manifest["slices"], 40);  // 2 mm / 50 um
  EXPECT_EQ(manifest["pixels"], nlohmann::json::parse("[94, 35]"));  // round(4 mm / 42.3 um), round(3 mm / 84.7 um)
  EXPECT_EQ(manifest["printer_voxels"]["TangoBlackPlus"].get<long>() + manifest["printer_voxels"]["VeroWhitePlus"].get<long>(),
            94L * 35L * 40L);
  EXPECT_TRUE(fs::exists(dir / "slices" / "slice_00040.png"));
  EXPECT_FALSE(fs::exists(dir / "slices" / "slice_00041.png"));
  // Exporting again needs --force; bad printer settings name the option and the range.
  const CliRun again = run("export " + layout.string() + " --format slices --out " + (dir / "slices").string());
  EXPECT_EQ(again.exit_code, 2);
  EXPECT_NE(again.output.find("--force"), std::string::npos) << again.output;
  const CliRun layer = run("export " + layout.string() + " --format slices --layer 27parsecs --out " + (dir / "x").string());
  EXPECT_EQ(layer.exit_code, 2);
  EXPECT_NE(layer.output.find("--layer"), std::string::npos) << layer.output;
  const CliRun thick = run("export " + layout.string() + " --format slices --layer 5mm --out " + (dir / "x").string());
  EXPECT_EQ(thick.exit_code, 2);
  EXPECT_NE(thick.output.find("1..1000 um"), std::string::npos) << thick.output;
  std::ofstream(dir / "palette.json") << R"({"resins": {"Nonexistent": {"resin": "x"}}})";
  const CliRun palette = run("export " + layout.string() + " --format slices --palette " + (dir / "palette.json").string() +
                             " --out " + (dir / "x").string());
  EXPECT_EQ(palette.exit_code, 2);
  EXPECT_NE(palette.output.find("palette.json"), std::string::npos) << palette.output;
  EXPECT_FALSE(fs::exists(dir / "x"));  // refused before anything was written
  fs::remove_all(dir);
}

TEST(CliExport, SlicesStreamWithMemoryFarBelowOneSlice) {
  // 200 x 200 x 5 mm at 600 dpi: slices of 4724 x 4724 printer voxels, 67 MB each as RGB, 335 MB
  // for the stack. Written row by row, the program's peak stays near its size at rest.
#if defined(__SANITIZE_ADDRESS__)
  // scripts/sanitize.sh: the shadow memory and the quarantine of freed rows (up to 256 MB) are
  // in the resident size, which then measures AddressSanitizer, not the program.
  GTEST_SKIP() << "resident size is not the program's under AddressSanitizer";
#endif
  const fs::path dir = fresh_dir("evovox_cli_big_slices");
  const fs::path layout = checker_layout(dir, 40, 40, 1, 5e-3);
  long peak_kb = 0;
  const CliRun r = evovox::test::run_cli_measured(
      "export " + layout.string() + " --format slices --layer 1mm --out " + (dir / "slices").string(), &peak_kb);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto manifest = nlohmann::json::parse(file_text(dir / "slices" / "manifest.json"));
  ASSERT_EQ(manifest["pixels"], nlohmann::json::parse("[4724, 4724]"));
  const double one_slice_kb = 4724.0 * 4724.0 * 3.0 / 1024.0;
  EXPECT_LT(static_cast<double>(peak_kb), 0.6 * one_slice_kb) << "peak " << peak_kb << " kB";
  RecordProperty("peak_rss_kb", std::to_string(peak_kb));
  fs::remove_all(dir);
}
