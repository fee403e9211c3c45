// evovox stats DIR_A DIR_B: compare two treatments (sets of tuning runs) as in Cheney 2017,
// 7.4: per mode, median absolute relative error with a bootstrapped 95 % confidence interval and
// Mann-Whitney U p-values; for sets of robot runs, the best robots' displacements the same way;
// and a plot of best fitness over generations with confidence bands.

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "commands.h"
#include "evovox/materials/atomic_file.h"
#include "evovox/materials/input_error.h"
#include "evovox/optimize/statistics.h"

namespace evovox::cli {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct Run {
  fs::path dir;
  bool locomotion = false;                // an `evovox robot` run rather than a tuning run
  double displacement_voxels = 0.0;       // locomotion: the best robot's displacement
  std::vector<double> abs_errors;         // tuning: per mode, of the best layout
  std::vector<double> best_ever_fitness;  // per generation
};

struct Treatment {
  std::string name;
  std::vector<Run> runs;
};

// Which layout of a tuning run is compared: the best ever evaluated, or the best of the last
// generation (the seed's "resulting structure" at the end of a run, 7.3.5).
enum class Measured { kBestEver, kFinalGeneration };

Run load_run(const fs::path& dir, Measured measured) {
  Run run;
  run.dir = dir;
  const fs::path summary_path = dir / "summary.json";
  json summary;
  try {
    summary = json::parse(read_text_file(summary_path));
    if (summary.value("task", std::string()) == "locomotion") {
      run.locomotion = true;
      run.displacement_voxels = summary.at("best_displacement_voxels").get<double>();
    } else if (measured == Measured::kBestEver) {
      for (const auto& m : summary.at("modes")) run.abs_errors.push_back(std::abs(m.at("relative_error").get<double>()));
    } else {
      if (!summary.contains("final_generation")) {
        throw InputError(summary_path.string() +
                         ": has no final_generation record (a run made before evovox recorded it); rerun it, or "
                         "compare with --layout best-ever");
      }
      for (const auto& m : summary.at("final_generation").at("modes")) {
        run.abs_errors.push_back(std::abs(m.at("relative_error").get<double>()));
      }
    }
  } catch (const json::exception& e) {
    throw InputError(summary_path.string() + ": not a finished run's summary (" + e.what() + ")");
  }
  std::istringstream csv(read_text_file(dir / "generations.csv"));
  std::string line;
  std::getline(csv, line);  // header
  while (std::getline(csv, line)) {
    std::istringstream fields(line);
    std::string cell;
    for (int column = 0; column < 5 && std::getline(fields, cell, ','); ++column) {
      if (column == 4) run.best_ever_fitness.push_back(std::stod(cell));
    }
  }
  return run;
}

Treatment load_treatment(const fs::path& dir, Measured measured) {
  if (!fs::is_directory(dir)) throw InputError(dir.string() + ": not a directory");
  Treatment t;
  t.name = dir.filename().string();
  if (t.name.empty()) t.name = dir.parent_path().filename().string();
  if (fs::exists(dir / "summary.json")) {
    t.runs.push_back(load_run(dir, measured));
  } else {
    std::vector<fs::path> dirs;
    for (const auto& entry : fs::directory_iterator(dir)) {
      if (entry.is_directory() && fs::exists(entry.path() / "summary.json")) dirs.push_back(entry.path());
    }
    std::sort(dirs.begin(), dirs.end());
    for (const auto& d : dirs) t.runs.push_back(load_run(d, measured));
  }
  if (t.runs.empty()) throw InputError(dir.string() + ": holds no finished run (no summary.json below it)");
  for (const Run& r : t.runs) {
    if (r.locomotion != t.runs.front().locomotion) {
      throw InputError(dir.string() + ": mixes robot runs and tuning runs");
    }
    if (r.abs_errors.size() != t.runs.front().abs_errors.size()) {
      throw InputError(r.dir.string() + ": has a different number of modes than " + t.runs.front().dir.string());
    }
  }
  return t;
}

std::string scientific(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.3g", v);
  return buffer;
}

std::string percent(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.3f%%", 100.0 * v);
  return buffer;
}

int run_stats(const std::vector<std::string>& dirs, const std::string& out_dir, bool no_plot,
              const std::string& layout_choice) {
  // CLI11 has checked the value against best-ever and final.
  const Measured measured = layout_choice == "final" ? Measured::kFinalGeneration : Measured::kBestEver;
  const Treatment a = load_treatment(dirs[0], measured);
  const Treatment b = load_treatment(dirs[1], measured);
  const bool locomotion = a.runs.front().locomotion;
  if (b.runs.front().locomotion != locomotion) throw InputError("one treatment holds robot runs, the other tuning runs");
  const std::size_t modes = a.runs.front().abs_errors.size();
  if (b.runs.front().abs_errors.size() != modes) throw InputError("the two treatments tuned different numbers of modes");
  fs::create_directories(out_dir);

  std::ostringstream md, csv;
  if (locomotion) {
    // Robots: the best robot's displacement, larger is better.
    std::vector<double> da, db;
    for (const Run& r : a.runs) da.push_back(r.displacement_voxels);
    for (const Run& r : b.runs) db.push_back(r.displacement_voxels);
    const auto ca = optimize::bootstrap_median_ci(da, 0.95, 10000, 1);
    const auto cb = optimize::bootstrap_median_ci(db, 0.95, 10000, 101);
    const auto test = optimize::mann_whitney_u(db, da);  // p_less: b < a
    md << "| metric | median " << a.name << " [95% CI] | median " << b.name << " [95% CI] | p one-sided (" << a.name
       << " > " << b.name << ") | p two-sided |\n| --- | --- | --- | --- | --- |\n";
    md << "| best displacement (voxel lengths) | " << scientific(optimize::median(da)) << " [" << scientific(ca.low) << ", "
       << scientific(ca.high) << "] | " << scientific(optimize::median(db)) << " [" << scientific(cb.low) << ", "
       << scientific(cb.high) << "] | " << scientific(test.p_less) << " | " << scientific(test.p_two_sided) << " |\n";
    md << "\n" << a.name << ": " << a.runs.size() << " runs; " << b.name << ": " << b.runs.size()
       << " runs. CIs are percentile bootstraps of the median (10 000 resamples); p-values from the Mann-Whitney U "
          "test.\n";
    csv.precision(10);
    csv << "metric,median_" << a.name << ",ci_low_" << a.name << ",ci_high_" << a.name << ",median_" << b.name
        << ",ci_low_" << b.name << ",ci_high_" << b.name << ",u,p_one_sided,p_two_sided,exact\n";
    csv << "best_displacement_voxels," << optimize::median(da) << "," << ca.low << "," << ca.high << ","
        << optimize::median(db) << "," << cb.low << "," << cb.high << "," << test.u << "," << test.p_less << ","
        << test.p_two_sided << "," << (test.exact ? "yes" : "no") << "\n";
  }
  if (!locomotion) {
    md << "| mode | median error " << a.name << " [95% CI] | median error " << b.name
       << " [95% CI] | p one-sided (" << a.name << " < " << b.name << ") | p two-sided |\n";
    md << "| --- | --- | --- | --- | --- |\n";
    csv << "mode,median_" << a.name << ",ci_low_" << a.name << ",ci_high_" << a.name << ",median_" << b.name << ",ci_low_"
      << b.name << ",ci_high_" << b.name << ",u,p_one_sided,p_two_sided,exact\n";
  }
  csv.precision(10);
  for (std::size_t m = 0; m < modes && !locomotion; ++m) {
    std::vector<double> ea, eb;
    for (const Run& r : a.runs) ea.push_back(r.abs_errors[m]);
    for (const Run& r : b.runs) eb.push_back(r.abs_errors[m]);
    const double ma = optimize::median(ea), mb = optimize::median(eb);
    const auto ca = optimize::bootstrap_median_ci(ea, 0.95, 10000, 1 + m);
    const auto cb = optimize::bootstrap_median_ci(eb, 0.95, 10000, 101 + m);
    const auto test = optimize::mann_whitney_u(ea, eb);
    md << "| " << m + 1 << " | " << percent(ma) << " [" << percent(ca.low) << ", " << percent(ca.high) << "] | "
       << percent(mb) << " [" << percent(cb.low) << ", " << percent(cb.high) << "] | " << scientific(test.p_less)
       << " | " << scientific(test.p_two_sided) << " |\n";
    csv << m + 1 << "," << ma << "," << ca.low << "," << ca.high << "," << mb << "," << cb.low << "," << cb.high << ","
        << test.u << "," << test.p_less << "," << test.p_two_sided << "," << (test.exact ? "yes" : "no") << "\n";
  }
  if (!locomotion) md << "\n" << a.name << ": " << a.runs.size() << " runs; " << b.name << ": " << b.runs.size()
     << " runs. Errors are |f - target| / target of each run's "
     << (measured == Measured::kBestEver ? "best layout ever evaluated" : "best layout of its last generation")
     << "; CIs are percentile bootstraps of the median (10 000 resamples); p-values from the Mann-Whitney U test.\n";
  write_file_atomically(fs::path(out_dir) / "stats.md", md.str());
  write_file_atomically(fs::path(out_dir) / "stats.csv", csv.str());
  std::cout << md.str();

  // Best fitness over generations: median across runs with a bootstrapped 95 % band.
  std::ostringstream series;
  series.precision(10);
  std::size_t generations = SIZE_MAX;
  for (const Treatment* t : {&a, &b})
    for (const Run& r : t->runs) generations = std::min(generations, r.best_ever_fitness.size());
  for (std::size_t g = 0; g < generations; ++g) {
    series << g;
    for (const Treatment* t : {&a, &b}) {
      std::vector<double> values;
      for (const Run& r : t->runs) values.push_back(r.best_ever_fitness[g]);
      const auto ci = optimize::bootstrap_median_ci(values, 0.95, 1000, 7 + g);
      series << " " << optimize::median(values) << " " << ci.low << " " << ci.high;
    }
    series << "\n";
  }
  const fs::path data = fs::path(out_dir) / "fitness.dat";
  write_file_atomically(data, series.str());
  std::ostringstream script;
  script << "set terminal png size 960,600\nset output '" << (fs::path(out_dir) / "fitness.png").string() << "'\n"
         << (locomotion ? "" : "set logscale y\n") << "set xlabel 'generation'\nset ylabel 'best fitness (median of runs, 95% CI)'\n"
         << "set key top left\nset grid\n"
         << "plot '" << data.string() << "' using 1:3:4 with filledcurves fs transparent solid 0.25 lc rgb '#1f77b4' notitle, "
         << "'' using 1:2 with lines lw 2 lc rgb '#1f77b4' title '" << a.name << "', "
         << "'' using 1:6:7 with filledcurves fs transparent solid 0.25 lc rgb '#d62728' notitle, "
         << "'' using 1:5 with lines lw 2 lc rgb '#d62728' title '" << b.name << "'\n";
  const fs::path script_path = fs::path(out_dir) / "fitness.gnuplot";
  write_file_atomically(script_path, script.str());
  if (no_plot) return kExitSuccess;
  const std::string command = "gnuplot '" + script_path.string() + "' 2>&1";
  if (std::system(command.c_str()) != 0) {
    std::fprintf(stderr, "evovox: plotting failed; is gnuplot installed (Debian package gnuplot-nox)? The tables are "
                         "written; the plot script is %s\n", script_path.c_str());
    return kExitComputationFailed;
  }
  std::printf("plot: %s\n", (fs::path(out_dir) / "fitness.png").c_str());
  return kExitSuccess;
}

}  // namespace

Action register_stats_command(CLI::App& app) {
  auto dirs = std::make_shared<std::vector<std::string>>();
  auto out = std::make_shared<std::string>("evovox-stats");
  auto no_plot = std::make_shared<bool>(false);
  CLI::App* cmd = app.add_subcommand("stats", "Compare two treatments of tuning runs (medians, CIs, Mann-Whitney U)");
  cmd->add_option("treatments", *dirs, "Two run directories, each a run or a directory of runs (e.g. --runs output)")
      ->expected(2)
      ->required()
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--out", *out, "Directory for stats.md, stats.csv, fitness.png")->capture_default_str();
  cmd->add_flag("--no-plot", *no_plot, "Write the tables and the plot script, do not run gnuplot");
  auto layout = std::make_shared<std::string>("best-ever");
  cmd->add_option("--layout", *layout,
                  "Tuning runs: compare each run's best layout ever evaluated (best-ever), or the best of its last "
                  "generation (final: the seed's measure for the control treatment)")
      ->check(CLI::IsMember({"best-ever", "final"}))
      ->capture_default_str();
  return [dirs, out, no_plot, layout]() { return run_stats(*dirs, *out, *no_plot, *layout); };
}

}  // namespace evovox::cli
