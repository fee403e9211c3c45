// `evovox serve`'s request handling without a browser: which runs it finds, which files it hands
// out, and that malformed, traversing or unknown requests get a 4xx with a reason and never
// reach a file outside the web root and the runs' listed files. One test goes over a real socket.

#include <gtest/gtest.h>

#include <fstream>
#include <thread>

#include <unistd.h>

#include <httplib.h>
#include <nlohmann/json.hpp>

#include "evovox/materials/input_error.h"
#include "evovox/materials/material_library.h"
#include "evovox/materials/voxel_layout.h"
#include "evovox/core/objective_comparison.h"
#include "evovox/core/quantity.h"
#include "evovox/serve/run_server.h"
#include "support/errors.h"
#include "support/files.h"

namespace evovox {
namespace {

namespace fs = std::filesystem;

void write(const fs::path& path, const std::string& text) {
  fs::create_directories(path.parent_path());
  std::ofstream(path) << text;
}

// A web root, a tuning run, a directory of two robot runs and a secret beside them.
struct Site {
  fs::path root, web, tune, robots;
  explicit Site(const std::string& name) {
    root = test::fresh_directory(name);
    web = root / "web";
    write(web / "index.html", "<html>viewer</html>");
    write(web / "three" / "three.module.js", "export const REVISION = 'test';");
    write(root / "secret.txt", "do not serve");
    tune = root / "tune";
    write(tune / "config.json", R"({"task": "resonance", "materials": "paper-two"})");
    write(tune / "generations.csv", "generation,best_fitness\n0,1\n1,2\n2,3\n");
    write(tune / "checkpoint.json", "{}");
    VoxelLayout layout(GridSize{4, 2, 1}, 0.001, MaterialIndex{2});
    layout.set_library(std::make_shared<const MaterialLibrary>(MaterialLibrary::builtin("paper-two")));
    layout.save_file(tune / "best_layout.json");
    robots = root / "robots";
    for (const char* seed : {"seed-2", "seed-1"}) {
      write(robots / seed / "config.json", R"({"task": "locomotion", "materials": "soft-robot"})");
      write(robots / seed / "generations.csv", "generation,best_fitness\n0,1\n");
      write(robots / seed / "summary.json", "{}");
    }
    fs::create_directories(robots / "not-a-run");
  }
  // A site named per process would otherwise pile up in the temporary directory run after run.
  ~Site() {
    std::error_code ignored;
    fs::remove_all(root, ignored);
  }
  Site(const Site&) = delete;
  Site& operator=(const Site&) = delete;
  serve::RunServer server() const {
    serve::ServeOptions o;
    o.web_root = web;
    o.run_dirs = {tune, robots};
    return serve::RunServer(o);
  }
};

TEST(Serve, FindsRunsAndDirectoriesOfRuns) {
  const Site site("evovox_serve_discover");
  const auto runs = serve::discover_runs({site.tune, site.robots});
  ASSERT_EQ(runs.size(), 3u);
  EXPECT_EQ(runs[0].name, "tune");
  EXPECT_EQ(runs[0].kind, "tune");
  EXPECT_EQ(runs[1].name, "robots/seed-1");  // in name order
  EXPECT_EQ(runs[2].name, "robots/seed-2");
  EXPECT_EQ(runs[2].kind, "robot");
  EXPECT_EQ(runs[2].id, "2");
  EXPECT_NE(test::input_error_of([&] { serve::discover_runs({site.robots / "not-a-run"}); }).find("neither a run directory"),
            std::string::npos);
  EXPECT_NE(test::input_error_of([&] { serve::discover_runs({site.root / "missing"}); }).find("is not a directory"),
            std::string::npos);
  // One run twice, by its own name or inside its directory of runs, would count twice.
  EXPECT_NE(test::input_error_of([&] { serve::discover_runs({site.tune, site.tune}); }).find("is given twice (as 'tune' and 'tune')"),
            std::string::npos);
  EXPECT_NE(test::input_error_of([&] { serve::discover_runs({site.robots, site.robots / "seed-1"}); })
                .find("is given twice (as 'robots/seed-1' and 'seed-1')"),
            std::string::npos);
  serve::ServeOptions no_web;
  no_web.web_root = site.root / "nowhere";
  no_web.run_dirs = {site.tune};
  EXPECT_NE(test::input_error_of([&] { serve::RunServer s(no_web); }).find("no index.html"), std::string::npos);
  serve::ServeOptions bad_port = no_web;
  bad_port.port = 70000;
  EXPECT_NE(test::input_error_of([&] { serve::RunServer s(bad_port); }).find("0..65535"), std::string::npos);
}

TEST(Serve, ListsRunsAndHandsOutTheirFiles) {
  const Site site("evovox_serve_files");
  const serve::RunServer server = site.server();
  const serve::HttpReply index = server.get("/");
  EXPECT_EQ(index.status, 200);
  EXPECT_EQ(index.body, "<html>viewer</html>");
  EXPECT_EQ(index.content_type.rfind("text/html", 0), 0u);
  const serve::HttpReply three = server.get("/static/three/three.module.js");
  EXPECT_EQ(three.status, 200);
  EXPECT_EQ(three.content_type, "application/javascript; charset=utf-8");

  const auto runs = nlohmann::json::parse(server.get("/api/runs").body);
  ASSERT_EQ(runs.size(), 3u);
  EXPECT_EQ(runs[0]["generations"], 3);
  EXPECT_EQ(runs[0]["finished"], false);  // no summary.json yet: the viewer polls it
  EXPECT_EQ(runs[1]["finished"], true);
  EXPECT_EQ(runs[0]["files"], (nlohmann::json{"config.json", "generations.csv", "best_layout.json"}));

  EXPECT_EQ(server.get("/api/runs/0/files/generations.csv").body, "generation,best_fitness\n0,1\n1,2\n2,3\n");
  const auto library = nlohmann::json::parse(server.get("/api/runs/0/materials").body);
  EXPECT_EQ(library["name"], "paper-two");
  EXPECT_EQ(nlohmann::json::parse(server.get("/api/runs/1/materials").body)["name"], "soft-robot");  // from config.json
  // A library file named by a run's settings lies outside the run: not read.
  write(site.robots / "seed-1" / "config.json", R"({"task": "locomotion", "materials": "/etc/passwd"})");
  const serve::HttpReply outside = server.get("/api/runs/1/materials");
  EXPECT_EQ(outside.status, 404);
  EXPECT_EQ(outside.body.find("root:"), std::string::npos);
}

struct Refused {
  std::string path;
  int status;
  std::string reason;
};

class ServeRefuses : public ::testing::TestWithParam<Refused> {};

TEST_P(ServeRefuses, WithAReasonAndNoFileOutsideTheSite) {
  // Each case may run in its own process beside the others (ctest -j): a directory of its own.
  const Site site("evovox_serve_refuses_" + std::to_string(::getpid()));
  const serve::RunServer server = site.server();
  const serve::HttpReply reply = server.get(GetParam().path);
  EXPECT_EQ(reply.status, GetParam().status) << GetParam().path << ": " << reply.body;
  EXPECT_EQ(reply.content_type, "application/json; charset=utf-8");
  const auto error = nlohmann::json::parse(reply.body);
  EXPECT_NE(error.at("error").get<std::string>().find(GetParam().reason), std::string::npos) << reply.body;
  EXPECT_EQ(reply.body.find("do not serve"), std::string::npos);
  EXPECT_EQ(reply.body.find("root:"), std::string::npos);
}

INSTANTIATE_TEST_SUITE_P(
    Requests, ServeRefuses,
    ::testing::Values(Refused{"/static/../secret.txt", 400, "malformed file name"},
                      Refused{"/static/three/../../secret.txt", 400, "malformed file name"},
                      Refused{"/static/../../../../etc/passwd", 400, "malformed file name"},
                      Refused{"/static//etc/passwd", 400, "malformed file name"},
                      Refused{"/static/./index.html", 400, "malformed file name"},
                      Refused{"/static/a\\b", 400, "malformed file name"},
                      Refused{"/static/", 400, "malformed file name"},
                      Refused{"/static/missing.js", 404, "no such file"},
                      Refused{"relative", 400, "malformed path"},
                      Refused{"", 400, "malformed path"},
                      Refused{std::string("/static/x\0y", 11), 400, "malformed path"},
                      Refused{"/api/runs/7/files/config.json", 404, "no run 7"},
                      Refused{"/api/runs/0/files/checkpoint.json", 404, "not a run file"},
                      Refused{"/api/runs/0/files/../../secret.txt", 404, "no such route"},
                      Refused{"/api/runs/0/files/summary.json", 404, "no summary.json yet"},
                      Refused{"/api/runs/x/files/config.json", 404, "no such route"},
                      Refused{"/api/runs/0/delete", 404, "no such route"},
                      Refused{"/etc/passwd", 404, "no such page"}));

TEST(Serve, ComparesTheDirectoriesAsEvovoxStatsDoes) {
  const Site site("evovox_serve_stats");
  const std::vector<double> a = {3.0, 5.0, 4.0}, b = {1.0, 2.0};
  // Two named objectives, as a run's summary.json records them: one maximised (the fitness's
  // measure), one toward zero (compared by magnitude, so b's -9 is worse than a's 0.5).
  const nlohmann::json objectives = nlohmann::json::parse(R"([
      {"name": "displacement_voxels", "label": "displacement", "unit": "voxel lengths", "goal": "maximize"},
      {"name": "error_mode_1", "label": "error", "unit": "1", "goal": "toward_zero", "series": "mode", "series_index": 1}])");
  const auto summary = [&](double fitness, double error) {
    return nlohmann::json{{"best_fitness", fitness}, {"objectives", objectives}, {"best_displacement_voxels", fitness},
                          {"best_error_mode_1", error}}
        .dump();
  };
  const std::vector<double> error_a = {0.5, -0.25, 0.75}, error_b = {-9.0, 2.0};
  for (std::size_t k = 0; k < a.size(); ++k) {
    write(site.root / "a" / ("seed-" + std::to_string(k)) / "config.json", R"({"task": "locomotion"})");
    write(site.root / "a" / ("seed-" + std::to_string(k)) / "summary.json", summary(a[k], error_a[k]));
  }
  for (std::size_t k = 0; k < b.size(); ++k) {
    write(site.root / "b" / ("seed-" + std::to_string(k)) / "config.json", R"({"task": "locomotion"})");
    write(site.root / "b" / ("seed-" + std::to_string(k)) / "summary.json", summary(b[k], error_b[k]));
  }
  write(site.root / "b" / "seed-9" / "config.json", R"({"task": "locomotion"})");  // still running: not counted
  serve::ServeOptions o;
  o.web_root = site.web;
  o.run_dirs = {site.root / "a", site.root / "b"};
  const serve::RunServer server(o);
  const auto stats = nlohmann::json::parse(server.get("/api/stats").body);
  ASSERT_EQ(stats["groups"].size(), 2u);
  EXPECT_EQ(stats["groups"][0]["runs"], 3);
  EXPECT_EQ(stats["groups"][1]["runs"], 2);
  EXPECT_EQ(stats["groups"][0]["median"], 4.0);
  EXPECT_EQ(stats["groups"][1]["median"], 1.5);
  ASSERT_EQ(stats["comparisons"].size(), 1u);
  // Exact U test, no ties: every a above every b, P = 1 / C(5, 2) = 0.1 one-sided.
  EXPECT_NEAR(stats["comparisons"][0]["p_a_greater"].get<double>(), 0.1, 1e-12);
  EXPECT_NEAR(stats["comparisons"][0]["p_two_sided"].get<double>(), 0.2, 1e-12);
  // Objective by objective, as `evovox stats a b`: a better on both (larger displacement, smaller
  // |error|), every a beyond every b, so again the exact P = 0.1 one-sided.
  const auto& rows = stats["comparisons"][0]["objectives"];
  ASSERT_EQ(rows.size(), 2u) << stats.dump();
  EXPECT_EQ(rows[0]["name"], "displacement_voxels");
  EXPECT_EQ(rows[0]["goal"], "maximize");
  EXPECT_EQ(rows[0]["median_a"], 4.0);
  EXPECT_EQ(rows[1]["series"], "mode");
  EXPECT_EQ(rows[1]["median_a"], 0.5) << "magnitudes of an error";
  EXPECT_EQ(rows[1]["median_b"], 5.5);
  for (const auto& row : rows) {
    EXPECT_NEAR(row["p_a_better"].get<double>(), 0.1, 1e-12) << row.dump();
    EXPECT_NEAR(row["p_two_sided"].get<double>(), 0.2, 1e-12) << row.dump();
  }
  // The same rows the library gives `evovox stats` (its bootstrap seeds included).
  const auto library = core::compare_objectives(objectives.get<std::vector<core::Quantity>>(),
                                                {{3.0, 0.5}, {5.0, -0.25}, {4.0, 0.75}}, {{1.0, -9.0}, {2.0, 2.0}});
  EXPECT_EQ(rows[1]["ci_b"][0], library[1].ci_b.low);
  EXPECT_EQ(rows[1]["ci_b"][1], library[1].ci_b.high);
  EXPECT_EQ(stats["groups"][1]["objectives"][1]["median"], 5.5);
}

TEST(Serve, DrivesAnInteractiveSessionAndRefusesBadAnswers) {
  const Site site("evovox_serve_session");
  write(site.web / "interactive.html", "<html>grid</html>");
  serve::ServeOptions o;
  o.web_root = site.web;
  o.session_dir = site.root / "session";
  o.session.grid = {5, 5, 5};
  serve::RunServer server(o);  // no run directories: a session alone
  EXPECT_EQ(server.get("/interactive").body, "<html>grid</html>");
  auto state = nlohmann::json::parse(server.get("/api/session").body);
  ASSERT_EQ(state["designs"].size(), 15u);
  const auto answer = [&](const std::string& path, const std::map<std::string, std::string>& params, const std::string& body) {
    return server.post(path, params, body);
  };
  std::vector<double> fitness(15, 0.0);
  fitness[2] = 1.5;
  const std::string good = nlohmann::json{{"iteration", 0}, {"fitness", fitness}, {"signal", "dwell"}}.dump();
  EXPECT_EQ(answer("/api/session/fitness", {}, "{not json").status, 400);
  EXPECT_EQ(answer("/api/session/fitness", {}, R"({"fitness": [1]})").status, 400);
  EXPECT_EQ(answer("/api/session/fitness", {}, R"({"iteration": 0, "fitness": ["a"]})").status, 400);
  EXPECT_EQ(answer("/api/session/fitness", {}, R"({"iteration": 4294967296, "fitness": []})").status, 400) << "no wrap to 0";
  EXPECT_EQ(answer("/api/session/fitness", {}, R"({"iteration": "0", "fitness": []})").status, 400);
  const serve::HttpReply short_list = answer("/api/session/fitness", {}, R"({"iteration": 0, "fitness": [1, 2]})");
  EXPECT_EQ(short_list.status, 400);
  EXPECT_NE(short_list.body.find("must hold 15 values"), std::string::npos) << short_list.body;
  EXPECT_EQ(answer("/api/session/fitness", {}, nlohmann::json{{"iteration", 4}, {"fitness", fitness}}.dump()).status, 409);
  const serve::HttpReply next = answer("/api/session/fitness", {}, good);
  ASSERT_EQ(next.status, 200) << next.body;
  state = nlohmann::json::parse(next.body);
  EXPECT_EQ(state["iteration"], 1);
  EXPECT_EQ(state["designs"][0]["parents"], (nlohmann::json{"0-0-2"}));
  EXPECT_EQ(answer("/api/session/fitness", {}, good).status, 409) << "the same answer twice is stale";
  EXPECT_EQ(answer("/api/session/save", {}, "").status, 400) << "no iteration";
  EXPECT_EQ(answer("/api/session/save", {{"iteration", "1"}}, "GIF89a").status, 400) << "not a PNG";
  const serve::HttpReply saved = answer("/api/session/save", {{"iteration", "1"}}, "");
  ASSERT_EQ(saved.status, 200) << saved.body;
  EXPECT_EQ(nlohmann::json::parse(saved.body)["written"], "run-0-iteration-1.json");
  EXPECT_TRUE(fs::exists(site.root / "session" / "saved" / "run-0-iteration-1.json"));
  const serve::HttpReply quit = answer("/api/session/quit", {{"iteration", "1"}}, "");
  ASSERT_EQ(quit.status, 200) << quit.body;
  EXPECT_EQ(nlohmann::json::parse(quit.body)["run"], 1);
  EXPECT_EQ(server.get("/api/session/design/0-0-2").status, 200);
  EXPECT_EQ(server.get("/api/session/design/9-9-9").status, 404);
  EXPECT_EQ(server.get("/api/session/design/../x").status, 404);
  EXPECT_EQ(nlohmann::json::parse(server.get("/api/session/lineage/0-1-0").body)[0]["id"], "0-0-2");
  EXPECT_EQ(answer("/api/session/branch", {}, "").status, 400) << "no id";
  EXPECT_EQ(answer("/api/session/branch", {{"id", "5-5-5"}}, "").status, 400);
  const serve::HttpReply branched = answer("/api/session/branch", {{"id", "0-0-2"}}, "");
  ASSERT_EQ(branched.status, 200) << branched.body;
  EXPECT_EQ(nlohmann::json::parse(branched.body)["run"], 2);
  EXPECT_EQ(answer("/api/session/undo", {}, "").status, 404);
  EXPECT_EQ(answer("/api/runs", {}, "").status, 405);
  // A design's closer look and files: the layout always; 3MF, STL and VXA only through an
  // exporter (the command wires geometry's), with the material checked first.
  const serve::HttpReply detail = server.get("/api/session/detail/0-0-2");
  ASSERT_EQ(detail.status, 200) << detail.body;
  const auto files = nlohmann::json::parse(detail.body)["files"];
  ASSERT_EQ(files.size(), 1u) << "no exporter: the layout alone";
  EXPECT_EQ(files[0]["url"], "/api/session/export/0-0-2?format=json");
  const serve::HttpReply layout_file = server.get("/api/session/export/0-0-2", {{"format", "json"}});
  ASSERT_EQ(layout_file.status, 200) << layout_file.body;
  EXPECT_EQ(layout_file.download_name, "design-0-0-2.json");
  EXPECT_EQ(nlohmann::json::parse(layout_file.body)["format"], "evovox-layout");
  EXPECT_EQ(server.get("/api/session/detail/7-7-7").status, 404);
  EXPECT_EQ(server.get("/api/session/export/7-7-7", {{"format", "json"}}).status, 404);
  EXPECT_EQ(server.get("/api/session/export/0-0-2").status, 400) << "no format";
  EXPECT_EQ(server.get("/api/session/export/0-0-2", {{"format", "obj"}}).status, 400);
  EXPECT_EQ(server.get("/api/session/export/0-0-2", {{"format", "3mf"}}).status, 404) << "no exporter";
  // A server with an exporter: every format reaches it with the checked material; the download
  // is named after the design.
  serve::ServeOptions with = o;
  std::vector<std::pair<std::string, int>> asked;
  with.exporter = [&](const VoxelLayout& layout, const std::string& format, int material) {
    asked.emplace_back(format, material);
    return serve::DesignFile{format, "model/" + format, std::to_string(layout.occupied_count())};
  };
  with.detail_describers["shapes"] = [](const VoxelLayout& layout) { return nlohmann::json{{"n", layout.occupied_count()}}; };
  serve::RunServer exporting(with);  // resumes the same session
  const auto described = nlohmann::json::parse(exporting.get("/api/session/detail/0-0-2").body);
  EXPECT_EQ(described["look"]["n"], described["voxels"]);
  EXPECT_GE(described["files"].size(), 4u) << described.dump();  // json, 3mf, >= 1 stl, vxa
  for (const auto& f : described["files"]) {
    if (f["label"].get<std::string>().rfind("STL: ", 0) == 0) {
      EXPECT_NE(f["url"].get<std::string>().find("format=stl&material="), std::string::npos);
    }
  }
  const serve::HttpReply three_mf = exporting.get("/api/session/export/0-0-2", {{"format", "3mf"}});
  ASSERT_EQ(three_mf.status, 200) << three_mf.body;
  EXPECT_EQ(three_mf.download_name, "design-0-0-2.3mf");
  EXPECT_EQ(three_mf.content_type, "model/3mf");
  EXPECT_EQ(three_mf.body, described["voxels"].dump());
  EXPECT_EQ(exporting.get("/api/session/export/0-0-2", {{"format", "stl"}}).status, 400) << "no material";
  EXPECT_EQ(exporting.get("/api/session/export/0-0-2", {{"format", "stl"}, {"material", "0"}}).status, 400);
  EXPECT_EQ(exporting.get("/api/session/export/0-0-2", {{"format", "stl"}, {"material", "4"}}).status, 400) << "shapes has 3";
  EXPECT_EQ(exporting.get("/api/session/export/0-0-2", {{"format", "stl"}, {"material", "1x"}}).status, 400);
  const serve::HttpReply stl = exporting.get("/api/session/export/0-0-2", {{"format", "stl"}, {"material", "3"}});
  ASSERT_EQ(stl.status, 200) << stl.body;
  EXPECT_EQ(stl.download_name, "design-0-0-2-3.stl");
  EXPECT_EQ(asked, (std::vector<std::pair<std::string, int>>{{"3mf", 0}, {"stl", 3}}));
  // A server without a session says so.
  const serve::RunServer plain = site.server();
  EXPECT_EQ(plain.get("/interactive").status, 404);
  EXPECT_EQ(plain.get("/api/session").status, 404);
}

TEST(Serve, AnswersOverHttpAndRefusesWrites) {
  const Site site("evovox_serve_http");
  serve::RunServer server = site.server();
  const int port = server.bind();
  ASSERT_GT(port, 0);
  std::thread serving([&] { server.listen(); });
  httplib::Client client("127.0.0.1", port);
  const auto runs = client.Get("/api/runs");
  ASSERT_TRUE(runs);
  EXPECT_EQ(runs->status, 200);
  EXPECT_EQ(nlohmann::json::parse(runs->body).size(), 3u);
  // Percent-encoded dots are decoded before the check, so they are refused the same way.
  const auto encoded = client.Get("/static/%2e%2e/secret.txt");
  ASSERT_TRUE(encoded);
  EXPECT_EQ(encoded->status, 400);
  // Scripts and run files are sent as they are: brotli at cpp-httplib's quality costs seconds a megabyte.
  const auto script = client.Get("/static/three/three.module.js", {{"Accept-Encoding", "br, gzip"}});
  ASSERT_TRUE(script);
  EXPECT_EQ(script->status, 200);
  EXPECT_FALSE(script->has_header("Content-Encoding")) << script->get_header_value("Content-Encoding");
  const auto csv = client.Get("/api/runs/0/files/generations.csv", {{"Accept-Encoding", "br, gzip"}});
  ASSERT_TRUE(csv);
  EXPECT_FALSE(csv->has_header("Content-Encoding"));
  const auto post = client.Post("/api/runs", "{}", "application/json");
  ASSERT_TRUE(post);
  EXPECT_EQ(post->status, 405);
  server.stop();
  serving.join();
}

}  // namespace
}  // namespace evovox
