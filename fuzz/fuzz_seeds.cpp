// Writes the small PNG seeds of fuzz_png into argv[1] (scripts/fuzz.sh): 8-bit grey images of
// a few sizes at several zlib levels and strategies (every filter type), plus colour and 16-bit
// ones that go to OpenCV. Each file is prefixed with fuzz_png's flag byte (argv[2], decimal).
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: fuzz_seeds DIR FLAG_BYTE\n");
    return 2;
  }
  const std::string dir = argv[1];
  const auto flag = static_cast<uint8_t>(std::atoi(argv[2]));
  cv::RNG rng(5);
  std::vector<cv::Mat> images;
  for (cv::Size sz : {cv::Size(16, 12), cv::Size(1, 1), cv::Size(33, 7)}) {
    cv::Mat noise(sz, CV_8UC1), ramp(sz, CV_8UC1);
    rng.fill(noise, cv::RNG::UNIFORM, 0, 256);
    for (int y = 0; y < sz.height; ++y) {
      for (int x = 0; x < sz.width; ++x) ramp.at<uint8_t>(y, x) = static_cast<uint8_t>(3 * x + 7 * y);
    }
    images.push_back(noise);
    images.push_back(ramp);
  }
  cv::Mat colour(12, 16, CV_8UC3), deep(12, 16, CV_16UC1);
  rng.fill(colour, cv::RNG::UNIFORM, 0, 256);
  rng.fill(deep, cv::RNG::UNIFORM, 0, 65536);
  int n = 0;
  auto write = [&](const cv::Mat& img, const std::vector<int>& params) {
    std::vector<uint8_t> png;
    if (!cv::imencode(".png", img, png, params)) std::exit(1);
    const std::string path = dir + "/seed_f" + std::to_string(flag) + "_" + std::to_string(n++) + ".png";
    std::FILE* f = std::fopen(path.c_str(), "wb");
    if (!f) std::exit(1);
    std::fputc(flag, f);
    std::fwrite(png.data(), 1, png.size(), f);
    std::fclose(f);
  };
  for (const cv::Mat& img : images) {
    for (int level : {0, 6, 9}) {
      for (int strategy : {cv::IMWRITE_PNG_STRATEGY_DEFAULT, cv::IMWRITE_PNG_STRATEGY_FILTERED}) {
        write(img, {cv::IMWRITE_PNG_COMPRESSION, level, cv::IMWRITE_PNG_STRATEGY, strategy});
      }
    }
  }
  write(colour, {});
  write(deep, {});
  std::printf("%d seeds in %s\n", n, dir.c_str());
  return 0;
}
