// The C++ runtime against eager PyTorch on the same model and inputs (export round trip), and its errors.
// The fixture models.make_test_model (tests/models/make_test_model.py) writes the model and the golden
// outputs before these tests run.
#include "pace/models/runtime.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>

namespace pace::models {
namespace {

std::string FixtureDir() { return std::string(PACE_BINARY_DIR) + "/test_model"; }

template <typename T>
std::vector<T> ReadRaw(const std::string& name) {
  std::ifstream f(FixtureDir() + "/golden/" + name, std::ios::binary);
  std::vector<char> bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  std::vector<T> out(bytes.size() / sizeof(T));
  std::memcpy(out.data(), bytes.data(), out.size() * sizeof(T));
  return out;
}

std::vector<ForecastInput> GoldenInputs() {
  const std::vector<int8_t> l1 = ReadRaw<int8_t>("level1.i8");
  EXPECT_EQ(l1.size(), 2u * 240 * 240);
  std::vector<ForecastInput> in(2);
  for (int i = 0; i < 2; ++i) {
    in[i].level1 = OccupancyGrid::Filled(240, 240, 0.1f, kUnknown);
    std::copy(l1.begin() + i * 57600, l1.begin() + (i + 1) * 57600, in[i].level1.mutable_cells().begin());
  }
  // The same instructions make_test_model.py encodes: [[3,2,1]] and [[2,4,3],[1,6,2]].
  Instruction a;
  a.direction = Direction::kRight;
  a.severity = 2;
  a.distance = DistanceBin::kShort;
  Instruction b;
  b.direction = Direction::kLeft;
  b.severity = 4;
  b.distance = DistanceBin::kLong;
  Instruction c;
  c.direction = Direction::kStraight;
  c.severity = 6;
  c.distance = DistanceBin::kMedium;
  in[0].instructions = {a};
  in[1].instructions = {b, c};
  return in;
}

std::unique_ptr<ForecasterRuntime> LoadFixture(Precision precision, int max_forward_batch = 4) {
  RuntimeOptions o;
  o.model_dir = FixtureDir() + "/model";
  o.precision = precision;
  o.max_forward_batch = max_forward_batch;
  o.intra_op_threads = 1;
  auto rt = ForecasterRuntime::Load(o);
  EXPECT_TRUE(rt.ok()) << rt.status().ToString();
  return rt.ok() ? *std::move(rt) : nullptr;
}

TEST(RuntimeTest, Fp32MatchesEagerPyTorch) {
  auto rt = LoadFixture(Precision::kFloat32);
  ASSERT_NE(rt, nullptr);
  EXPECT_EQ(rt->info().model_version, "compact/test");
  EXPECT_EQ(rt->info().precision, "fp32");
  StatusOr<std::vector<Forecast>> out = rt->Run(GoldenInputs());
  ASSERT_TRUE(out.ok()) << out.status().ToString();
  ASSERT_EQ(out->size(), 2u);
  const auto classes = ReadRaw<int8_t>("level2.i8");
  const auto conf = ReadRaw<float>("confidence.f32");
  const auto peaks = ReadRaw<float>("subgoal.f32");
  for (int i = 0; i < 2; ++i) {
    const Forecast& f = (*out)[i];
    // Same weights and graph; the only differences are float summation order (oneDNN kernels differ
    // between eager and the frozen channels-last graph), so classes may flip only where two class
    // probabilities tie to ~1e-5.
    size_t mismatched = 0;
    double max_conf_diff = 0;
    for (size_t k = 0; k < 57600; ++k) {
      mismatched += f.level2.cells()[k] != classes[i * 57600 + k];
      max_conf_diff = std::max(max_conf_diff, double(std::fabs(f.cell_confidence[k] - conf[i * 57600 + k])));
    }
    EXPECT_LE(mismatched, 5u) << "input " << i;
    EXPECT_LT(max_conf_diff, 1e-3) << "input " << i;
    EXPECT_NEAR(f.subgoal.x(), peaks[i * 3 + 0], 1e-3);
    EXPECT_NEAR(f.subgoal.y(), peaks[i * 3 + 1], 1e-3);
    EXPECT_NEAR(f.subgoal_confidence, peaks[i * 3 + 2], 1e-3);
    EXPECT_EQ(f.batch_size, 2u);
    EXPECT_TRUE(f.level2.Validate().ok());
  }
}

TEST(RuntimeTest, BatchOfOneEqualsItsRowInABatch) {
  auto rt = LoadFixture(Precision::kFloat32);
  ASSERT_NE(rt, nullptr);
  const auto inputs = GoldenInputs();
  auto both = rt->Run(inputs);
  auto second = rt->Run({inputs[1]});
  ASSERT_TRUE(both.ok() && second.ok());
  EXPECT_NEAR((*both)[1].subgoal.x(), (*second)[0].subgoal.x(), 1e-4);
  EXPECT_NEAR((*both)[1].subgoal.y(), (*second)[0].subgoal.y(), 1e-4);
}

// A batch larger than max_forward_batch runs in chunks; the answers must be those of one forward pass,
// row for row (the network has no batch-coupled layers, so only float summation order may differ).
TEST(RuntimeTest, ChunkedBatchEqualsOneForwardPass) {
  auto chunked = LoadFixture(Precision::kFloat32, /*max_forward_batch=*/2);
  auto whole = LoadFixture(Precision::kFloat32, /*max_forward_batch=*/0);
  ASSERT_NE(chunked, nullptr);
  ASSERT_NE(whole, nullptr);
  const auto golden = GoldenInputs();
  std::vector<ForecastInput> inputs;
  for (int i = 0; i < 5; ++i) inputs.push_back(golden[i % golden.size()]);  // chunks of 2, 2 and 1
  auto a = chunked->Run(inputs);
  auto b = whole->Run(inputs);
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_EQ(a->size(), 5u);
  for (size_t i = 0; i < 5; ++i) {
    EXPECT_EQ((*a)[i].batch_size, 5u);
    EXPECT_NEAR((*a)[i].subgoal.x(), (*b)[i].subgoal.x(), 1e-4) << "row " << i;
    EXPECT_NEAR((*a)[i].subgoal.y(), (*b)[i].subgoal.y(), 1e-4) << "row " << i;
    int differ = 0;
    for (size_t c = 0; c < (*a)[i].level2.cells().size(); ++c)
      differ += (*a)[i].level2.cells()[c] != (*b)[i].level2.cells()[c];
    EXPECT_LE(differ, 5) << "row " << i;  // argmax ties at float precision only
  }
  RuntimeOptions bad;
  bad.max_forward_batch = -1;
  EXPECT_EQ(bad.Validate().message(), "max_forward_batch = -1 must be in 0..256");
}

TEST(RuntimeTest, Bf16AgreesWithFp32OnTheSubgoal) {
  auto rt = LoadFixture(Precision::kBFloat16);
  ASSERT_NE(rt, nullptr);
  EXPECT_EQ(rt->info().precision, "bf16");
  auto out = rt->Run(GoldenInputs());
  ASSERT_TRUE(out.ok()) << out.status().ToString();
  const auto peaks = ReadRaw<float>("subgoal.f32");
  // bf16 keeps 8 bits of mantissa: the heatmap peak value agrees to a few percent.
  EXPECT_NEAR((*out)[0].subgoal_confidence, peaks[2], 0.05);
}

// glibc accepts both settings (an mmap threshold above its 32 MB maximum would be refused); sanitizer
// runtimes replace malloc and refuse mallopt.
TEST(RuntimeTest, AllocatorSettingsAreAccepted) {
#if defined(__GLIBC__) && !defined(__SANITIZE_ADDRESS__)
  EXPECT_TRUE(ConfigureAllocatorForInference());
#else
  GTEST_SKIP() << "not glibc malloc";
#endif
}

TEST(RuntimeTest, BadInputsGiveClearErrors) {
  auto rt = LoadFixture(Precision::kFloat32);
  ASSERT_NE(rt, nullptr);
  ForecastInput in = GoldenInputs()[0];
  in.level1 = OccupancyGrid::Filled(200, 240, 0.1f, kUnknown);
  EXPECT_EQ(rt->Run({in}).status().message(), "input 0: level1: grid: size 200 x 240, expected 240 x 240");
  in = GoldenInputs()[0];
  in.level1 = OccupancyGrid::Filled(240, 240, 0.2f, kUnknown);
  EXPECT_EQ(rt->Run({in}).status().message(), "input 0: level1: grid: resolution_m 0.2, expected 0.1");
  in = GoldenInputs()[0];
  in.level1.mutable_cells()[7] = 5;
  EXPECT_NE(rt->Run({in}).status().message().find("cell 7 (row 0, col 7) has value 5"), std::string::npos);
  in = GoldenInputs()[0];
  in.instructions[0].severity = 9;
  EXPECT_EQ(rt->Run({in}).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(rt->Run({}).status().message(), "batch of 0 inputs; expected 1..256");
}

TEST(RuntimeTest, MissingOrBrokenModelDirectory) {
  RuntimeOptions o;
  o.model_dir = FixtureDir() + "/does-not-exist";
  auto rt = ForecasterRuntime::Load(o);
  ASSERT_FALSE(rt.ok());
  EXPECT_EQ(rt.status().code(), StatusCode::kNotFound);
  o.intra_op_threads = 0;
  EXPECT_EQ(ForecasterRuntime::Load(o).status().message(), "intra_op_threads = 0 must be in 1..256");
  // model.json whose fields have the wrong types: DATA_LOSS naming the file, not an exception.
  const std::string dir = ::testing::TempDir() + "/wrong-types-model";
  std::filesystem::create_directories(dir);
  std::ofstream(dir + "/model.json") << R"({"name": {"a": 1}, "version": [3], "parameters": "many"})";
  o.intra_op_threads = 1;
  o.model_dir = dir;
  auto wrong = ForecasterRuntime::Load(o);
  ASSERT_FALSE(wrong.ok());
  EXPECT_EQ(wrong.status().code(), StatusCode::kDataLoss);
  EXPECT_NE(wrong.status().message().find("lacks name or version"), std::string::npos)
      << wrong.status().message();
}

TEST(RuntimeTest, TheShippedModelLoadsAndAnswers) {
  // models/weights/compact is what pace-server loads by default: it must load with this runtime and give a
  // well-formed answer (its quality is measured by pace-eval-forecast, not here).
  RuntimeOptions o;
  o.model_dir = std::string(PACE_SOURCE_DIR) + "/models/weights/compact";
  o.intra_op_threads = 1;
  auto rt = ForecasterRuntime::Load(o);
  ASSERT_TRUE(rt.ok()) << rt.status().ToString();
  EXPECT_EQ((*rt)->info().name, "compact");
  auto out = (*rt)->Run(GoldenInputs());
  ASSERT_TRUE(out.ok()) << out.status().ToString();
  EXPECT_TRUE((*out)[0].level2.Validate().ok());
  EXPECT_GE((*out)[0].subgoal_confidence, 0.0f);
  EXPECT_LE((*out)[0].subgoal_confidence, 1.0f);
}

TEST(HeatmapPeakTest, ParabolaRefinementOnAHandMadeMap) {
  // 5 x 5 map, peak at row 2, col 2 (value 1); left neighbour 0.5, right 0.25: offset along x =
  // (a - c) / (2 (a - 2b + c)) = (0.5 - 0.25) / (2 (0.5 - 2 + 0.25)) = 0.25 / -2.5 = -0.1 cell.
  // Centre of col 2 at 0.1 m / cell in a 5-wide grid: (2 + 0.5 - 2.5) * 0.1 = 0; so x = -0.01 m, y = 0.
  std::vector<float> h(25, 0.0f);
  h[12] = 1.0f;
  h[11] = 0.5f;
  h[13] = 0.25f;
  HeatmapPeak p = FindHeatmapPeak(h.data(), 5, 5, 0.1f);
  EXPECT_NEAR(p.point_m.x(), -0.01, 1e-9);
  EXPECT_NEAR(p.point_m.y(), 0.0, 1e-9);
  EXPECT_EQ(p.value, 1.0f);
}

}  // namespace
}  // namespace pace::models
