// Chapter 8's interactive evolution without a browser: the person as a batch evaluator, the
// session's iterations (parents, history of every genome, stale or bad answers refused), saving
// sets, ending runs, and resuming exactly from the session directory.

#include <gtest/gtest.h>

#include <atomic>
#include <fstream>

#include <nlohmann/json.hpp>

#include "evovox/cppn/decoder.h"
#include "evovox/cppn/genome_io.h"
#include "evovox/cppn/inputs.h"
#include "evovox/cppn/network.h"
#include "evovox/interactive/preference_evaluator.h"
#include "evovox/interactive/session.h"
#include "evovox/materials/input_error.h"
#include "evovox/materials/material_library.h"
#include "support/errors.h"
#include "support/files.h"

namespace evovox {
namespace {

namespace fs = std::filesystem;

interactive::SessionOptions small() {
  interactive::SessionOptions o;
  o.grid = {6, 6, 6};
  o.seed = 4;
  return o;
}

// One design gathered all the looking time (8.6.2: it reached the limit first).
std::vector<double> dwell_on(std::size_t k, std::size_t designs = 15) {
  std::vector<double> f(designs, 0.0);
  f[k] = 1.5;
  return f;
}

TEST(PreferenceEvaluator, AnswersWithThePersonsFitnessInOrder) {
  interactive::PreferenceEvaluator person;
  person.set_preferences({0.2, 1.5, 0.0});
  const std::vector<VoxelLayout> shown(3, VoxelLayout(GridSize{2, 2, 2}, 0.01));
  const auto e = person.evaluate(shown);
  ASSERT_EQ(e.size(), 3u);
  EXPECT_EQ(e[1].fitness, 1.5);
  EXPECT_TRUE(e[2].valid);
  EXPECT_EQ(person.evaluations(), 3);
  EXPECT_THROW(person.evaluate(shown), std::logic_error) << "each answer is used once";
  EXPECT_NE(test::input_error_of([&] { person.set_preferences({-1.0}); }).find(">= 0"), std::string::npos);
  EXPECT_NE(test::input_error_of([&] { person.set_preferences({std::nan("")}); }).find("finite"), std::string::npos);
}

TEST(Session, TheNextDesignsDescendFromTheOnesLookedAt) {
  const fs::path dir = test::fresh_directory("evovox_session_parents");
  interactive::Session session(dir, small());
  auto state = session.state();
  ASSERT_EQ(state["designs"].size(), 15u);
  EXPECT_EQ(state["designs"][3]["id"], "0-0-3");
  EXPECT_TRUE(state["designs"][3]["parents"].empty());
  EXPECT_EQ(state["designs"][3]["presence"].size(), 216u);
  EXPECT_EQ(state["designs"][3]["materials"].get<std::string>().size(), 216u);
  session.submit(0, dwell_on(6), "dwell");
  state = session.state();
  EXPECT_EQ(state["iteration"], 1);
  EXPECT_EQ(state["designs"][0]["id"], "0-1-0");
  // The champion is kept (NEAT's elitism) and every other design is bred from the designs shown.
  EXPECT_EQ(state["designs"][0]["parents"], (nlohmann::json{"0-0-6"}));
  int from_it = 0;
  for (const auto& d : state["designs"]) {
    ASSERT_FALSE(d["parents"].empty());
    for (const auto& p : d["parents"]) from_it += p == "0-0-6" ? 1 : 0;
    for (const auto& p : d["parents"]) EXPECT_EQ(p.get<std::string>().rfind("0-0-", 0), 0u);
  }
  EXPECT_GE(from_it, 2);
}

TEST(Session, StoresEveryGenomeSoAnyDesignCanBeRecreated) {
  const fs::path dir = test::fresh_directory("evovox_session_history");
  interactive::Session session(dir, small());
  const std::vector<VoxelLayout> shown = session.layouts();
  session.submit(0, dwell_on(2), "dwell");
  session.submit(1, dwell_on(9), "clicks");
  const auto doc = nlohmann::json::parse(test::read_file(dir / "session.json"));
  ASSERT_EQ(doc["history"].size(), 2u);
  EXPECT_EQ(doc["history"][1]["signal"], "clicks");
  EXPECT_EQ(doc["history"][0]["designs"][2]["fitness"], 1.5);
  // Iteration 0's genomes decode to exactly the layouts that were on screen.
  const Eigen::ArrayXXd inputs = cppn::input_table(GridSize{6, 6, 6}, cppn::chapter2_inputs());
  const cppn::DecoderSpec decoder{cppn::DecoderKind::kPresenceArgmax, {1, 2, 3}, std::nullopt};
  for (std::size_t k = 0; k < shown.size(); ++k) {
    const cppn::Genome g = cppn::genome_from_json(doc["history"][0]["designs"][k]["genome"], "history");
    const VoxelLayout again = cppn::decode(decoder, cppn::CompiledNetwork(g).evaluate(inputs), GridSize{6, 6, 6}, 0.004);
    EXPECT_EQ(again.materials(), shown[k].materials()) << k;
  }
}

TEST(Session, RefusesStaleOrMalformedAnswers) {
  const fs::path dir = test::fresh_directory("evovox_session_refuses");
  interactive::Session session(dir, small());
  EXPECT_NE(test::input_error_of([&] { session.submit(3, dwell_on(0), "dwell"); }).find("not the one on screen"),
            std::string::npos);
  EXPECT_NE(test::input_error_of([&] { session.submit(0, {1.0, 2.0}, "dwell"); }).find("must hold 15 values"),
            std::string::npos);
  EXPECT_NE(test::input_error_of([&] { session.submit(0, dwell_on(0), "telepathy"); }).find("allowed: dwell"),
            std::string::npos);
  std::vector<double> negative(15, 0.0);
  negative[4] = -2.0;
  EXPECT_NE(test::input_error_of([&] { session.submit(0, negative, "dwell"); }).find(">= 0"), std::string::npos);
  EXPECT_EQ(session.iteration(), 0) << "nothing changed";
  interactive::SessionOptions bad = small();
  bad.designs = 1;
  EXPECT_NE(test::input_error_of([&] { interactive::Session s(test::fresh_directory("evovox_session_bad"), bad); })
                .find("designs = 1"),
            std::string::npos);
}

TEST(Session, SavesSetsEndsRunsAndResumesExactly) {
  const fs::path dir = test::fresh_directory("evovox_session_resume");
  nlohmann::json before;
  {
    interactive::Session session(dir, small());
    session.submit(0, dwell_on(1), "dwell");
    EXPECT_EQ(session.save_set(1, std::string("\x89PNG\r\n\x1a\nfake", 12)), "run-0-iteration-1.json");
    EXPECT_TRUE(fs::exists(dir / "saved" / "run-0-iteration-1.png"));
    const auto saved = nlohmann::json::parse(test::read_file(dir / "saved" / "run-0-iteration-1.json"));
    EXPECT_EQ(saved["designs"].size(), 15u);
    EXPECT_TRUE(saved["designs"][0].contains("genome"));
    EXPECT_EQ(saved["designs"][0]["layout"]["materials"], "shapes");
    session.submit(1, dwell_on(3), "dwell");
    before = session.state();
  }
  // A server restart: the same directory, other options asked for; the recorded ones win.
  interactive::SessionOptions other = small();
  other.seed = 99;
  interactive::Session resumed(dir, other);
  EXPECT_TRUE(resumed.state() == before) << "a resumed session shows what was on screen";
  EXPECT_EQ(resumed.options().seed, 4u);
  // Both continue the same way.
  interactive::Session twin(dir, other);
  resumed.submit(2, dwell_on(5), "dwell");
  twin.submit(2, dwell_on(5), "dwell");
  EXPECT_TRUE(resumed.state() == twin.state());
  // Q: the run's last set is saved and a new run starts from new random designs.
  EXPECT_EQ(resumed.quit(3, ""), "run-0-iteration-3.json");
  EXPECT_EQ(resumed.run(), 1);
  EXPECT_EQ(resumed.iteration(), 0);
  EXPECT_EQ(resumed.state()["designs"][0]["id"], "1-0-0");
  const auto doc = nlohmann::json::parse(test::read_file(dir / "session.json"));
  EXPECT_EQ(doc["history"].back()["ended"], true);
  EXPECT_TRUE(interactive::Session(dir, small()).state() == resumed.state());
  // A damaged session file is refused naming it.
  std::ofstream(dir / "session.json") << R"({"format": "evovox-session", "options": 3})";
  EXPECT_NE(test::input_error_of([&] { interactive::Session s(dir, small()); }).find("session.json"), std::string::npos);
  // A wrongly typed field is named by its pointer, not by the JSON library's raw text.
  auto typed = doc;
  typed["run"] = nlohmann::json::object();
  std::ofstream(dir / "session.json") << typed.dump();
  const std::string typed_error = test::input_error_of([&] { interactive::Session s(dir, small()); });
  EXPECT_NE(typed_error.find("damaged session: field '/run': type must be number"), std::string::npos) << typed_error;
  EXPECT_EQ(typed_error.find("json.exception"), std::string::npos) << typed_error;
}

TEST(Session, BranchesFromAnyDesignShownAndTracesLineage) {
  const fs::path dir = test::fresh_directory("evovox_session_branch");
  interactive::Session session(dir, small());
  session.submit(0, dwell_on(6), "dwell");   // 0-1-0 is 0-0-6 kept
  session.submit(1, dwell_on(0), "dwell");   // 0-2-0 is 0-1-0 kept
  const auto ancestors = session.lineage("0-2-0");
  ASSERT_GE(ancestors.size(), 2u);
  EXPECT_EQ(ancestors[0]["id"], "0-1-0");
  EXPECT_EQ(ancestors[0]["fitness"], 1.5);
  EXPECT_EQ(ancestors[1]["id"], "0-0-6");
  EXPECT_TRUE(session.lineage("0-0-3").empty()) << "a first design";
  // A design of an earlier iteration, as a layout file `evovox export` reads.
  const auto old = session.design("0-0-6");
  EXPECT_EQ(old["iteration"], 0);
  EXPECT_EQ(old["fitness"], 1.5);
  const VoxelLayout layout = VoxelLayout::from_json_text(old["layout"].dump(), "design");
  EXPECT_EQ(layout.size(), (GridSize{6, 6, 6}));
  ASSERT_TRUE(layout.library());
  EXPECT_EQ(layout.library()->name(), "shapes");
  // Branching from it: a new run whose first design is that genome and the rest its mutants.
  session.branch("0-0-6");
  EXPECT_EQ(session.run(), 1);
  EXPECT_EQ(session.iteration(), 0);
  const auto state = session.state();
  EXPECT_EQ(state["designs"][0]["parents"], (nlohmann::json{"0-0-6"}));
  EXPECT_EQ(session.layouts()[0].materials(), layout.materials());
  int differ = 0;
  for (const VoxelLayout& l : session.layouts()) differ += l.materials() != layout.materials() ? 1 : 0;
  EXPECT_GT(differ, 0) << "the others are mutants";
  EXPECT_EQ(session.lineage("1-0-3")[0]["id"], "0-0-6");
  session.submit(0, dwell_on(3), "dwell");  // the branched run evolves
  EXPECT_NE(test::input_error_of([&] { session.branch("7-7-7"); }).find("no design '7-7-7'"), std::string::npos);
  EXPECT_NE(test::input_error_of([&] { session.design("0-9-0"); }).find("no design"), std::string::npos);
  EXPECT_TRUE(interactive::Session(dir, small()).state() == session.state()) << "resumed after a branch";
}

TEST(Session, RobotsAreChapterTwosAndEachSetIsDescribedOnce) {
  interactive::SessionOptions o = small();
  o.kind = "robots";
  o.grid = {4, 4, 4};
  interactive::Session session(test::fresh_directory("evovox_session_robots"), o);
  std::atomic<int> calls{0};
  session.set_describer([&](const VoxelLayout& layout) {
    ++calls;
    return nlohmann::json{{"voxels", layout.occupied_count()}};
  });
  auto state = session.state();
  EXPECT_EQ(state["kind"], "robots");
  EXPECT_EQ(calls.load(), 15);
  EXPECT_EQ(state["designs"][4]["look"]["voxels"], state["designs"][4]["voxels"]);
  session.state();
  EXPECT_EQ(calls.load(), 15) << "the set on screen is described once";
  session.submit(0, dwell_on(4), "dwell");
  session.state();
  EXPECT_EQ(calls.load(), 30);
  const std::vector<VoxelLayout> robots = session.layouts();
  EXPECT_EQ(robots[0].library()->name(), "soft-robot");
  EXPECT_LE(robots[0].max_material_index(), 4);
  // A describer that fails leaves the design shown without its look.
  session.set_describer([](const VoxelLayout&) -> nlohmann::json { throw InputError("too many steps"); });
  session.submit(1, dwell_on(0), "dwell");
  EXPECT_NE(session.state()["designs"][0]["look"]["status"].get<std::string>().find("too many steps"), std::string::npos);
  interactive::SessionOptions bad = small();
  bad.kind = "bridges";
  EXPECT_NE(test::input_error_of([&] { interactive::Session s(test::fresh_directory("evovox_session_kind"), bad); })
                .find("allowed: shapes, robots, beams"),
            std::string::npos);
}

// Beams (chapter 7's phenotype): the whole grid filled, soft or stiff as `evovox tune`'s CPPNs
// place them (chapter 7's inputs, one output thresholded at 0), and a 2-D grid allowed.
TEST(Session, BeamsFillTheirGridWithChapterSevensTwoMaterials) {
  interactive::SessionOptions o = small();
  o.kind = "beams";
  o.grid = {40, 10, 1};
  o.voxel_size_m = 0.001;
  const fs::path dir = test::fresh_directory("evovox_session_beams");
  interactive::Session session(dir, o);
  const nlohmann::json state = session.state();
  EXPECT_EQ(state["kind"], "beams");
  const std::vector<VoxelLayout> beams = session.layouts();
  ASSERT_EQ(beams.size(), 15u);
  const Eigen::ArrayXXd inputs = cppn::input_table(o.grid, cppn::chapter7_inputs());
  bool both = false;
  for (std::size_t k = 0; k < beams.size(); ++k) {
    EXPECT_EQ(beams[k].library()->name(), "paper-two");
    EXPECT_EQ(beams[k].occupied_count(), 400u) << "a beam fills its grid";
    EXPECT_EQ(state["designs"][k]["materials"].get<std::string>().find('0'), std::string::npos);
    // Each voxel is stiff (2) exactly where the genome's output is > 0.
    const cppn::Genome genome = cppn::genome_from_json(session.design("0-0-" + std::to_string(k))["genome"], "test");
    const Eigen::ArrayXXd out = cppn::CompiledNetwork(genome).evaluate(inputs);
    int stiff = 0;
    for (Eigen::Index v = 0; v < out.rows(); ++v) {
      const MaterialIndex expected = out(v, 0) > 0.0 ? 2 : 1;
      ASSERT_EQ(beams[k].materials()[static_cast<std::size_t>(v)], expected) << "design " << k << " voxel " << v;
      stiff += expected == 2;
    }
    both = both || (stiff > 0 && stiff < 400);
  }
  EXPECT_TRUE(both) << "some first beam mixes the two materials";
  session.submit(0, dwell_on(7), "dwell");
  EXPECT_EQ(session.design_layout("0-0-7").materials(), beams[7].materials()) << "any design shown can be recreated";
  EXPECT_EQ(session.design_layout("0-1-0").library()->name(), "paper-two");
  EXPECT_NE(test::input_error_of([&] { session.design_layout("3-0-0"); }).find("no design '3-0-0'"), std::string::npos);
  // The grid rules of a beam: x and y 2..64, z 1..32; shapes keep 2..32 on every side.
  interactive::SessionOptions wide = o;
  wide.grid = {65, 10, 1};
  EXPECT_NE(test::input_error_of([&] { interactive::Session s(test::fresh_directory("evovox_session_wide"), wide); })
                .find("x and y in 2..64"),
            std::string::npos);
  interactive::SessionOptions flat = small();
  flat.grid = {8, 8, 1};
  EXPECT_NE(test::input_error_of([&] { interactive::Session s(test::fresh_directory("evovox_session_flat"), flat); })
                .find("2..32"),
            std::string::npos);
}

}  // namespace
}  // namespace evovox
