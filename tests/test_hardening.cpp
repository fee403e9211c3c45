// Inputs that once crashed, hung or silently corrupted a run (tests/fuzz-cases/), and the classes
// of input they stand for. Every one must end with exit 2 and a message naming the file and
// what in it is wrong, and must leave the files it was given as they were.

#include <gtest/gtest.h>

#include "support/cli.h"
#include "support/files.h"

#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

namespace {

namespace fs = std::filesystem;
using evovox::test::run_cli;

const fs::path kCases = fs::path(EVOVOX_SOURCE_DIR) / "tests" / "fuzz-cases";

void write_text(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

// The command ends with exit 2 and its message contains `expected`.
void expect_refused(const std::string& command, const std::string& expected) {
  const auto r = run_cli(command);
  EXPECT_EQ(r.exit_code, 2) << command << "\n" << r.output;
  EXPECT_NE(r.output.find(expected), std::string::npos) << command << "\n" << r.output;
}

std::string deep_array(std::size_t depth) { return std::string(depth, '[') + std::string(depth, ']'); }

// A copy of a run directory of tests/fuzz-cases, so the test may resume it.
fs::path copy_run(const std::string& name) {
  const fs::path dir = evovox::test::fresh_directory("hardening-" + name);
  fs::copy(kCases / name, dir, fs::copy_options::recursive);
  return dir;
}

struct RunCase {
  std::string name;     // directory under tests/fuzz-cases
  std::string command;  // tune or robot
  std::vector<std::string> expected;  // in the message, besides the checkpoint's path
};

std::ostream& operator<<(std::ostream& out, const RunCase& c) { return out << c.name; }

class DamagedRun : public ::testing::TestWithParam<RunCase> {};

TEST_P(DamagedRun, ResumeRefusesTheCheckpointAndKeepsIt) {
  const RunCase& c = GetParam();
  const fs::path dir = copy_run(c.name);
  // (A gradient run has no generations.csv.)
  const auto read_if_there = [](const fs::path& p) { return fs::exists(p) ? evovox::test::read_file(p) : std::string(); };
  const std::string checkpoint_before = evovox::test::read_file(dir / "checkpoint.json");
  const std::string history_before = read_if_there(dir / "generations.csv");
  const auto r = run_cli(c.command + " --resume " + dir.string() + " --quiet");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  // The checkpoint is the file named first: not the config.json beside it.
  EXPECT_NE(r.output.find("error: " + (dir / "checkpoint.json").string() + ": "), std::string::npos) << r.output;
  for (const std::string& word : c.expected) EXPECT_NE(r.output.find(word), std::string::npos) << word << "\n" << r.output;
  EXPECT_EQ(r.output.find("json.exception"), std::string::npos) << "the library's raw text: " << r.output;
  // No lost work: the refused run is left as it was.
  EXPECT_EQ(evovox::test::read_file(dir / "checkpoint.json"), checkpoint_before);
  EXPECT_EQ(read_if_there(dir / "generations.csv"), history_before);
}

INSTANTIATE_TEST_SUITE_P(
    FuzzCases, DamagedRun,
    ::testing::Values(
        // genome 'inputs' disagrees with its input nodes
        RunCase{"r1_inputs50", "tune", {"genome", "input"}}, RunCase{"r1_inputs3", "tune", {"genome", "output"}},
        // config.json 'inputs' shortened: the genomes no longer fit the run
        RunCase{"r2_cfg_inputs", "tune", {"/engine/population/0/genome", "inputs"}},
        RunCase{"r3_nooutput", "tune", {"genome", "output nodes"}},
        RunCase{"r4_emptyhist", "tune", {"/history", "holds 0 generations"}},
        RunCase{"r4_emptyhist_robot", "robot", {"/history", "holds 0 generations"}},
        RunCase{"r5_direct_genes", "tune", {"genes", "this grid needs 32"}},
        RunCase{"r6_neggen", "tune", {"/engine/generation", "out of range"}},
        RunCase{"r14_ids", "tune", {"genome", "id"}}, RunCase{"r15_direct_null", "tune", {"/best/genome/genes/3", "null"}},
        // an evolution-strategy checkpoint's age is an object: the library's raw text once, after
        // the run's config.json's name (the wrong file)
        RunCase{"r17_es_age", "robot", {"corrupt checkpoint: field '/engine/population/2/body_age'", "must be number"}},
        // a finished gradient start with its continuous design but an empty discrete one: taken
        // for a failed start, the run ended "failed: no start produced a design" without a file
        RunCase{"r18_gradient_start", "tune", {"finished_starts[0]: start 0 has a continuous design without a discrete one"}}),
    [](const auto& info) { return info.param.name; });

TEST(DamagedRun, DeeplyNestedCheckpointIsRefused) {
  const fs::path dir = copy_run("r4_emptyhist");
  write_text(dir / "checkpoint.json",
             R"({"format": "evovox-checkpoint", "encoding": "cppn", "engine": )" + deep_array(200000) + "}");
  const auto r = run_cli("tune --resume " + dir.string() + " --quiet");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("checkpoint.json: malformed JSON: nested deeper than"), std::string::npos) << r.output;
}

// A sweep over the checkpoint's counters: every field the engine trusts, set out of range.
struct CounterEdit {
  std::string pointer;
  std::string value;
  std::string expected;  // in the message: the field (the genome's, for a genome's invariants)
};

std::ostream& operator<<(std::ostream& out, const CounterEdit& e) { return out << e.pointer << "=" << e.value; }

class CheckpointCounter : public ::testing::TestWithParam<CounterEdit> {};

TEST_P(CheckpointCounter, OutOfRangeIsExit2NamingTheField) {
  const CounterEdit& edit = GetParam();
  // A healthy finished run to damage: three generations of a small part.
  // One directory per case: ctest runs the cases in parallel.
  std::string name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
  for (char& ch : name) {
    if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
  }
  const fs::path dir = evovox::test::fresh_directory("hardening-counter-" + name);
  ASSERT_EQ(run_cli("tune --shape 8x4 --modes 3 --population 6 --generations 3 --threads 1 --quiet --out " + dir.string())
                .exit_code,
            0);
  const std::string script = "import json,sys\n"
                             "p=sys.argv[1]; d=json.load(open(p))\n"
                             "ptr=[int(k) if k.isdigit() else k for k in sys.argv[2].strip('/').split('/')]\n"
                             "o=d\n"
                             "for k in ptr[:-1]: o=o[k]\n"
                             "o[ptr[-1]]=json.loads(sys.argv[3])\n"
                             "json.dump(d,open(p,'w'))\n";
  write_text(dir / "edit.py", script);
  ASSERT_EQ(std::system(("python3 " + (dir / "edit.py").string() + " " + (dir / "checkpoint.json").string() + " '" +
                         edit.pointer + "' '" + edit.value + "'")
                            .c_str()),
            0);
  const auto r = run_cli("tune --resume " + dir.string() + " --generations 4 --quiet");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("checkpoint.json"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(edit.expected), std::string::npos) << r.output;
}

INSTANTIATE_TEST_SUITE_P(
    Fields, CheckpointCounter,
    ::testing::Values(
        CounterEdit{"/engine/generation", "-3", "field '/engine/generation' = -3 is out of range"},
        CounterEdit{"/engine/generation", "4294967304", "field '/engine/generation' = 4294967304 is out of range"},
        CounterEdit{"/engine/next_node_id", "2", "field '/engine/next_node_id': 2 but a genome uses node id"},
        CounterEdit{"/engine/next_innovation", "0", "field '/engine/next_innovation': 0 but a genome uses innovation"},
        CounterEdit{"/engine/threshold", "-1", "field '/engine/threshold' = -1"},
        CounterEdit{"/engine/population/0/fitness", "\"x\"", "field '/engine/population/0/fitness' must be a number"},
        CounterEdit{"/engine/population/2/genome/connections/0/weight", "null",
                    "field '/engine/population/2/genome': connections[0].weight must be a number, not null"},
        CounterEdit{"/engine/population/1/genome/connections/0/to", "0",
                    "field '/engine/population/1/genome': not a valid genome: connection 0 feeds input node 0"},
        CounterEdit{"/engine/population/1/genome/nodes/0/kind", "\"hidden\"",
                    "field '/engine/population/1/genome': not a valid genome: node 0 must be an input"},
        CounterEdit{"/engine/species/0/id", "-1", "field '/engine/species/0/id' = -1 is out of range"},
        CounterEdit{"/history/1/generation", "7", "field '/history/1/generation' = 7 is out of range"},
        CounterEdit{"/history/2/evaluations", "1", "field '/history/2/evaluations' = 1 is out of range"},
        CounterEdit{"/best/generation", "3", "field '/best/generation' = 3 is out of range"}));

struct FileCase {
  std::string file;       // under tests/fuzz-cases
  std::string command;    // FILE stands for the file's path
  std::string expected;   // in the message, after the file's path
};

std::ostream& operator<<(std::ostream& out, const FileCase& c) { return out << c.file; }

class DamagedFile : public ::testing::TestWithParam<FileCase> {};

TEST_P(DamagedFile, IsExit2NamingTheFile) {
  const FileCase& c = GetParam();
  std::string command = c.command;
  const std::string path = (kCases / c.file).string();
  command.replace(command.find("FILE"), 4, path);
  const auto r = run_cli(command);
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find(path + ": " + c.expected), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("json.exception"), std::string::npos) << r.output;
}

INSTANTIATE_TEST_SUITE_P(
    FuzzCases, DamagedFile,
    ::testing::Values(
        FileCase{"r8_obj_index.obj", "voxelize FILE", "face 2 names a vertex outside"},
        FileCase{"r8_obj_tri_index.obj", "voxelize FILE", "face 2 names a vertex outside"},
        FileCase{"r8_obj_negative.obj", "voxelize FILE", "cannot voxelise"},
        FileCase{"r9_ply.ply", "voxelize FILE", "PLY header has a 'property' line before any 'element'"},
        FileCase{"r10_inf.stl", "voxelize FILE", "vertex 1 has a coordinate that is not a finite number"},
        FileCase{"r10_nan.stl", "voxelize FILE", "vertex 1 has a coordinate that is not a finite number"},
        FileCase{"r10_nan_ascii.stl", "voxelize FILE", "cannot read"},
        FileCase{"r11_off_neg.off", "voxelize FILE", "vertex count = '-99' is not a count"},
        FileCase{"r11_off_huge.off", "voxelize FILE", "face count = 1000000000, more than a file of"},
        FileCase{"r12_layout_1e400.json", "modes --layout FILE", "malformed JSON: number overflow"},
        FileCase{"r13_lib_name.json", "modes --shape 4x2 --materials FILE", "field '/name': type must be string"},
        FileCase{"r13_lib_source.json", "modes --shape 4x2 --materials FILE", "field '/materials/0/source': type must be string"}),
    [](const auto& info) {
      std::string name = info.param.file;
      for (char& ch : name) {
        if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
      }
      return name;
    });

TEST(DamagedFile, DeeplyNestedTargetsAreRefused) {
  const fs::path dir = evovox::test::fresh_directory("hardening-deep");
  write_text(dir / "targets.json", deep_array(200000));
  const auto r = run_cli("profile --shape 8x4 --modes 3 --targets " + (dir / "targets.json").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("targets.json: malformed JSON: nested deeper than 64"), std::string::npos) << r.output;
}

TEST(DamagedFile, IntegersNeverWrap) {
  const fs::path dir = evovox::test::fresh_directory("hardening-wrap");
  write_text(dir / "layout.json",
             R"({"format": "evovox-layout", "size": [4294967304, 1, 1], "voxel_size_m": 0.001, "materials": "paper-two",
                 "layers": [["11111111"]]})");
  expect_refused("modes --layout " + (dir / "layout.json").string(), "field 'size[0]' = 4294967304 is out of range");
  write_text(dir / "config.json", R"({"population": 4294967304})");
  expect_refused("tune --config " + (dir / "config.json").string() + " --out " + (dir / "run").string(), "field 'population' = 4294967304 is out of range");
  EXPECT_FALSE(fs::exists(dir / "run"));
}

TEST(DamagedFile, DenormalNumbersInARunAreNumbers) {
  // 1e-320 is a double (below the normal range); stats reads it instead of failing on it.
  const fs::path dir = evovox::test::fresh_directory("hardening-denormal");
  for (const std::string run : {"a", "b"}) {
    ASSERT_EQ(run_cli("tune --shape 8x4 --modes 3 --population 6 --generations 3 --threads 1 --quiet --seed " +
                      std::string(run == "a" ? "1" : "2") + " --out " + (dir / run).string())
                  .exit_code,
              0);
  }
  std::string csv = evovox::test::read_file(dir / "a" / "generations.csv");
  const auto second_row = csv.find('\n', csv.find('\n') + 1) + 1;
  const auto cell = csv.find(',', csv.find(',', second_row) + 1) + 1;  // third column of the second data row
  csv.replace(cell, csv.find(',', cell) - cell, "1e-320");
  write_text(dir / "a" / "generations.csv", csv);
  const auto r = run_cli("stats " + (dir / "a").string() + " " + (dir / "b").string() + " --no-plot");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  // The damaged run of the fuzz cases predates the summary's objectives: a clear refusal.
  const auto old = run_cli("stats " + (kCases / "r16_stats" / "a").string() + " " + (dir / "b").string() + " --no-plot");
  EXPECT_EQ(old.exit_code, 2) << old.output;
  EXPECT_NE(old.output.find("summary.json: names no objectives"), std::string::npos) << old.output;
}

TEST(InputFiles, OnlyRegularFilesAreRead) {
  const fs::path dir = evovox::test::fresh_directory("hardening-special");
  // A FIFO, /dev/zero behind a .toml name, a symlink loop: refused without reading, no run started.
  ASSERT_EQ(::mkfifo((dir / "fifo.json").c_str(), 0600), 0);
  fs::create_symlink("/dev/zero", dir / "zero.toml");
  fs::create_symlink(dir / "loop-b.json", dir / "loop-a.json");
  fs::create_symlink(dir / "loop-a.json", dir / "loop-b.json");
  expect_refused("modes --layout " + (dir / "fifo.json").string(), "fifo.json: not a regular file");
  expect_refused("tune --config " + (dir / "zero.toml").string() + " --out " + (dir / "run").string(), "zero.toml: not a regular file");
  EXPECT_FALSE(fs::exists(dir / "run"));
  expect_refused("modes --layout " + (dir / "loop-a.json").string(), "loop-a.json");
}

}  // namespace

namespace {

const std::string kSmallRun = "tune --shape 8x4 --modes 3 --population 6 --generations 3 --threads 1 --quiet";

TEST(RunDirectory, ADirectoryInUseIsRefused) {
  const fs::path dir = evovox::test::fresh_directory("hardening-lock");
  // Another process holds the run's lock (as a running evovox does).
  const int fd = ::open((dir / ".evovox.lock").c_str(), O_RDWR | O_CREAT, 0644);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::flock(fd, LOCK_EX | LOCK_NB), 0);
  expect_refused(kSmallRun + " --out " + dir.string(), dir.string() + ": in use by another evovox process");
  EXPECT_FALSE(fs::exists(dir / "config.json"));
  ::close(fd);  // released: the same command now runs
  const auto r = run_cli(kSmallRun + " --out " + dir.string());
  EXPECT_EQ(r.exit_code, 0) << r.output;
  // A resume of a directory in use is refused too.
  const int again = ::open((dir / ".evovox.lock").c_str(), O_RDWR);
  ASSERT_EQ(::flock(again, LOCK_EX | LOCK_NB), 0);
  expect_refused("tune --resume " + dir.string() + " --quiet", "in use by another evovox process");
  ::close(again);
}

TEST(RunDirectory, ResumeNeedsACheckpointAndEnoughGenerations) {
  const fs::path dir = evovox::test::fresh_directory("hardening-resume");
  ASSERT_EQ(run_cli(kSmallRun + " --out " + dir.string()).exit_code, 0);
  const std::string checkpoint = evovox::test::read_file(dir / "checkpoint.json");
  expect_refused("tune --resume " + dir.string() + " --generations 2 --quiet", "--generations 2 is below the 3 generations");
  // A setting other than how the run executes would be ignored: refused, the run left as it was.
  expect_refused("tune --resume " + dir.string() + " --modes 5 --quiet",
                 "--modes: a resumed run keeps the settings it was started with (" + (dir / "config.json").string() + ")");
  expect_refused("tune --resume " + dir.string() + " --config " + (dir / "config.json").string() + " --quiet",
                 "--config: a resumed run keeps its settings and directory");
  EXPECT_EQ(evovox::test::read_file(dir / "checkpoint.json"), checkpoint);
  EXPECT_EQ(run_cli("tune --resume " + dir.string() + " --generations 3 --quiet").exit_code, 0);
  // Without a checkpoint there is nothing to resume: an error, not a silent new run.
  fs::remove(dir / "checkpoint.json");
  expect_refused("tune --resume " + dir.string() + " --quiet", "checkpoint.json: no checkpoint to resume from");
  EXPECT_FALSE(fs::exists(dir / "checkpoint.json"));
  // The same for robots and for the gradient method.
  const fs::path robot = evovox::test::fresh_directory("hardening-resume-robot");
  write_text(robot / "config.json", "{}");
  expect_refused("robot --resume " + robot.string() + " --quiet", "no checkpoint to resume from");
  const fs::path design = evovox::test::fresh_directory("hardening-resume-gradient");
  ASSERT_EQ(run_cli("tune --method gradient --shape 8x4 --modes 3 --budget 60 --starts 1 --threads 1 --quiet --out " +
                    design.string())
                .exit_code,
            0);
  fs::remove(design / "checkpoint.json");
  expect_refused("tune --resume " + design.string() + " --quiet", "no checkpoint to resume from");
}

TEST(RunDirectory, LeftoversOfAKilledWriterAreRemoved) {
  const fs::path dir = evovox::test::fresh_directory("hardening-stale");
  ASSERT_EQ(run_cli(kSmallRun + " --out " + dir.string()).exit_code, 0);
  write_text(dir / "checkpoint.json.tmp.999999", "half a checkpoint");
  write_text(dir / "best_modes" / "mode_01.png.tmp", "half a picture");
  write_text(dir / "notes.txt", "the user's own file");
  ASSERT_EQ(run_cli("tune --resume " + dir.string() + " --generations 4 --quiet").exit_code, 0);
  EXPECT_FALSE(fs::exists(dir / "checkpoint.json.tmp.999999"));
  EXPECT_FALSE(fs::exists(dir / "best_modes" / "mode_01.png.tmp"));
  EXPECT_TRUE(fs::exists(dir / "notes.txt"));
}

TEST(RunDirectory, AnUnwritableOutputIsExit2) {
  // /proc refuses new directories even to root (CI may run as root, which ignores permissions).
  expect_refused(kSmallRun + " --out /proc/evovox-hardening-test", "/proc/evovox-hardening-test: cannot create the output directory");
  expect_refused("robot --shape 3x3x3 --generations 1 --population 2 --quiet --out /proc/evovox-hardening-robot", "cannot create the output directory");
  // The same for every command's outputs.
  expect_refused("export " + (kCases.parent_path() / "fuzz-corpus" / "layout" / "beam.json").string() +
                     " --format stl --out /proc/evovox-hardening-export/part",
                 "/proc/evovox-hardening-export: cannot create the output directory");
  expect_refused("modes --shape 8x2 --modes 2 --pictures /proc/evovox-hardening-pictures",
                 "/proc/evovox-hardening-pictures: cannot create the output directory");
}

}  // namespace

namespace {

TEST(Export, NoOutputReplacesAnother) {
  const fs::path dir = evovox::test::fresh_directory("hardening-export");
  // Two materials whose names sanitise to the same file name.
  write_text(dir / "lib.json", R"({"name": "clash", "materials": [
    {"name": "soft resin", "youngs_modulus_pa": 1e6, "poisson_ratio": 0.3, "density_kg_per_m3": 1000},
    {"name": "soft_resin", "youngs_modulus_pa": 1e9, "poisson_ratio": 0.3, "density_kg_per_m3": 1200}]})");
  write_text(dir / "part.json",
             R"({"format": "evovox-layout", "size": [4, 2, 1], "voxel_size_m": 0.001, "layers": [["1122", "1122"]]})");
  const std::string base = "export " + (dir / "part.json").string() + " --materials " + (dir / "lib.json").string();
  auto r = run_cli(base + " --format stl --check --out " + (dir / "p").string());
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(fs::exists(dir / "p_soft_resin-1.stl"));
  EXPECT_TRUE(fs::exists(dir / "p_soft_resin-2.stl"));
  // A second export into the same files needs --force.
  r = run_cli(base + " --format stl --out " + (dir / "p").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("p_soft_resin-1.stl: exists; pass --force"), std::string::npos) << r.output;
  EXPECT_EQ(run_cli(base + " --format stl --force --out " + (dir / "p").string()).exit_code, 0);
  // The input is never an output.
  const std::string before = evovox::test::read_file(dir / "part.json");
  expect_refused(base + " --format json --force --out " + (dir / "part").string(), "part.json: is the input layout");
  EXPECT_EQ(evovox::test::read_file(dir / "part.json"), before);
}

TEST(Modes, MoreModesThanTheModelHasIsAValidationError) {
  expect_refused("modes --shape 1x1 --modes 20", "modes = 20 is more than this model has: 10 free degrees of freedom give at most 9 modes");
  expect_refused("modes --shape 2x1 --modes 26 --clamp none", "26 free degrees of freedom give at most 25 modes");
  // A tuning run skips the rigid-body modes of an unclamped part: they count against the dofs.
  expect_refused("profile --shape 2x1 --modes 23 --clamp none", "after its 3 rigid-body modes");
}

}  // namespace

namespace {

TEST(BoundedWork, EndlessOrHugeRunsAreRefusedUpFront) {
  // A near-zero actuation frequency or a huge settle time: years of simulated time.
  expect_refused("robot --frequency 1e-300 --generations 1 --population 2 --out " +
                   evovox::test::fresh_directory("hardening-freq").string(), "s of simulated time, more than the 600 s allowed");
  expect_refused("robot --settle 4e9 --generations 1 --population 2 --out " +
              evovox::test::fresh_directory("hardening-settle").string(), "settle_time_s must lie in 0..600 s");
  expect_refused("robot --shape 1000x1000x10 --out " + evovox::test::fresh_directory("hardening-robot-size").string(), "more than the 65536 (e.g. 40x40x40) a robot may have");
  // Settings files bypass the option checks: their ranges are checked too.
  const fs::path dir = evovox::test::fresh_directory("hardening-settings");
  write_text(dir / "config.json", R"({"generations": 2000000000})");
  expect_refused("tune --config " + (dir / "config.json").string() + " --out " + (dir / "run").string(), "generations = 2000000000 is outside the allowed range 1..1000000");
}

TEST(BoundedWork, AModelLargerThanTheMemoryIsRefusedBeforeAllocating) {
  // 256 million elements: refused before the mesh exists; so is a model under the element
  // limit whose estimate exceeds the memory given.
  expect_refused("modes --shape 16000x16000", "the modal model would have 256000000 Q8 elements, more than the 131072 allowed");
  // 131072 H20 elements: about 99 GiB, more than a machine of this class has.
  expect_refused("tune --shape 64x64x32 --threads 1 --out " + evovox::test::fresh_directory("hardening-memory-3d").string(), "each with the modal model of 131072 voxels, needs about");
  // --max-memory counts every thread's model.
  // On resume too (the limit never changes a result, so it may differ from the run's).
  const fs::path run = evovox::test::fresh_directory("hardening-memory-resume");
  ASSERT_EQ(run_cli(kSmallRun + " --out " + run.string()).exit_code, 0);
  expect_refused("tune --resume " + run.string() + " --generations 4 --max-memory 0.000001 --quiet",
                 "allowed by --max-memory");
  expect_refused("tune --shape 60x18x9 --threads 2 --max-memory 4 --out " +
                     evovox::test::fresh_directory("hardening-memory").string(),
                 "2 thread(s), each with the modal model of 9720 voxels, needs about 6.2 GiB, more than the 4.0 GiB "
                 "allowed by --max-memory");
}

}  // namespace

namespace {

// Found by scripts/fuzz.py against the sanitizer build (docs/hardening.md).
TEST(FuzzFindings, AConfigEditedUnderItsCheckpointIsRefused) {
  // config.json asks for 10 modes, the checkpoint's evaluations have 3: a heap overflow once.
  const fs::path dir = evovox::test::fresh_directory("hardening-config-edit");
  ASSERT_EQ(run_cli(kSmallRun + " --out " + dir.string()).exit_code, 0);
  std::string config = evovox::test::read_file(dir / "config.json");
  config.replace(config.find("\"modes\": 3"), 10, "\"modes\": 10");
  write_text(dir / "config.json", config);
  expect_refused("tune --resume " + dir.string() + " --generations 4 --quiet",
                 "checkpoint.json: field '/history/0/best_objectives' holds 3 values but the resonance task of this run's "
                 "config.json has 10");
}

TEST(FuzzFindings, AnUnmeetableMassLimitIsAnInputError) {
  expect_refused("tune --shape 8x4 --modes 3 --max-mass 1e-9 --generations 2 --population 4 --out " +
                     evovox::test::fresh_directory("hardening-mass").string(),
                 "is below the lightest layout's mass");
}

TEST(FuzzFindings, ARunWithoutAValidIndividualNamesItsSettings) {
  // 10 m voxels: no robot survives; the failure (exit 1, a computation) names the settings file.
  const fs::path dir = evovox::test::fresh_directory("hardening-no-robot");
  write_text(dir / "robot.json", R"({"voxel_size_m": 10.0})");
  const auto r = run_cli("robot --config " + (dir / "robot.json").string() +
                         " --generations 1 --population 2 --threads 1 --quiet --out " + (dir / "run").string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find((dir / "robot.json").string() + ": no valid robot was found"), std::string::npos) << r.output;
}

TEST(FuzzFindings, ShapesWhosePairsNeverSettleNameTheirFile) {
  // Three points and a corrupted modal constant: measured mode 4 pairs with model mode 7 (38 %
  // apart), the fit moves the materials, the calibrated model pairs four modes, the next fit five
  // again. A status (exit 1) that said which file only inside the report once; no library.
  const fs::path dir = evovox::test::fresh_directory("hardening-pairs-moving");
  const std::string shapes = (kCases / "r19_shapes_pairs_moving.csv").string();
  const auto r = run_cli("calibrate --layout " + std::string(EVOVOX_SOURCE_DIR) + "/tests/fuzz-corpus/layout/beam.json --shapes " +
                         shapes + " --fit E --out " + (dir / "out.json").string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("evovox: calibration pairs_moving: " + shapes + ": after 3 fits"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "out.json"));
}

TEST(FuzzFindings, TinyModelsAreSolvedExactly) {
  // A few elements: every mode the model has converges (they did not, refined from Lanczos).
  for (const std::string args : {"--shape 1x1 --modes 9", "--shape 2x1 --modes 25 --clamp none", "--shape 1x4 --modes 3"}) {
    const auto r = run_cli("modes " + args);
    EXPECT_EQ(r.exit_code, 0) << args << "\n" << r.output;
    EXPECT_NE(r.output.find("status: converged"), std::string::npos) << args << "\n" << r.output;
  }
}

}  // namespace
