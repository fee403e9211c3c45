// evovox stats DIR_A DIR_B: compare two treatments (sets of runs of one task) as in Cheney 2017,
// 7.4: for every objective the runs' summary.json names, the median with a bootstrapped 95 %
// confidence interval and Mann-Whitney U p-values, one-sided in the direction the objective's
// goal calls better (a numbered series, such as tuning's modes, as one table); and a plot of best
// fitness over generations with confidence bands.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "commands.h"
#include "number_checks.h"
#include "evovox/materials/json_input.h"
#include "evovox/materials/atomic_file.h"
#include "evovox/materials/input_error.h"
#include "evovox/core/objective_comparison.h"
#include "evovox/core/quantity.h"
#include "evovox/core/statistics.h"

namespace evovox::cli {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct Run {
  fs::path dir;
  std::string task;                       // summary.json "task"
  std::vector<core::Quantity> objectives;  // as the task described them
  std::vector<double> values;             // per objective, of the compared individual
  std::vector<double> best_ever_fitness;  // per generation
  bool fitness_log_scale = false;         // summary.json "fitness_scale"
  bool meets_requirement = true;          // --require: the compared individual's measurement is non-zero
  // What the run itself reports beside its objectives, when it does: the compared individual's
  // fitness (what the engine maximised: 1 / weighted squared error for tuning) and the evaluations
  // spent (modal solves or simulations) up to the compared point.
  std::optional<double> fitness;
  std::optional<double> evaluations;
};

struct Treatment {
  std::string name;
  std::vector<Run> runs;
};

// Which individual of a run is compared, and how it is measured: the best ever evaluated, the
// best of the last generation (the seed's "resulting structure" at the end of a run, 7.3.5), the
// best ever up to an earlier generation (a look part-way through, from generations.csv), the
// best ever re-measured at half the time step (a walking run's check of a step-dependent model),
// or the best ever at the step its run's search found its distance converged.
enum class Measured { kBestEver, kFinalGeneration, kBestEverAtGeneration, kHalfStep, kConvergedStep };

struct Comparison {
  Measured measured = Measured::kBestEver;
  long generation = 0;  // kBestEverAtGeneration
  std::string require;  // empty: every run
};

// The column called `name` of a CSV file, by its header.
std::vector<double> csv_column(const fs::path& path, const std::string& name) {
  std::istringstream csv(read_text_file(path));
  std::string line, cell;
  std::getline(csv, line);
  std::istringstream header(line);
  int column = -1;
  for (int c = 0; std::getline(header, cell, ','); ++c) {
    if (cell == name) column = c;
  }
  if (column < 0) throw InputError(path.string() + ": has no column '" + name + "'");
  std::vector<double> values;
  for (int row = 2; std::getline(csv, line); ++row) {
    std::istringstream fields(line);
    for (int c = 0; c <= column && std::getline(fields, cell, ','); ++c) {
      if (c < column) continue;
      char* end = nullptr;
      values.push_back(std::strtod(cell.c_str(), &end));
      if (end == cell.c_str()) {
        throw InputError(path.string() + ": line " + std::to_string(row) + ", column '" + name + "': '" + cell +
                         "' is not a number");
      }
    }
  }
  return values;
}

// The best ever of each objective up to `generation`: the row of that generation in the run's
// generations.csv, column best_<objective> (every evolution run records its objectives there);
// the run's best-ever fitness and evaluations at that row beside them.
std::vector<double> values_at_generation(const fs::path& dir, const std::vector<core::Quantity>& objectives,
                                         long generation, Run* run) {
  const fs::path csv = dir / "generations.csv";
  if (!fs::exists(csv)) {
    throw InputError(dir.string() + ": --generation: the run has no generations.csv (a gradient run has no generations)");
  }
  const std::vector<double> generations = csv_column(csv, "generation");
  const auto row = std::find(generations.begin(), generations.end(), static_cast<double>(generation));
  if (row == generations.end()) {
    throw InputError(csv.string() + ": --generation " + std::to_string(generation) + ": no such generation (the run has " +
                     (generations.empty() ? std::string("none")
                                          : std::to_string(static_cast<long>(generations.front())) + " .. " +
                                                std::to_string(static_cast<long>(generations.back()))) +
                     ")");
  }
  const auto at = static_cast<std::size_t>(row - generations.begin());
  std::vector<double> values;
  for (const core::Quantity& q : objectives) {
    const std::vector<double> column = csv_column(csv, "best_" + q.name);  // names the file and column if absent
    values.push_back(column.at(at));
  }
  run->fitness = csv_column(csv, "best_ever_fitness").at(at);
  run->evaluations = csv_column(csv, "evaluations").at(at);
  return values;
}

Run load_run(const fs::path& dir, const Comparison& how) {
  const Measured measured = how.measured;
  const std::string& require = how.require;
  Run run;
  run.dir = dir;
  const fs::path summary_path = dir / "summary.json";
  try {
    const json summary = read_json_file(summary_path);
    if (!summary.contains("objectives")) {
      throw InputError(summary_path.string() +
                       ": names no objectives (a run made before evovox recorded them); rerun it with this version");
    }
    run.task = summary.at("task").get<std::string>();
    run.fitness_log_scale = summary.value("fitness_scale", std::string()) == "log";
    run.objectives = summary.at("objectives").get<std::vector<core::Quantity>>();
    if (measured == Measured::kFinalGeneration && !summary.contains("final_generation")) {
      throw InputError(summary_path.string() +
                       ": has no final_generation record (no valid individual in its last generation); compare "
                       "with --layout best-ever");
    }
    if (measured == Measured::kHalfStep) {
      // Only a walking run's one objective, the displacement, has a half-step re-measurement.
      if (run.objectives.size() != 1 || run.objectives.front().name != "displacement_voxels" ||
          !summary.contains("best_time_step_check")) {
        throw InputError(summary_path.string() +
                         ": --at-half-step: not a walking run with a time-step check (best_time_step_check)");
      }
      const json& check = summary.at("best_time_step_check");
      if (!check.at("completed").get<bool>()) {
        throw InputError(summary_path.string() +
                         ": --at-half-step: the champion's half-step simulation did not complete "
                         "(best_time_step_check.completed is false)");
      }
      run.values.push_back(check.at("half_step_displacement_voxels").get<double>());
      // The re-measured champion has no fitness of its own at half the step.
    } else if (measured == Measured::kConvergedStep) {
      if (run.objectives.size() != 1 || run.objectives.front().name != "displacement_voxels" ||
          !summary.contains("best_step_convergence")) {
        throw InputError(summary_path.string() +
                         ": --at-converged-step: not a walking run with a step search for its champion "
                         "(best_step_convergence; runs made before evovox searched it have none: `evovox simulate "
                         "best_robot.json --converge 0.02` searches one)");
      }
      const json& search = summary.at("best_step_convergence");
      // A champion without a converged step has no distance that is a measurement to compare.
      if (!search.at("converged").get<bool>()) {
        throw InputError(summary_path.string() + ": --at-converged-step: the champion has no converged step (" +
                         search.at("message").get<std::string>() +
                         "); compare such runs by ensembles, or with --at-half-step");
      }
      run.values.push_back(search.at("displacement_voxels").get<double>());
    } else if (measured != Measured::kBestEverAtGeneration) {  // that one is read from generations.csv below
      for (const core::Quantity& q : run.objectives) {
        run.values.push_back(measured == Measured::kFinalGeneration
                                 ? summary.at("final_generation").at("objectives").at(q.name).get<double>()
                                 : summary.at("best_" + q.name).get<double>());
      }
      const json& fitness = measured == Measured::kFinalGeneration ? summary.at("final_generation") : summary;
      if (fitness.contains("best_fitness")) run.fitness = fitness.at("best_fitness").get<double>();
    }
    if (measured != Measured::kBestEverAtGeneration && summary.contains("evaluations")) {
      run.evaluations = summary.at("evaluations").get<double>();
    }
    if (!require.empty()) {
      const json& m = measured == Measured::kFinalGeneration ? summary.at("final_generation").at("measurements")
                                                             : summary.at("best_measurements");
      if (!m.contains(require)) {
        throw InputError(summary_path.string() + ": --require " + require + ": the task measures no such quantity (" +
                         m.dump() + ")");
      }
      run.meets_requirement = m.at(require).get<double>() != 0.0;
    }
  } catch (const json::exception& e) {
    throw InputError(summary_path.string() + ": not a finished run's summary (" + describe_json_error(e) + ")");
  } catch (const InputError& e) {
    const std::string what = e.what();
    if (what.rfind(summary_path.string(), 0) == 0) throw;
    throw InputError(summary_path.string() + ": field 'objectives': " + what);  // a goal's name
  }
  if (measured == Measured::kBestEverAtGeneration) {
    run.values = values_at_generation(dir, run.objectives, how.generation, &run);
  }
  // Runs of the gradient methods end in one design and have no generations to plot.
  if (fs::exists(dir / "generations.csv")) run.best_ever_fitness = csv_column(dir / "generations.csv", "best_ever_fitness");
  return run;
}

Treatment load_treatment(const fs::path& dir, const Comparison& how, long* left_out) {
  const std::string& require = how.require;
  if (!fs::is_directory(dir)) throw InputError(dir.string() + ": not a directory");
  Treatment t;
  t.name = dir.filename().string();
  if (t.name.empty()) t.name = dir.parent_path().filename().string();
  if (fs::exists(dir / "summary.json")) {
    t.runs.push_back(load_run(dir, how));
  } else {
    std::vector<fs::path> dirs;
    for (const auto& entry : fs::directory_iterator(dir)) {
      if (entry.is_directory() && fs::exists(entry.path() / "summary.json")) dirs.push_back(entry.path());
    }
    std::sort(dirs.begin(), dirs.end());
    for (const auto& d : dirs) t.runs.push_back(load_run(d, how));
  }
  if (t.runs.empty()) throw InputError(dir.string() + ": holds no finished run (no summary.json below it)");
  // Section 3.3.5's way: runs whose champion breaks the rule are left out of the comparison.
  const auto before = static_cast<long>(t.runs.size());
  std::erase_if(t.runs, [](const Run& r) { return !r.meets_requirement; });
  *left_out = before - static_cast<long>(t.runs.size());
  if (t.runs.empty()) throw InputError(dir.string() + ": no run's compared individual meets --require " + require);
  for (const Run& r : t.runs) {
    if (r.task != t.runs.front().task) {
      throw InputError(dir.string() + ": mixes " + r.task + " runs and " + t.runs.front().task + " runs");
    }
    if (r.objectives != t.runs.front().objectives) {
      throw InputError(r.dir.string() + ": has other objectives than " + t.runs.front().dir.string());
    }
  }
  return t;
}

std::string significant(double v, int digits) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.*g", digits, v);
  return buffer;
}

std::string scientific(double v) { return significant(v, 3); }

std::string percent(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.3f%%", 100.0 * v);
  return buffer;
}

// One table per group of objectives (a series, such as tuning's modes, or one objective): the
// rows of core::compare_objectives.
// `run_level`: the rows are the runs' own figures (fitness, evaluations), named without "best".
void print_group(const std::vector<core::Quantity>& q, const std::vector<std::size_t>& group,
                 const std::vector<core::ObjectiveComparison>& rows, const Treatment& a, const Treatment& b,
                 std::ostream& md, std::ostream& csv, bool run_level = false) {
  const core::Quantity& first = q[group.front()];
  const bool series = !first.series.empty();
  const bool larger_better = first.goal == core::Goal::kMaximize;
  // A signed relative error (goal: toward zero) reads best in percent; counts and others as numbers.
  const auto show = [&](double v) {
    if (first.unit == "1" && first.goal == core::Goal::kTowardZero) return percent(v);
    return run_level ? significant(v, 6) : significant(v, 3);  // a count of solves reads whole
  };
  const std::string what = series ? first.label : "";
  md << "| " << (series ? first.series : "metric") << " | median " << what << (series ? " " : "") << a.name
     << " [95% CI] | median " << what << (series ? " " : "") << b.name << " [95% CI] | p one-sided (" << a.name
     << (larger_better ? " > " : " < ") << b.name << ") | p two-sided |\n| --- | --- | --- | --- | --- |\n";
  csv << (series ? first.series : "metric") << ",median_" << a.name << ",ci_low_" << a.name << ",ci_high_" << a.name
      << ",median_" << b.name << ",ci_low_" << b.name << ",ci_high_" << b.name << ",u,p_one_sided,p_two_sided,exact\n";
  for (std::size_t k : group) {
    const core::ObjectiveComparison& r = rows[k];
    const std::string row = series      ? std::to_string(q[k].series_index)
                            : run_level ? q[k].label
                                        : "best " + q[k].label + " (" + q[k].unit + ")";
    md << "| " << row << " | " << show(r.median_a) << " [" << show(r.ci_a.low) << ", " << show(r.ci_a.high) << "] | "
       << show(r.median_b) << " [" << show(r.ci_b.low) << ", " << show(r.ci_b.high) << "] | " << scientific(r.test.p_less)
       << " | " << scientific(r.test.p_two_sided) << " |\n";
    const std::string csv_row = series ? std::to_string(q[k].series_index) : run_level ? q[k].name : "best_" + q[k].name;
    csv << csv_row << "," << r.median_a << "," << r.ci_a.low << "," << r.ci_a.high << "," << r.median_b << ","
        << r.ci_b.low << "," << r.ci_b.high << "," << r.test.u << "," << r.test.p_less << "," << r.test.p_two_sided << "," << (r.test.exact ? "yes" : "no") << "\n";
  }
}

int run_stats(const std::vector<std::string>& dirs, const std::string& out_dir, bool no_plot,
              const std::string& layout_choice, const std::string& require, std::optional<long> generation,
              bool at_half_step, bool at_converged_step) {
  // CLI11 has checked the layout against best-ever and final, the generation against >= 0; the
  // four ways of choosing what is compared exclude each other.
  Comparison how;
  how.require = require;
  if (static_cast<int>(layout_choice == "final") + static_cast<int>(generation.has_value()) +
          static_cast<int>(at_half_step) + static_cast<int>(at_converged_step) >
      1) {
    throw InputError(
        "--layout final, --generation, --at-half-step and --at-converged-step choose what is compared: give one of them");
  }
  if (generation && !require.empty()) {
    throw InputError("--require and --generation: a run records the measurements of its final champion only");
  }
  if (layout_choice == "final") how.measured = Measured::kFinalGeneration;
  if (generation) {
    how.measured = Measured::kBestEverAtGeneration;
    how.generation = *generation;
  }
  if (at_half_step) how.measured = Measured::kHalfStep;
  if (at_converged_step) how.measured = Measured::kConvergedStep;
  const Measured measured = how.measured;
  long left_out_a = 0, left_out_b = 0;
  const Treatment a = load_treatment(dirs[0], how, &left_out_a);
  const Treatment b = load_treatment(dirs[1], how, &left_out_b);
  if (a.runs.front().task != b.runs.front().task) {
    throw InputError(dirs[0] + " holds " + a.runs.front().task + " runs, " + dirs[1] + " " + b.runs.front().task + " runs");
  }
  const std::vector<core::Quantity>& objectives = a.runs.front().objectives;
  if (b.runs.front().objectives != objectives) {
    throw InputError(dirs[0] + " and " + dirs[1] + ": the two treatments have different objectives (their summary.json "
                     "'objectives' differ, e.g. in the number of modes)");
  }
  create_output_directory(out_dir);

  // Members of one series form one table; every other objective is a row of its own.
  std::vector<std::vector<std::size_t>> groups;
  for (std::size_t k = 0; k < objectives.size(); ++k) {
    const bool joins = k > 0 && !objectives[k].series.empty() && objectives[k].series == objectives[k - 1].series;
    if (joins) {
      groups.back().push_back(k);
    } else {
      groups.push_back({k});
    }
  }
  std::vector<std::vector<double>> values_a, values_b;
  for (const Run& r : a.runs) values_a.push_back(r.values);
  for (const Run& r : b.runs) values_b.push_back(r.values);
  const std::vector<core::ObjectiveComparison> rows = core::compare_objectives(objectives, values_a, values_b);
  std::ostringstream md, csv;
  csv.precision(10);
  for (std::size_t g = 0; g < groups.size(); ++g) {
    if (g > 0) md << "\n";
    print_group(objectives, groups[g], rows, a, b, md, csv);
  }
  // The runs' own figures, where every run of both treatments records them: runs of different
  // methods (NEAT against gradient design) differ in what they cost as much as in what they reach.
  std::vector<core::Quantity> figures;
  std::vector<std::vector<double>> figures_a(a.runs.size()), figures_b(b.runs.size());
  const auto add_figure = [&](core::Quantity q, std::optional<double> Run::*field) {
    const auto has = [&](const Run& r) { return (r.*field).has_value(); };
    if (!std::all_of(a.runs.begin(), a.runs.end(), has) || !std::all_of(b.runs.begin(), b.runs.end(), has)) return;
    figures.push_back(std::move(q));
    for (std::size_t i = 0; i < a.runs.size(); ++i) figures_a[i].push_back(*(a.runs[i].*field));
    for (std::size_t i = 0; i < b.runs.size(); ++i) figures_b[i].push_back(*(b.runs[i].*field));
  };
  const auto figure = [](const std::string& name, core::Goal goal) {
    core::Quantity q;
    q.name = q.label = name;
    q.unit = "1";
    q.goal = goal;
    return q;
  };
  add_figure(figure("fitness", core::Goal::kMaximize), &Run::fitness);
  add_figure(figure("evaluations", core::Goal::kMinimize), &Run::evaluations);
  const std::vector<core::ObjectiveComparison> figure_rows = core::compare_objectives(figures, figures_a, figures_b);
  for (std::size_t k = 0; k < figures.size(); ++k) {
    md << "\n";
    print_group(figures, {k}, figure_rows, a, b, md, csv, true);
  }
  md << "\n" << a.name << ": " << a.runs.size() << " runs; " << b.name << ": " << b.runs.size() << " runs. Values are "
     << (measured == Measured::kFinalGeneration ? std::string("of each run's best layout of its last generation")
         : measured == Measured::kBestEverAtGeneration
             ? "of each run's best individual evaluated up to generation " + std::to_string(how.generation)
         : measured == Measured::kHalfStep
             ? std::string("of each run's best individual ever evaluated, re-measured at half the time step")
         : measured == Measured::kConvergedStep
             ? std::string("of each run's best individual ever evaluated, at the step its run's search found converged")
             : std::string("of each run's best individual ever evaluated"))
     << (std::any_of(objectives.begin(), objectives.end(),
                     [](const core::Quantity& q) { return q.goal == core::Goal::kTowardZero; })
             ? " (errors as |f - target| / target)"
             : "")
     << "; CIs are percentile bootstraps of the median (10 000 resamples); p-values from the Mann-Whitney U test."
     << (figures.empty() ? ""
                         : " Fitness is what the run maximised (tuning: 1 / weighted squared error); evaluations are "
                           "its modal solves or simulations up to the compared individual's point (the whole run but "
                           "for --generation).")
     << "\n";
  if (!require.empty()) {
    md << "Only runs whose compared individual has a non-zero " << require << ": left out " << left_out_a << " of "
       << a.name << ", " << left_out_b << " of " << b.name << ".\n";
  }
  write_file_atomically(fs::path(out_dir) / "stats.md", md.str());
  write_file_atomically(fs::path(out_dir) / "stats.csv", csv.str());
  std::cout << md.str();

  // Best fitness over generations: median across runs with a bootstrapped 95 % band.
  std::ostringstream series;
  series.precision(10);
  std::size_t generations = SIZE_MAX;
  for (const Treatment* t : {&a, &b})
    for (const Run& r : t->runs) generations = std::min(generations, r.best_ever_fitness.size());
  if (generations == 0) {
    // A gradient run ends in one design: there is no curve over generations to compare.
    std::printf("no fitness plot: a run without generations (gradient methods) is among the treatments\n");
    return kExitSuccess;
  }
  for (std::size_t g = 0; g < generations; ++g) {
    series << g;
    for (const Treatment* t : {&a, &b}) {
      std::vector<double> values;
      for (const Run& r : t->runs) values.push_back(r.best_ever_fitness[g]);
      const auto ci = core::bootstrap_median_ci(values, 0.95, 1000, 7 + g);
      series << " " << core::median(values) << " " << ci.low << " " << ci.high;
    }
    series << "\n";
  }
  const fs::path data = fs::path(out_dir) / "fitness.dat";
  const bool log_scale = a.runs.front().fitness_log_scale;
  write_file_atomically(data, series.str());
  std::ostringstream script;
  script << "set terminal png size 960,600\nset output '" << (fs::path(out_dir) / "fitness.png").string() << "'\n"
         << (log_scale ? "set logscale y\n" : "") << "set xlabel 'generation'\nset ylabel 'best fitness (median of runs, 95% CI)'\n"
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
  CLI::App* cmd = app.add_subcommand("stats", "Compare two treatments of runs, tuning or robots, objective by objective (medians, CIs, Mann-Whitney U)");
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
  auto require = std::make_shared<std::string>();
  cmd->add_option("--require", *require,
                  "Compare only runs whose compared individual has this measurement non-zero (chapter 3's champions: "
                  "spans_full_face)");
  auto generation = std::make_shared<std::optional<long>>();
  cmd->add_option("--generation", *generation,
                  "Compare each run's best ever up to generation G (its row of generations.csv): a look part-way "
                  "through the runs")
      ->check(kNonNegative);
  auto at_half_step = std::make_shared<bool>(false);
  cmd->add_flag("--at-half-step", *at_half_step,
                "Walking runs: compare each champion's displacement re-measured at half the time step "
                "(summary.json best_time_step_check), for models whose result depends on the step");
  auto at_converged_step = std::make_shared<bool>(false);
  cmd->add_flag("--at-converged-step", *at_converged_step,
                "Walking runs: compare each champion's displacement at the step its run's search found converged "
                "(summary.json best_step_convergence); a run whose champion has none is refused");
  return [dirs, out, no_plot, layout, require, generation, at_half_step, at_converged_step]() {
    return run_stats(*dirs, *out, *no_plot, *layout, *require, *generation, *at_half_step, *at_converged_step);
  };
}

}  // namespace evovox::cli
