// libFuzzer target: the YAML config machinery (io/config.h: loadOptionsFile, every field type,
// nested sections, unknown-key hints, constraints) on an Options struct that has one field of
// each supported type plus the real `dataset` section. Invariants: a file that loads gives
// options that validate, and their dump loads back to the identical dump.
#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "fuzz_util.h"
#include "msvio/io/config.h"
#include "msvio/io/dataset.h"

namespace {

struct Inner {
  int count = 3;
  std::vector<std::string> names = {"a"};
  template <class V>
  void visitFields(V& v) {
    v("count", count, "[-] count", msvio::Constraint::range(0, 100));
    v("names", names, "[-] names", msvio::Constraint::oneOf({"a", "b", "c"}));
  }
};

struct FuzzOptions {
  bool flag = false;
  int integer = 1;
  unsigned unsigned_integer = 2;
  long long big = 3;
  double real = 0.5;
  std::string text = "x";
  std::string choice = "lm";
  std::vector<double> list = {1.0, 2.0};
  Eigen::Vector3d vec = Eigen::Vector3d::Zero();
  Eigen::Matrix3d mat = Eigen::Matrix3d::Identity();
  Inner inner;
  msvio::DatasetOptions dataset;
  template <class V>
  void visitFields(V& v) {
    v("flag", flag, "[bool] flag");
    v("integer", integer, "[-] int", msvio::Constraint::range(-5, 5));
    v("unsigned_integer", unsigned_integer, "[-] unsigned");
    v("big", big, "[-] long long", msvio::Constraint::nonNegative());
    v("real", real, "[-] double", msvio::Constraint::positive());
    v("text", text, "[-] string");
    v("choice", choice, "[-] choice", msvio::Constraint::oneOf({"lm", "dogleg"}));
    v("list", list, "[-] list", msvio::Constraint::nonNegative());
    v("vec", vec, "[m] vector");
    v("mat", mat, "[-] matrix");
    v.section("inner", inner, "nested");
    v.section("dataset", dataset, "dataset readers");
  }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto path = msvio::fuzz::scratch() / "config.yaml";
  msvio::fuzz::writeBytes(path, data, size);
  FuzzOptions opts;
  const msvio::Status s = msvio::loadOptionsFile(path.string(), opts);
  if (!s.ok()) {
    MSVIO_FUZZ_CHECK(!s.message().empty());
    return 0;
  }
  MSVIO_FUZZ_CHECK(msvio::validateOptions(opts).ok());
  const std::string dump = msvio::dumpOptions(opts);
  const auto back_path = msvio::fuzz::scratch() / "config_back.yaml";
  msvio::fuzz::writeText(back_path, dump);
  FuzzOptions back;
  MSVIO_FUZZ_CHECK(msvio::loadOptionsFile(back_path.string(), back).ok());
  MSVIO_FUZZ_CHECK(msvio::dumpOptions(back) == dump);
  return 0;
}
