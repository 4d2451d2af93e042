// The project's bad-input suite at the command line (issue 11): each case runs the `msvio`
// binary on a damaged dataset, configuration or output folder and checks the exit code, that
// stderr names the file, line or field, that the outputs are complete and valid or absent,
// and that no signal ended the process. Datasets: copies of the static EuRoC excerpt (never
// initializes) and of a short rendered room flight (initializes at ~0.9 s).
#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <sstream>
#include <string>
#include <vector>

#include "cli_test_util.h"
#include "msvio/io/sensor_yaml.h"
#include "msvio/sim/dataset.h"

namespace msvio {
namespace {

using namespace msvio::test;

constexpr Timestamp kT0 = 1'000'000'000;  // the simulator's time origin [ns]

class CliBadInput : public ::testing::Test {
 protected:
  void SetUp() override {
    work_ = fs::path(MSVIO_BINARY_DIR) / "test_data" /
            (std::string("cli_bad_input_") + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(work_);
    fs::create_directories(work_);
  }

  /// A copy of the static EuRoC excerpt (cam0 and imu0 only).
  fs::path staticCopy(const std::string& name) const {
    const fs::path dst = work_ / name;
    linkCopy("../shared/data/euroc_v101_static", dst);
    fs::remove_all(dst / "mav0/cam1");
    return dst;
  }

  /// A rendered 3.5 s room flight (cam0 only), rendered once per test.
  fs::path flight() {
    const fs::path dir = work_ / "flight";
    if (fs::exists(dir / "mav0/imu0/data.csv")) return dir;
    auto scenario = sim::loadScenario("scenarios/euroc_room.yaml");
    EXPECT_TRUE(scenario.ok()) << scenario.status().message();
    scenario->opts.duration_s = 3.5;
    scenario->opts.landmarks.enabled = false;
    scenario->cameras.resize(1);
    scenario->depth.clear();
    auto stats = sim::writeSimDataset(*scenario, dir.string());
    EXPECT_TRUE(stats.ok()) << stats.status().message();
    return dir;
  }
  fs::path flightCopy(const std::string& name) { return linkCopy(flight(), work_ / name); }

  /// `msvio run` on `dataset` into work_/<name>_out; logs next to it.
  Exec run(const fs::path& dataset, const std::string& name, std::vector<std::string> extra = {},
           const SpawnOptions& opt = {}) {
    std::vector<std::string> args = {"run", "--quiet", "--dataset", dataset.string(), "--out", out(name).string()};
    args.insert(args.end(), extra.begin(), extra.end());
    Exec e = runMsvio(args, (work_ / name).string(), opt);
    EXPECT_EQ(e.signal, 0) << name << ": ended by signal " << e.signal << "\n" << e.err;
    return e;
  }
  fs::path out(const std::string& name) const { return work_ / (name + "_out"); }

  fs::path work_;
};

// --- a Kalibr calibration instead of the dataset's sensor.yaml ----------------------------------

// `--kalibr-camchain` replaces the dataset's camera calibration (issue 10: the rig from Kalibr
// files at the command line): the run uses it — summary.json reports it as the source and its
// time shift and extrinsic as the calibration used — and a missing or wrong file is refused
// with exit 2 before anything is written.
TEST_F(CliBadInput, KalibrCalibrationReplacesTheDatasetsOrIsRefused) {
  const fs::path dir = flightCopy("kalibr");
  auto cam = readCameraSensorYaml((dir / "mav0/cam0/sensor.yaml").string());
  ASSERT_TRUE(cam.ok()) << cam.status().message();
  // The simulator's IMU is the body frame, so T_cam_imu = T_bc⁻¹; a 2 ms time shift on top.
  const Eigen::Matrix4d T_ci = cam->T_bc.inverse().matrix();
  std::ostringstream y;
  y.precision(17);
  y << "cam0:\n  T_cam_imu:\n";
  for (int r = 0; r < 4; ++r) y << "  - [" << T_ci(r, 0) << ", " << T_ci(r, 1) << ", " << T_ci(r, 2) << ", " << T_ci(r, 3) << "]\n";
  y << "  camera_model: pinhole\n  distortion_model: radtan\n  distortion_coeffs: [" << cam->distortion_coeffs[0] << ", "
    << cam->distortion_coeffs[1] << ", " << cam->distortion_coeffs[2] << ", " << cam->distortion_coeffs[3]
    << "]\n  intrinsics: [" << cam->fx << ", " << cam->fy << ", " << cam->cx << ", " << cam->cy << "]\n  resolution: ["
    << cam->width << ", " << cam->height << "]\n  timeshift_cam_imu: 0.002\n";
  const fs::path camchain = work_ / "camchain.yaml";
  writeLines(camchain, {y.str()});
  Exec e = run(dir, "kalibr", {"--kalibr-camchain", camchain.string()});
  ASSERT_EQ(e.code, 0) << e.err;
  const auto summary = expectValidRun(out("kalibr"));
  EXPECT_EQ(summary["calibration_source"], "kalibr " + camchain.string());
  EXPECT_NEAR(summary["calibration"][0]["time_offset_s"].get<double>(), 0.002, 1e-12);
  // Changes are reported against the calibration the run was given (here the camchain's).
  EXPECT_NEAR(summary["calibration"][0]["change_time_offset_ms"].get<double>(), 0.0, 1e-9);
  EXPECT_LT(summary["calibration"][0]["change_translation_m"].get<double>(), 1e-12);
  EXPECT_GT(summary["keyframes_published"].get<int>(), 0);

  e = run(dir, "kalibr_missing", {"--kalibr-camchain", (work_ / "nope.yaml").string()});
  EXPECT_EQ(e.code, 2);
  EXPECT_NE(e.err.find("nope.yaml"), std::string::npos) << e.err;
  expectNoOutputs(out("kalibr_missing"));
  writeLines(work_ / "bad.yaml", {"cam0:\n  camera_model: pinhole\n"});
  e = run(dir, "kalibr_bad", {"--kalibr-camchain", (work_ / "bad.yaml").string()});
  EXPECT_EQ(e.code, 2);
  EXPECT_NE(e.err.find("bad.yaml:2: required key 'intrinsics' is missing"), std::string::npos) << e.err;
  expectNoOutputs(out("kalibr_bad"));
  e = run(dir, "kalibr_imu_alone", {"--kalibr-imu", camchain.string()});
  EXPECT_EQ(e.code, 2);
  expectNoOutputs(out("kalibr_imu_alone"));
}

// --- streams that give no state ---------------------------------------------------------------

TEST_F(CliBadInput, HeaderOnlyOrEmptyImuCsv) {
  const fs::path header_only = staticCopy("imu_header_only");
  const auto rows = readLines(header_only / "mav0/imu0/data.csv");
  writeLines(header_only / "mav0/imu0/data.csv", {rows.front()});
  Exec e = run(header_only, "imu_header_only");
  EXPECT_EQ(e.code, 2) << e.err;
  EXPECT_NE(e.err.find("imu0/data.csv: no IMU samples (0 data rows read)"), std::string::npos) << e.err;
  expectNoOutputs(out("imu_header_only"));

  const fs::path empty = staticCopy("imu_empty");
  writeLines(empty / "mav0/imu0/data.csv", {});
  e = run(empty, "imu_empty");
  EXPECT_EQ(e.code, 2) << e.err;
  EXPECT_NE(e.err.find("imu0/data.csv"), std::string::npos) << e.err;
  expectNoOutputs(out("imu_empty"));
}

TEST_F(CliBadInput, HeaderOnlyCameraCsv) {
  const fs::path dir = staticCopy("cam_header_only");
  const auto rows = readLines(dir / "mav0/cam0/data.csv");
  writeLines(dir / "mav0/cam0/data.csv", {rows.front()});
  const Exec e = run(dir, "cam_header_only");
  EXPECT_EQ(e.code, 2) << e.err;
  EXPECT_NE(e.err.find("cam0/data.csv: no images (0 data rows read)"), std::string::npos) << e.err;
  expectNoOutputs(out("cam_header_only"));
}

// The static excerpt is valid data that never initializes: complete outputs, but no state, which
// must not look like success.
TEST_F(CliBadInput, RunWithoutAnyStateFails) {
  const Exec e = run(staticCopy("static"), "static");
  EXPECT_EQ(e.code, 1) << e.err;
  EXPECT_NE(e.err.find("no state was estimated"), std::string::npos) << e.err;
  EXPECT_NE(e.err.find("waiting-for-motion"), std::string::npos) << e.err;
  const auto summary = expectValidRun(out("static"));
  EXPECT_EQ(summary["keyframes_published"], 0);
  EXPECT_EQ(summary["interrupted"], false);
}

TEST_F(CliBadInput, MissingDatasetAndBadConfig) {
  Exec e = run(work_ / "no_such_dataset", "missing");
  EXPECT_EQ(e.code, 2);
  EXPECT_NE(e.err.find("no_such_dataset"), std::string::npos) << e.err;
  expectNoOutputs(out("missing"));

  const fs::path dir = staticCopy("cfg");
  const fs::path cfg = work_ / "bad.yaml";
  writeLines(cfg, {"estimator:", "  imu:", "    max_acc_m_s2: -3"});
  e = run(dir, "bad_value", {"--config", cfg.string()});
  EXPECT_EQ(e.code, 2);
  EXPECT_NE(e.err.find("bad.yaml:3"), std::string::npos) << e.err;
  EXPECT_NE(e.err.find("estimator.imu.max_acc_m_s2"), std::string::npos) << e.err;
  expectNoOutputs(out("bad_value"));
}

// --- damaged measurements: reported, skipped, the run goes on ---------------------------------

/// crc32 (PNG chunk CRC, ISO 3309) of type + data.
uint32_t pngCrc(const std::string& bytes) {
  uint32_t c = 0xffffffffu;
  for (unsigned char b : bytes) {
    c ^= b;
    for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xedb88320u & (0u - (c & 1u)));
  }
  return c ^ 0xffffffffu;
}

std::string be32(uint32_t v) {
  return std::string{static_cast<char>(v >> 24), static_cast<char>(v >> 16), static_cast<char>(v >> 8),
                     static_cast<char>(v)};
}

std::string pngChunk(const std::string& type, const std::string& data) {
  return be32(static_cast<uint32_t>(data.size())) + type + data + be32(pngCrc(type + data));
}

/// The 74-byte PNG: a valid header claiming 10^6 x 10^6 grey pixels, a 17-byte IDAT.
std::string hugeHeaderPng() {
  std::string ihdr = be32(1000000) + be32(1000000);
  ihdr += std::string{8, 0, 0, 0, 0};  // bit depth 8, grey, deflate, adaptive filter, no interlace
  // zlib: one stored block of 6 zero bytes (a filter byte and 5 pixels), then its Adler-32.
  const std::string idat = {0x78, 0x01, 0x01, 0x06, 0x00, static_cast<char>(0xf9), static_cast<char>(0xff), 0, 0, 0,
                            0,    0,    0,    0x00, 0x06, 0x00, 0x01};
  return std::string("\x89PNG\r\n\x1a\n", 8) + pngChunk("IHDR", ihdr) + pngChunk("IDAT", idat) + pngChunk("IEND", "");
}

TEST_F(CliBadInput, ImagesThatDecoderRejectOrThrowOn) {
  const fs::path dir = flightCopy("images");
  const fs::path csv = dir / "mav0/cam0/data.csv";
  std::vector<std::string> rows = readLines(csv);
  ASSERT_GT(rows.size(), 60u);
  auto imageOf = [&](size_t row) { return dir / "mav0/cam0/data" / rows[row].substr(rows[row].find(',') + 1); };
  // Row 40 (2.0 s): the 10^6 x 10^6 header (cv::imread throws on it: on the prefetch thread
  // that used to be std::terminate). Row 45: truncated. Row 50: missing.
  const std::string huge = hugeHeaderPng();
  ASSERT_EQ(huge.size(), 74u);
  fs::remove(imageOf(40));
  std::ofstream(imageOf(40), std::ios::binary) << huge;
  const std::string bytes = slurp(imageOf(45));
  fs::remove(imageOf(45));
  std::ofstream(imageOf(45), std::ios::binary) << bytes.substr(0, 300);
  fs::remove(imageOf(50));

  const Exec e = run(dir, "images");
  EXPECT_EQ(e.code, 0) << e.err;
  for (size_t r : {40, 45, 50}) {
    EXPECT_NE(e.err.find(imageOf(r).filename().string()), std::string::npos) << r << "\n" << e.err;
  }
  EXPECT_NE(e.err.find("cam0/data.csv:51"), std::string::npos) << e.err;  // the missing one: file and line
  const auto summary = expectValidRun(out("images"));
  EXPECT_EQ(summary["input_errors"], 2);  // the two undecodable frames; the missing one never reaches it
  EXPECT_GT(summary["keyframes_published"].get<int>(), 15);
}

TEST_F(CliBadInput, ImuValuesBeyondPhysicalLimits) {
  const fs::path dir = flightCopy("imu_values");
  const fs::path csv = dir / "mav0/imu0/data.csv";
  std::vector<std::string> rows = readLines(csv);
  ASSERT_GT(rows.size(), 600u);
  auto setField = [&](size_t row, int field, const std::string& value) {
    std::vector<std::string> f;
    std::stringstream ss(rows[row]);
    for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
    f[static_cast<size_t>(field)] = value;
    std::string joined;
    for (size_t i = 0; i < f.size(); ++i) joined += (i ? "," : "") + f[i];
    rows[row] = joined;
  };
  setField(300, 4, "1e300");  // a_x, 1.5 s
  setField(320, 3, "-1000");  // w_z
  setField(340, 5, "nan");    // a_y: the reader skips non-finite rows itself
  writeLines(csv, rows);

  const Exec e = run(dir, "imu_values");
  EXPECT_EQ(e.code, 0) << e.err;
  EXPECT_NE(e.err.find("2 measurement(s) rejected"), std::string::npos) << e.err;
  EXPECT_NE(e.err.find("exceeds imu.max_acc_m_s2 = 160"), std::string::npos) << e.err;
  EXPECT_NE(e.err.find("exceeds imu.max_gyro_rad_s = 35"), std::string::npos) << e.err;
  EXPECT_NE(e.err.find("imu0/data.csv:341"), std::string::npos) << e.err;  // the NaN row, by line
  const auto summary = expectValidRun(out("imu_values"));
  EXPECT_EQ(summary["resets"], 0);
  EXPECT_GT(summary["keyframes_published"].get<int>(), 15);
}

TEST_F(CliBadInput, ImuEndingBeforeTheImagesIsReported) {
  const fs::path dir = flightCopy("imu_short");
  const fs::path csv = dir / "mav0/imu0/data.csv";
  std::vector<std::string> rows = readLines(csv), kept;
  for (const auto& r : rows) {
    if (r[0] == '#' || std::stoll(r.substr(0, r.find(','))) <= kT0 + 2'500'000'000) kept.push_back(r);
  }
  writeLines(csv, kept);
  const Exec e = run(dir, "imu_short");
  EXPECT_EQ(e.code, 0) << e.err;
  EXPECT_NE(e.err.find("warning: the IMU stream ends at 3.500 s, before the last 20 images"), std::string::npos)
      << e.err;
  const auto summary = expectValidRun(out("imu_short"));
  EXPECT_EQ(summary["images_after_imu_end"], 20);
}

// --- the output folder -------------------------------------------------------------------------

TEST_F(CliBadInput, OutputFolderIsNeverMixedOrOverwritten) {
  const fs::path dir = flight();
  Exec e = run(dir, "twice");
  ASSERT_EQ(e.code, 0) << e.err;
  const std::string first = slurp(out("twice") / "trajectory_keyframes.tum");
  // A second run into the same folder is refused and changes nothing.
  e = run(dir, "twice");
  EXPECT_EQ(e.code, 2);
  EXPECT_NE(e.err.find("is not empty"), std::string::npos) << e.err;
  EXPECT_NE(e.err.find("--force"), std::string::npos) << e.err;
  EXPECT_EQ(slurp(out("twice") / "trajectory_keyframes.tum"), first);
  // --force replaces it with a complete run (deterministic: the same bytes).
  e = run(dir, "twice", {"--force"});
  EXPECT_EQ(e.code, 0) << e.err;
  expectValidRun(out("twice"));
  EXPECT_EQ(slurp(out("twice") / "trajectory_keyframes.tum"), first);
  // A folder holding anything else is not replaced, even with --force.
  std::ofstream(out("twice") / "notes.txt") << "mine\n";
  e = run(dir, "twice", {"--force"});
  EXPECT_EQ(e.code, 2);
  EXPECT_NE(e.err.find("notes.txt"), std::string::npos) << e.err;
  EXPECT_EQ(slurp(out("twice") / "notes.txt"), "mine\n");
  EXPECT_TRUE(stagingFolders(out("twice")).empty());
}

// A write that fails part-way (here the file-size limit, EFBIG; a full disk gives ENOSPC the same
// way) fails the run with the file's name and leaves no folder behind.
TEST_F(CliBadInput, WriteFailureFailsTheRunAndNamesTheFile) {
  SpawnOptions limited;
  limited.max_file_bytes = 16 * 1024;  // the IMU-rate trajectory outgrows it first
  const Exec e = run(flight(), "efbig", {}, limited);
  EXPECT_EQ(e.code, 1) << e.err;
  EXPECT_NE(e.err.find("trajectory_imu.tum: write failed"), std::string::npos) << e.err;
  expectNoOutputs(out("efbig"));

  SpawnOptions full;
  full.stdout_path = "/dev/full";  // the report on stdout cannot be written
  std::vector<std::string> args = {"run", "--dataset", flight().string(), "--out", out("stdout").string()};
  const Exec f = runMsvio(args, (work_ / "stdout").string(), full);
  EXPECT_EQ(f.signal, 0);
  EXPECT_EQ(f.code, 1) << f.err;
  EXPECT_NE(f.err.find("writing to standard output failed"), std::string::npos) << f.err;
}

}  // namespace
}  // namespace msvio
