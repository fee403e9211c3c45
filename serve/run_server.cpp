#include "evovox/serve/run_server.h"

#include <algorithm>
#include <fstream>
#include <regex>
#include <sstream>
#include <system_error>

#include <httplib.h>
#include <nlohmann/json.hpp>

#include "evovox/core/objective_comparison.h"
#include "evovox/core/quantity.h"
#include "evovox/core/statistics.h"
#include "evovox/materials/atomic_file.h"
#include "evovox/materials/input_error.h"
#include "evovox/materials/json_input.h"
#include "evovox/materials/material_library.h"
#include "evovox/materials/voxel_layout.h"

namespace evovox::serve {

namespace fs = std::filesystem;
using nlohmann::json;

const std::vector<std::string> kRunFiles = {"config.json",        "summary.json",    "generations.csv",
                                            "best.json",          "best_layout.json", "best_robot.json",
                                            "best.vtu",           "best_trajectory.csv", "best_frames.csv",
                                            "ages.csv",           "best_cage.json"};

namespace {

// The largest iteration number a client may name (a session never gets near it).
constexpr int core_max_iteration = 1000000000;

bool is_run_dir(const fs::path& dir) { return fs::is_regular_file(dir / "config.json"); }

std::string read_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream out;
  out << in.rdbuf();
  return out.str();
}

HttpReply error(int status, const std::string& reason) {
  return {status, "application/json; charset=utf-8", json{{"error", reason}}.dump()};
}

HttpReply no_session() { return error(404, "this server runs no session (start it with --interactive DIR)"); }

// Debian's cpp-httplib compresses "text/*" and a few exact "application/..." types, and prefers
// brotli at its highest quality: seconds per megabyte (three.js took 4 s to arrive). Large files
// therefore go out with types it leaves alone (a charset parameter, or octet-stream for CSV);
// only the small page and style sheet are compressed.
std::string content_type_of(const std::string& name) {
  const auto ends = [&](const char* suffix) {
    const std::string s(suffix);
    return name.size() >= s.size() && name.compare(name.size() - s.size(), s.size(), s) == 0;
  };
  if (ends(".html")) return "text/html; charset=utf-8";
  if (ends(".css")) return "text/css; charset=utf-8";
  if (ends(".js") || ends(".mjs")) return "application/javascript; charset=utf-8";
  if (ends(".json")) return "application/json; charset=utf-8";
  if (ends(".vtu")) return "application/xml; charset=utf-8";
  if (ends(".png")) return "image/png";
  if (ends(".wasm")) return "application/wasm";  // compiled while it streams in
  return "application/octet-stream";  // CSV and the rest: read by the viewer as text
}

// Rows of a CSV file after its header (a run's generations so far).
long data_rows(const fs::path& csv) {
  std::ifstream in(csv);
  long lines = 0;
  for (std::string line; std::getline(in, line);) lines += line.empty() ? 0 : 1;
  return std::max(0L, lines - 1);
}

std::string kind_of(const fs::path& dir) {
  try {
    const json config = json::parse(read_text(dir / "config.json"));
    // Tuning runs are the resonance task's (older ones say no task); robots are every other task's.
    if (config.is_object() && config.contains("task") && config["task"].is_string() && config["task"] != "resonance") {
      return "robot";
    }
  } catch (const json::exception&) {
  }
  return "tune";
}

// A relative path of plain segments: letters, digits, '.', '_', '-', no "." or ".." segment.
bool is_plain_relative(const std::string& relative) {
  static const std::regex segment_list("^[A-Za-z0-9_.-]+(/[A-Za-z0-9_.-]+)*$");
  if (!std::regex_match(relative, segment_list)) return false;
  std::istringstream parts(relative);
  for (std::string part; std::getline(parts, part, '/');) {
    if (part == "." || part == "..") return false;
  }
  return true;
}

}  // namespace

std::vector<ServedRun> discover_runs(const std::vector<fs::path>& paths) {
  std::vector<ServedRun> runs;
  for (const fs::path& path : paths) {
    const std::string group = path.filename().empty() ? path.parent_path().filename().string() : path.filename().string();
    if (!fs::is_directory(path)) throw InputError("serve: '" + path.string() + "' is not a directory");
    const auto add = [&](const fs::path& dir, const std::string& name) {
      const fs::path canonical = fs::canonical(dir);
      // The same run twice (a directory given twice, or beside a directory of runs holding it)
      // would be drawn and counted twice in every statistic.
      for (const ServedRun& r : runs) {
        if (r.dir == canonical) {
          throw InputError("serve: the run " + canonical.string() + " is given twice (as '" + r.name + "' and '" + name +
                           "'); give each run once");
        }
      }
      runs.push_back({std::to_string(runs.size()), group, name, kind_of(dir), canonical});
    };
    if (is_run_dir(path)) {
      add(path, group);
      continue;
    }
    std::vector<fs::path> children;
    for (const auto& entry : fs::directory_iterator(path)) {
      if (entry.is_directory() && is_run_dir(entry.path())) children.push_back(entry.path());
    }
    if (children.empty()) {
      throw InputError("serve: '" + path.string() + "' is neither a run directory (no config.json) nor a directory of runs");
    }
    std::sort(children.begin(), children.end());
    for (const fs::path& child : children) add(child, group + "/" + child.filename().string());
  }
  return runs;
}

bool ServeOptions::IsValid(std::string* error) const {
  if (host.empty()) {
    if (error) *error = "host must not be empty";
    return false;
  }
  if (port < 0 || port > 65535) {
    if (error) *error = "port = " + std::to_string(port) + " is outside 0..65535";
    return false;
  }
  if (run_dirs.empty() && !session_dir) {
    if (error) *error = "give at least one run directory, or a session (--interactive)";
    return false;
  }
  std::string why;
  if (session_dir && !session.IsValid(&why)) {
    if (error) *error = "session: " + why;
    return false;
  }
  return true;
}

fs::path default_web_root() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path("web") : exe.parent_path() / "web";
}

struct RunServer::Http {
  httplib::Server server;
};

RunServer::RunServer(ServeOptions options) : options_(std::move(options)), http_(std::make_unique<Http>()) {
  std::string why;
  if (!options_.IsValid(&why)) throw InputError("serve: " + why);
  web_root_ = options_.web_root.empty() ? default_web_root() : options_.web_root;
  if (!fs::is_regular_file(web_root_ / "index.html")) {
    throw InputError("serve: the viewer's files are missing: no index.html in '" + web_root_.string() +
                     "' (the build puts them in web/ beside the program; or give --web-root)");
  }
  web_root_ = fs::canonical(web_root_);
  runs_ = discover_runs(options_.run_dirs);
  if (options_.session_dir) {
    session_ = std::make_unique<interactive::Session>(*options_.session_dir, options_.session);
    if (const auto it = options_.describers.find(session_->options().kind); it != options_.describers.end()) {
      session_->set_describer(it->second);
    }
  }

  httplib::Server& s = http_->server;
  // The largest body a session takes: the grid's picture (a few MB) with room to spare.
  s.set_payload_max_length(std::size_t{64} << 20);
  // Every answer is computed by get() or post(), so tests reach the same code without sockets.
  const auto send = [](const HttpReply& reply, httplib::Response& response) {
    response.status = reply.status;
    response.set_content(reply.body, reply.content_type.c_str());
    response.set_header("Cache-Control", "no-store");
    // Download names are built from a checked design id and a fixed extension: nothing to quote.
    if (!reply.download_name.empty()) {
      response.set_header("Content-Disposition", "attachment; filename=\"" + reply.download_name + "\"");
    }
  };
  const auto params_of = [](const httplib::Request& request) {
    std::map<std::string, std::string> params;
    for (const auto& [key, value] : request.params) params[key] = value;
    return params;
  };
  s.Get(".*", [this, send, params_of](const httplib::Request& request, httplib::Response& response) {
    send(get(request.path, params_of(request)), response);
  });
  s.Post(".*", [this, send, params_of](const httplib::Request& request, httplib::Response& response) {
    send(post(request.path, params_of(request), request.body), response);
  });
  const auto refuse = [send](const httplib::Request&, httplib::Response& response) {
    send(error(405, "the viewer only reads (and a session takes POST on /api/session/...)"), response);
  };
  s.Put(".*", refuse);
  s.Delete(".*", refuse);
  s.Patch(".*", refuse);
}

RunServer::~RunServer() = default;

HttpReply RunServer::get(const std::string& path, const std::map<std::string, std::string>& params) const {
  if (path.empty() || path[0] != '/' || path.find('\0') != std::string::npos) return error(400, "malformed path");
  if (path == "/" || path == "/index.html") return static_file("index.html");
  if (path == "/interactive") {
    if (!session_) return no_session();
    return static_file("interactive.html");
  }
  if (path == "/api/session") {
    if (!session_) return no_session();
    const std::lock_guard<std::mutex> lock(session_mutex_);
    return {200, "application/json; charset=utf-8", session_->state().dump()};
  }
  static const std::regex design_route("^/api/session/(design|lineage|detail|export)/([0-9]{1,9}-[0-9]{1,9}-[0-9]{1,9})$");
  std::smatch d;
  if (std::regex_match(path, d, design_route)) {
    if (!session_) return no_session();
    if (d[1].str() == "detail") return design_detail(d[2].str());
    if (d[1].str() == "export") return design_export(d[2].str(), params);
    const std::lock_guard<std::mutex> lock(session_mutex_);
    try {
      const json answer = d[1].str() == "design" ? session_->design(d[2].str()) : session_->lineage(d[2].str());
      return {200, "application/json; charset=utf-8", answer.dump()};
    } catch (const InputError& e) {
      return error(404, e.what());
    }
  }
  if (path.rfind("/static/", 0) == 0) return static_file(path.substr(8));
  if (path == "/api/runs") {
    json list = json::array();
    for (const ServedRun& run : runs_) {
      json files = json::array();
      for (const std::string& name : kRunFiles) {
        if (fs::is_regular_file(run.dir / name)) files.push_back(name);
      }
      list.push_back({{"id", run.id},
                      {"group", run.group},
                      {"name", run.name},
                      {"kind", run.kind},
                      {"files", files},
                      {"generations", data_rows(run.dir / "generations.csv")},
                      {"finished", fs::is_regular_file(run.dir / "summary.json")}});
    }
    return {200, "application/json; charset=utf-8", list.dump()};
  }
  if (path == "/api/stats") return statistics();
  static const std::regex run_route("^/api/runs/([0-9]+)/(files/([A-Za-z0-9_.-]+)|materials)$");
  std::smatch m;
  if (path.rfind("/api/", 0) == 0) {
    if (!std::regex_match(path, m, run_route)) return error(404, "no such route: " + path);
    const std::string id = m[1].str();
    const auto run = std::find_if(runs_.begin(), runs_.end(), [&](const ServedRun& r) { return r.id == id; });
    if (run == runs_.end()) return error(404, "no run " + id + " (this server has " + std::to_string(runs_.size()) + ")");
    if (m[2].str() == "materials") return materials(*run);
    return run_file(*run, m[3].str());
  }
  return error(404, "no such page: " + path);
}

HttpReply RunServer::post(const std::string& path, const std::map<std::string, std::string>& params,
                           const std::string& body) {
  if (path.rfind("/api/session/", 0) != 0) return error(405, "the viewer only reads (POST is for /api/session/...)");
  if (!session_) return no_session();
  const std::lock_guard<std::mutex> lock(session_mutex_);
  const auto iteration_param = [&]() {
    const auto it = params.find("iteration");
    if (it == params.end() || it->second.empty() || it->second.size() > 9 ||
        it->second.find_first_not_of("0123456789") != std::string::npos) {
      throw InputError("the query must give iteration=N (the iteration on screen)");
    }
    return std::stoi(it->second);
  };
  try {
    if (path == "/api/session/fitness") {
      json doc;
      try {
        doc = json::parse(body);
      } catch (const json::exception&) {
        return error(400, "the body is not JSON");
      }
      if (!doc.is_object() || !doc.contains("iteration") || !doc.contains("fitness") || !doc["fitness"].is_array()) {
        return error(400, "the body must be {\"iteration\": N, \"fitness\": [numbers], \"signal\": name}");
      }
      std::vector<double> fitness;
      for (const json& f : doc["fitness"]) {
        if (!f.is_number()) return error(400, "'fitness' must hold numbers only");
        fitness.push_back(f.get<double>());
      }
      const int iteration = json_int(doc["iteration"], "field 'iteration'", 0, core_max_iteration);
      if (iteration != session_->iteration()) return error(409, "iteration " + std::to_string(iteration) + " is no longer on screen");
      session_->submit(iteration, fitness, doc.value("signal", std::string("dwell")));
    } else if (path == "/api/session/save" || path == "/api/session/quit") {
      const int iteration = iteration_param();
      if (iteration != session_->iteration()) return error(409, "iteration " + std::to_string(iteration) + " is no longer on screen");
      if (!body.empty() && body.rfind("\x89PNG\r\n\x1a\n", 0) != 0) return error(400, "the body must be a PNG picture (or empty)");
      const std::string name = path == "/api/session/save" ? session_->save_set(iteration, body) : session_->quit(iteration, body);
      json state = session_->state();
      state["written"] = name;
      return {200, "application/json; charset=utf-8", state.dump()};
    } else if (path == "/api/session/branch") {
      const auto it = params.find("id");
      if (it == params.end()) throw InputError("the query must give id=RUN-ITERATION-INDEX (the design to branch from)");
      session_->branch(it->second);
    } else {
      return error(404, "no such route: " + path);
    }
  } catch (const InputError& e) {
    return error(400, e.what());
  }
  return {200, "application/json; charset=utf-8", session_->state().dump()};
}

HttpReply RunServer::statistics() const {
  // Each group's finished runs (summary.json), as `evovox stats` compares them: best fitness and
  // every named objective (the best individual's value), medians with 95 % bootstrap intervals,
  // and Mann-Whitney U between every two groups (per objective when their objectives agree).
  struct Group {
    std::vector<double> best;
    std::vector<core::Quantity> objectives;
    std::vector<std::vector<double>> values;  // per run with objectives, one value each
    bool consistent = true;                   // every run names the same objectives
  };
  std::vector<std::string> order;
  std::map<std::string, Group> groups;
  for (const ServedRun& run : runs_) {
    if (std::find(order.begin(), order.end(), run.group) == order.end()) order.push_back(run.group);
    Group& g = groups[run.group];
    try {
      const json summary = json::parse(read_text(run.dir / "summary.json"));
      if (!summary.contains("best_fitness") || !summary["best_fitness"].is_number()) continue;
      g.best.push_back(summary["best_fitness"].get<double>());
      if (!summary.contains("objectives")) continue;
      const auto objectives = summary["objectives"].get<std::vector<core::Quantity>>();
      std::vector<double> values;
      for (const core::Quantity& q : objectives) values.push_back(summary.at("best_" + q.name).get<double>());
      if (g.values.empty()) g.objectives = objectives;
      if (objectives != g.objectives) g.consistent = false;
      g.values.push_back(std::move(values));
    } catch (const std::exception&) {  // unfinished or damaged (json or a goal's name): not counted
    }
  }
  json out_groups = json::array(), comparisons = json::array();
  for (const std::string& name : order) {
    const Group& g = groups[name];
    json entry = {{"group", name}, {"runs", g.best.size()}, {"best_fitness", g.best}};
    if (!g.best.empty()) {
      const core::ConfidenceInterval ci = core::bootstrap_median_ci(g.best);
      entry["median"] = core::median(g.best);
      entry["ci"] = {ci.low, ci.high};
    }
    if (g.consistent && !g.values.empty()) {
      json objectives = json::array();
      for (std::size_t k = 0; k < g.objectives.size(); ++k) {
        std::vector<double> v;
        for (const auto& run : g.values) v.push_back(core::compared_value(g.objectives[k], run[k]));
        const core::ConfidenceInterval ci = core::bootstrap_median_ci(v, 0.95, 10000, 1 + k);
        json q = g.objectives[k];  // name, label, unit, goal, series
        q["median"] = core::median(v);
        q["ci"] = {ci.low, ci.high};
        objectives.push_back(q);
      }
      entry["objectives"] = objectives;
    }
    out_groups.push_back(entry);
  }
  for (std::size_t i = 0; i < order.size(); ++i) {
    for (std::size_t j = i + 1; j < order.size(); ++j) {
      const Group& a = groups[order[i]];
      const Group& b = groups[order[j]];
      if (a.best.size() < 2 || b.best.size() < 2) continue;
      const core::MannWhitneyResult r = core::mann_whitney_u(b.best, a.best);  // b smaller: a greater
      json c = {{"a", order[i]}, {"b", order[j]}, {"p_a_greater", r.p_less}, {"p_two_sided", r.p_two_sided}};
      // Objective by objective, as `evovox stats A B` prints them (p: A better, in the goal's direction).
      if (a.consistent && b.consistent && a.values.size() >= 2 && b.values.size() >= 2 && a.objectives == b.objectives) {
        json rows = json::array();
        for (const core::ObjectiveComparison& row : core::compare_objectives(a.objectives, a.values, b.values)) {
          json q = a.objectives[row.objective];
          q["median_a"] = row.median_a;
          q["ci_a"] = {row.ci_a.low, row.ci_a.high};
          q["median_b"] = row.median_b;
          q["ci_b"] = {row.ci_b.low, row.ci_b.high};
          q["p_a_better"] = row.test.p_less;
          q["p_two_sided"] = row.test.p_two_sided;
          rows.push_back(q);
        }
        c["objectives"] = rows;
      }
      comparisons.push_back(c);
    }
  }
  return {200, "application/json; charset=utf-8", json{{"groups", out_groups}, {"comparisons", comparisons}}.dump()};
}

HttpReply RunServer::design_detail(const std::string& id) const {
  VoxelLayout layout;
  std::string kind;
  {
    const std::lock_guard<std::mutex> lock(session_mutex_);
    try {
      layout = session_->design_layout(id);
    } catch (const InputError& e) {
      return error(404, e.what());
    }
    kind = session_->options().kind;
  }
  // The simulation runs outside the lock: the grid stays answerable meanwhile.
  json look;
  const auto detail = options_.detail_describers.find(kind);
  const auto grid = options_.describers.find(kind);
  try {
    if (detail != options_.detail_describers.end()) {
      look = detail->second(layout);
    } else if (grid != options_.describers.end()) {
      look = grid->second(layout);
    }
  } catch (const std::exception& e) {
    look = {{"status", std::string("not shown: ") + e.what()}};
  }
  const std::string base = "/api/session/export/" + id + "?format=";
  json files = json::array({{{"label", "layout (JSON, for evovox export)"}, {"url", base + "json"}}});
  if (options_.exporter) {
    files.push_back({{"label", "3MF (one object per material)"}, {"url", base + "3mf"}});
    const MaterialLibrary& library = *layout.library();
    std::vector<bool> present(library.size() + 1, false);
    for (MaterialIndex m : layout.materials()) present[m] = true;
    for (std::size_t m = 1; m <= library.size(); ++m) {
      if (!present[m]) continue;
      files.push_back({{"label", "STL: " + library.at(static_cast<MaterialIndex>(m)).name},
                       {"url", base + "stl&material=" + std::to_string(m)}});
    }
    files.push_back({{"label", "VXA (VoxCad, evosoro)"}, {"url", base + "vxa"}});
  }
  return {200, "application/json; charset=utf-8",
          json{{"id", id}, {"kind", kind}, {"voxels", layout.occupied_count()}, {"look", look}, {"files", files}}.dump()};
}

HttpReply RunServer::design_export(const std::string& id, const std::map<std::string, std::string>& params) const {
  VoxelLayout layout;
  {
    const std::lock_guard<std::mutex> lock(session_mutex_);
    try {
      layout = session_->design_layout(id);
    } catch (const InputError& e) {
      return error(404, e.what());
    }
  }
  const auto format = params.find("format");
  if (format == params.end()) return error(400, "the query must give format=json|3mf|stl|vxa");
  if (format->second == "json") {
    return {200, "application/json; charset=utf-8", layout.to_json_text(), "design-" + id + ".json"};
  }
  if (format->second != "3mf" && format->second != "stl" && format->second != "vxa") {
    return error(400, "format = '" + format->second + "' (allowed: json, 3mf, stl, vxa)");
  }
  if (!options_.exporter) return error(404, "this server writes layouts only (format=json)");
  int material = 0;
  if (format->second == "stl") {
    const auto m = params.find("material");
    const std::size_t count = layout.library()->size();
    if (m == params.end() || m->second.empty() || m->second.size() > 3 ||
        m->second.find_first_not_of("0123456789") != std::string::npos || std::stoi(m->second) < 1 ||
        static_cast<std::size_t>(std::stoi(m->second)) > count) {
      return error(400, "format=stl needs material=K, a material of the library (1.." + std::to_string(count) + ")");
    }
    material = std::stoi(m->second);
  }
  try {
    const DesignFile file = options_.exporter(layout, format->second, material);
    const std::string suffix = material > 0 ? "-" + std::to_string(material) : "";
    return {200, file.content_type, file.bytes, "design-" + id + suffix + "." + file.extension};
  } catch (const InputError& e) {
    return error(400, e.what());
  }
}

HttpReply RunServer::run_file(const ServedRun& run, const std::string& name) const {
  if (std::find(kRunFiles.begin(), kRunFiles.end(), name) == kRunFiles.end()) {
    return error(404, "'" + name + "' is not a run file the viewer reads");
  }
  const fs::path file = run.dir / name;
  if (!fs::is_regular_file(file)) return error(404, "run " + run.name + " has no " + name + (name == "summary.json" ? " yet" : ""));
  return {200, content_type_of(name), read_text(file)};
}

HttpReply RunServer::materials(const ServedRun& run) const {
  try {
    for (const char* name : {"best_layout.json", "best_robot.json"}) {
      if (!fs::is_regular_file(run.dir / name)) continue;
      const VoxelLayout layout = VoxelLayout::load_file(run.dir / name);
      if (layout.library()) return {200, "application/json; charset=utf-8", layout.library()->to_json_text()};
    }
    // Otherwise the library the run's settings name, if it is a built-in one: a library file
    // named there lies outside the run directory, which the server never reads.
    const json config = json::parse(read_text(run.dir / "config.json"));
    if (config.is_object() && config.contains("materials") && config["materials"].is_string()) {
      const std::string name = config["materials"].get<std::string>();
      const auto builtin = MaterialLibrary::builtin_names();
      if (std::find(builtin.begin(), builtin.end(), name) != builtin.end()) {
        return {200, "application/json; charset=utf-8", MaterialLibrary::builtin(name).to_json_text()};
      }
      return error(404, "run " + run.name + " names the library file '" + name + "', outside the run directory");
    }
  } catch (const InputError& e) {
    return error(404, std::string("run ") + run.name + ": " + e.what());
  } catch (const json::exception& e) {
    return error(404, "run " + run.name + ": config.json: " + e.what());
  }
  return error(404, "run " + run.name + " names no material library");
}

HttpReply RunServer::static_file(const std::string& relative) const {
  if (!is_plain_relative(relative)) return error(400, "malformed file name");
  std::error_code ec;
  const fs::path file = fs::weakly_canonical(web_root_ / relative, ec);
  // Symbolic links inside the root must not lead out of it either.
  const std::string root = web_root_.string() + "/";
  if (ec || file.string().rfind(root, 0) != 0) return error(400, "outside the viewer's files");
  if (!fs::is_regular_file(file)) return error(404, "no such file: " + relative);
  return {200, content_type_of(relative), read_text(file)};
}

int RunServer::bind() {
  httplib::Server& s = http_->server;
  if (options_.port == 0) {
    port_ = s.bind_to_any_port(options_.host.c_str());
  } else {
    port_ = s.bind_to_port(options_.host.c_str(), options_.port) ? options_.port : -1;
  }
  if (port_ < 0) {
    throw InputError("serve: cannot listen on " + options_.host + ":" + std::to_string(options_.port) +
                     " (in use, or not an address of this machine)");
  }
  return port_;
}

void RunServer::listen() { http_->server.listen_after_bind(); }

void RunServer::stop() { http_->server.stop(); }

}  // namespace evovox::serve

namespace evovox::serve {

namespace {

// JSON text that may sit inside a <script> element: "</" written as "<\/" (the same string).
std::string script_safe(const json& value) {
  std::string text = value.dump();
  for (std::size_t at = text.find("</"); at != std::string::npos; at = text.find("</", at + 3)) text.replace(at, 2, "<\\/");
  return text;
}

}  // namespace

void write_report(const RunServer& server, const fs::path& html) {
  const auto body_of = [&](const std::string& route) {
    const HttpReply reply = server.get(route);
    if (reply.status != 200) throw InputError("report: " + route + ": " + reply.body);
    return reply.body;
  };
  json answers = json::object();
  answers["/api/runs"] = body_of("/api/runs");
  answers["/api/stats"] = body_of("/api/stats");
  for (const ServedRun& run : server.runs()) {
    const std::string base = "/api/runs/" + run.id;
    if (server.get(base + "/materials").status == 200) answers[base + "/materials"] = body_of(base + "/materials");
    for (const std::string& name : kRunFiles) {
      const HttpReply reply = server.get(base + "/files/" + name);
      if (reply.status == 200) answers[base + "/files/" + name] = reply.body;
    }
  }
  json modules = {{"core", body_of("/static/three/three.core.js")},
                  {"three", body_of("/static/three/three.module.js")},
                  {"orbit", body_of("/static/three/OrbitControls.js")},
                  {"viewer", body_of("/static/viewer.js")}};
  std::string page = body_of("/");
  const auto replace = [&](const std::string& from, const std::string& to) {
    const std::size_t at = page.find(from);
    if (at == std::string::npos) throw InputError("report: the viewer's index.html lacks '" + from + "'");
    page.replace(at, from.size(), to);
  };
  const std::size_t map_start = page.find("<script type=\"importmap\">");
  const std::size_t map_end = page.find("</script>", map_start);
  if (map_start == std::string::npos || map_end == std::string::npos) throw InputError("report: index.html has no import map");
  page.erase(map_start, map_end + 9 - map_start);
  replace("<link rel=\"stylesheet\" href=\"/static/viewer.css\">", "<style>\n" + body_of("/static/viewer.css") + "</style>");
  // The modules become blob URLs with their imports pointed at each other (no import map, no
  // server, no CDN).
  replace("<script type=\"module\" src=\"/static/viewer.js\"></script>",
          "<script>\nwindow.EVOVOX_STATIC = " + script_safe(answers) + ";\nconst m = " + script_safe(modules) +
              ";\nconst url = (text) => URL.createObjectURL(new Blob([text], {type: 'text/javascript'}));\n"
              "const core = url(m.core);\n"
              "const three = url(m.three.split(\"'./three.core.js'\").join(`'${core}'`));\n"
              "const orbit = url(m.orbit.split(\"from 'three'\").join(`from '${three}'`));\n"
              "import(url(m.viewer.split(\"'three/addons/OrbitControls.js'\").join(`'${orbit}'`)"
              ".split(\"from 'three'\").join(`from '${three}'`)));\n</script>");
  write_file_atomically(html, page);
}

}  // namespace evovox::serve
