// Test-analysis correlation (tasks/resonance/mode_correlation.h) and calibration from measured
// mode shapes (shape_calibration.h): the model's own shapes pair with their modes whatever their
// scale, phase and order; too few points are said to be unable to tell modes apart; a hammer
// test at several points of a part printed off its nominal materials pairs the peak that
// frequency pairing takes for mode 9 with mode 8, and calibrates both moduli; the shapes reader
// refuses what it cannot read, naming the line and the column.

#include <cmath>
#include <complex>
#include <numbers>
#include <ostream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "evovox/fem/forced_response.h"
#include "evovox/fem/mac.h"
#include "evovox/fem/modal_model.h"
#include "evovox/materials/material_library.h"
#include "evovox/materials/voxel_layout.h"
#include "evovox/resonance/modal_fit.h"
#include "evovox/resonance/mode_correlation.h"
#include "evovox/resonance/shape_calibration.h"
#include "support/errors.h"
#include "support/slender_cantilever.h"

namespace evovox {
namespace {

using resonance::MeasuredShapes;
using resonance::MeasurementPoint;

// The model's modes `modes` (1-based) read at `points`, each scaled by a complex factor: what a
// perfect test would measure (a modal constant is the shape times the force point's value).
MeasuredShapes shapes_of(const fem::Mesh& mesh, const fem::ModalResult& result, const std::vector<MeasurementPoint>& points,
                         const std::vector<int>& modes) {
  MeasuredShapes shapes;
  shapes.origin = "shapes.csv";
  shapes.points = points;
  for (const int mode : modes) {
    resonance::MeasuredMode m;
    m.frequency_hz = result.frequencies_hz[static_cast<std::size_t>(mode - 1)];
    const std::complex<double> factor = std::polar(3.0 + mode, 0.3 * mode);
    for (const MeasurementPoint& p : points) {
      const std::size_t dof = fem::nearest_node(mesh, p.position_m) * 2 + static_cast<std::size_t>(p.direction);
      m.shape.push_back(factor * result.mode_shapes(static_cast<Eigen::Index>(dof), mode - 1));
    }
    shapes.modes.push_back(m);
  }
  return shapes;
}

// Points along the slender cantilever's top edge, along y, and two along x at the free end.
std::vector<MeasurementPoint> cantilever_points(int along_y) {
  std::vector<MeasurementPoint> points;
  for (int k = 1; k <= along_y; ++k) {
    points.push_back({{test::SlenderCantilever::kLength * k / along_y, test::SlenderCantilever::kHeight, 0.0}, 1});
  }
  points.push_back({{test::SlenderCantilever::kLength, 0.0, 0.0}, 0});
  points.push_back({{test::SlenderCantilever::kLength, test::SlenderCantilever::kHeight, 0.0}, 0});
  return points;
}

TEST(ModeCorrelation, ExactShapesPairWithTheirOwnModesWhateverTheirScaleAndPhase) {
  static const test::SlenderCantilever beam;
  ASSERT_TRUE(beam.modes.ok());
  // Every other mode: the test need not show them all, and a measured mode's number is not its
  // model mode's.
  const std::vector<int> shown{2, 3, 5, 8, 9};
  const MeasuredShapes shapes = shapes_of(beam.model.mesh(), beam.modes, cantilever_points(12), shown);
  const resonance::ModeCorrelation c = resonance::correlate_modes(shapes, beam.model.mesh(), beam.modes, {});
  ASSERT_EQ(c.mac.rows(), 5);
  ASSERT_EQ(c.mac.cols(), 12);
  ASSERT_EQ(c.pairs.size(), shown.size());
  EXPECT_TRUE(c.unpaired.empty());
  for (std::size_t i = 0; i < shown.size(); ++i) {
    EXPECT_EQ(c.pairs[i].measured, i);
    EXPECT_EQ(c.pairs[i].model_mode, shown[i]);
    EXPECT_NEAR(c.pairs[i].mac, 1.0, 1e-12);
    EXPECT_EQ(c.pairs[i].model_hz, beam.modes.frequencies_hz[static_cast<std::size_t>(shown[i] - 1)]);
  }
  // Fourteen points tell the twelve modes apart; the auto-MAC is symmetric with a unit diagonal.
  EXPECT_LT(c.model.largest, 0.9);
  for (Eigen::Index r = 0; r < 12; ++r) EXPECT_NEAR(c.model.mac(r, r), 1.0, 1e-12);
  EXPECT_LT((c.model.mac - c.model.mac.transpose()).cwiseAbs().maxCoeff(), 1e-14);
  // The complex MAC of real shapes is the real one.
  Eigen::MatrixXd a = Eigen::MatrixXd::Random(6, 3), b = Eigen::MatrixXd::Random(6, 4);
  EXPECT_LT((fem::complex_modal_assurance_criterion(a.cast<std::complex<double>>(), b.cast<std::complex<double>>()) -
             fem::modal_assurance_criterion(a, b))
                .cwiseAbs()
                .maxCoeff(),
            1e-14);
}

TEST(ModeCorrelation, TooFewPointsCannotTellModesApartAndSaySo) {
  static const test::SlenderCantilever beam;
  // Two points along y at the free end: every bending mode looks alike there.
  const std::vector<MeasurementPoint> points{{{0.240, 0.0, 0.0}, 1}, {{0.240, 0.003, 0.0}, 1}};
  const MeasuredShapes shapes = shapes_of(beam.model.mesh(), beam.modes, points, {1, 2});
  const resonance::ModeCorrelation c = resonance::correlate_modes(shapes, beam.model.mesh(), beam.modes, {});
  EXPECT_GT(c.model.largest, 0.99);
  EXPECT_NE(c.model.most_alike_modes[0], c.model.most_alike_modes[1]);
  // Each measured mode is as like several model modes (the MAC matrix shows it): a pair is
  // made by the largest MAC all the same, and the auto-MAC is what says not to trust it.
  for (Eigen::Index i = 0; i < 2; ++i) EXPECT_GE((c.mac.row(i).array() > 0.99).count(), 2) << c.mac.row(i);
}

TEST(ModeCorrelation, PointsOffThePartOrOutOfItsPlaneAreRefused) {
  static const test::SlenderCantilever beam;
  MeasuredShapes shapes = shapes_of(beam.model.mesh(), beam.modes, cantilever_points(4), {1});
  shapes.points[1].position_m = {0.3, 0.0015, 0.0};
  EXPECT_NE(test::input_error_of([&] { resonance::correlate_modes(shapes, beam.model.mesh(), beam.modes, {}); })
                .find("shapes.csv: the point (0.3, 0.0015, 0) m along y lies 0.06 m from the part's nearest node"),
            std::string::npos);
  shapes.points[1] = {{0.1, 0.0015, 0.0}, 2};
  EXPECT_NE(test::input_error_of([&] { resonance::correlate_modes(shapes, beam.model.mesh(), beam.modes, {}); })
                .find("measured along z, and a 2-D part moves in x and y"),
            std::string::npos);
  resonance::ModeCorrelationOptions options;
  options.min_mac = 1.5;
  EXPECT_NE(test::input_error_of([&] { resonance::correlate_modes(shapes, beam.model.mesh(), beam.modes, options); })
                .find("--min-mac 1.5: allowed a MAC in (0, 1]"),
            std::string::npos);
}

// The auto-MAC of measured (complex) shapes: a shape against itself times any complex factor
// is 1 whatever its size (1e300: no overflow in the squares), two orthogonal shapes 0, and the
// most alike pair is named.
TEST(ModeCorrelation, MeasuredAutoMacSeesShapesNotScales) {
  Eigen::MatrixXcd shapes(4, 3);
  shapes.col(0) << 1.0, 2.0, -1.0, 0.5;
  shapes.col(1) = std::complex<double>(-3e300, 1e300) * shapes.col(0);
  shapes.col(2) << 2.0, -1.0, 0.0, 0.0;  // orthogonal to the first
  const resonance::AutoMac a = resonance::auto_mac(shapes);
  EXPECT_NEAR(a.mac(0, 1), 1.0, 1e-12);
  EXPECT_NEAR(a.mac(0, 2), 0.0, 1e-12);
  EXPECT_NEAR(a.mac(1, 2), 0.0, 1e-12);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(a.mac(i, i), 1.0, 1e-12);
  EXPECT_NEAR(a.largest, 1.0, 1e-12);
  EXPECT_EQ(a.most_alike_modes, (std::array<int, 2>{1, 2}));
}

// Pairing with the model's first twelve modes, the rest as by default.
resonance::ShapeCalibrationOptions twelve_model_modes() {
  resonance::ShapeCalibrationOptions pairing;
  pairing.model_modes = 12;
  return pairing;
}

// The seed's 40x10 beam with stiff skins (rows 0, 1, 8, 9) and paper-two as nominal, printed
// with a soft material 12 % stiffer and a stiff one 7 % softer (examples/ex10_hammer_test.cpp).
class ShapeCalibration : public ::testing::Test {
 protected:
  MaterialLibrary nominal = MaterialLibrary::builtin("paper-two");
  std::vector<Material> as_printed = scaled(nominal.materials());
  MaterialLibrary printed{"as printed", "", as_printed};
  VoxelLayout skins = skins_layout();

  static std::vector<Material> scaled(std::vector<Material> m) {
    m[0].youngs_modulus_pa *= 1.12;  // soft
    m[1].youngs_modulus_pa *= 0.93;  // stiff
    return m;
  }
  static VoxelLayout skins_layout() {
    VoxelLayout layout({40, 10, 1}, 1e-3, MaterialIndex{1});
    for (int x = 0; x < 40; ++x)
      for (int y : {0, 1, 8, 9}) layout.set(x, y, 0, MaterialIndex{2});
    return layout;
  }
};

// The printed skins beam struck at the top corner of the free end along y, its receptance
// measured along y at six points of the top edge, fitted together. The peak of the printed
// mode 8 lies nearest the nominal mode 9 in frequency; by shape it pairs with mode 8, and both
// moduli come back.
TEST_F(ShapeCalibration, PairsByShapeWhereFrequencyPairingFailsAndCalibrates) {
  fem::ModalOptions options;
  options.mode_count = 12;
  fem::ModalModel part(skins, printed, {}, {}, options);
  const fem::ModalResult truth = part.solve(skins);
  ASSERT_TRUE(truth.ok());
  fem::ModalModel model(skins, nominal, {}, {}, options);
  const fem::ModalResult nominal_modes = model.solve(skins);
  ASSERT_TRUE(nominal_modes.ok());
  const double printed_8 = truth.frequencies_hz[7];
  ASSERT_LT(std::abs(nominal_modes.frequencies_hz[8] - printed_8), std::abs(nominal_modes.frequencies_hz[7] - printed_8))
      << "the case this test is about: by frequency, the printed mode 8 is the nominal mode 9";

  const std::size_t force = fem::nearest_node(part.mesh(), {0.040, 0.010, 0.0}) * 2 + 1;
  std::vector<double> grid;
  for (double f = 4.0; f <= 46000.0; f += 4.0) grid.push_back(f);
  std::vector<resonance::MeasuredFrf> frfs;
  MeasuredShapes shapes;
  shapes.origin = "skins-shapes.csv";
  for (int k = 1; k <= 6; ++k) {
    const MeasurementPoint p{{0.040 * k / 6.0, 0.010, 0.0}, 1};
    shapes.points.push_back(p);
    const std::size_t response = fem::nearest_node(part.mesh(), p.position_m) * 2 + 1;
    resonance::MeasuredFrf frf;
    frf.origin = "point-" + std::to_string(k);
    frf.frequency_hz = grid;
    frf.value = fem::receptance(part.mesh(), truth, response, force, grid, {.damping = fem::ModalDamping::uniform(0.02)});
    frfs.push_back(frf);
  }
  const resonance::ModalFitSummary fit = resonance::fit_modes(frfs, {});
  ASSERT_EQ(fit.status, resonance::ModalFitStatus::kConverged) << fit.message;
  for (const resonance::IdentifiedMode& m : fit.modes) {
    resonance::MeasuredMode measured;
    measured.frequency_hz = m.frequency_hz;
    for (const resonance::ModalResidue& a : m.responses) measured.shape.push_back(a.modal_constant);
    shapes.modes.push_back(measured);
  }

  resonance::CalibrationSetup setup;
  setup.layout = skins;
  setup.library = nominal;
  const resonance::ShapeCalibration r = resonance::calibrate_with_shapes(setup, shapes, {}, twelve_model_modes());
  ASSERT_EQ(r.status, resonance::ShapeCalibrationStatus::kCalibrated) << r.message;
  ASSERT_EQ(r.result.status, resonance::CalibrationStatus::kConverged) << r.result.message;
  bool paired_8 = false;
  for (const resonance::ModePair& p : r.nominal.pairs) {
    // Every pair is the printed part's own mode: the fitted frequency within 0.5 % of it.
    EXPECT_NEAR(p.measured_hz / truth.frequencies_hz[static_cast<std::size_t>(p.model_mode - 1)], 1.0, 5e-3)
        << "measured mode " << p.measured + 1 << " paired with mode " << p.model_mode;
    EXPECT_GT(p.mac, 0.9);
    paired_8 = paired_8 || (p.model_mode == 8 && std::abs(p.measured_hz / printed_8 - 1.0) < 5e-3);
  }
  EXPECT_TRUE(paired_8) << "the printed mode 8 paired with the nominal mode 8";
  EXPECT_GE(r.nominal.pairs.size(), 4u);
  for (const auto& p : r.result.parameters) {
    const double exact = as_printed[p.material - 1].youngs_modulus_pa;
    EXPECT_NEAR(p.estimate / exact, 1.0, 0.01) << p.material_name;
  }
}

// A pair the nominal model cannot make is made with the calibrated one: the printed skins beam's
// own shapes at ten points of the top edge; at a strict threshold its mode 8 looks too little
// like the nominal mode 8 (MAC 0.998: the materials changed the shape), so the first fit uses
// the four other modes, the calibrated model then pairs mode 8 too, and the second fit uses all
// five.
class StrictShapeCalibration : public ShapeCalibration {
 protected:
  resonance::ShapeCalibration calibrate_edge(int max_fits) const {
    fem::ModalModel part(skins, printed, {}, {}, fem::ModalOptions{.mode_count = 12});
    const fem::ModalResult truth = part.solve(skins);
    EXPECT_TRUE(truth.ok());
    std::vector<MeasurementPoint> points;
    for (int k = 1; k <= 10; ++k) points.push_back({{0.004 * k, 0.010, 0.0}, 1});
    const MeasuredShapes shapes = shapes_of(part.mesh(), truth, points, {1, 2, 4, 5, 8});
    resonance::CalibrationSetup setup;
    setup.layout = skins;
    setup.library = nominal;
    resonance::ShapeCalibrationOptions pairing = twelve_model_modes();
    pairing.max_fits = max_fits;
    pairing.correlation.min_mac = 0.999;  // the nominal mode 8 has 0.998, the others above 0.9999
    return resonance::calibrate_with_shapes(setup, shapes, {}, pairing);
  }
};

TEST_F(StrictShapeCalibration, PairsAgainWithTheCalibratedModel) {
  const resonance::ShapeCalibration r = calibrate_edge(3);
  ASSERT_EQ(r.status, resonance::ShapeCalibrationStatus::kCalibrated) << r.message;
  ASSERT_EQ(r.nominal.pairs.size(), 4u) << "mode 8 below the threshold with the nominal materials: MAC "
                                        << r.nominal.mac.row(4).maxCoeff();
  EXPECT_EQ(r.nominal.unpaired, std::vector<std::size_t>{4});
  EXPECT_EQ(r.rounds, 2);
  ASSERT_EQ(r.fitted.size(), 5u);
  EXPECT_EQ(r.fitted[4].model_mode, 8);
  EXPECT_GT(r.calibrated.pairs[4].mac, 0.9999);
  for (const auto& p : r.result.parameters) {
    EXPECT_NEAR(p.estimate / as_printed[p.material - 1].youngs_modulus_pa, 1.0, 1e-6) << p.material_name;
  }
}

// With one fit allowed, the same case stops where the calibrated model pairs one mode more than
// was fitted: pairs still moving, the fit of the four nominal pairs kept for the report.
TEST_F(StrictShapeCalibration, SaysThePairsAreStillMovingWhenTheFitsRunOut) {
  const resonance::ShapeCalibration r = calibrate_edge(1);
  ASSERT_EQ(r.status, resonance::ShapeCalibrationStatus::kPairsMoving) << r.message;
  EXPECT_EQ(r.rounds, 1);
  EXPECT_NE(r.message.find("after 1 fit the calibrated model still pairs"), std::string::npos) << r.message;
  EXPECT_EQ(r.fitted.size(), 4u);
  EXPECT_EQ(r.calibrated.pairs.size(), 5u);
  EXPECT_EQ(r.result.status, resonance::CalibrationStatus::kConverged) << r.result.message;
}

TEST_F(StrictShapeCalibration, RefusesAFitCountOutsideItsRange) {
  for (const int fits : {0, 21}) {
    EXPECT_NE(test::input_error_of([&] { calibrate_edge(fits); }).find("--max-fits " + std::to_string(fits) + ": allowed 1 to 20"),
              std::string::npos);
  }
}

// Absolute constants (a calibrated hammer at the free corner, receptances in m/N): the skins
// beam printed with both densities 8 % above nominal as well as its moduli off; its own modes'
// constants phi(point) phi(corner) at ten top-edge points. Frequencies alone cannot fit all four
// parameters (refused, naming --mass); with the reference the constants weigh the part and all
// four come back.
TEST_F(ShapeCalibration, AbsoluteConstantsWeighThePart) {
  std::vector<Material> heavier = as_printed;
  for (Material& m : heavier) m.density_kg_per_m3 *= 1.08;
  const MaterialLibrary heavy{"as printed, heavier", "", heavier};
  fem::ModalModel part(skins, heavy, {}, {}, fem::ModalOptions{.mode_count = 12});
  const fem::ModalResult truth = part.solve(skins);
  ASSERT_TRUE(truth.ok());
  const MeasurementPoint corner{{0.040, 0.010, 0.0}, 1};
  const std::size_t corner_dof = fem::nearest_node(part.mesh(), corner.position_m) * 2 + 1;
  MeasuredShapes shapes;
  shapes.origin = "shapes.csv";
  for (int k = 1; k <= 10; ++k) shapes.points.push_back({{0.004 * k, 0.010, 0.0}, 1});
  for (const int mode : {1, 2, 4, 5, 8}) {
    resonance::MeasuredMode m;
    m.frequency_hz = truth.frequencies_hz[static_cast<std::size_t>(mode - 1)];
    const double at_corner = truth.mode_shapes(static_cast<Eigen::Index>(corner_dof), mode - 1);
    for (const MeasurementPoint& p : shapes.points) {
      const std::size_t dof = fem::nearest_node(part.mesh(), p.position_m) * 2 + 1;
      m.shape.push_back(truth.mode_shapes(static_cast<Eigen::Index>(dof), mode - 1) * at_corner);
    }
    shapes.modes.push_back(m);
  }
  resonance::CalibrationSetup setup;
  setup.layout = skins;
  setup.library = nominal;
  resonance::CalibrationOptions both;
  both.fields = {resonance::MaterialField::kYoungsModulus, resonance::MaterialField::kDensity};
  resonance::ShapeCalibrationOptions pairing = twelve_model_modes();
  EXPECT_NE(test::input_error_of([&] { resonance::calibrate_with_shapes(setup, shapes, both, pairing); }).find("--mass"),
            std::string::npos);
  pairing.reference = corner;
  const resonance::ShapeCalibration r = resonance::calibrate_with_shapes(setup, shapes, both, pairing);
  ASSERT_EQ(r.status, resonance::ShapeCalibrationStatus::kCalibrated) << r.message;
  ASSERT_EQ(r.result.status, resonance::CalibrationStatus::kConverged) << r.result.message;
  ASSERT_EQ(r.result.parameters.size(), 4u);
  for (const auto& p : r.result.parameters) {
    const Material& exact = heavier[p.material - 1];
    const double value = p.field == resonance::MaterialField::kDensity ? exact.density_kg_per_m3 : exact.youngs_modulus_pa;
    EXPECT_NEAR(p.estimate / value, 1.0, 1e-4) << p.material_name << " " << resonance::to_string(p.field);
  }
  ASSERT_EQ(r.result.constant_ratios.size(), r.fitted.size());
  for (const double ratio : r.result.constant_ratios) EXPECT_NEAR(ratio, 1.0, 1e-4);
}

// --- the shapes reader -------------------------------------------------------------------------

constexpr const char* kHeader = "peak,frequency_hz,damping_ratio,response,x_m,y_m,z_m,direction,modal_constant_real_per_kg,"
                                "modal_constant_imag_per_kg\n";

TEST(MeasuredShapes, ReadsModalFitsTable) {
  const std::string text = std::string(kHeader) +
                           "2,900,0.02,1,0.01,0.01,0,y,5,0.5\n"
                           "2,900,0.02,2,0.02,0.01,0,x,-3,0\n"
                           "1,100,0.02,1,0.01,0.01,0,y,1,0\n"
                           "1,100,0.02,2,0.02,0.01,0,x,2,-0.1\n";
  const MeasuredShapes s = resonance::parse_measured_shapes(text, "s.csv");
  ASSERT_EQ(s.points.size(), 2u);
  EXPECT_EQ(s.points[1].direction, 0);
  EXPECT_EQ(s.points[1].position_m[0], 0.02);
  ASSERT_EQ(s.modes.size(), 2u);
  EXPECT_EQ(s.modes[0].frequency_hz, 100.0);  // ascending in frequency
  EXPECT_EQ(s.modes[0].shape[1], std::complex<double>(2.0, -0.1));
  EXPECT_EQ(s.modes[1].shape[0], std::complex<double>(5.0, 0.5));
  // The imaginary part and z are optional.
  const MeasuredShapes real = resonance::parse_measured_shapes(
      "peak,frequency_hz,x_m,y_m,direction,modal_constant_real_per_kg\n1,100,0,0,y,1\n1,100,0.01,0,y,2\n", "r.csv");
  EXPECT_EQ(real.modes[0].shape[1], std::complex<double>(2.0, 0.0));
}

struct BadShapes {
  const char* text;
  const char* message;
};

// A failing case reads by the message it expected, not by two pointers' bytes.
void PrintTo(const BadShapes& c, std::ostream* out) { *out << "expects \"" << c.message << "\""; }

class BadShapesFile : public ::testing::TestWithParam<BadShapes> {};

TEST_P(BadShapesFile, IsRefusedNamingTheProblem) {
  const std::string message = test::input_error_of([&] { resonance::parse_measured_shapes(GetParam().text, "bad.csv"); });
  EXPECT_NE(message.find(GetParam().message), std::string::npos) << message;
  EXPECT_EQ(message.rfind("bad.csv", 0), 0u) << message;
}

INSTANTIATE_TEST_SUITE_P(
    MeasuredShapes, BadShapesFile,
    ::testing::Values(
        BadShapes{"", "empty"}, BadShapes{"peak,frequency_hz,x_m,y_m,direction\n", "no column 'modal_constant_real_per_kg'"},
        BadShapes{"peak,frequency_hz,x_m,y_m,direction,modal_constant_real_per_kg\n", "no rows under the header"},
        BadShapes{"peak,frequency_hz,x_m,y_m,direction,modal_constant_real_per_kg\n1,100,0,0,y,1\n1,100,0.01,0,y\n",
                  "line 3: 5 fields, the header names 6"},
        BadShapes{"peak,frequency_hz,x_m,y_m,direction,modal_constant_real_per_kg\n1.5,100,0,0,y,1\n",
                  "line 2: column 'peak' = '1.5': allowed a whole number"},
        BadShapes{"peak,frequency_hz,x_m,y_m,direction,modal_constant_real_per_kg\n1,-100,0,0,y,1\n",
                  "column 'frequency_hz' = '-100': allowed a frequency above 0 and up to 1e12 Hz"},
        BadShapes{"peak,frequency_hz,x_m,y_m,direction,modal_constant_real_per_kg\n1,100,0,0,w,1\n",
                  "column 'direction' = 'w': allowed x, y or z"},
        BadShapes{"peak,frequency_hz,x_m,y_m,direction,modal_constant_real_per_kg\n1,100,0,0,y,nan\n",
                  "column 'modal_constant_real_per_kg' = 'nan': allowed a finite number"},
        BadShapes{"peak,frequency_hz,x_m,y_m,direction,modal_constant_real_per_kg\n1,100,0,0,y,1\n1,101,0.01,0,y,1\n",
                  "line 3: peak 1 at 101 Hz, and at 100 Hz on line 2 (allowed: one frequency per mode)"},
        BadShapes{"peak,frequency_hz,x_m,y_m,direction,modal_constant_real_per_kg\n1,100,0,0,y,1\n1,100,0,0,y,2\n",
                  "line 3: peak 1 twice at one point and direction"},
        BadShapes{"peak,frequency_hz,x_m,y_m,direction,modal_constant_real_per_kg\n1,100,0,0,y,1\n2,200,0,0,y,1\n",
                  "1 point (allowed: at least 2"},
        BadShapes{"peak,frequency_hz,x_m,y_m,direction,modal_constant_real_per_kg\n1,100,0,0,y,1\n1,100,0.01,0,y,1\n"
                  "2,200,0,0,y,1\n",
                  "peak 2 has no value at (0.01, 0, 0) m along y (allowed: every mode at the same points)"},
        BadShapes{"peak,Peak,frequency_hz\n", "column 'peak' twice"}));

}  // namespace
}  // namespace evovox
