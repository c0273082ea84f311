// One-thread decode time of a set of images with OpenCV: the yardstick of the fit speed
// target ("fit wall time at most 0.75x the time one thread needs just to decode the files").
// Usage: decode_bench [--repeat N] FILES...   Prints the median seconds over N runs.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

int main(int argc, char** argv) {
  int repeat = 3;
  std::vector<std::string> files;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--repeat") && i + 1 < argc) repeat = std::atoi(argv[++i]);
    else files.push_back(argv[i]);
  }
  if (files.empty() || repeat < 1) {
    std::fprintf(stderr, "usage: decode_bench [--repeat N] FILES...\n");
    return 1;
  }
  cv::setNumThreads(1);
  std::vector<double> runs;
  for (int r = 0; r < repeat; ++r) {
    auto start = std::chrono::steady_clock::now();
    for (const std::string& f : files) {
      cv::Mat m = cv::imread(f, cv::IMREAD_UNCHANGED);
      if (m.empty()) {
        std::fprintf(stderr, "decode_bench: cannot decode %s\n", f.c_str());
        return 2;
      }
    }
    runs.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  }
  std::sort(runs.begin(), runs.end());
  std::printf("%.4f\n", runs[runs.size() / 2]);
  return 0;
}
