#pragma once
// `evovox serve`: a small HTTP server (cpp-httplib) for the run viewer in the browser. It serves
// the viewer's static files (HTML, JavaScript, three.js, copied next to the program at build
// time) and, read-only, a fixed set of files of the run directories it was given. Nothing
// outside the web root and those files is ever read; nothing is written.
//
// Routes (GET):
//   /                                the viewer (index.html)
//   /interactive                     interactive evolution (interactive.html), with a session
//   /static/<path>                   a file under the web root
//   /api/runs                        the runs: id, group, name, kind, files present, rows
//   /api/runs/<id>/files/<name>      one of kRunFiles of run <id>
//   /api/runs/<id>/materials         the material library of the run's best layout (JSON)
//   /api/stats                       per group (directory given) its runs' best fitness and named
//                                    objectives: median, 95 % bootstrap interval; Mann-Whitney U
//                                    between groups, per objective as `evovox stats` gives it
//   /api/session                     the session's designs on screen (interactive::Session::state)
//   /api/session/design/<id>         one design ever shown: genome, parents, fitness, layout
//   /api/session/lineage/<id>        its ancestors
//   /api/session/detail/<id>         a closer look: for robots a full-length simulation, for beams
//                                    more modes (ServeOptions::detail_describers), and the files
//                                    it can be downloaded as
//   /api/session/export/<id>?format=F[&material=K]
//                                    the design as a file: json (its layout), 3mf, vxa, stl (the
//                                    body of material K, 1-based), as an attachment
// Routes (POST), only with a session; each answers with the new state:
//   /api/session/fitness             {"iteration": i, "fitness": [one per design], "signal": "dwell"}
//   /api/session/save?iteration=i    key S; the body is the screen's PNG (may be empty)
//   /api/session/quit?iteration=i    key Q; the same, then a new run
//   /api/session/branch?id=<id>      a new run from that design and its mutants
// Errors are JSON {"error": reason} with 400 (malformed path or body), 404 (no such run, file or
// session), 405 (another method) or 409 (an iteration no longer on screen).

#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "evovox/interactive/session.h"

namespace evovox::serve {

// The run files the server hands out; any other name is a 404.
extern const std::vector<std::string> kRunFiles;

struct ServedRun {
  std::string id;     // "0", "1", ... in the order given
  std::string group;  // the directory named on the command line (its runs side by side)
  std::string name;   // group, or group/seed-N for one of several runs
  std::string kind;   // "tune" or "robot"
  std::filesystem::path dir;
};

// Each path is a run directory (it holds config.json) or a directory of runs (`--runs N`: its
// subdirectories that hold config.json, in name order). Throws InputError naming the path
// otherwise.
std::vector<ServedRun> discover_runs(const std::vector<std::filesystem::path>& paths);

// A design written as a downloadable file.
struct DesignFile {
  std::string extension;  // "3mf", "vxa", "stl": the download is design-<id>[-<material>].<extension>
  std::string content_type;
  std::string bytes;
};
// Writes a design as `format` ("3mf": one object per material; "vxa": VoxCad's file with the
// environment evovox simulates robots in; "stl": the body of library material `material`,
// 1-based). Throws InputError for a format it does not write or a material the design lacks.
using DesignExporter = std::function<DesignFile(const VoxelLayout& layout, const std::string& format, int material)>;

struct ServeOptions {
  // Localhost only by default: the viewer is for the person at the machine.
  std::string host = "127.0.0.1";
  int port = 8080;  // 0: any free port (the bound one is in RunServer::port())
  // The viewer's files; empty: `web` next to the program (where the build puts them).
  std::filesystem::path web_root;
  std::vector<std::filesystem::path> run_dirs;
  // Interactive evolution: its directory (resumed when it holds a session) and settings.
  std::optional<std::filesystem::path> session_dir;
  interactive::SessionOptions session;
  // What each design on screen is shown with, by the session's kind (for robots: their simulated
  // gait); a kind without one shows the voxels alone. The session's recorded kind decides.
  std::map<std::string, interactive::DesignDescriber> describers;
  // The closer look of /api/session/detail, by kind (robots: the whole evaluation's gait; beams:
  // ten modes); a kind without one gets the grid's look.
  std::map<std::string, interactive::DesignDescriber> detail_describers;
  // Writes designs as 3MF, STL and VXA files (the geometry exporters, wired by the command);
  // without one only the layout file (json) can be downloaded.
  DesignExporter exporter;
  // Some run directories or a session; a valid port and host.
  bool IsValid(std::string* error) const;
};

struct HttpReply {
  HttpReply() = default;
  HttpReply(int status_code, std::string type, std::string content, std::string attachment = {})
      : status(status_code), content_type(std::move(type)), body(std::move(content)), download_name(std::move(attachment)) {}

  int status = 200;
  std::string content_type = "application/json; charset=utf-8";
  std::string body;
  std::string download_name;  // non-empty: sent as an attachment of this file name
};

class RunServer {
 public:
  // Throws InputError for invalid options, a missing web root or run directories that are not runs.
  explicit RunServer(ServeOptions options);
  ~RunServer();

  // What a GET of `path` (already URL-decoded) with the query `params` answers; no sockets involved.
  HttpReply get(const std::string& path, const std::map<std::string, std::string>& params = {}) const;
  // What a POST answers; `params` are the query's.
  HttpReply post(const std::string& path, const std::map<std::string, std::string>& params, const std::string& body);
  const std::vector<ServedRun>& runs() const { return runs_; }
  const std::filesystem::path& web_root() const { return web_root_; }

  // Binds the socket (throws InputError when it cannot) and returns the port.
  int bind();
  // Serves until stop() (from another thread or a signal handler's thread).
  void listen();
  void stop();
  int port() const { return port_; }

 private:
  HttpReply run_file(const ServedRun& run, const std::string& name) const;
  HttpReply materials(const ServedRun& run) const;
  HttpReply statistics() const;
  HttpReply static_file(const std::string& relative) const;
  HttpReply design_detail(const std::string& id) const;
  HttpReply design_export(const std::string& id, const std::map<std::string, std::string>& params) const;

  ServeOptions options_;
  std::filesystem::path web_root_;
  std::vector<ServedRun> runs_;
  std::unique_ptr<interactive::Session> session_;
  mutable std::mutex session_mutex_;  // requests arrive on several threads
  struct Http;
  std::unique_ptr<Http> http_;
  int port_ = 0;
};

// `evovox report --html`: the viewer as one self-contained page (its scripts, three.js and every
// answer the server would give for `server`'s runs inside it), viewable from the file system
// without a server. Throws InputError when the file cannot be written.
void write_report(const RunServer& server, const std::filesystem::path& html);

// The default web root: `web` beside the running program.
std::filesystem::path default_web_root();

}  // namespace evovox::serve
